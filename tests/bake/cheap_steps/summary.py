"""Cheap step: a text file derived from the copy_blend step's output."""

from __future__ import annotations

import time
from dataclasses import dataclass

NAME = "summary"
DEPENDS: tuple[str, ...] = ("copy_blend",)
READS_BLEND = False


@dataclass(frozen=True)
class Options:
    delay: float = 0.02


PROFILES = {"preview": Options(), "final": Options()}


@dataclass(frozen=True)
class SummaryData:
    STEP = "summary"
    blend_sha256: str


def run(ctx, options: Options) -> SummaryData:
    copy = ctx.deps["copy_blend"]
    data = copy.path("blend/copy.bin").read_bytes()
    time.sleep(options.delay)
    (ctx.out_dir / "summary.txt").write_text(f"{len(data)} bytes, first {data[:8].hex()}\n")
    return SummaryData(copy.data["sha256"])
