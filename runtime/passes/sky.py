"""The skybox from the baked sky cubemap, with the sun disc (runtime/shaders/sky.glsl)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..frame import Frame
from ..glsl import ProgramCache
from ..mathutil import gl_bytes
from ..scene import Sun


class SkyPass:
    name = "sky"

    def __init__(
        self,
        ctx: moderngl.Context,
        programs: ProgramCache,
        sky: moderngl.TextureCube | None,
        sun: Sun,
    ) -> None:
        """The baked sky cube (None: the pass draws nothing) and the sun whose disc it adds."""
        self.ctx, self.sky, self.sun = ctx, sky, sun
        self.program = programs.program("sky.glsl", "sky.glsl")
        self.vao = ctx.vertex_array(self.program, [])

    def prepare(self, frame: Frame) -> None:
        pass

    def release(self) -> None:
        self.vao.release()

    def draw(self, frame: Frame) -> None:
        sky = self.sky
        if sky is None or not frame.settings.sky:
            return
        p = self.program
        p["u_inv_view_proj"].write(gl_bytes(np.linalg.inv(frame.camera.view_proj)))
        p["u_camera_pos"] = tuple(frame.camera.position)
        p["u_sun_dir"] = tuple(self.sun.direction)
        p["u_sun_irradiance"] = tuple(self.sun.irradiance)
        p["u_sun_radius"] = self.sun.angle / 2
        p["u_clip_plane"] = tuple(frame.clip_plane)
        sky.use(0)
        p["u_sky"] = 0
        self.ctx.depth_func = "<="  # the sky sits exactly on the far plane
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.depth_func = "<"
