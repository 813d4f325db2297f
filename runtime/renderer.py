"""One frame: the passes in order into an HDR target, then tone mapping to the output.

Order: clear -> opaque PBR -> sky (on the far plane) -> ocean (blended over the sky) ->
mirror (draws the others again, reflected) -> post.
The HDR target has a depth-stencil buffer (the mirror pass masks its reflection with stencil).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import moderngl
import numpy as np

from .contract import CameraPreset
from .frame import Camera, Frame, Settings
from .gl_raw import GL_CLIP_DISTANCE0, GL_STENCIL_BUFFER_BIT, RawGL
from .glsl import ProgramCache
from .mathutil import look_at, perspective
from .passes.mirror import MirrorPass
from .passes.ocean import OceanPass
from .passes.pbr import PbrPass
from .passes.post import PostPass
from .passes.sky import SkyPass
from .scene import Scene

log = logging.getLogger(__name__)


@dataclass
class Target:
    """The HDR colour + depth-stencil framebuffer a frame is drawn into."""

    fbo: moderngl.Framebuffer
    color: moderngl.Texture
    depth_stencil: int
    size: tuple[int, int]


def camera_from_preset(preset: CameraPreset, aspect: float) -> Camera:
    pos = np.asarray(preset.position, np.float64)
    forward = np.asarray(preset.forward, np.float64)
    view = look_at(pos, pos + forward, preset.up)
    near, far = max(0.05, preset.near), min(5000.0, max(preset.far, 2000))
    return Camera(pos, view, perspective(preset.yfov, aspect, near, far), near, far)


class Renderer:
    def __init__(self, ctx: moderngl.Context, scene: Scene, size: tuple[int, int]) -> None:
        self.ctx, self.scene = ctx, scene
        self.raw = RawGL(ctx)
        self.programs = ProgramCache(ctx)
        self.pbr = PbrPass(ctx, self.programs, scene)
        self.sky = SkyPass(ctx, self.programs, scene)
        has_ocean = scene.bakeset.has_step("ocean")
        self.ocean = OceanPass(ctx, self.programs, scene) if has_ocean else None
        self.post = PostPass(ctx, self.programs)
        self.mirror = MirrorPass(ctx, self.programs, scene, self)
        self.target = self._make_target(size)

    def _make_target(self, size: tuple[int, int]) -> Target:
        color = self.ctx.texture(size, 4, dtype="f2")
        color.filter = (moderngl.LINEAR, moderngl.LINEAR)
        fbo = self.ctx.framebuffer(color_attachments=[color])
        depth_stencil = self.raw.depth_stencil_renderbuffer(fbo, size)
        fbo.depth_mask = True  # moderngl does not know of the raw attachment; let it write depth
        return Target(fbo, color, depth_stencil, size)

    def resize(self, size: tuple[int, int]) -> None:
        if size != self.target.size:
            old, self.target = self.target, self._make_target(size)
            self.target.fbo.use()  # never release a bound framebuffer: GL then errs on the next
            old.fbo.release()
            old.color.release()
            self.raw.delete_renderbuffer(old.depth_stencil)

    def draw_scene(self, frame: Frame) -> None:
        """Everything but post: used for the main view and again by the mirror pass."""
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.front_face = "cw" if frame.mirrored else "ccw"
        self.pbr.draw(frame, skip_mirrors=frame.mirrored)  # one bounce: no mirror in the mirror
        self.ctx.front_face = "ccw"
        self.sky.draw(frame)
        if self.ocean is not None and frame.settings.ocean:
            self.ocean.draw(frame)  # blends over the sky, so it comes after it

    def render(self, frame: Frame, output: moderngl.Framebuffer) -> None:
        t = self.target
        if self.ocean is not None and frame.settings.ocean:
            self.ocean.apply(frame.settings)  # amplitude/choppiness: re-uploads h0 on change
            self.ocean.update(frame.time)  # once per frame; the mirror pass reuses the fields
        t.fbo.use()
        self.raw.Enable(GL_CLIP_DISTANCE0)
        self.ctx.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.raw.ClearStencil(0)
        self.raw.Clear(GL_STENCIL_BUFFER_BIT)
        self.draw_scene(frame)
        self.raw.Disable(GL_CLIP_DISTANCE0)
        self.mirror.draw(frame)
        output.use()
        self.post.draw(frame, t.color)

    def frame(self, camera: Camera, time: float, settings: Settings) -> Frame:
        w, h = self.target.size
        return Frame(camera=camera, time=time, settings=settings, width=w, height=h)
