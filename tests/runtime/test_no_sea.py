"""A scene without a sea marker has no sea: the real ocean step bakes no spectrum for it and
the render with the ocean switched on is the render with it switched off, pixel for pixel.

The baked set is written in the test (tests/fixtures/shadow_scene.py): a 2 m table top at
y = 1 seen from above at an angle, so that most of the frame looks down past it toward y = 0,
where an ocean at the default level would be drawn.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from seacabin.bake.pipeline import StepContext, StepResult, build_manifest, sha256_file
from seacabin.bake.steps import ocean as ocean_step
from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.contract import encode
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

SIZE = (96, 64)


def _baked_without_sea(root: Path) -> Path:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
    import shadow_scene as fx

    markers = fx.markers(fx.sun_toward(50.0, 30.0), ((-3, 0, -3), (3, 3, 3)))
    assert markers["sea"] is None
    eye, target = np.array([0.0, 2.5, 3.0]), np.array([0.0, 0.0, -2.0])
    forward = (target - eye) / np.linalg.norm(target - eye)
    markers["cameras"] = [
        {
            "name": "down",
            "order": 0,
            "position": eye.tolist(),
            "forward": forward.tolist(),
            "up": [0.0, 1.0, 0.0],
            "yfov": 1.0,
            "near": 0.1,
            "far": 500.0,
        }
    ]
    fx.bake_set(root, [fx.plane("Table", 2.0, center=(0.0, 1.0, 0.0))], markers, 64, False)
    scene_files = {rel: sha256_file(root / rel) for rel in ("scene.gltf", "scene.bin")}
    results = [
        StepResult("markers", "fixture", root, {}, markers, {}),
        StepResult("scene", "fixture", root, scene_files, encode(fx.scene_data()), {}),
    ]
    ctx = StepContext(root / "fixture.blend", root.name, root, {"markers": results[0]})
    data = ocean_step.run(ctx, ocean_step.PROFILES["preview"])  # the real step
    files = {p.relative_to(root).as_posix(): sha256_file(p) for p in root.glob("ocean/*")}
    results.append(StepResult("ocean", "fixture", root, files, encode(data), {}))
    manifest = build_manifest(root.name, "preview", Path("fixture.blend"), "0" * 64, results)
    (root / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return root


def test_scene_without_sea_marker_renders_no_water(gl_ctx, tmp_path):
    root = _baked_without_sea(tmp_path / "nosea")
    assert not (root / "ocean").exists(), "an ocean spectrum was baked for a scene without sea"
    scene = Scene(gl_ctx, BakedSet(root))
    renderer = Renderer(gl_ctx, scene, SIZE)
    output = OffscreenOutput(gl_ctx, SIZE)
    camera = camera_from_preset(scene.camera_preset("down"), SIZE[0] / SIZE[1])
    frames = {}
    for ocean in (True, False):
        settings = Settings(ibl=False, shadows="off", sky=False, mirror=False, ocean=ocean)
        frames[ocean] = render_image(renderer, output, camera, settings).astype(np.int16)
    assert frames[False].std() > 1, "the table is not in the picture"
    differ = np.abs(frames[True] - frames[False]).max(axis=2) > 0
    assert not differ.any(), f"{differ.mean():.1%} of the pixels show water"
