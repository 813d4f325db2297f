"""Run a command and measure its peak resident memory (the attack tests' memory bound)."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path


def run_measured(cmd: list[str], log: Path, timeout: float = 300) -> tuple[int, str, float]:
    """(exit status, its stdout and stderr, peak RSS of the command in MiB).

    os.wait4 gives the rusage of this one child (RUSAGE_CHILDREN would be the maximum over
    every child the test process ever ran). Output goes to `log`, a file, so a chatty child
    can never block on a full pipe.
    """
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                proc.kill()
                os.wait4(proc.pid, 0)
                raise TimeoutError(f"{cmd} ran past {timeout} s")
            time.sleep(0.05)
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
    return proc.returncode, log.read_text(), usage.ru_maxrss / 1024  # Linux: KiB
