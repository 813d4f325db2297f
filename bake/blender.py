"""Run a script from blender_scripts/ in a child Python process that imports bpy.

Blender's global state, its stdout noise and its crashes stay in the child. The parent passes
a JSON job and reads a JSON result; a failing child reports one line `SEACABIN-ERROR path: problem`
that becomes a BakeError here.
"""

from __future__ import annotations

import ctypes
import json
import logging
import os
import signal
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable
from functools import partial
from pathlib import Path

from .errors import BakeError, BakeErrors

log = logging.getLogger(__name__)

SCRIPTS = Path(__file__).resolve().parent.parent / "blender_scripts"
ERROR_TAG = "SEACABIN-ERROR "
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent(parent: int) -> None:
    """In the child, before exec: have the kernel SIGKILL it when the bake process dies, so a
    killed bake leaves no Blender running (prctl PR_SET_PDEATHSIG; Linux, where the bake runs)."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


PROGRESS_TAG = "SEACABIN-PROGRESS "
LOG_TAG = "SEACABIN-LOG "
DEBUG_TAG = "SEACABIN-DEBUG "


def _kill_after(proc: subprocess.Popen, timeout: float | None, fired: list) -> threading.Timer:
    def kill() -> None:
        fired.append(True)
        proc.kill()

    timer = threading.Timer(timeout if timeout is not None else 1e9, kill)
    timer.daemon = True
    if timeout is not None:
        timer.start()
    return timer


def run_blender_script(
    script: str,
    job: dict,
    source: Path,
    timeout: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict:
    """Run blender_scripts/<script>.py with `job`; return the dict the script wrote as result.

    `source` is the file that a failure is reported against when the child gives no better one.
    The child's stdout is read as it comes: `SEACABIN-PROGRESS f` lines (blender_scripts/job.py)
    go to `progress`, `SEACABIN-LOG` lines to this log at once, so a long Cycles job shows that
    it advances. Its stderr (Blender's own noise) goes to a file and only its last line is kept.
    """
    with tempfile.TemporaryDirectory(prefix="seacabin-job-") as tmp:
        job_path = Path(tmp) / "job.json"
        result_path = Path(tmp) / "result.json"
        job_path.write_text(json.dumps(dict(job, result=str(result_path)), indent=1))
        cmd = [sys.executable, str(SCRIPTS / f"{script}.py"), str(job_path)]
        log.debug("blender child: %s", " ".join(cmd))
        errors = []
        stdout_tail: list[str] = []
        timed_out: list[bool] = []
        with open(Path(tmp) / "stderr.txt", "w+") as stderr:
            proc = subprocess.Popen(
                cmd,
                stdout=subprocess.PIPE,
                stderr=stderr,
                text=True,
                bufsize=1,
                preexec_fn=partial(_die_with_parent, os.getpid()),
            )
            timer = _kill_after(proc, timeout, timed_out)
            try:
                for line in proc.stdout:
                    line = line.rstrip("\n")
                    if line.startswith(PROGRESS_TAG):
                        if progress is not None:
                            try:
                                progress(float(line[len(PROGRESS_TAG) :]))
                            except ValueError:
                                pass  # a garbled line moves no bar
                    elif line.startswith(LOG_TAG):
                        log.info("%s", line[len(LOG_TAG) :])
                    elif line.startswith(DEBUG_TAG):
                        log.debug("%s", line[len(DEBUG_TAG) :])
                    elif line.startswith(ERROR_TAG):
                        path, _, problem = line[len(ERROR_TAG) :].partition(": ")
                        errors.append(BakeError(path, problem))
                    elif line.strip():
                        stdout_tail = [*stdout_tail[-20:], line]
                returncode = proc.wait()
            finally:
                timer.cancel()
                if proc.poll() is None:  # interrupted while reading: the child goes too
                    proc.kill()
                    proc.wait()
            stderr.seek(0)
            stderr_lines = stderr.read().strip().splitlines()
        if timed_out:
            raise BakeError(source, f"Blender script {script} timed out after {timeout} s")
        if len(errors) == 1:
            raise errors[0]
        if errors:
            raise BakeErrors(errors)
        if returncode != 0 or not result_path.exists():
            tail = (stderr_lines or stdout_tail or ["?"])[-1]
            raise BakeError(source, f"Blender script {script} failed (exit {returncode}): {tail}")
        return json.loads(result_path.read_text())
