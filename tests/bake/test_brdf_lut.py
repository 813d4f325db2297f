"""Split-sum BRDF LUT (bake/ibl/brdf_lut.py, runtime/shaders/ibl_brdf_lut.glsl) against an
independent numpy integration, published values, the runtime's lookup, and the bake step.

The numpy integral uses another method than the shader: GGX-distributed h (pdf D n.h) with
Gauss-Legendre quadrature in xi_2 up to the horizon, which for v = (sin tv, 0, cos tv) lies
at theta_h = (delta + pi/2)/2, delta = atan2(sin tv cos phi, cos tv) (n.l = R cos(2 theta -
delta)), and the midpoint rule in phi; it converges to ~1e-4."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.bake.formats.ktx2 import read_ktx2
from seacabin.bake.ibl.brdf_lut import compute_brdf_lut, write_brdf_lut
from seacabin.bake.pipeline import StepContext
from seacabin.bake.steps import brdf_lut as step
from seacabin.runtime.gl import create_headless_context
from seacabin.runtime.ibl_textures import load_lut
from tests.bake.test_cubemap import eval_ibl


def lut_reference(nv: float, roughness: float, n_phi: int = 256, n_xi: int = 96):
    """(A, B) = Int D V (1 - Fc | Fc) (n.l) dl, glTF's height-correlated V, in float64."""
    a2 = (roughness * roughness) ** 2
    sv, cv = np.sqrt(1 - nv * nv), nv
    phi = (np.arange(n_phi) + 0.5) / n_phi * 2 * np.pi
    delta = np.arctan2(sv * np.cos(phi), cv)
    c_max = np.cos((delta + np.pi / 2) / 2)
    xi_max = (1 - c_max**2) / (1 + c_max**2 * (a2 - 1))
    x, w = np.polynomial.legendre.leggauss(n_xi)
    xi = (x[None, :] + 1) / 2 * xi_max[:, None]
    weight = w[None, :] / 2 * xi_max[:, None] / n_phi
    c = np.sqrt((1 - xi) / (1 + (a2 - 1) * xi))  # GGX inverse CDF: cos theta_h
    s = np.sqrt(1 - c * c)
    vh = sv * s * np.cos(phi)[:, None] + cv * c
    nl = 2 * vh * c - cv
    vis = 0.5 / (nl * np.sqrt(cv * cv * (1 - a2) + a2) + cv * np.sqrt(nl * nl * (1 - a2) + a2))
    g = vis * nl * 4 * vh / c  # f (n.l) / pdf(l) without F, pdf(l) = D (n.h) / (4 v.h)
    fc = (1 - vh) ** 5
    return float(((1 - fc) * g * weight).sum()), float((fc * g * weight).sum())


# (N.V, roughness) -> (A, B): the values the task gives for glTF's BRDF.
PUBLISHED = {
    (1.0, 0.0): (1.0, 0.0),
    (0.5, 0.5): (0.835, 0.022),
    (0.1, 0.5): (0.751, 0.140),
    (0.5, 1.0): (0.448, 0.003),
}


@pytest.fixture(scope="module")
def ctx():
    context = create_headless_context()
    yield context
    context.release()


def test_numpy_reference_agrees_with_published_values():
    for (nv, r), ab in PUBLISHED.items():
        assert lut_reference(nv, max(r, 1e-4)) == pytest.approx(ab, abs=0.002)


def test_16x16_lut_matches_numpy_integration(ctx):
    """Every texel of a 16^2 LUT (1024 samples) within 0.005 of the numpy integral at its
    centre (measured 0.0025 at worst, grazing N.V and roughness ~0.2)."""
    n = 16
    lut = compute_brdf_lut(ctx, n, 1024)
    ref = np.array(
        [[lut_reference((i + 0.5) / n, (j + 0.5) / n) for i in range(n)] for j in range(n)]
    )
    assert np.abs(lut - ref).max() < 0.005


def test_runtime_lookup_gives_published_values(ctx, tmp_path):
    """The 256^2 LUT written as KTX2, loaded by runtime/ibl_textures.py and read by ibl.glsl's
    ibl_brdf_lut (bilinear at u = N.V, v = roughness): published values within 0.005. (At
    64^2 the last texel centre is roughness 0.992 and A(0.5, 1) comes out 0.0066 high.)"""
    path = tmp_path / "lut.ktx2"
    write_brdf_lut(path, compute_brdf_lut(ctx, 256, 1024))
    tex = load_lut(ctx, path)
    points = list(PUBLISHED)
    nv = np.array([p[0] for p in points])
    rough = np.array([p[1] for p in points])
    out = eval_ibl(ctx, np.zeros((len(points), 3)), roughness=rough, nv=nv, lut=tex)
    tex.release()
    for k, p in enumerate(points):
        assert tuple(out[k, 3, :2]) == pytest.approx(PUBLISHED[p], abs=0.005), p


def test_white_furnace_of_the_brdf(ctx):
    """With F0 = 1, A + B is the directional albedo of GGX with single scattering: at most 1,
    and 1 within 0.005 for a mirror (roughness -> 0) at any angle."""
    lut = compute_brdf_lut(ctx, 32, 1024)
    total = lut.sum(axis=-1)
    assert total.max() <= 1.0 + 1e-3
    assert np.abs(total[0, 2:] - 1).max() < 0.005


def test_step_writes_the_lut(tmp_path):
    options = step.Options(size=32, samples=256)
    data = step.run(
        StepContext(blend=tmp_path / "x.blend", scene="x", out_dir=tmp_path, deps={}), options
    )
    image = read_ktx2(tmp_path / step.OUTPUT)
    assert data.file == step.OUTPUT == "ibl/brdf_lut.ktx2"
    assert (
        image.vk_format == 83 and not image.is_cubemap and (image.width, image.height) == (32, 32)
    )
    assert image.key_values["KTXorientation"] == b"ru\0"
    assert step.NAME == "brdf_lut" and step.DEPENDS == () and step.READS_BLEND is False
    assert step.PROFILES["preview"].size == step.PROFILES["final"].size == 256


def test_specular_occlusion_is_lagardes(ctx):
    """ibl.glsl's ibl_specular_occlusion is Lagarde & de Rousiers 2014 listing 26 with
    alpha = roughness^2: saturate((N.V + ao)^(2^(-16 alpha - 1)) - 1 + ao) (1e-5); no
    occlusion for ao = 1, full for ao = 0."""
    rng = np.random.default_rng(9)
    nv, rough = rng.random(64), rng.random(64)
    for ao in (0.0, 0.3, 0.8, 1.0):
        got = eval_ibl(ctx, np.zeros((64, 3)), roughness=rough, nv=nv, u_ao=ao)[:, 3, 2]
        want = np.clip((nv + ao) ** (2.0 ** (-16 * rough**2 - 1)) - 1 + ao, 0, 1)
        np.testing.assert_allclose(got, want, atol=1e-5)
