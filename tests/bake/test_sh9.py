"""SH9 irradiance (bake/ibl/sh9.py, runtime/shaders/ibl.glsl) against closed forms.

Convention under test: stored irradiance is E/pi, so a constant radiance L = 1 gives 1."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.bake.ibl import cubemap, sh9
from seacabin.runtime.gl import create_headless_context
from tests.bake.test_cubemap import eval_ibl

# Ramamoorthi & Hanrahan 2001 eq. 8: the clamped cosine's band factors A_0, A_1, A_2.
A_BAND = np.array([np.pi] + [2 * np.pi / 3] * 3 + [np.pi / 4] * 5)


def _cube_of(fn, n: int) -> np.ndarray:
    return fn(cubemap.face_directions(n))[..., None].repeat(3, axis=-1)


def test_white_furnace_and_l00_of_a_constant():
    """Constant c: L00 = c * 4pi * Y00 = c * sqrt(4pi) (Y00 = 1/(2 sqrt(pi))), exact to 1e-12
    since the texel solid angles sum to 4pi; the other eight vanish by symmetry (1e-12).
    Irradiance E/pi = c from SH (1e-12) and from the irradiance cube map (1e-6)."""
    c = 2.5
    faces = np.full((6, 16, 16, 3), c)
    coeffs = sh9.project_sh9(faces)
    assert coeffs[0] == pytest.approx([c * np.sqrt(4 * np.pi)] * 3, rel=1e-12)
    assert np.abs(coeffs[1:]).max() < 1e-12
    dirs = cubemap.face_directions(4).reshape(-1, 3)
    np.testing.assert_allclose(sh9.sh9_irradiance(coeffs, dirs), c, rtol=1e-12)
    np.testing.assert_allclose(sh9.irradiance_cube(np.full((6, 64, 64, 3), 1.0)), 1.0, rtol=1e-6)


def test_basis_is_orthonormal():
    """Int Y_i Y_j dw = delta_ij, integrated over a 64^2 cube with texel solid angles (1e-4)."""
    n = 64
    basis = sh9.sh9_basis(cubemap.face_directions(n)).reshape(-1, 9)
    omega = np.broadcast_to(cubemap.texel_solid_angles(n), (6, n, n)).reshape(-1)
    gram = (basis * omega[:, None]).T @ basis
    np.testing.assert_allclose(gram, np.eye(9), atol=1e-4)


@pytest.mark.parametrize("d0", [(0.0, 1.0, 0.0), (0.48, -0.6, 0.64), (-0.8, 0.0, 0.6)])
def test_clamped_cosine_lobe_projects_to_the_funk_hecke_closed_form(d0):
    """L(w) = max(d0.w, 0) has L_lm = A_l Y_lm(d0) (Funk-Hecke with the clamped cosine's
    zonal coefficients: Ramamoorthi & Hanrahan 2001). Projected on 64^2 faces: within 1e-3."""
    d0 = np.asarray(d0) / np.linalg.norm(d0)
    faces = _cube_of(lambda w: np.maximum(w @ d0, 0.0), 64)
    coeffs = sh9.project_sh9(faces)[:, 0]
    expected = A_BAND * sh9.sh9_basis(d0)
    np.testing.assert_allclose(coeffs, expected, atol=1e-3)


def test_uniform_sky_hemisphere_gives_lambert_irradiance():
    """L = 1 for w.y > 0, else 0: E(n)/pi = (1 + n.y)/2 exactly, and this is band-limited to
    l <= 1 (the step's l = 2 Legendre coefficient, Int_0^1 P2, is 0), so SH9 must match it;
    the exact-convolution cube map too. Both within 2e-3 on 64^2 faces."""
    faces = _cube_of(lambda w: (w[..., 1] > 0).astype(float), 64)
    dirs = cubemap.face_directions(8).reshape(-1, 3)
    expected = (1 + dirs[:, 1]) / 2
    np.testing.assert_allclose(
        sh9.sh9_irradiance(sh9.project_sh9(faces), dirs)[:, 0], expected, atol=2e-3
    )
    cube = sh9.irradiance_cube(faces, 8).reshape(-1, 3)[:, 0]
    np.testing.assert_allclose(cube, expected, atol=2e-3)


def test_irradiance_cube_is_within_a_few_percent_of_sh9_for_a_smooth_sky():
    """Exact cosine convolution vs SH9 on a smooth sky (gradient + broad warm lobe): SH9's
    truncation error for such an environment is small (R&H 2001 report ~1% on average);
    within 5% everywhere."""

    def sky(w):
        return (
            0.3 + 0.7 * np.maximum(w[..., 1], 0) + 2.0 * np.maximum(w @ [0.6, 0.64, 0.48], 0) ** 4
        )

    faces = _cube_of(sky, 32)
    dirs = cubemap.face_directions(32)
    exact = sh9.irradiance_cube(faces)
    approx = sh9.sh9_irradiance(sh9.project_sh9(faces), dirs)
    assert np.abs(approx / exact - 1).max() < 0.05  # measured 3.2%


def test_glsl_evaluation_matches_numpy():
    """ibl.glsl's ibl_sh9_irradiance with sh9.json's coefficients equals numpy's E/pi (1e-5)."""
    rng = np.random.default_rng(7)
    coeffs = rng.uniform(-0.3, 0.3, (9, 3))
    coeffs[0] += 10.0  # keeps the sum positive everywhere: the shader clamps at 0
    d = rng.standard_normal((256, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ctx = create_headless_context()
    try:
        got = eval_ibl(ctx, d, u_sh9=[tuple(c) for c in coeffs.astype(np.float32)])[:, 0, :3]
    finally:
        ctx.release()
    np.testing.assert_allclose(got, sh9.eval_sh9(coeffs, d), rtol=1e-5, atol=1e-5)
