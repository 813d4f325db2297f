"""The planar mirror: the scene drawn again from the camera reflected about each mirror plane,
masked by the stencil buffer to the mirror's visible pixels, then the glass over it.

Per mirror, with the main view already in the HDR target (colour, depth):
1. skip it when the eye is not in front of the plane, when the mirror is outside the view
   frustum (its outline clipped to the frustum is empty) or when Settings.mirror is off;
2. mask: draw the mirror mesh, depth test LEQUAL, no colour or depth writes, stencil := ref;
   occluders in front of the mirror fail the depth test and stay out of the mask;
3. clear depth (and colour) inside the mask only: a full-screen triangle at depth 1, depth
   func ALWAYS, stencil EQUAL ref;
4. the reflection: Renderer.draw_scene from the reflected camera, view' = view . R with
   R = I - 2 n n^T about the plane (a reflection, det -1, hence the flipped winding,
   frame.mirrored), geometry behind the plane removed by gl_ClipDistance[0] = plane . x
   (frame.clip_plane), stencil EQUAL ref, scissored to the mirror's screen rectangle
   (frame.scissor: the reflected draws are culled against the frustum through it);
5. the glass: the mirror mesh again, blending dst * R_glass(angle) (mirror_glass.glsl) and
   writing the mirror's own depth back, so that later mirrors depth-test against the main view.

One bounce: the reflected draw_scene skips mirror surfaces and this pass never recurses.
A user clip plane rather than Lengyel's oblique near plane: it is exact for a camera 1 cm from
the glass, where the oblique frustum's depth precision collapses.
Output: linear HDR radiance in the target.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import moderngl
import numpy as np

from ..contract import MirrorMarker
from ..frame import Camera, Frame
from ..gl_raw import (
    GL_ALWAYS,
    GL_CLIP_DISTANCE0,
    GL_EQUAL,
    GL_KEEP,
    GL_REPLACE,
    GL_STENCIL_TEST,
    RawGL,
)
from ..glsl import ProgramCache
from ..mathutil import gl_bytes
from ..scene import GpuPrimitive

log = logging.getLogger(__name__)

# Second-surface mirror constants (mirror_glass.glsl has the model).
GLASS_IOR = 1.5
GLASS_F0 = ((GLASS_IOR - 1.0) / (GLASS_IOR + 1.0)) ** 2  # 0.04
# Silver at normal incidence, linear sRGB (Hoffman, "Physics and Math of Shading",
# SIGGRAPH 2013 course, metal F0 table).
SILVER_F0 = (0.972, 0.960, 0.915)
# 4 mm soda-lime float glass, internal transmittance of one pass: the iron in it absorbs red
# and blue a little more than green (the green edge of a mirror).
GLASS_T0 = (0.975, 0.988, 0.980)
CLEAR_COLOR = (0.0, 0.0, 0.0, 1.0)  # what Renderer.render clears to
MASK_POLYGON_OFFSET = (-1.0, -1.0)  # pulls the mask toward the eye: no z-fight with the pbr pass
_POSITION_ONLY = "3f 44x"  # the scene's interleaved vertices: position, then 44 bytes skipped


def reflection_matrix(plane) -> np.ndarray:
    """4x4 reflection about the plane n.x + d = 0: x' = x - 2 (n.x + d) n."""
    plane = np.asarray(plane, np.float64)
    scale = np.linalg.norm(plane[:3])
    n, d = plane[:3] / scale, plane[3] / scale
    m = np.eye(4)
    m[:3, :3] -= 2.0 * np.outer(n, n)
    m[:3, 3] = -2.0 * d * n
    return m


def reflected_camera(camera: Camera, plane) -> Camera:
    """The virtual camera behind the mirror: view' = view . R, eye' = R eye."""
    r = reflection_matrix(plane)
    eye = (r @ np.append(camera.position, 1.0))[:3]
    return Camera(eye, camera.view @ r, camera.proj, camera.near, camera.far)


def ordered_outline(mirror: MirrorMarker) -> np.ndarray:
    """The mirror's corners in order around its centre (the marker lists them unordered)."""
    corners = np.asarray(mirror.corners, np.float64)
    n = np.asarray(mirror.normal, np.float64)
    center = corners.mean(axis=0)
    u = corners[np.argmax(np.linalg.norm(corners - center, axis=1))] - center
    u -= n * np.dot(u, n) / np.dot(n, n)
    u /= np.linalg.norm(u)
    v = np.cross(n / np.linalg.norm(n), u)
    rel = corners - center
    return corners[np.argsort(np.arctan2(rel @ v, rel @ u))]


def clip_polygon(points_clip: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman clip of a homogeneous clip-space polygon against the view frustum
    (-w <= x, y, z <= w). Returns the clipped vertices (possibly none)."""
    poly = list(points_clip)
    for axis in range(3):
        for sign in (1.0, -1.0):
            if not poly:
                return np.zeros((0, 4))

            def dist(p, axis=axis, sign=sign):
                return p[3] + sign * p[axis]  # >= 0 inside

            out = []
            for i, cur in enumerate(poly):
                prev = poly[i - 1]
                dc, dp = dist(cur), dist(prev)
                if dc >= 0.0:
                    if dp < 0.0:
                        out.append(prev + (cur - prev) * (dp / (dp - dc)))
                    out.append(cur)
                elif dp >= 0.0:
                    out.append(prev + (cur - prev) * (dp / (dp - dc)))
            poly = out
    return np.asarray(poly).reshape(-1, 4)


def screen_rect(outline: np.ndarray, view_proj: np.ndarray, size: tuple[int, int]):
    """The pixel rectangle (x, y, w, h) covering the outline's visible part, or None when the
    outline lies outside the view frustum."""
    clip = np.c_[outline, np.ones(len(outline))] @ view_proj.T
    inside = clip_polygon(clip)
    if len(inside) < 3:
        return None
    ndc = inside[:, :2] / inside[:, 3:4]
    w, h = size
    lo = np.floor((ndc.min(axis=0) * 0.5 + 0.5) * (w, h)).astype(int) - 1
    hi = np.ceil((ndc.max(axis=0) * 0.5 + 0.5) * (w, h)).astype(int) + 1
    lo, hi = np.maximum(lo, 0), np.minimum(hi, (w, h))
    if np.any(hi <= lo):
        return None
    return int(lo[0]), int(lo[1]), int(hi[0] - lo[0]), int(hi[1] - lo[1])


class MirrorPass:
    name = "mirror"

    def __init__(
        self,
        ctx: moderngl.Context,
        programs: ProgramCache,
        mirrors: tuple[MirrorMarker, ...],
        primitives: list[GpuPrimitive],
        draw_scene: Callable[[Frame], None],
        raw: RawGL,
    ) -> None:
        """The mirror markers and the scene's primitives (the mirror meshes among them);
        `draw_scene` draws every scene pass for a frame (the reflected one, here); `raw`
        reaches the GL calls moderngl lacks (stencil, clip distances)."""
        self.ctx, self.primitives, self.draw_scene, self.raw = ctx, primitives, draw_scene, raw
        self.mask_program = programs.program("mirror_mask.glsl", "mirror_mask.glsl")
        self.clear_program = programs.program("mirror_clear.glsl", "mirror_clear.glsl")
        self.glass_program = programs.program("mirror_glass.glsl", "mirror_glass.glsl")
        self.clear_vao = ctx.vertex_array(self.clear_program, [])
        g = self.glass_program
        g["u_silver"], g["u_glass_t0"] = SILVER_F0, GLASS_T0
        g["u_glass_f0"], g["u_glass_ior"] = GLASS_F0, GLASS_IOR
        self.glass = True  # False: the bare reflection (tests compare it with a reference)
        self.reflections_drawn: list[str] = []  # names of the mirrors reflected last frame
        self.mirrors = [self._prepare(m) for m in mirrors]
        self.mirrors = [m for m in self.mirrors if m is not None]

    def _prepare(self, mirror: MirrorMarker) -> dict | None:
        prims = [p for p in self.primitives if p.is_mirror and p.node_name == mirror.name]
        if not prims:
            log.warning("mirror %s: no mesh of that name in the glTF; not drawn", mirror.name)
            return None
        plane = np.asarray(mirror.plane, np.float64)
        plane = plane / np.linalg.norm(plane[:3])
        buffers = [(p.vao_buffers[0], p.vao_buffers[1]) for p in prims]
        return {
            "name": mirror.name,
            "plane": plane,
            "outline": ordered_outline(mirror),
            "mask": [self._vao(self.mask_program, vbo, ibo) for vbo, ibo in buffers],
            "glass": [self._vao(self.glass_program, vbo, ibo) for vbo, ibo in buffers],
        }

    def prepare(self, frame: Frame) -> None:
        pass

    def release(self) -> None:
        for mirror in self.mirrors:
            for vao in mirror["mask"] + mirror["glass"]:
                vao.release()
        self.clear_vao.release()

    def _vao(self, program, vbo, ibo) -> moderngl.VertexArray:
        return self.ctx.vertex_array(program, [(vbo, _POSITION_ONLY, "in_position")], ibo)

    def reflected_frame(
        self, frame: Frame, mirror: dict, rect: tuple[int, int, int, int] | None = None
    ) -> Frame:
        """The frame seen in `mirror`, scissored to its screen rectangle `rect` (pixels)."""
        camera = reflected_camera(frame.camera, mirror["plane"])
        return frame.with_camera(camera, mirror["plane"], mirrored=True, scissor=rect)

    def draw(self, frame: Frame) -> None:
        """Expects the main view in the bound target and GL_CLIP_DISTANCE0 disabled."""
        self.reflections_drawn = []
        if not frame.settings.mirror or frame.mirrored:
            return
        eye = np.append(frame.camera.position, 1.0)
        ref = 0
        for mirror in self.mirrors:
            if float(mirror["plane"] @ eye) <= 0.0:
                continue  # the eye is behind (or in) the mirror plane: it sees the back
            rect = screen_rect(
                mirror["outline"], frame.camera.view_proj, (frame.width, frame.height)
            )
            if rect is None:
                continue
            ref = ref % 255 + 1
            self._reflect(frame, mirror, ref, rect)
            self.reflections_drawn.append(mirror["name"])
        self._restore()

    def _reflect(self, frame: Frame, mirror: dict, ref: int, rect) -> None:
        ctx, raw = self.ctx, self.raw
        view_proj = gl_bytes(frame.camera.view_proj)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.scissor = rect
        raw.Enable(GL_STENCIL_TEST)
        raw.StencilMask(0xFF)

        # 2. mask
        raw.StencilFunc(GL_ALWAYS, ref, 0xFF)
        raw.StencilOp(GL_KEEP, GL_KEEP, GL_REPLACE)
        raw.ColorMask(0, 0, 0, 0)
        raw.DepthMask(0)
        ctx.depth_func = "<="
        ctx.polygon_offset = MASK_POLYGON_OFFSET
        self.mask_program["u_view_proj"].write(view_proj)
        for vao in mirror["mask"]:
            vao.render(moderngl.TRIANGLES)
        ctx.polygon_offset = (0.0, 0.0)

        # 3. clear depth and colour inside the mask
        raw.StencilFunc(GL_EQUAL, ref, 0xFF)
        raw.StencilOp(GL_KEEP, GL_KEEP, GL_KEEP)
        raw.ColorMask(1, 1, 1, 1)
        raw.DepthMask(1)
        ctx.depth_func = "1"
        self.clear_program["u_clear_color"] = CLEAR_COLOR
        self.clear_vao.render(moderngl.TRIANGLES, vertices=3)

        # 4. the reflected scene
        ctx.depth_func = "<"
        raw.Enable(GL_CLIP_DISTANCE0)
        self.draw_scene(self.reflected_frame(frame, mirror, rect))
        raw.Disable(GL_CLIP_DISTANCE0)

        # 5. glass: dst * R, and the mirror's depth back
        ctx.disable(moderngl.CULL_FACE)
        ctx.depth_func = "1"
        if self.glass:
            ctx.enable(moderngl.BLEND)
            ctx.blend_func = moderngl.ZERO, moderngl.SRC_COLOR
        else:
            raw.ColorMask(0, 0, 0, 0)
        g = self.glass_program
        g["u_view_proj"].write(view_proj)
        g["u_camera_pos"] = tuple(frame.camera.position)
        g["u_normal"] = tuple(mirror["plane"][:3])
        for vao in mirror["glass"]:
            vao.render(moderngl.TRIANGLES)
        raw.ColorMask(1, 1, 1, 1)
        ctx.disable(moderngl.BLEND)
        ctx.blend_func = moderngl.DEFAULT_BLENDING

    def _restore(self) -> None:
        self.raw.Disable(GL_STENCIL_TEST)
        self.raw.ColorMask(1, 1, 1, 1)
        self.raw.DepthMask(1)
        self.ctx.depth_func = "<"
        self.ctx.scissor = None
