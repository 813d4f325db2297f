"""Exposure, tone mapping and sRGB encoding of the HDR frame (runtime/shaders/post.glsl)."""

from __future__ import annotations

from collections.abc import Callable

import moderngl

from ..debug_views import output_mode
from ..frame import Frame
from ..glsl import ProgramCache


class PostPass:
    name = "post"

    def __init__(
        self, ctx: moderngl.Context, programs: ProgramCache, hdr: Callable[[], moderngl.Texture]
    ) -> None:
        self.ctx, self.hdr = ctx, hdr  # hdr: the current HDR colour (it changes on resize)
        self.program = programs.program("post.glsl", "post.glsl")
        self.vao = ctx.vertex_array(self.program, [])

    def prepare(self, frame: Frame) -> None:
        pass

    def release(self) -> None:
        self.vao.release()

    def draw(self, frame: Frame) -> None:
        """Into the bound framebuffer (the output)."""
        self.hdr().use(0)
        self.program["u_hdr"] = 0
        self.program["u_exposure"] = 2.0**frame.settings.exposure
        self.program["u_output"] = output_mode(frame.settings.debug_view)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        self.vao.render(moderngl.TRIANGLES, vertices=3)
