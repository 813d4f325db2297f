"""Ocean benchmarks: the per-frame field update (GPU compute vs the CPU path that computes the
same fields, runtime/ocean/fft_cpu.py, each as the runtime runs it: fields, upload, mipmaps) at
N = 256 and 512, and the time to draw the ocean at 1280x720 headless.

`run()` returns entries {name, value, unit, baseline, ratio}; ratio = baseline / value (> 1:
the GPU path is faster). On Mesa llvmpipe the "GPU" is the CPU too, so expect ratios near 1
there; on a real GPU the update is a fraction of a millisecond.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from seacabin.bake import ocean_spectrum as osp
from seacabin.runtime.frame import Frame, Settings
from seacabin.runtime.gl import check_gl_error, create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.ocean import OceanSpectrum
from seacabin.runtime.ocean.fft_cpu import CpuOceanFFT
from seacabin.runtime.ocean.fft_gpu import GpuOceanFFT
from tests.runtime.test_ocean_pass import horizon_camera, ocean_pass, synthetic_scene, target

REPEATS = 3


def _best_of(fn, repeats: int = REPEATS) -> float:
    fn()  # warm-up: shader compilation, first allocation
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _entry(name: str, value: float, unit: str, baseline: float | None) -> dict:
    ratio = baseline / value if baseline is not None and value > 0 else None
    return {"name": name, "value": value, "unit": unit, "baseline": baseline, "ratio": ratio}


def bench_update(ctx, programs: ProgramCache, n: int) -> dict:
    h0, cascades = osp.bake_h0(n, 250.0, 0.27, osp.SeaState(), seed=1)
    spectrum = OceanSpectrum(h0, tuple(c.patch_size for c in cascades), 1.0)
    sim, cpu_sim = GpuOceanFFT(ctx, programs, spectrum), CpuOceanFFT(ctx, spectrum)
    clock = iter(np.arange(0.0, 100.0, 1.0 / 60.0))

    def update(backend) -> None:
        backend.update(next(clock))
        ctx.finish()  # the work, not just its submission

    gpu_s = _best_of(lambda: update(sim))
    cpu_s = _best_of(lambda: update(cpu_sim))
    sim.release()
    cpu_sim.release()
    check_gl_error(ctx, "bench update")
    return _entry(f"ocean update N={n} x{len(cascades)} cascades", gpu_s * 1e3, "ms", cpu_s * 1e3)


def bench_draw(ctx, programs: ProgramCache, size=(1280, 720), n: int = 256) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        scene = synthetic_scene(ctx, Path(tmp), n=n)
        ocean = ocean_pass(ctx, scene, programs)
        camera = horizon_camera(size)
        fbo = target(ctx, size)
        fbo.use()
        ocean.update(0.0)
        frame = Frame(camera, 0.0, Settings(), size[0], size[1])

        def draw() -> None:
            ctx.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ocean.draw(frame)
            ctx.finish()

        seconds = _best_of(draw)
        check_gl_error(ctx, "bench draw")
        tiles = len(ocean.tiles.tiles)
        ocean.release()
    return _entry(
        f"ocean draw {size[0]}x{size[1]} N={n} ({tiles} tiles)", seconds * 1e3, "ms", None
    )


def run() -> list[dict]:
    ctx = create_headless_context()
    programs = ProgramCache(ctx)
    try:
        results = [bench_update(ctx, programs, n) for n in (256, 512)]
        results.append(bench_draw(ctx, programs))
    finally:
        ctx.release()
    return results


if __name__ == "__main__":
    for r in run():
        ratio = f"{r['ratio']:.2f}x" if r["ratio"] is not None else "-"
        base = f"{r['baseline']:.1f}" if r["baseline"] is not None else "-"
        print(f"{r['name']:<48} {r['value']:9.1f} {r['unit']}  baseline {base:>8}  ratio {ratio}")
