"""The second scene, assets_src/gallery.blend (not the cabin), baked with the preview profile
by every test run, so that the bake and the runtime stay general: touching-block walls, image
textures, a normal map, gold, a mirror, a spot lamp, a 55° sun and a sea 12 m down a cliff.

Checks, each from the scene's own construction (blender_scripts/build_gallery.py), projected
with numpy through the preset's camera, independent of the renderer's code:
- every preset renders a real picture (as for the cabin: colours, contrast, no NaN);
- the painting reads the right way round: its red sun (image u 0.78, 0.22 from the top) lands
  on a red pixel, and where a mirrored or flipped bake would put it there is no red;
- the walls' baked base colour lies in the range the concrete shader maps its noise to
  (0.45..0.66 linear): faces two blocks share, if left in, bake black;
- the sun comes in where the sun marker points: the floor point reached by the sun ray
  through the window centre is lit, a floor point the wall hides from the sun is not.
SEACABIN_TEST_GALLERY=<baked/gallery> reuses a baked set.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

ROOT = Path(__file__).resolve().parents[2]
SIZE = (480, 270)
PRESETS = ["entrance", "window", "painting", "mirror"]
# From build_gallery.py (Blender axes): the canvas on the east wall, the sun.
CANVAS = {"x": 3.0 - 0.012, "cy": 0.0, "cz": 1.6, "w": 1.6, "h": 1.2}
SUN_ELEVATION, SUN_ROTATION = math.radians(55.0), math.radians(20.0)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def baked_gallery(tmp_path_factory) -> Path:
    from seacabin.bake.pipeline import bake

    if os.environ.get("SEACABIN_TEST_GALLERY"):
        return Path(os.environ["SEACABIN_TEST_GALLERY"])
    root = tmp_path_factory.mktemp("baked_gallery")
    bake(ROOT / "assets_src" / "gallery.blend", root, profile="preview")
    return root / "gallery"


@pytest.fixture(scope="module")
def gallery(baked_gallery, module_ctx):
    module_ctx.__enter__()  # the bake (in-process) may have left another context current
    scene = Scene(module_ctx, BakedSet(baked_gallery))
    return scene, Renderer(module_ctx, scene, SIZE), OffscreenOutput(module_ctx, SIZE)


def _render(gallery, preset: str, out: Path | None = None) -> tuple[np.ndarray, object]:
    scene, renderer, output = gallery
    camera = camera_from_preset(scene.camera_preset(preset), SIZE[0] / SIZE[1])
    image = render_image(renderer, output, camera, Settings())
    if out is not None:
        from PIL import Image

        Image.fromarray(image).save(out)
    return image, camera


def _pixel(camera, blender_point) -> tuple[int, int]:
    """Row and column of a Blender-axes world point in the image (numpy pinhole projection)."""
    x, y, z = blender_point
    clip = np.asarray(camera.proj) @ np.asarray(camera.view) @ np.array([x, z, -y, 1.0])
    assert clip[3] > 0, "the point is behind the camera"
    ndc = clip[:3] / clip[3]
    col = int((ndc[0] + 1) / 2 * SIZE[0])
    row = int((1 - ndc[1]) / 2 * SIZE[1])
    assert 0 <= col < SIZE[0] and 0 <= row < SIZE[1], "the point is outside the picture"
    return row, col


def test_gallery_has_what_the_scene_promises(gallery, baked_gallery):
    scene, _, _ = gallery
    assert list(scene.cameras) == PRESETS
    assert scene.mirrors and scene.lamps
    bakeset = BakedSet(baked_gallery)
    assert bakeset.step("ocean")["file"], "the gallery has a sea marker: it must have a sea"
    assert bakeset.step("ocean")["level"] == pytest.approx(-12.0)
    walls = bakeset.step("scene")["meshes"]["Walls"]["cleanup"]
    assert walls["interior_triangles"] > 0, "the touching blocks' shared faces were not removed"


def test_touching_block_walls_bake_their_own_colour(baked_gallery):
    from PIL import Image

    srgb = np.asarray(Image.open(baked_gallery / "textures" / "Concrete_base.png").convert("RGB"))
    c = srgb.astype(np.float64) / 255
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    outside = (linear < 0.45 - 0.01) | (linear > 0.66 + 0.01)
    assert not outside.any(), f"{outside.any(axis=2).mean():.1%} of concrete texels off its range"


@pytest.mark.parametrize("preset", PRESETS)
def test_every_gallery_preset_renders_a_real_picture(gallery, preset, gl_ctx, tmp_path):
    image, _ = _render(gallery, preset, tmp_path / f"{preset}.png")
    hdr = np.frombuffer(gallery[1].target.color.read(), np.float16)
    assert np.isfinite(hdr).all(), "NaN or Inf in the HDR frame"
    lum = (image.astype(np.float64) / 255) @ [0.2126, 0.7152, 0.0722]
    colours = len(np.unique(image.reshape(-1, 3), axis=0))
    assert colours >= 2000, f"{preset}: only {colours} distinct colours"
    assert lum.std() > 0.03, f"{preset}: luminance std {lum.std():.3f}"
    assert 0.02 < lum.mean() < 0.9, f"{preset}: mean luminance {lum.mean():.3f}"


def _canvas_point(u: float, v_from_top: float) -> tuple[float, float, float]:
    """Blender point of image coordinate (u, v from the top) on the canvas; u runs from the
    +Y edge (the viewer's left, facing the east wall) to the -Y edge."""
    c = CANVAS
    return (c["x"], c["cy"] + c["w"] / 2 - u * c["w"], c["cz"] + c["h"] / 2 - v_from_top * c["h"])


def _redness(image, row, col) -> float:
    patch = image[row - 1 : row + 2, col - 1 : col + 2].reshape(-1, 3).astype(np.float64)
    r, g, b = patch.mean(axis=0)
    return r - max(g, b)  # 8-bit display levels by which red leads


def test_painting_reads_the_right_way_round(gallery, gl_ctx, tmp_path):
    image, camera = _render(gallery, "painting", tmp_path / "painting.png")
    right = _redness(image, *_pixel(camera, _canvas_point(0.78, 0.22)))
    print(f"red leads by {right:.0f} levels at the painted sun")
    assert right > 60, f"no red sun where the image has it (red leads by {right:.0f})"
    for u, v in ((0.22, 0.22), (0.78, 0.78), (0.22, 0.78)):  # mirrored, flipped, rotated
        assert _redness(image, *_pixel(camera, _canvas_point(u, v))) < 15, (u, v)


def _through_window(p: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """Whether the ray from each floor point (n, 3) toward the sun leaves through the window
    opening (x in [-1.2, 1.2], z in [0.9, 2.3]) at both faces of the wall, y = 2.5 and 2.7."""
    ok = np.ones(len(p), bool)
    for y_wall in (2.5, 2.7):
        t = (y_wall - p[:, 1]) / toward[1]
        x, z = p[:, 0] + t * toward[0], p[:, 2] + t * toward[2]
        ok &= (np.abs(x) <= 1.2) & (z >= 0.9) & (z <= 2.3)
    return ok


def test_sun_enters_where_the_sun_marker_points(gallery, gl_ctx, tmp_path):
    """Floor points on a 10 cm grid between y = 0.3 and the window wall, classed by the exact
    ray test above (the skylight is behind them), those within 10 cm of the patch's edge left
    out: nearly every sunlit one (5th percentile) is brighter than nearly every shaded one
    (95th percentile) by a wide margin; the few left are points the plinth or the sphere hides
    from the camera."""
    image, camera = _render(gallery, "entrance", tmp_path / "entrance.png")
    toward = np.array(
        [
            math.cos(SUN_ELEVATION) * math.sin(SUN_ROTATION),
            math.cos(SUN_ELEVATION) * math.cos(SUN_ROTATION),
            math.sin(SUN_ELEVATION),
        ]
    )
    gx, gy = np.meshgrid(np.arange(-2.8, 2.81, 0.1), np.arange(0.3, 2.41, 0.1))
    points = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    lit = _through_window(points, toward)
    clear = np.ones(len(points), bool)
    for step in ((0.1, 0, 0), (-0.1, 0, 0), (0, 0.1, 0), (0, -0.1, 0)):
        clear &= _through_window(points + step, toward) == lit
    lum = (image.astype(np.float64) / 255) @ [0.2126, 0.7152, 0.0722]
    seen = {True: [], False: []}
    for point, is_lit in zip(points[clear], lit[clear], strict=True):
        try:
            seen[bool(is_lit)].append(lum[_pixel(camera, point)])
        except AssertionError:
            continue  # outside the picture
    assert len(seen[True]) > 20 and len(seen[False]) > 20, {k: len(v) for k, v in seen.items()}
    darkest_lit = np.percentile(seen[True], 5)
    brightest_shaded = np.percentile(seen[False], 95)
    print(
        f"{len(seen[True])} sunlit floor points >= {darkest_lit:.3f}, "
        f"{len(seen[False])} shaded <= {brightest_shaded:.3f} (5th / 95th percentiles)"
    )
    assert darkest_lit > 3 * brightest_shaded, (darkest_lit, brightest_shaded)
