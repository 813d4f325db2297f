"""Wind-wave spectra and the initial Fourier amplitudes h0(k) of the FFT ocean (numpy).

Tessendorf 2001, "Simulating Ocean Water", eqs. 40-44: the Phillips spectrum, the small-wave
suppression factor exp(-k^2 l^2), the Gaussian amplitudes h0(k) = (xi_r + i xi_i)/sqrt(2) *
sqrt(Ph(k)) and their evolution h(k,t) = h0(k) e^{i w t} + conj(h0(-k)) e^{-i w t} with the
deep-water dispersion w^2 = g |k| (the evolution itself runs in the runtime, runtime/ocean/).

Units and normalisation (so that the heights are metres, not "a numeric constant A"):
`directional_spectrum` returns the variance density S(k) in m^2 per (rad/m)^2 = m^4 over the
whole 2-D wavenumber plane, for waves *travelling along* k, with var(eta) = integral S d^2k.
The Phillips constant is tied to Phillips' saturation range F(k) = (alpha/2) k^-3 with
alpha = 0.0081 (the k-form of S(w) = alpha g^2 w^-5 through w^2 = g k), so Tessendorf's A is
amplitude * alpha / (2 pi) for his |k.w|^2 spread (which integrates to pi over the circle).

Grid: a patch of side P sampled N x N; bin (row j, column i) holds k = 2 pi (fftfreq(N)[i],
fftfreq(N)[j]) * N / P, so column = x and row = z in the glTF XZ plane, in numpy's FFT order,
and the height is the plain sum h(x) = sum_k h(k) e^{i k.x} (no 1/N^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seacabin.runtime.contract import DEFAULT_WIND_SPEED

GRAVITY = 9.81  # m/s^2
PHILLIPS_ALPHA = 0.0081  # Phillips' equilibrium-range constant (Phillips 1958)


SPECTRA = ("phillips", "jonswap")


@dataclass(frozen=True)
class SeaState:
    """What the spectrum needs; every field has the meaning given in the module docstring."""

    wind_speed: float = DEFAULT_WIND_SPEED  # m/s, U10
    wind_direction: tuple[float, float] = (1.0, 0.0)  # unit (x, z): where the wind blows to
    amplitude: float = 1.0  # multiplier on the physical spectrum level (1 = Phillips' alpha)
    spectrum: str = "phillips"  # one of SPECTRA
    suppression_length: float = 0.05  # l of exp(-k^2 l^2), metres (Tessendorf eq. 41)
    upwind: float = 0.25  # energy of waves running against the wind, relative to downwind
    fetch: float = 100_000.0  # m, JONSWAP only
    gamma: float = 3.3  # JONSWAP peak enhancement (Hasselmann et al. 1973)


def wavevectors(n: int, patch: float) -> tuple[np.ndarray, np.ndarray]:
    """(kx, kz), each (n, n) float64 in rad/m: column index -> x, row index -> z."""
    k1 = 2.0 * np.pi * np.fft.fftfreq(n, d=patch / n)
    kx, kz = np.meshgrid(k1, k1, indexing="xy")
    return kx, kz


def _wind(sea: SeaState) -> np.ndarray:
    w = np.asarray(sea.wind_direction, dtype=np.float64)
    norm = np.linalg.norm(w)
    if not np.isfinite(norm) or norm == 0.0:
        raise ValueError(f"wind_direction {sea.wind_direction!r} is not a direction")
    return w / norm


def spreading(kx: np.ndarray, kz: np.ndarray, sea: SeaState) -> np.ndarray:
    """Directional spreading D(theta) with integral over the circle = 1 (1/rad).

    Tessendorf's |k^.w^|^2 = cos^2(theta) (eq. 40), with the half travelling against the wind
    scaled by `upwind` (1 gives Tessendorf's symmetric spread; <1 makes the sea run downwind
    instead of standing). Normalised: integral of cos^2 over each half circle is pi/2.
    """
    w = _wind(sea)
    k = np.hypot(kx, kz)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.where(k > 0.0, (kx * w[0] + kz * w[1]) / k, 0.0)
    weight = np.where(cos >= 0.0, 1.0, sea.upwind)
    return weight * cos**2 * 2.0 / (np.pi * (1.0 + sea.upwind))


def phillips_omni(k: np.ndarray, sea: SeaState, gravity: float = GRAVITY) -> np.ndarray:
    """Omnidirectional Phillips F(k) = (alpha/2) k^-3 exp(-1/(kL)^2) exp(-k^2 l^2), m^3.

    Tessendorf eq. 40 (with L = V^2/g, the largest wave the wind raises) times the small-wave
    suppression of eq. 41; integral F dk = variance.
    """
    big_l = sea.wind_speed**2 / gravity
    k = np.asarray(k, dtype=np.float64)
    out = np.zeros_like(k)
    pos = k > 0.0
    kp = k[pos]
    out[pos] = (
        sea.amplitude
        * 0.5
        * PHILLIPS_ALPHA
        * kp**-3
        * np.exp(-1.0 / (kp * big_l) ** 2 - (kp * sea.suppression_length) ** 2)
    )
    return out


def jonswap_omega(omega: np.ndarray, sea: SeaState, gravity: float = GRAVITY) -> np.ndarray:
    """JONSWAP frequency spectrum S(w), m^2 s (Hasselmann et al. 1973).

    S(w) = alpha g^2 w^-5 exp(-5/4 (wp/w)^4) gamma^r, r = exp(-(w - wp)^2 / (2 s^2 wp^2)),
    s = 0.07 below the peak, 0.09 above; fetch laws alpha = 0.076 (U^2/(F g))^0.22,
    wp = 22 (g^2/(U F))^(1/3).
    """
    u, f = sea.wind_speed, sea.fetch
    alpha = 0.076 * (u * u / (f * gravity)) ** 0.22
    wp = 22.0 * (gravity * gravity / (u * f)) ** (1.0 / 3.0)
    omega = np.asarray(omega, dtype=np.float64)
    out = np.zeros_like(omega)
    pos = omega > 0.0
    w = omega[pos]
    sigma = np.where(w <= wp, 0.07, 0.09)
    r = np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    out[pos] = (
        sea.amplitude * alpha * gravity**2 * w**-5 * np.exp(-1.25 * (wp / w) ** 4) * sea.gamma**r
    )
    return out


def jonswap_omni(k: np.ndarray, sea: SeaState, gravity: float = GRAVITY) -> np.ndarray:
    """JONSWAP as F(k) = S(w(k)) dw/dk, w = sqrt(g k), dw/dk = g / (2 w); times exp(-k^2 l^2)."""
    k = np.asarray(k, dtype=np.float64)
    omega = np.sqrt(gravity * np.maximum(k, 0.0))
    out = np.zeros_like(k)
    pos = k > 0.0
    out[pos] = (
        jonswap_omega(omega[pos], sea, gravity)
        * gravity
        / (2.0 * omega[pos])
        * np.exp(-((k[pos] * sea.suppression_length) ** 2))
    )
    return out


def omni_spectrum(k: np.ndarray, sea: SeaState, gravity: float = GRAVITY) -> np.ndarray:
    """F(|k|) of the chosen spectrum, m^3: variance per rad/m, all directions together."""
    if sea.spectrum == "phillips":
        return phillips_omni(k, sea, gravity)
    if sea.spectrum == "jonswap":
        return jonswap_omni(k, sea, gravity)
    raise ValueError(f"unknown spectrum {sea.spectrum!r} (phillips | jonswap)")


def directional_spectrum(
    kx: np.ndarray, kz: np.ndarray, sea: SeaState, gravity: float = GRAVITY
) -> np.ndarray:
    """S(k) = F(|k|) / |k| * D(theta), m^4: variance density of waves travelling along k."""
    k = np.hypot(kx, kz)
    omni = omni_spectrum(k, sea, gravity)
    with np.errstate(invalid="ignore", divide="ignore"):
        polar = np.where(k > 0.0, omni / k, 0.0)  # d^2k = k dk dtheta
    return polar * spreading(kx, kz, sea)


@dataclass(frozen=True)
class Cascade:
    patch_size: float  # m
    k_min: float  # rad/m, inclusive
    k_max: float  # rad/m, exclusive (inf: up to the grid's own limit)


def cascade_bands(n: int, patch_size: float, ratio: float, count: int = 3) -> list[Cascade]:
    """`count` cascades that split the wavenumbers between them, so no wave is counted twice.

    Cascade c has patch patch_size * ratio^c (a ratio away from simple fractions, so the
    repeats do not line up) and keeps |k| from the previous cascade's cut to its own cut at half
    its Nyquist (>= 4 texels per wavelength, which its bilinear lookup renders faithfully); the
    finest keeps everything up to its grid's limit.
    """
    if not 0.0 < ratio < 1.0:
        raise ValueError(f"cascade ratio {ratio} must lie in (0, 1)")
    if count < 1:
        raise ValueError(f"{count} cascades: need at least one")
    if count > 1 and 2.0 * np.pi / (patch_size * ratio) >= 0.5 * np.pi * n / patch_size:
        raise ValueError(f"cascade ratio {ratio} leaves no room for the next patch at N={n}")
    out, k_lo = [], 0.0
    for c in range(count):
        patch = patch_size * ratio**c
        k_hi = 0.5 * np.pi * n / patch if c < count - 1 else float("inf")
        out.append(Cascade(patch, k_lo, k_hi))
        k_lo = k_hi
    return out


def mirror(a: np.ndarray) -> np.ndarray:
    """a(-k) on the FFT grid: index i -> (-i) mod N on both axes."""
    return np.roll(a[::-1, ::-1], 1, axis=(0, 1))


def variance_weights(n: int, cascade: Cascade, sea: SeaState, gravity: float = GRAVITY):
    """Per-bin variance S(k) dk^2 of the waves travelling along each bin's k, in this band."""
    kx, kz = wavevectors(n, cascade.patch_size)
    k = np.hypot(kx, kz)
    dk = 2.0 * np.pi / cascade.patch_size
    band = (k >= cascade.k_min) & (k < cascade.k_max) & (k > 0.0)
    # Nyquist row and column are their own mirror: their derivative spectra (i k h) cannot be
    # Hermitian, so they stay empty.
    nyq = np.zeros((n, n), dtype=bool)
    nyq[n // 2, :] = nyq[:, n // 2] = True
    band &= ~nyq
    return np.where(band, directional_spectrum(kx, kz, sea, gravity) * dk * dk, 0.0)


def initial_amplitudes(
    n: int, cascade: Cascade, sea: SeaState, rng: np.random.Generator, gravity: float = GRAVITY
) -> np.ndarray:
    """h0(k), (n, n) complex128 (Tessendorf eq. 42).

    Bin q carries h0(q) e^{i w t} e^{i q.x}, a wave travelling along -q; its partner
    conj(h0(-q)) e^{-i w t} travels along +q. A wave along k of variance S(k) dk^2 is the pair
    h0(-k) at bin -k and its conjugate at bin k, each of mean square S dk^2 / 2, so
    Ph(q) = S(-q) dk^2 / 2 and var(eta) = 2 sum Ph = sum S dk^2.
    """
    ph = 0.5 * mirror(variance_weights(n, cascade, sea, gravity))
    xi = rng.standard_normal((2, n, n))
    return (xi[0] + 1j * xi[1]) / np.sqrt(2.0) * np.sqrt(ph)


def bake_h0(
    n: int,
    patch_size: float,
    ratio: float,
    sea: SeaState,
    seed: int,
    count: int = 3,
    gravity: float = GRAVITY,
) -> tuple[np.ndarray, list[Cascade]]:
    """h0 for every cascade as float32 (C, n, n, 4): (Re h0(k), Im h0(k), Re h0(-k), Im h0(-k))."""
    if n < 16 or n & (n - 1):
        raise ValueError(f"N={n} must be a power of two >= 16")
    cascades = cascade_bands(n, patch_size, ratio, count)
    out = np.zeros((len(cascades), n, n, 4), dtype=np.float32)
    for c, cascade in enumerate(cascades):
        h0 = initial_amplitudes(n, cascade, sea, np.random.default_rng([seed, c]), gravity)
        hm = mirror(h0)
        out[c] = np.stack([h0.real, h0.imag, hm.real, hm.imag], axis=-1)
    return out, cascades


K_CAPILLARY = 1000.0  # rad/m (6 mm): gravity waves end here; the integral stops even if l = 0


def slope_variance_above(k_min: float, sea: SeaState, gravity: float = GRAVITY) -> float:
    """Mean-square slope E[hx^2 + hz^2] = integral k^2 F(k) dk over waves with |k| > k_min.

    The slopes of waves the FFT grid cannot hold; the runtime turns them into microfacet
    roughness (the spreading integrates to one, so only the radial integral remains).
    """
    from scipy.integrate import quad

    def integrand(k: float) -> float:
        return float(k * k * omni_spectrum(np.array([k]), sea, gravity)[0])

    if k_min >= K_CAPILLARY:
        return 0.0
    # Split at decades: the integrand spans orders of magnitude.
    edges = np.geomspace(k_min, K_CAPILLARY, 8)
    return float(
        sum(quad(integrand, a, b, limit=200)[0] for a, b in zip(edges[:-1], edges[1:], strict=True))
    )
