"""Cost of the planar mirror: headless frame time at 1280x720 from a view that sees the mirror,
with the mirror on against the same frame with it off (baseline), each frame ended by
ctx.finish(). The cabin's "mirror" camera preset when assets_src/cabin.blend exists, else the
mirror test fixture (tests/fixtures/build_mirror_scene.py).

SEACABIN_BENCH_BAKED=baked/cabin uses an existing baked set instead of baking one.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from seacabin.bake.pipeline import bake
from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.gl import check_gl_error
from seacabin.runtime.headless import OffscreenOutput, open_view
from seacabin.runtime.renderer import Renderer, camera_from_preset

ROOT = Path(__file__).resolve().parent.parent
CABIN = ROOT / "assets_src" / "cabin.blend"
FIXTURE = ROOT / "tests" / "fixtures" / "build_mirror_scene.py"
SIZE = (1280, 720)
WARMUP, FRAMES = 2, 10
# Baked sets are kept between runs: the bake is incremental, so a rerun costs seconds.
BAKE_ROOT = Path(tempfile.gettempdir()) / "seacabin-bench-mirror"


def _scene_dir() -> Path:
    if os.environ.get("SEACABIN_BENCH_BAKED"):
        return Path(os.environ["SEACABIN_BENCH_BAKED"])
    blend = CABIN
    if not blend.is_file():
        blend = BAKE_ROOT / "mirror.blend"
        if not blend.is_file():
            BAKE_ROOT.mkdir(parents=True, exist_ok=True)
            subprocess.run(
                [sys.executable, str(FIXTURE), str(blend)], check=True, capture_output=True
            )
    return bake(blend, BAKE_ROOT / "baked", profile="preview").scene_dir


def _frame_ms(renderer: Renderer, output: OffscreenOutput, camera) -> tuple[float, float]:
    """Median wall time of one frame with the mirror on and off, each frame drained with
    ctx.finish(). The two kinds alternate so that both see the same machine load."""
    frames = [renderer.frame(camera, 0.0, Settings(mirror=on)) for on in (True, False)]
    times: tuple[list[float], list[float]] = ([], [])
    for i in range(WARMUP + FRAMES):
        for frame, out in zip(frames, times, strict=True):
            renderer.ctx.finish()
            t0 = time.perf_counter()
            renderer.render(frame, output.fbo)
            renderer.ctx.finish()
            if i >= WARMUP:
                out.append((time.perf_counter() - t0) * 1000.0)
    check_gl_error(renderer.ctx, "bench_mirror")
    return statistics.median(times[0]), statistics.median(times[1])


def run() -> list[dict]:
    scene_dir = _scene_dir()
    view = open_view(BakedSet(scene_dir), SIZE)
    ctx, scene, renderer, output = view.ctx, view.scene, view.renderer, view.output
    name = "mirror" if "mirror" in scene.cameras else next(iter(scene.cameras))
    camera = camera_from_preset(scene.cameras[name], SIZE[0] / SIZE[1])
    renderer.render(renderer.frame(camera, 0.0, Settings(mirror=True)), output.fbo)
    drawn = list(renderer.mirror.reflections_drawn)
    on, off = _frame_ms(renderer, output, camera)
    label = f"{scene.bakeset.name} '{name}' 1280x720"
    ctx.release()
    return [
        {
            "name": f"frame {label}, mirror on ({len(drawn)} reflected)",
            "value": on,
            "unit": "ms",
            "baseline": f"{off:.1f} ms mirror off",
            "ratio": on / off,
        },
        {"name": f"frame {label}, mirror off", "value": off, "unit": "ms"},
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
