"""The baked lamp distance cubes on the GPU and the uniforms of runtime/shaders/lamp_shadow.glsl.

bake/steps/shadow.py lists one cube per lamp under the shadow step's "lamps" (bake/lamp_cubes.py
documents the layout). Lamps are matched to the scene's by name; a lamp without a cube, or a set
baked before lamps had cubes, lights unshadowed. All cubes go into one 2D texture array, six
layers a lamp in the cube-face order, which runtime/shaders/cube_face.glsl samples as a cube:
one sampler and one texture unit however many lamps there are. With the fast paths on, a
second, coarse array (cube_bounds) gives the shader exact early-outs: a receiver nearer than
every distance its search taps can read is lit, one whose filter taps can only read nearer
distances is dark.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import moderngl
import numpy as np

from .bakeset import BakedSet, BakedSetError
from .contract import ShadowData
from .glsl import set_uniform, write_uniform_array
from .shadow_map import poisson_disk, read_depth_exr

log = logging.getLogger(__name__)

UNIT = 10  # above the PBR, IBL, sun shadow (8) and emissive (9) units
BOUNDS_UNIT = 20  # above the sun shadow's depth bounds (runtime/shadow_map.py)
MAX_LAMPS = 8  # runtime/shaders/lamp_shadow.glsl LAMP_SHADOW_MAX
FILTER_TAPS = 16  # runtime/shaders/lamp_shadow.glsl LAMP_FILTER_TAPS
MAX_ANGLE = 0.35  # runtime/shaders/lamp_shadow.glsl LAMP_MAX_ANGLE
# Filter angles (radians) cube_bounds gives the farthest distance within; the shader's
# LAMP_UMBRA_ANGLES. A lamp behind its shade filters over ~R / 0.12 m = 0.25 rad.
UMBRA_ANGLES = (0.15, 0.25, MAX_ANGLE)
BOUNDS_SIZE = 32  # bounds texels per cube face side
BOUNDS_TILE = 16  # cube texels a side of the tiles the bounds are gathered from
_NOTHING = 1.0e4  # metres, as bake/lamp_cubes.py EMPTY


@dataclass
class LampShadows:
    faces: moderngl.TextureArray  # (n, n, 6 * cubes); one "nothing here" texel when none
    layer: list[int]  # MAX_LAMPS: first layer of each lamp's cube, -1 where it has none
    radius: list[float]
    texel_angle: float
    # MAX_LAMPS: metres beyond which lamp i's cube shadows everything (runtime/culling.py);
    # infinity for a lamp without a cube or one that sees nothing in some direction.
    reach: list[float] = field(default_factory=lambda: [np.inf] * MAX_LAMPS)
    # (BOUNDS_SIZE, BOUNDS_SIZE, 6 * cubes) RGBA32F: cube_bounds of each cube; None: no fast
    # path.
    bounds: moderngl.TextureArray | None = None

    def release(self) -> None:
        self.faces.release()
        if self.bounds is not None:
            self.bounds.release()


def _faces(ctx: moderngl.Context, faces: np.ndarray) -> moderngl.TextureArray:
    """(layers, n, n[, c]) float32 rows in OpenGL order -> an R32F (c channels) array, nearest,
    clamped."""
    layers, n = faces.shape[0], faces.shape[1]
    components = faces.shape[3] if faces.ndim == 4 else 1
    data = np.ascontiguousarray(faces, np.float32).tobytes()
    tex = ctx.texture_array((n, n, layers), components, data, dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    tex.repeat_x = tex.repeat_y = False
    return tex


def load_lamp_shadows(ctx: moderngl.Context, bakeset: BakedSet, lamps: list) -> LampShadows:
    entries = bakeset.read(ShadowData).lamps if bakeset.has_step(ShadowData.STEP) else ()
    by_name = {e.name: e for e in entries}
    cubes: list[np.ndarray] = []
    layer, radius = [-1] * MAX_LAMPS, [0.0] * MAX_LAMPS
    for i, lamp in enumerate(lamps[:MAX_LAMPS]):
        entry = by_name.get(lamp.name)
        if entry is None:
            log.info("lamp %s has no baked shadow cube: it lights unshadowed", lamp.name)
            continue
        path = bakeset.path(entry.map)
        n = entry.size
        # read_depth_exr flips rows to OpenGL order; the cube file is stored unflipped.
        stacked = read_depth_exr(path)[::-1]
        if stacked.shape != (6 * n, n):
            raise BakedSetError(path, f"lamp cube is {stacked.shape}, manifest says 6x{n}x{n}")
        if cubes and cubes[0].shape != stacked.shape:
            raise BakedSetError(path, f"lamp cube is {n}², the first lamp's {cubes[0].shape[1]}²")
        layer[i], radius[i] = 6 * len(cubes), entry.radius
        cubes.append(stacked)
    if not cubes:
        return LampShadows(_faces(ctx, np.full((1, 1, 1), _NOTHING, np.float32)), layer, radius, 0)
    n = cubes[0].shape[1]
    reach = [np.inf] * MAX_LAMPS
    for i in range(MAX_LAMPS):
        if layer[i] >= 0:
            reach[i] = cube_reach(cubes[layer[i] // 6], 2 / n)
    faces = _faces(ctx, np.concatenate(cubes).reshape(-1, n, n))
    bounds = None
    if n % BOUNDS_SIZE == 0 and n % BOUNDS_TILE == 0:
        per_cube = [cube_bounds(c.reshape(6, n, n), BOUNDS_SIZE, BOUNDS_TILE) for c in cubes]
        bounds = _faces(ctx, np.concatenate(per_cube))
    return LampShadows(faces, layer, radius, 2 / n, reach, bounds)


def _face_directions(s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(6, *s.shape, 3) unit directions at face coordinates (s, t) in [0, 1] of each face, the
    inverse of runtime/shaders/cube_face.glsl's rule (OpenGL 4.5 table 8.19). The bake has
    its own (bake/ibl/cubemap.py face_uv_to_dir): the runtime does not import the bake."""
    sc, tc = 2.0 * s - 1.0, 2.0 * t - 1.0
    one = np.ones_like(sc)
    faces = [
        (one, -tc, -sc),  # +X
        (-one, -tc, sc),  # -X
        (sc, one, tc),  # +Y
        (sc, -one, -tc),  # -Y
        (sc, -tc, one),  # +Z
        (-sc, -tc, -one),  # -Z
    ]
    d = np.stack([np.stack(f, axis=-1) for f in faces])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _regions(n: int, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Centre directions (6 * cells², 3) of a cells x cells grid on each face of an n² cube, and
    each cell's angular radius: the largest angle from its centre to its corners (a cell is
    convex and a cone's cross-section with the face plane is too, so its corners bound it)."""
    edges = np.arange(cells + 1) / cells
    mid = (np.arange(cells) + 0.5) / cells
    t, s = np.meshgrid(mid, mid, indexing="ij")
    centre = _face_directions(s, t).reshape(-1, 3)
    radius = np.zeros(len(centre))
    for dj in (0, 1):
        for di in (0, 1):
            tc, sc = np.meshgrid(edges[dj : cells + dj], edges[di : cells + di], indexing="ij")
            corner = _face_directions(sc, tc).reshape(-1, 3)
            cos = np.clip(np.sum(centre * corner, axis=1), -1.0, 1.0)
            radius = np.maximum(radius, np.arccos(cos))
    return centre, radius


def cube_bounds(cube: np.ndarray, cells: int, tile: int = 8) -> np.ndarray:
    """(6, cells, cells, 4) float32: for each bounds cell, the least distance stored in
    any texel a lamp_visibility search tap (lamp_shadow.glsl) can read for a receiver whose lamp
    direction lies in the cell, then the greatest within each of UMBRA_ANGLES of it.

    A tap looks along dir + T o.x + B o.y with |o| <= an angle a (MAX_ANGLE for the search, the
    filter angle for the filter), so within atan(a) of dir; dir lies within the cell's radius
    of its centre, and the texel the tap reads lies in a tile of `tile`² texels within the
    largest tile radius of its centre. A tile enters a cell's bounds for an angle when the
    angle between the centres is at most the sum of the three (conservative, so the shader's
    early-outs are exact): one cosine threshold per cell and angle.
    """
    n = cube.shape[1]
    tile = min(tile, n)
    if n % tile or n % cells:
        raise ValueError(f"cube faces of {n}² do not split into {cells}² cells of {tile}² tiles")
    k = n // tile
    tiles = cube.reshape(6, k, tile, k, tile)
    lo, hi = tiles.min(axis=(2, 4)).reshape(-1), tiles.max(axis=(2, 4)).reshape(-1)
    tile_dir, tile_radius = _regions(n, k)
    cell_dir, cell_radius = _regions(n, cells)
    tile_dir32, cell_dir32 = tile_dir.astype(np.float32), cell_dir.astype(np.float32)

    def min_cos(angle: float) -> np.ndarray:  # 1e-4: a margin for the shader's rounding
        reach = cell_radius + np.arctan(angle) + 1e-4 + tile_radius.max()
        # less 1e-6: the float32 dot products below err by less
        return np.cos(np.minimum(reach, np.pi)) - 1e-6

    search = min_cos(MAX_ANGLE)
    umbra = [min_cos(a) for a in UMBRA_ANGLES]
    out = np.empty((len(cell_dir), 1 + len(UMBRA_ANGLES)), np.float32)
    for start in range(0, len(cell_dir), 64):
        rows = slice(start, start + 64)
        cos = cell_dir32[rows] @ tile_dir32.T
        out[rows, 0] = np.where(cos >= search[rows, None], lo[None, :], np.inf).min(axis=1)
        for level, threshold in enumerate(umbra, start=1):
            near = cos >= threshold[rows, None]
            out[rows, level] = np.where(near, hi[None, :], -np.inf).max(axis=1)
    return out.reshape(6, cells, cells, out.shape[1])


def cube_reach(cube: np.ndarray, texel_angle: float) -> float:
    """Distance beyond which lamp_visibility (lamp_shadow.glsl) is 0 for every point.

    Every tap reads at most the cube's farthest distance s_max; a point at distance r is
    compared with ref >= r (1 - 3.5 texel_angle) - 0.002 (its normal offset of 1.5 texels and
    bias of 2 texels + 2 mm), so once ref > s_max its centre tap finds a blocker and no filter
    tap is lit. A cube that sees nothing in some direction (EMPTY) reaches everywhere.
    """
    far = float(np.max(cube))
    if not np.isfinite(far) or far >= 0.5 * _NOTHING or 4.0 * texel_angle >= 1.0:
        return float("inf")
    return (far + 0.01) / (1.0 - 4.0 * texel_angle)


def bind_lamp_shadows(
    program: moderngl.Program, shadows: LampShadows, enabled: bool, fast_paths: bool = True
) -> None:
    if program.get("u_lamp_layer", None) is None:
        return
    shadows.faces.use(UNIT)
    set_uniform(program, "u_lamp_shadows", UNIT)  # (a program may read only the bounds)
    layer = [first if enabled else -1 for first in shadows.layer]
    write_uniform_array(program, "u_lamp_layer", layer, "i4")
    write_uniform_array(program, "u_lamp_radius", shadows.radius, "f4")
    set_uniform(program, "u_lamp_texel_angle", shadows.texel_angle)
    write_uniform_array(program, "u_lamp_poisson", poisson_disk()[:FILTER_TAPS], "f4")
    set_uniform(program, "u_lamp_bounds_on", shadows.bounds is not None and fast_paths)
    # Some array bound either way: a sampler left on unit 0 (a 2D texture) fails every draw.
    (shadows.bounds or shadows.faces).use(BOUNDS_UNIT)
    set_uniform(program, "u_lamp_bounds", BOUNDS_UNIT)
