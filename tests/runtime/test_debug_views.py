"""Debug views (runtime/debug_views.py) against expectations computed without the shaders:

- material views on the shading reference's scene (shading_scene.py, every input known): the
  base colour view shows, on the plane, the bytes of the base colour texture's texel that
  numpy reads from the PNG at the pixel's analytic uv (a 4x4 checker, so a uv mix-up shows),
  and the sphere's sRGB-encoded factor; the normal view n * 0.5 + 0.5 of the reference's
  shading normal (normal map included); roughness, metallic and AO the ARM bytes / 255;
- the lightmap view, in linear radiance, the fixture lightmap's closed form at the plane's uv
  (lightmap_scene.py);
- each light alone, in linear radiance, the numpy reference's own term for that light (the
  point lamp, the spot lamp, the IBL), with the reference test's region tolerance;
- sun + lamps + indirect + emission = the full frame, in linear radiance, on the shading
  scene, the sphere-on-a-plane bake and (slow) the cabin;
- the sun alone is exactly zero in the sphere's umbra, cast analytically (ray to the sun
  against the sphere) on the sphere-on-a-plane bake, and lit outside it.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.camera_path import FlyCamera
from seacabin.runtime.contract import MarkersData
from seacabin.runtime.debug_views import UnknownDebugViewError, views
from seacabin.runtime.frame import Camera, Settings
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

from . import lightmap_scene, shading_scene
from . import shading_reference as ref
from .test_shading_reference import REGION_TOLERANCE, _regions

SIZE = (192, 144)  # the shading reference's size
CELLS = 4  # checker cells per side of the base colour texture
SETTINGS = dict(ibl=True, shadows="pcf", sky=False, ocean=False, mirror=True)


def _render(ctx, root, camera_name: str | None, view: str, size=SIZE):
    """(HDR linear (h, w, 3) float64, LDR (h, w, 3) uint8, camera), top row first."""
    scene = Scene(ctx, BakedSet(root))
    renderer = Renderer(ctx, scene, size)
    output = OffscreenOutput(ctx, size)
    camera = _camera(scene, camera_name, size[0] / size[1])
    ldr = render_image(renderer, output, camera, Settings(**SETTINGS, debug_view=view))
    hdr = np.frombuffer(renderer.target.color.read(), np.float16).reshape(size[1], size[0], 4)
    ctx.sentinel_fbo.use()  # a bound framebuffer must not be released (GL errs on the next)
    renderer.release()
    output.fbo.release()
    output.texture.release()
    return hdr[::-1, :, :3].astype(np.float64), ldr, camera


def _camera(scene: Scene, name: str | None, aspect: float) -> Camera:
    """A preset (default: the first), or "pendant": a view of the first lamp's bulb and
    shade from 1.2 m, which no cabin preset shows (its emission)."""
    if name != "pendant":
        preset = scene.camera_preset(name or next(iter(scene.cameras)))
        return camera_from_preset(preset, aspect)
    lamp = np.asarray(scene.lamps[0].position)
    eye = lamp + np.array([0.8, -0.3, 0.8])
    return FlyCamera.looking(eye, lamp - eye, 0.9).camera(aspect)


def _srgb_bytes(linear: np.ndarray) -> np.ndarray:
    c = np.clip(linear, 0, 1)
    return np.round(255 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055))


def _checker() -> np.ndarray:
    """(64, 64, 3) uint8: CELLS x CELLS cells of distinct colours."""
    rng = np.random.default_rng(7)
    colours = rng.integers(20, 236, (CELLS, CELLS, 3), dtype=np.uint8)
    cell = shading_scene.TEX_SIZE // CELLS
    return np.repeat(np.repeat(colours, cell, 0), cell, 1)


@pytest.fixture(scope="module")
def checker_scene(tmp_path_factory):
    root = shading_scene.build(tmp_path_factory.mktemp("debug") / "shading")
    Image.fromarray(_checker()).save(root / "base.png")
    lightmap_scene.rehash(root, "base.png")
    return root


@pytest.fixture(scope="module")
def lightmapped_scene(tmp_path_factory):
    return lightmap_scene.build(tmp_path_factory.mktemp("debug_lm") / "shading")


def _save(tmp_path, name: str, image: np.ndarray) -> None:
    Image.fromarray(image).save(tmp_path / f"{name}.png")


def _plane_uv(s: ref.Surfaces) -> tuple[np.ndarray, np.ndarray]:
    h = shading_scene.PLANE_HALF
    return (s.position[..., 0] + h) / (2 * h), (s.position[..., 2] + h) / (2 * h)


def test_base_color_view_shows_the_texels(gl_ctx, checker_scene, tmp_path):
    _, ldr, camera = _render(gl_ctx, checker_scene, "head_on", "base_color")
    _save(tmp_path, "base_color", ldr)
    s = ref.surfaces(camera.view_proj, SIZE)
    u, v = _plane_uv(s)
    # Pixels well inside one checker cell, so filtering cannot blend two cells.
    cu, cv = (u * CELLS) % 1.0, (v * CELLS) % 1.0
    inside = (s.hit == ref.PLANE) & (np.abs(cu - 0.5) < 0.3) & (np.abs(cv - 0.5) < 0.3)
    assert inside.sum() > 2000, "the head-on view no longer frames the plane"
    texels = _checker()
    n = shading_scene.TEX_SIZE
    # glTF uv (0, 0) is the image's top-left texel: row v * n, column u * n.
    rows = np.clip((v * n).astype(int), 0, n - 1)
    cols = np.clip((u * n).astype(int), 0, n - 1)
    want = texels[rows, cols].astype(int)
    diff = np.abs(ldr.astype(int) - want)[inside]
    assert diff.max() <= 1, f"plane: base colour off the texel by up to {diff.max()} of 255"
    sphere = (s.hit == ref.SPHERE) & ((s.normal * s.view).sum(-1) > 0.3)
    want_sphere = _srgb_bytes(np.asarray(shading_scene.SPHERE["color"]))
    diff = np.abs(ldr[sphere].astype(int) - want_sphere).max()
    assert diff <= 1, f"sphere: base colour off its factor by {diff} of 255"


@pytest.mark.parametrize("view", ["normal", "roughness", "metallic", "ao"])
def test_data_views_show_the_material_inputs(gl_ctx, checker_scene, view, tmp_path):
    _, ldr, camera = _render(gl_ctx, checker_scene, "grazing", view)
    _save(tmp_path, view, ldr)
    s = ref.surfaces(camera.view_proj, SIZE)
    ndv = (s.normal * s.view).sum(-1)
    on_plane = (s.hit == ref.PLANE) & (s.stripe_u > 0.2) & (s.stripe_u < 0.8)
    mask = (on_plane | (s.hit == ref.SPHERE)) & (ndv > 0.1)
    if view == "normal":
        want = s.normal * 0.5 + 0.5
    else:
        want = np.repeat(getattr(s, {"ao": "ao"}.get(view, view))[..., None], 3, -1)
    got = ldr.astype(np.float64) / 255
    err = np.abs(got - want)[mask]
    # 8-bit output (0.002) and the normal map's texel interpolation across a stripe (none
    # inside a stripe: 0.2..0.8 of its width); the sphere's normals from its vertices.
    limit = 0.02 if view == "normal" else 1.5 / 255
    p99 = np.percentile(err, 99)
    assert p99 <= limit, f"{view}: 99th percentile error {p99:.4f}"
    assert mask.sum() > 2000


def test_lightmap_view_shows_the_lightmap(gl_ctx, lightmapped_scene, tmp_path):
    hdr, ldr, camera = _render(gl_ctx, lightmapped_scene, "head_on", "lightmap")
    _save(tmp_path, "lightmap", ldr)
    s = ref.surfaces(camera.view_proj, SIZE)
    u, v = _plane_uv(s)
    # Away from the plane's edges, where the 32-texel map clamps.
    inner = (s.hit == ref.PLANE) & (np.minimum(u, v) > 0.05) & (np.maximum(u, v) < 0.95)
    want = lightmap_scene.lightmap_radiance(u, v)[inner]
    rel = np.abs(hdr[inner] - want) / want
    assert rel.max() < 0.01, f"lightmap view off the map by {rel.max():.4f} (relative)"
    sphere = (s.hit == ref.SPHERE) & ((s.normal * s.view).sum(-1) > 0.3)  # off the silhouette
    assert sphere.sum() > 200
    assert np.abs(hdr[sphere]).max() == 0.0, "the sphere has no lightmap: it must show black"


@pytest.mark.parametrize("camera_name", ["head_on", "grazing"])
def test_each_light_alone_is_the_references_term(gl_ctx, checker_scene, camera_name, tmp_path):
    root = shading_scene.build(tmp_path / "shading")  # the uniform base colour of the reference
    lamps = [lamp.name for lamp in Scene(gl_ctx, BakedSet(root)).lamps]
    point, spot = (f"lamp{lamps.index(name) + 1}" for name in ("Point", "Spot"))
    parts, s = None, None
    failures = []
    for view, term in ((point, "point"), (spot, "spot"), ("indirect", "ibl")):
        hdr, ldr, camera = _render(gl_ctx, root, camera_name, view)
        _save(tmp_path, view, ldr)
        if parts is None:
            parts, s = ref.render(camera.view_proj, SIZE)
            regions = _regions(s, parts)
        for region, mask in regions.items():
            got, want = hdr[mask].mean(0), parts[term][mask].mean(0)
            if want.max() < 1e-3:  # the light does not reach this region
                assert got.max() < 1e-3, f"{view} lights {region}, which {term} does not reach"
                continue
            # Relative to the region's full brightness: a weak term (a lamp grazing the
            # sphere) is held to the reference's accuracy on the whole pixel.
            rel = np.abs(got - want).max() / parts["total"][mask].mean(0).max()
            if rel > REGION_TOLERANCE:
                failures.append(f"{view} {region}: {got.round(4)} vs {want.round(4)}")
    assert not failures, f"{camera_name} (images in {tmp_path}): " + "; ".join(failures)


def _light_sum(ctx, root, camera_name, tmp_path):
    scene_lamps = [lamp.name for lamp in Scene(ctx, BakedSet(root)).lamps]
    parts = ["sun", "lamps", "indirect", "emissive"]
    assert {v.name for v in views(scene_lamps)} >= set(parts)
    full, ldr, _ = _render(ctx, root, camera_name, "full")
    _save(tmp_path, "full", ldr)
    total = np.zeros_like(full)
    for name in parts:
        hdr, ldr, _ = _render(ctx, root, camera_name, name)
        _save(tmp_path, name, ldr)
        total += hdr
        if camera_name == "pendant" and name == "emissive":  # the bulb in view
            assert hdr.max() > 1.0, "no emission in the view of the pendant's bulb"
    # float16 storage of each part and of the full frame: 2^-11 relative, summed over five
    # (measured: at most 0.001 on every pixel). Every pixel: a bulb is a few of them.
    err = np.abs(total - full) / np.maximum(full, 1e-3)
    assert full.max() > 0.01, "the full frame is black"
    assert err.max() < 4e-3, f"parts differ from the frame by up to {err.max():.4f}"
    return full


def test_lights_sum_to_the_frame_shading_scene(gl_ctx, tmp_path):
    _light_sum(gl_ctx, shading_scene.build(tmp_path / "shading"), "grazing", tmp_path)


def test_lights_sum_to_the_frame_sphere_bake(gl_ctx, baked_test_scene, tmp_path):
    _light_sum(gl_ctx, baked_test_scene, None, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("camera_name", ["interior", "mirror", "pendant"])
def test_lights_sum_to_the_frame_cabin(gl_ctx, baked_cabin, camera_name, tmp_path):
    _light_sum(gl_ctx, baked_cabin, camera_name, tmp_path)


def _sphere_umbra(root: Path, camera, size) -> tuple[np.ndarray, np.ndarray]:
    """Pixel masks on the ground: deep in the sphere's sun shadow, and well out of it."""
    sun = np.asarray(BakedSet(root).read(MarkersData).sun.direction, np.float64)
    sun /= np.linalg.norm(sun)
    centre, radius = np.array([0.0, 0.5, 0.0]), 0.5  # build_test_scene.py, Y up
    o, d = ref.camera_rays(camera.view_proj, size)
    t = -o[..., 1] / d[..., 1]
    p = o + t[..., None] * d
    rel = centre - o
    b = (rel * d).sum(-1)
    to_sphere = np.sqrt(np.maximum((rel * rel).sum(-1) - b * b, 0))
    ground = (t > 0) & (np.abs(p[..., [0, 2]]).max(-1) < 2.8) & (to_sphere > 1.05 * radius)
    q = centre - p
    along = (q * sun).sum(-1)
    off_axis = np.linalg.norm(q - along[..., None] * sun, axis=-1)
    umbra = ground & (along > 0) & (off_axis < 0.7 * radius)
    lit = ground & ((along < 0) | (off_axis > 1.4 * radius))
    return umbra, lit


def test_sun_alone_is_zero_in_the_shadow(gl_ctx, baked_test_scene, tmp_path):
    size = (320, 240)
    hdr, ldr, camera = _render(gl_ctx, baked_test_scene, None, "sun", size)
    _save(tmp_path, "sun", ldr)
    umbra, lit = _sphere_umbra(baked_test_scene, camera, size)
    assert umbra.sum() > 200 and lit.sum() > 2000, "the view no longer frames the shadow"
    assert hdr[umbra].max() == 0.0, f"sun light in the umbra: up to {hdr[umbra].max():.4f}"
    assert hdr[lit].min() > 0.0, "ground out of the shadow is unlit by the sun"
    full, _, _ = _render(gl_ctx, baked_test_scene, None, "full", size)
    assert full[umbra].min() > 0.0, "the full frame must still light the umbra (the sky)"


def test_cli_renders_a_debug_view_and_rejects_an_unknown_one(gl_ctx, checker_scene, tmp_path):
    out = tmp_path / "base.png"
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(checker_scene), "--render"]
    size = ["--size", "160x120", "--camera", "head_on"]
    proc = subprocess.run([*cmd, str(out), *size, "--debug-view", "base_color"])
    assert proc.returncode == 0
    _, want, _ = _render(gl_ctx, checker_scene, "head_on", "base_color", (160, 120))
    assert np.array_equal(np.asarray(Image.open(out).convert("RGB")), want)
    bad = subprocess.run(
        [*cmd, str(tmp_path / "x.png"), *size, "--debug-view", "lamp9"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2
    errors = [line for line in bad.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "no debug view 'lamp9'" in errors[0] and "lamp2" in errors[0]
    assert not (tmp_path / "x.png").exists()


def test_unknown_view_raises_before_drawing(gl_ctx, checker_scene):
    with pytest.raises(UnknownDebugViewError, match="lamp3"):
        _render(gl_ctx, checker_scene, "head_on", "lamp3", (32, 24))
