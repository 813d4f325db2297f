"""Step `sky`: the physical sky over the sea as equirectangular float EXR panoramas.

`env/sky.exr` (for IBL, without the sun disc: the sun is an analytic light at runtime, so light
is counted once) and `env/sky_display.exr` (the same sky with the disc, for the skybox). Cycles
renders Blender's physical sky texture (multiple-scattering model) with its sun put where the
sun marker points, and a large flat sea (a dielectric plane, n = 1.33) below the horizon, so the
lower hemisphere is sky reflected by water, not black. A sun lamp like the scene's (hidden from
camera rays) lights the sea: its body colour and its glint are light the sea sends, not the sun
itself, and the probes see the same sea. The display panorama shows the sky's own disc to camera
rays only, so it differs from the IBL one only on the disc. Only the world, the sea and the lamp
are rendered (no scene geometry), from the camera box centre (or 2 m above the sea at the
origin when there is none).

A world that is an Environment Texture (an equirectangular HDRI, bake/hdri_world.py) takes the
physical sky's place: the IBL panorama sees the image with its sun disc removed, the display
panorama the image as it is; `sky_disc_irradiance` then records the removed disc's irradiance.

Sky settings (type, strength, altitude, densities) come from the .blend world's sky texture when
it has a physical one, else from `SkyModel`; the sun's angles always come from the sun marker,
so the sky matches the sun lamp. Pixels are linear scene-referred radiance, RGB float32.

Equirectangular convention (glTF axes, +Y up; the same as bake.ibl.cubemap and as Cycles'
environment lookup): for a unit direction d = (x, y, z),
    u = 0.5 + atan2(z, x) / 2pi     (u = 0 and 1 look along -X, u = 0.25 along -Z,
                                      u = 0.5 along +X, u = 0.75 along +Z)
    v = acos(y) / pi                (v = 0, the top row, looks straight up +Y; v = 1 down)
with u along the columns (left to right) and v along the rows from the top of the image.
"""

from __future__ import annotations

import logging
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from seacabin.runtime.contract import Box, MarkersData, SeaMarker, SeaPlane, SkyData, SunMarker

from .. import hdri_world
from ..blender import run_blender_script
from ..errors import BakeError
from ..formats.exr import write_exr
from ..ibl.cubemap import read_panorama
from ..pipeline import StepContext

log = logging.getLogger(__name__)

NAME = "sky"
DEPENDS: tuple[str, ...] = ("markers",)
READS_BLEND = True
IBL_FILE = SkyData.IBL
DISPLAY_FILE = SkyData.DISPLAY
input_files = hdri_world.step_input_files  # an HDRI world's image is hashed into the key
MAPPING = "equirectangular, glTF axes: u = 0.5 + atan2(z, x)/2pi, v = acos(y)/pi (v = 0 on top)"


@dataclass(frozen=True)
class SkyModel:
    """The physical sky used when the .blend world has none (its own settings win otherwise)."""

    sky_type: str = "MULTIPLE_SCATTERING"  # falls back to the best physical type Blender has
    # None: sun strength / the irradiance of this sky's own disc at strength 1, measured with
    # Cycles for the sun's elevation (blender_scripts/sun_disc.py), so sky and lamp balance.
    strength: float | None = None
    altitude: float = 10.0  # m above the sea
    air_density: float = 1.0
    aerosol_density: float = 1.0
    ozone_density: float = 1.0
    sun_intensity: float = 1.0


@dataclass(frozen=True)
class SeaSurface:
    """The flat water plane that stands for the sea below the horizon."""

    color: tuple[float, float, float] = (0.01, 0.035, 0.045)  # dark blue-green body colour
    roughness: float = 0.07  # wind-ruffled but still mirror-like
    ior: float = 1.33  # water
    half_size: float = 20_000.0  # m: from 5 m up the plane's edge is 0.015 deg below the horizon
    level: float = 0.0  # glTF Y of the sea when the scene has no sea marker


@dataclass(frozen=True)
class LightPaths:
    """Cycles' path limits (its own defaults) and indirect clamp (0: none)."""

    max_bounces: int = 12
    diffuse_bounces: int = 4
    glossy_bounces: int = 4
    transmission_bounces: int = 12
    transparent_bounces: int = 8
    clamp_indirect: float = 0.0


@dataclass(frozen=True)
class Options:
    width: int = 1024  # height is width / 2
    samples: int = 128
    seed: int = 1
    denoise: bool = False  # the sky is smooth; without the denoiser the pixels stay exact
    display: bool = True  # also write env/sky_display.exr, the sky with its sun disc
    sky: SkyModel = SkyModel()
    sea: SeaSurface = SeaSurface()
    paths: LightPaths = LightPaths()
    world_map: int = 256  # importance-map size for the world (a smooth sky, no disc)
    threads: int = 0  # 0: Cycles picks
    # Cycles adaptive sampling (0: off): the sky converges in a fraction of `samples`, the
    # sea's glint takes them all.
    adaptive_threshold: float = 0.01
    adaptive_min_samples: int = 16  # before a pixel may stop (0: Cycles' own, 64 at 0.01)


PROFILES = {"preview": Options(width=256, samples=16), "final": Options()}


def gltf_to_blender(v) -> list[float]:
    """Inverse of blender_scripts/markers.to_gltf: (x, y, z)_gltf -> (x, -z, y)_blender."""
    return [float(v[0]), float(-v[2]), float(v[1])]


def sun_angles(direction) -> tuple[float, float]:
    """(elevation, rotation) in radians of Blender's sky texture for a glTF direction to the sun.

    The sky texture puts its sun along (cos e sin r, cos e cos r, sin e) in Blender axes, so e is
    the angle above the horizon and r the azimuth from Blender +Y (glTF -Z) toward +X.
    """
    d = np.asarray(gltf_to_blender(direction), dtype=np.float64)
    n = float(np.linalg.norm(d))
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"sun direction {list(direction)} has no length")
    x, y, z = d / n
    return math.asin(max(-1.0, min(1.0, z))), math.atan2(x, y)


def check_options(width: int, samples: int, where: str) -> None:
    if width < 8 or width % 2:
        raise BakeError(where, f"panorama width must be even and at least 8, got {width}")
    if samples < 1:
        raise BakeError(where, f"samples must be at least 1, got {samples}")


def sun_job(sun: SunMarker, where) -> dict:
    """The sun as the child needs it: sky-texture angles, disc size and lamp strength."""
    try:
        elevation, rotation = sun_angles(sun.direction)
    except (TypeError, ValueError) as exc:
        raise BakeError(where, f"sun marker: {exc}") from None
    if elevation < 0:
        log.warning("the sun is %.1f deg below the horizon", -math.degrees(elevation))
    return {
        "elevation": elevation,
        "rotation": rotation,
        "size": float(sun.angle),
        "strength": float(sun.strength),
        "color": [float(c) for c in sun.color],
    }


def sea_job(marker: SeaMarker | None, sea: SeaSurface) -> dict | None:
    """The water plane for the child, or None: a scene without a sea marker has no sea."""
    if marker is None:
        return None
    return dict(asdict(sea), level=float(marker.level))  # glTF Y = Blender Z


def render_job(options) -> dict:
    """The Cycles settings of a step's Options (sky or probes) as the child reads them."""
    return dict(
        asdict(options.paths),
        width=options.width,
        height=options.width // 2,
        samples=options.samples,
        seed=options.seed,
        denoise=options.denoise,
        threads=options.threads,
        world_map=options.world_map,
        adaptive_threshold=options.adaptive_threshold,
        adaptive_min_samples=options.adaptive_min_samples,
    )


def base_job(
    ctx: StepContext, mode: str, sky: SkyModel, sea: SeaSurface, hdri: dict | None = None
) -> dict:
    """`hdri`: bake/hdri_world.world_job's dict for an HDRI world, None for a physical sky."""
    markers = ctx.deps["markers"].read(MarkersData)
    return {
        "mode": mode,
        "blend": str(ctx.blend),
        "sun": sun_job(markers.sun, ctx.blend),
        "sky_defaults": asdict(sky),
        "sea": sea_job(markers.sea, sea),
        "hdri": hdri,
    }


def viewpoint(box: Box | None, sea_level: float | None) -> list[float]:
    """Where the sky is rendered from (glTF): the camera box centre, else 2 m above the sea
    (or above the floor at y = 0 when there is no sea)."""
    if box:
        centre = [(a + b) / 2 for a, b in zip(box.min, box.max, strict=True)]
        if sea_level is not None:
            centre[1] = max(centre[1], sea_level + 0.5)
        return centre
    return [0.0, (sea_level or 0.0) + 2.0, 0.0]


def horizon_radiance(pano: np.ndarray) -> list[float]:
    """Mean RGB of the two rows that touch the horizon (v = 0.5): the colour fog fades to."""
    h = pano.shape[0]
    return [float(c) for c in pano[h // 2 - 1 : h // 2 + 1].mean(axis=(0, 1))[:3]]


def run(ctx: StepContext, options: Options) -> SkyData:
    check_options(options.width, options.samples, f"bake/steps/{NAME}.py")
    markers = ctx.deps["markers"]
    box = markers.read(MarkersData).camera_box
    files = {"ibl": IBL_FILE, "display": DISPLAY_FILE if options.display else None}
    with hdri_world.world_job(markers.data) as hdri:
        job = base_job(ctx, "sky", options.sky, options.sea, hdri)
        position = viewpoint(box, job["sea"]["level"] if job["sea"] else None)
        job.update(
            render=render_job(options),
            position=gltf_to_blender(position),
            files={k: str(ctx.out_dir / v) if v else None for k, v in files.items()},
        )
        result = run_blender_script(
            "render_environment", job, Path(ctx.blend), progress=lambda f: ctx.progress(0.9 * f)
        )
    ctx.progress(0.9)
    for rel in filter(None, files.values()):  # pixels only: Cycles stamps render time and date
        write_exr(ctx.out_dir / rel, read_panorama(ctx.out_dir / rel))
    pano = read_panorama(ctx.out_dir / IBL_FILE)
    if pano.shape[1] != 2 * pano.shape[0] or not np.isfinite(pano).all():
        raise BakeError(ctx.out_dir / IBL_FILE, f"bad sky panorama {pano.shape} (or NaN/inf)")
    sky = result["sky"]
    sun = job["sun"]
    log.info(
        "sky: %s, sun %.1f deg up, azimuth %.1f deg, %dx%d, %d spp",
        sky["sky_type"],
        math.degrees(sun["elevation"]),
        math.degrees(sun["rotation"]),
        options.width,
        options.width // 2,
        options.samples,
    )
    ctx.progress(1.0)
    return SkyData(
        file=IBL_FILE,
        display_file=DISPLAY_FILE if options.display else None,
        mapping=MAPPING,
        width=options.width,
        height=options.width // 2,
        samples=options.samples,
        denoise=options.denoise,
        seed=options.seed,
        sky_type=sky["sky_type"],
        sky_source=sky["source"],
        sky_strength=sky["strength"],
        sky_disc_irradiance=sky.get("disc_irradiance"),  # measured when strength was not given
        altitude=sky["altitude"],
        sun_elevation_deg=math.degrees(sun["elevation"]),
        # Blender's sky rotation: from glTF -Z (Blender +Y) toward +X, seen from above.
        sun_azimuth_deg=math.degrees(sun["rotation"]),
        sun_disc_in_ibl=False,
        position=position,
        sea=SeaPlane(**job["sea"]) if job["sea"] else None,
        horizon_radiance=horizon_radiance(pano),
    )
