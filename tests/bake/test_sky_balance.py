"""A .blend without a sky world gets the bake's physical sky, balanced with its SUN lamp for
the lamp's own elevation: strength = lamp irradiance / the irradiance of the sky's disc.

Independent checks of the measured disc irradiance E(elevation) at strength 1:
- at 24° it is the 143.5 W/m² (red) that Cycles measured for cabin.blend by other means
  (assets_src/README.md), within 2 %, with the disc colour (1.0, 0.80, 0.54) within 0.02;
- across elevations it follows Beer-Lambert extinction, E = E0 exp(-tau m) with the
  Kasten-Young air mass m(elevation): tau and E0 fitted at 24° and 55° predict E(10°)
  within 3 %.
A fixed factor (the old calibration) gives the same strength at every elevation and fails.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from seacabin.bake.pipeline import StepContext, StepResult
from seacabin.bake.steps import markers as markers_step
from seacabin.bake.steps import sky as sky_step
from seacabin.runtime.contract import encode
from tests.bake.scenes import build_blend

pytestmark = pytest.mark.slow
SUN = 3.0  # the fixture lamp's irradiance, W/m²


def _air_mass(elevation_deg: float) -> float:
    """Kasten and Young (1989), Applied Optics 28(22)."""
    e = elevation_deg
    return 1.0 / (math.sin(math.radians(e)) + 0.50572 * (e + 6.07995) ** -1.6364)


@pytest.fixture(scope="module")
def skies(tmp_path_factory):
    out = {}
    for elevation in (10.0, 24.0, 55.0):
        d = tmp_path_factory.mktemp(f"sky{int(elevation)}")
        blend = build_blend(
            "build_contract_scene",
            d / "room.blend",
            "--no-world",
            "--sun-elevation",
            str(elevation),
        )
        data = encode(markers_step.run(StepContext(blend, "room", d / "m", {}), None))
        deps = {"markers": StepResult("markers", "-", d / "m", {}, data, {})}
        opt = replace(sky_step.PROFILES["preview"], width=32, samples=2, display=False)
        (d / "sky").mkdir()
        out[elevation] = encode(sky_step.run(StepContext(blend, "room", d / "sky", deps), opt))
    return out


def test_fallback_sky_matches_the_independent_measurement_at_24_degrees(skies):
    sky = skies[24.0]
    assert sky["sky_source"] == "defaults"
    assert sky["sun_elevation_deg"] == pytest.approx(24.0, abs=1e-3)
    assert SUN / sky["sky_strength"] == pytest.approx(143.5, rel=0.02)
    colour = np.asarray(sky["sky_disc_irradiance"]) / sky["sky_disc_irradiance"][0]
    assert colour == pytest.approx([1.0, 0.80, 0.54], abs=0.02)


def test_fallback_sky_follows_the_sun_through_the_air(skies):
    irradiance = {e: SUN / s["sky_strength"] for e, s in skies.items()}
    m24, m55 = _air_mass(24.0), _air_mass(55.0)
    tau = math.log(irradiance[55.0] / irradiance[24.0]) / (m24 - m55)
    e0 = irradiance[24.0] * math.exp(tau * m24)
    predicted = e0 * math.exp(-tau * _air_mass(10.0))
    assert irradiance[10.0] == pytest.approx(predicted, rel=0.03)
    assert irradiance[55.0] > 1.05 * irradiance[24.0]  # a higher sun crosses less air
