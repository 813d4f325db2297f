"""Sun shadows: the shadow step's bake time (preview 1024², final 4096²) and the frame cost of
shadows off / PCF / PCSS at 1280x720 (baseline: the same view with shadows off).

Runs on baked/cabin when that set exists (with its shadow step), else on the box-on-a-plane
fixture of tests/fixtures/shadow_scene.py. Frame time is wall clock around render + ctx.finish()
and GPU time from a GL_TIME_ELAPSED query (ctx.query(time=True)); on llvmpipe both are CPU.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from seacabin.bake.pipeline import StepContext, StepResult
from seacabin.bake.steps import shadow
from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Camera, Settings
from seacabin.runtime.gl import create_headless_context
from seacabin.runtime.headless import open_view
from seacabin.runtime.mathutil import look_at, perspective
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

ROOT = Path(__file__).resolve().parent.parent
CABIN = Path(os.environ.get("SEACABIN_BENCH_BAKED", ROOT / "baked" / "cabin"))
SIZE = (1280, 720)
FRAMES = 5


def _fixture_set(tmp: Path) -> Path:
    from tests.fixtures.shadow_scene import bake_set, box, markers, plane, sun_toward

    meshes = [plane("Ground", 8.0), box("Box", (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 0.4)]
    sun = sun_toward(40.0, 200.0)
    return bake_set(tmp / "fixture", meshes, markers(sun, ((-3, -0.1, -3), (3, 2, 3))), 1024)


def _bake_rows(bakeset: BakedSet, tmp: Path) -> list[dict]:
    deps = {
        "markers": StepResult("markers", "", bakeset.root, {}, bakeset.step("markers"), {}),
        "scene": StepResult("scene", "", bakeset.root, {}, bakeset.step("scene"), {}),
    }
    rows, times = [], {}
    for profile in ("preview", "final"):
        options = shadow.PROFILES[profile]
        out = tmp / f"shadow-{profile}"
        out.mkdir()
        ctx = StepContext(blend=bakeset.root / "bench.blend", scene="bench", out_dir=out, deps=deps)
        t0 = time.perf_counter()
        shadow.run(ctx, options)
        times[profile] = time.perf_counter() - t0
        base = times["preview"]
        rows.append(
            {
                "name": f"shadow bake {profile} {options.size}² ({bakeset.name})",
                "value": times[profile],
                "unit": "s",
                "baseline": None if profile == "preview" else f"{base:.2f} s preview",
                "ratio": None if profile == "preview" else times[profile] / base,
            }
        )
    return rows


def _camera(scene: Scene) -> tuple[str, Camera]:
    if scene.cameras:
        name, preset = next(iter(scene.cameras.items()))
        return name, camera_from_preset(preset, SIZE[0] / SIZE[1])
    eye = np.array([3.0, 2.5, 4.0])
    view = look_at(eye, (0.0, 0.3, 0.0))
    return "fixture view", Camera(
        eye, view, perspective(0.8, SIZE[0] / SIZE[1], 0.1, 100.0), 0.1, 100.0
    )


def _frame_ms(
    ctx, renderer: Renderer, output, camera: Camera, settings: Settings
) -> tuple[float, float]:
    frame = renderer.frame(camera, 0.0, settings)
    renderer.render(frame, output.fbo)  # warm-up: program binds, texture uploads
    ctx.finish()
    query = ctx.query(time=True)
    gpu, t0 = 0.0, time.perf_counter()
    for _ in range(FRAMES):
        with query:
            renderer.render(frame, output.fbo)
        gpu += query.elapsed / 1e6
    ctx.finish()
    return (time.perf_counter() - t0) / FRAMES * 1000, gpu / FRAMES


def _frame_rows(bakeset: BakedSet) -> list[dict]:
    ctx = create_headless_context()
    try:
        view = open_view(bakeset, SIZE, ctx)
        scene, renderer, output = view.scene, view.renderer, view.output
        view_name, camera = _camera(scene)
        rows, base = [], None
        for mode in ("off", "pcf", "pcss"):
            wall, gpu = _frame_ms(ctx, renderer, output, camera, Settings(shadows=mode))
            base = base or (wall, gpu)
            for label, value, ref in (("wall", wall, base[0]), ("GPU query", gpu, base[1])):
                rows.append(
                    {
                        "name": f"frame {view_name} 1280x720 shadows {mode} ({label})",
                        "value": value,
                        "unit": "ms",
                        "baseline": None if mode == "off" else f"{ref:.1f} ms shadows off",
                        "ratio": None if mode == "off" else value / ref,
                    }
                )
    finally:
        ctx.release()
    return rows


def run() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="seacabin-bench-shadow-") as tmp:
        tmp = Path(tmp)
        if (CABIN / "manifest.json").is_file() and BakedSet(CABIN, verify=False).has_step("shadow"):
            bakeset = BakedSet(CABIN)
        else:
            bakeset = BakedSet(_fixture_set(tmp))
        return _bake_rows(bakeset, tmp) + _frame_rows(bakeset)


if __name__ == "__main__":
    for row in run():
        print(row)
