"""Fidelity against Cycles (bake/fidelity.py) for every camera preset of the cabin at 480x270:
mean FLIP and the luminance bias in EV in sunlit and in sun-shadowed areas. Pictures go to
out/fidelity/. The goal (issue "baked lighting"): FLIP <= 0.15, shadowed bias within 0.25 EV.

The scene: $SEACABIN_BENCH_BAKED if set (a baked/<scene>/ folder, made from
assets_src/<scene>.blend), else assets_src/cabin.blend baked with the preview profile into a
temporary folder. Cycles references are cached in out/fidelity/cycles/."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from seacabin.bake.fidelity import run_fidelity

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "out" / "fidelity"


def _rows(baked: Path) -> list[dict]:
    blend = ROOT / "assets_src" / f"{baked.name}.blend"
    rows = []
    for r in run_fidelity(baked, blend, OUT):
        rows.append(
            {"name": f"fidelity {r.name} mean FLIP (goal <= 0.15)", "value": r.flip, "unit": "FLIP"}
        )
        for label, value in (("sunlit", r.bias_lit_ev), ("sun-shadowed", r.bias_shadow_ev)):
            if value is not None:
                rows.append(
                    {"name": f"fidelity {r.name} bias {label}", "value": value, "unit": "EV"}
                )
    return rows


def run() -> list[dict]:
    given = os.environ.get("SEACABIN_BENCH_BAKED")
    if given:
        return _rows(Path(given))
    from seacabin.bake.pipeline import bake

    with tempfile.TemporaryDirectory(prefix="seacabin-fidelity-") as tmp:
        bake(ROOT / "assets_src" / "cabin.blend", Path(tmp), profile="preview")
        return _rows(Path(tmp) / "cabin")
