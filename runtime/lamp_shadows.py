"""The baked lamp distance cubes on the GPU and the uniforms of runtime/shaders/lamp_shadow.glsl.

bake/steps/shadow.py lists one cube per lamp under the shadow step's "lamps" (bake/lamp_cubes.py
documents the layout). Lamps are matched to the scene's by name; a lamp without a cube, or a set
baked before lamps had cubes, lights unshadowed. Every sampler of the array gets its own unit
and a texture (a 1x1 "nothing here" cube where a lamp has none), as GL requires.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import moderngl
import numpy as np

from .bakeset import BakedSet, BakedSetError
from .contract import ShadowData
from .shadow_map import poisson_disk, read_depth_exr

log = logging.getLogger(__name__)

FIRST_UNIT = 10  # above the PBR, IBL, sun shadow (8) and emissive (9) units
MAX_LAMPS = 8  # runtime/shaders/lamp_shadow.glsl LAMP_SHADOW_MAX
FILTER_TAPS = 16  # runtime/shaders/lamp_shadow.glsl LAMP_FILTER_TAPS
_NOTHING = 1.0e4  # metres, as bake/lamp_cubes.py EMPTY


@dataclass
class LampShadows:
    cubes: list[moderngl.TextureCube]  # MAX_LAMPS, unused slots hold the 1x1 empty cube
    shadowed: list[bool]
    radius: list[float]
    texel_angle: float

    def release(self) -> None:
        for cube in set(self.cubes):
            cube.release()


def _cube(ctx: moderngl.Context, faces: np.ndarray) -> moderngl.TextureCube:
    n = faces.shape[1]
    tex = ctx.texture_cube((n, n), 1, np.ascontiguousarray(faces, np.float32).tobytes(), dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return tex


def load_lamp_shadows(ctx: moderngl.Context, bakeset: BakedSet, lamps: list) -> LampShadows:
    entries = bakeset.read(ShadowData).lamps if bakeset.has_step(ShadowData.STEP) else ()
    by_name = {e.name: e for e in entries}
    empty = _cube(ctx, np.full((6, 1, 1), _NOTHING, np.float32))
    cubes, shadowed, radius = [empty] * MAX_LAMPS, [False] * MAX_LAMPS, [0.0] * MAX_LAMPS
    texel_angle = 0.0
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
        cubes[i] = _cube(ctx, stacked.reshape(6, n, n))
        shadowed[i], radius[i] = True, entry.radius
        texel_angle = 2.0 / n
    return LampShadows(cubes, shadowed, radius, texel_angle)


def bind_lamp_shadows(program: moderngl.Program, shadows: LampShadows, enabled: bool) -> None:
    if program.get("u_lamp_shadowed", None) is None:
        return
    for i, cube in enumerate(shadows.cubes):
        cube.use(FIRST_UNIT + i)
    program["u_lamp_shadow"].write(np.arange(FIRST_UNIT, FIRST_UNIT + MAX_LAMPS, dtype="i4"))
    on = [bool(s and enabled) for s in shadows.shadowed]
    program["u_lamp_shadowed"].write(np.array(on, "i4").tobytes())
    program["u_lamp_radius"].write(np.array(shadows.radius, "f4").tobytes())
    program["u_lamp_texel_angle"] = shadows.texel_angle
    program["u_lamp_poisson"].write(poisson_disk()[:FILTER_TAPS].tobytes())
