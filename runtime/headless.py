"""Headless rendering through EGL: a frame of the baked scene to an 8-bit sRGB image."""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from .bakeset import BakedSet
from .frame import Camera, Settings
from .gl import check_gl_error, create_headless_context
from .renderer import Renderer
from .scene import Scene


class OffscreenOutput:
    """An RGBA8 framebuffer that the post pass writes display values into."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]) -> None:
        self.size = size
        self.texture = ctx.texture(size, 4)
        self.fbo = ctx.framebuffer(color_attachments=[self.texture])

    def read(self) -> np.ndarray:
        """(h, w, 3) uint8, top row first."""
        w, h = self.size
        data = np.frombuffer(self.fbo.read(components=3, alignment=1), np.uint8)
        return data.reshape(h, w, 3)[::-1].copy()


@dataclass
class HeadlessView:
    """Everything a headless picture of a baked set needs: context, scene, renderer, output."""

    ctx: moderngl.Context
    scene: Scene
    renderer: Renderer
    output: OffscreenOutput


def open_view(
    bakeset: BakedSet, size: tuple[int, int], ctx: moderngl.Context | None = None
) -> HeadlessView:
    """The baked set on the GPU of `ctx` (default: a new EGL context), drawing at `size`."""
    ctx = ctx or create_headless_context()
    scene = Scene(ctx, bakeset)
    return HeadlessView(ctx, scene, Renderer(ctx, scene, size), OffscreenOutput(ctx, size))


def render_image(
    renderer: Renderer, output: OffscreenOutput, camera: Camera, settings: Settings, t: float = 0.0
) -> np.ndarray:
    renderer.render(renderer.frame(camera, t, settings), output.fbo)
    check_gl_error(renderer.ctx, "render")
    return output.read()
