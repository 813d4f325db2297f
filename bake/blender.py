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


def run_blender_script(script: str, job: dict, source: Path, timeout: float | None = None) -> dict:
    """Run blender_scripts/<script>.py with `job`; return the dict the script wrote as result.

    `source` is the file that a failure is reported against when the child gives no better one.
    """
    with tempfile.TemporaryDirectory(prefix="seacabin-job-") as tmp:
        job_path = Path(tmp) / "job.json"
        result_path = Path(tmp) / "result.json"
        job_path.write_text(json.dumps(dict(job, result=str(result_path)), indent=1))
        cmd = [sys.executable, str(SCRIPTS / f"{script}.py"), str(job_path)]
        log.debug("blender child: %s", " ".join(cmd))
        try:
            proc = subprocess.run(
                cmd,
                capture_output=True,
                text=True,
                timeout=timeout,
                preexec_fn=partial(_die_with_parent, os.getpid()),
            )
        except subprocess.TimeoutExpired:
            raise BakeError(
                source, f"Blender script {script} timed out after {timeout} s"
            ) from None
        errors = []
        for line in proc.stdout.splitlines():
            if line.startswith(ERROR_TAG):
                path, _, problem = line[len(ERROR_TAG) :].partition(": ")
                errors.append(BakeError(path, problem))
        if len(errors) == 1:
            raise errors[0]
        if errors:
            raise BakeErrors(errors)
        if proc.returncode != 0 or not result_path.exists():
            tail = (proc.stderr.strip().splitlines() or proc.stdout.strip().splitlines() or ["?"])[
                -1
            ]
            raise BakeError(
                source, f"Blender script {script} failed (exit {proc.returncode}): {tail}"
            )
        for line in proc.stdout.splitlines():
            if line.startswith("SEACABIN-LOG "):
                log.info("%s", line[len("SEACABIN-LOG ") :])
        return json.loads(result_path.read_text())
