"""Dask worker plugins that break a cluster bake on purpose, each once (a marker file records it).

They act from outside the bake's code, as a crash or a damaged transfer would: the bake's own
code has no test hooks. A plugin is pickled to every worker (the nanny also gives it to a worker
it restarts); the marker file, created exclusively, makes the fault happen once in the cluster.
"""

from __future__ import annotations

import os
import signal
import threading
from pathlib import Path

from distributed import WorkerPlugin


def _first(marker: Path) -> bool:
    """True for the one caller that creates `marker`."""
    try:
        os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


class KillWorkerOnce(WorkerPlugin):
    """SIGKILL the worker process `after` seconds into the first task whose key starts with
    `prefix`: its Blender child dies with it (PR_SET_PDEATHSIG), mid-render."""

    def __init__(self, prefix: str, marker: Path, after: float = 1.5) -> None:
        self.prefix, self.marker, self.after = prefix, Path(marker), after

    def transition(self, key, start, finish, **kwargs) -> None:
        if finish == "executing" and str(key).startswith(self.prefix) and _first(self.marker):
            threading.Timer(self.after, os.kill, (os.getpid(), signal.SIGKILL)).start()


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
