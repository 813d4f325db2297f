"""The ocean backend follows the measurement: OceanPass(backend="auto") keeps whichever of the
compute and CPU paths its timing says is faster (timings injected, both ways round), says
which in its log line and backend_choice, and the real timer measures a finished update (a
sleep of known length inside update shows up in the time)."""

from __future__ import annotations

import logging
import time

import pytest

from seacabin.runtime.ocean.backend_choice import choose_backend, time_updates
from seacabin.runtime.panel import Stats, summary_lines
from tests.runtime.test_ocean_pass import ocean_pass, synthetic_scene


@pytest.fixture(scope="module")
def scene(module_ctx, tmp_path_factory):
    module_ctx.__enter__()
    scene = synthetic_scene(module_ctx, tmp_path_factory.mktemp("backend"), n=16)
    yield scene
    scene.sky_cubemap.release()


@pytest.mark.parametrize(("gpu_ms", "cpu_ms", "want"), [(86.0, 41.0, "cpu"), (3.0, 41.0, "gpu")])
def test_auto_keeps_the_faster_backend(module_ctx, scene, caplog, gpu_ms, cpu_ms, want):
    timings = {"gpu": gpu_ms, "cpu": cpu_ms}
    caplog.set_level(logging.INFO, logger="seacabin.runtime.passes.ocean")
    ocean = ocean_pass(module_ctx, scene, measure=lambda sim: timings[sim.backend])
    try:
        assert ocean.sim.backend == want
        assert ocean.backend_choice.ms == timings
        line = ocean.backend_choice.describe()
        name = "CPU FFT" if want == "cpu" else "compute shaders"
        assert line.startswith(f"ocean: {name} (") and f"compute {gpu_ms:.1f} ms" in line
        assert line in caplog.text
        stats = Stats(size=(1280, 720), ocean_backend=line)
        shown = summary_lines(stats)  # the panel's stats block shows it, in two lines
        assert shown[-2] == f"ocean: {name}" and f"compute {gpu_ms:.1f} ms" in shown[-1]
        ocean.update(0.5)  # the kept backend still works after the other was released
        assert ocean.sim.time == 0.5
    finally:
        ocean.release()


def test_explicit_backend_is_not_measured(module_ctx, scene):
    def never(sim):
        raise AssertionError("measured although the backend was given")

    ocean = ocean_pass(module_ctx, scene, backend="cpu", measure=never)
    assert ocean.sim.backend == "cpu" and ocean.backend_choice.ms == {}
    ocean.release()


def test_choice_without_compute_shaders():
    assert choose_backend({"cpu": 41.0}).backend == "cpu"


def test_timer_counts_the_whole_update():
    class Slow:
        def update(self, t):
            time.sleep(0.03)

    finished = []
    ms = time_updates(Slow(), lambda: finished.append(1), trials=3)
    assert 29.0 <= ms < 200.0 and len(finished) == 4  # warm-up + 3, each finished
