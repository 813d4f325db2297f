"""An HDRI world (bake/hdri_world.py): the sun disc leaves the image used for lighting, with
the energy the disc carried, and steps sky renders from the image in its own orientation.

Independent reference: a synthetic HDRI made here in numpy, a smooth sky plus a disc of known
radiance L and angular radius r (each pixel covered in proportion, 8x8 samples), so the disc's
irradiance on a plane facing the sun is known in closed form: E = L pi sin^2 r.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from seacabin.bake.hdri_world import remove_sun_disc
from seacabin.bake.ibl.cubemap import equirect_directions, read_panorama
from tests.conftest import build_fixture_blend

# The test scene's SUN lamp: rotation (40 deg, 0, 30 deg) XYZ in Blender, so it points from the
# scene toward (sin 40 sin 30, -sin 40 cos 30, cos 40) in Blender axes, (x, z, -y) in glTF.
S40, C40 = math.sin(math.radians(40)), math.cos(math.radians(40))
TOWARD_SUN = np.array([S40 * 0.5, C40, S40 * math.cos(math.radians(30))])
SUN_ANGLE_DEG = 3.0  # the lamp's (and the disc's) angular diameter
DISC_IRRADIANCE = 3.0  # W/m^2, the test scene's sun strength
LUMA = np.array([0.2126, 0.7152, 0.0722])


def sky_radiance(dirs: np.ndarray) -> np.ndarray:
    """A smooth sky that varies with elevation and azimuth (brighter toward +X), so a mirrored
    or shifted mapping shows; a dim ground below the horizon."""
    up = np.clip(dirs[..., 1], -1.0, 1.0)
    base = np.where(up > 0, 0.3 + 0.5 * (1 - up), 0.08)
    rgb = base[..., None] * np.array([0.6, 0.8, 1.0]) * (1.2 + 0.6 * dirs[..., 0:1])
    return rgb.astype(np.float64)


def synthetic_hdri(width: int, toward, angle_deg: float, irradiance: float) -> np.ndarray:
    """Sky plus a disc of angular diameter `angle_deg` delivering `irradiance` (W/m^2)."""
    h, ss = width // 2, 8
    d = np.asarray(toward, np.float64) / np.linalg.norm(toward)
    r = math.radians(angle_deg) / 2
    radiance = irradiance / (math.pi * math.sin(r) ** 2)
    coarse = equirect_directions(h, width)
    near = coarse @ d > math.cos(r + 2 * math.pi / h)  # only these pixels can touch the disc
    rows, cols = np.nonzero(near)
    sub = (np.arange(ss) + 0.5) / ss
    theta = (rows[:, None, None] + sub[None, :, None]) / h * np.pi
    phi = ((cols[:, None, None] + sub[None, None, :]) / width - 0.5) * 2 * np.pi
    fine = np.stack(
        np.broadcast_arrays(
            np.sin(theta) * np.cos(phi), np.cos(theta), np.sin(theta) * np.sin(phi)
        ),
        -1,
    )
    coverage = np.zeros((h, width))
    coverage[rows, cols] = (fine @ d > math.cos(r)).mean(axis=(1, 2))
    sky = sky_radiance(coarse)
    disc = radiance * np.array([1.0, 0.95, 0.9]) / np.dot(LUMA, [1.0, 0.95, 0.9])
    return (sky + coverage[..., None] * disc).astype(np.float32)


def write_hdr(path: Path, pixels: np.ndarray) -> Path:
    import OpenImageIO as oiio

    h, w, c = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), oiio.ImageSpec(w, h, c, oiio.FLOAT))
    assert out.write_image(np.ascontiguousarray(pixels, np.float32))
    out.close()
    return path


def solid_angles(h: int, w: int) -> np.ndarray:
    theta = (np.arange(h) + 0.5) / h * np.pi
    return ((2 * np.pi / w) * (np.pi / h) * np.sin(theta))[:, None]


def irradiance_toward(pano: np.ndarray, toward, within_deg: float) -> float:
    """Luminance irradiance on a plane facing `toward` from the cap `within_deg` around it."""
    h, w, _ = pano.shape
    cos = equirect_directions(h, w) @ (np.asarray(toward) / np.linalg.norm(toward))
    cap = cos > math.cos(math.radians(within_deg))
    return float(((pano @ LUMA) * cos * cap * solid_angles(h, w)).sum())


@pytest.mark.parametrize("toward", [TOWARD_SUN, (-1.0, 0.3, 0.02)], ids=["scene", "seam"])
def test_removed_energy_is_the_disc_irradiance(toward):
    """The filled cap takes away E = L pi sin^2 r (to 2%), leaves the sky there (to 10%) and
    every pixel outside the cap as it was; also for a sun on the image's left/right seam."""
    pano = synthetic_hdri(1024, toward, SUN_ANGLE_DEG, DISC_IRRADIANCE)
    out, info = remove_sun_disc(pano, toward, math.radians(SUN_ANGLE_DEG))
    removed = float(np.dot(info.irradiance, LUMA))
    assert removed == pytest.approx(DISC_IRRADIANCE, rel=0.02)
    sky = sky_radiance(equirect_directions(512, 1024))
    h, w = 512, 1024
    cos = equirect_directions(h, w) @ (np.asarray(toward) / np.linalg.norm(toward))
    cap = cos > math.cos(info.radius)
    assert info.pixels == int(cap.sum()) > 20
    assert np.array_equal(out[~cap], pano[~cap])
    np.testing.assert_allclose(out[cap] @ LUMA, sky[cap] @ LUMA, rtol=0.10)
    assert info.brightest_offset_deg < SUN_ANGLE_DEG / 2


@pytest.fixture(scope="module")
def hdri_sky(tmp_path_factory):
    """The test scene with a synthetic HDRI world, baked up to step sky (preview)."""
    from seacabin.bake.pipeline import bake
    from seacabin.runtime.bakeset import BakedSet
    from seacabin.runtime.contract import SkyData

    tmp = tmp_path_factory.mktemp("hdri")
    hdri = synthetic_hdri(512, TOWARD_SUN, SUN_ANGLE_DEG, DISC_IRRADIANCE)
    write_hdr(tmp / "sky.hdr", hdri)
    blend = build_fixture_blend(
        tmp / "test.blend", "--hdri", str(tmp / "sky.hdr"), "--sun-angle", str(SUN_ANGLE_DEG)
    )
    bake(blend, tmp / "baked", profile="preview", only="sky")
    baked = BakedSet(tmp / "baked" / "test")
    sky = baked.read(SkyData)
    ibl = read_panorama(baked.path(sky.file))
    display = read_panorama(baked.path(sky.display_file))
    return read_panorama(tmp / "sky.hdr"), sky, ibl, display


@pytest.mark.slow
def test_hdri_world_lights_without_its_disc(hdri_sky):
    """Step sky records the removed disc (E to 3%); its IBL panorama (Cycles, from the world)
    has no disc; the display panorama holds the disc's energy (to 10%: Cycles' pixel filter
    spreads it over a few pixels of a 256-px panorama)."""
    hdri, sky, ibl, display = hdri_sky
    assert sky.sky_type == "ENVIRONMENT_TEXTURE" and "sky.hdr" in sky.sky_source
    assert float(np.dot(sky.sky_disc_irradiance, LUMA)) == pytest.approx(DISC_IRRADIANCE, 0.03)
    assert irradiance_toward(ibl, TOWARD_SUN, 6.0) < 0.02 * DISC_IRRADIANCE
    disc_energy = irradiance_toward(display, TOWARD_SUN, 6.0) - irradiance_toward(
        ibl, TOWARD_SUN, 6.0
    )
    assert disc_energy == pytest.approx(DISC_IRRADIANCE, rel=0.10)


@pytest.mark.slow
def test_hdri_world_keeps_the_image_orientation(hdri_sky):
    """Above the horizon and away from the sun, the IBL panorama is the HDRI (box-downsampled
    to its size): median per-pixel luminance error under 3%, so neither mirrored nor shifted
    (the sky is 1.8x brighter toward +X than toward -X)."""
    hdri, sky, ibl, _ = hdri_sky
    h, w, _ = ibl.shape
    f = hdri.shape[0] // h
    small = hdri.reshape(h, f, w, f, 3).mean(axis=(1, 3))
    dirs = equirect_directions(h, w)
    keep = (dirs[..., 1] > 0.1) & (dirs @ TOWARD_SUN < math.cos(math.radians(10)))
    error = np.abs(ibl @ LUMA - small @ LUMA) / (small @ LUMA)
    assert float(np.median(error[keep])) < 0.03


def _bad_hdri_blend(tmp: Path, kind: str) -> tuple[Path, Path]:
    image = tmp / f"{kind}.hdr"
    pixels = synthetic_hdri(64, TOWARD_SUN, 10.0, DISC_IRRADIANCE)
    if kind == "nan":
        pixels[5, 7, 1] = np.nan
        write_hdr(image.with_suffix(".exr"), pixels)  # RGBE cannot hold a NaN; EXR can
        image = image.with_suffix(".exr")
    elif kind == "square":
        write_hdr(image, pixels[:, :32])
    else:
        write_hdr(image, pixels)
    blend = build_fixture_blend(tmp / f"{kind}.blend", "--hdri", str(image))
    if kind == "missing":  # Blender loads only an image that exists: removed once it is saved
        image.unlink()
    return blend, image


@pytest.mark.slow
@pytest.mark.parametrize(
    "kind, problem",
    [("missing", "does not exist"), ("nan", "NaN"), ("square", "not 2:1")],
)
def test_bad_hdri_is_one_line_naming_it(tmp_path, capsys, kind, problem):
    """A missing, NaN-holding or non-2:1 HDRI stops the bake at step markers (before Cycles):
    exit 2, one line on stderr naming the image and the problem."""
    from seacabin.bake.cli import main

    blend, image = _bad_hdri_blend(tmp_path, kind)
    code = main([str(blend), "--out", str(tmp_path / "baked"), "--only", "markers"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2
    assert len(err) == 1, err
    assert str(image) in err[0] and problem in err[0], err[0]
    assert not (tmp_path / "baked" / "test").exists()


@pytest.mark.slow
def test_an_hdri_claiming_a_huge_size_is_refused_from_its_header(tmp_path):
    """An 8x8 EXR whose header claims 16384x8192 RGBA (2 GiB decoded) stops the bake at step
    markers with one line naming it, before decoding: peak RSS of the bake under 1 GiB."""
    from tests.peak_rss import run_measured
    from tests.runtime.test_hostile_images import exr_claiming

    blend, image = _bad_hdri_blend(tmp_path, "nan")  # an .exr the .blend names
    exr_claiming(image, 16384, 8192, channels=4)  # rewritten after Blender saved the .blend
    cmd = [sys.executable, "-m", "seacabin.bake.cli", str(blend), "--out", str(tmp_path / "baked")]
    status, output, peak_mib = run_measured(
        [*cmd, "--only", "markers"], tmp_path / "seacabin.bake.log"
    )
    err = [line for line in output.splitlines() if line.strip()]
    assert status == 2, output
    assert err == [
        f"seacabin-bake: error: {image}: panorama is 16384x8192, more than 1024 MiB decoded"
    ]
    assert peak_mib < 1024, f"peak RSS {peak_mib:.0f} MiB"
    assert not (tmp_path / "baked" / "test").exists()
