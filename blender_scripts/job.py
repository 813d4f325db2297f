"""The child side of bake/blender.py: read the JSON job, run, write the JSON result.

Runs inside the Blender Python process. Any JobError becomes the one line the parent turns into
its error message; other exceptions are reported against the job's source file.
"""

from __future__ import annotations

import json
import re
import sys
import traceback
from collections.abc import Callable
from pathlib import Path


class JobError(Exception):
    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path = str(path)
        self.problem = problem


class ContractError(JobError):
    """Several problems, each (file, problem), each reported on its own line."""

    def __init__(self, problems: list[tuple[str, str]]) -> None:
        super().__init__(*problems[0])
        self.problems = problems


def report(message: str) -> None:
    """A log line the parent shows in its own log."""
    print(f"SEACABIN-LOG {message}", flush=True)


def detail(message: str) -> None:
    """A debug line the parent shows with -v only (per-mesh reports: the step's data has them)."""
    print(f"SEACABIN-DEBUG {message}", flush=True)


def progress(fraction: float) -> None:
    """The job's progress, 0..1: bake/blender.py turns the line into the parent's bar."""
    print(f"SEACABIN-PROGRESS {min(max(fraction, 0.0), 1.0):.4f}", flush=True)


_SAMPLE = re.compile(r"Sample (\d+)/(\d+)")


class CyclesPasses:
    """Progress over a job's Cycles passes (renders and bakes), each counted as one share.

    Within a render the samples come from Blender's render_stats handler ("Sample 12/64");
    a bake reports nothing until it ends (Cycles' bake progress reaches no Python hook), so it
    moves the bar when done. Create it after the .blend is opened: opening a file drops the
    handlers.
    """

    def __init__(self, total: int) -> None:
        import bpy

        self.total, self.done, self._shown = max(int(total), 1), 0, -1.0
        bpy.app.handlers.render_stats.append(self._on_stats)

    def _on_stats(self, text, *_args) -> None:
        found = _SAMPLE.search(str(text))
        if found and int(found[2]) > 0:
            self._show((self.done + min(int(found[1]) / int(found[2]), 1.0)) / self.total)

    def _show(self, fraction: float) -> None:
        if fraction - self._shown >= 0.005 or fraction >= 1.0:  # at most ~200 lines a job
            self._shown = fraction
            progress(fraction)

    def finished(self) -> None:
        """One pass (a render or a bake) is done."""
        self.done = min(self.done + 1, self.total)
        self._show(self.done / self.total)


def open_blend(path: str):
    """Open a .blend, turning Blender's failures into one clear line."""
    import bpy

    p = Path(path)
    if not p.is_file():
        raise JobError(p, "file not found")
    with open(p, "rb") as fh:
        magic = fh.read(7)
    # .blend files start with "BLENDER"; Blender also accepts gzip/zstd-compressed ones.
    if magic != b"BLENDER" and magic[:2] != b"\x1f\x8b" and magic[:4] != b"\x28\xb5\x2f\xfd":
        raise JobError(p, "not a Blender file (bad header)")
    try:
        bpy.ops.wm.open_mainfile(filepath=str(p), load_ui=False)
    except RuntimeError as exc:
        raise JobError(p, f"Blender cannot read it ({str(exc).strip().splitlines()[-1]})") from None
    return bpy.context.scene


def main(run: Callable[[dict], dict]) -> None:
    job = json.loads(Path(sys.argv[1]).read_text())
    try:
        result = run(job)
    except JobError as exc:
        for path, problem in getattr(exc, "problems", [(exc.path, exc.problem)]):
            print(f"SEACABIN-ERROR {path}: {' '.join(problem.split())}", flush=True)
        sys.exit(2)
    except Exception as exc:  # noqa: BLE001 - any crash is reported against the source file
        traceback.print_exc()
        source = job.get("blend", "?")
        print(f"SEACABIN-ERROR {source}: {type(exc).__name__}: {' '.join(str(exc).split())}")
        sys.exit(2)
    Path(job["result"]).write_text(json.dumps(result, indent=1))
