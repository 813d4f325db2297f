"""The G-buffer of the PBR pass's deferred shading (runtime/passes/pbr.py).

pbr.glsl compiled with PBR_GBUFFER writes one Surface (runtime/shaders/pbr_lighting.glsl) a
pixel, packed into three targets by runtime/shaders/gbuffer_pack.glsl (which says why and
how); runtime/shaders/pbr_deferred.glsl reads them back with texelFetch, and `decode` here
unpacks them in numpy for tests. Positions and occlusion stay float32, the rest keeps more
than an 8-bit frame shows (tests/runtime/test_deferred_shading.py and tests/e2e/
test_fast_paths.py compare the deferred frame with the forward one). The framebuffer shares
the frame target's HDR colour (attachment 0: the emission, to which the lighting is added)
and its depth-stencil buffer.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from .gl_raw import RawGL

# Attachments 1.. in pbr.glsl's PBR_GBUFFER outputs' order: the sampler each is read by, and
# its texel type (gbuffer_pack.glsl).
LAYOUT = (
    ("g_world_ao", "f4"),  # world position (m), ambient occlusion
    ("g_normals", "u4"),  # shading, geometric, face normals; roughness, metallic
    ("g_material", "u4"),  # base colour, lightmap E / pi; lamp mask, light class, lightmapped
)
SAMPLERS = tuple(name for name, _ in LAYOUT)
FIRST_UNIT = 21  # above the lamp shadow bounds (runtime/lamp_shadows.py BOUNDS_UNIT)


@dataclass
class GBuffer:
    fbo: moderngl.Framebuffer  # the target's colour and depth-stencil, then the textures
    textures: list[moderngl.Texture]
    target_fbo: moderngl.Framebuffer  # the frame target itself, which the lighting draws into
    # The textures and the depth-stencil alone: for materials that emit nothing (pbr.glsl).
    surfaces_fbo: moderngl.Framebuffer | None = None

    def use_textures(self) -> None:
        for unit, texture in enumerate(self.textures, start=FIRST_UNIT):
            texture.use(unit)

    def release(self) -> None:
        self.fbo.release()
        if self.surfaces_fbo is not None:
            self.surfaces_fbo.release()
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
    for _, dtype in LAYOUT:
        texture = ctx.texture(color.size, 4, dtype=dtype)
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        textures.append(texture)
    fbos = []
    for attachments in ([color, *textures], textures):
        fbo = ctx.framebuffer(color_attachments=attachments)
        raw.attach_depth_stencil(fbo, depth_stencil)
        fbo.depth_mask = True  # moderngl does not know of the raw attachment; let it write depth
        fbos.append(fbo)
    return GBuffer(fbos[0], textures, target_fbo, fbos[1])


def _oct_decode(bits: np.ndarray) -> np.ndarray:
    """gbuffer_pack.glsl unpack_unit: two snorm16 halves of a uint32 -> unit vectors."""
    halves = np.stack([bits & 0xFFFF, bits >> 16], -1).astype(np.uint16).view(np.int16)
    e = np.clip(halves / 32767.0, -1.0, 1.0)
    n = np.concatenate([e, 1.0 - np.abs(e).sum(-1, keepdims=True)], -1)
    fold = np.maximum(-n[..., 2:], 0.0)
    n[..., :2] -= fold * np.where(n[..., :2] >= 0.0, 1.0, -1.0)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _unorm_pair(bits: np.ndarray) -> np.ndarray:
    return np.stack([bits & 0xFFFF, bits >> 16], -1) / 65535.0


def _half_pair(bits: np.ndarray) -> np.ndarray:
    halves = np.stack([bits & 0xFFFF, bits >> 16], -1).astype(np.uint16)
    return halves.view(np.float16).astype(np.float64)


def decode(gbuffer: GBuffer) -> dict[str, np.ndarray]:
    """The G-buffer's Surfaces in numpy, rows bottom first, as pbr_deferred.glsl unpacks them
    (gbuffer_pack.glsl unpack_surface): world, ao, N, Ng, face, roughness, metallic, base,
    lightmap, lamp_mask, light_class, lightmapped."""
    w, h = gbuffer.textures[0].size
    world_ao = np.frombuffer(gbuffer.textures[0].read(), np.float32).reshape(h, w, 4)
    normals, material = (
        np.frombuffer(t.read(), np.uint32).reshape(h, w, 4) for t in gbuffer.textures[1:]
    )
    rm = _unorm_pair(normals[..., 3])
    bits = material[..., 3] >> 16
    return {
        "world": world_ao[..., :3].astype(np.float64),
        "ao": world_ao[..., 3].astype(np.float64),
        "N": _oct_decode(normals[..., 0]),
        "Ng": _oct_decode(normals[..., 1]),
        "face": _oct_decode(normals[..., 2]),
        "roughness": rm[..., 0],
        "metallic": rm[..., 1],
        "base": np.concatenate(
            [_unorm_pair(material[..., 0]), _unorm_pair(material[..., 1])[..., :1]], -1
        ),
        "lightmap": np.concatenate(
            [_half_pair(material[..., 2]), _half_pair(material[..., 3])[..., :1]], -1
        ),
        "lamp_mask": (bits & 0xFF).astype(int),
        "light_class": ((bits >> 8) & 7).astype(int),
        "lightmapped": (bits & (1 << 11)) != 0,
    }
