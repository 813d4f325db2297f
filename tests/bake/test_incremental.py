"""Incremental and deterministic bakes of the material half (markers, scene, usd; ocean too when
that step exists, as a step that reads only the markers).

- A second bake with nothing changed runs no step (the CLI says "ran no step").
- A changed material (the fixture rebuilt with another sphere roughness) reruns the steps that
  read the .blend or its scene output (markers, scene, usd); markers' output is unchanged, so a
  step that depends only on markers stays cached.
- Two clean bakes of the same file into different folders give identical manifests: every
  output byte (Cycles with a fixed seed, xatlas, PNG and glTF writers) is reproducible.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.bake.scenes import MATERIAL_STEPS, ROOT, bake, build_blend

pytestmark = pytest.mark.slow
STEPS = MATERIAL_STEPS + (
    ("ocean",) if importlib.util.find_spec("seacabin.bake.steps.ocean") else ()
)


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    d = tmp_path_factory.mktemp("incremental")
    blend = build_blend("build_test_scene", d / "src" / "scene.blend")
    original = blend.read_bytes()
    report = bake(blend, d / "baked", STEPS)
    manifest = json.loads((report.scene_dir / "manifest.json").read_text())
    return d, blend, report, original, manifest


def _cached(report) -> dict[str, bool]:
    return {r.name: r.cached for r in report.results}


def _own_copy(first, tmp_path) -> tuple[Path, Path]:
    """A copy of the module's baked root (cache included) and .blend for a test that changes
    them, so that no test depends on what another one did before it."""
    d, blend = first[:2]
    shutil.copytree(d / "baked", tmp_path / "baked", symlinks=True)
    (tmp_path / "src").mkdir()
    copy = tmp_path / "src" / blend.name
    copy.write_bytes(blend.read_bytes())
    return tmp_path / "baked", copy


def test_first_bake_runs_every_step(first):
    report = first[2]
    assert _cached(report) == dict.fromkeys(STEPS, False)


def test_unchanged_bake_runs_no_step(first):
    d, blend = first[:2]
    again = bake(blend, d / "baked", STEPS)
    assert _cached(again) == dict.fromkeys(STEPS, True)
    assert not again.changed


def test_cli_says_ran_no_step(first, tmp_path):
    """The CLI on the cache this module's bakes filled: `--only usd` asks for the material half
    they baked, so its first call runs no step either; its second call must say so."""
    root, blend = _own_copy(first, tmp_path)
    cmd = [sys.executable, "-m", "seacabin.bake.cli", str(blend), "--profile", "preview"]
    cmd += ["--only", "usd", "--out"]
    first_run = subprocess.run(
        [*cmd, str(root)], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert first_run.returncode == 0, first_run.stderr[-2000:]
    # The same baked root through a long path: the last line must still be one unwrapped line
    # (output is not a terminal here), whatever the path's length.
    long_root = tmp_path / ("a-long-folder-name-" * 6 + "baked")
    long_root.symlink_to(root, target_is_directory=True)
    again = subprocess.run(
        [*cmd, str(long_root)], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert again.returncode == 0, again.stderr[-2000:]
    lines = (again.stdout + again.stderr).strip().splitlines()
    assert lines[-1] == f"{long_root / blend.stem}: unchanged; ran no step"


def test_changed_material_reruns_only_its_dependents(first, tmp_path):
    report = first[2]
    root, blend = _own_copy(first, tmp_path)
    changed = build_blend("build_test_scene", tmp_path / "scene.blend", "--sphere-roughness", "0.7")
    blend.write_bytes(changed.read_bytes())  # same path, same scene name, new bytes
    again = bake(blend, root, STEPS)
    cached = _cached(again)
    assert not cached["markers"] and not cached["scene"] and not cached["usd"]
    if "ocean" in cached:
        assert cached["ocean"]  # markers' output did not change
    by_name = {r.name: r for r in again.results}
    old = {r.name: r for r in report.results}
    assert by_name["markers"].files == old["markers"].files
    assert by_name["markers"].data == old["markers"].data
    assert (
        by_name["scene"].files["textures/Sphere_arm.png"]
        != old["scene"].files["textures/Sphere_arm.png"]
    )
    # The ground's material did not change: its maps come out byte-identical.
    for rel in (
        "textures/Ground_arm.png",
        "textures/Ground_base.png",
        "textures/Ground_normal.png",
    ):
        assert by_name["scene"].files[rel] == old["scene"].files[rel]


def test_clean_bakes_are_identical(first, tmp_path):
    """The same .blend bytes baked into a fresh folder: the material steps' manifest entries
    and files come out byte for byte the same. (Only these steps: others are not this
    module's to pin.)"""
    original, manifest = first[3], first[4]
    blend = tmp_path / "src" / "scene.blend"
    blend.parent.mkdir()
    blend.write_bytes(original)
    other = bake(blend, tmp_path / "baked", MATERIAL_STEPS)
    again = json.loads((other.scene_dir / "manifest.json").read_text())
    for step in MATERIAL_STEPS:
        files = manifest["steps"][step]["files"]
        differ = [f for f in files if manifest["files"][f] != again["files"][f]]
        assert not differ, f"{step} is not reproducible: {differ}"
        assert again["steps"][step] == manifest["steps"][step]
    assert again["source"] == manifest["source"]
