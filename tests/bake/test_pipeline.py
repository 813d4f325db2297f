"""The whole step graph on the test scene: deterministic, incremental, and stale temporary
folders of a killed step are cleaned up."""

from __future__ import annotations

import json
import shutil

from seacabin.bake.pipeline import STEP_NAMES, bake


def test_two_clean_bakes_give_identical_manifests(test_blend, baked_test_scene, tmp_path):
    report = bake(test_blend, tmp_path / "baked", profile="preview")
    assert {r.name for r in report.results} == set(STEP_NAMES)
    first = json.loads((baked_test_scene / "manifest.json").read_text())
    second = json.loads((report.scene_dir / "manifest.json").read_text())
    differ = sorted(f for f in first["files"] if first["files"][f] != second["files"].get(f))
    assert not differ, f"files differ between two clean bakes: {differ}"
    assert first == second


def test_no_change_rebake_runs_nothing_and_cleans_killed_step_folders(
    test_blend, baked_test_scene, tmp_path
):
    # A copy of the session's clean bake of this .blend (cache, builds and the published link).
    root = tmp_path / "baked"
    shutil.copytree(baked_test_scene.parent, root, symlinks=True)
    stale = root / ".cache" / "test" / "scene" / ".tmp-killed"
    stale.mkdir(parents=True)
    (stale / "half.gltf").write_text("{")
    again = bake(test_blend, root, profile="preview")
    assert all(r.cached for r in again.results)
    assert not again.changed
    assert not stale.exists()
