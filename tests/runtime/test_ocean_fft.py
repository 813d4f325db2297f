"""The ocean's per-frame fields: GPU compute path (runtime/ocean/fft_gpu.py) and CPU path
(runtime/ocean/fft_cpu.py).

Independent references and tolerances:
- GPU FFT vs numpy.fft.ifft2 (times N^2, our unnormalised sum) of random complex data:
  max |error| / max |reference| < 1e-4 (float32 radix-2 rounding is ~1e-7 log2 N).
- Hermitian symmetry: with choppiness 0 the height's transform carries nothing in its
  imaginary slot, so that slot (the Dx output) is imag(ifft(h(k,t))) and must stay below 1e-5 of
  the height's RMS; the numpy path's imag(ifft2(h(k,t))) likewise.
- Dispersion: a one-mode spectrum's fitted phase advances at w = sqrt(g k): the crest moves
  at sqrt(g/k) within 1 %, along -k (Tessendorf's e^{i(k.x + w t)} convention).
- A baked wind sea runs downwind: the height pattern 0.25 s later correlates best shifted along
  the wind.
- RMS height of realised fields (8 seeds) vs the square root of the Phillips integral in closed
  form, (alpha/2) l L K1(2l/L): within 5 % (sampling error ~1 %).
- GPU and CPU paths give the same fields: per channel, max |GPU - CPU| < 1e-4 x max |CPU|,
  at t = 0, 3 s and 1000 s (the phase is kept in double precision).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import k1

from seacabin.bake import ocean_spectrum as osp
from seacabin.runtime.gl import check_gl_error, create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.ocean import OceanSpectrum
from seacabin.runtime.ocean.fft_cpu import fields_at, spectra_at
from seacabin.runtime.ocean.fft_gpu import GpuOceanFFT, ifft2

G = 9.81


@pytest.fixture(scope="module")
def gl():
    ctx = create_headless_context()
    programs = ProgramCache(ctx)
    yield ctx, programs
    check_gl_error(ctx, "ocean fft tests")
    ctx.release()


def baked(n=32, seed=1, choppiness=1.0, **sea) -> OceanSpectrum:
    h0, cascades = osp.bake_h0(n, 250.0, 0.27, osp.SeaState(**sea), seed)
    return OceanSpectrum(h0, tuple(c.patch_size for c in cascades), choppiness)


@pytest.mark.parametrize("n", [32, 64])
def test_gpu_fft_equals_numpy_ifft2(gl, n):
    ctx, programs = gl
    rng = np.random.default_rng(n)
    a = rng.standard_normal((3, n, n)) + 1j * rng.standard_normal((3, n, n))
    got = ifft2(ctx, programs, a.astype(np.complex64))
    ref = np.fft.ifft2(a, axes=(-2, -1)) * n * n
    assert np.abs(got - ref).max() / np.abs(ref).max() < 1e-4


def test_height_field_is_real(gl):
    ctx, programs = gl
    spec = baked(n=64, choppiness=0.0, wind_speed=9.0)
    sim = GpuOceanFFT(ctx, programs, spec)
    for t in (0.0, 2.7):
        sim.update(t)
        disp = sim.read_fields().displacement
        h, imag_slot = disp[..., 1], disp[..., 0]
        for c in range(spec.cascades):
            assert np.abs(imag_slot[c]).max() < 1e-5 * h[c].std()
        for c in range(spec.cascades):  # numpy path, full double precision
            field = np.fft.ifft2(spectra_at(spec, c, t)["h"])
            assert np.abs(field.imag).max() < 1e-5 * field.real.std()
    sim.release()


def test_single_mode_moves_at_the_deep_water_phase_speed(gl):
    ctx, programs = gl
    n, patch = 32, 40.0
    for m in ((3, 0), (2, 5)):
        h0 = np.zeros((1, n, n, 4), np.float32)
        h0[0, m[1], m[0], :2] = (0.3, 0.1)  # h0 at +k only
        h0[0, (-m[1]) % n, (-m[0]) % n, 2:] = (0.3, 0.1)  # ... so h0(-k) at the mirror bin
        spec = OceanSpectrum(h0, (patch,), 0.0)
        sim = GpuOceanFFT(ctx, programs, spec)
        kvec = 2 * np.pi * np.array(m) / patch
        k = np.linalg.norm(kvec)
        x = np.arange(n) * patch / n
        xx, zz = np.meshgrid(x, x, indexing="xy")
        dt = 0.5 / math.sqrt(G * k)  # half a radian of phase
        phases = []
        for t in (1.0, 1.0 + dt):
            sim.update(t)
            h = sim.read_fields().displacement[0, ..., 1].astype(np.float64)
            # Least-squares fit of A cos(k.x + phi): the phase of the field's k-component.
            phases.append(np.angle(np.sum(h * np.exp(-1j * (kvec[0] * xx + kvec[1] * zz)))))
        advance = np.angle(np.exp(1j * (phases[1] - phases[0])))
        speed = advance / (k * dt)  # phase k.x + w t: crest moves along -k
        assert speed == pytest.approx(math.sqrt(G / k), rel=0.01)
        sim.release()


def test_wind_sea_runs_downwind(gl):
    ctx, programs = gl
    spec = baked(n=64, seed=2, wind_speed=8.0, wind_direction=(1.0, 0.0), upwind=0.0)
    sim = GpuOceanFFT(ctx, programs, spec)
    fields = []
    for t in (5.0, 5.25):
        sim.update(t)
        fields.append(sim.read_fields().displacement[1, ..., 1].astype(np.float64))
    # Circular cross-correlation along x; a shift s > 0 means the pattern moved toward +x.
    a, b = (np.fft.fft2(f) for f in fields)
    corr = np.fft.ifft2(np.conj(a) * b).real
    row0 = corr[0]
    shifts = np.fft.fftfreq(64, 1.0 / 64)
    best = shifts[np.argmax(row0)]
    assert best > 0
    sim.release()


def test_rms_height_matches_the_integrated_spectrum(gl):
    ctx, programs = gl
    sea = dict(wind_speed=8.0)
    variances = []
    for seed in range(8):
        spec = baked(n=64, seed=seed, **sea)
        sim = GpuOceanFFT(ctx, programs, spec)
        sim.update(3.0)
        h = sim.read_fields().displacement[..., 1].astype(np.float64)
        # The cascades hold disjoint bands, so their mean squares add.
        variances.append(sum(h[c].var() for c in range(spec.cascades)))
        sim.release()
    big_l = 64.0 / G
    l = osp.SeaState().suppression_length
    integral = 0.5 * osp.PHILLIPS_ALPHA * l * big_l * k1(2 * l / big_l)
    assert math.sqrt(np.mean(variances)) == pytest.approx(math.sqrt(integral), rel=0.05)


def test_gpu_and_numpy_paths_agree(gl):
    ctx, programs = gl
    spec = baked(n=32, seed=5, choppiness=1.3, wind_speed=10.0)
    sim = GpuOceanFFT(ctx, programs, spec)
    for t in (0.0, 3.0, 1000.0):
        sim.update(t)
        gpu = [f.astype(np.float64) for f in sim.read_fields()]
        ref = [f.astype(np.float64) for f in fields_at(spec, t)]
        gpu[0][..., 3] -= 1.0  # compare J - 1, the part that carries the waves
        ref[0][..., 3] -= 1.0
        for g, r in zip(gpu, ref, strict=True):
            scale = np.abs(r).max(axis=(1, 2))
            err = np.abs(g - r).max(axis=(1, 2))
            assert np.all(err < 1e-4 * scale), (t, err / scale)
    sim.release()
