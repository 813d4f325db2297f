"""The analytic environment of the shading reference, computed in closed form in numpy:

L(d) = A0 + A1 d_y + A2 P2(d_z), P2(z) = (3z^2 - 1) / 2. Its GGX-prefiltered radiance (mip m at
perceptual roughness m / (levels - 1)) and its SH9 irradiance follow from Funk-Hecke: a lobe
symmetric about r scales SH band l by lambda_l(alpha) (1D quadrature here), and the cosine
lobe scales it by A_l / pi = 1, 2/3, 1/4. The split-sum terms (A, B) are integrated here by
GGX importance sampling with Hammersley points.

The cube faces follow the OpenGL cube map convention (GL 4.6 spec, table 8.19), written out
here independently of the bake's cube code.
"""

from __future__ import annotations

import numpy as np

ENV = (1.0, 0.7, 0.4)  # A0, A1, A2
CUBE_SIZE = 64
CUBE_LEVELS = 7  # 64 .. 1, the bake's full chain
LUT_SIZE = 64


def ggx_band_factors(alpha: float, n: int = 20000) -> tuple[float, float]:
    """lambda_1, lambda_2: how a GGX prefilter lobe (N = V = R, weight N.L, h drawn from D)
    scales SH bands 1 and 2. Midpoint quadrature over the half-vector angle."""
    if alpha < 1e-6:
        return 1.0, 1.0
    theta = (np.arange(n) + 0.5) / n * (np.pi / 4)  # N.L = cos(2 theta) > 0 up to pi/4
    a2 = alpha * alpha
    ct = np.cos(theta)
    d = a2 / (np.pi * (ct * ct * (a2 - 1) + 1) ** 2)
    cl = np.cos(2 * theta)  # cosine between l and r
    w = d * ct * np.sin(theta) * cl
    return float((w * cl).sum() / w.sum()), float((w * 0.5 * (3 * cl * cl - 1)).sum() / w.sum())


def prefiltered_radiance(dirs: np.ndarray, perceptual_roughness: float) -> np.ndarray:
    """GGX-prefiltered analytic environment along unit dirs (..., 3): (...,) radiance."""
    l1, l2 = ggx_band_factors(perceptual_roughness**2)
    a0, a1, a2 = ENV
    return a0 + a1 * l1 * dirs[..., 1] + a2 * l2 * 0.5 * (3 * dirs[..., 2] ** 2 - 1)


def irradiance_over_pi(n: np.ndarray) -> np.ndarray:
    """E(n)/pi of the analytic environment: band l scaled by A_l/pi = 1, 2/3, 1/4."""
    a0, a1, a2 = ENV
    return a0 + a1 * (2 / 3) * n[..., 1] + a2 * 0.25 * 0.5 * (3 * n[..., 2] ** 2 - 1)


def sh9_irradiance_coefficients() -> np.ndarray:
    """(9, 3) E/pi coefficients on the real SH basis (index l(l+1)+m of world x, y, z)."""
    a0, a1, a2 = ENV
    c = np.zeros(9)
    c[0] = a0 / 0.282095  # Y00
    c[1] = a1 * (2 / 3) / 0.488603  # Y1-1 = 0.488603 y
    c[6] = a2 * 0.25 * 0.5 / 0.315392  # Y20 = 0.315392 (3 z^2 - 1)
    return np.repeat(c[:, None], 3, axis=1)


def gl_cube_directions(size: int) -> np.ndarray:
    """(6, size, size, 3) unit directions of texel centres; row 0 is t = 0 (first uploaded)."""
    t, s = np.meshgrid(
        (np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size, indexing="ij"
    )
    sc, tc, one = 2 * s - 1, 2 * t - 1, np.ones((size, size))
    faces = [
        (one, -tc, -sc),  # +X
        (-one, -tc, sc),  # -X
        (sc, one, tc),  # +Y
        (sc, -one, -tc),  # -Y
        (sc, -tc, one),  # +Z
        (-sc, -tc, -one),  # -Z
    ]
    d = np.stack([np.stack(f, -1) for f in faces])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def specular_levels() -> list[np.ndarray]:
    """The prefiltered cube's mips, RGBA float16, mip m at roughness m / (levels - 1)."""
    out = []
    for m in range(CUBE_LEVELS):
        dirs = gl_cube_directions(CUBE_SIZE >> m)
        value = prefiltered_radiance(dirs, m / (CUBE_LEVELS - 1))
        rgba = np.ones(dirs.shape[:3] + (4,), np.float32)
        rgba[..., :3] = value[..., None]
        out.append(rgba.astype(np.float16))
    return out


def split_sum_terms(ndv: np.ndarray, roughness: np.ndarray, samples: int) -> np.ndarray:
    """(A, B) with F0 A + B the GGX specular directional albedo (Karis 2013), glTF BRDF:
    GGX D, height-correlated Smith, Schlick F. Hammersley points, GGX importance sampling."""
    ndv, roughness = np.broadcast_arrays(np.asarray(ndv, float), np.asarray(roughness, float))
    i = np.arange(samples)
    u1 = i / samples
    bits = i.astype(np.uint32)  # radical inverse base 2
    bits = ((bits << 16) | (bits >> 16)) & 0xFFFFFFFF
    bits = ((bits & 0x55555555) << 1) | ((bits & 0xAAAAAAAA) >> 1)
    bits = ((bits & 0x33333333) << 2) | ((bits & 0xCCCCCCCC) >> 2)
    bits = ((bits & 0x0F0F0F0F) << 4) | ((bits & 0xF0F0F0F0) >> 4)
    bits = ((bits & 0x00FF00FF) << 8) | ((bits & 0xFF00FF00) >> 8)
    u2 = bits.astype(np.float64) / 2**32
    a = np.maximum(roughness**2, 1e-3)[..., None]
    a2 = a * a
    nv = ndv[..., None]
    cos_h = np.sqrt((1 - u2) / (1 + (a2 - 1) * u2))
    sin_h = np.sqrt(1 - cos_h**2)
    phi = 2 * np.pi * u1
    vx = np.sqrt(1 - nv**2)  # V = (vx, 0, nv)
    vdh = vx * sin_h * np.cos(phi) + nv * cos_h
    ndl = 2 * vdh * cos_h - nv
    ok = (ndl > 0) & (vdh > 0)
    ndl_c = np.clip(ndl, 0, 1)
    vis = 0.5 / (
        ndl_c * np.sqrt(nv**2 * (1 - a2) + a2) + nv * np.sqrt(ndl_c**2 * (1 - a2) + a2) + 1e-30
    )
    g = np.where(ok, vis * 4 * vdh * ndl_c / cos_h, 0.0)
    fc = (1 - np.clip(vdh, 0, 1)) ** 5
    return np.stack([((1 - fc) * g).mean(-1), (fc * g).mean(-1)], -1)


def brdf_lut() -> np.ndarray:
    """(LUT_SIZE, LUT_SIZE, 2): row j roughness (j + 0.5) / size, column i N.V likewise."""
    c = (np.arange(LUT_SIZE) + 0.5) / LUT_SIZE
    rough, ndv = np.meshgrid(c, c, indexing="ij")
    return split_sum_terms(ndv, rough, 1024).astype(np.float32)
