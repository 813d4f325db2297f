"""The real cabin, baked with the preview profile, rendered from every camera preset.

Not-blank criteria (a render that failed to draw would be one flat colour or NaN-black):
at least 2000 distinct colours, luminance standard deviation above 0.04, no NaN in the HDR
buffer, and the mean luminance neither black nor white (0.04 .. 0.9).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.renderer import camera_from_preset

SIZE = (480, 270)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cabin(baked_cabin, module_ctx):
    module_ctx.__enter__()  # the bake (in-process) may have left another context current
    view = open_view(BakedSet(baked_cabin), SIZE, module_ctx)
    return view.scene, view.renderer, view.output


def test_cabin_has_the_presets_the_scene_promises(cabin):
    scene, _, _ = cabin
    assert {"interior", "window", "mirror", "table"} <= set(scene.cameras)
    assert scene.mirrors, "the cabin has a marked mirror"
    assert scene.lamps, "the cabin has its warm lamp"


@pytest.mark.parametrize("preset", ["interior", "window", "mirror", "table"])
def test_every_preset_renders_a_real_picture(cabin, preset, gl_ctx, tmp_path):
    from PIL import Image

    scene, renderer, output = cabin
    camera = camera_from_preset(scene.camera_preset(preset), SIZE[0] / SIZE[1])
    image = render_image(renderer, output, camera, Settings())
    Image.fromarray(image).save(tmp_path / f"{preset}.png")
    hdr = np.frombuffer(renderer.target.color.read(), np.float16)
    assert np.isfinite(hdr).all(), "NaN or Inf in the HDR frame"
    lum = (image.astype(np.float64) / 255) @ [0.2126, 0.7152, 0.0722]
    colours = len(np.unique(image.reshape(-1, 3), axis=0))
    assert colours >= 2000, f"{preset}: only {colours} distinct colours"
    assert lum.std() > 0.04, f"{preset}: luminance std {lum.std():.3f}"
    assert 0.04 < lum.mean() < 0.9, f"{preset}: mean luminance {lum.mean():.3f}"


def test_without_a_display_the_viewer_writes_a_flythrough(baked_test_scene, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "seacabin.runtime.cli",
            "--baked",
            str(baked_test_scene),
            "--frames",
            "3",
            "--size",
            "160x90",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "no display" in proc.stderr
    frames = sorted((tmp_path / "out" / "flythrough").glob("frame_*.png"))
    assert len(frames) == 3
    assert "out/flythrough" in proc.stderr


def _screen_box(camera, lo, hi, size):
    """Pixel bounds (x0, y0, x1, y1) of a world box's projection, top row first."""
    corners = np.array(
        [[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    clip = corners @ camera.view_proj.T
    ndc = clip[:, :2] / clip[:, 3:]
    w, h = size
    xs = (ndc[:, 0] * 0.5 + 0.5) * w
    ys = (0.5 - ndc[:, 1] * 0.5) * h
    return (
        max(int(xs.min()), 0),
        max(int(ys.min()), 0),
        min(int(xs.max()) + 1, w),
        min(int(ys.max()) + 1, h),
    )


def test_ibl_makes_metal_reflect_the_room(cabin, gl_ctx, tmp_path):
    """With IBL off a polished metal object has only the sun's highlight and the constant
    ambient (which a metal does not reflect: it has no diffuse), so it is nearly black; with
    IBL it shows the room from the probe: brighter and with structure."""
    from PIL import Image

    scene, renderer, output = cabin
    assert scene.lighting is not None and scene.lighting.probes, "the cabin is baked with IBL"
    chrome = [p for p in scene.model.primitives if p.node_name == "Chrome_Sphere"]
    assert chrome, "the table's chrome sphere"
    camera = camera_from_preset(scene.camera_preset("table"), SIZE[0] / SIZE[1])
    x0, y0, x1, y1 = _screen_box(camera, *chrome[0].bounds(), SIZE)
    # The sphere's inner square: inside the silhouette wherever the box projects.
    cx, cy, rx, ry = (x0 + x1) // 2, (y0 + y1) // 2, (x1 - x0) // 5, (y1 - y0) // 5
    assert rx >= 3 and ry >= 3, "the chrome sphere is visible from the table preset"
    on = render_image(renderer, output, camera, Settings(ibl=True)).astype(np.float64)
    off = render_image(renderer, output, camera, Settings(ibl=False)).astype(np.float64)
    Image.fromarray(np.concatenate([on, off], 1).astype(np.uint8)).save(tmp_path / "ibl.png")
    patch_on = on[cy - ry : cy + ry, cx - rx : cx + rx]
    patch_off = off[cy - ry : cy + ry, cx - rx : cx + rx]
    assert patch_on.mean() > patch_off.mean() + 20, (patch_on.mean(), patch_off.mean())
    assert patch_on.std() > 8, f"reflection has no structure (std {patch_on.std():.1f})"
    # Elsewhere IBL adds light but changes nothing's geometry: the frames stay correlated.
    corr = np.corrcoef(on.mean(-1).ravel(), off.mean(-1).ravel())[0, 1]
    assert corr > 0.3
