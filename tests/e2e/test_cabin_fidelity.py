"""The cabin's camera presets against Cycles, held to the fidelity goal of the README.

The preview bake of assets_src/cabin.blend (the shared `baked_cabin` fixture) against Cycles
rendering the .blend at 480x270, 64 samples (bake/fidelity.py, what `make fidelity` runs), per
preset: mean FLIP at most 0.15 (LDR), and the luminance bias over the sun-shadowed pixels within
+-0.25 EV. The per-preset numbers measured on the README's machine are in its fidelity table.

The four Cycles references cost about 10 CPU-minutes on top of the suite, over its budget on 2
cores, so the test runs only when asked: SEACABIN_TEST_FIDELITY=1 (with SEACABIN_TEST_CABIN a
baked set of your own, and SEACABIN_FIDELITY_OUT a folder to keep the cached references in
between runs; by default a temporary one).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from seacabin.bake.fidelity import Options, run_fidelity

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not os.environ.get("SEACABIN_TEST_FIDELITY"),
        reason="the cabin's Cycles references take minutes: SEACABIN_TEST_FIDELITY=1",
    ),
]
ROOT = Path(__file__).resolve().parents[2]
FLIP_LIMIT = 0.15
SHADOW_BIAS_LIMIT_EV = 0.25


@pytest.fixture(scope="module")
def results(baked_cabin, tmp_path_factory):
    out = os.environ.get("SEACABIN_FIDELITY_OUT")
    out = Path(out) if out else tmp_path_factory.mktemp("cabin_fidelity")
    found = run_fidelity(baked_cabin, ROOT / "assets_src" / "cabin.blend", out, Options())
    return {r.name: r for r in found}


@pytest.mark.parametrize("preset", ["interior", "window", "mirror", "table"])
def test_preset_meets_the_goal(results, preset):
    r = results[preset]
    assert r.flip <= FLIP_LIMIT, f"{preset}: mean FLIP {r.flip:.3f} > {FLIP_LIMIT}"
    assert r.shadow_pixels > 0 and r.bias_shadow_ev is not None
    assert abs(r.bias_shadow_ev) <= SHADOW_BIAS_LIMIT_EV, (
        f"{preset}: sun-shadowed bias {r.bias_shadow_ev:+.2f} EV"
    )
