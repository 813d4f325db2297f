"""Per-pass GPU timings: GL_TIME_ELAPSED queries (moderngl `ctx.query(time=True)`) on a GPU,
glFinish-to-glFinish wall time on a software rasterizer.

Usage: `timers.instrument(renderer.passes)` wraps each pass's draw in `with timers.scope(name):` (or
code calls `scope` itself); the owner of the frame loop calls `timers.end_frame()` once per
frame and reads `timers.results()` (ms, averaged over the last `history` frames).

Two GL rules shape the query clock:
- TIME_ELAPSED queries cannot nest (one active per target). A scope opened inside another
  (the mirror pass draws the PBR pass again) closes the outer query and opens its own; the
  outer resumes in a new query when the inner one ends. So every time is *exclusive*, and a
  nested scope is reported under its path ("mirror/pbr"), separate from the main "pbr".
- Reading a result right away stalls the CPU until the GPU has finished the frame. Results are
  read only `lag` frames later, when the GPU is done with them, from a pool of reused queries.

Mesa's llvmpipe bins draws and rasterizes them later, on its own threads, and its queries do
not see most of that work: measured on the test scene at 1280x720, the PBR pass's query read
45 ms where glFinish before and after it was 955 ms apart. There the "GPU" is this machine's
CPU, so the `finish` clock (the default on software rasterizers) waits for it at every scope
boundary and reads the wall clock: exact per-pass times, at the cost of the overlap that a
software rasterizer barely has anyway. Real GPUs use the queries and never stall.
"""

from __future__ import annotations

import logging
import time
from collections import defaultdict, deque
from collections.abc import Iterable, Iterator
from contextlib import contextmanager

import moderngl

from .gl import is_software_rasterizer
from .passes import RenderPass

log = logging.getLogger(__name__)

# moderngl reads GL_QUERY_RESULT as a 32-bit uint: a saturated value (llvmpipe reports it for
# a query whose start time it never saw) is not a measurement.
_INVALID_NS = 0xFFFFFFFF


def default_clock(ctx: moderngl.Context) -> str:
    """'finish' on a software rasterizer, 'query' on a GPU."""
    return "finish" if is_software_rasterizer(ctx) else "query"


class NullTimers:
    """Stands in when nobody measures: scopes cost nothing."""

    @contextmanager
    def scope(self, name: str) -> Iterator[None]:
        yield

    def end_frame(self) -> None:
        pass

    def results(self) -> dict[str, float]:
        return {}


NULL_TIMERS = NullTimers()


class PassTimers:
    def __init__(
        self, ctx: moderngl.Context, history: int = 30, lag: int = 2, clock: str | None = None
    ) -> None:
        self.ctx = ctx
        self.clock = clock or default_clock(ctx)
        if self.clock not in ("query", "finish"):
            raise ValueError(f"clock must be 'query' or 'finish', not {self.clock!r}")
        self.history = history
        self.lag = lag
        self._pool: list[moderngl.Query] = []
        self._stack: list[str] = []  # open scope paths, innermost last
        self._active: moderngl.Query | float | None = None  # a query, or a start time
        # This frame's finished segments: (path, query) or (path, milliseconds).
        self._segments: list[tuple[str, moderngl.Query | float]] = []
        self._pending: deque[list[tuple[str, moderngl.Query | float]]] = deque()
        self._times: dict[str, deque[float]] = defaultdict(lambda: deque(maxlen=self.history))
        self.frames = 0  # frames whose results have been read back
        self.dropped = 0  # of those, frames with a saturated query (not measurements)

    def _start(self, path: str) -> None:
        if self.clock == "finish":
            self.ctx.finish()  # what came before is not ours
            self._active = time.perf_counter()
            self._path = path
            return
        query = self._pool.pop() if self._pool else self.ctx.query(time=True)
        query.__enter__()  # glBeginQuery(GL_TIME_ELAPSED)
        self._active = query
        self._segments.append((path, query))

    def _stop(self) -> None:
        if self._active is None:
            return
        if self.clock == "finish":
            self.ctx.finish()
            ms = (time.perf_counter() - self._active) * 1000.0
            self._segments.append((self._path, ms))
        else:
            self._active.__exit__(None, None, None)  # glEndQuery
        self._active = None

    @contextmanager
    def scope(self, name: str) -> Iterator[None]:
        path = f"{self._stack[-1]}/{name}" if self._stack else name
        self._stop()  # pause the enclosing scope: its time stays exclusive of ours
        self._stack.append(path)
        self._start(path)
        try:
            yield
        finally:
            self._stop()
            self._stack.pop()
            if self._stack:
                self._start(self._stack[-1])

    def instrument(self, passes: Iterable[RenderPass]) -> list[str]:
        """Time every pass in `passes` (a runtime.renderer.Renderer's `passes` list): each
        gets a timed `draw` on the instance, scoped by the pass's name ("pbr", "mirror", ...).

        This keeps renderer.py free of timing code and picks up passes added to its list.
        Returns the names of the passes it wrapped (a pass already wrapped is left as it is).
        """
        names = []
        for render_pass in passes:
            draw = render_pass.draw
            if getattr(draw, "timed", False):
                continue
            render_pass.draw = self._timed(render_pass.name, draw)
            names.append(render_pass.name)
        return names

    def _timed(self, name: str, draw):
        def timed_draw(*args, **kwargs):
            with self.scope(name):
                return draw(*args, **kwargs)

        timed_draw.timed = True
        return timed_draw

    def end_frame(self) -> None:
        """Close this frame's record; read back the frames at least `lag` frames old."""
        if self._stack:
            raise RuntimeError(f"end_frame() inside the open scope {self._stack[-1]!r}")
        self._pending.append(self._segments)
        self._segments = []
        while len(self._pending) > self.lag:
            self._resolve(self._pending.popleft())

    def flush(self) -> None:
        """Read back every finished frame now (waits for the GPU; for benchmarks and tests)."""
        if self._segments:
            self.end_frame()
        while self._pending:
            self._resolve(self._pending.popleft())

    def _resolve(self, segments: list[tuple[str, moderngl.Query | float]]) -> None:
        self.frames += 1
        totals: dict[str, float] = {}
        valid = True
        for path, segment in segments:
            if isinstance(segment, float):
                ms = segment
            else:
                ns = segment.elapsed
                valid &= ns != _INVALID_NS
                ms = ns * 1e-6
                self._pool.append(segment)
            totals[path] = totals.get(path, 0.0) + ms
        if not valid:
            self.dropped += 1  # a saturated query spoils the frame's sums; drop the frame
            return
        for path, ms in totals.items():
            self._times[path].append(ms)

    def results(self) -> dict[str, float]:
        """Mean milliseconds per scope path over the recent frames, in first-seen order."""
        return {path: sum(v) / len(v) for path, v in self._times.items() if v}

    def reset(self) -> None:
        """Forget the history (e.g. after the view or the settings changed)."""
        self.flush()
        self._times.clear()
        self.frames = self.dropped = 0
