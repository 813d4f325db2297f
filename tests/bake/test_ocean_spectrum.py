"""The wind-wave spectra and h0(k) (bake/ocean_spectrum.py) and the `ocean` bake step.

Independent references:
- Phillips with small-wave suppression integrates in closed form: with u = 1/k^2,
  integral (alpha/2) k^-3 exp(-1/(kL)^2 - k^2 l^2) dk = (alpha/2) l L K1(2 l / L) (modified Bessel
  K1, scipy.special), the spreading integrating to one; the FFT grid's sum of S dk^2 must match
  within 1 %.
- JONSWAP with gamma = 1 is Pierson-Moskowitz, whose variance is alpha g^2 / (5 wp^4) exactly
  (integral of w^-5 exp(-5/4 (wp/w)^4) dw = 1/(5 wp^4)); with gamma = 3.3 the k-form must hold the
  variance of the w-form written out here from Hasselmann et al. (1973); both within 0.5 %.
- h0's mean square per bin is Ph(k) = S(-k) dk^2 / 2 (Tessendorf eq. 42 with our
  normalisation): the mean of |h0|^2 / Ph over 4096 bins is 1 within 5 % (an exponential
  variable's mean over 4096 draws has a 1.6 % standard error).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import k1

from seacabin.bake import ocean_spectrum as osp
from seacabin.bake.errors import BakeError
from seacabin.bake.pipeline import StepContext, StepResult
from seacabin.bake.steps import ocean as ocean_step
from seacabin.runtime.contract import MarkersData, SunMarker, encode
from seacabin.runtime.ocean import read_exr

G = 9.81


def test_phillips_grid_sum_matches_closed_form():
    sea = osp.SeaState(wind_speed=5.0, suppression_length=0.1, upwind=0.3)
    n, patch = 1024, 200.0  # dk L = 0.08: no energy below the grid's first bin
    kx, kz = osp.wavevectors(n, patch)
    total = osp.directional_spectrum(kx, kz, sea).sum() * (2 * np.pi / patch) ** 2
    big_l = sea.wind_speed**2 / G
    l = sea.suppression_length
    expected = 0.5 * osp.PHILLIPS_ALPHA * l * big_l * k1(2 * l / big_l)
    assert total == pytest.approx(expected, rel=0.01)


def test_spreading_integrates_to_one_with_upwind_share():
    sea = osp.SeaState(wind_direction=(0.6, -0.8), upwind=0.25)
    theta = np.linspace(-np.pi, np.pi, 20001)[:-1]
    kx, kz = np.cos(theta), np.sin(theta)
    d = osp.spreading(kx, kz, sea)
    dtheta = 2 * np.pi / len(theta)
    assert d.sum() * dtheta == pytest.approx(1.0, rel=1e-6)
    down = (kx * 0.6 - kz * 0.8) > 0
    assert d[down].sum() * dtheta == pytest.approx(1.0 / 1.25, rel=1e-4)


def _fetch_laws(u: float, fetch: float) -> tuple[float, float]:
    return 0.076 * (u * u / (fetch * G)) ** 0.22, 22.0 * (G * G / (u * fetch)) ** (1.0 / 3.0)


def test_jonswap_gamma_one_is_pierson_moskowitz():
    sea = osp.SeaState(
        spectrum="jonswap", wind_speed=10.0, fetch=50_000.0, gamma=1.0, suppression_length=0.0
    )
    alpha, wp = _fetch_laws(10.0, 50_000.0)
    expected = alpha * G * G / (5.0 * wp**4)

    def f(k):
        return osp.jonswap_omni(np.array([k]), sea)[0]

    kp = wp * wp / G
    got = sum(
        quad(f, a, b, limit=200)[0] for a, b in [(1e-4, kp), (kp, 10 * kp), (10 * kp, 2000 * kp)]
    )
    assert got == pytest.approx(expected, rel=0.005)


def test_jonswap_wavenumber_form_keeps_the_frequency_variance():
    u, fetch, gamma = 8.0, 20_000.0, 3.3
    sea = osp.SeaState(
        spectrum="jonswap", wind_speed=u, fetch=fetch, gamma=gamma, suppression_length=0.0
    )
    alpha, wp = _fetch_laws(u, fetch)

    def s_omega(w):  # Hasselmann et al. 1973, written out independently of the module
        sigma = 0.07 if w <= wp else 0.09
        r = math.exp(-((w - wp) ** 2) / (2 * sigma**2 * wp**2))
        return alpha * G * G * w**-5 * math.exp(-1.25 * (wp / w) ** 4) * gamma**r

    want = sum(
        quad(s_omega, a, b, limit=200)[0]
        for a, b in [(0.05 * wp, wp), (wp, 3 * wp), (3 * wp, 60 * wp)]
    )
    kp = wp * wp / G

    def f(k):
        return osp.jonswap_omni(np.array([k]), sea)[0]

    got = sum(
        quad(f, a, b, limit=200, points=[kp] if a < kp < b else None)[0]
        for a, b in [
            (0.0025 * kp, 0.5 * kp),
            (0.5 * kp, 2 * kp),
            (2 * kp, 9 * kp),
            (9 * kp, 3600 * kp),
        ]
    )
    assert got == pytest.approx(want, rel=0.005)


def test_h0_mean_square_follows_the_spectrum():
    sea = osp.SeaState(wind_speed=9.0)
    n = 64
    cascade = osp.cascade_bands(n, 120.0, 0.27, 2)[1]
    h0 = osp.initial_amplitudes(n, cascade, sea, np.random.default_rng(7))
    ph = 0.5 * osp.mirror(osp.variance_weights(n, cascade, sea))
    live = ph > 0
    assert live.sum() > 2000
    assert np.mean(np.abs(h0[live]) ** 2 / ph[live]) == pytest.approx(1.0, abs=0.05)
    assert np.all(h0[~live] == 0)
    # Nyquist row/column and k = 0 stay empty; the baked texels pair h0(k) with h0(-k).
    assert np.all(h0[n // 2] == 0) and np.all(h0[:, n // 2] == 0) and h0[0, 0] == 0


def test_bake_h0_layout_bands_and_seed():
    sea = osp.SeaState()
    a, cascades = osp.bake_h0(32, 250.0, 0.27, sea, seed=3)
    b, _ = osp.bake_h0(32, 250.0, 0.27, sea, seed=3)
    c, _ = osp.bake_h0(32, 250.0, 0.27, sea, seed=4)
    assert a.shape == (3, 32, 32, 4) and a.dtype == np.float32
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    h0 = a[..., 0] + 1j * a[..., 1]
    hm = a[..., 2] + 1j * a[..., 3]
    for i in range(3):
        assert np.array_equal(hm[i], osp.mirror(h0[i]))
    # Bands tile the wavenumber axis: each starts where the previous one ends.
    assert cascades[0].k_min == 0.0 and math.isinf(cascades[-1].k_max)
    for lo, hi in zip(cascades[:-1], cascades[1:], strict=True):
        assert lo.k_max == hi.k_min
        assert hi.patch_size == pytest.approx(lo.patch_size * 0.27)


def _markers(tmp_path, sea) -> StepContext:
    """The markers step's data with this sea marker (its two required fields defaulted)."""
    sun = SunMarker("Sun", (0.0, 1.0, 0.0), (1.0, 1.0, 1.0), 1.0, 0.0)
    data = encode(MarkersData(sun, (), None, None, (), ()))
    if sea is not None:
        default = {"level": 0.0, "wind_direction": list(ocean_step.Options().wind_direction)}
        data["sea"] = {**default, **sea}
    markers = StepResult("markers", "key", tmp_path, {}, data, {})
    out = tmp_path / "out"
    out.mkdir()
    return StepContext(
        blend=tmp_path / "x.blend", scene="x", out_dir=out, deps={"markers": markers}
    )


def test_step_writes_h0_and_falls_back_to_option_defaults(tmp_path):
    ctx = _markers(tmp_path, {"level": 1.5, "wind_speed": 6.0})
    options = ocean_step.PROFILES["preview"]
    data = encode(ocean_step.run(ctx, options))
    assert data["level"] == 1.5 and data["wind_speed"] == 6.0
    assert data["patch_size"] == options.patch_size and data["choppiness"] == options.choppiness
    assert data["wind_direction"] == list(options.wind_direction)
    image = read_exr(ctx.out_dir / data["file"])
    n = options.n
    assert image.shape == (n * options.cascades, n, 4)
    sea = osp.SeaState(wind_speed=6.0, wind_direction=options.wind_direction)
    expected, _ = osp.bake_h0(n, options.patch_size, options.cascade_ratio, sea, options.seed)
    assert np.array_equal(image, expected.reshape(-1, n, 4))
    # Hs = 4 sigma agrees with the closed form of the (nearly fully captured) Phillips integral.
    big_l = 36.0 / G
    l = options.suppression_length
    sigma = math.sqrt(0.5 * osp.PHILLIPS_ALPHA * l * big_l * k1(2 * l / big_l))
    assert data["significant_wave_height"] == pytest.approx(4 * sigma, rel=0.05)
    assert data["unresolved_slope_variance"] > 0


def test_step_without_sea_marker_bakes_no_ocean(tmp_path):
    ctx = _markers(tmp_path, None)
    data = ocean_step.run(ctx, ocean_step.PROFILES["preview"])
    assert data.file is None
    assert not any(ctx.out_dir.rglob("*")), "files written for a scene without sea"


def test_step_with_partial_sea_marker_uses_defaults(tmp_path):
    data = ocean_step.run(_markers(tmp_path, {"level": -1.0}), ocean_step.PROFILES["preview"])
    assert data.wind_speed == ocean_step.Options().wind_speed


@pytest.mark.parametrize(
    "sea, field",
    [
        ({"wind_speed": -3.0}, "wind_speed"),
        ({"patch_size": "big"}, "patch_size"),
        ({"wind_direction": [0.0, 0.0]}, "wind_direction"),
    ],
)
def test_step_rejects_bad_sea_marker(tmp_path, sea, field):
    with pytest.raises(BakeError, match=field):
        ocean_step.run(_markers(tmp_path, sea), ocean_step.PROFILES["preview"])
