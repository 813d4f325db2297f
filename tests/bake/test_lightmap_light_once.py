"""Light counted once in the lightmap, checked against Cycles' own sky render.

A lone upward-facing plane (tests/fixtures/build_lightmap_scene.py) has nothing to bounce light
from, so its lightmap must hold exactly the sky's direct diffuse light and nothing of the sun,
which the runtime adds itself:
- sun only (sky strength 0): every lightmap texel is near zero (the sun's E / pi on the plane
  would be 3 sin(30 deg) / pi = 0.48);
- sun and sky: the mean over the plane's texels equals the sky's E / pi on an upward normal,
  integrated in numpy from step `sky`'s Cycles panorama (env/sky.exr: cosine-weighted over the
  upper hemisphere, every pixel's solid angle), the term the runtime's probes would add.
- an HDRI world (bake/hdri_world.py) holding a 3 deg sun disc where the lamp points: the mean,
  and the upper half of a probe's panorama 1 m above the plane, equal E / pi of the smooth sky
  the image was made from (integrated here in numpy from the function, not from any baked
  file); the disc, had it stayed in the world, would add the sun's 3 sin(30 deg) / pi = 0.48
  a second time.
Measured: sun only, every texel 0.0 (limit 0.005); with the sky, the three channels within 0.01%,
0.16% and 0.09% of the panorama's integral (limit 2%: Monte Carlo noise at preview samples and
the panorama's 256x128 resolution); HDRI: lightmap 0.68%, 0.63% and 0.53% low, probe 0.54%,
0.23% and 0.40% low (with the disc left in the world: lightmap 137%, 97% and 73% high). Each
case bakes in about 5 s.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from seacabin.runtime.image_files import read_exr

from .scenes import bake, build_blend
from .test_hdri_world import sky_radiance, synthetic_hdri, write_hdr

pytestmark = pytest.mark.slow
STEPS = ("markers", "scene", "sky", "probes", "lightmap")
SUN_ONLY_LIMIT = 0.005
SKY_TOLERANCE = 0.02


def _baked(tmp_path, *flags: str):
    blend = build_blend("build_lightmap_scene", tmp_path / "plane.blend", *flags)
    bake(blend, tmp_path / "baked", steps=STEPS)
    root = tmp_path / "baked" / "plane"
    manifest = json.loads((root / "manifest.json").read_text())
    lightmap = read_exr(root / "lightmap/lightmap.exr", "lightmap", channels=3)[..., :3]
    return root, manifest, lightmap


def _covered(lightmap: np.ndarray) -> np.ndarray:
    """The plane's texels: the bake writes every texel a triangle covers or its margin reaches."""
    return lightmap.sum(-1) > 0


def sky_irradiance_over_pi_up(pano: np.ndarray) -> np.ndarray:
    """E / pi on a +Y (glTF up) normal from an equirectangular panorama (top row straight up,
    v = acos(y) / pi): sum of L cos(theta) d(omega) over the upper hemisphere, over pi."""
    h, w = pano.shape[:2]
    theta = (np.arange(h) + 0.5) / h * np.pi  # from +Y
    d_omega = (np.pi / h) * (2 * np.pi / w) * np.sin(theta)
    weight = np.clip(np.cos(theta), 0.0, None) * d_omega
    return (pano[..., :3] * weight[:, None, None]).sum(axis=(0, 1)) / np.pi


def test_sun_alone_leaves_the_lightmap_dark(tmp_path):
    _, _, lightmap = _baked(tmp_path, "--no-sky")
    assert lightmap.max() <= SUN_ONLY_LIMIT, f"lightmap holds {lightmap.max():.4f} of the sun"


def test_sky_light_equals_the_skys_direct_term(tmp_path):
    root, manifest, lightmap = _baked(tmp_path)
    pano = read_exr(root / manifest["steps"]["sky"]["data"]["file"], "sky", channels=3)
    want = sky_irradiance_over_pi_up(pano)
    texels = lightmap[_covered(lightmap)]
    assert len(texels) > 100
    got = texels.mean(0)
    assert np.all(np.abs(got - want) <= SKY_TOLERANCE * want), f"lightmap {got}, sky {want}"


def smooth_sky_irradiance_over_pi_up(rows: int = 2048) -> np.ndarray:
    """E / pi on an up normal from tests/bake/test_hdri_world.py's smooth sky function, by the
    midpoint rule over the upper hemisphere (its +X term integrates to zero there)."""
    theta = (np.arange(rows) + 0.5) / rows * (np.pi / 2)
    phi = (np.arange(2 * rows) + 0.5) / (2 * rows) * 2 * np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    dirs = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], -1)
    d_omega = (np.pi / 2 / rows) * (2 * np.pi / (2 * rows)) * np.sin(t)
    weight = np.cos(t) * d_omega
    return (sky_radiance(dirs) * weight[..., None]).sum(axis=(0, 1)) / np.pi


def test_an_hdri_world_lights_the_lightmap_without_its_disc(tmp_path):
    e, r = math.radians(30.0), math.radians(120.0)  # build_lightmap_scene.py's sun
    toward = (math.cos(e) * math.sin(r), math.sin(e), -math.cos(e) * math.cos(r))  # glTF axes
    image = write_hdr(tmp_path / "sky.hdr", synthetic_hdri(1024, toward, 3.0, 3.0))
    root, manifest, lightmap = _baked(tmp_path, "--hdri", str(image), "--probe")
    assert manifest["steps"]["sky"]["data"]["sky_type"] == "ENVIRONMENT_TEXTURE"
    want = smooth_sky_irradiance_over_pi_up()
    texels = lightmap[_covered(lightmap)]
    assert len(texels) > 100
    got = texels.mean(0)
    assert np.all(np.abs(got - want) <= SKY_TOLERANCE * want), f"lightmap {got}, sky {want}"
    (probe,) = manifest["steps"]["probes"]["data"]["probes"]
    pano = read_exr(root / probe["file"], "probe", channels=3)
    seen = sky_irradiance_over_pi_up(pano)
    assert np.all(np.abs(seen - want) <= SKY_TOLERANCE * want), f"probe {seen}, sky {want}"
