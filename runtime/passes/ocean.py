"""The FFT ocean (Tessendorf 2001): fields per frame on the GPU (or the CPU), drawn as an
instanced tile grid with runtime/shaders/ocean_surface.glsl into the bound HDR framebuffer.

`update(time)` evolves the fields once per frame; `draw(frame)` may run several times per frame
(the mirror pass draws it again reflected) and reads camera, clip plane and winding from `frame`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace
from statistics import NormalDist

import moderngl
import numpy as np

from ..frame import Frame, Settings
from ..gl import is_software_rasterizer
from ..glsl import ProgramCache, set_uniform
from ..mathutil import gl_bytes
from ..ocean import BakedOcean, OceanSpectrum
from ..ocean.backend_choice import BackendChoice, choose_backend, time_updates
from ..ocean.fft_cpu import CpuOceanFFT
from ..ocean.fft_gpu import GpuOceanFFT, compute_supported
from ..ocean.tiles import OceanTiles, TileLayout
from ..scene import Sun

log = logging.getLogger(__name__)

MAX_CASCADES = 4
MIP_TABLE = 16  # ocean_surface.glsl
UNITS = {"displacement": 0, "slope": 1, "sky": 2, "depth": 3}


@dataclass(frozen=True)
class OceanLook:
    """How the water looks; the physics lives in the shader, these are its material numbers."""

    ior: float = 1.33  # water; F0 = ((n - 1)/(n + 1))^2 = 0.0201
    # Upwelling radiance per downwelling irradiance (remote-sensing reflectance, 1/sr) of a
    # clear green-blue coastal sea (Mobley 1994, Light and Water, ch. 11: 0.001-0.01 /sr).
    scatter: tuple[float, float, float] = (0.0008, 0.0055, 0.0065)
    sss: tuple[float, float, float] = (0.002, 0.012, 0.010)  # crest transmission, 1/sr
    # Foam where J falls below a threshold (soft over foam_width). None: the threshold that
    # makes the expected foam fraction Monahan & O'Muircheartaigh's (1980) whitecap coverage
    # W = 3.84e-6 U^3.41 for the baked wind (see foam_threshold).
    foam_jacobian: float | None = None
    foam_width: float = 0.05
    foam_albedo: tuple[float, float, float] = (0.8, 0.8, 0.8)
    fog_density: float = 1.0 / 3000.0  # 1/m (Koschmieder visibility 3.9/density ~ 12 km)
    extinction: float = 0.4  # 1/m, for the shallow-water alpha when a scene depth is given
    # Uniform sky used when the scene has no sky cubemap (zenith, horizon radiance).
    sky_color: tuple[float, float, float] = (0.25, 0.45, 0.9)
    horizon_color: tuple[float, float, float] = (0.75, 0.85, 1.0)
    wire_color: tuple[float, float, float] = (0.1, 1.0, 0.3)
    tile_quads: int = 16
    anisotropy: float = 8.0  # slope texture filtering on hardware GPUs
    min_unit: float = 0.2  # m: the finest vertex spacing, at least


def lost_slope_variance(spectrum: OceanSpectrum, table: int = MIP_TABLE) -> np.ndarray:
    """(C, table) mean-square slope that mip level m's 2^m-texel box average removes.

    A 2^m-tap box average passes a wave of phase step theta per texel with the Dirichlet gain
    A = sin(2^m theta / 2) / (2^m sin(theta / 2)) per axis, so it keeps A_x^2 A_z^2 of that
    wave's slope variance k^2 (|h0(k)|^2 + |h0(-k)|^2).
    """
    out = np.zeros((spectrum.cascades, table))
    for c in range(spectrum.cascades):
        kx, kz = spectrum.wavevectors(c)
        var = _slope_variance(spectrum, c)
        texel = spectrum.patch_sizes[c] / spectrum.n
        for m in range(table):
            kept = (_box_gain(kx * texel, 2**m) * _box_gain(kz * texel, 2**m)) ** 2
            out[c, m] = np.sum(var * (1.0 - kept))
    return out


def _slope_variance(spectrum: OceanSpectrum, cascade: int) -> np.ndarray:
    """Per bin: the mean-square slope k^2 (|h0(k)|^2 + |h0(-k)|^2) of its waves."""
    kx, kz = spectrum.wavevectors(cascade)
    h0 = spectrum.h0[cascade].astype(np.float64)
    return (kx * kx + kz * kz) * np.sum(h0 * h0, axis=-1)


def _box_gain(theta: np.ndarray, taps: int) -> np.ndarray:
    """Dirichlet kernel: gain of a `taps`-sample box average on a wave of phase step theta."""
    half = np.sin(theta / 2.0)
    tiny = np.abs(half) < 1e-12
    return np.where(tiny, 1.0, np.sin(taps * theta / 2.0) / (taps * np.where(tiny, 1.0, half)))


def foam_threshold(spectrum: OceanSpectrum, wind_speed: float, width: float) -> float:
    """J below which the sea is foam, so that P(J < threshold) = W(U) = 3.84e-6 U^3.41.

    To first order J - 1 = -lambda |k| h summed over the waves: Gaussian, zero mean, variance
    lambda^2 sum k^2 (|h0(k)|^2 + |h0(-k)|^2); the soft edge adds width^2.
    """
    var = sum(float(_slope_variance(spectrum, c).sum()) for c in range(spectrum.cascades))
    sigma = np.sqrt(spectrum.choppiness**2 * var + width * width)
    coverage = float(np.clip(3.84e-6 * wind_speed**3.41, 1e-5, 0.2))
    return 1.0 + sigma * NormalDist().inv_cdf(coverage)


def controlled_spectrum(
    baked: OceanSpectrum, amplitude: float, choppiness: float | None
) -> OceanSpectrum:
    """The baked spectrum under the runtime controls: h0 x amplitude (every field is linear in
    h0, so heights, displacements and slopes all scale by it) and lambda = choppiness (None:
    the baked lambda). Wind is not a control: a new wind needs a new h0, i.e. a re-bake."""
    lam = baked.choppiness if choppiness is None else float(choppiness)
    if not (np.isfinite(amplitude) and amplitude >= 0.0 and np.isfinite(lam) and lam >= 0.0):
        raise ValueError(f"ocean amplitude {amplitude} and choppiness {lam} must be >= 0")
    h0 = baked.h0 if amplitude == 1.0 else (baked.h0 * np.float32(amplitude)).astype(np.float32)
    return replace(baked, h0=h0, choppiness=lam)


class OceanPass:
    name = "ocean"

    def __init__(
        self,
        ctx: moderngl.Context,
        programs: ProgramCache,
        ocean: BakedOcean,
        sun: Sun,
        sky: moderngl.TextureCube | None,
        backend: str = "auto",
        look: OceanLook | None = None,
        measure: Callable[[object], float] | None = None,
    ) -> None:
        """The baked ocean, the sun it glints with and the sky cube it reflects (None: a
        uniform sky colour). backend: "gpu", "cpu" or "auto" (time both, keep the faster:
        backend_choice.py); measure(sim) -> ms replaces the timing of one backend's updates."""
        self.ctx, self.sun = ctx, sun
        self.look = look or OceanLook()
        self.data = data = ocean.data
        self.baked = ocean.spectrum
        self.spectrum = self.baked  # the baked one under the runtime controls (see apply)
        self.controls: tuple[float, float | None] = (1.0, None)  # (amplitude, choppiness)
        self._bound_of: OceanSpectrum | None = None  # the spectrum _bound was taken from
        self._bound = (0.0, 0.0)
        self._baked_lost: np.ndarray | None = None
        if self.spectrum.cascades > MAX_CASCADES:
            raise ValueError(f"{self.spectrum.cascades} ocean cascades, at most {MAX_CASCADES}")
        self.sim, self.backend_choice = self._make_sim(ctx, programs, backend, measure)
        log.info("%s", self.backend_choice.describe())
        # Grazing views need anisotropic filtering of the slopes; llvmpipe's costs 1000x.
        self.sim.slope.anisotropy = 1.0 if is_software_rasterizer(ctx) else self.look.anisotropy
        texels = [p / self.spectrum.n for p in self.spectrum.patch_sizes]
        unit = max(min(texels), self.look.min_unit)
        self.layout = TileLayout.covering(data.extent, unit, self.look.tile_quads)
        self.tiles = OceanTiles(ctx, self.layout)
        self.program = programs.program("ocean_surface.glsl", "ocean_surface.glsl")
        self.vao = self.tiles.vertex_array(self.program)
        self.level = data.level
        self.sky = sky
        if self.sky is None:
            log.warning("ocean: the scene has no sky cubemap; reflecting a uniform sky colour")
        self._dummy_cube = ctx.texture_cube((1, 1), 4, dtype="f2")
        self._dummy_depth = ctx.depth_texture((1, 1))
        self.scene_depth: moderngl.Texture | None = None
        self._set_static_uniforms(texels)

    def _make_sim(self, ctx, programs, backend: str, measure) -> tuple[object, BackendChoice]:
        if backend == "cpu" or (backend == "auto" and not compute_supported(ctx)):
            why = "asked for" if backend == "cpu" else f"GL {ctx.version_code}: no compute shaders"
            return CpuOceanFFT(ctx, self.spectrum), BackendChoice("cpu", {}, why)
        gpu = GpuOceanFFT(ctx, programs, self.spectrum)
        if backend == "gpu":
            return gpu, BackendChoice("gpu", {}, "asked for")
        cpu = CpuOceanFFT(ctx, self.spectrum)
        measure = measure or (lambda sim: time_updates(sim, ctx.finish))
        choice = choose_backend({sim.backend: measure(sim) for sim in (gpu, cpu)})
        keep, drop = (gpu, cpu) if choice.backend == "gpu" else (cpu, gpu)
        drop.release()
        keep.time = None  # the timed updates' fields are not this frame's
        return keep, choice

    def _set_static_uniforms(self, texels: list[float]) -> None:
        p, look, spec = self.program, self.look, self.spectrum
        c = spec.cascades
        pad = [1.0] * (MAX_CASCADES - c)
        set_uniform(p, "u_cascades", c)
        set_uniform(p, "u_patch", list(spec.patch_sizes) + pad)
        set_uniform(p, "u_texel", texels + pad)
        set_uniform(p, "u_level", self.level)
        set_uniform(p, "u_unit", self.layout.unit)
        set_uniform(p, "u_quads", self.layout.quads)
        set_uniform(p, "u_f0", ((look.ior - 1.0) / (look.ior + 1.0)) ** 2)
        set_uniform(p, "u_scatter", look.scatter)
        set_uniform(p, "u_sss", look.sss)
        set_uniform(p, "u_foam_albedo", look.foam_albedo)
        set_uniform(p, "u_foam_width", look.foam_width)
        self._set_spectrum_uniforms()
        set_uniform(p, "u_sky_color", look.sky_color)
        set_uniform(p, "u_horizon_color", look.horizon_color)
        set_uniform(p, "u_wire_color", look.wire_color)
        set_uniform(p, "u_extinction", look.extinction)
        for name, unit in UNITS.items():
            set_uniform(p, {"sky": "u_sky", "depth": "u_scene_depth"}.get(name, f"u_{name}"), unit)

    def _set_spectrum_uniforms(self) -> None:
        """The surface numbers that follow h0 and lambda. With h0 x a: heights x a, slope
        variances x a^2 (the baked sub-texel one too: the whole spectrum scales); lambda enters
        the foam statistics as J - 1 ~ -lambda |k| h."""
        p, look, spec = self.program, self.look, self.spectrum
        amp2 = float(self.controls[0]) ** 2
        if self._baked_lost is None:  # quadratic in h0: computed once, scaled (slider drags)
            self._baked_lost = np.zeros((MAX_CASCADES, MIP_TABLE))
            self._baked_lost[: spec.cascades] = lost_slope_variance(self.baked)
        set_uniform(p, "u_lost_slope_var", (amp2 * self._baked_lost).ravel().tolist())
        base = self.data.unresolved_slope_variance
        set_uniform(p, "u_base_slope_var", amp2 * base)
        rms = [c.rms_height for c in self.data.cascades]
        baked_rms = float(np.sqrt(np.sum(np.square(rms)))) or 0.1
        set_uniform(p, "u_height_rms", np.sqrt(amp2) * baked_rms)  # the shader guards 0
        foam_j = look.foam_jacobian
        if foam_j is None:
            foam_j = foam_threshold(spec, self.data.wind_speed, look.foam_width)
        set_uniform(p, "u_foam_jacobian", foam_j)
        set_uniform(p, "u_lambda2", spec.choppiness**2)

    def apply(self, settings: Settings) -> None:
        """Take this frame's ocean controls (Settings.ocean_amplitude, .ocean_choppiness).

        Cheap when they are unchanged; otherwise re-uploads h0 x amplitude, sets lambda in the
        spectrum and surface programs, and marks the fields stale (the next update refills).
        """
        controls = (float(settings.ocean_amplitude), settings.ocean_choppiness)
        if controls == self.controls:
            return
        self.spectrum = controlled_spectrum(self.baked, *controls)
        self.controls = controls
        self.sim.set_spectrum(self.spectrum)
        self._set_spectrum_uniforms()

    def set_scene_depth(self, depth: moderngl.Texture | None) -> None:
        """Optional: a copy of the opaque scene's depth (same size as the frame) makes water
        over shallow ground transparent (alpha from the water column's thickness)."""
        self.scene_depth = depth

    def update(self, time: float) -> None:
        self.sim.update(time)

    def prepare(self, frame: Frame) -> None:
        """Once per frame: this frame's controls, then the fields at frame.time (the mirror's
        reflected draws reuse them)."""
        if frame.settings.ocean:
            self.apply(frame.settings)  # amplitude/choppiness: re-uploads h0 on change
            self.update(frame.time)

    def draw(self, frame: Frame) -> None:
        settings = frame.settings
        if not settings.ocean:
            return
        if self.sim.time is None:
            self.update(frame.time)
        ctx, p, cam = self.ctx, self.program, frame.camera
        position = np.asarray(cam.position, np.float64)
        self.tiles.follow(position[[0, 2]])
        # Fast paths: only the tiles whose displaced vertices can reach the view.
        planes = frame.cull_planes() if settings.fast_paths else None
        if self._bound_of is not self.spectrum:
            self._bound, self._bound_of = self.spectrum.displacement_bound(), self.spectrum
        count = self.tiles.upload(planes, self.level, self._bound)
        p["u_view_proj"].write(gl_bytes(cam.view_proj))
        set_uniform(p, "u_camera", tuple(float(x) for x in position))
        set_uniform(p, "u_clip_plane", tuple(float(x) for x in frame.clip_plane))
        sun = self.sun
        set_uniform(p, "u_sun_dir", tuple(float(x) for x in sun.direction))
        set_uniform(p, "u_sun_irradiance", tuple(float(x) for x in sun.irradiance))
        set_uniform(p, "u_has_sky", self.sky is not None)
        set_uniform(p, "u_fog", bool(settings.fog))
        set_uniform(p, "u_fog_density", self.look.fog_density)
        # Fully fogged before the grid ends and before the far plane cuts the sea off.
        set_uniform(p, "u_fog_edge", min(self.layout.guaranteed_radius, 0.9 * float(cam.far)))
        set_uniform(p, "u_wireframe", bool(settings.ocean_wireframe))
        set_uniform(p, "u_has_depth", self.scene_depth is not None)
        set_uniform(p, "u_near_far", (float(cam.near), float(cam.far)))
        self.sim.displacement.use(UNITS["displacement"])
        self.sim.slope.use(UNITS["slope"])
        (self.sky or self._dummy_cube).use(UNITS["sky"])
        (self.scene_depth or self._dummy_depth).use(UNITS["depth"])

        front_face = ctx.front_face
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA  # premultiplied alpha
        ctx.front_face = "cw" if frame.mirrored else "ccw"
        ctx.wireframe = bool(settings.ocean_wireframe)
        try:
            self.vao.render(moderngl.TRIANGLES, instances=count)
        finally:
            ctx.wireframe = False
            ctx.front_face = front_face
            ctx.blend_func = moderngl.DEFAULT_BLENDING
            ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)

    def release(self) -> None:
        self.sim.release()
        self.tiles.release()
        self.vao.release()
        self._dummy_cube.release()
        self._dummy_depth.release()
