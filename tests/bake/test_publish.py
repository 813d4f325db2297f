"""Publishing into a shared baked root: a bake touches only its own scene's builds, bakes of
one scene queue on a lock, and concurrent bakes never lose or mix a published set.

The steps are the cheap ones (tests/bake/cheap_steps/): the race is in the runner, the cache
and the publish, which they exercise exactly as the Blender steps do.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from seacabin.bake.errors import BakeError
from seacabin.runtime.bakeset import BakedSet
from tests.bake.cheap_bake import cheap_bake

ROOT = Path(__file__).resolve().parents[2]


def _blend(path: Path, content: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(content)
    return path


def _published(root: Path, scene: str) -> bytes:
    """The blend bytes the published set was baked from, after verifying every file."""
    baked = BakedSet(root / scene)  # raises unless every file matches its sha256
    copy = baked.path("blend/copy.bin").read_bytes()
    assert baked.step("copy_blend")["sha256"] == hashlib.sha256(copy).hexdigest()
    return copy


def test_baking_one_scene_keeps_a_scene_whose_name_extends_it(tmp_path):
    root = tmp_path / "baked"
    night = _blend(tmp_path / "src" / "cabin-night.blend", b"night v1")
    cabin = _blend(tmp_path / "src" / "cabin.blend", b"day v1")
    cheap_bake(night, root)
    for version in (b"day v1", b"day v2", b"day v3"):
        cabin.write_bytes(version)
        cheap_bake(cabin, root)
        assert _published(root, "cabin") == version
        assert _published(root, "cabin-night") == b"night v1"
    builds = sorted(p.name for p in (root / ".builds").iterdir())
    # cabin keeps its current and its previous build; cabin-night its one.
    assert len([b for b in builds if b.startswith("cabin-night-")]) == 1
    assert len(builds) == 3, builds


@pytest.mark.parametrize("name", [".builds", ".cache", ".locks", "..", "-x"])
def test_a_scene_name_that_could_name_the_roots_own_folders_is_refused(tmp_path, name):
    root = tmp_path / "baked"
    cheap_bake(_blend(tmp_path / "src" / "cabin.blend", b"day"), root)
    before = sorted(str(p.relative_to(root)) for p in root.rglob("*"))
    with pytest.raises(BakeError, match="scene name"):
        cheap_bake(_blend(tmp_path / "src" / f"{name}.blend", b"evil"), root)
    assert sorted(str(p.relative_to(root)) for p in root.rglob("*")) == before
    assert _published(root, "cabin") == b"day"


def test_a_reader_keeps_reading_the_build_it_opened_through_later_publishes(tmp_path):
    root = tmp_path / "baked"
    cabin = _blend(tmp_path / "src" / "cabin.blend", b"v0")
    cheap_bake(cabin, root)
    reader = BakedSet(root / "cabin")  # holds a shared lock on its build's manifest
    for version in (b"v1", b"v2", b"v3"):
        cabin.write_bytes(version)
        cheap_bake(cabin, root)
        assert _published(root, "cabin") == version
    assert reader.path("blend/copy.bin").read_bytes() == b"v0"
    reader.verify()  # every file of the opened build is still there and intact
    held = reader.root
    reader.close()
    cabin.write_bytes(b"v4")
    cheap_bake(cabin, root)
    assert not held.exists()  # released: the next publish removes it


def _start(blend: Path, root: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "tests.bake.cheap_bake", str(blend), str(root)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_concurrent_bakes_of_one_and_of_two_scenes_never_lose_a_set(tmp_path):
    root = tmp_path / "baked"
    rounds = 6
    for i in range(rounds):
        # Two versions of `cabin` (same scene, two source folders) and one of `cabin-night`,
        # all at once into one root.
        a = _blend(tmp_path / f"a{i}" / "cabin.blend", b"cabin A %d" % i)
        b = _blend(tmp_path / f"b{i}" / "cabin.blend", b"cabin B %d" % i)
        night = _blend(tmp_path / f"n{i}" / "cabin-night.blend", b"night %d" % i)
        procs = [_start(a, root), _start(b, root), _start(night, root)]
        outcomes = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
        for p in procs:
            p.stdout.close()
            p.stderr.close()
        assert all(rc == 0 for rc, _ in outcomes), f"round {i}: {outcomes}"
        assert _published(root, "cabin") in (b"cabin A %d" % i, b"cabin B %d" % i), f"round {i}"
        assert _published(root, "cabin-night") == b"night %d" % i, f"round {i}"
    leftovers = [p.name for p in (root / ".builds").iterdir() if p.name.startswith(".tmp-")]
    assert not leftovers


def _interruptible() -> None:
    """In the child before exec: SIGINT as a terminal gives it (default and unblocked). A
    child inherits an ignored or blocked SIGINT; one failed full run's child finished its step
    and published as if it had inherited one (what earlier test might cause it: not found)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def test_ctrl_c_mid_step_exits_130_in_one_line_and_leaves_nothing_behind(tmp_path):
    root = tmp_path / "baked"
    blend = _blend(tmp_path / "src" / "cabin.blend", b"v1")
    cheap_bake(blend, root)
    blend.write_bytes(b"v2")
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.bake.cheap_bake", str(blend), str(root)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "CHEAP_STEP_SECONDS": "60"},
        preexec_fn=_interruptible,
    )
    step_tmp = root / ".cache" / "cabin" / "copy_blend"
    try:
        for _ in range(600):
            if list(step_tmp.glob(".tmp-*")):
                break
            time.sleep(0.05)
        assert list(step_tmp.glob(".tmp-*")), "the step never started"
        proc.send_signal(signal.SIGINT)
        # Longer than the step: a bake that ignored the interrupt ends with its step (exit
        # 0, caught below) instead of timing out; a busy machine gets time to unwind.
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err[-2000:]
    assert err.strip().splitlines() == [
        "seacabin-bake: interrupted; the last published set is intact"
    ]
    assert _published(root, "cabin") == b"v1"
    assert not list(step_tmp.glob(".tmp-*"))
    assert sorted(p.name for p in blend.parent.iterdir()) == ["cabin.blend"]  # no snapshot left


def test_a_full_disk_while_publishing_is_one_line_and_leaves_no_staging_folder(
    tmp_path, monkeypatch, capsys
):
    import errno
    import shutil as real_shutil

    from seacabin.bake import publish
    from tests.bake.cheap_bake import main as cheap_cli

    root = tmp_path / "baked"
    blend = _blend(tmp_path / "src" / "cabin.blend", b"v1")
    cheap_bake(blend, root)
    blend.write_bytes(b"v2")
    copied = []
    copyfile = real_shutil.copyfile

    def copy_until_full(src, dst):
        if ".builds" in Path(dst).parts and copied:  # the build's second file: the disk is full
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        copied.append(dst)
        return copyfile(src, dst)

    monkeypatch.setattr(publish.shutil, "copyfile", copy_until_full)
    capsys.readouterr()
    assert cheap_cli([str(blend), str(root), "--quiet"]) == 2  # the error line alone
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seacabin-bake: error: "), lines
    assert lines[0].endswith(": No space left on device") and str(root) in lines[0]
    assert _published(root, "cabin") == b"v1"
    assert not [p for p in (root / ".builds").iterdir() if p.name.startswith(".tmp-")]
    assert sorted(p.name for p in blend.parent.iterdir()) == ["cabin.blend"]
