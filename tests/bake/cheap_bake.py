"""Bake with the cheap steps (tests/bake/cheap_steps/) in place of the real ones.

In-process: `cheap_bake(blend, root)`. As a child process, for the race tests:
    python -m tests.bake.cheap_bake BLEND ROOT   (exit 0, or 2 with one line on stderr)
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

from bake import pipeline
from bake.errors import BakeError

CHEAP_STEPS = ("copy_blend", "summary")


def _load_cheap(name: str):
    return importlib.import_module(f"tests.bake.cheap_steps.{name}")


def cheap_bake(blend: Path, root: Path, **kw) -> pipeline.BakeReport:
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "STEP_NAMES", CHEAP_STEPS)
        mp.setattr(pipeline, "load_step", _load_cheap)
        return pipeline.bake(blend, root, profile="preview", **kw)


def main(argv: list[str]) -> int:
    try:
        cheap_bake(Path(argv[0]), Path(argv[1]))
    except BakeError as exc:
        print(f"cheap_bake: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
