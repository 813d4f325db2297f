"""The gallery's image textures, drawn with numpy (seeded) and packed into the .blend.

Each image has a shape an eye checks at once, so a flipped or rotated bake is plain to see:
the painting has its sky on top and its red sun in the upper right; the terrazzo floor has
coloured chips in grey; the plinth's normal map is a grid of round studs (tangent space).
"""

from __future__ import annotations

import bpy
import numpy as np


def _pack(name: str, rgb: np.ndarray, non_color: bool = False) -> bpy.types.Image:
    """An (h, w, 3) image in 0..1, row 0 on top, as a packed PNG image datablock."""
    h, w, _ = rgb.shape
    img = bpy.data.images.new(name, w, h, alpha=False, float_buffer=False)
    if non_color:
        img.colorspace_settings.name = "Non-Color"
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = np.clip(rgb, 0.0, 1.0)
    img.pixels.foreach_set(rgba[::-1].ravel())  # Blender's rows start at the bottom
    img.file_format = "PNG"
    img.pack()
    return img


def painting(width: int = 256, height: int = 192) -> bpy.types.Image:
    """A seascape: sky gradient above a horizon at 55 % height, darker sea bands below, a red
    sun in the upper right. Colours are sRGB-encoded display values."""
    y, x = np.mgrid[0:height, 0:width] / np.array([height, width])[:, None, None]
    horizon = 0.55
    sky = np.stack([0.55 + 0.35 * y, 0.70 + 0.2 * y, 0.92 - 0.1 * y], -1)
    sea = np.stack([0.05 + 0.1 * (1 - y), 0.22 + 0.1 * (1 - y), 0.35 + 0.05 * y], -1)
    sea *= 1.0 + 0.12 * np.sin(80.0 * y)[..., None]  # wave bands
    img = np.where((y < horizon)[..., None], sky, sea)
    sun = (x - 0.78) ** 2 + ((y - 0.22) * height / width) ** 2 < 0.08**2
    img[sun] = (0.85, 0.12, 0.08)
    return _pack("Painting_Seascape", img**2.2)  # sRGB-ish values to linear for Blender


def terrazzo(size: int = 256, seed: int = 7) -> bpy.types.Image:
    rng = np.random.default_rng(seed)
    img = np.full((size, size, 3), 0.55) + rng.normal(0.0, 0.015, (size, size, 1))
    palette = np.array(
        [(0.80, 0.78, 0.72), (0.25, 0.24, 0.23), (0.62, 0.30, 0.22), (0.9, 0.9, 0.88)]
    )
    yy, xx = np.mgrid[0:size, 0:size]
    for _ in range(260):
        cx, cy = rng.uniform(0, size, 2)
        r = rng.uniform(1.5, 5.0)
        # Wrapped distance, so the tile repeats without a seam.
        dx = (xx - cx + size / 2) % size - size / 2
        dy = (yy - cy + size / 2) % size - size / 2
        img[dx * dx + dy * dy < r * r] = palette[rng.integers(len(palette))]
    return _pack("Terrazzo", img**2.2)


def stud_normals(size: int = 128, studs: int = 8) -> bpy.types.Image:
    """Tangent-space normal map of a grid of dome-shaped studs (slopes growing toward each
    stud's rim), normal = normalize(-dh/du, -dh/dv, 1), packed as 0.5 + n / 2."""
    v, u = (np.mgrid[0:size, 0:size] + 0.5) / size * studs
    fu, fv = u % 1.0 - 0.5, v % 1.0 - 0.5
    r2 = (fu * fu + fv * fv) / 0.35**2
    inside = r2 < 1.0
    slope = 0.6
    h_u = np.where(inside, -fu / np.sqrt(np.clip(1.0 - r2, 1e-3, None)), 0.0) * slope
    h_v = np.where(inside, -fv / np.sqrt(np.clip(1.0 - r2, 1e-3, None)), 0.0) * slope
    # Image rows run downward while tangent-space +v (bitangent) points up the texture.
    n = np.stack([-h_u, h_v, np.ones_like(h_u)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return _pack("Plinth_Studs_Normal", 0.5 + 0.5 * n, non_color=True)
