"""Bake time of the cabin per step, wall and CPU, against a baseline commit in the same run.

Each bake runs in its own process from a clean baked root: a copy of this tree's code, and the
code of BASELINE_COMMIT (`git archive` into a temporary folder, run with the same interpreter and
packages), so the ratio compares the two bake pipelines on the same machine at the same
moment. Wall time is the bake process's clock; CPU time is user + sys of the whole process tree
(resource.getrusage(RUSAGE_CHILDREN) after the process and its Blender children are reaped), and
per step the bake process's own rusage (every thread) plus its reaped children's, read as each
step starts and ends. On a machine shared with other work wall time mostly measures the load;
CPU time bounds what a quiet machine with c cores takes, about CPU / c when the work is spread
over the cores.

The preview profile always runs (new and baseline). The final profile runs with
SEACABIN_BENCH_FINAL=1 (tens of minutes of CPU each; SEACABIN_BENCH_FINAL_BASELINE=1 also bakes
the baseline's final profile). SEACABIN_BENCH_BASELINE=<commit> picks another baseline,
SEACABIN_BENCH_BASELINE=none skips it.

`python -m bench.bench_bake --one CODE_ROOT PROFILE BAKED_ROOT` times one bake and prints it as
JSON (CODE_ROOT: this repository or an unpacked commit).
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BLEND = ROOT / "assets_src" / "cabin.blend"
# The last commit before the bake's sample settings were reworked (issue 16's measurements).
BASELINE_COMMIT = "701b05e"

# Runs in the timed process with the code under test first on sys.path (its cwd): only the
# pipeline's public bake(), its on_step callback and each result's seconds, which every version
# of it has. Steps run one after another here, so a step's CPU is what the process tree used
# between the previous step's end and its own (a pipeline may announce several steps as
# running before it runs the first).
CHILD = r"""
import importlib, json, logging, resource, sys, time
from pathlib import Path
pipeline = importlib.import_module(sys.argv[5])

logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")

def cpu():
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime

blend, root, profile, out = sys.argv[1:5]
cpu_at_done, last = {}, [cpu()]
def on_step(name, state):
    if state == "done":
        cpu_at_done[name] = cpu() - last[0]
        last[0] += cpu_at_done[name]
t0 = time.perf_counter()
report = pipeline.bake(Path(blend), Path(root), profile=profile, on_step=on_step)
steps = {r.name: {"wall": r.seconds, "cpu": cpu_at_done[r.name]}
         for r in report.results if not r.cached}
Path(out).write_text(json.dumps({"wall": time.perf_counter() - t0, "steps": steps,
                                 "code": pipeline.__file__}))
"""


def _bake_in_process(code_root: Path, profile: str, baked_root: Path) -> dict:
    """One clean bake by the code under code_root; wall and process-tree CPU seconds."""
    out = baked_root.parent / f"{baked_root.name}.json"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    path, module = _importable(code_root, baked_root.parent / f"{baked_root.name}-imports")
    cmd = [sys.executable, "-c", CHILD, str(BLEND), str(baked_root), profile, str(out), module]
    env = dict(os.environ, PYTHONPATH=str(path))
    proc = subprocess.run(cmd, cwd=code_root, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    out.with_suffix(".log").write_text(proc.stderr)  # the steps' own log: per-pass times
    if proc.returncode != 0:
        raise RuntimeError(f"bake by {code_root} failed: {proc.stderr.strip()[-2000:]}")
    result = json.loads(out.read_text())
    if not Path(result["code"]).resolve().is_relative_to(code_root.resolve()):
        raise RuntimeError(f"the bake ran {result['code']}, not the code under {code_root}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "steps": result["steps"]}


def _importable(code_root: Path, shim: Path) -> tuple[Path, str]:
    """The PYTHONPATH and module name under which code_root's own pipeline imports.

    A tree that installs its folders as seacabin.bake, seacabin.runtime, ... (pyproject's
    package-dir) is reached through a `seacabin` package of links to them, which sys.path
    finds before this .venv's editable install of the repository itself; an older tree's
    top-level `bake` package straight from code_root."""
    pyproject = code_root / "pyproject.toml"
    if '"seacabin.bake" = "bake"' not in pyproject.read_text():
        return code_root, "bake.pipeline"
    package = shim / "seacabin"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    for name in ("bake", "runtime", "blender_scripts"):
        (package / name).symlink_to(code_root / name, target_is_directory=True)
    return shim, "seacabin.bake.pipeline"


def _baseline_tree(commit: str, into: Path) -> Path:
    """The repository at `commit`, unpacked (no git worktree, nothing in .git changes)."""
    into.mkdir(parents=True)
    archive = subprocess.run(
        ["git", "archive", "--format=tar", commit], cwd=ROOT, capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into


def _working_tree(into: Path) -> Path:
    """A copy of this tree as it is now (tracked and untracked, not ignored files), so edits
    made while the bench runs do not reach its bakes."""
    into.mkdir(parents=True)
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    for rel in filter(None, listed):
        src = ROOT / rel.decode()
        if src.is_file():
            (into / rel.decode()).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, into / rel.decode())
    return into


def _rows(profile: str, new: dict, base: dict | None, label: str) -> list[dict]:
    def row(name: str, value: float, unit: str, baseline: float | None) -> dict:
        return {
            "name": name,
            "value": value,
            "unit": unit,
            "baseline": None if baseline is None else f"{baseline:.1f} s at {label}",
            "ratio": None if not baseline or not value else baseline / value,
        }

    rows = [
        row(f"bake cabin {profile}: wall", new["wall"], "s", base and base["wall"]),
        row(f"bake cabin {profile}: CPU, process tree", new["cpu"], "s", base and base["cpu"]),
    ]
    for step, t in new["steps"].items():
        old = base["steps"].get(step) if base else None
        rows.append(row(f"  {profile} step {step}: wall", t["wall"], "s", old and old["wall"]))
        rows.append(row(f"  {profile} step {step}: CPU", t["cpu"], "s", old and old["cpu"]))
    return rows


def run() -> list[dict]:
    commit = os.environ.get("SEACABIN_BENCH_BASELINE", BASELINE_COMMIT)
    profiles = ["preview"]
    if os.environ.get("SEACABIN_BENCH_FINAL") == "1":
        profiles.append("final")
    rows = []
    with tempfile.TemporaryDirectory(prefix="seacabin-bench-bake-") as tmp:
        tmp = Path(tmp)
        new_tree = _working_tree(tmp / "new")
        base_tree = None if commit == "none" else _baseline_tree(commit, tmp / "baseline")
        for profile in profiles:
            new = _bake_in_process(new_tree, profile, tmp / f"new-{profile}")
            base = None
            final_base = os.environ.get("SEACABIN_BENCH_FINAL_BASELINE") == "1"
            if base_tree is not None and (profile == "preview" or final_base):
                base = _bake_in_process(base_tree, profile, tmp / f"base-{profile}")
            rows += _rows(profile, new, base, commit)
    return rows


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--one":
        code, profile, baked = Path(sys.argv[2]), sys.argv[3], Path(sys.argv[4])
        print(json.dumps(_bake_in_process(code, profile, baked), indent=1))
    else:
        for r in run():
            print(r)
