"""The loaded scene: the baked set, its glTF on the GPU, the sun, lamps and markers.

Everything the passes draw with is read from the baked set here, once: geometry and textures,
lighting (IBL cubes, SH9, BRDF LUT), the lightmap, the sun's and the lamps' shadow maps and the
ocean spectrum. The renderer hands each pass only the pieces it uses; no pass sees the baked set.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from .bakeset import BakedSet, BakedSetError
from .contract import CameraPreset, MarkersData, SceneData, SunMarker
from .environment import Lighting, load_lighting
from .gl import is_software_rasterizer, upload_texture_2d
from .gltf_model import GltfError, Material, Model, TextureRef, load_model
from .image_files import read_rgba8
from .lamp_shadows import LampShadows, load_lamp_shadows
from .lightmap import load_lightmap
from .ocean import BakedOcean, load_ocean
from .shadow_map import ShadowMap, load_shadow_map

log = logging.getLogger(__name__)

GL_SRGB8_ALPHA8 = 0x8C43
MAX_LAMPS = 8


@dataclass(frozen=True)
class Sun:
    direction: np.ndarray  # unit vector toward the sun, world (+Y up)
    irradiance: np.ndarray  # rgb W/m^2 on a plane facing the sun (Blender sun strength x colour)
    angle: float  # angular diameter, radians


@dataclass
class GpuPrimitive:
    vao_buffers: tuple[moderngl.Buffer, moderngl.Buffer]  # interleaved vertices, indices
    count: int
    material: Material
    textures: dict[str, moderngl.Texture]
    is_mirror: bool
    bounds: tuple[np.ndarray, np.ndarray]
    node_name: str
    has_lightmap_uvs: bool = False  # the glTF gave it TEXCOORD_1


def load_texture(ctx: moderngl.Context, ref: TextureRef) -> moderngl.Texture:
    """A glTF image as a mipmapped texture. glTF puts uv (0, 0) at the image's top-left and GL
    samples t = 0 at the first row uploaded, so rows go up top row first, unflipped."""
    image = read_rgba8(ref.image)
    kwargs = {"internal_format": GL_SRGB8_ALPHA8} if ref.srgb else {}
    software = is_software_rasterizer(ctx)

    def finish(tex: moderngl.Texture) -> None:
        tex.build_mipmaps()
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        if not software:
            tex.anisotropy = 8.0  # a software rasterizer pays for it many times over

    return upload_texture_2d(ctx, ref.image, image.size, 4, image.tobytes(), finish, **kwargs)


class UnknownPresetError(ValueError):
    """A camera preset name the baked scene does not have (the message lists the presets)."""


def unknown_preset(name: str, names) -> UnknownPresetError:
    return UnknownPresetError(f"no camera preset '{name}' (presets: {', '.join(names) or 'none'})")


def _sun_from_marker(sun: SunMarker) -> Sun:
    """The decoder checked that the numbers are finite; a zero direction is left to catch."""
    direction = np.asarray(sun.direction, dtype=np.float64)
    irradiance = np.asarray(sun.color, dtype=np.float64) * sun.strength
    length = float(np.linalg.norm(direction))
    if not (np.isfinite(length) and length > 1e-6):
        raise ValueError(f"sun direction {list(sun.direction)!r} is zero or not finite")
    if not np.isfinite(irradiance).all():
        raise ValueError("sun colour times strength is not 3 finite numbers")
    return Sun(direction / length, irradiance, sun.angle)


class Scene:
    def __init__(self, ctx: moderngl.Context, bakeset: BakedSet) -> None:
        self.ctx = ctx
        self.bakeset = bakeset
        self.markers = bakeset.read(MarkersData)
        gltf_path = bakeset.path(bakeset.read(SceneData).gltf)
        try:
            self.model: Model = load_model(gltf_path, confine=bakeset.listed)
        except GltfError as exc:
            raise BakedSetError(gltf_path, exc.problem) from None
        try:
            self.sun = _sun_from_marker(self.markers.sun)
        except ValueError as exc:
            raise BakedSetError(bakeset.root / "manifest.json", f"markers step: {exc}") from None
        self.lamps = [lamp for lamp in self.model.lights if lamp.type != "directional"][:MAX_LAMPS]
        self.cameras: dict[str, CameraPreset] = {c.name: c for c in self.markers.cameras}
        self.mirrors = self.markers.mirrors
        box = self.markers.camera_box
        self.camera_box = (np.array(box.min), np.array(box.max)) if box else None
        self.bounds = self.model.bounds()
        self.lighting: Lighting | None = load_lighting(ctx, bakeset)  # None without IBL bake
        self.sky_cubemap = self.lighting.skybox if self.lighting else None
        self.lightmap: moderngl.Texture | None = load_lightmap(ctx, bakeset)  # None: SH9 only
        self.shadow: ShadowMap | None = load_shadow_map(ctx, bakeset)  # None: no shadow step
        self.lamp_shadows: LampShadows = load_lamp_shadows(ctx, bakeset, self.lamps)
        self.ocean: BakedOcean | None = load_ocean(bakeset)  # None: no sea marker, no ocean
        self._textures: dict[tuple[Path, bool], moderngl.Texture] = {}
        self.defaults = {
            "white": self._solid((255, 255, 255, 255)),
            "flat_normal": self._solid((128, 128, 255, 255)),
        }
        mirror_names = {m.name for m in self.mirrors}
        self.primitives = [self._upload(p, mirror_names) for p in self.model.primitives]
        log.debug(
            "scene %s: %d primitives, %d materials, %d lamps",
            bakeset.name,
            len(self.primitives),
            len(self.model.materials) - 1,
            len(self.lamps),
        )

    def _solid(self, rgba) -> moderngl.Texture:
        tex = self.ctx.texture((1, 1), 4, bytes(rgba))
        tex.repeat_x = tex.repeat_y = True
        return tex

    def texture(self, ref: TextureRef) -> moderngl.Texture:
        key = (ref.image, ref.srgb)
        if key not in self._textures:
            self._textures[key] = load_texture(self.ctx, ref)
        return self._textures[key]

    def _upload(self, prim, mirror_names: set[str]) -> GpuPrimitive:
        material = self.model.materials[prim.material]
        uv1 = prim.lightmap_uvs if prim.lightmap_uvs is not None else np.zeros_like(prim.uvs)
        vertices = np.hstack([prim.positions, prim.normals, prim.tangents, prim.uvs, uv1])
        vbo = self.ctx.buffer(vertices.astype("f4").tobytes())
        ibo = self.ctx.buffer(prim.indices.astype("u4").tobytes())
        slots = {
            "base_color_tex": (material.base_color_texture, "white"),
            "metal_rough_tex": (material.metallic_roughness_texture, "white"),
            "normal_tex": (material.normal_texture, "flat_normal"),
            "occlusion_tex": (material.occlusion_texture, "white"),
            "emissive_tex": (material.emissive_texture, "white"),
        }
        textures = {
            slot: self.texture(ref) if ref else self.defaults[fallback]
            for slot, (ref, fallback) in slots.items()
        }
        is_mirror = prim.extras.get("seacabin_role") == "mirror" or prim.node_name in mirror_names
        return GpuPrimitive(
            (vbo, ibo),
            len(prim.indices),
            material,
            textures,
            is_mirror,
            prim.bounds(),
            prim.node_name,
            prim.lightmap_uvs is not None,
        )

    def camera_preset(self, name: str) -> CameraPreset:
        if name not in self.cameras:
            raise unknown_preset(name, self.cameras)
        return self.cameras[name]
