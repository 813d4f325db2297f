"""Dask worker plugins that break a cluster bake on purpose, each once (a marker file records it).

They act from outside the bake's code, as a crash or a damaged transfer would: the bake's own
code has no test hooks. A plugin is pickled to every worker (the nanny also gives it to a worker
it restarts); the marker file, created exclusively, makes the fault happen once in the cluster.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import psutil
from distributed import WorkerPlugin


def _first(marker: Path) -> bool:
    """True for the one caller that creates `marker`."""
    try:
        os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


class KillWorkerOnce(WorkerPlugin):
    """SIGKILL the worker process while the first task whose key starts with `prefix` has its
    Blender child running: the child dies with it (PR_SET_PDEATHSIG), mid-render.

    The kill waits for the child itself, not for a time: a small render can be over in less
    than any fixed delay on a fast machine, and a kill after the task would test nothing."""

    def __init__(self, prefix: str, marker: Path, poll: float = 0.02) -> None:
        self.prefix, self.marker, self.poll = prefix, Path(marker), poll
        self.executing: set = set()  # this worker's tasks of `prefix` now running

    def transition(self, key, start, finish, **kwargs) -> None:
        if not str(key).startswith(self.prefix):
            return
        if finish == "executing":
            self.executing.add(key)
            threading.Thread(target=self._kill_during, args=(key,), daemon=True).start()
        else:
            self.executing.discard(key)

    def _kill_during(self, key) -> None:
        me = psutil.Process()
        while key in self.executing and not self.marker.exists():
            if any(_is_blender_child(c) for c in me.children()) and _first(self.marker):
                os.kill(os.getpid(), signal.SIGKILL)
            time.sleep(self.poll)


def _is_blender_child(proc: psutil.Process) -> bool:
    try:
        return any("blender_scripts" in part for part in proc.cmdline())
    except psutil.Error:  # it ended while we looked
        return False


class CorruptResultOnce(WorkerPlugin):
    """Flip one byte of one file in the first result of a task whose key starts with `prefix`,
    as it sits on the worker before it is sent: what a damaged transfer would deliver."""

    def __init__(self, prefix: str, marker: Path) -> None:
        self.prefix, self.marker = prefix, Path(marker)

    def setup(self, worker) -> None:
        self.worker = worker

    def transition(self, key, start, finish, **kwargs) -> None:
        if finish != "memory" or not str(key).startswith(self.prefix):
            return
        result = self.worker.data[key]
        files = result["files"] if "files" in result else next(iter(result["outputs"].values()))
        if not files:
            return  # a step that wrote no file: nothing to damage
        rel, (digest, data) = sorted(files.items())[0]
        if data and _first(self.marker):
            files[rel] = (digest, bytes([data[0] ^ 0xFF]) + data[1:])
