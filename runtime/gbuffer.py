"""The G-buffer of the PBR pass's deferred shading (runtime/passes/pbr.py).

pbr.glsl compiled with PBR_GBUFFER writes one Surface (runtime/shaders/pbr_lighting.glsl) a
pixel; runtime/shaders/pbr_deferred.glsl reads them back with texelFetch. Float32 throughout,
so the deferred frame shades the very values the forward path would (tests/runtime/
test_deferred_shading.py and tests/e2e/test_fast_paths.py compare the two). The framebuffer
shares the frame target's HDR colour (attachment 0: the emission, to which the lighting is
added) and its depth-stencil buffer.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl

from .gl_raw import RawGL

# Attachments 1.. in pbr.glsl's PBR_GBUFFER outputs' order, and the sampler each is read by.
LAYOUT = (
    "g_world_ao",  # world position (m), ambient occlusion
    "g_normal_roughness",  # shading normal, perceptual roughness
    "g_geometric_metallic",  # geometric normal, metallic
    "g_face_lamps",  # triangle plane normal (unnormalized), lamp mask
    "g_base_lightmapped",  # base colour, 1 where the lightmap holds the diffuse light
    "g_lightmap",  # lightmap E / pi, the light class (pbr_lighting.glsl light_class)
)
FIRST_UNIT = 21  # above the lamp shadow bounds (runtime/lamp_shadows.py BOUNDS_UNIT)


@dataclass
class GBuffer:
    fbo: moderngl.Framebuffer  # the target's colour and depth-stencil, then the textures
    textures: list[moderngl.Texture]
    target_fbo: moderngl.Framebuffer  # the frame target itself, which the lighting draws into

    def use_textures(self) -> None:
        for unit, texture in enumerate(self.textures, start=FIRST_UNIT):
            texture.use(unit)

    def release(self) -> None:
        self.fbo.release()
        for texture in self.textures:
            texture.release()


def make_gbuffer(
    ctx: moderngl.Context,
    raw: RawGL,
    target_fbo: moderngl.Framebuffer,
    color: moderngl.Texture,
    depth_stencil: int,
) -> GBuffer:
    """G-buffer textures of `color`'s size, in a framebuffer with `color` and the raw
    depth-stencil renderbuffer `depth_stencil` (`target_fbo`'s attachments)."""
    textures = []
    for _ in LAYOUT:
        texture = ctx.texture(color.size, 4, dtype="f4")
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        textures.append(texture)
    fbo = ctx.framebuffer(color_attachments=[color, *textures])
    raw.attach_depth_stencil(fbo, depth_stencil)
    fbo.depth_mask = True  # moderngl does not know of the raw attachment; let it write depth
    return GBuffer(fbo, textures, target_fbo)
