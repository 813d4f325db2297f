"""A Blender child reports Cycles' progress while it renders: blender_scripts/job.py's
CyclesPasses turns the render_stats handler's "Sample a/b" into SEACABIN-PROGRESS lines, which
bake/blender.py hands to the parent's callback as they come.

Two renders of SAMPLES samples each, counted as two passes: the parent must see fractions
inside each render (not only 0.5 and 1.0 at the ends of the passes), rising, ending at 1.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import seacabin.bake.blender as blender

pytestmark = pytest.mark.slow

SAMPLES = 16
RENDERS = """
import sys
from pathlib import Path

sys.path.insert(0, sys.argv[2])
import bpy
from job import CyclesPasses, main


def run(job):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device, scene.cycles.samples = "CPU", job["samples"]
    scene.cycles.use_adaptive_sampling, scene.cycles.use_denoising = False, False
    scene.render.resolution_x = scene.render.resolution_y = 16
    passes = CyclesPasses(2)
    for i in range(2):
        scene.render.filepath = str(Path(job["out"]) / f"frame{i}.png")
        bpy.ops.render.render(write_still=True)
        passes.finished()
    return {}


main(run)
"""


def test_a_cycles_render_reports_its_samples(tmp_path, monkeypatch):
    script = tmp_path / "two_renders.py"
    script.write_text(RENDERS)
    monkeypatch.setattr(blender, "SCRIPTS", tmp_path)
    real_popen = blender.subprocess.Popen

    def popen(cmd, **kw):  # the job script needs blender_scripts/ on its path
        return real_popen([*cmd, str(Path(blender.__file__).parents[1] / "blender_scripts")], **kw)

    monkeypatch.setattr(blender.subprocess, "Popen", popen)
    seen: list[float] = []
    job = {"samples": SAMPLES, "out": str(tmp_path)}
    blender.run_blender_script("two_renders", job, Path("x.blend"), 300, seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0
    inside = [f for f in seen if f not in (0.5, 1.0)]
    assert any(0.0 < f < 0.5 for f in inside), seen
    assert any(0.5 < f < 1.0 for f in inside), seen
