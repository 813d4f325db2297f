"""The baked lamp distance cubes on the GPU and the uniforms of runtime/shaders/lamp_shadow.glsl.

bake/steps/shadow.py lists one cube per lamp under the shadow step's "lamps" (bake/lamp_cubes.py
documents the layout). Lamps are matched to the scene's by name; a lamp without a cube, or a set
baked before lamps had cubes, lights unshadowed. All cubes go into one 2D texture array, six
layers a lamp in the cube-face order, which runtime/shaders/cube_face.glsl samples as a cube:
one sampler and one texture unit however many lamps there are.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import moderngl
import numpy as np

from .bakeset import BakedSet, BakedSetError
from .contract import ShadowData
from .shadow_map import poisson_disk, read_depth_exr

log = logging.getLogger(__name__)

UNIT = 10  # above the PBR, IBL, sun shadow (8) and emissive (9) units
MAX_LAMPS = 8  # runtime/shaders/lamp_shadow.glsl LAMP_SHADOW_MAX
FILTER_TAPS = 16  # runtime/shaders/lamp_shadow.glsl LAMP_FILTER_TAPS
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

    def release(self) -> None:
        self.faces.release()


def _faces(ctx: moderngl.Context, faces: np.ndarray) -> moderngl.TextureArray:
    """(layers, n, n) float32 rows in OpenGL order -> an R32F array, nearest, clamped."""
    layers, n = faces.shape[0], faces.shape[1]
    data = np.ascontiguousarray(faces, np.float32).tobytes()
    tex = ctx.texture_array((n, n, layers), 1, data, dtype="f4")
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
    return LampShadows(faces, layer, radius, 2 / n, reach)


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


def bind_lamp_shadows(program: moderngl.Program, shadows: LampShadows, enabled: bool) -> None:
    if program.get("u_lamp_layer", None) is None:
        return
    shadows.faces.use(UNIT)
    program["u_lamp_shadows"] = UNIT
    layer = [first if enabled else -1 for first in shadows.layer]
    program["u_lamp_layer"].write(np.array(layer, "i4").tobytes())
    program["u_lamp_radius"].write(np.array(shadows.radius, "f4").tobytes())
    program["u_lamp_texel_angle"] = shadows.texel_angle
    program["u_lamp_poisson"].write(poisson_disk()[:FILTER_TAPS].tobytes())
