"""GGX-prefiltered specular cube map with a full mip chain, on the GPU (moderngl compute).

Split-sum approximation (Karis 2013, "Real Shading in Unreal Engine 4"): with n = v = r,

    P_r(n) = Int L(l) D_r(h) (n.l)+ dl / Int D_r(h) (n.l)+ dl,    h = normalize(n + l),

D the GGX distribution of runtime/shaders/brdf.glsl with alpha = r^2. Mip m of the result holds
perceptual roughness r = m / (levels - 1) (the project's convention); mip 0 (r = 0, a mirror)
is the source itself, copied.

Each rougher mip is computed one of two ways:
- exact: the integral summed over every texel of a box-filtered source mip, weighted by its
  exact solid angle. The mip used is the coarsest with at least `min_exact_face`^2 texels a face
  and `texels_per_lobe` texels across the lobe's half-maximum width: on the Poly Haven courtyard
  at 256^2 (bench/bench_ibl.py) that is 16^2 for mips 3-8, within 0.3-0.9% mean of the integral
  over the full source (32^2: 0.05-0.13%, four times the cost). Taken when (output texels x
  source texels) fits `exact_pairs`: the small, rough mips, where sampling would be noisiest and
  the GGX tail's far reach matters most.
- filtered importance sampling (Krivanek & Colbert 2008, GPU Gems 3 ch. 20): Hammersley samples
  of D, each read from the source's mip chain at lod = 0.5 log2(Omega_s / Omega_p) + lod_bias,
  Omega_s = 1 / (N pdf) the sample's solid angle, pdf = D / 4 (v = n), Omega_p the source
  texel's solid angle in the sample's direction. The samples are the same for every texel (v =
  n), made once per mip in numpy (`ggx_samples`). A mip gets `samples` per texel, fewer when
  texels x samples would exceed `fis_lookups` (6 x 64^2 x 512), but at least samples/4: large
  mips have many texels and narrow lobes, the cost grows with the texel count and the error does
  not. lod_bias = -0.5 (less blur than Krivanek's K = 4) gave the lowest error there (courtyard,
  256^2: mips 1-2 at 256 and 512 samples 1.5% mean each, against 5.6% and 8.5% for the Khronos
  sampler at 1024 samples).

llvmpipe notes: a shader loop ends after 65535 iterations there, so the exact sum runs one
dispatch per block of BLOCK_TEXELS texels and accumulates; uniform blocks read 2-3x faster
than storage buffers, and a constant lod (single-level bilinear) 2x faster than trilinear.

Orientation: see bake.ibl.cubemap (GL / KTX2 faces).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import moderngl
import numpy as np

from seacabin.bake.ibl import cubemap
from seacabin.runtime.gl import check_gl_error
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.ibl_textures import upload_cube_levels

log = logging.getLogger(__name__)

SHADER = "ibl_prefilter.glsl"
GROUP = 8  # local_size_x/y of the shader
BLOCK_TEXELS = 2048  # source texels per exact-sum dispatch: one 64 KiB uniform block
MAX_SAMPLES = 4096  # FIS samples: one 64 KiB uniform block of vec4 (l.xyz, lod)
# Largest lod correction of the shader, -1.5 log2(ma), at a cube corner (ma = 1/sqrt(3)).
LOD_CORNER = 1.5 * np.log2(np.sqrt(3.0))


@dataclass(frozen=True)
class PrefilterOptions:
    samples: int = 1024  # importance samples per texel (the most any sampled texel gets)
    lod_bias: float = -0.5  # added to the FIS lod; +1 would be Krivanek's K = 4
    texels_per_lobe: float = 2.5  # exact path: source texels across the lobe's FWHM
    # exact path: coarsest source face (the n.l horizon needs it: 16^2 keeps mips 3-8 of the
    # courtyard at 0.3-0.9% mean, 9-20x under the Khronos sampler's error; 32^2: 0.05-0.13%
    # at 4x the cost)
    min_exact_face: int = 16
    exact_pairs: int = 40_000_000  # exact path when output texels x source texels <= this
    # FIS: texels x samples of a mip at most this (6 x 64^2 x 512), down to samples/4 a texel
    fis_lookups: int = 12_582_912


def roughness_of_level(level: int, levels: int) -> float:
    """Perceptual roughness held by mip `level` of a `levels`-mip prefiltered cube."""
    return level / (levels - 1) if levels > 1 else 0.0


def lobe_width(perceptual_roughness: float) -> float:
    """Angular full width (radians, in l) of the GGX lobe at half maximum, for v = n.

    D(h) halves where tan^2(theta_h) = alpha^2 (sqrt(2) - 1); l turns twice as fast as h.
    """
    alpha = perceptual_roughness**2
    return 4.0 * float(np.arctan(alpha * np.sqrt(np.sqrt(2.0) - 1.0)))


def exact_source_level(
    perceptual_roughness: float, src_size: int, options: PrefilterOptions
) -> int:
    """Coarsest source mip fine enough for an exact sum (texels about 2/n rad wide)."""
    want = max(
        options.texels_per_lobe * 2.0 / max(lobe_width(perceptual_roughness), 1e-9),
        options.min_exact_face,
    )
    level = 0
    while (src_size >> (level + 1)) >= want:
        level += 1
    return level


def plan_level(m: int, levels: int, src_size: int, options: PrefilterOptions) -> tuple[str, int]:
    """("exact", source mip) or ("fis", samples per texel) for mip m."""
    size = max(src_size >> m, 1)
    r = roughness_of_level(m, levels)
    k = exact_source_level(r, src_size, options)
    # Level 0 is the source itself, so the sum is then exact whatever the lobe's width.
    if 36 * size * size * (src_size >> k) ** 2 <= options.exact_pairs:
        return "exact", k
    texels = 6 * size * size
    samples = min(options.samples, max(options.fis_lookups // texels, options.samples // 4))
    return "fis", max(samples, 1)


def ggx_samples(count: int, perceptual_roughness: float, src_size: int, lod_bias: float):
    """(count, 4) float32 importance samples of D for v = n = +z: (l.xyz, lod).

    The same for every texel (v = n everywhere), so they are made once per mip, here:
    Hammersley points (i/N, radical inverse of i in base 2), the GGX inverse CDF in h (Walter
    et al. 2007, eq. 35: cos^2 = (1 - xi) / (1 + (a^2 - 1) xi)), l = h reflected about v.
    pdf(l) = D(h) (n.h) / (4 v.h) = D(h) / 4 when v = n (the reflection's Jacobian). Filtered
    importance sampling: lod = 0.5 log2(Omega_s / Omega_p) + lod_bias with the sample's solid
    angle Omega_s = 1 / (N pdf) and Omega_p = 4 / n^2, a texel's solid angle at a face's
    centre; the shader adds the texel's shrinkage away from the centre per direction.
    """
    i = np.arange(count, dtype=np.uint64)
    bits = i.astype(np.uint32)  # radical inverse: reverse the 32 bits of i
    bits = ((bits & 0x55555555) << 1) | ((bits >> 1) & 0x55555555)
    bits = ((bits & 0x33333333) << 2) | ((bits >> 2) & 0x33333333)
    bits = ((bits & 0x0F0F0F0F) << 4) | ((bits >> 4) & 0x0F0F0F0F)
    bits = ((bits & 0x00FF00FF) << 8) | ((bits >> 8) & 0x00FF00FF)
    bits = (bits << 16) | (bits >> 16)
    xi_x = i.astype(np.float64) / count
    xi_y = bits.astype(np.float64) * 2.0**-32
    alpha = perceptual_roughness**2
    a2 = alpha * alpha
    cos_h = np.sqrt((1.0 - xi_y) / (1.0 + (a2 - 1.0) * xi_y))
    sin_h = np.sqrt(np.maximum(1.0 - cos_h * cos_h, 0.0))
    phi = 2.0 * np.pi * xi_x
    h = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], axis=-1)
    l = 2.0 * cos_h[:, None] * h - np.array([0.0, 0.0, 1.0])
    with np.errstate(divide="ignore", over="ignore"):  # a mirror (alpha 0): one exact sample
        d = a2 / (np.pi * (cos_h * cos_h * (a2 - 1.0) + 1.0) ** 2)
        omega_s = 1.0 / (count * d * 0.25)
        lod = 0.5 * np.log2(omega_s * src_size * src_size * 0.25) + lod_bias
    return np.concatenate([l, lod[:, None]], axis=1).astype(np.float32)


def _texel_blocks(faces: np.ndarray) -> list[bytes]:
    """The IBL_BRUTE shader's Source blocks: (dir, 0), (omega * L, omega) per texel, padded."""
    n = faces.shape[1]
    data = np.zeros((6, n, n, 2, 4), np.float32)
    omega = cubemap.texel_solid_angles(n)[None]
    data[..., 0, :3] = cubemap.face_directions(n)
    data[..., 1, :3] = faces[..., :3] * omega[..., None]
    data[..., 1, 3] = omega
    data = data.reshape(-1, 8)
    pad = -len(data) % BLOCK_TEXELS
    data = np.concatenate([data, np.zeros((pad, 8), np.float32)])
    return [blk.tobytes() for blk in data.reshape(-1, BLOCK_TEXELS, 8)]


def _opaque(level: np.ndarray) -> np.ndarray:
    """(6, s, s, 3) -> (6, s, s, 4) float32 with alpha 1."""
    out = np.ones(level.shape[:3] + (4,), np.float32)
    out[..., :3] = level[..., :3]
    return out


def _groups(size: int) -> tuple[int, int, int]:
    g = (size + GROUP - 1) // GROUP
    return g, g, 6


class SpecularPrefilter:
    """GPU resources for prefiltering one source cube; `level(m, levels)` computes one mip."""

    def __init__(
        self,
        ctx: moderngl.Context,
        faces: np.ndarray,
        options: PrefilterOptions,
        chain: list[np.ndarray] | None = None,
    ):
        """`chain`: cubemap.mip_chain(faces) when the caller has it already."""
        faces = np.asarray(faces, np.float32)
        self.n = faces.shape[1]
        if faces.shape != (6, self.n, self.n, faces.shape[3]) or self.n & (self.n - 1):
            raise ValueError(f"source faces must be (6, n, n, C), n a power of 2: {faces.shape}")
        if not 1 <= options.samples <= MAX_SAMPLES:
            raise ValueError(f"samples must be in 1..{MAX_SAMPLES}, got {options.samples}")
        self.ctx, self.options = ctx, options
        self.programs = ProgramCache(ctx)
        self.chain = chain if chain is not None else cubemap.mip_chain(faces[..., :3])
        self.rgba = _opaque(faces)
        # The chain's own 2x2 box mips (what GL's generated ones are), trilinear and seamless.
        mips = [self.rgba, *(_opaque(level) for level in self.chain[1:])]
        self.source = upload_cube_levels(ctx, mips)
        self._blocks: dict[int, list[moderngl.Buffer]] = {}
        self._samples = ctx.buffer(reserve=16 * MAX_SAMPLES)  # the FIS samples, a uniform block

    def release(self) -> None:
        self.source.release()
        self._samples.release()
        for blocks in self._blocks.values():
            for b in blocks:
                b.release()

    def __enter__(self) -> SpecularPrefilter:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def level(self, m: int, levels: int, method: str | None = None) -> np.ndarray:
        """Mip m of a `levels`-mip cube, (6, s, s, 4) float32; method "exact", "fis" or planned."""
        if m == 0:
            return self.rgba.copy()
        size = max(self.n >> m, 1)
        r = roughness_of_level(m, levels)
        kind, value = plan_level(m, levels, self.n, self.options)
        if method == "exact" and kind != "exact":
            kind, value = "exact", exact_source_level(r, self.n, self.options)
        elif method == "fis" and kind != "fis":
            kind, value = "fis", self.options.samples
        log.debug("mip %d (r=%.3f, %d^2): %s %d", m, r, size, kind, value)
        if kind == "exact":
            return self._exact(size, r, value)
        return self._fis(size, r, value)

    def _target(self, size: int) -> moderngl.TextureArray:
        return self.ctx.texture_array((size, size, 6), 4, dtype="f4")

    def _exact(self, size: int, r: float, k: int) -> np.ndarray:
        if k not in self._blocks:
            self._blocks[k] = [self.ctx.buffer(b) for b in _texel_blocks(self.chain[k])]
        target = self._target(size)
        try:
            target.bind_to_image(0, read=True, write=True)
            prog = self.programs.compute(SHADER, {"IBL_BRUTE": 1, "BLOCK_TEXELS": BLOCK_TEXELS})
            prog["size"] = size
            prog["perceptual_roughness"] = r
            for i, block in enumerate(self._blocks[k]):
                block.bind_to_uniform_block(1)
                prog["accumulate"] = i > 0
                prog.run(*_groups(size))
                self.ctx.memory_barrier()
            acc = np.frombuffer(target.read(), np.float32).reshape(6, size, size, 4)
        finally:
            target.release()
        check_gl_error(self.ctx, "exact prefilter")
        out = np.ones_like(acc)
        out[..., :3] = acc[..., :3] / acc[..., 3:]
        return out

    def _fis(self, size: int, r: float, count: int) -> np.ndarray:
        # Keep the samples above the horizon (weight n.l > 0), finest first, so the filter
        # needs no branch and reads level 0 with a constant lod for the sub-texel ones.
        samples = ggx_samples(count, r, self.n, self.options.lod_bias)
        samples = samples[samples[:, 2] > 0]
        samples = samples[np.argsort(samples[:, 3], kind="stable")]
        fine = int(np.searchsorted(samples[:, 3], -LOD_CORNER, side="right"))
        self._samples.write(samples.tobytes())
        target = self._target(size)
        try:
            target.bind_to_image(0, read=False, write=True)
            self._samples.bind_to_uniform_block(0)
            prog = self.programs.compute(SHADER, {"IBL_FILTER": 1, "MAX_SAMPLES": MAX_SAMPLES})
            self.source.use(0)
            prog["source"] = 0
            prog["fine_count"] = fine
            prog["sample_count"] = len(samples)
            prog["weight_sum"] = float(samples[:, 2].astype(np.float64).sum())
            prog["size"] = size
            prog["max_lod"] = float(len(self.chain) - 1)
            prog.run(*_groups(size))
            self.ctx.memory_barrier()
            out = np.frombuffer(target.read(), np.float32).reshape(6, size, size, 4).copy()
        finally:
            target.release()
        check_gl_error(self.ctx, "FIS prefilter")
        return out


def prefilter_specular(
    ctx: moderngl.Context,
    faces: np.ndarray,
    levels: int | None = None,
    options: PrefilterOptions = PrefilterOptions(),
    progress: Callable[[float], None] = lambda fraction: None,
    chain: list[np.ndarray] | None = None,
) -> list[np.ndarray]:
    """Prefilter source faces (6, n, n, 3|4) into `levels` mips, each (6, n>>m, n>>m, 4) float32.

    `levels` defaults to the full chain down to 1x1; alpha of the result is 1. `chain`:
    cubemap.mip_chain of the faces' RGB, when the caller has it already.
    """
    n = np.shape(faces)[1]
    full = int(np.log2(n)) + 1
    levels = full if levels is None else levels
    if not 1 <= levels <= full:
        raise ValueError(f"levels must be in 1..{full} for a {n}^2 cube, got {levels}")
    out = []
    with SpecularPrefilter(ctx, faces, options, chain) as pre:
        for m in range(levels):
            progress(m / levels)
            out.append(pre.level(m, levels))
    progress(1.0)
    return out
