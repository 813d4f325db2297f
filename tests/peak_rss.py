"""Run a command and measure its peak resident memory (the attack tests' memory bound)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path


def run_measured(cmd: list[str], log: Path, timeout: float = 300) -> tuple[int, str, float]:
    """(exit status, its stdout and stderr, peak RSS of the command in MiB).

    The command runs under tests/peak_rss_launcher.py, whose os.wait4 gives the rusage of that
    one command: neither the test process's own size (which a fork would carry into the
    child's high-water mark) nor other children count. Output goes to `log`, a file, so a
    chatty child can never block on a full pipe.
    """
    peak_file = log.with_suffix(".peak")
    launcher = [sys.executable, str(Path(__file__).with_name("peak_rss_launcher.py"))]
    with open(log, "w") as out:
        proc = subprocess.Popen(
            [*launcher, str(peak_file), *cmd], stdout=out, stderr=subprocess.STDOUT
        )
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
    peak_kib = int(peak_file.read_text())  # Linux: KiB
    return proc.returncode, log.read_text(), peak_kib / 1024
