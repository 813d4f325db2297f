"""Per-pass GPU time (GL_TIME_ELAPSED queries, runtime/gpu_timers.py) at 1280x720 for every
camera preset of the cabin, all effects on. Each pass's row compares it with the frame's GPU
total; each total row compares the summed query times with the wall time of the same frames
(render + glFinish), which bounds them from above.

The scene: $SEACABIN_BENCH_BAKED if set (a baked/<scene>/ folder), else assets_src/cabin.blend
baked with the preview profile into a temporary folder, else the test fixture scene.
On Mesa llvmpipe the queries measure rasterizer time, not the whole frame (see the ratio)."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.gpu_timers import PassTimers
from seacabin.runtime.headless import open_view
from seacabin.runtime.renderer import camera_from_preset

log = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parent.parent
SIZE = (1280, 720)
WARMUP, FRAMES = 2, 8


def _baked_scene(tmp: Path) -> Path:
    given = os.environ.get("SEACABIN_BENCH_BAKED")
    if given:
        return Path(given)
    from seacabin.bake.pipeline import bake

    blend = ROOT / "assets_src" / "cabin.blend"
    if not blend.is_file():
        blend = tmp / "test.blend"
        script = ROOT / "tests" / "fixtures" / "build_test_scene.py"
        subprocess.run([sys.executable, str(script), str(blend)], check=True, capture_output=True)
    bake(blend, tmp, profile="preview")
    return tmp / blend.stem  # bake writes <root>/<scene>/, named after the .blend


def _preset_rows(renderer, timers, output, name: str, preset: dict) -> list[dict]:
    camera = camera_from_preset(preset, SIZE[0] / SIZE[1])
    frame = renderer.frame(camera, 0.0, Settings())
    for i in range(WARMUP):
        renderer.render(replace(frame, time=i / 30), output.fbo)
        timers.end_frame()
    timers.reset()
    renderer.ctx.finish()
    t0 = time.perf_counter()
    for i in range(FRAMES):
        renderer.render(replace(frame, time=i / 30), output.fbo)
        timers.end_frame()
    renderer.ctx.finish()
    wall = (time.perf_counter() - t0) / FRAMES * 1000
    timers.flush()
    passes = timers.results()
    total = sum(passes.values())
    rows = [
        {
            "name": f"gpu {name} {SIZE[0]}x{SIZE[1]}: {path}",
            "value": ms,
            "unit": "ms",
            "baseline": "frame GPU total",
            "ratio": ms / total if total else None,
        }
        for path, ms in passes.items()
    ]
    rows.append(
        {
            "name": f"gpu {name} {SIZE[0]}x{SIZE[1]}: total",
            "value": total,
            "unit": "ms",
            "baseline": f"{wall:.1f} ms wall per frame",
            "ratio": total / wall if wall else None,
        }
    )
    return rows


def run() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="seacabin-bench-viewer-") as tmp:
        scene_dir = _baked_scene(Path(tmp))
        view = open_view(BakedSet(scene_dir), SIZE)
        ctx, scene, renderer, output = view.ctx, view.scene, view.renderer, view.output
        timers = PassTimers(ctx, history=FRAMES)
        timed = timers.instrument(renderer.passes)
        log.info("timing passes %s of %s", ", ".join(timed), scene_dir)
        rows = []
        for name, preset in scene.cameras.items():
            rows += _preset_rows(renderer, timers, output, name, preset)
        ctx.release()
    return rows
