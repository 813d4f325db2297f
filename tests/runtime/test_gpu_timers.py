"""runtime.gpu_timers.PassTimers against the wall clock. On a GPU a GL_TIME_ELAPSED query
cannot exceed the CPU time from issuing the work to glFinish (tolerance 5% + 1 ms); on any
driver it grows with the work (32x the shader loop gives more than 3x the time: llvmpipe's
query is far from linear, 8x gave 3.0-8.6x under load). Nested scopes are reported
exclusively under their path with either clock, without nesting GL queries (a GL error); the
finish clock charges each scope with its own work, and its exclusive times add up to the
frame's wall time (within 10% + 2 ms)."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import pytest

from seacabin.runtime.gpu_timers import PassTimers, default_clock

SOURCE = (Path(__file__).parent / "busy_loop.glsl").read_text()


@pytest.fixture
def busy(gl_ctx):
    def stage(name: str) -> str:
        return f"#version 450 core\n#define {name}\n{SOURCE}"

    prog = gl_ctx.program(
        vertex_shader=stage("VERTEX_SHADER"), fragment_shader=stage("FRAGMENT_SHADER")
    )
    vao = gl_ctx.vertex_array(prog, [])
    fbo = gl_ctx.simple_framebuffer((128, 128))
    fbo.use()

    def draw(iters: int) -> None:
        prog["u_iters"] = iters
        vao.render(vertices=3)

    # Not released: moderngl re-binds the framebuffer that was bound when it creates the next
    # one, and binding a deleted name is GL_INVALID_OPERATION in the next test.
    return draw


def _measure(ctx, timers: PassTimers, draw, iters: int, frames: int = 4) -> tuple[float, float]:
    timers.reset()
    walls = []
    for _ in range(frames):
        ctx.finish()
        t0 = time.perf_counter()
        with timers.scope("work"):
            draw(iters)
        ctx.finish()
        walls.append((time.perf_counter() - t0) * 1000)
        timers.end_frame()
    timers.flush()
    return timers.results()["work"], sum(walls) / len(walls)


def test_elapsed_is_bounded_by_wall_clock_and_grows_with_work(gl_ctx, busy):
    timers = PassTimers(gl_ctx, clock="query")
    busy(10)  # compile and warm up outside the measurement
    small, small_wall = _measure(gl_ctx, timers, busy, 100)
    large, large_wall = _measure(gl_ctx, timers, busy, 3200)
    assert 0 < small and 0 < large and large > 3.0 * small, (small, large)
    if default_clock(gl_ctx) == "query":
        # A GPU's query lies inside the wall interval. llvmpipe's does not promise that: its
        # rasterizer threads keep their own clocks (measured: from 0.2x to over 1x the wall).
        assert small <= small_wall * 1.05 + 1.0 and large <= large_wall * 1.05 + 1.0


@pytest.mark.parametrize("clock", ["query", "finish"])
def test_nested_scopes_are_exclusive_paths(gl_ctx, busy, clock):
    timers = PassTimers(gl_ctx, lag=1, clock=clock)
    walls = []
    for _ in range(3):
        gl_ctx.finish()
        t0 = time.perf_counter()
        with timers.scope("outer"):
            busy(5)
            with timers.scope("inner"):
                busy(1600)
            busy(5)
        with timers.scope("inner"):  # the same name outside: a separate entry
            busy(5)
        gl_ctx.finish()
        walls.append((time.perf_counter() - t0) * 1000)
        timers.end_frame()
    timers.flush()
    r = timers.results()
    assert list(r) == ["outer", "outer/inner", "inner"]
    assert all(ms > 0 for ms in r.values())
    if clock == "finish":
        assert r["outer/inner"] > 5 * r["outer"], r  # 1600 loop iterations against 2 x 5
        wall = sum(walls) / len(walls)  # results() is a mean over the same 3 frames
        assert abs(sum(r.values()) - wall) <= 0.1 * wall + 2.0, (r, wall)


def test_results_wait_for_the_lag(gl_ctx, busy):
    timers = PassTimers(gl_ctx, lag=2, clock="query")
    for frame in range(3):
        with timers.scope("work"):
            busy(10)
        timers.end_frame()
        assert timers.frames == max(0, frame + 1 - 2)  # read back only 2 frames later
    timers.flush()
    assert timers.frames == 3 and len(timers.results()) == (timers.dropped < 3)
    with pytest.raises(RuntimeError):
        with timers.scope("open"):
            timers.end_frame()


def test_instrument_wraps_every_pass():
    class Pass:
        def __init__(self, name):
            self.name, self.calls = name, 0

        def prepare(self, frame):
            pass

        def draw(self, frame):
            self.calls += 1
            return frame

        def release(self):
            pass

    class Renderer:
        def __init__(self):
            self.pbr, self.post = Pass("pbr"), Pass("post")
            self.passes = [self.pbr, self.post]

    class Recorder(PassTimers):
        """Records the scopes instead of timing them (no GL needed)."""

        def __init__(self):
            self.seen = []

        def scope(self, name):
            self.seen.append(name)
            return contextlib.nullcontext()

    renderer, timers = Renderer(), Recorder()
    assert timers.instrument(renderer.passes) == ["pbr", "post"]
    assert timers.instrument(renderer.passes) == []  # idempotent: no double timing
    assert renderer.pbr.draw(7) == 7 and renderer.post.draw(8) == 8
    assert timers.seen == ["pbr", "post"] and renderer.pbr.calls == 1
