"""Opaque glTF geometry with the glTF BRDF (runtime/shaders/pbr.glsl, pbr_lighting.glsl).

Two ways to shade, the same lighting code: forward, each primitive's fragments lit as they are
drawn; and deferred, each primitive's Surface written to the G-buffer (runtime/gbuffer.py) and
then every pixel lit once by a full-screen triangle (pbr_deferred.glsl says why that is
cheaper). Both start with a depth pre-pass. Deferred is a fast path (Settings.fast_paths) of
the main view; reflected views (the mirror pass) and the debug views of material channels are
drawn forward.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import moderngl
import numpy as np

from ..cube_array import set_array_sampler
from ..culling import box_outside_planes, lamp_mask
from ..debug_views import ALL_LAMPS, DebugView, find
from ..environment import MAX_PROBES, SKY_LAYER, Lighting
from ..frame import Frame
from ..gbuffer import FIRST_UNIT as GBUFFER_UNIT
from ..gbuffer import SAMPLERS as GBUFFER_SAMPLERS
from ..gbuffer import GBuffer
from ..gl_raw import (
    GL_ALWAYS,
    GL_EQUAL,
    GL_KEEP,
    GL_REPLACE,
    GL_STENCIL_BUFFER_BIT,
    GL_STENCIL_TEST,
    RawGL,
)
from ..glsl import ProgramCache, set_uniform, write_uniform_array
from ..gltf_model import Light
from ..lamp_shadows import LampShadows, bind_lamp_shadows
from ..lightmap import UNIT as LIGHTMAP_UNIT
from ..mathutil import gl_bytes
from ..scene import MAX_LAMPS, GpuPrimitive, Sun
from ..shadow_map import ShadowMap, bind_sun_shadow, sun_shadow_mode

TEXTURE_UNITS = ("base_color_tex", "metal_rough_tex", "normal_tex", "occlusion_tex")
IBL_UNITS = {"u_brdf_lut": 4, "u_specular": 5}
EMISSIVE_UNIT = 9  # above the shadow map's unit (runtime/shadow_map.py)
# Light classes (pbr_lighting.glsl light_class): the terms' bits, and the stencil bit that every
# classified surface carries (the sky keeps the frame's clear, 0).
LIGHT_SUN, LIGHT_LAMPS, LIGHT_SH9 = 1, 2, 4
CLASS_STENCIL = 16  # defined for pbr_deferred.glsl's PBR_CLASSIFY main
# Probe influence fades over this distance outside its box: more than a wall's thickness and
# the cabin's 0.14 m between the room and terrace boxes, less than a room.
PROBE_MARGIN = 0.3


class MaterialVariant(NamedTuple):
    """What a primitive's G-buffer program leaves out (pbr.glsl): a software rasterizer runs
    both sides of every branch, so a uniform test skips nothing, and a program compiled
    without the code does. The picture is the same either way."""

    emissive: bool  # it emits: the program writes the HDR target too
    arm: bool  # occlusion is the metal-roughness texture's red (or unused): one lookup

    @classmethod
    def of(cls, prim: GpuPrimitive) -> MaterialVariant:
        m, textures = prim.material, prim.textures
        shared = textures["occlusion_tex"] is textures["metal_rough_tex"]
        return cls(any(m.emissive), shared or m.occlusion_texture is None)

    def defines(self) -> dict[str, int]:
        flags = {"MATERIAL_EMISSIVE": self.emissive, "MATERIAL_ARM": self.arm}
        return {name: 1 for name, on in flags.items() if on}


class PbrPass:
    name = "pbr"

    def __init__(
        self,
        ctx: moderngl.Context,
        programs: ProgramCache,
        raw: RawGL,
        *,
        primitives: list[GpuPrimitive],
        sun: Sun,
        lamps: list[Light],
        lighting: Lighting | None,
        lightmap: moderngl.Texture | None,
        shadow: ShadowMap | None,
        lamp_shadows: LampShadows,
        gbuffer: Callable[[], GBuffer],
    ) -> None:
        """What the scene loaded for this pass (runtime/scene.py): `lighting` None draws a
        constant ambient, `lightmap` None the SH9 probes only, `shadow` None no sun shadow.
        `gbuffer()` is the frame target's G-buffer (runtime/renderer.py), for deferred."""
        self.ctx, self.raw, self.gbuffer = ctx, raw, gbuffer
        self.primitives, self.sun, self.lamps = primitives, sun, lamps
        self.lightmap, self.shadow, self.lamp_shadows = lightmap, shadow, lamp_shadows
        self.programs = programs
        self.lamp_count = {"LAMP_COUNT": len(lamps)}  # the shaders' loops over lamps unroll
        self.program = programs.program("pbr.glsl", "pbr.glsl", self.lamp_count)  # forward
        # The G-buffer pass: a program per material variant the primitives have.
        self.variants = [MaterialVariant.of(p) for p in primitives]
        self.gbuffer_programs = {
            v: programs.program(
                "pbr.glsl", "pbr.glsl", {**self.lamp_count, "PBR_GBUFFER": 1, **v.defines()}
            )
            for v in dict.fromkeys(self.variants)
        }
        self.deferred_program = programs.program(
            "pbr_deferred.glsl", "pbr_deferred.glsl", self.lamp_count
        )
        # Light classes (pbr_deferred.glsl) need a fragment shader that writes the stencil
        # reference; without the extension, or with light_classes set False, every pixel is
        # lit by the one deferred program.
        self.light_classes = "GL_ARB_shader_stencil_export" in ctx.extensions
        self.classify_program = (
            programs.program(
                "pbr_deferred.glsl",
                "pbr_deferred.glsl",
                {**self.lamp_count, "PBR_CLASSIFY": 1, "CLASS_STENCIL": CLASS_STENCIL},
            )
            if self.light_classes
            else None
        )
        # Per (light class, sun filter): the program that lights it and its full-screen draw.
        self.class_programs: dict[tuple[int, int], tuple[moderngl.Program, object]] = {}
        for p in (self.program, *self.gbuffer_programs.values()):
            for unit, name in enumerate(TEXTURE_UNITS):
                set_uniform(p, name, unit)  # a variant may read fewer
            set_uniform(p, "emissive_tex", EMISSIVE_UNIT)
            p["lightmap_tex"] = LIGHTMAP_UNIT
        # The programs that light (their lighting uniforms set alike; class programs join as
        # they are made) and those that read materials (set per draw).
        self.lighting_programs = [self.program, self.deferred_program]
        for p in self.lighting_programs:
            self._set_units(p)
        if self.classify_program is not None:
            self.classify_program["g_material"] = GBUFFER_UNIT + GBUFFER_SAMPLERS.index(
                "g_material"
            )
        layout = "3f 3f 4f 2f 2f"
        attrs = ("in_position", "in_normal", "in_tangent", "in_uv", "in_lightmap_uv")
        self.vaos, self.gbuffer_vaos = (
            [
                ctx.vertex_array(program(i), [(p.vao_buffers[0], layout, *attrs)], p.vao_buffers[1])
                for i, p in enumerate(primitives)
            ]
            for program in (lambda i: self.program, self._gbuffer_program)
        )
        self.fullscreen = ctx.vertex_array(self.deferred_program, [])
        self.classify_vao = (
            ctx.vertex_array(self.classify_program, [])
            if self.classify_program is not None
            else None
        )
        # Depth pre-pass: the same vertex stage, no fragment work; the shading pass then runs
        # its (costly) fragment shader only where a surface is the nearest one.
        self.depth_program = programs.program("pbr.glsl", "depth_prepass.glsl")
        self.depth_vaos = [
            ctx.vertex_array(
                self.depth_program,
                [(p.vao_buffers[0], layout, *attrs)],
                p.vao_buffers[1],
                skip_errors=True,  # only in_position is read
            )
            for p in primitives
        ]
        self.lamp_names = tuple(lamp.name for lamp in lamps)
        self.view: DebugView = find("full")
        self._set_lights(self.view)
        self.lighting = lighting
        if self.lighting is not None:
            self._set_environment(self.lighting)
        # Lamps each primitive's box can be lit by, with and without the lamps' shadow cubes
        # (a lamp shadows everything beyond its cube's reach only while its cube is used).
        n_lamps = len(lamps)
        self.all_lamps = (1 << n_lamps) - 1
        unshadowed = [float("inf")] * n_lamps
        self.lamp_masks = {
            cubes: [lamp_mask(lamps, reach, *prim.bounds) for prim in primitives]
            for cubes, reach in ((True, lamp_shadows.reach[:n_lamps]), (False, unshadowed))
        }

    def _gbuffer_program(self, index: int) -> moderngl.Program:
        """The G-buffer program of primitive `index`'s material variant."""
        return self.gbuffer_programs[self.variants[index]]

    def _set_units(self, p: moderngl.Program) -> None:
        """Texture units of a lighting program's samplers (even without IBL: samplers must
        not share units)."""
        set_uniform(p, "u_brdf_lut", IBL_UNITS["u_brdf_lut"])
        set_array_sampler(p, "u_specular", IBL_UNITS["u_specular"])
        for unit, name in enumerate(GBUFFER_SAMPLERS, start=GBUFFER_UNIT):
            set_uniform(p, name, unit)

    def _class_program(self, light_class: int, sun_mode: int) -> tuple[moderngl.Program, object]:
        """The program (and its full-screen draw) compiled for one light class and sun filter,
        made on first use with the lighting uniforms the others have."""
        key = (light_class, sun_mode)
        if key not in self.class_programs:
            defines = {**self.lamp_count, "LIGHT_CLASS": light_class, "SUN_SHADOW_MODE": sun_mode}
            p = self.programs.program("pbr_deferred.glsl", "pbr_deferred.glsl", defines)
            self._set_units(p)
            self._set_lights_of([p], self.view)
            if self.lighting is not None:
                self._set_environment_of(p, self.lighting)
            self.lighting_programs.append(p)
            self.class_programs[key] = (p, self.ctx.vertex_array(p, []))
        return self.class_programs[key]

    def _set_environment(self, lighting: Lighting) -> None:
        for p in self.lighting_programs:
            self._set_environment_of(p, lighting)

    def _set_environment_of(self, p: moderngl.Program, lighting: Lighting) -> None:
        set_uniform(p, "u_sky_sh", lighting.sky.sh9.astype("f4").tobytes())
        # Every layer's levels (environment.py).
        set_uniform(p, "u_specular_levels", float(lighting.sky.levels))
        set_uniform(p, "u_specular_layers", SKY_LAYER + 1)
        probes = lighting.probes[:MAX_PROBES]
        set_uniform(p, "u_probe_count", len(probes))
        set_uniform(p, "u_probe_margin", PROBE_MARGIN)
        sh = np.zeros((9 * MAX_PROBES, 3), "f4")
        vec = {k: np.zeros((MAX_PROBES, 3), "f4") for k in ("pos", "min", "max")}
        for i, probe in enumerate(probes):
            sh[9 * i : 9 * i + 9] = probe.sh9
            vec["pos"][i], vec["min"][i], vec["max"][i] = (
                probe.position,
                probe.box_min,
                probe.box_max,
            )
        set_uniform(p, "u_probe_sh", sh.tobytes())
        for key, value in vec.items():
            set_uniform(p, f"u_probe_{key}", value.tobytes())

    def _bind_environment(self) -> None:
        lighting = self.lighting
        lighting.lut.use(IBL_UNITS["u_brdf_lut"])
        lighting.specular.use(IBL_UNITS["u_specular"])

    def _set_lights(self, view: DebugView) -> None:
        # The G-buffer pass also tests which lamps light each pixel (lamps_lighting).
        self._set_lights_of([*self.lighting_programs, *self.gbuffer_programs.values()], view)

    def _set_lights_of(self, programs: list[moderngl.Program], view: DebugView) -> None:
        """The lights' uniforms; a light the debug view leaves out gets zero intensity."""
        lamps = self.lamps
        pos = np.zeros((MAX_LAMPS, 3))
        intensity = np.zeros((MAX_LAMPS, 3))
        direction = np.zeros((MAX_LAMPS, 3))
        cone = np.zeros((MAX_LAMPS, 2))
        for i, lamp in enumerate(lamps):
            pos[i] = lamp.position
            lit = view.lamp is not None and view.lamp in (i, ALL_LAMPS)
            intensity[i] = np.asarray(lamp.color) * lamp.intensity * lit
            if lamp.type == "spot":
                direction[i] = lamp.direction
                cone[i] = np.cos(lamp.outer_cone), np.cos(lamp.inner_cone)
        for p in programs:
            set_uniform(p, "u_sun_dir", tuple(self.sun.direction))
            set_uniform(p, "u_sun_irradiance", tuple(self.sun.irradiance * view.sun))
            write_uniform_array(p, "u_lamp_pos", pos, "f4")
            write_uniform_array(p, "u_lamp_intensity", intensity, "f4")
            write_uniform_array(p, "u_lamp_dir", direction, "f4")
            write_uniform_array(p, "u_lamp_cone", cone, "f4")

    def prepare(self, frame: Frame) -> None:
        pass

    def release(self) -> None:
        vaos = [*self.vaos, *self.gbuffer_vaos, *self.depth_vaos, self.fullscreen]
        vaos += [self.classify_vao] if self.classify_vao is not None else []
        for vao in vaos + [vao for _, vao in self.class_programs.values()]:
            vao.release()

    def draw(self, frame: Frame) -> None:
        """A reflected frame (frame.mirrored) flips the winding and leaves mirrors out: one
        bounce, no mirror in the mirror."""
        view = self._debug_view(frame.settings.debug_view)
        deferred = frame.settings.fast_paths and not frame.mirrored and view.channel == 0
        if deferred:  # the G-buffer pass classifies each pixel's light (pbr_deferred.glsl)
            sun_mode = sun_shadow_mode(self.shadow, frame.settings)
            for p in self.gbuffer_programs.values():
                p["u_ibl"] = self._ibl_on(frame, view)
                set_uniform(p, "u_shadow_mode", sun_mode)
        else:
            self._bind_lighting(self.program, frame, view)
        lightmap = self.lightmap if frame.settings.lightmap else None
        if lightmap is not None:
            lightmap.use(LIGHTMAP_UNIT)
        self.ctx.front_face = "cw" if frame.mirrored else "ccw"
        drawn = self._drawn(frame)
        self._depth_prepass(frame, drawn)
        self.ctx.depth_func = "<="  # the pre-pass's own depths pass, anything behind them fails
        if deferred:
            gbuffer = self.gbuffer()
            # Each attachment takes the values as they are: a panel drawn before this frame
            # may have left blending on.
            self.ctx.disable(moderngl.BLEND)
            self._draw_gbuffer(gbuffer, frame, view, drawn)
            gbuffer.target_fbo.use()
            self._light_gbuffer(gbuffer, frame, view, drawn)
        else:
            self._draw_primitives(self.program, self.vaos, frame, view, drawn)
        self.ctx.depth_func = "<"
        self.ctx.disable(moderngl.CULL_FACE)
        self.ctx.front_face = "ccw"

    def _bind_lighting(self, p: moderngl.Program, frame: Frame, view: DebugView) -> None:
        """The per-frame uniforms and textures of the lighting (pbr_lighting.glsl)."""
        set_uniform(p, "u_camera_pos", tuple(frame.camera.position))
        set_uniform(p, "u_ambient", (frame.settings.ambient * view.indirect,) * 3)
        bind_sun_shadow(p, self.shadow, frame.settings)
        bind_lamp_shadows(
            p, self.lamp_shadows, frame.settings.lamp_shadows, frame.settings.fast_paths
        )
        set_uniform(p, "u_ibl", self._ibl_on(frame, view))
        if self.lighting is not None:
            self._bind_environment()

    def _ibl_on(self, frame: Frame, view: DebugView) -> bool:
        return bool(frame.settings.ibl and self.lighting is not None and view.indirect)

    def _draw_primitives(
        self, p: moderngl.Program, vaos: list, frame: Frame, view: DebugView, drawn: list[int]
    ) -> None:
        """Each drawn primitive with its material, forward-lit."""
        self._set_view(p, frame)
        p["u_debug_channel"] = view.channel
        for index in drawn:
            self._draw_primitive(p, vaos[index], index, frame, view)

    def _draw_gbuffer(
        self, gbuffer: GBuffer, frame: Frame, view: DebugView, drawn: list[int]
    ) -> None:
        """Each drawn primitive's Surface into the G-buffer with its material variant's
        program: those that emit nothing first, into the surface targets alone (the frame's
        clear is their emission), then the emissive ones with the HDR target too."""
        for p in self.gbuffer_programs.values():
            self._set_view(p, frame)
        for emissive in (False, True):
            group = [index for index in drawn if self.variants[index].emissive == emissive]
            if group:
                (gbuffer.fbo if emissive else gbuffer.surfaces_fbo).use()
            for index in group:
                p = self._gbuffer_program(index)
                self._draw_primitive(p, self.gbuffer_vaos[index], index, frame, view)

    def _set_view(self, p: moderngl.Program, frame: Frame) -> None:
        p["u_view_proj"].write(gl_bytes(frame.camera.view_proj))
        p["u_clip_plane"] = tuple(frame.clip_plane)

    def _draw_primitive(
        self, p: moderngl.Program, vao, index: int, frame: Frame, view: DebugView
    ) -> None:
        """One primitive with its material's uniforms and textures."""
        masks = self.lamp_masks[bool(frame.settings.lamp_shadows)]
        prim = self.primitives[index]
        lamps = masks[index] if frame.settings.fast_paths else self.all_lamps
        set_uniform(p, "u_lamp_mask", lamps)  # absent where the scene has no lamps
        m = prim.material
        p["u_base_color"] = tuple(m.base_color)
        p["u_metallic"] = m.metallic
        p["u_roughness"] = m.roughness
        set_uniform(p, "u_emissive", tuple(np.asarray(m.emissive) * view.emissive))
        p["u_normal_scale"] = m.normal_texture.scale if m.normal_texture else 1.0
        p["u_occlusion_strength"] = m.occlusion_texture.scale if m.occlusion_texture else 0.0
        p["u_has_tangents"] = m.normal_texture is not None
        p["u_has_lightmap"] = self._lightmapped(frame, index)
        for unit, name in enumerate(TEXTURE_UNITS):
            prim.textures[name].use(unit)
        prim.textures["emissive_tex"].use(EMISSIVE_UNIT)
        if m.double_sided:
            self.ctx.disable(moderngl.CULL_FACE)
        else:
            self.ctx.enable(moderngl.CULL_FACE)
        vao.render(moderngl.TRIANGLES)

    def _light_gbuffer(
        self, gbuffer: GBuffer, frame: Frame, view: DebugView, drawn: list[int]
    ) -> None:
        """Light every pixel a surface covers, added to the emission the G-buffer pass left:
        by light class where the driver can classify, else with the one deferred program."""
        gbuffer.use_textures()
        ctx = self.ctx
        ctx.disable(moderngl.CULL_FACE)
        ctx.depth_func = ">"  # the triangle lies on the far plane: drawn where a surface is
        gbuffer.target_fbo.depth_mask = False
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        if self.light_classes:
            self._light_by_class(frame, view, drawn)
        else:
            self._bind_lighting(self.deferred_program, frame, view)
            ctx.enable(moderngl.BLEND)
            self.fullscreen.render(moderngl.TRIANGLES, vertices=3)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.disable(moderngl.BLEND)
        gbuffer.target_fbo.depth_mask = True

    def _light_by_class(self, frame: Frame, view: DebugView, drawn: list[int]) -> None:
        """Each pixel's light class (the G-buffer pass wrote it) into the stencil buffer, then
        one full-screen draw a class that can occur, stencil EQUAL to it, with the program
        compiled for it (pbr_deferred.glsl). The stencil is cleared again after: the mirror
        pass expects the frame's clear."""
        raw, ctx = self.raw, self.ctx
        raw.Enable(GL_STENCIL_TEST)
        raw.StencilMask(0xFF)
        raw.StencilFunc(GL_ALWAYS, 0, 0xFF)
        raw.StencilOp(GL_KEEP, GL_KEEP, GL_REPLACE)
        raw.ColorMask(0, 0, 0, 0)
        self.classify_vao.render(moderngl.TRIANGLES, vertices=3)
        raw.ColorMask(1, 1, 1, 1)
        raw.StencilOp(GL_KEEP, GL_KEEP, GL_KEEP)
        ctx.enable(moderngl.BLEND)
        sun_mode = sun_shadow_mode(self.shadow, frame.settings)
        for light_class in self._light_classes(frame, view, drawn):
            program, vao = self._class_program(light_class, sun_mode)
            self._bind_lighting(program, frame, view)
            raw.StencilFunc(GL_EQUAL, CLASS_STENCIL | light_class, 0xFF)
            vao.render(moderngl.TRIANGLES, vertices=3)
        raw.Clear(GL_STENCIL_BUFFER_BIT)
        raw.Disable(GL_STENCIL_TEST)

    def _light_classes(self, frame: Frame, view: DebugView, drawn: list[int]) -> list[int]:
        """The light classes the drawn primitives can give a pixel (light_class's outcomes):
        with and without the sun, lamps where a draw's mask names one, SH9 diffuse where a draw
        has no lightmap."""
        masks = self.lamp_masks[bool(frame.settings.lamp_shadows)]
        lamps = {0}
        if any(masks[index] for index in drawn):
            lamps.add(LIGHT_LAMPS)
        ibl = self._ibl_on(frame, view)
        sh9 = {LIGHT_SH9 if ibl and not self._lightmapped(frame, index) else 0 for index in drawn}
        return sorted(sun | lamp | sh for sun in (0, LIGHT_SUN) for lamp in lamps for sh in sh9)

    def _lightmapped(self, frame: Frame, index: int) -> bool:
        """Whether primitive `index` takes its diffuse indirect light from the lightmap."""
        lightmapped = frame.settings.lightmap and self.lightmap is not None
        return lightmapped and self.primitives[index].has_lightmap_uvs

    def _debug_view(self, name: str) -> DebugView:
        if name != self.view.name:
            self.view = find(name, self.lamp_names)
            self._set_lights(self.view)
        return self.view

    def _drawn(self, frame: Frame) -> list[int]:
        """Indices of the primitives this view draws: a reflected view leaves mirrors out, and
        (with Settings.fast_paths) boxes wholly outside the view frustum (narrowed to the
        frame's scissor, behind its clip plane) are culled."""
        planes = frame.cull_planes() if frame.settings.fast_paths else None
        drawn = []
        for index, prim in enumerate(self.primitives):
            if frame.mirrored and prim.is_mirror:
                continue
            if planes is not None and box_outside_planes(planes, *prim.bounds):
                continue
            drawn.append(index)
        return drawn

    def _depth_prepass(self, frame: Frame, drawn: list[int]) -> None:
        """Depths of the front faces of every primitive the shading pass draws.

        Back faces are culled here even on double-sided materials: they lie behind front
        faces except where a mesh is open or two meshes leave a crack, and there the shading
        pass, which draws both sides with the depth test <= and depth writes, still ends with
        the nearest surface (each nearer fragment passes and overwrites, each farther one
        after it fails). Its picture is the one a pre-pass of both sides gives; the pre-pass
        rasterizes half the triangles it did (every material in the cabin is double-sided).
        """
        p = self.depth_program
        p["u_view_proj"].write(gl_bytes(frame.camera.view_proj))
        p["u_clip_plane"] = tuple(frame.clip_plane)
        # Raw glColorMask, as the mirror pass does: moderngl applies a framebuffer's mask only
        # when it believes that framebuffer bound, which raw binds elsewhere can make untrue.
        self.raw.ColorMask(0, 0, 0, 0)
        self.ctx.enable(moderngl.CULL_FACE)
        for index in drawn:
            self.depth_vaos[index].render(moderngl.TRIANGLES)
        self.raw.ColorMask(1, 1, 1, 1)
