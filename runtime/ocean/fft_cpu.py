"""The ocean's fields with a CPU FFT (scipy.fft's pocketfft): the fallback where compute shaders
are missing or slower (a software rasterizer), the reference the GPU path is tested against,
and the CPU baseline of the bench.

Fields (Tessendorf 2001): h(k,t) = h0(k) e^{i w t} + conj(h0(-k)) e^{-i w t} with deep-water
dispersion w = sqrt(g |k|) (the spectrum section, eqs. 40-44); slopes i k h (the slope/normal
section); the choppy horizontal displacement and its derivatives ("Choppy waves" section).
Sign: we displace by D = +i lambda k/|k| h, i.e. Tessendorf's x + lambda D with his D negated,
so that lambda > 0 pulls points toward the crests as a Gerstner wave does (x0 - k^ A sin theta
for eta = A cos theta): sharp crests, round troughs. Then d(Dx)/dx = -lambda kx^2/|k| h,
d(Dz)/dz = -lambda kz^2/|k| h, d(Dx)/dz = -lambda kx kz/|k| h, and the Jacobian
J = (1 + Dxx)(1 + Dzz) - Dxz^2 drops below zero where the surface folds over a crest.

Two real fields share one complex inverse FFT (a + i b, both Hermitian), so the eight fields take
four transforms per cascade, the same packing as the GPU path (runtime/ocean/fft_gpu.py).
Outputs per cascade: displacement (lambda Dx, h, lambda Dz, J) and slope (dh/dx, dh/dz, Dxx, Dzz).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.fft

from . import OceanSpectrum, field_texture

FIELDS = ("h", "dx", "dz", "hx", "hz", "dxx", "dzz", "dxz")


class Fields(NamedTuple):
    displacement: np.ndarray  # (C, N, N, 4) float32: lambda Dx, h, lambda Dz, J
    slope: np.ndarray  # (C, N, N, 4) float32: dh/dx, dh/dz, Dxx, Dzz


def spectra_at(spectrum: OceanSpectrum, cascade: int, t: float) -> dict[str, np.ndarray]:
    """The eight complex spectra of one cascade at time t (complex128, (N, N) each): the
    fields' definitions in double precision, which _cascades folds into four multipliers and
    the tests check the fields against."""
    h0 = spectrum.h0[cascade].astype(np.float64)
    kx, kz = spectrum.wavevectors(cascade)
    k = np.hypot(kx, kz)
    omega = np.sqrt(spectrum.gravity * k)
    e = np.exp(1j * omega * t)
    h = (h0[..., 0] + 1j * h0[..., 1]) * e + (h0[..., 2] - 1j * h0[..., 3]) * np.conj(e)
    inv_k = np.divide(1.0, k, out=np.zeros_like(k), where=k > 0.0)
    lam = spectrum.choppiness
    return {
        "h": h,
        "dx": 1j * kx * inv_k * h * lam,
        "dz": 1j * kz * inv_k * h * lam,
        "hx": 1j * kx * h,
        "hz": 1j * kz * h,
        "dxx": -kx * kx * inv_k * h * lam,
        "dzz": -kz * kz * inv_k * h * lam,
        "dxz": -kx * kz * inv_k * h * lam,
    }


class _Cascade(NamedTuple):
    """What of one cascade's spectra does not change with time."""

    omega: np.ndarray  # (N, N) float64 rad/s: the phase w t stays in double precision
    h0: np.ndarray  # (N, N) complex64 h0(k)
    h0_minus: np.ndarray  # (N, N) complex64 conj(h0(-k))
    packing: np.ndarray  # (4, N, N) complex64: each packed transform's input over h(k, t)


def _cascades(spectrum: OceanSpectrum) -> list[_Cascade]:
    """Per cascade, the factors that turn h(k, t) into the four packed inputs of fields_at:
    with the field multipliers of spectra_at, h + i dx = h (1 - lam kx/k), dz + i hx =
    h (i lam kz/k - kx), hz + i dxx = h i (kz - lam kx^2/k), dzz + i dxz = -h lam kz (kz + i kx)/k.
    """
    out = []
    for i in range(spectrum.cascades):
        h0 = spectrum.h0[i].astype(np.float64)
        kx, kz = spectrum.wavevectors(i)
        k = np.hypot(kx, kz)
        inv_k = np.divide(1.0, k, out=np.zeros_like(k), where=k > 0.0)
        lam = spectrum.choppiness
        packing = np.stack(
            [
                1.0 - lam * kx * inv_k,
                1j * lam * kz * inv_k - kx,
                1j * (kz - lam * kx * kx * inv_k),
                -lam * kz * inv_k * (kz + 1j * kx),
            ]
        )
        out.append(
            _Cascade(
                np.sqrt(spectrum.gravity * k),
                (h0[..., 0] + 1j * h0[..., 1]).astype(np.complex64),
                (h0[..., 2] - 1j * h0[..., 3]).astype(np.complex64),
                packing.astype(np.complex64),
            )
        )
    return out


def _fields(cascades: list[_Cascade], t: float) -> Fields:
    c, n = len(cascades), cascades[0].h0.shape[0]
    disp = np.empty((c, n, n, 4), np.float32)
    slope = np.empty((c, n, n, 4), np.float32)
    for i, cascade in enumerate(cascades):
        e = np.exp(1j * cascade.omega * t).astype(np.complex64)
        h = cascade.h0 * e + cascade.h0_minus * np.conj(e)
        # norm="forward": the inverse transform unscaled, the ocean's plain sum over k.
        f = scipy.fft.ifft2(cascade.packing * h, axes=(-2, -1), norm="forward", workers=-1)
        h, dx, dz, hx = f[0].real, f[0].imag, f[1].real, f[1].imag
        hz, dxx, dzz, dxz = f[2].real, f[2].imag, f[3].real, f[3].imag
        jac = (1.0 + dxx) * (1.0 + dzz) - dxz * dxz
        disp[i] = np.stack([dx, h, dz, jac], axis=-1)
        slope[i] = np.stack([hx, hz, dxx, dzz], axis=-1)
    return Fields(disp, slope)


def fields_at(spectrum: OceanSpectrum, t: float) -> Fields:
    """The fields of every cascade at time t; row = z, column = x. Single precision (pocketfft
    through scipy.fft, on every core) but for the phase w t."""
    return _fields(_cascades(spectrum), t)


class CpuOceanFFT:
    """Fields computed on the CPU (_fields) and uploaded to the same textures the GPU path
    fills."""

    backend = "cpu"

    def __init__(self, ctx, spectrum: OceanSpectrum) -> None:
        self.ctx, self.spectrum = ctx, spectrum
        self._cascades = _cascades(spectrum)
        self.displacement = field_texture(ctx, spectrum.n, spectrum.cascades)
        self.slope = field_texture(ctx, spectrum.n, spectrum.cascades)
        self.time: float | None = None

    def set_spectrum(self, spectrum: OceanSpectrum) -> None:
        """Use another h0 / lambda (the runtime amplitude/choppiness controls); same grid only."""
        check_same_grid(self.spectrum, spectrum)
        self.spectrum, self.time = spectrum, None  # the fields are stale until update()
        self._cascades = _cascades(spectrum)

    def update(self, t: float) -> None:
        fields = _fields(self._cascades, t)
        for tex, data in zip(self.textures, fields, strict=True):
            tex.write(data.tobytes())
            tex.build_mipmaps()
        self.time = t

    @property
    def textures(self) -> tuple:
        return self.displacement, self.slope

    def read_fields(self) -> Fields:
        return read_fields(self.textures, self.spectrum)

    def release(self) -> None:
        for tex in self.textures:
            tex.release()


def check_same_grid(old: OceanSpectrum, new: OceanSpectrum) -> None:
    """The textures were sized for `old`: a new spectrum must keep N, cascades and patches."""
    if new.h0.shape != old.h0.shape or new.patch_sizes != old.patch_sizes:
        raise ValueError(
            f"spectrum {new.h0.shape} {new.patch_sizes} does not fit the textures made for "
            f"{old.h0.shape} {old.patch_sizes}"
        )


def read_fields(textures, spectrum: OceanSpectrum) -> Fields:
    """Fields back from the (displacement, slope) texture arrays, for tests and the bench."""
    n, c = spectrum.n, spectrum.cascades
    disp, slope = (np.frombuffer(t.read(), np.float32) for t in textures)
    return Fields(disp.reshape(c, n, n, 4), slope.reshape(c, n, n, 4))
