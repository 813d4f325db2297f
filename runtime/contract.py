"""The bake contract: what baked/<scene>/manifest.json holds, as typed records.

One frozen dataclass per bake step's manifest data (`steps.<step>.data`). The bake's steps
return these records and the pipeline serialises them with `encode`; the runtime reads them
with `BakedSet.read(ShadowData)`, which `decode`s and checks every field. So no key and no
default is spelled on both sides, and a damaged manifest fails with one line naming the key
path, e.g. `manifest.json: steps.shadow.data.bias: missing; run `make bake``.

Adding a field is one line here (plus the step that fills it); a record, its class and its entry
in RECORDS. A field is required unless it is declared with `optional()` (absent in the JSON
means None, and None is omitted). The codec itself is runtime/record_codec.py.
Vectors are glTF world coordinates (metres, +Y up); matrices are row-major, applied as M @ v.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

# The codec is re-exported: readers and writers of the contract import everything from here.
from .record_codec import FIX, BakedSetError, decode, encode, optional  # noqa: F401

SCHEMA_VERSION = 1

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]
Mat4 = tuple[Vec4, Vec4, Vec4, Vec4]
JSON = Any  # free-form JSON (reports for people, never read by the runtime)


# --- markers (bake/steps/markers.py, from blender_scripts/markers.py) -------------------------


@dataclass(frozen=True)
class Box:
    min: Vec3
    max: Vec3


@dataclass(frozen=True)
class SunMarker:
    name: str
    direction: Vec3  # unit vector from the scene toward the sun
    color: Vec3  # linear RGB
    strength: float  # irradiance on a plane facing the sun, W/m^2 (Blender sun strength)
    angle: float  # angular diameter, radians


@dataclass(frozen=True)
class MirrorMarker:
    name: str
    normal: Vec3  # toward the room
    center: Vec3
    plane: Vec4  # n.x + d = 0
    corners: tuple[Vec3, ...]


@dataclass(frozen=True)
class SeaMarker:
    """The sea object's settings; the ocean step's Options fill what the scene leaves out."""

    level: float  # world Y of the mean surface, m
    wind_direction: Vec2  # unit (x, z), where the wind blows to
    extent: float | None = optional()
    wind_speed: float | None = optional()
    amplitude: float | None = optional()
    choppiness: float | None = optional()
    patch_size: float | None = optional()


@dataclass(frozen=True)
class ProbeMarker:
    name: str
    position: Vec3
    box: Box  # influence box


@dataclass(frozen=True)
class CameraPreset:
    name: str
    order: int
    position: Vec3
    forward: Vec3
    up: Vec3
    yfov: float  # vertical field of view, radians
    near: float
    far: float


@dataclass(frozen=True)
class WorldHdri:
    """A world lit by an Environment Texture (bake/hdri_world.py) instead of a physical sky."""

    file: str  # the equirectangular HDR image, absolute
    strength: float  # the world Background's strength


@dataclass(frozen=True)
class MarkersData:
    STEP: ClassVar[str] = "markers"
    sun: SunMarker
    mirrors: tuple[MirrorMarker, ...]
    sea: SeaMarker | None
    camera_box: Box | None
    probes: tuple[ProbeMarker, ...]
    cameras: tuple[CameraPreset, ...]
    world_hdri: WorldHdri | None = optional()  # None: a physical sky


# --- geometry -------------------------------------------------------------------------------


@dataclass(frozen=True)
class MaterialFiles:
    base_color: str
    normal: str
    arm: str  # R = occlusion, G = roughness, B = metallic
    emissive: str | None  # sRGB emission over its brightest texel; None: emits nothing
    emissive_strength: float  # KHR_materials_emissive_strength


@dataclass(frozen=True)
class LightmapAtlas:
    """The scene's second UV set (TEXCOORD_1): one xatlas atlas for every static mesh."""

    size: int  # texels per side of the square atlas
    texels_per_metre: float
    padding: int  # texels between charts


@dataclass(frozen=True)
class SceneData:
    STEP: ClassVar[str] = "scene"
    GLTF: ClassVar[str] = "scene.gltf"
    gltf: str
    light_units: str
    materials: dict[str, MaterialFiles]
    untextured_materials: tuple[str, ...]
    zero_tangents_replaced: int
    meshes: JSON  # per-mesh cleanup and UV report
    lightmap_atlas: LightmapAtlas | None = optional()  # None: the meshes have no TEXCOORD_1


@dataclass(frozen=True)
class UsdData:
    STEP: ClassVar[str] = "usd"
    FILE: ClassVar[str] = "scene.usda"
    usd: str
    meshes: int
    materials: int


# --- sun shadow -----------------------------------------------------------------------------


@dataclass(frozen=True)
class ShadowBias:
    unit: str
    constant: float  # texels along the light ray
    slope: float  # texels along the ray, times tan(incidence)
    normal_offset: float  # texels along the normal, times sin(incidence)


@dataclass(frozen=True)
class LampShadow:
    """A static lamp's baked distance cube (bake/lamp_cubes.py), read by runtime/lamp_shadows.py."""

    name: str
    type: str
    map: str
    size: int  # face size
    position: Vec3
    radius: float  # m: the lamp's sphere; surfaces inside it do not cast
    faces: str
    encoding: str


@dataclass(frozen=True)
class ShadowData:
    STEP: ClassVar[str] = "shadow"
    MAP: ClassVar[str] = "shadow/sun_depth.exr"
    map: str
    size: tuple[int, int]
    encoding: str
    matrix_layout: str
    view: Mat4
    proj: Mat4
    view_proj: Mat4
    eye: Vec3
    sun_direction: Vec3
    sun_angle: float
    near: float
    far: float
    depth_range: float
    extent: Vec2
    texel_size: float
    texel_size_xy: Vec2
    receiver_box: Box
    bias: ShadowBias
    pcf_radius: float  # texels
    lamps: tuple[LampShadow, ...]


# --- ocean ----------------------------------------------------------------------------------

# m/s (U10): the wind the bake assumes when the sea marker sets none, and the one the viewer's
# panel shows for a set baked without an ocean.
DEFAULT_WIND_SPEED = 7.0


@dataclass(frozen=True)
class OceanCascade:
    patch_size: float  # m
    k_min: float  # rad/m
    k_max: float | None  # rad/m; None: no upper limit
    rms_height: float  # m, expected from the spectrum


@dataclass(frozen=True)
class OceanData:
    STEP: ClassVar[str] = "ocean"
    H0: ClassVar[str] = "ocean/h0.exr"
    file: str
    layout: str
    n: int
    cascades: tuple[OceanCascade, ...]
    spectrum: str
    seed: int
    gravity: float
    level: float
    extent: float
    wind_speed: float
    wind_direction: Vec2
    amplitude: float
    choppiness: float
    patch_size: float
    suppression_length: float
    upwind: float
    significant_wave_height: float
    unresolved_slope_variance: float


@dataclass(frozen=True)
class NothingBaked:
    """The one shape of a step's data when it had nothing to bake: {"file": null, "reason"}.
    Each such step has its subclass (its STEP), listed in EMPTY_RECORD_OF_STEP."""

    STEP: ClassVar[str]
    file: None
    reason: str


@dataclass(frozen=True)
class NoOceanData(NothingBaked):
    """The ocean step's data for a scene without a sea marker: no spectrum, no ocean drawn."""

    STEP: ClassVar[str] = "ocean"


# --- environment ----------------------------------------------------------------------------


@dataclass(frozen=True)
class SeaPlane:
    color: Vec3
    roughness: float
    ior: float
    half_size: float
    level: float


@dataclass(frozen=True)
class SkyData:
    STEP: ClassVar[str] = "sky"
    IBL: ClassVar[str] = "env/sky.exr"
    DISPLAY: ClassVar[str] = "env/sky_display.exr"
    file: str
    display_file: str | None
    mapping: str
    width: int
    height: int
    samples: int
    denoise: bool
    seed: int
    sky_type: str
    sky_source: str
    sky_strength: float
    sky_disc_irradiance: Vec3 | None  # RGB W/m^2 of the sky's own disc at strength 1, if measured
    altitude: float
    sun_elevation_deg: float
    sun_azimuth_deg: float
    sun_disc_in_ibl: bool
    position: Vec3
    sea: SeaPlane | None  # None: the scene has no sea marker
    horizon_radiance: Vec3


@dataclass(frozen=True)
class ProbePanorama:
    name: str
    position: Vec3
    box: Box
    file: str


@dataclass(frozen=True)
class ProbesData:
    STEP: ClassVar[str] = "probes"
    width: int
    height: int
    samples: int
    denoise: bool
    mapping: str
    probes: tuple[ProbePanorama, ...]
    sky_type: str | None = optional()  # absent when there is no probe


@dataclass(frozen=True)
class IblEnvironment:
    """One environment's IBL files (ibl/<env>/{cubemap,specular,irradiance}.ktx2, sh9.json)."""

    files: tuple[str, ...]
    size: int
    specular_levels: int  # mip m holds perceptual roughness m / (levels - 1)
    samples: int
    sh9_irradiance: tuple[Vec3, ...]  # E/pi convention


@dataclass(frozen=True)
class IblSky(IblEnvironment):
    horizon_radiance: Vec3 | None = optional()  # mean radiance at the horizon (fog colour)
    display: str | None = optional()  # the skybox cube, with the sun disc


@dataclass(frozen=True)
class IblProbe(IblEnvironment):
    name: str
    position: Vec3
    box: Box  # influence box (box projection)


@dataclass(frozen=True)
class LightmapData:
    """Step `lightmap`: E / pi of the diffuse light the runtime does not compute (all but the
    direct sun and lamp light), float32 RGB, sampled through TEXCOORD_1 (top row at v = 0)."""

    STEP: ClassVar[str] = "lightmap"
    FILE: ClassVar[str] = "lightmap/lightmap.exr"
    file: str
    size: tuple[int, int]  # width, height in texels
    texcoord: int  # the glTF TEXCOORD_n it is sampled through
    texels_per_metre: float
    samples: int  # Cycles samples per texel and pass
    denoised: bool
    covered: float  # fraction of texels that charts cover
    encoding: str
    holds: str
    meshes: tuple[str, ...]


@dataclass(frozen=True)
class NoLightmapData(NothingBaked):
    """The lightmap step's data when the scene step laid out no atlas: probes light everything."""

    STEP: ClassVar[str] = "lightmap"


@dataclass(frozen=True)
class IblData:
    STEP: ClassVar[str] = "ibl"
    sky: IblSky
    probes: tuple[IblProbe, ...]


@dataclass(frozen=True)
class BrdfLutData:
    STEP: ClassVar[str] = "brdf_lut"
    FILE: ClassVar[str] = "ibl/brdf_lut.ktx2"
    file: str
    size: int
    format: str
    u: str
    v: str
    r: str
    g: str


RECORDS: tuple[type, ...] = (
    MarkersData,
    SceneData,
    UsdData,
    ShadowData,
    OceanData,
    SkyData,
    LightmapData,
    ProbesData,
    IblData,
    BrdfLutData,
)
RECORD_OF_STEP: dict[str, type] = {r.STEP: r for r in RECORDS}
# A step that had nothing to bake records a NothingBaked instead of its data.
EMPTY_RECORD_OF_STEP: dict[str, type] = {
    NoOceanData.STEP: NoOceanData,
    NoLightmapData.STEP: NoLightmapData,
}


def record_for(step: str, data: Any) -> type:
    """The record that `data` of `step` is: its empty one when it says "file": null."""
    empty = EMPTY_RECORD_OF_STEP.get(step)
    if empty is not None and isinstance(data, dict) and "file" in data and data["file"] is None:
        return empty
    return RECORD_OF_STEP[step]
