"""Bake with the cheap steps (tests/bake/cheap_steps/) in place of the real ones.

In-process: `cheap_bake(blend, root)`. As a child process, for the race tests, the real CLI
(bake/cli.py) running the cheap steps:
    python -m tests.bake.cheap_bake BLEND ROOT [seacabin-bake options]
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

from seacabin.bake import pipeline

CHEAP_STEPS = ("copy_blend", "summary")


def _load_cheap(name: str):
    return importlib.import_module(f"tests.bake.cheap_steps.{name}")


def cheap_bake(blend: Path, root: Path, **kw) -> pipeline.BakeReport:
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "step_names", lambda: CHEAP_STEPS)
        mp.setattr(pipeline, "load_step", _load_cheap)
        return pipeline.bake(blend, root, profile="preview", **kw)


def main(argv: list[str]) -> int:
    from seacabin.bake import cli

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "step_names", lambda: CHEAP_STEPS)
        mp.setattr(pipeline, "load_step", _load_cheap)
        return cli.main([argv[0], "--out", argv[1], "--profile", "preview", *argv[2:]])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
