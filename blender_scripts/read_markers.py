"""Child job: check the .blend against the contract, then return its markers (sun, mirrors,
sea, boxes, probes, cameras). Every broken rule is reported at once, one line each."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from contract import use_render_levels, violations  # noqa: E402
from job import ContractError, main, open_blend  # noqa: E402
from markers import read_markers  # noqa: E402


def run(job: dict) -> dict:
    scene = open_blend(job["blend"])
    use_render_levels(scene)
    problems = violations(scene, job["blend"])
    if problems:
        raise ContractError(problems)
    return read_markers(scene, job["blend"])


if __name__ == "__main__":
    main(run)
