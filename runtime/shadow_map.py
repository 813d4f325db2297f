"""The baked sun shadow map on the GPU and the uniforms of runtime/shaders/shadow.glsl.

`load_shadow_map` reads shadow/sun_depth.exr and the light data that bake/steps/shadow.py put in
the manifest; `bind_sun_shadow` sets a program's shadow uniforms from that and the viewer's
Settings each draw. A baked set without a "shadow" step gives no ShadowMap, and the program is
told mode 0, where sun_shadow() returns 1.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import moderngl
import numpy as np
from scipy.ndimage import maximum_filter, minimum_filter
from scipy.stats import qmc

from .bakeset import BakedSet
from .contract import ShadowData
from .frame import SHADOW_MODES, Settings
from .gl import upload_texture_2d
from .glsl import set_uniform
from .image_files import read_exr
from .mathutil import gl_bytes
from .shadow_planes import plane_bounds

log = logging.getLogger(__name__)

SHADOW_TEXTURE_UNIT = 8  # above the PBR material units (0-3) and IBL's
MAX_TAPS = 64  # runtime/shaders/shadow.glsl SHADOW_MAX_TAPS
MAX_RADIUS_TEXELS = 24.0
BOUNDS_UNIT = 19  # above the lightmap's (runtime/lightmap.py)
BOUNDS_TILE = 8  # texels a side of one depth-bounds tile (runtime/shaders/shadow.glsl)
PLANES_UNIT = 27  # above the G-buffer's (runtime/gbuffer.py: 21..26)
MODES = {name: index for index, name in enumerate(SHADOW_MODES)}
# NDC [-1, 1]^3 -> [0, 1]^3: texture coordinates and window depth (glDepthRange 0..1).
_NDC_TO_TEXTURE = np.array(
    [[0.5, 0, 0, 0.5], [0, 0.5, 0, 0.5], [0, 0, 0.5, 0.5], [0, 0, 0, 1.0]], np.float64
)


@cache
def poisson_disk(count: int = MAX_TAPS, seed: int = 7) -> np.ndarray:
    """(count, 2) points in the unit disk, Poisson-disk distributed (scipy's Bridson sampler),
    in farthest-point order so that every prefix (the kernel at fewer taps) is well spread."""
    radius = np.sqrt(np.pi / count)  # too sparse at first; shrunk until the disk holds `count`
    while True:
        sampler = qmc.PoissonDisk(2, radius=radius, l_bounds=[-1, -1], u_bounds=[1, 1], rng=seed)
        pts = sampler.fill_space()
        pts = pts[np.einsum("ij,ij->i", pts, pts) <= 1.0]
        if len(pts) >= count:
            break
        radius *= 0.9
    order = [int(np.argmin(np.einsum("ij,ij->i", pts, pts)))]  # start nearest the centre
    dist = np.linalg.norm(pts - pts[order[0]], axis=1)
    for _ in range(count - 1):
        order.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(pts - pts[order[-1]], axis=1))
    chosen = pts[order]
    return (chosen / np.max(np.linalg.norm(chosen, axis=1))).astype(np.float32)


def read_depth_exr(path, size: tuple[int, int] | None = None) -> np.ndarray:
    """(h, w) float32 depth, row 0 at v = 0 (OpenGL order; the file stores the top row first).

    `size` (width, height) from the manifest is checked against the header before decoding."""
    pixels = read_exr(Path(path), "shadow map", size)
    return np.ascontiguousarray(pixels[::-1, :, 0])


@dataclass
class ShadowMap:
    texture: moderngl.Texture
    matrix: np.ndarray  # world -> (u, v, depth) in [0, 1]
    plane_matrix: np.ndarray  # inverse transpose of matrix[:3, :3]
    texel_size: float  # metres
    extent: tuple[float, float]  # metres the map spans in u and v
    depth_range: float  # metres
    bias: tuple[float, float, float]  # constant, slope, normal offset (texels)
    pcf_radius: float  # texels
    sun_angle: float  # angular diameter, radians
    # RGBA32F, a texel per BOUNDS_TILE^2 tile: (min, max) stored depth within reach of a PCF
    # kernel (RG) and of PCSS's largest search (BA) around any point of the tile.
    bounds: moderngl.Texture | None = None
    # RGBA32F, the same tiles, PCF's reach then PCSS's side by side: runtime/shadow_planes.py.
    planes: moderngl.Texture | None = None

    @classmethod
    def from_data(
        cls, ctx: moderngl.Context, data: ShadowData, depth: np.ndarray, path: Path | str = ""
    ) -> ShadowMap:
        h, w = depth.shape

        def finish(texture: moderngl.Texture) -> None:
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            texture.repeat_x = texture.repeat_y = False

        pixels = np.ascontiguousarray(depth, np.float32).tobytes()
        where = path or data.map
        texture = upload_texture_2d(ctx, where, (w, h), 1, pixels, finish, dtype="f4")
        matrix = _NDC_TO_TEXTURE @ np.asarray(data.view_proj, np.float64)
        b = data.bias
        texel_uv = min(data.extent[0] / w, data.extent[1] / h)  # metres, the finer axis
        reach = [r * data.texel_size / texel_uv for r in (data.pcf_radius, MAX_RADIUS_TEXELS)]
        bounds = depth_bounds(depth, BOUNDS_TILE, reach)
        bounds_texture = planes_texture = None
        if bounds is not None:
            bounds_texture = _tile_texture(ctx, bounds)
            planes_texture = _tile_texture(ctx, plane_bounds(depth, BOUNDS_TILE, reach))
        return cls(
            texture=texture,
            matrix=matrix,
            plane_matrix=np.linalg.inv(matrix[:3, :3]).T,
            texel_size=data.texel_size,
            extent=data.extent,
            depth_range=data.depth_range,
            bias=(b.constant, b.slope, b.normal_offset),
            pcf_radius=data.pcf_radius,
            sun_angle=data.sun_angle,
            bounds=bounds_texture,
            planes=planes_texture,
        )

    def release(self) -> None:
        self.texture.release()
        for texture in (self.bounds, self.planes):
            if texture is not None:
                texture.release()


def _tile_texture(ctx: moderngl.Context, rows: np.ndarray) -> moderngl.Texture:
    """(h, w, 4) float32 per-tile data as an RGBA32F texture read with texelFetch."""
    h, w = rows.shape[:2]
    texture = ctx.texture((w, h), 4, np.ascontiguousarray(rows, np.float32).tobytes(), dtype="f4")
    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return texture


def depth_bounds(depth: np.ndarray, tile: int, reach_texels: list[float]) -> np.ndarray | None:
    """(h / tile, w / tile, 2 * len(reach)) float32: for each tile and each reach r (texels),
    the min and max stored depth over every texel a tap within r texels of a point in the tile
    can gather (r plus the 2x2 gather, rounded up to whole tiles; the map clamps at its edges,
    which the "nearest" border repeats). None when the map is not a whole number of tiles."""
    h, w = depth.shape
    if h % tile or w % tile:
        return None
    tiles = depth.reshape(h // tile, tile, w // tile, tile)
    lo, hi = tiles.min(axis=(1, 3)), tiles.max(axis=(1, 3))
    out = []
    for r in reach_texels:
        k = int(np.ceil((r + 1.5) / tile))  # tiles each side that the footprint can touch
        out += [minimum_filter(lo, 2 * k + 1, mode="nearest")]
        out += [maximum_filter(hi, 2 * k + 1, mode="nearest")]
    return np.ascontiguousarray(np.stack(out, axis=-1), np.float32)


def load_shadow_map(ctx: moderngl.Context, bakeset: BakedSet) -> ShadowMap | None:
    """The baked shadow map, or None when the set has no "shadow" step (shadows off)."""
    if not bakeset.has_step(ShadowData.STEP):
        log.info("baked set %s has no shadow step: sun shadows off", bakeset.name)
        return None
    data = bakeset.read(ShadowData)  # size: two integers, checked when the set was opened
    path = bakeset.path(data.map)
    depth = read_depth_exr(path, data.size)
    return ShadowMap.from_data(ctx, data, depth, path)


def sun_shadow_mode(shadow: ShadowMap | None, settings: Settings) -> int:
    """shadow.glsl's filter for `settings` (0 off, 1 PCF, 2 PCSS); 0 without a map."""
    mode = MODES.get(settings.shadows)
    if mode is None:
        raise ValueError(
            f"Settings.shadows must be one of {', '.join(MODES)}, not {settings.shadows!r}"
        )
    return 0 if shadow is None else mode


def bind_sun_shadow(
    program: moderngl.Program,
    shadow: ShadowMap | None,
    settings: Settings,
    unit: int = SHADOW_TEXTURE_UNIT,
) -> None:
    """Bind the map on `unit` and set every u_shadow_* uniform for one draw (a program
    compiled for one filter, SUN_SHADOW_MODE, has no u_shadow_mode)."""
    mode = sun_shadow_mode(shadow, settings)
    set_uniform(program, "u_shadow_mode", mode)
    if mode == 0:
        return
    shadow.texture.use(unit)
    taps = int(np.clip(settings.shadow_kernel, 1, MAX_TAPS))
    set_uniform(program, "u_shadow_map", unit)
    set_uniform(program, "u_shadow_matrix", gl_bytes(shadow.matrix))
    set_uniform(program, "u_shadow_plane_matrix", gl_bytes(shadow.plane_matrix))
    set_uniform(program, "u_shadow_taps", taps)
    set_uniform(program, "u_shadow_poisson", poisson_disk().tobytes())
    set_uniform(program, "u_shadow_texel", shadow.texel_size)
    set_uniform(program, "u_shadow_extent", shadow.extent)
    set_uniform(program, "u_shadow_depth_range", shadow.depth_range)
    set_uniform(program, "u_shadow_bias", shadow.bias)
    set_uniform(program, "u_shadow_pcf_radius", shadow.pcf_radius)
    set_uniform(program, "u_shadow_tan_half_angle", float(np.tan(0.5 * shadow.sun_angle)))
    set_uniform(program, "u_shadow_max_radius", MAX_RADIUS_TEXELS)
    use_bounds = shadow.bounds is not None and settings.fast_paths
    set_uniform(program, "u_shadow_bounds_on", use_bounds)
    if use_bounds:
        shadow.bounds.use(BOUNDS_UNIT)
        set_uniform(program, "u_shadow_bounds", BOUNDS_UNIT)
        set_uniform(program, "u_shadow_bounds_tile", BOUNDS_TILE)
        shadow.planes.use(PLANES_UNIT)
        set_uniform(program, "u_shadow_planes", PLANES_UNIT)
