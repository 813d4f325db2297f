"""Diffuse irradiance: SH9 projection (Ramamoorthi & Hanrahan 2001) and a small cube map.

Conventions (shared with runtime/shaders/ibl.glsl):
- SH basis: the real, orthonormal spherical harmonics of bands l = 0..2 (Sloan 2008, "Stupid
  SH tricks", appendix), index l(l+1)+m, evaluated on the glTF world direction (x, y, z) as
  written: Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x,
  Y2-2 = 1.092548 xy, Y2-1 = 1.092548 yz, Y20 = 0.315392 (3z^2 - 1), Y21 = 1.092548 xz,
  Y22 = 0.546274 (x^2 - y^2). Orthonormal: Int Y_i Y_j dw = delta_ij over the sphere.
- Radiance coefficients L_lm = Int L(w) Y_lm(w) dw, summed over cube texels with their exact
  solid angles. A constant radiance c gives L00 = c * 4 pi * Y00 = c * sqrt(4 pi) = 3.5449 c and
  every other coefficient 0.
- Irradiance E(n) = Int L(w) max(n.w, 0) dw = sum_lm A_l L_lm Y_lm(n), A_0 = pi, A_1 = 2pi/3,
  A_2 = pi/4 (Ramamoorthi & Hanrahan 2001, eq. 8, the clamped cosine's zonal coefficients).
- Stored irradiance is E / pi, the factor that multiplies a Lambertian albedo to give outgoing
  radiance (L_o = albedo * E / pi): a constant L = 1 environment stores 1 everywhere. The
  coefficients the runtime takes ("irradiance" in sh9.json) are already (A_l / pi) L_lm, so
  ibl.glsl evaluates sum_lm c_lm Y_lm(n) and nothing else.

The irradiance cube map is not the SH9 evaluation: it is the cosine convolution summed over
every texel of a 32^2 box-filtered copy of the source (no band limit, so no ringing), in the
same E / pi convention; SH9 is within a few percent of it for natural environments.
"""

from __future__ import annotations

import numpy as np

from seacabin.bake.ibl import cubemap

SH_NAMES = ("L00", "L1-1", "L10", "L11", "L2-2", "L2-1", "L20", "L21", "L22")
# A_l / pi for the nine coefficients: the clamped cosine's band factors over pi.
BAND_OVER_PI = np.array([1.0, 2 / 3, 2 / 3, 2 / 3, 1 / 4, 1 / 4, 1 / 4, 1 / 4, 1 / 4])
IRRADIANCE_FACE = 32


def sh9_basis(dirs: np.ndarray) -> np.ndarray:
    """(..., 9) real orthonormal SH of bands 0..2 at unit directions (..., 3)."""
    d = np.asarray(dirs, dtype=np.float64)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack(
        [
            np.full_like(x, 0.5 * np.sqrt(1.0 / np.pi)),  # 0.282095
            np.sqrt(3.0 / (4.0 * np.pi)) * y,  # 0.488603
            np.sqrt(3.0 / (4.0 * np.pi)) * z,
            np.sqrt(3.0 / (4.0 * np.pi)) * x,
            0.5 * np.sqrt(15.0 / np.pi) * x * y,  # 1.092548
            0.5 * np.sqrt(15.0 / np.pi) * y * z,
            0.25 * np.sqrt(5.0 / np.pi) * (3.0 * z * z - 1.0),  # 0.315392
            0.5 * np.sqrt(15.0 / np.pi) * x * z,
            0.25 * np.sqrt(15.0 / np.pi) * (x * x - y * y),  # 0.546274
        ],
        axis=-1,
    )


def project_sh9(faces: np.ndarray) -> np.ndarray:
    """Radiance SH coefficients (9, C) of a cube (6, n, n, C): sum of L Y dw over texels."""
    n = faces.shape[1]
    basis = sh9_basis(cubemap.face_directions(n)).reshape(-1, 9)
    omega = np.broadcast_to(cubemap.texel_solid_angles(n), (6, n, n)).reshape(-1)
    radiance = np.asarray(faces, np.float64).reshape(-1, faces.shape[-1])
    return (basis * omega[:, None]).T @ radiance


def irradiance_coefficients(radiance_sh: np.ndarray) -> np.ndarray:
    """(A_l / pi) L_lm: coefficients whose SH sum is the stored irradiance E / pi."""
    return np.asarray(radiance_sh, np.float64) * BAND_OVER_PI[:, None]


def eval_sh9(coefficients: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """sum_lm c_lm Y_lm(d): (..., C) for coefficients (9, C) and directions (..., 3)."""
    return sh9_basis(dirs) @ np.asarray(coefficients, np.float64)


def sh9_irradiance(radiance_sh: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Stored irradiance E / pi along normals dirs (..., 3), from radiance coefficients."""
    return eval_sh9(irradiance_coefficients(radiance_sh), dirs)


def irradiance_cube(faces: np.ndarray, size: int = IRRADIANCE_FACE) -> np.ndarray:
    """(6, size, size, C) float32 of E / pi: exact cosine convolution of a 32^2 source copy.

    E(n)/pi = sum_texels L max(n.w, 0) dw / sum_texels max(n.w, 0) dw: the denominator is pi
    up to the sum's discretisation (5e-5 at 32^2), and dividing by it keeps the furnace exact.
    A 32^2 source (texels 3.6 deg) resolves the cosine lobe to well under 0.1%.
    """
    src = np.asarray(faces, np.float32)
    while src.shape[1] > max(size, IRRADIANCE_FACE):
        src = cubemap.downsample(src)
    n, channels = src.shape[1], src.shape[-1]
    w_dirs = cubemap.face_directions(n).reshape(-1, 3).astype(np.float32)
    omega = np.broadcast_to(cubemap.texel_solid_angles(n), (6, n, n)).reshape(-1, 1)
    # (omega L, omega) side by side: numerator and denominator in one float32 product (sums of
    # 6n^2 positive terms: 1e-6 relative, far under the lobe's discretisation)
    weighted = np.hstack([src.reshape(-1, channels) * omega, omega]).astype(np.float32)
    normals = cubemap.face_directions(size).reshape(-1, 3).astype(np.float32)
    out = np.empty((normals.shape[0], channels), np.float32)
    # 128 normals x 6n^2 weights at a time: 3 MiB at 32^2, which stays in cache and in the
    # heap (1024 at a time, 24 MiB, took 2-3x as long, most of it the first touch of pages
    # the allocator had mapped anew for each block)
    block = 128
    for start in range(0, normals.shape[0], block):
        cos = normals[start : start + block] @ w_dirs.T
        np.maximum(cos, 0.0, out=cos)
        sums = cos @ weighted
        out[start : start + block] = sums[:, :channels] / sums[:, channels:]
    return out.reshape(6, size, size, channels)
