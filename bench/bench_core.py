"""Bake time of the cabin (the preview profile; SEACABIN_BENCH_PROFILES=preview,final adds the
final one), the no-change re-bake, and headless frame time at 1280x720 for each camera preset
(baseline: the same view with every effect off, so the ratio is what the effects cost). Per-step
wall and CPU times against a baseline commit: bench/bench_bake.py."""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from seacabin.bake.pipeline import bake
from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import open_view
from seacabin.runtime.renderer import camera_from_preset

BLEND = Path(__file__).resolve().parent.parent / "assets_src" / "cabin.blend"
SIZE = (1280, 720)
FRAMES = 10
PROFILES = os.environ.get("SEACABIN_BENCH_PROFILES", "preview").split(",")


def _bake_rows(root: Path) -> list[dict]:
    rows = []
    times = {}
    for profile in PROFILES:
        t0 = time.perf_counter()
        report = bake(BLEND, root / profile, profile=profile)
        times[profile] = time.perf_counter() - t0
        base = times.get("preview")
        rows.append(
            {
                "name": f"bake cabin {profile} (clean)",
                "value": times[profile],
                "unit": "s",
                "baseline": "preview" if profile != "preview" else None,
                "ratio": times[profile] / base if profile != "preview" and base else None,
            }
        )
        for r in report.results:
            rows.append({"name": f"  step {r.name} ({profile})", "value": r.seconds, "unit": "s"})
        t0 = time.perf_counter()
        again = bake(BLEND, root / profile, profile=profile)
        t = time.perf_counter() - t0
        assert not any(not r.cached for r in again.results), "a no-change re-bake ran a step"
        rows.append(
            {
                "name": f"re-bake {profile}, nothing changed (goal < 2 s)",
                "value": t,
                "unit": "s",
                "baseline": f"clean {profile} bake",
                "ratio": t / times[profile],
            }
        )
    return rows


def _frame_ms(renderer, output, camera, settings) -> float:
    frame = renderer.frame(camera, 0.0, settings)
    renderer.render(frame, output.fbo)
    renderer.ctx.finish()
    t0 = time.perf_counter()
    for i in range(FRAMES):
        renderer.render(replace(frame, time=i / 30), output.fbo)
    renderer.ctx.finish()
    return (time.perf_counter() - t0) / FRAMES * 1000


def _frame_rows(scene_dir: Path) -> list[dict]:
    view = open_view(BakedSet(scene_dir), SIZE)
    scene, renderer, output = view.scene, view.renderer, view.output
    bare = Settings(ibl=False, shadows="off", mirror=False, ocean=False, fog=False)
    rows = []
    for name, preset in scene.cameras.items():
        camera = camera_from_preset(preset, SIZE[0] / SIZE[1])
        full = _frame_ms(renderer, output, camera, Settings())
        base = _frame_ms(renderer, output, camera, bare)
        rows.append(
            {
                "name": f"frame {name} 1280x720, all effects",
                "value": full,
                "unit": "ms",
                "baseline": f"{base:.1f} ms with effects off",
                "ratio": full / base,
            }
        )
    return rows


def run() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="seacabin-bench-") as tmp:
        rows = _bake_rows(Path(tmp))
        rows += _frame_rows(Path(tmp) / PROFILES[0] / "cabin")
    return rows
