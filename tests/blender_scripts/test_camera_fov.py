"""The preset's vertical field of view is the one Blender renders the camera with."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "camera_projection.py"


@pytest.mark.slow
def test_preset_fov_matches_blenders_projection_for_every_sensor_fit(tmp_path):
    out = tmp_path / "fov.json"
    proc = subprocess.run(
        [sys.executable, str(FIXTURE), str(out)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    cases = json.loads(out.read_text())
    assert len(cases) == 24
    fits = {c["case"].split()[0] for c in cases}
    assert fits == {"AUTO", "HORIZONTAL", "VERTICAL"}
    wrong = [
        f"{c['case']}: {math.degrees(c['markers']):.3f}° "
        f"vs Blender {math.degrees(c['blender']):.3f}°"
        for c in cases
        if abs(c["markers"] - c["blender"]) > 1e-5
    ]
    assert not wrong, "\n".join(wrong)
