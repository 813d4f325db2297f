"""Still frame at 1280x720 on llvmpipe for every camera preset of the cabin: today's renderer
against the renderer at commit OLD_COMMIT, in the same run, plus today's renderer with its
culling, early-outs and deferred shading off (Settings.fast_paths=False).

The old commit runs from a `git worktree add` of it in a temporary folder, with this .venv's
python and PYTHONPATH at that worktree (bench/frame_worker.py is written against the runtime
calls both versions have). The old code cannot read today's baked set (the manifest contract
changed), so the old commit bakes the cabin once with its own pipeline into a cache folder
(SEACABIN_BENCH_OLD_BAKED overrides it). Each path renders in its own process with
LP_NUM_THREADS=0, so that process's CPU time is the frame's rendering work even on a loaded
machine; wall time is reported beside it (it is not steady on a loaded machine).

Rows: CPU and wall ms per frame for each path, the ratios old/new (goal >= 3), and mean FLIP
between today's unoptimized and optimized frames (full resolution; must stay < 0.01: the fast
paths must not change the picture) and between the old and new frames. The latter is large:
the cabin's presets, materials and lighting (lightmaps, lamp shadows) changed since the old
commit, so the picture check is the one against today's unoptimized path.
"""

from __future__ import annotations

import json
import logging
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import flip_evaluator
import numpy as np
from PIL import Image

from bench.bench_viewer import _baked_scene

log = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parent.parent
OLD_COMMIT = "97fb1d0"
SIZE = "1280x720"
# CPU time with LP_NUM_THREADS=0 varies little from frame to frame within a stretch, but a
# shared machine runs whole processes up to 45% slower for minutes at a time: six rounds
# alternate old and new and keep each side's least disturbed, two frames a preset each (with
# three, the same code's ratio ranged 2.5-4.1x as one side or the other drew only slow rounds).
FRAMES = int(os.environ.get("SEACABIN_BENCH_FRAMES", "2"))
ROUNDS = int(os.environ.get("SEACABIN_BENCH_ROUNDS", "6"))
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "seacabin-bench"


def _old_tree(tmp: Path) -> Path:
    tree = tmp / f"seacabin-{OLD_COMMIT}"
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), OLD_COMMIT],
        check=True,
        capture_output=True,
    )
    return tree


def _remove_tree(tree: Path) -> None:
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], capture_output=True
    )


def _env(tree: Path) -> dict:
    return dict(os.environ, PYTHONPATH=str(tree), LP_NUM_THREADS="0")


def _old_baked(tree: Path) -> Path:
    """The cabin baked by the old commit's own pipeline (preview profile), cached by commit."""
    given = os.environ.get("SEACABIN_BENCH_OLD_BAKED")
    if given:
        return Path(given)
    root = CACHE / f"baked-{OLD_COMMIT}-preview"
    if not (root / "cabin" / "manifest.json").is_file():
        log.warning("baking the cabin with commit %s once into %s (minutes)", OLD_COMMIT, root)
        # The old commit's own pipeline, by its own import name (before the seacabin.* names).
        cmd = [sys.executable, "-m", "bake.cli", str(tree / "assets_src" / "cabin.blend")]
        cmd += ["--profile", "preview", "--out", str(root)]
        subprocess.run(cmd, check=True, cwd=tree, env=_env(tree), capture_output=True)
    return root / "cabin"


def _render(tree: Path, baked: Path, out: Path, variants: str) -> dict:
    package = "seacabin.runtime" if tree == ROOT else "runtime"  # the old commit's own name
    cmd = [sys.executable, str(ROOT / "bench" / "frame_worker.py"), "--baked", str(baked)]
    cmd += ["--package", package]
    cmd += ["--out", str(out), "--size", SIZE, "--frames", str(FRAMES), "--variants", variants]
    proc = subprocess.run(cmd, cwd=tree, env=_env(tree), capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"frame worker in {tree} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout)


def _mean_flip(a: str, b: str) -> float:
    ref = np.asarray(Image.open(a).convert("RGB"), np.float32) / 255.0
    test = np.asarray(Image.open(b).convert("RGB"), np.float32) / 255.0
    return float(flip_evaluator.evaluate(ref, test, "LDR")[1])


def _best(runs: list[dict], key: str, what: str) -> float:
    """The smallest per-run median (ms): the run least disturbed by other work."""
    return 1000.0 * min(statistics.median(run[key][what]) for run in runs)


def run() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="seacabin-bench-frame-") as tmp_name:
        tmp = Path(tmp_name)
        new_baked = _baked_scene(tmp / "new-bake")
        tree = _old_tree(tmp)
        try:
            old_baked = _old_baked(tree)
            old_runs, new_runs = [], []
            for i in range(ROUNDS):
                old_runs.append(_render(tree, old_baked, tmp / f"old{i}", "default"))
                new_runs.append(_render(ROOT, new_baked, tmp / f"new{i}", "default,unoptimized"))
        finally:
            _remove_tree(tree)
        return _rows(old_runs, new_runs)


def _rows(old_runs: list[dict], new_runs: list[dict]) -> list[dict]:
    rows = []
    presets = [k.split("/", 1)[1] for k in new_runs[0] if k.startswith("default/")]
    for name in presets:
        old_key, new_key, slow_key = f"default/{name}", f"default/{name}", f"unoptimized/{name}"
        if old_key not in old_runs[0]:
            log.warning("preset %s is not in the old bake", name)
            continue
        cpu_old, cpu_new = _best(old_runs, old_key, "cpu_s"), _best(new_runs, new_key, "cpu_s")
        wall_old, wall_new = _best(old_runs, old_key, "wall_s"), _best(new_runs, new_key, "wall_s")
        cpu_slow = _best(new_runs, slow_key, "cpu_s")
        flip_old = _mean_flip(old_runs[0][old_key]["png"], new_runs[0][new_key]["png"])
        flip_slow = _mean_flip(new_runs[0][slow_key]["png"], new_runs[0][new_key]["png"])
        label = f"frame {name} {SIZE}"
        rows += [
            {
                "name": f"{label}: CPU per frame (goal: old/new >= 3)",
                "value": cpu_new,
                "unit": "ms",
                "baseline": f"{cpu_old:.0f} ms at {OLD_COMMIT}",
                "ratio": cpu_old / cpu_new,
            },
            {
                "name": f"{label}: wall per frame",
                "value": wall_new,
                "unit": "ms",
                "baseline": f"{wall_old:.0f} ms at {OLD_COMMIT}",
                "ratio": wall_old / wall_new,
            },
            {
                "name": f"{label}: CPU, fast paths off / on",
                "value": cpu_slow,
                "unit": "ms",
                "baseline": f"{cpu_new:.0f} ms with them",
                "ratio": cpu_slow / cpu_new,
            },
            {
                "name": f"{label}: mean FLIP, fast paths off vs on (< 0.01)",
                "value": flip_slow,
                "unit": "FLIP",
            },
            {"name": f"{label}: mean FLIP vs {OLD_COMMIT}", "value": flip_old, "unit": "FLIP"},
        ]
    return rows
