"""What a bake shows while it runs: log lines and per-step progress.

On a terminal: rich's log lines and one progress bar per running step. Elsewhere (a pipe, a
log file, CI): plain `LEVEL message` lines, never wrapped, with a progress line per step at
most every PLAIN_PROGRESS_SECONDS, so a long Cycles step shows in a log that it advances.
Every step ends with one summary line (`step_done`). --quiet keeps warnings and errors only
(no bar, no summary); -v adds the debug lines.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable

from rich.console import Console
from rich.logging import RichHandler
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

log = logging.getLogger("seacabin-bake")

PLAIN_PROGRESS_SECONDS = 30.0  # a log file gets a step's progress this often, at most


def log_level(quiet: bool, verbose: int) -> int:
    if quiet:
        return logging.WARNING
    return logging.DEBUG if verbose else logging.INFO


def setup_logging(console: Console, level: int) -> None:
    """Rich on a terminal; elsewhere plain lines that are never wrapped, so a path or an error
    stays on one line."""
    if console.is_terminal:
        handler: logging.Handler = RichHandler(console=console, show_time=False, show_path=False)
    else:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(levelname)s %(message)s"))
    logging.basicConfig(level=level, format="%(message)s", handlers=[handler], force=True)


class StepProgress:
    """The pipeline's progress_factory and on_step callbacks, for a terminal or a log."""

    def __init__(self, console: Console, quiet: bool, clock: Callable[[], float] = time.monotonic):
        self.quiet = quiet
        self.terminal = console.is_terminal and not quiet
        self.clock = clock
        self._started: dict[str, float] = {}
        self._last_line: dict[str, float] = {}
        self.bar = Progress(
            TextColumn("{task.description:>10}"),
            BarColumn(),
            TextColumn("{task.percentage:>3.0f}%"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=console,
            transient=True,
            disable=not self.terminal,
        )
        self._tasks: dict[str, int] = {}

    def __enter__(self) -> StepProgress:
        self.bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.bar.__exit__(*exc)

    def stop(self) -> None:
        self.bar.stop()

    def factory(self, step: str) -> Callable[[float], None]:
        self._tasks[step] = self.bar.add_task(step, total=1.0)
        self._started[step] = self._last_line[step] = self.clock()

        def update(fraction: float) -> None:
            fraction = min(max(float(fraction), 0.0), 1.0)
            self.bar.update(self._tasks[step], completed=fraction)
            now = self.clock()
            if self.terminal or self.quiet or fraction >= 1.0:  # the step's summary follows
                return
            if now - self._last_line[step] < PLAIN_PROGRESS_SECONDS:
                return
            self._last_line[step] = now
            log.info("%s: %3.0f%% after %.0f s", step, 100 * fraction, now - self._started[step])

        return update

    def on_step(self, step: str, state: str) -> None:
        if state == "done" and step in self._tasks:
            self.bar.update(self._tasks[step], completed=1.0)
            self.bar.remove_task(self._tasks[step])
