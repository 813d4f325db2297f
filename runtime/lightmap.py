"""The baked lightmap (bake/steps/lightmap.py) as a float texture for runtime/shaders/pbr.glsl.

The lightmap holds E / pi per unit albedo of the diffuse light the runtime does not compute
(everything but direct sun and lamp light), sampled through a primitive's TEXCOORD_1. A set
baked without a lightmap step, or one whose step made no map, has none: every surface then takes
its diffuse indirect light from the probes' SH9. A lightmap the manifest lists but that is
missing, of the wrong size or not finite stops the viewer with one line naming the file.
"""

from __future__ import annotations

import logging

import moderngl
import numpy as np

from .bakeset import BakedSet, BakedSetError
from .contract import LightmapData
from .gl import upload_texture_2d
from .image_files import read_exr

log = logging.getLogger(__name__)

UNIT = 18  # above the lamp shadow cubes (runtime/lamp_shadows.py: 10..17)


def load_lightmap(ctx: moderngl.Context, bakeset: BakedSet) -> moderngl.Texture | None:
    if not bakeset.has_step(LightmapData.STEP):
        return None
    data = bakeset.read_any(LightmapData.STEP)
    if not isinstance(data, LightmapData):  # the step had no atlas to bake into
        return None
    path = bakeset.path(data.file)  # a listed file that is absent or altered raises here
    size = tuple(data.size)
    pixels = read_exr(path, "lightmap", size=size, channels=3)[:, :, :3]
    if (pixels < 0.0).any():
        raise BakedSetError(path, "lightmap holds negative light")
    # Top image row is TEXCOORD_1 v = 0 and GL samples t = 0 at the first row: upload as is.
    data_bytes = np.ascontiguousarray(pixels, np.float32).tobytes()

    def finish(tex: moderngl.Texture) -> None:
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)  # no mips: the fill covers one level
        tex.repeat_x = tex.repeat_y = False

    tex = upload_texture_2d(ctx, path, size, 3, data_bytes, finish, dtype="f4")
    log.debug("lightmap %s: %dx%d", data.file, *size)
    return tex
