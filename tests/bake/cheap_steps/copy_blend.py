"""Cheap step: copies the .blend it was given (the bytes a Blender child would open)."""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass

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
    return CopyBlendData(hashlib.sha256(data).hexdigest(), len(data))
