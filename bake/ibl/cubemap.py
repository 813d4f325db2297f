"""Cubemaps in numpy: texel directions, solid angles, equirect -> cube, sampling, box mips.

Orientation (the one convention of the whole project): OpenGL / KTX2 / Vulkan cube maps,
OpenGL 4.5 core §8.13 table 8.19. Faces are stored in the order +X, -X, +Y, -Y, +Z, -Z as arrays
`faces[face, row, col, channel]`; row 0 is the first row uploaded (GL's t = 0) and col 0 is
GL's s = 0. For a direction r with major axis ma, a face's (sc, tc) are

    +X: (-rz, -ry)   -X: (+rz, -ry)   +Y: (+rx, +rz)
    -Y: (+rx, -rz)   +Z: (+rx, -ry)   -Z: (-rx, -ry)

and s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2. This is also KTX2's layout for cube maps (faces
in that order, first row first), so arrays go to files and to `TextureCube.write` unchanged.

World frame: glTF's, +Y up. Equirectangular panoramas use Blender's/Cycles' mapping converted
to +Y up ((x, y, z)_gltf = (x, z, -y)_blender): column u = 0.5 + atan2(z, x) / 2pi (the image
centre looks along +X), row from the top v = acos(y) / pi (the top row is straight up).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from seacabin.bake.errors import BakeError
from seacabin.runtime.image_read import ImageReadError, read_float_image

log = logging.getLogger(__name__)

FACE_NAMES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")


def face_uv_to_dir(face: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unnormalised directions for face coordinates a = 2s-1, b = 2t-1 (inverse of table 8.19)."""
    one = np.ones_like(a)
    return np.stack(
        [
            (one, -b, -a),
            (-one, -b, a),
            (a, one, b),
            (a, -one, -b),
            (a, -b, one),
            (-a, -b, -one),
        ][face],
        axis=-1,
    )


def _centers(size: int) -> np.ndarray:
    return (np.arange(size, dtype=np.float64) + 0.5) / size * 2.0 - 1.0


def face_directions(size: int) -> np.ndarray:
    """(6, size, size, 3) float64 unit directions through the texel centres."""
    c = _centers(size)
    b, a = np.meshgrid(c, c, indexing="ij")  # b follows rows (t), a follows columns (s)
    dirs = np.stack([face_uv_to_dir(f, a, b) for f in range(6)])
    return dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)


def texel_solid_angles(size: int) -> np.ndarray:
    """(size, size) exact solid angle of each texel of one face (the same on all six faces).

    The face z = 1, x, y in [-1, 1] has area element dA / (1 + x^2 + y^2)^(3/2), whose
    antiderivative is F(x, y) = atan2(x y, sqrt(1 + x^2 + y^2)); a texel is the rectangle
    difference F(x1,y1) - F(x0,y1) - F(x1,y0) + F(x0,y0). The six faces sum to 4 pi exactly.
    """
    e = np.linspace(-1.0, 1.0, size + 1)
    y, x = np.meshgrid(e, e, indexing="ij")
    f = np.arctan2(x * y, np.sqrt(1.0 + x * x + y * y))
    return f[1:, 1:] - f[:-1, 1:] - f[1:, :-1] + f[:-1, :-1]


def dir_to_face_st(dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Face index and (s, t) in [0, 1] for directions (..., 3), by GL's major-axis rule."""
    d = np.asarray(dirs, dtype=np.float64)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    face = np.where(
        (ax >= ay) & (ax >= az),
        np.where(x >= 0, 0, 1),
        np.where(ay >= az, np.where(y >= 0, 2, 3), np.where(z >= 0, 4, 5)),
    )
    ma = np.choose(face, [ax, ax, ay, ay, az, az])
    sc = np.choose(face, [-z, z, x, x, x, -x])
    tc = np.choose(face, [-y, -y, z, -z, -y, -y])
    return face, (sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5


def sample_cube(faces: np.ndarray, dirs: np.ndarray, *, nearest: bool = False) -> np.ndarray:
    """Look faces (6, n, n, C) up along dirs (..., 3): bilinear within a face, clamped at its edge.

    The edge clamp makes this differ from GL's seamless filtering by at most half a texel at
    face borders; the bake never samples through this path, tests and tools do.
    """
    n = faces.shape[1]
    face, s, t = dir_to_face_st(dirs)
    if nearest:
        col = np.clip((s * n).astype(np.int64), 0, n - 1)
        row = np.clip((t * n).astype(np.int64), 0, n - 1)
        return faces[face, row, col]
    x = np.clip(s * n - 0.5, 0.0, n - 1.0)
    y = np.clip(t * n - 0.5, 0.0, n - 1.0)
    x0 = np.minimum(np.floor(x).astype(np.int64), n - 2) if n > 1 else np.zeros_like(face)
    y0 = np.minimum(np.floor(y).astype(np.int64), n - 2) if n > 1 else np.zeros_like(face)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    x1 = np.minimum(x0 + 1, n - 1)
    y1 = np.minimum(y0 + 1, n - 1)
    top = faces[face, y0, x0] * (1 - fx) + faces[face, y0, x1] * fx
    bottom = faces[face, y1, x0] * (1 - fx) + faces[face, y1, x1] * fx
    return top * (1 - fy) + bottom * fy


def dir_to_equirect_uv(dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) in [0, 1] of directions (..., 3); v = 0 is the top row (straight up)."""
    d = np.asarray(dirs, dtype=np.float64)
    u = 0.5 + np.arctan2(d[..., 2], d[..., 0]) / (2.0 * np.pi)
    v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / np.pi
    return u, v


def equirect_directions(height: int, width: int) -> np.ndarray:
    """(height, width, 3) directions through the pixel centres of a panorama."""
    v = (np.arange(height) + 0.5) / height
    u = (np.arange(width) + 0.5) / width
    theta = v[:, None] * np.pi  # from +Y
    phi = (u[None, :] - 0.5) * 2.0 * np.pi  # atan2(z, x)
    st = np.sin(theta)
    return np.stack(np.broadcast_arrays(st * np.cos(phi), np.cos(theta), st * np.sin(phi)), -1)


def sample_equirect(pano: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Bilinear lookup of a panorama (H, W, C): wraps around in u, clamps at the poles."""
    h, w = pano.shape[:2]
    u, v = dir_to_equirect_uv(dirs)
    # Float32 weights, like the panorama, and gathers from its flat rows: float64 products with
    # every gathered texel and 2-D fancy indexing were most of a cube's resampling time.
    x = (u * w - 0.5).astype(np.float32)
    y = np.clip(v * h - 0.5, 0.0, h - 1.0).astype(np.float32)
    xf = np.floor(x)
    yf = np.minimum(np.floor(y), np.float32(max(h - 2, 0)))
    fx = (x - xf)[..., None]
    fy = (y - yf)[..., None]
    x0 = xf.astype(np.intp) % w
    x1 = (x0 + 1) % w
    y0 = yf.astype(np.intp)
    y1 = np.minimum(y0 + 1, h - 1)
    rows = pano.reshape(h * w, -1)
    top = rows.take(y0 * w + x0, axis=0) * (1 - fx) + rows.take(y0 * w + x1, axis=0) * fx
    bottom = rows.take(y1 * w + x0, axis=0) * (1 - fx) + rows.take(y1 * w + x1, axis=0) * fx
    return top * (1 - fy) + bottom * fy


def equirect_to_cube(pano: np.ndarray, size: int, supersample: int | None = None) -> np.ndarray:
    """Resample a panorama (H, W, C) into faces (6, size, size, C) float32.

    Each texel averages supersample^2 bilinear lookups on a regular sub-grid, so a panorama
    finer than the cube is area-filtered instead of point-sampled (which would alias). The
    default picks enough sub-samples to cover the panorama's pixels (a face spans W/4 columns).
    """
    pano = np.asarray(pano, dtype=np.float32)
    if supersample is None:
        supersample = int(np.clip(np.ceil(pano.shape[1] / 4 / size), 1, 4))
    k = supersample
    sub = ((np.arange(size * k) + 0.5) / (size * k)) * 2.0 - 1.0
    b, a = np.meshgrid(sub, sub, indexing="ij")
    out = np.empty((6, size, size, pano.shape[2]), np.float32)
    for f in range(6):
        dirs = face_uv_to_dir(f, a, b)
        vals = sample_equirect(pano, dirs / np.linalg.norm(dirs, axis=-1, keepdims=True))
        out[f] = vals.reshape(size, k, size, k, -1).mean(axis=(1, 3))
    return out


def downsample(faces: np.ndarray) -> np.ndarray:
    """One box-filtered mip: (6, n, n, C) -> (6, n/2, n/2, C). Faces stay independent, as in GL."""
    s, n = faces.shape[0], faces.shape[1]
    return faces.reshape(s, n // 2, 2, n // 2, 2, -1).mean(axis=(2, 4))


def mip_chain(faces: np.ndarray, levels: int | None = None) -> list[np.ndarray]:
    """[faces, half, quarter, ...] down to 1x1 (or `levels` entries); size must be a power of 2."""
    n = faces.shape[1]
    if n & (n - 1):
        raise ValueError(f"cube face size {n} is not a power of two")
    chain = [faces]
    full = int(np.log2(n)) + 1
    for _ in range((levels or full) - 1):
        chain.append(downsample(chain[-1]))
    return chain


# A panorama's size is checked from its header before it is decoded (a few bytes can claim
# any size): 16384 px wide, 1 GiB decoded (an 8k RGBA float HDRI is 512 MiB).
MAX_PANORAMA_SIDE = 16384
MAX_PANORAMA_BYTES = 1 << 30


def read_panorama(path: Path | str) -> np.ndarray:
    """An equirectangular HDR/EXR as float32 (H, W, 3) linear RGB, through OpenImageIO."""
    try:
        pixels = read_float_image(
            path, "panorama", max_bytes=MAX_PANORAMA_BYTES, max_side=MAX_PANORAMA_SIDE
        )
    except ImageReadError as exc:
        raise BakeError(exc.path, exc.problem) from None
    h, w = pixels.shape[:2]
    if w != 2 * h:
        raise BakeError(path, f"not an equirectangular panorama: {w}x{h} is not 2:1")
    pixels = pixels.reshape(h, w, -1)
    if pixels.shape[2] == 1:
        pixels = np.repeat(pixels, 3, axis=2)
    pixels = np.ascontiguousarray(pixels[:, :, :3], dtype=np.float32)
    if not np.all(np.isfinite(pixels)):
        raise BakeError(path, "panorama holds NaN or infinite values")
    log.debug("read %s: %dx%d", path, w, h)  # the step that reads it has the summary line
    return pixels
