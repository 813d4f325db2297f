"""The cabin's preview bake here (LocalExecutor) against a 2-worker Dask LocalCluster on this
same machine, from a clean cache each: the ratio is the cluster's overhead where the two
workers share the same cores. Both bakes' per-task timelines (start and end of every step and
every Cycles job, and the worker that ran it) go to bench/dask_timeline.json.

From the local timeline, the bake on N machines is estimated by replaying its task graph on N
workers: a step starts when its DEPENDS have finished and holds a worker for its own time (its
duration less its Cycles jobs), then its Cycles jobs take any free worker each; the step ends
with its last job. Every task keeps the duration it had alone on this machine; transfers and
start-up are not in it (the measured 2-worker bake shows what they cost here).

On a cluster the lightmap's passes are baked in N parts of the atlas each and the material
maps one pass per task, which the local timeline (one job per lightmap pass, one for all the
material passes) does not show. So two replays bound the estimate: "whole", every local job as
one task (no split: the lower bound), and "split", each lightmap pass as N tasks of 1/N its
local time (a part's own start-up not counted: the upper bound). The material passes stay one
task in both.
"""

from __future__ import annotations

import heapq
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from seacabin.bake import pipeline
from seacabin.bake.pipeline import bake
from seacabin.runtime.image_read import read_float_image

# SEACABIN_BENCH_DASK_BLEND=other.blend times another scene (a quicker one on a busy machine).
BLEND = Path(
    os.environ.get(
        "SEACABIN_BENCH_DASK_BLEND",
        Path(__file__).resolve().parent.parent / "assets_src" / "cabin.blend",
    )
)
TIMELINE = Path(__file__).resolve().parent / "dask_timeline.json"
MACHINES = (1, 2, 4, 8, 16)


def _timed_bake(root: Path, scheduler: str | None) -> tuple[float, list[dict]]:
    t0 = time.perf_counter()
    report = bake(BLEND, root, profile="preview", scheduler=scheduler)
    seconds = time.perf_counter() - t0
    origin = min(t.start for t in report.timeline)
    timeline = [
        {
            "task": t.label,
            "worker": t.where,
            "start": round(t.start - origin, 3),
            "end": round(t.end - origin, 3),
        }
        for t in report.timeline
    ]
    return seconds, timeline


def _graph(timeline: list[dict], lightmap_parts: int = 1) -> dict[str, dict]:
    """step -> its own seconds, its Cycles jobs' seconds and its DEPENDS, from a timeline;
    each lightmap job as `lightmap_parts` jobs of an equal share of its time."""
    steps = {}
    for t in timeline:
        if t["task"].startswith("step "):
            name = t["task"][len("step ") :]
            depends = list(pipeline.load_step(name).DEPENDS)
            steps[name] = {"total": t["end"] - t["start"], "jobs": [], "depends": depends}
    for t in timeline:
        if not t["task"].startswith("step "):
            step, seconds = t["task"].split(" ")[0], t["end"] - t["start"]
            parts = lightmap_parts if step == "lightmap" else 1
            steps[step]["jobs"].extend([seconds / parts] * parts)
    for s in steps.values():
        s["own"] = max(s["total"] - sum(s["jobs"]), 0.0)
    return steps


def makespan(steps: dict[str, dict], workers: int) -> float:
    """The bake's length on `workers` workers: an event replay of the task graph in which each
    task, in the order it became ready, takes the worker that is free first."""
    free = [0.0] * workers  # when each worker is next free
    ready: list[tuple[float, int, str, str, float]] = []  # (ready at, order, step, kind, s)
    finished: dict[str, float] = {}
    jobs_left: dict[str, int] = {}
    last_job: dict[str, float] = {}
    released: set[str] = set()

    def release() -> None:
        for name, s in steps.items():
            if name not in released and all(d in finished for d in s["depends"] if d in steps):
                at = max([finished[d] for d in s["depends"] if d in steps] + [0.0])
                heapq.heappush(ready, (at, len(released), name, "own", s["own"]))
                released.add(name)

    release()
    order = len(steps)
    while ready:
        at, _, name, kind, seconds = heapq.heappop(ready)
        end = max(heapq.heappop(free), at) + seconds
        heapq.heappush(free, end)
        if kind == "own" and steps[name]["jobs"]:
            jobs_left[name], last_job[name] = len(steps[name]["jobs"]), end
            for job in steps[name]["jobs"]:
                order += 1
                heapq.heappush(ready, (end, order, name, "job", job))
            continue
        if kind == "job":
            jobs_left[name] -= 1
            last_job[name] = max(last_job[name], end)
            if jobs_left[name]:
                continue
            end = last_job[name]
        finished[name] = end
        release()
    return max(finished.values())


def compare_sets(local: Path, cluster: Path) -> dict[str, dict]:
    """The files whose bytes differ between the two baked sets, and by how much. The same
    bytes are expected of every file but two kinds, which are held to a tolerance instead:
    the lightmap, whose atlas parts each join their own meshes into one object (Cycles then
    draws other random paths per texel: the same estimate, other noise), so its mean must
    agree within 5% (the cabin's preview: 2.5% apart; its indirect pass's mean alone spread
    2.4% over seeds 1-3; a lost part would take tens of percent); and the 8-bit material maps,
    within one step (in one of two cluster bakes of the cabin's preview, one texel of one 512²
    normal map was one step apart; the other bake matched to the byte)."""
    a = json.loads((local / "manifest.json").read_text())["files"]
    b = json.loads((cluster / "manifest.json").read_text())["files"]
    assert sorted(a) == sorted(b), f"the sets hold other files: {sorted(set(a) ^ set(b))}"
    out: dict[str, dict] = {}
    for name in sorted(n for n in a if a[n] != b[n]):
        x, y = read_float_image(local / name), read_float_image(cluster / name)
        if name.endswith(".png"):
            step = float(np.abs(x - y).max()) * 255.0
            texels = int((x != y).any(-1).sum())
            out[name] = {"max_8bit_steps": step, "texels": texels, "within": step <= 1.0 + 1e-3}
        elif name == "lightmap/lightmap.exr":
            rel = abs(float(x.mean()) - float(y.mean())) / max(float(x.mean()), 1e-12)
            out[name] = {"mean_relative_difference": rel, "within": rel <= 0.05}
        else:
            out[name] = {"within": False}
    return out


def run() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="seacabin-bench-dask-") as tmp:
        local_s, local_tl = _timed_bake(Path(tmp) / "local", None)
        cluster_s, cluster_tl = _timed_bake(Path(tmp) / "cluster", "local:2")
        differences = compare_sets(
            Path(tmp) / "local" / BLEND.stem, Path(tmp) / "cluster" / BLEND.stem
        )
    record = {
        "scene": BLEND.name,
        "local": {"seconds": local_s, "tasks": local_tl},
        "local:2": {"seconds": cluster_s, "tasks": cluster_tl},
        "files_that_differ": differences,
    }
    TIMELINE.write_text(json.dumps(record, indent=1) + "\n")  # kept if what follows fails
    for name, diff in differences.items():
        assert diff.get("within", False), f"the cluster baked another {name}: {diff}"
    steps = _graph(local_tl)
    estimates = {n: makespan(steps, n) for n in MACHINES}
    split = {n: makespan(_graph(local_tl, n), n) for n in MACHINES}
    record["estimate_seconds_on_n_machines"] = {"whole": estimates, "split": split}
    TIMELINE.write_text(json.dumps(record, indent=1) + "\n")
    rows = [
        {"name": f"bake {BLEND.stem} preview, local", "value": local_s, "unit": "s"},
        {
            "name": f"bake {BLEND.stem} preview, Dask LocalCluster 2 workers (same cores)",
            "value": cluster_s,
            "unit": "s",
            "baseline": "local",
            "ratio": cluster_s / local_s,
        },
    ]
    for kind, replay in (("whole", estimates), ("split", split)):
        for n in MACHINES[1:]:
            rows.append(
                {
                    "name": f"  estimated speed-up on {n} machines (replay, lightmap {kind})",
                    "value": estimates[1] / replay[n],
                    "unit": "x",
                    "baseline": "1 machine replay",
                }
            )
    rows.append(
        {
            "name": "  critical path (longest chain of tasks, lightmap whole)",
            "value": makespan(steps, 10_000),
            "unit": "s",
            "baseline": "local",
            "ratio": makespan(steps, 10_000) / local_s,
        }
    )
    return rows
