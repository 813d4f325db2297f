"""Bakes on a Dask cluster of 2 local worker processes give the local bake's files, byte for byte,
also when a worker dies mid-render or a result is damaged on its way; a bad input gives the
local bake's one-line error and leaves the last good set as it was.

The probe fixture (two probes, tests/fixtures/build_probe_scene.py) with the steps markers, sky
and probes: each probe is a Cycles job of its own, so the cluster runs Blender in several worker
processes at once. Small renders (64 px, 8 samples) keep each bake to seconds of Cycles.
"""

from __future__ import annotations

import json
import logging
import shutil
import subprocess
import sys
from pathlib import Path

import dask
import pytest
from distributed import Client, LocalCluster

from seacabin.bake import cli, pipeline
from seacabin.bake.dask_executor import CYCLES_PREFIX, STEP_PREFIX
from seacabin.blender_scripts.material_passes import PASSES

from .dask_cli_bake import STEPS, small_renders
from .dask_hooks import CorruptResultOnce, KillWorkerOnce
from .scenes import ROOT, bake, build_blend, snapshot

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", autouse=True)
def small_profiles():
    with pytest.MonkeyPatch.context() as mp:
        small_renders(mp)
        yield


@pytest.fixture(scope="module")
def probe_blend(tmp_path_factory) -> Path:
    return build_blend("build_probe_scene", tmp_path_factory.mktemp("blend") / "probe.blend")


@pytest.fixture(scope="module")
def local_bake(probe_blend, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("local")
    bake(probe_blend, root, STEPS)
    return root / "probe"


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes, one thread each; the scheduler does not retry tasks of dead
    workers itself (the bake retries once), as for --scheduler local:N."""
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0"
        ) as c:
            yield c


def manifest(scene_dir: Path) -> dict:
    return json.loads((scene_dir / "manifest.json").read_text())


def test_two_workers_bake_the_local_files(probe_blend, local_bake, tmp_path):
    """--scheduler local:2 through the CLI: the same manifest (every sha256, every step's
    key and data) and the same files; the dashboard address and the workers' log lines are in
    the bake's log, naming no worker's private folder."""
    cmd = [sys.executable, "-m", "tests.bake.dask_cli_bake", str(probe_blend), str(tmp_path)]
    proc = subprocess.run(
        [*cmd, "--scheduler", "local:2"], cwd=ROOT, capture_output=True, text=True, timeout=1200
    )
    assert proc.returncode == 0, proc.stderr
    log = proc.stderr
    assert "dashboard http://" in log
    assert "INFO probes: 2 panoramas" in log  # a worker's log line, in the client's log
    assert "INFO probes: ran in " in log
    assert "seacabin-step-" not in log and ".tmp-" not in log and ".snapshot-" not in log, log
    assert manifest(tmp_path / "probe") == manifest(local_bake)
    assert snapshot(tmp_path / "probe") == snapshot(local_bake)


def test_material_passes_and_lightmap_parts_are_tasks_of_their_own(cluster, tmp_path_factory):
    """The scene step on the cluster: its export, then each material pass as its own Cycles
    task (the local bake bakes all six in one child); the lightmap's two passes in two parts
    of the atlas each (the local bake: one child per pass); the same files byte for byte."""
    blend = build_blend("build_material_scene", tmp_path_factory.mktemp("mat") / "mat.blend")
    local, remote = tmp_path_factory.mktemp("local-mat"), tmp_path_factory.mktemp("dask-mat")
    steps = ("markers", "scene", "sky", "lightmap")
    here = bake(blend, local, steps)
    there = bake(blend, remote, steps, scheduler=cluster.scheduler_address)

    def jobs(report, kind: str) -> list:
        return sorted((t for t in report.timeline if t.label.startswith(kind)), key=str)

    assert [t.label for t in jobs(here, "scene material")] == ["scene material maps"]
    assert sorted(t.label for t in jobs(there, "scene material")) == sorted(
        f"scene material {p}" for p in PASSES
    )
    assert len({t.where for t in jobs(there, "scene material")}) == 2  # both workers baked
    assert [t.label for t in jobs(here, "lightmap")] == ["lightmap direct", "lightmap indirect"]
    assert sorted(t.label for t in jobs(there, "lightmap")) == [
        f"lightmap {p} part {k}/2" for p in ("direct", "indirect") for k in (1, 2)
    ]
    assert manifest(remote / "mat") == manifest(local / "mat")
    assert snapshot(remote / "mat") == snapshot(local / "mat")


def test_worker_killed_mid_render_is_retried(probe_blend, local_bake, cluster, tmp_path, caplog):
    marker = tmp_path / "killed"
    with Client(cluster) as client:
        client.register_plugin(KillWorkerOnce(f"{CYCLES_PREFIX}-probes", marker), name="kill")
        try:
            with caplog.at_level(logging.INFO):
                bake(probe_blend, tmp_path / "baked", STEPS, scheduler=cluster.scheduler_address)
        finally:
            client.unregister_worker_plugin("kill")
    assert marker.exists(), "no worker was killed: the test tested nothing"
    assert "died" in caplog.text and "retrying it once" in caplog.text
    assert manifest(tmp_path / "baked" / "probe") == manifest(local_bake)
    assert snapshot(tmp_path / "baked" / "probe") == snapshot(local_bake)


def test_damaged_results_are_caught_and_rerun(probe_blend, local_bake, cluster, tmp_path, caplog):
    """One byte flipped in a step's result (sky) and in a Cycles job's (a probe), as they leave
    their workers: both are caught by their sha256, neither reaches the cache, both rerun."""
    markers = {"step": tmp_path / "step-damaged", "job": tmp_path / "job-damaged"}
    with Client(cluster) as client:
        client.register_plugin(
            CorruptResultOnce(f"{STEP_PREFIX}-sky", markers["step"]), name="step"
        )
        client.register_plugin(
            CorruptResultOnce(f"{CYCLES_PREFIX}-probes", markers["job"]), name="job"
        )
        try:
            with caplog.at_level(logging.INFO):
                bake(probe_blend, tmp_path / "baked", STEPS, scheduler=cluster.scheduler_address)
        finally:
            client.unregister_worker_plugin("step")
            client.unregister_worker_plugin("job")
    assert markers["step"].exists() and markers["job"].exists()
    assert caplog.text.count("do not match the sha256 the worker reported") == 2
    assert manifest(tmp_path / "baked" / "probe") == manifest(local_bake)
    assert snapshot(tmp_path / "baked" / "probe") == snapshot(local_bake)


def test_bake_error_on_a_worker_is_the_local_one_line_error(local_bake, cluster, tmp_path, capsys):
    """A .blend named like the good scene but without a sun lamp: the markers step fails on a
    worker (twice), with the error a local bake prints, and the published set stays."""
    bad = build_blend("build_test_scene", tmp_path / "bad" / "probe.blend", "--no-sun")
    order = tuple(s for s in pipeline.step_names() if s in STEPS)
    errors, roots = {}, {}
    for where, scheduler in (
        ("local", []),
        ("cluster", ["--scheduler", cluster.scheduler_address]),
    ):
        roots[where] = tmp_path / where
        shutil.copytree(local_bake.parent, roots[where], symlinks=True)
        before = snapshot(roots[where] / "probe")
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(pipeline, "step_names", lambda: order)
            code = cli.main([str(bad), "--out", str(roots[where]), *scheduler])
        assert code == 2
        errors[where] = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
        assert snapshot(roots[where] / "probe") == before
    assert errors["local"] and "no sun lamp" in errors["local"][0]
    assert errors["cluster"] == errors["local"]
