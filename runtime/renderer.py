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
from threadpoolctl import ThreadpoolController

from .contract import CameraPreset
from .debug_views import find, frame_settings
from .frame import Camera, Frame, Settings
from .gbuffer import GBuffer, make_gbuffer
from .gl_raw import GL_CLIP_DISTANCE0, GL_STENCIL_BUFFER_BIT, RawGL
from .glsl import ProgramCache
from .mathutil import look_at, perspective
from .passes import RenderPass
from .passes.mirror import MirrorPass
from .passes.ocean import OceanPass
from .passes.pbr import PbrPass
from .passes.post import PostPass
from .passes.sky import SkyPass
from .scene import Scene

log = logging.getLogger(__name__)

KEPT_TARGETS = 3  # the frame's target and two earlier ones, the largest among them (resize)

# numpy's OpenBLAS wakes a worker thread for any LAPACK call, even the sky pass's 4x4 inverse,
# and that thread then spins for ~0.1 s: about 0.2 s of a core a frame, the core a software
# rasterizer (llvmpipe) would draw on. A frame's numpy work is small; it runs on one thread.
_BLAS = ThreadpoolController()


@dataclass
class Target:
    """The HDR colour + depth-stencil framebuffer a frame is drawn into, and the G-buffer of
    the PBR pass's deferred shading, which shares both."""

    fbo: moderngl.Framebuffer
    color: moderngl.Texture
    depth_stencil: int
    size: tuple[int, int]
    gbuffer: GBuffer

    def release(self, raw: RawGL) -> None:
        self.gbuffer.release()
        self.fbo.release()
        self.color.release()
        raw.delete_renderbuffer(self.depth_stencil)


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
        self.pbr = PbrPass(
            ctx,
            self.programs,
            self.raw,
            primitives=scene.primitives,
            sun=scene.sun,
            lamps=scene.lamps,
            lighting=scene.lighting,
            lightmap=scene.lightmap,
            shadow=scene.shadow,
            lamp_shadows=scene.lamp_shadows,
            gbuffer=lambda: self.target.gbuffer,
        )
        self.sky = SkyPass(ctx, self.programs, scene.sky_cubemap, scene.sun)
        self.ocean = (  # no sea marker: no ocean
            OceanPass(ctx, self.programs, scene.ocean, scene.sun, scene.sky_cubemap)
            if scene.ocean is not None
            else None
        )
        # A late-bound call, so a wrapped draw_scene (timers, tests) is the one reflected.
        self.mirror = MirrorPass(
            ctx,
            self.programs,
            scene.mirrors,
            scene.primitives,
            lambda f: self.draw_scene(f),
            self.raw,
        )
        self.post = PostPass(ctx, self.programs, lambda: self.target.color)
        # The scene passes in drawing order: opaque, the sky on the far plane, the ocean
        # blended over the sky. Then the mirror (the scene passes again, reflected), and post.
        self.scene_passes: list[RenderPass] = [self.pbr, self.sky]
        if self.ocean is not None:
            self.scene_passes.append(self.ocean)
        self.passes: list[RenderPass] = [*self.scene_passes, self.mirror, self.post]
        self.target = self._make_target(size)
        self._kept: dict[tuple[int, int], Target] = {}  # earlier targets, least recent first

    def _make_target(self, size: tuple[int, int]) -> Target:
        color = self.ctx.texture(size, 4, dtype="f2")
        color.filter = (moderngl.LINEAR, moderngl.LINEAR)
        fbo = self.ctx.framebuffer(color_attachments=[color])
        depth_stencil = self.raw.depth_stencil_renderbuffer(fbo, size)
        fbo.depth_mask = True  # moderngl does not know of the raw attachment; let it write depth
        gbuffer = make_gbuffer(self.ctx, self.raw, fbo, color, depth_stencil)
        fbo.use()  # make_gbuffer bound its framebuffer behind moderngl's back
        return Target(fbo, color, depth_stencil, size, gbuffer)

    def resize(self, size: tuple[int, int]) -> None:
        """Draw at `size` from now on. A few earlier targets stay allocated (KEPT_TARGETS),
        the largest always: while the camera moves the window draws at scaled sizes, then
        returns to the full one (runtime/motion_scale.py), and a full-size G-buffer takes
        ~85 ms to allocate on llvmpipe, which the first frame after the stop would wait for."""
        if size == self.target.size:
            return
        old = self.target
        self.target = self._kept.pop(size, None) or self._make_target(size)
        self.target.fbo.use()  # never release a bound framebuffer: GL then errs on the next
        self._kept[old.size] = old
        while len(self._kept) >= KEPT_TARGETS:
            largest = max(self._kept, key=lambda s: s[0] * s[1])
            least_recent = next(s for s in self._kept if s != largest)
            self._kept.pop(least_recent).release(self.raw)

    def draw_scene(self, frame: Frame) -> None:
        """The scene passes: for the main view and again, reflected, by the mirror pass."""
        self.ctx.enable(moderngl.DEPTH_TEST)
        for scene_pass in self.scene_passes:
            scene_pass.draw(frame)

    def render(self, frame: Frame, output: moderngl.Framebuffer) -> None:
        with _BLAS.limit(limits=1, user_api="blas"):
            self._render(frame, output)

    def _render(self, frame: Frame, output: moderngl.Framebuffer) -> None:
        t = self.target
        for render_pass in self.passes:
            render_pass.prepare(frame)
        t.fbo.use()
        self.raw.Enable(GL_CLIP_DISTANCE0)
        self.ctx.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.raw.ClearStencil(0)
        self.raw.Clear(GL_STENCIL_BUFFER_BIT)
        self.draw_scene(frame)
        self.raw.Disable(GL_CLIP_DISTANCE0)
        self.mirror.draw(frame)
        output.use()
        self.post.draw(frame)

    def release(self) -> None:
        for render_pass in self.passes:
            render_pass.release()
        self.target.release(self.raw)
        for kept in self._kept.values():
            kept.release(self.raw)
        self._kept.clear()

    def frame(self, camera: Camera, time: float, settings: Settings) -> Frame:
        w, h = self.target.size
        view = find(settings.debug_view, self.pbr.lamp_names)  # unknown: UnknownDebugViewError
        settings = frame_settings(settings, view)
        return Frame(camera=camera, time=time, settings=settings, width=w, height=h)
