"""Which ocean evolution runs: the compute-shader path or the CPU FFT, picked by timing both.

A software rasterizer (Mesa llvmpipe) runs the compute shaders on the same CPU cores as the FFT
and is the slower of the two there; a real GPU is far faster. Rather than guess from the
renderer string, `choose_backend` times a few updates of each and keeps the faster; the result
(with both timings) is what the log line and the viewer's panel show.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

log = logging.getLogger(__name__)

TRIALS = 3  # timed updates per backend, after one untimed (shader compile, first upload)


@dataclass(frozen=True)
class BackendChoice:
    backend: str  # "gpu" or "cpu"
    ms: dict[str, float]  # median update time per backend measured; empty when not measured
    reason: str  # one line: why this backend

    def describe(self) -> str:
        path = "compute shaders" if self.backend == "gpu" else "CPU FFT"
        return f"ocean: {path} ({self.reason})"


def time_updates(sim, finish: Callable[[], None], trials: int = TRIALS) -> float:
    """Median milliseconds of `sim.update(t)` over `trials` calls, each finished (glFinish) so
    that the GPU's work is in the time, after one warm-up call."""
    sim.update(0.0)
    finish()
    times = []
    for i in range(trials):
        t0 = time.perf_counter()
        sim.update(0.1 * (i + 1))
        finish()
        times.append(1000.0 * (time.perf_counter() - t0))
    return sorted(times)[len(times) // 2]


def choose_backend(timings: dict[str, float]) -> BackendChoice:
    """The faster of the measured backends (ties go to the GPU, which leaves the CPU free)."""
    if "gpu" not in timings:
        return BackendChoice("cpu", dict(timings), "no compute shaders")
    if "cpu" not in timings:
        return BackendChoice("gpu", dict(timings), "CPU path not measured")
    gpu, cpu = timings["gpu"], timings["cpu"]
    backend = "gpu" if gpu <= cpu else "cpu"
    reason = f"measured: compute {gpu:.1f} ms, CPU {cpu:.1f} ms"
    return BackendChoice(backend, dict(timings), reason)
