"""The shading reference's closed forms, checked by brute force over the sphere with other
sampling schemes (so an error in the quadrature or the Funk-Hecke factors would show):

- E(n)/pi and the SH9 coefficients against a direct cosine-weighted integral of L;
- the GGX-prefiltered radiance against the prefilter's estimator (N = V = R, h drawn from
  D cos, weights N.L) on seeded random samples, for tilted directions and several roughnesses;
- the split-sum (A, B) against a midpoint rule over the hemisphere of the glTF specular BRDF
  (for F0 = 0.04 and 1), A -> 1 and B -> 0 for a smooth surface seen head-on, and the
  albedo A + B at F0 = 1 never above 1 (energy).
"""

from __future__ import annotations

import numpy as np
import pytest

from . import analytic_environment as env


def radiance(d: np.ndarray) -> np.ndarray:
    a0, a1, a2 = env.ENV
    return a0 + a1 * d[..., 1] + a2 * 0.5 * (3 * d[..., 2] ** 2 - 1)


def fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


NORMALS = np.array([[0, 1, 0], [0, -1, 0], [1, 0, 0], [0.3, 0.5, -0.81], [0, 0.6, 0.8]], float)
NORMALS /= np.linalg.norm(NORMALS, axis=1, keepdims=True)


def test_irradiance_and_sh9_against_direct_integration():
    d = fibonacci_sphere(200_000)
    weight = 4 * np.pi / len(d)
    basis = {0: 0.282095 * np.ones(len(NORMALS)), 1: 0.488603 * NORMALS[:, 1]}
    basis[6] = 0.315392 * (3 * NORMALS[:, 2] ** 2 - 1)
    sh = env.sh9_irradiance_coefficients()[:, 0]
    from_sh = sum(sh[k] * b for k, b in basis.items())
    for i, n in enumerate(NORMALS):
        cos = np.clip(d @ n, 0, None)
        e_over_pi = (radiance(d) * cos).sum() * weight / np.pi
        assert env.irradiance_over_pi(n) == pytest.approx(e_over_pi, abs=2e-4)
        assert from_sh[i] == pytest.approx(e_over_pi, abs=2e-4)


@pytest.mark.parametrize("roughness", [0.2, 0.5, 0.8, 1.0])
def test_prefiltered_radiance_against_sampled_prefilter(roughness):
    rng = np.random.default_rng(7)
    a2 = roughness**4
    u1, u2 = rng.random((2, 200_000))
    cos_h = np.sqrt((1 - u2) / (1 + (a2 - 1) * u2))
    sin_h = np.sqrt(1 - cos_h**2)
    for r in NORMALS:
        t = np.cross(r, [1.0, 0, 0] if abs(r[0]) < 0.9 else [0, 0, 1.0])
        t /= np.linalg.norm(t)
        b = np.cross(r, t)
        h = (
            (sin_h * np.cos(2 * np.pi * u1))[:, None] * t
            + (sin_h * np.sin(2 * np.pi * u1))[:, None] * b
            + cos_h[:, None] * r
        )
        l = 2 * (h @ r)[:, None] * h - r
        ndl = l @ r
        w = np.where(ndl > 0, ndl, 0.0)
        sampled = (radiance(l) * w).sum() / w.sum()
        assert env.prefiltered_radiance(r, roughness) == pytest.approx(sampled, abs=3e-3)


def _specular_albedo_uniform(ndv: float, roughness: float, f0: float, n: int = 700) -> float:
    """Directional albedo of the glTF specular lobe by a midpoint rule over the hemisphere."""
    a = max(roughness**2, 1e-3)
    a2 = a * a
    theta = (np.arange(n) + 0.5) / n * (np.pi / 2)
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * (2 * np.pi)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    l = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    v = np.array([np.sqrt(1 - ndv * ndv), 0.0, ndv])
    h = l + v
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    ndl, ndh, vdh = l[..., 2], h[..., 2], h @ v
    d = a2 / (np.pi * (ndh**2 * (a2 - 1) + 1) ** 2)
    vis = 0.5 / (ndl * np.sqrt(ndv**2 * (1 - a2) + a2) + ndv * np.sqrt(ndl**2 * (1 - a2) + a2))
    f = f0 + (1 - f0) * (1 - vdh) ** 5
    d_omega = np.sin(th) * (np.pi / 2 / n) * (np.pi / n)
    return float((f * d * vis * ndl * d_omega).sum())


@pytest.mark.parametrize("ndv, roughness", [(0.9, 0.35), (0.5, 0.5), (0.2, 0.7), (0.7, 1.0)])
def test_split_sum_terms_against_hemisphere_integral(ndv, roughness):
    a, b = env.split_sum_terms(np.array(ndv), np.array(roughness), 4096)
    for f0 in (0.04, 1.0):
        assert f0 * a + b == pytest.approx(_specular_albedo_uniform(ndv, roughness, f0), abs=4e-3)


def test_split_sum_limits():
    a, b = env.split_sum_terms(np.array(1.0), np.array(0.02), 1024)
    assert a == pytest.approx(1.0, abs=2e-3) and b == pytest.approx(0.0, abs=2e-3)
    lut = env.brdf_lut()
    assert (lut.sum(-1) <= 1.0 + 2e-3).all() and (lut >= 0).all()
