"""A Cycles job: one Blender child run that can go to any machine, and the local way to run it.

A step that has several independent Blender runs (one per probe, material pass, lightmap pass
or part of its atlas) gives them to `ctx.run_cycles` as CyclesJobs instead of calling
run_blender_script itself, so that an executor can run them side by side on other machines
(bake/dask_executor.py); `ctx.cycles_parallel` tells it how many the executor runs at once.
A job names every file it reads (`inputs`, a file or a folder) and every file it writes
(`outputs`); the JSON job refers to them only through `file_ref(name)`, which is resolved to
wherever the files lie on the machine that runs it. Locally they are the step's own paths, so
nothing is copied.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .blender import run_blender_script

log = logging.getLogger(__name__)

FILE_REF = "seacabin-file:"  # a JSON string value "seacabin-file:NAME[/sub/path]" is a file


def file_ref(name: str, sub: str = "") -> str:
    """The job value that stands for input or output `name` (and `sub` inside a folder input)."""
    return f"{FILE_REF}{name}" + (f"/{sub}" if sub else "")


@dataclass(frozen=True)
class CyclesJob:
    script: str  # blender_scripts/<script>.py
    job: dict  # JSON job; its files only as file_ref(...)
    inputs: dict[str, Path]  # name -> file or folder the child reads
    outputs: dict[str, Path]  # name -> file the child writes (where it belongs to the step)
    source: Path  # what a failure is reported against
    label: str  # for the log and the timeline
    timeout: float | None = None


@dataclass
class JobTiming:
    label: str
    where: str
    start: float  # time.time() at the start and the end
    end: float


def resolve(value, paths: Mapping[str, Path]):
    """`value` with every file_ref replaced by its path in `paths`."""
    if isinstance(value, dict):
        return {k: resolve(v, paths) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [resolve(v, paths) for v in value]
    if isinstance(value, str) and value.startswith(FILE_REF):
        name, _, sub = value[len(FILE_REF) :].partition("/")
        return str(paths[name] / sub if sub else paths[name])
    return value


@dataclass
class LocalCycles:
    """Runs the jobs one after another in child processes of this one (the default)."""

    timeline: list[JobTiming] = field(default_factory=list)
    where: str = "local"

    def __call__(
        self, jobs: list[CyclesJob], progress: Callable[[float], None] = lambda f: None
    ) -> list[dict]:
        """Each job's result; `progress` gets the fraction of all the jobs' Cycles work done."""
        results = []
        for i, job in enumerate(jobs):
            for out in job.outputs.values():
                out.parent.mkdir(parents=True, exist_ok=True)
            start = time.time()
            paths = {**job.inputs, **job.outputs}
            results.append(
                run_blender_script(
                    job.script,
                    resolve(job.job, paths),
                    job.source,
                    job.timeout,
                    progress=lambda f, i=i: progress((i + f) / len(jobs)),
                )
            )
            self.timeline.append(JobTiming(job.label, self.where, start, time.time()))
        return results


def run_cycles_locally(
    jobs: list[CyclesJob], progress: Callable[[float], None] = lambda f: None
) -> list[dict]:
    """StepContext's default `run_cycles`: the jobs in order, here."""
    return LocalCycles()(jobs, progress)
