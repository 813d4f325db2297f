"""Steps `sky` and `probes`: Cycles panoramas checked against physics, not against themselves.

The fixture (tests/fixtures/build_probe_scene.py) has a sun lamp 30 deg up at sky azimuth
120 deg, 3 W/m^2, 6 deg wide; a Lambertian ground (albedo 0.5) under Probe_Open; emissive
markers at glTF +X (red) and +Z (green); an integrating sphere around Probe_Furnace. Panoramas
are tiny (sky 128x64, probes 64x32, 8 samples), so tolerances allow for a few percent of noise.

The equirectangular convention under test (glTF axes, from the steps' docstrings, written out
here independently of the code): u = 0.5 + atan2(z, x) / 2pi, v = acos(y) / pi, v = 0 on top.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from seacabin.bake.errors import BakeError
from seacabin.bake.pipeline import StepContext, StepResult
from seacabin.bake.steps import markers as markers_step
from seacabin.bake.steps import probes as probes_step
from seacabin.bake.steps import sky as sky_step
from seacabin.runtime.contract import MarkersData, SunMarker, encode
from tests.conftest import build_fixture_blend

pytestmark = pytest.mark.slow

SUN_ELEVATION, SUN_ROTATION, SUN_STRENGTH = math.radians(30.0), math.radians(120.0), 3.0
RHO = 0.5  # ground and integrating-sphere albedo in the fixture
LUMA = np.array([0.2126, 0.7152, 0.0722])


def to_gltf(v) -> np.ndarray:
    return np.array([v[0], v[2], -v[1]], dtype=np.float64)


SUN = to_gltf(
    (
        math.cos(SUN_ELEVATION) * math.sin(SUN_ROTATION),
        math.cos(SUN_ELEVATION) * math.cos(SUN_ROTATION),
        math.sin(SUN_ELEVATION),
    )
)


def read(path: Path) -> np.ndarray:
    buf = oiio.ImageBuf(str(path))
    return buf.get_pixels(oiio.FLOAT)[..., :3].astype(np.float64)


def pixel_dirs(h: int, w: int) -> np.ndarray:
    """Unit directions through pixel centres, from the convention in the module docstring."""
    theta = (np.arange(h) + 0.5)[:, None] / h * np.pi
    phi = ((np.arange(w) + 0.5)[None, :] / w - 0.5) * 2 * np.pi
    st = np.sin(theta)
    return np.stack(np.broadcast_arrays(st * np.cos(phi), np.cos(theta), st * np.sin(phi)), -1)


def pixel_of(d, h: int, w: int) -> tuple[int, int]:
    d = np.asarray(d, dtype=np.float64) / np.linalg.norm(d)
    u = 0.5 + math.atan2(d[2], d[0]) / (2 * math.pi)
    v = math.acos(d[1]) / math.pi
    return int(v * h), int(u * w) % w


def solid_angles(h: int, w: int) -> np.ndarray:
    """Pixel solid angles, sin(theta) dtheta dphi (they sum to 4 pi)."""
    theta = (np.arange(h) + 0.5) / h * np.pi
    return np.repeat((np.sin(theta) * (np.pi / h) * (2 * np.pi / w))[:, None], w, axis=1)


def angle_deg(dirs: np.ndarray, d: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(dirs @ d, -1.0, 1.0)))


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("env")
    blend = build_fixture_blend(tmp / "probe.blend", script="build_probe_scene.py")
    data = encode(markers_step.run(StepContext(blend, "probe", tmp / "markers", {}), None))
    deps = {"markers": StepResult("markers", "-", tmp / "markers", {}, data, {})}
    sky_opt = replace(sky_step.PROFILES["preview"], width=128, samples=8)
    probe_opt = replace(probes_step.PROFILES["preview"], width=64, samples=8)
    sky_dir, probe_dir = tmp / "sky", tmp / "probes"
    sky_dir.mkdir()
    probe_dir.mkdir()
    sky_data = encode(sky_step.run(StepContext(blend, "probe", sky_dir, deps), sky_opt))
    probe_data = encode(probes_step.run(StepContext(blend, "probe", probe_dir, deps), probe_opt))
    probes = {p["name"]: read(probe_dir / p["file"]) for p in probe_data["probes"]}
    return {
        "markers": data,
        "sky": sky_data,
        "ibl": read(sky_dir / sky_data["file"]),
        "display": read(sky_dir / sky_data["display_file"]),
        "probe_data": probe_data,
        "probes": probes,
        "probe_options": probe_opt,
    }


def test_sun_angles_invert_the_sky_texture_convention():
    """Blender's sky puts its sun along (cos e sin r, cos e cos r, sin e): recover (e, r)."""
    for e_deg in (-5.0, 0.0, 24.0, 60.0, 89.0):
        for r_deg in (-170.0, -90.0, 0.0, 28.0, 120.0, 179.0):
            e, r = math.radians(e_deg), math.radians(r_deg)
            d = to_gltf((math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e)))
            got_e, got_r = sky_step.sun_angles(d * 3.0)  # any length
            assert got_e == pytest.approx(e, abs=1e-9)
            assert got_r == pytest.approx(r, abs=1e-9)


def test_bad_input_is_one_clear_error():
    with pytest.raises(BakeError, match="no length"):
        sky_step.sun_job(SunMarker("Sun", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 1.0, 0.0), "x.blend")
    with pytest.raises(BakeError, match="width"):
        sky_step.check_options(255, 16, "bake/steps/sky.py")


def test_sky_data_names_the_model_and_the_marker_sun(env):
    """The sky's sun is the lamp's (30 deg up at azimuth 120 deg; the contract checks that the
    world agrees with the lamp)."""
    sky = env["sky"]
    assert sky["sky_type"] == "MULTIPLE_SCATTERING" and sky["sky_source"] == "blend world"
    assert sky["sun_elevation_deg"] == pytest.approx(30.0, abs=1e-3)
    assert sky["sun_azimuth_deg"] == pytest.approx(120.0, abs=1e-3)
    assert sky["sky_strength"] == pytest.approx(SUN_STRENGTH / 143.5, rel=1e-6)
    assert env["ibl"].shape == (64, 128, 3) and env["display"].shape == (64, 128, 3)
    assert np.isfinite(env["ibl"]).all() and (env["ibl"] >= 0).all()
    # Fog colour: the rows touching the horizon, neither black nor the disc.
    h = np.asarray(sky["horizon_radiance"])
    assert (h > 0).all() and (h < 10 * env["ibl"].mean()).all()


def test_ibl_sky_has_no_sun_disc_but_the_display_sky_does(env):
    """Light counted once. Around the sun the disc-less sky is only the Mie aureole: measured
    peak/annulus ratio 2.2, asserted < 4. The disc (radiance ~1e4 x the sky, covering ~40% of a
    2.8 deg pixel here) makes the display panorama > 100 x brighter there (measured 1700 x)."""
    dirs = pixel_dirs(64, 128)
    ang = angle_deg(dirs, SUN)
    li, ld = env["ibl"] @ LUMA, env["display"] @ LUMA
    annulus = li[(ang > 10) & (ang < 20)].mean()
    assert li[ang < 6].max() < 4.0 * annulus
    assert ld[ang < 6].max() > 100.0 * annulus


def test_display_disc_lies_where_the_sun_marker_points(env):
    """The display panorama differs from the IBL one only on the disc (the sea is lit by the
    same lamp in both): the difference is centred on the marker direction within a pixel
    (2.8 deg; measured 0.07 deg), its brightest pixel the one the convention predicts."""
    dirs = pixel_dirs(64, 128)
    disc = np.clip((env["display"] - env["ibl"]) @ LUMA, 0, None)
    centre = (disc[..., None] * dirs).sum(axis=(0, 1))
    assert angle_deg(centre / np.linalg.norm(centre), SUN) < 2.8
    row, col = np.unravel_index(np.argmax(disc), disc.shape)
    prow, pcol = pixel_of(SUN, 64, 128)
    assert abs(row - prow) <= 1 and min(abs(col - pcol), 128 - abs(col - pcol)) <= 1


def test_sky_is_brighter_toward_the_sun_near_the_horizon(env):
    """Mie scattering peaks forward: at 2-15 deg elevation the sky within 45 deg of the sun's
    azimuth is brighter than the opposite one (Rayleigh alone, 1 + cos^2, would be symmetric).
    Measured 1.54; asserted > 1.25."""
    dirs = pixel_dirs(64, 128)
    elev = np.degrees(np.arcsin(dirs[..., 1]))
    az = np.arctan2(dirs[..., 2], dirs[..., 0])
    dist = np.degrees(np.abs((az - math.atan2(SUN[2], SUN[0]) + np.pi) % (2 * np.pi) - np.pi))
    band = (elev > 2) & (elev < 15)
    li = env["ibl"] @ LUMA
    assert li[band & (dist < 45)].mean() > 1.25 * li[band & (dist > 135)].mean()


def fresnel_water(cos_i: np.ndarray, n: float = 1.33) -> np.ndarray:
    """Unpolarised Fresnel reflectance of a dielectric (Born & Wolf, eq. 1.5.20-21)."""
    sin_t = np.sqrt(1 - cos_i**2) / n
    cos_t = np.sqrt(1 - sin_t**2)
    rs = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    rp = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return (rs**2 + rp**2) / 2


def test_lower_hemisphere_is_sea_reflecting_the_sky_by_fresnel(env):
    """A flat sea of water (n = 1.33) over a dark Lambertian body seen from above, away from the
    sun's glint (> 90 deg in azimuth from the sun):
        L_sea(-d) = F(90 deg - d) L_sky(+d) + B0 (1 - F) / (1 - F0),
    the mirrored sky times the row-averaged Fresnel reflectance, plus the body's light, which
    only the part of it the interface lets out (1 - F; Principled's energy-conserving layering)
    and is measured straight down as B0 = L(nadir) - F0 L(zenith). Rows 3-45 deg below the
    horizon within 4% (measured 0-1.1%). The sea is darker than the sky, never black, and far
    brighter grazing than straight down: > 4x (measured 7x)."""
    ibl = env["ibl"]
    h, w = ibl.shape[:2]
    dirs = pixel_dirs(h, w)
    elev = np.degrees(np.arcsin(dirs[..., 1]))
    az = np.arctan2(dirs[0, :, 2], dirs[0, :, 0])
    away = np.abs((az - math.atan2(SUN[2], SUN[0]) + np.pi) % (2 * np.pi) - np.pi) > np.pi / 2
    lum = ibl @ LUMA
    f0 = float(fresnel_water(np.array(1.0)))
    body = lum[elev < -75].mean() - f0 * lum[elev > 75].mean()
    checked = 0
    for row in range(h // 2 - 16, h // 2 - 1):  # sky rows at 3 .. 45 deg
        el = (0.5 - (row + 0.5) / h) * 180.0
        sub = np.radians(np.linspace(el - 90.0 / h, el + 90.0 / h, 17))
        f = fresnel_water(np.sin(sub)).mean()
        expected = f * lum[row, away].mean() + body * (1 - f) / (1 - f0)
        assert lum[h - 1 - row, away].mean() == pytest.approx(expected, rel=0.04), f"{el:.1f} deg"
        checked += 1
    assert checked == 15
    sa = solid_angles(h, w)
    upper, lower = slice(0, h // 2), slice(h // 2, h)
    sky_mean = (lum[upper] * sa[upper]).sum() / sa[upper].sum()
    sea_mean = (lum[lower] * sa[lower]).sum() / sa[lower].sum()
    assert 0 < sea_mean < sky_mean and lum[lower].min() > 0
    assert lum[(elev < -2) & (elev > -10)].mean() > 4 * lum[elev < -60].mean()


def test_probe_panorama_orientation_follows_the_convention(env):
    """Red marker at glTF +X of Probe_Open shows at u = 0.5 (centre), green at glTF +Z at
    u = 0.75, both on the horizon row; +Y (top rows) is sky, the bottom rows the grey ground."""
    pano = env["probes"]["Probe_Open"]
    h, w = pano.shape[:2]
    probe = next(p for p in env["probe_data"]["probes"] if p["name"] == "Probe_Open")
    pos = np.asarray(probe["position"])
    for channel, at in ((0, to_gltf((4, 0, 1))), (1, to_gltf((0, -4, 1)))):
        score = pano[..., channel] - pano[..., 2]
        row, col = np.unravel_index(np.argmax(score), score.shape)
        prow, pcol = pixel_of(at - pos, h, w)
        assert abs(row - prow) <= 1 and min(abs(col - pcol), w - abs(col - pcol)) <= 1
        assert score[row, col] > 5.0  # the marker's radiance is 20; sky and ground < 1
    top, bottom = pano[:4].reshape(-1, 3), pano[-4:].reshape(-1, 3)
    assert (top[:, 2] > top[:, 0]).mean() > 0.95  # blue sky overhead
    grey = bottom.max(axis=1) / bottom.min(axis=1)
    assert np.median(grey) < 1.5  # a grey ground below, lit by the sun and the bluish sky


def test_probe_ground_radiance_is_sun_plus_sky_irradiance(env):
    """Lambert: the ground under Probe_Open has L = rho / pi * (E_sun sin(elevation) + E_sky),
    E_sky = integral of the sky panorama's upper half times cos(zenith angle) (the sun lamp's
    strength is irradiance, W/m^2). Pixels looking > 60 deg down; within 4% (measured 0.3%)."""
    ibl = env["ibl"]
    dirs = pixel_dirs(*ibl.shape[:2])
    cos_z = np.clip(dirs[..., 1], 0, None) * solid_angles(*ibl.shape[:2])
    e_sky = (ibl * cos_z[..., None]).sum(axis=(0, 1))
    expected = RHO / math.pi * (SUN_STRENGTH * math.sin(SUN_ELEVATION) + e_sky)
    pano = env["probes"]["Probe_Open"]
    down = np.degrees(np.arcsin(pixel_dirs(*pano.shape[:2])[..., 1])) < -60
    np.testing.assert_allclose(pano[down].mean(axis=0), expected, rtol=0.04)


def test_probe_sees_the_sky_of_the_sky_step_without_the_sun(env):
    """Same world in both steps: above 30 deg the probe (64 px) and the sky panorama (128 px,
    averaged 2x2 with solid-angle weights onto the probe's pixels) agree within 3% (the same
    pixels would agree to 0.1%). Around the sun the probe shows no disc (the lamp is hidden
    from camera rays, the sky's disc is off): peak < 4 x the 10-20 deg annulus (measured 2.0)."""
    pano, ibl = env["probes"]["Probe_Open"], env["ibl"]
    h, w = pano.shape[:2]
    sa = solid_angles(*ibl.shape[:2])[..., None]
    blocks = (ibl * sa).reshape(h, 2, w, 2, 3).sum(axis=(1, 3))
    coarse = blocks / sa.reshape(h, 2, w, 2, 1).sum(axis=(1, 3))
    up = np.degrees(np.arcsin(pixel_dirs(h, w)[..., 1])) > 30
    wt = solid_angles(h, w)[up][:, None]
    np.testing.assert_allclose(
        (pano[up] * wt).sum(axis=0), (coarse[up] * wt).sum(axis=0), rtol=0.03
    )
    ang = angle_deg(pixel_dirs(h, w), SUN)
    lum = pano @ LUMA
    assert lum[ang < 6].max() < 4.0 * lum[(ang > 10) & (ang < 20)].mean()


def test_probe_in_an_integrating_sphere_sees_the_furnace_radiance(env):
    """A closed Lambertian sphere (albedo rho) emitting L_e everywhere reaches
    L = L_e (1 + rho + rho^2 + ...). Cycles with N diffuse bounces sums N + 2 terms (the last
    through light sampling at the last bounce): N = 4 gives 1.96875. Mean within 1%
    (measured 0.02%); uniform: pixel standard deviation below 4% of it (measured 1.1%, the
    denoised noise of 8 samples)."""
    n = env["probe_options"].paths.diffuse_bounces
    expected = sum(RHO**k for k in range(n + 2))
    pano = env["probes"]["Probe_Furnace"]
    np.testing.assert_allclose(pano.mean(axis=(0, 1)), expected, rtol=0.01)
    assert pano.std(axis=(0, 1)).max() < 0.04 * expected


def test_probe_data_carries_the_markers(env):
    got = {p["name"]: p for p in env["probe_data"]["probes"]}
    want = {p["name"]: p for p in env["markers"]["probes"]}
    assert set(got) == set(want) == {"Probe_Open", "Probe_Furnace"}
    for name, p in got.items():
        assert p["position"] == want[name]["position"] and p["box"] == want[name]["box"]
        assert p["file"].startswith(f"env/probe_{name}_") and p["file"].endswith(".exr")
    assert env["probes"]["Probe_Open"].shape == (32, 64, 3)


def test_a_scene_without_probes_gets_an_empty_list(tmp_path):
    """No probe markers: no Blender run, no files, an empty list in the manifest."""
    sun = SunMarker("Sun", (0.0, 1.0, 0.0), (1.0, 1.0, 1.0), 3.0, 0.01)
    markers = encode(MarkersData(sun, (), None, None, (), ()))
    deps = {"markers": StepResult("markers", "-", tmp_path, {}, markers, {})}
    ctx = StepContext(tmp_path / "none.blend", "none", tmp_path, deps)
    data = probes_step.run(ctx, probes_step.PROFILES["preview"])
    assert data.probes == () and not any(tmp_path.iterdir())


def test_a_blend_without_a_sky_world_gets_the_default_sky(test_blend, tmp_path):
    """tests/fixtures/build_test_scene.py has no world and no probes: the sky falls back to
    SkyModel with strength = sun strength (3 W/m^2) / the irradiance its disc measured (see
    tests/bake/test_sky_balance.py), and the probe list is empty."""
    data = encode(markers_step.run(StepContext(test_blend, "test", tmp_path / "m", {}), None))
    deps = {"markers": StepResult("markers", "-", tmp_path / "m", {}, data, {})}
    opt = replace(sky_step.PROFILES["preview"], width=32, samples=2, display=False)
    (tmp_path / "sky").mkdir()
    sky = encode(sky_step.run(StepContext(test_blend, "test", tmp_path / "sky", deps), opt))
    assert sky["sky_source"] == "defaults" and sky["sky_type"] == "MULTIPLE_SCATTERING"
    assert sky["sky_strength"] * sky["sky_disc_irradiance"][0] == pytest.approx(3.0, rel=1e-6)
    assert sky["display_file"] is None and not (tmp_path / "sky" / sky_step.DISPLAY_FILE).exists()
    assert read(tmp_path / "sky" / sky["file"]).shape == (16, 32, 3)
    popt = replace(probes_step.PROFILES["preview"], width=32, samples=2)
    probes = probes_step.run(StepContext(test_blend, "test", tmp_path / "p", deps), popt)
    assert probes.probes == ()
