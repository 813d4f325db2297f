"""Step `markers`: check the .blend against the contract, then read the scene markers (sun,
mirrors, sea, camera box, probes, camera presets).

The check (blender_scripts/contract.py) lists every broken rule of assets_src/README.md at
once, one line each, and fails the bake before any step that starts Cycles: all of them depend
on this one.

Reads only the .blend; cheap. Steps that need only markers (ocean, sky) depend on this step,
so editing a material reruns this one but, its output unchanged, not them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from seacabin.runtime.contract import MarkersData

from ..blender import run_blender_script
from ..ibl.cubemap import read_panorama
from ..pipeline import StepContext, as_record

NAME = "markers"
DEPENDS: tuple[str, ...] = ()
READS_BLEND = True


@dataclass(frozen=True)
class Options:
    pass


PROFILES = {"preview": Options(), "final": Options()}


def run(ctx: StepContext, options: Options) -> MarkersData:
    markers = run_blender_script("read_markers", {"blend": str(ctx.blend)}, Path(ctx.blend))
    record = as_record(MarkersData, markers, ctx.blend, "markers")
    if record.world_hdri is not None:  # a bad world HDRI stops the bake before any Cycles work
        read_panorama(record.world_hdri.file)  # missing, not 2:1, NaN: one line naming it
    return record
