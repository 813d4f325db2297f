"""What a bake writes to a log that is not a terminal (bake/console.py, bake/pipeline.py):
one summary line per step, no temporary work folders or snapshot names, no line twice, never
wrapped; --quiet writes nothing on success, -v adds debug lines; and a long step's progress
reaches the log every PLAIN_PROGRESS_SECONDS.

The bakes run the cheap steps (tests/bake/cheap_steps/) through the real CLI, in a child
process whose stderr is a pipe."""

from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

from rich.console import Console

from seacabin.bake.console import PLAIN_PROGRESS_SECONDS, StepProgress

ROOT = Path(__file__).resolve().parents[2]
LONG = "x" * 150  # a folder name longer than any terminal: the log must not wrap it


def _bake(blend: Path, root: Path, *flags: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "tests.bake.cheap_bake", str(blend), str(root), *flags]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)


def _blend(tmp_path: Path) -> Path:
    blend = tmp_path / LONG / "cabin.blend"
    blend.parent.mkdir()
    blend.write_bytes(b"v1")
    return blend


def test_one_summary_line_per_step_and_no_temporary_paths(tmp_path):
    blend, root = _blend(tmp_path), tmp_path / "baked"
    proc = _bake(blend, root)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == len(set(lines)), lines
    for step in ("copy_blend", "summary"):
        summary = [line for line in lines if line.startswith(f"INFO {step}: ran in ")]
        assert len(summary) == 1 and "files" in summary[0], lines
    assert f"INFO blend/copy.bin: 2 bytes from {blend}" in lines
    for line in lines:
        assert ".tmp-" not in line and ".snapshot-" not in line, line
    assert lines[-1].startswith(str(root / "cabin") + ": updated; ran ")
    again = _bake(blend, root)
    cached = [line for line in again.stderr.splitlines() if ": cached, " in line]
    assert len(cached) == 2, again.stderr


def test_quiet_says_nothing_and_verbose_more(tmp_path):
    blend = _blend(tmp_path)
    quiet = _bake(blend, tmp_path / "q", "--quiet")
    assert quiet.returncode == 0 and quiet.stdout == quiet.stderr == "", quiet
    normal = _bake(blend, tmp_path / "n")
    verbose = _bake(blend, tmp_path / "v", "-v")
    assert verbose.returncode == 0
    debug = [line for line in verbose.stderr.splitlines() if line.startswith("DEBUG ")]
    assert debug and len(verbose.stderr.splitlines()) > len(normal.stderr.splitlines())


def test_a_long_step_shows_its_progress_in_a_log(caplog):
    now = [0.0]
    console = Console(file=open("/dev/null", "w"), force_terminal=False)  # noqa: SIM115
    progress = StepProgress(console, quiet=False, clock=lambda: now[0])
    with caplog.at_level(logging.INFO, logger="seacabin-bake"), progress:
        update = progress.factory("probes")
        update(0.1)  # too soon for a line
        now[0] = PLAIN_PROGRESS_SECONDS + 1
        update(0.4)
        now[0] += 1
        update(0.5)  # too soon after the last one
        now[0] += PLAIN_PROGRESS_SECONDS
        update(1.0)  # the step's own summary line says it is done
    assert [r.getMessage() for r in caplog.records] == [
        f"probes:  40% after {PLAIN_PROGRESS_SECONDS + 1:.0f} s"
    ]
