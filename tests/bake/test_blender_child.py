"""The Blender child dies with the bake: SIGKILL of the parent leaves no child running."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# The parent: run_blender_script on a child script that records its pid and sleeps (it stands
# in for a long Cycles render; it needs no bpy).
PARENT = """
import sys
from pathlib import Path
import seacabin.bake.blender as blender
blender.SCRIPTS = Path(sys.argv[1])
blender.run_blender_script("sleepy", {}, Path("x.blend"))
"""
SLEEPY = """
import os, sys, time
from pathlib import Path
Path(sys.argv[0]).with_name("child.pid").write_text(str(os.getpid()))
time.sleep(120)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ")[-1][0] != "Z"  # a zombie has exited
    except FileNotFoundError:
        return False


def test_killing_the_bake_kills_its_blender_child(tmp_path):
    (tmp_path / "sleepy.py").write_text(SLEEPY)
    parent = subprocess.Popen(
        [sys.executable, "-c", PARENT, str(tmp_path)], cwd=ROOT, start_new_session=True
    )
    pid_file = tmp_path / "child.pid"
    deadline = time.monotonic() + 60
    while not pid_file.exists() or not pid_file.read_text():
        assert time.monotonic() < deadline, "the child never started"
        time.sleep(0.05)
    child = int(pid_file.read_text())
    assert _alive(child)
    try:
        parent.send_signal(signal.SIGKILL)  # the parent only: its group is left alone
        parent.wait()
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child), "the Blender child outlived the killed bake"
    finally:
        if _alive(child):
            os.kill(child, signal.SIGKILL)


# A child that reports half its progress, then waits for the parent to have seen it: a parent
# that reads the child's stdout only at its end never sees the line in time, and the child
# fails after its wait.
WAITING = """
import sys, time, json
from pathlib import Path
go = Path(sys.argv[0]).with_name("go")
print("SEACABIN-PROGRESS 0.5", flush=True)
print("SEACABIN-LOG half way", flush=True)
for _ in range(400):
    if go.exists():
        break
    time.sleep(0.05)
else:
    sys.exit(3)
print("SEACABIN-PROGRESS 1.0", flush=True)
job = json.loads(Path(sys.argv[1]).read_text())
Path(job["result"]).write_text("{}")
"""


def test_progress_reaches_the_parent_while_the_child_runs(tmp_path, monkeypatch, caplog):
    import logging

    import seacabin.bake.blender as blender

    (tmp_path / "waiting.py").write_text(WAITING)
    monkeypatch.setattr(blender, "SCRIPTS", tmp_path)
    seen = []

    def progress(fraction):
        seen.append(fraction)
        (tmp_path / "go").touch()

    with caplog.at_level(logging.INFO, logger="seacabin.bake.blender"):
        assert blender.run_blender_script("waiting", {}, Path("x.blend"), 60, progress) == {}
    assert seen == [0.5, 1.0]
    assert [r.getMessage() for r in caplog.records] == ["half way"]
