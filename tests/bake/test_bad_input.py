"""Bad input fails with one clear error and leaves the last good baked/<scene>/ untouched.

Each bad .blend takes the good one's place (same path, so the same scene name) and is baked
again, through the pipeline (the BakeError: one line naming the file and the problem) and
through the CLI (non-zero exit). After every failure each published file still has the bytes
the old manifest names (sha256). A bake killed with SIGKILL half-way through the scene step
leaves the old complete set, and the next run finishes the new one.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from seacabin.bake.errors import BakeError
from tests.bake.scenes import ROOT, assert_matches_manifest, bake, build_blend, snapshot

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad_input")
    blend = build_blend("build_test_scene", d / "src" / "scene.blend")
    report = bake(blend, d / "baked")
    assert_matches_manifest(report.scene_dir)
    return d, blend, blend.read_bytes(), snapshot(report.scene_dir)


def _cli_command(blend, baked) -> list[str]:
    """The CLI baking what the `good` fixture baked: the material half (`--only usd` runs usd
    and the steps it needs, markers and scene), not the lighting steps that set never had."""
    return [
        sys.executable,
        "-m",
        "seacabin.bake.cli",
        str(blend),
        "--out",
        str(baked),
        "--profile",
        "preview",
        "--only",
        "usd",
    ]


def _cli(blend, baked, timeout=600):
    cmd = _cli_command(blend, baked)
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def _bad_variants(d, original: bytes):
    """(name, bytes of the bad .blend or None for a missing file, words the error must hold)."""
    yield "missing", None, "file not found"
    yield "truncated", original[: len(original) // 3], "scene.blend"
    yield "not blender", b"this is not a blend file\n" * 20, "not a Blender file"
    flags = {"no sun": "--no-sun", "missing image": "--missing-image", "empty mesh": "--empty-mesh"}
    words = {
        "no sun": "no sun lamp",
        "missing image": "does_not_exist.png",
        "empty mesh": "no faces",
    }
    for name, flag in flags.items():
        out = build_blend(
            "build_test_scene", d / "variants" / name.replace(" ", "_") / "scene.blend", flag
        )
        yield name, out.read_bytes(), words[name]


def test_bad_inputs_fail_cleanly(good):
    d, blend, original = good[:3]
    scene_dir = d / "baked" / "scene"
    before = snapshot(scene_dir)  # the last good set, whatever an earlier test published
    for name, data, words in _bad_variants(d, original):
        if data is None:
            blend.unlink()
        else:
            blend.write_bytes(data)
        with pytest.raises(BakeError) as info:
            bake(blend, d / "baked")
        line = str(info.value)
        assert "\n" not in line and words in line, (name, line)
        assert str(info.value.path) != "", name
        proc = _cli(blend, d / "baked")
        assert proc.returncode != 0, name
        said = (proc.stdout + proc.stderr).strip().splitlines()[-1]  # one line, unwrapped
        assert "error:" in said and words in said, (name, said[-500:])
        assert snapshot(scene_dir) == before, f"{name}: the published set changed"
    blend.write_bytes(original)


def test_missing_image_names_the_image(good):
    d = good[0]
    blend = build_blend("build_test_scene", d / "img" / "scene.blend", "--missing-image")
    with pytest.raises(BakeError) as info:
        bake(blend, d / "img_baked")
    assert info.value.path.name == "does_not_exist.png"
    assert "scene.blend" in info.value.problem


def test_sigkill_mid_bake_keeps_old_set_and_rerun_finishes(good, tmp_path):
    d, blend, original = good[:3]
    baked = d / "baked"
    scene_dir = baked / "scene"
    before = snapshot(scene_dir)
    changed = build_blend("build_test_scene", tmp_path / "scene.blend", "--sphere-roughness", "0.9")
    blend.write_bytes(changed.read_bytes())  # the scene step must rerun
    cmd = _cli_command(blend, baked)
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    try:
        step_tmp = baked / ".cache" / "scene" / "scene"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not list(step_tmp.glob(".tmp-*")):
            assert proc.poll() is None, "the bake ended before its scene step"
            time.sleep(0.05)
        assert list(step_tmp.glob(".tmp-*")), "the scene step never started"
        time.sleep(2.0)  # well inside the Blender child's work
        assert proc.poll() is None, "the bake ended before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its Blender child, no clean-up
        proc.wait()
    assert snapshot(scene_dir) == before
    assert_matches_manifest(scene_dir)
    rerun = _cli(blend, baked)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    after = assert_matches_manifest(scene_dir)
    assert snapshot(scene_dir) != before
    assert after["source"]["file"] == "scene.blend"
    blend.write_bytes(original)
