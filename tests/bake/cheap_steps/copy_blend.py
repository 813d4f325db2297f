"""Cheap step: copies the .blend it was given (the bytes a Blender child would open)."""

from __future__ import annotations

import hashlib
import logging
import os
import time
from dataclasses import dataclass

log = logging.getLogger(__name__)

NAME = "copy_blend"
DEPENDS: tuple[str, ...] = ()
READS_BLEND = True


@dataclass(frozen=True)
class Options:
    delay: float = 0.02  # seconds the step takes, so concurrent bakes overlap


PROFILES = {"preview": Options(), "final": Options()}


@dataclass(frozen=True)
class CopyBlendData:
    STEP = "copy_blend"
    sha256: str
    bytes: int


def run(ctx, options: Options) -> CopyBlendData:
    data = ctx.blend.read_bytes()
    # The interrupt test makes the step long enough to be interrupted inside it.
    time.sleep(float(os.environ.get("CHEAP_STEP_SECONDS", options.delay)))
    (ctx.out_dir / "blend").mkdir()
    (ctx.out_dir / "blend" / "copy.bin").write_bytes(data)
    # Names its work folder and the snapshot it read, as a real step's log lines do.
    log.info("%s: %d bytes from %s", ctx.out_dir / "blend" / "copy.bin", len(data), ctx.blend)
    return CopyBlendData(hashlib.sha256(data).hexdigest(), len(data))
