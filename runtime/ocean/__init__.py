"""The FFT ocean's runtime side: the baked h0(k), its evolution (GPU or CPU) and the tile grid.

`OceanSpectrum` is what both evolution paths start from: the baked h0(k) and h0(-k) per cascade
(bake/steps/ocean.py writes them) plus the few numbers that define the waves' motion. The
grid convention is the bake's: texel (column i, row j) of cascade c holds the bin
k = 2 pi (fftfreq(N)[i], fftfreq(N)[j]) N / patch_c, column = x and row = z.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import image_files
from ..bakeset import BakedSet, BakedSetError
from ..contract import OceanData

GRAVITY = 9.81


@dataclass(frozen=True)
class OceanSpectrum:
    h0: np.ndarray  # (C, N, N, 4) float32: Re h0(k), Im h0(k), Re h0(-k), Im h0(-k); metres
    patch_sizes: tuple[float, ...]  # m, one per cascade
    choppiness: float = 1.0  # lambda (Tessendorf eq. 29)
    gravity: float = GRAVITY

    @property
    def n(self) -> int:
        return int(self.h0.shape[1])

    @property
    def cascades(self) -> int:
        return int(self.h0.shape[0])

    def displacement_bound(self) -> tuple[float, float]:
        """Metres no displaced vertex moves from its lattice point, (across, up), at any time:
        |h(k, t)| <= |h0(k)| + |h0(-k)| (Tessendorf eq. 26), the height is a sum of those
        over k and the cascades, and each horizontal component lambda times a sum of the same
        times |k_x| / |k| <= 1 (eq. 29); a mip level's average lies within them too."""
        h0 = self.h0.astype(np.float64)
        total = float((np.hypot(h0[..., 0], h0[..., 1]) + np.hypot(h0[..., 2], h0[..., 3])).sum())
        return abs(self.choppiness) * total, total

    def wavevectors(self, cascade: int) -> tuple[np.ndarray, np.ndarray]:
        """(kx, kz) in rad/m for one cascade, (N, N) float64."""
        n = self.n
        k1 = 2.0 * np.pi * np.fft.fftfreq(n, d=self.patch_sizes[cascade] / n)
        kx, kz = np.meshgrid(k1, k1, indexing="xy")
        return kx, kz


def read_exr(path: Path) -> np.ndarray:
    """(H, W, C) float32, header checked first (runtime/image_files.py); BakedSetError names it."""
    return image_files.read_exr(Path(path), "EXR")


@dataclass(frozen=True)
class BakedOcean:
    """The ocean step's record and its spectrum: what the ocean pass draws from."""

    data: OceanData
    spectrum: OceanSpectrum


def load_ocean(bakeset: BakedSet) -> BakedOcean | None:
    """The baked ocean, or None when the bake has no ocean step (a scene without a sea)."""
    if not bakeset.has_data(OceanData):
        return None
    data = bakeset.read(OceanData)
    return BakedOcean(data, load_spectrum(bakeset.path(data.file), data))


def load_spectrum(path: Path, data: OceanData) -> OceanSpectrum:
    """The baked spectrum from `ocean/h0.exr` and the ocean step's manifest data.

    Raises BakedSetError (names the file, says `make bake`) when either does not fit.
    """
    n = data.n
    patches = tuple(c.patch_size for c in data.cascades)
    if not all(p > 0 for p in patches) or not 1 <= n <= 4096:
        raise BakedSetError(path, f"the ocean step's n {n} or patch sizes {patches} are not usable")
    image = image_files.read_exr(Path(path), "h0 image", size=(n, n * len(patches)), channels=4)
    if image.shape != (n * len(patches), n, 4):
        want = f"{n * len(patches)}x{n}x4"
        raise BakedSetError(path, f"h0 image is {image.shape}, the manifest says {want}")
    return OceanSpectrum(
        h0=image.reshape(len(patches), n, n, 4),
        patch_sizes=patches,
        choppiness=data.choppiness,
        gravity=data.gravity,
    )


def field_texture(ctx, n: int, layers: int, components: int = 4):
    """A float32 texture array (one layer per cascade) that repeats and filters with mips.

    Anisotropic filtering stays off here: the surface pass turns it on for the slopes where
    the GPU is real hardware (Mesa llvmpipe's is ~1000x slower than trilinear).
    """
    import moderngl

    tex = ctx.texture_array((n, n, layers), components, dtype="f4")
    tex.repeat_x = tex.repeat_y = True
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.build_mipmaps()
    return tex
