"""The real CLI (bake/cli.py) on the steps markers, sky and probes with small renders, for the
cluster tests that read what a bake writes to its log (a child process, stderr a pipe):
    python -m tests.bake.dask_cli_bake BLEND ROOT [seacabin-bake flags]
"""

from __future__ import annotations

import sys
from dataclasses import replace

import pytest

from seacabin.bake import cli, pipeline
from seacabin.bake.steps import probes as probes_step
from seacabin.bake.steps import sky as sky_step

STEPS = ("markers", "sky", "probes")


def small_renders(mp: pytest.MonkeyPatch) -> None:
    """64 px, 8 samples: seconds of Cycles. The options travel from the client to the workers
    with each task, so patching the profiles in the client reaches the cluster too."""
    for step in (sky_step, probes_step):
        mp.setitem(step.PROFILES, "preview", replace(step.PROFILES["preview"], width=64, samples=8))


def main(argv: list[str]) -> int:
    order = tuple(s for s in pipeline.step_names() if s in STEPS)
    with pytest.MonkeyPatch.context() as mp:
        small_renders(mp)
        mp.setattr(pipeline, "step_names", lambda: order)
        return cli.main([argv[0], "--out", argv[1], "--profile", "preview", *argv[2:]])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
