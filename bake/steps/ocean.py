"""Step `ocean`: the initial spectrum h0(k) of the FFT ocean, for a few cascades.

Reads the sea marker (MarkersData.sea); any optional field it lacks comes from Options. Writes
`ocean/h0.exr`: float32 RGBA, N wide and N * cascades high, cascade c in rows [cN, (c+1)N),
texel (column i, row j) = bin k = 2 pi (fftfreq i, fftfreq j) N / patch (x, z) holding
(Re h0(k), Im h0(k), Re h0(-k), Im h0(-k)) in metres (bake/ocean_spectrum.py). The returned data
(manifest steps.ocean.data) holds everything the runtime needs to evolve and draw the sea.
A scene without a sea marker has no sea: the step then writes no file and its data says so
({"file": null}), and the runtime draws no ocean.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from seacabin.runtime.contract import MarkersData, NoOceanData, OceanCascade, OceanData, SeaMarker

from .. import ocean_spectrum as spectrum
from ..errors import BakeError
from ..formats.exr import write_exr
from ..pipeline import StepContext

log = logging.getLogger(__name__)

NAME = "ocean"
DEPENDS: tuple[str, ...] = ("markers",)
READS_BLEND = False
H0_FILE = OceanData.H0
_SEA = spectrum.SeaState()  # the spectrum's own defaults, not restated here


@dataclass(frozen=True)
class Options:
    n: int = 256  # FFT size per cascade (power of two)
    spectrum: str = _SEA.spectrum  # phillips | jonswap
    seed: int = 1
    suppression_length: float = _SEA.suppression_length  # m, l in exp(-k^2 l^2)
    cascades: int = 3  # FFT patches, each `cascade_ratio` the size of the one before
    cascade_ratio: float = 0.27  # patch of cascade c = patch_size * ratio^c
    upwind: float = _SEA.upwind  # energy of waves running against the wind, vs downwind
    fetch: float = _SEA.fetch  # m (JONSWAP)
    gamma: float = _SEA.gamma  # JONSWAP peak enhancement
    # Defaults for sea-marker fields the scene leaves out:
    level: float = 0.0  # world Y of the mean sea surface, m
    extent: float = 6000.0  # m, half-size of the drawn sea around the camera
    wind_speed: float = _SEA.wind_speed  # m/s
    wind_direction: tuple[float, float] = _SEA.wind_direction  # unit (x, z), where it blows to
    amplitude: float = _SEA.amplitude  # multiplier on the physical spectrum level
    choppiness: float = 1.0  # lambda of the horizontal ("choppy") displacement, >0 sharpens crests
    patch_size: float = 250.0  # m, side of the large cascade's patch


# The preview draws the final's sea (N=256): at N=64 the cabin's window and table views measured
# 0.007 and 0.006 further from Cycles (mean FLIP, bake/fidelity.py), and the step takes 0.4 s.
PROFILES = {"preview": Options(), "final": Options()}


def _sea_params(marker: SeaMarker, options: Options, where: Path) -> Options:
    """Options with the sea marker's fields; those it leaves out keep the Options' values."""
    given = {f: v for f, v in vars(marker).items() if v is not None}
    p = replace(options, **given)
    checks = {
        "extent": p.extent > 0,
        "wind_speed": p.wind_speed > 0,
        "amplitude": p.amplitude >= 0,
        "choppiness": p.choppiness >= 0,
        "patch_size": p.patch_size > 0,
        "level": math.isfinite(p.level),
    }
    for key, ok in checks.items():
        if not ok or not math.isfinite(getattr(p, key)):
            raise BakeError(where, f"sea marker field '{key}' is out of range: {getattr(p, key)}")
    norm = math.hypot(*p.wind_direction)
    if not math.isfinite(norm) or norm < 1e-6:
        raise BakeError(where, f"sea marker wind_direction {p.wind_direction} has no direction")
    return replace(p, wind_direction=(p.wind_direction[0] / norm, p.wind_direction[1] / norm))


def _write_exr(path: Path, image: np.ndarray) -> None:
    write_exr(path, image)


def run(ctx: StepContext, options: Options) -> OceanData | NoOceanData:
    marker = ctx.deps["markers"].read(MarkersData).sea
    if marker is None:
        # No sea marker, no sea: an ocean at a default level would flood whatever is there.
        log.info("ocean: the scene has no sea marker; no ocean")
        return NoOceanData(file=None, reason="no sea marker")
    p = _sea_params(marker, options, ctx.blend)
    if p.spectrum not in spectrum.SPECTRA:
        raise BakeError(f"bake/steps/{NAME}.py", f"unknown spectrum '{p.spectrum}'")
    sea = spectrum.SeaState(
        wind_speed=p.wind_speed,
        wind_direction=p.wind_direction,
        amplitude=p.amplitude,
        spectrum=p.spectrum,
        suppression_length=p.suppression_length,
        upwind=p.upwind,
        fetch=p.fetch,
        gamma=p.gamma,
    )
    try:
        h0, cascades = spectrum.bake_h0(p.n, p.patch_size, p.cascade_ratio, sea, p.seed, p.cascades)
    except ValueError as exc:
        raise BakeError(f"bake/steps/{NAME}.py", str(exc)) from None
    ctx.progress(0.8)
    _write_exr(ctx.out_dir / H0_FILE, h0.reshape(-1, p.n, 4))
    cascade_data = []
    for cascade in cascades:
        weights = spectrum.variance_weights(p.n, cascade, sea)
        cascade_data.append(
            OceanCascade(
                patch_size=cascade.patch_size,
                k_min=cascade.k_min,
                k_max=cascade.k_max if math.isfinite(cascade.k_max) else None,
                rms_height=float(np.sqrt(weights.sum())),  # expected, from the spectrum
            )
        )
    variance = sum(c.rms_height**2 for c in cascade_data)
    k_nyquist = math.pi * p.n / cascades[-1].patch_size  # finest grid's limit
    unresolved = spectrum.slope_variance_above(k_nyquist, sea)
    log.info(
        "ocean: N=%d, %s, wind %.1f m/s, Hs = %.2f m",
        p.n,
        p.spectrum,
        p.wind_speed,
        4 * variance**0.5,
    )
    ctx.progress(1.0)
    return OceanData(
        file=H0_FILE,
        layout="rgba32f (Re h0(k), Im h0(k), Re h0(-k), Im h0(-k)); cascades stacked in rows",
        n=p.n,
        cascades=tuple(cascade_data),
        spectrum=p.spectrum,
        seed=p.seed,
        gravity=spectrum.GRAVITY,
        level=p.level,
        extent=p.extent,
        wind_speed=p.wind_speed,
        wind_direction=p.wind_direction,
        amplitude=p.amplitude,
        choppiness=p.choppiness,
        patch_size=p.patch_size,
        suppression_length=p.suppression_length,
        upwind=p.upwind,
        significant_wave_height=4.0 * variance**0.5,
        unresolved_slope_variance=unresolved,
    )
