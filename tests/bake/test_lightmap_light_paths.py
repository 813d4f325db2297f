"""The lightmap is baked with the bounces of the probes and of the fidelity reference, and an
indirect clamp that is set and no looser than theirs.

Cycles' default path limits and indirect clamp (10) are part of what the fidelity harness calls
the truth (bake/fidelity.py) and of what the probes hold (bake/steps/probes.py). An unclamped
lightmap bake took, in the cabin's preview bake, paths that find the sun or a lamp through the
mirror, the chrome or the copper: texels up to 51 (E / pi) among neighbours of 0.02 to 0.2,
left by the denoiser as bright blotches on the ceiling and walls; at 10 the bedside lamp's
light off the inside of its shade still did (bake/steps/lightmap.py Options.paths). Checked
here: every profile's lightmap options carry the reference's bounces and a clamp in (0, 10],
and the Blender child sets exactly those on Cycles.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import asdict, replace
from pathlib import Path

import pytest

from seacabin.bake import fidelity
from seacabin.bake.steps import lightmap, probes

ROOT = Path(__file__).resolve().parents[2]

# The Blender child's _configure on a fresh scene, then the Cycles settings it left.
_CONFIGURE = """
import json, sys
sys.path.insert(0, sys.argv[1])
import bpy
import bake_lightmap
job = json.loads(sys.argv[2])
scene = bpy.context.scene
bake_lightmap._configure(scene, job)
c = scene.cycles
print(json.dumps({
    "clamp_indirect": c.sample_clamp_indirect, "clamp_direct": c.sample_clamp_direct,
    "max_bounces": c.max_bounces, "diffuse_bounces": c.diffuse_bounces,
    "glossy_bounces": c.glossy_bounces, "transmission_bounces": c.transmission_bounces,
    "transparent_bounces": c.transparent_max_bounces,
}))
"""


@pytest.mark.parametrize("profile", sorted(lightmap.PROFILES))
def test_every_profile_bakes_with_the_reference_paths(profile):
    paths = lightmap.PROFILES[profile].paths
    reference = fidelity.Options().paths
    bounces = replace(paths, clamp_indirect=reference.clamp_indirect)
    assert bounces == reference, "lightmap and fidelity reference bounces differ"
    assert reference == probes.PROFILES[profile].paths, "probe and reference paths differ"
    assert 0.0 < paths.clamp_indirect <= reference.clamp_indirect


def test_the_blender_child_sets_the_paths_on_cycles():
    paths = asdict(lightmap.Options().paths)
    job = {"samples": 4, "seed": 1, "paths": paths}
    proc = subprocess.run(
        [sys.executable, "-c", _CONFIGURE, str(ROOT / "blender_scripts"), json.dumps(job)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got.pop("clamp_direct") == 0.0
    assert got == pytest.approx(paths)
