"""An HDRI world: the .blend's world is an Environment Texture (an equirectangular HDR image)
instead of a physical sky. Steps `sky`, `probes` and `lightmap` render with it; the sun stays
the SUN lamp (an analytic light at runtime, shadowed by the baked shadow map).

Light counted once: the photographed sun in the image would light everything a second time
through the IBL. The image used for lighting is the HDRI with its sun disc removed:

1. the disc is the cap of pixels whose centres lie within R of the SUN lamp's direction,
   R = max(1.5 x the lamp's angular radius, the radius + 2 pixel pitches) (a photographed disc
   is a little wider than the lamp's nominal angle: lens glare, filtering);
2. those pixels are filled from the sky around the cap by OpenImageIO's push-pull hole filling
   (`ImageBufAlgo.fillholes_pushpull`), on a copy rolled so the sun sits in the middle column:
   the fill then never meets the image's left/right seam;
3. the removed energy, sum over the cap of (before - after) x cos(angle to the sun) x the
   pixel's solid angle (2pi/W)(pi/H) sin(theta), is the disc's irradiance on a plane facing
   the sun. The bake reports it beside the SUN lamp's strength (the two should agree when the
   lamp was set from the photograph) and records it as `sky_disc_irradiance` at strength 1.

Camera rays (the display panorama, the viewer's skybox) still see the image with its disc.
The image's pixels are hashed into the keys of the steps that read it (`input_files`), so an
edited HDRI reruns them although the .blend did not change.
"""

from __future__ import annotations

import logging
import math
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import BakeError
from .formats.exr import write_exr
from .ibl.cubemap import equirect_directions, read_panorama

log = logging.getLogger(__name__)

IBL_NAME = "hdri_ibl.exr"
# A warning, not an error: an HDRI may have no visible sun (overcast) or the artist may move
# the lamp on purpose; the disc is removed where the lamp is.
MISALIGNED_DEGREES = 2.0


@dataclass(frozen=True)
class DiscRemoval:
    radius: float  # radians, of the cap that was filled
    pixels: int
    irradiance: tuple[float, float, float]  # RGB W/m^2 removed, at Background strength 1
    brightest_offset_deg: float  # the image's brightest pixel, from the lamp's direction


def cap_radius(sun_angle: float, height: int) -> float:
    """R of step 1: the cap the fill replaces (radians)."""
    radius, pitch = 0.5 * sun_angle, math.pi / height
    return max(1.5 * radius, radius + 2.0 * pitch)


def pixel_solid_angles(height: int, width: int) -> np.ndarray:
    """(height, 1) solid angle of each pixel of a row: (2pi/W)(pi/H) sin(theta)."""
    theta = (np.arange(height) + 0.5) / height * np.pi
    return ((2.0 * np.pi / width) * (np.pi / height) * np.sin(theta))[:, None]


def remove_sun_disc(
    pano: np.ndarray, toward_sun, sun_angle: float
) -> tuple[np.ndarray, DiscRemoval]:
    """The panorama with the cap around `toward_sun` (glTF axes) filled from its surroundings."""
    import OpenImageIO as oiio

    h, w, _ = pano.shape
    d = np.asarray(toward_sun, np.float64)
    d = d / np.linalg.norm(d)
    dirs = equirect_directions(h, w)
    cos_to_sun = dirs @ d
    radius = cap_radius(sun_angle, h)
    cap = cos_to_sun > math.cos(radius)
    # Roll the sun's column to the middle, so the push-pull fill sees sky on both sides.
    sun_col = int(np.argmax(cos_to_sun.max(axis=0)))
    shift = w // 2 - sun_col
    # Push-pull reads associated alpha: a hole is alpha 0 with its colour 0 too.
    keep = np.where(np.roll(cap, shift, axis=1), 0.0, 1.0).astype(np.float32)[..., None]
    rgba = np.concatenate([np.roll(pano, shift, axis=1) * keep, keep], axis=-1)
    holes = oiio.ImageBuf(np.ascontiguousarray(rgba))
    filled = oiio.ImageBufAlgo.fillholes_pushpull(holes)
    if filled.has_error:
        raise RuntimeError(f"fillholes_pushpull: {filled.geterror()}")
    fill = np.roll(np.asarray(filled.get_pixels(oiio.FLOAT))[..., :3], -shift, axis=1)
    out = np.where(cap[..., None], fill, pano).astype(np.float32)
    weight = (np.clip(cos_to_sun, 0.0, None) * pixel_solid_angles(h, w))[..., None]
    removed = ((pano - out) * weight * cap[..., None]).sum(axis=(0, 1))
    luminance = pano @ np.array([0.2126, 0.7152, 0.0722])
    brightest = dirs[np.unravel_index(int(np.argmax(luminance)), luminance.shape)]
    offset = math.degrees(math.acos(float(np.clip(brightest @ d, -1.0, 1.0))))
    info = DiscRemoval(
        radius=radius,
        pixels=int(cap.sum()),
        irradiance=tuple(float(v) for v in removed),
        brightest_offset_deg=offset,
    )
    return out, info


def hdri_of(markers: dict) -> dict | None:
    """The markers' world HDRI ({file, strength}), or None for a physical-sky world."""
    return markers.get("world_hdri")


def input_files(markers: dict) -> list[Path]:
    """Files outside the .blend that the world reads (hashed into the step keys)."""
    hdri = hdri_of(markers)
    if not hdri:
        return []
    if not Path(hdri["file"]).is_file():
        raise BakeError(hdri["file"], "world HDRI not found")
    return [Path(hdri["file"])]


def step_input_files(deps) -> list[Path]:
    """`input_files` for a step that depends on `markers` (sky, probes, lightmap)."""
    return input_files(deps["markers"].data)


@contextmanager
def world_job(markers: dict) -> Iterator[dict | None]:
    """The world part of a render job: None for a physical sky; for an HDRI the image for
    camera rays (`display`), the disc-less one for every other ray (`ibl`, written to a
    temporary folder that lives as long as the block), strength and the removal's numbers."""
    hdri = hdri_of(markers)
    if hdri is None:
        yield None
        return
    sun = markers["sun"]
    pano = read_panorama(hdri["file"])
    ibl, removal = remove_sun_disc(pano, sun["direction"], float(sun.get("angle") or 0.0))
    strength = float(hdri["strength"])
    e = [strength * v for v in removal.irradiance]
    log.info(
        "%s: sun disc removed (%d px within %.2f deg): %.4g W/m^2 at strength %.3g; "
        "the SUN lamp gives %.4g W/m^2",
        Path(hdri["file"]).name,
        removal.pixels,
        math.degrees(removal.radius),
        float(np.dot(e, (0.2126, 0.7152, 0.0722))),
        strength,
        float(sun.get("strength", 0.0)),
    )
    if removal.brightest_offset_deg > MISALIGNED_DEGREES:
        log.warning(
            "%s: its brightest pixel is %.1f deg from the SUN lamp '%s'; aim the lamp at the "
            "image's sun so its disc is the one removed",
            hdri["file"],
            removal.brightest_offset_deg,
            sun.get("name", "?"),
        )
    with tempfile.TemporaryDirectory(prefix="seacabin-hdri-") as tmp:
        path = Path(tmp) / IBL_NAME
        write_exr(path, ibl)
        yield {
            "display": str(Path(hdri["file"]).resolve()),
            "ibl": str(path),
            "strength": strength,
            "name": Path(hdri["file"]).name,
            "removed_irradiance": list(removal.irradiance),
            "cap_radius": removal.radius,
        }


def as_file_refs(hdri: dict | None) -> tuple[dict | None, dict[str, Path]]:
    """`hdri` for a CyclesJob (bake/cycles_jobs.py): its images as file references, and the
    inputs they name, so an executor on another machine ships them along."""
    from .cycles_jobs import file_ref

    if hdri is None:
        return None, {}
    names = {"ibl": "hdri_ibl", "display": "hdri_display"}
    refs = dict(hdri, **{key: file_ref(name) for key, name in names.items()})
    return refs, {name: Path(hdri[key]) for key, name in names.items()}
