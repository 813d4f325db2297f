"""The baked glTF's lamps in KHR_lights_punctual's units (lux, candela).

Blender's glTF importer with its default settings (lighting mode "Standard": candela and lux at
683 lm/W) reads the baked cabin's scene.gltf back into an empty scene; every lamp of the source
.blend must come back with its type and its watts (point, spot) or W/m² (sun) within 1%. The
reference is the source .blend itself, read by Blender in the same child process.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.bake.scenes import FIXTURES, ROOT

pytestmark = pytest.mark.slow


def test_blender_default_import_gives_back_the_sources_watts(baked_cabin):
    cmd = [
        sys.executable,
        str(FIXTURES / "reimport_roundtrip.py"),
        str(ROOT / "assets_src" / "cabin.blend"),
        str(baked_cabin / "scene.gltf"),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    both = json.loads(proc.stdout.strip().splitlines()[-1])
    source, imported = both["source"]["lights"], both["imported"]["lights"]
    assert len(source) == 3 and {w["type"] for w in source.values()} == {"SUN", "POINT", "SPOT"}
    assert imported.keys() == source.keys()
    for name, want in source.items():
        got = imported[name]
        assert got["type"] == want["type"], name
        assert got["energy"] == pytest.approx(want["energy"], rel=0.01), name
