"""Where the steps run: here, one after another (LocalExecutor, the default), or on a Dask
cluster (bake/dask_executor.py, `seacabin-bake SCENE --scheduler ...`).

The pipeline decides which steps run and in what cache entry (bake/pipeline.py); an executor
only runs them. `submit` hands it a StepTask whose DEPENDS are met; `next_done` blocks until
one submitted step has finished and has written its files into the task's `out_dir` (a staging
folder the pipeline then hashes and moves into the cache), and returns its StepDone. A failure
raises from `next_done`: a BakeError is the one-line error the CLI prints.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from seacabin.runtime.contract import encode

from .cycles_jobs import JobTiming, LocalCycles
from .errors import BakeError

log = logging.getLogger(__name__)

LOCAL_CLUSTER = "local:"  # --scheduler local:N starts a LocalCluster of N worker processes


@dataclass(frozen=True)
class StepTask:
    module: str  # the step's importable module name (bake.steps.<name>)
    name: str
    key: str
    options: object  # the step's Options for this bake's profile
    scene: str
    blend: Path  # the bake's snapshot of the .blend
    blend_sha: str
    out_dir: Path  # the staging folder the step's files go to
    deps: dict  # name -> StepResult of each of its DEPENDS


@dataclass
class StepDone:
    name: str
    data: dict  # the step's record, encoded
    seconds: float
    timeline: list[JobTiming] = field(default_factory=list)


class Executor(Protocol):
    def submit(self, task: StepTask, progress: Callable[[float], None]) -> None: ...

    def next_done(self) -> StepDone: ...

    def close(self) -> None: ...


def execute_step(task: StepTask, ctx) -> dict:
    """Run the step's module in `ctx` (a StepContext) and return its record, encoded."""
    import importlib

    module = importlib.import_module(task.module)
    record = module.run(ctx, task.options)
    if not dataclasses.is_dataclass(record) or getattr(record, "STEP", None) != task.name:
        where = f"bake/steps/{task.name}.py"
        raise TypeError(f"{where}: run() must return its record from runtime/contract.py")
    return encode(record)


class LocalExecutor:
    """Today's bake: each step in this process, in the order submitted, its Blender children
    one at a time. No daemon, nothing to set up."""

    def __init__(self) -> None:
        self._queue: list[tuple[StepTask, Callable[[float], None]]] = []

    def submit(self, task: StepTask, progress: Callable[[float], None]) -> None:
        self._queue.append((task, progress))

    def next_done(self) -> StepDone:
        from .pipeline import StepContext, _paths_in_log

        task, progress = self._queue.pop(0)
        cycles = LocalCycles(where="local")
        t0, start = time.perf_counter(), time.time()
        ctx = StepContext(task.blend, task.scene, task.out_dir, task.deps, progress, cycles)
        # The log names the step's files as the baked set does, not by the staging folder.
        with _paths_in_log([(f"{task.out_dir}/", ""), (str(task.out_dir), task.name)]):
            data = execute_step(task, ctx)
        seconds = time.perf_counter() - t0
        step = JobTiming(f"step {task.name}", "local", start, time.time())
        return StepDone(task.name, data, seconds, [step, *cycles.timeline])

    def close(self) -> None:
        self._queue.clear()


def open_executor(scheduler: str | None, blend: Path) -> Executor:
    """The executor for --scheduler: None runs here; tcp://host:port or local:N use Dask.
    Errors are reported against the `blend` being baked."""
    if scheduler is None:
        return LocalExecutor()
    if scheduler.startswith(LOCAL_CLUSTER):
        count = scheduler[len(LOCAL_CLUSTER) :]
        if not count.isdigit() or not 1 <= int(count) <= 256:
            raise BakeError(blend, f"--scheduler {scheduler}: local:N needs N in 1..256")
    elif "://" not in scheduler:
        raise BakeError(
            blend, f"--scheduler {scheduler}: not tcp://HOST:PORT (a dask scheduler) or local:N"
        )
    from .dask_executor import DaskExecutor  # imported only when asked for: dask is heavy

    return DaskExecutor(scheduler, blend)
