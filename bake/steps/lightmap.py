"""Step `lightmap`: the diffuse light the runtime does not compute, baked by Cycles per texel.

The scene step gives every static mesh a second UV set (TEXCOORD_1): one xatlas atlas for the
whole scene at the profile's texel density (bake/steps/scene.py `lightmap_texels_per_metre`).
Here Blender children (blender_scripts/bake_lightmap.py) bake into that atlas, from the baked
glTF's geometry and materials under the .blend's lights and the physical sky of step `sky`, one
per pass, and on a cluster one per pass and part of the atlas (`atlas_parts`):
  INDIRECT diffuse in the full scene + DIRECT diffuse with the sun lamp and lamps hidden,
i.e. everything but the direct sun and lamp light that the runtime adds itself (light counted
once, docs in the README's design notes).

Then, in the parent: the parts are summed; Blender's EXTEND bake margin is grown around the
charts (2 texels, `extend_margin`); every texel still empty takes its nearest filled texel's
value (the scene step's exact Euclidean fill), so bilinear taps at a chart's border read the
chart's own light and the denoiser sees no black gaps; then
OpenImageDenoise's lightmap filter (RT_LIGHTMAP, HDR; pyoidn: Cycles runs its OIDN on rendered
frames only, bpy has no call for a baked image) removes the Monte Carlo noise.

Writes lightmap/lightmap.exr: float32 RGB, E / pi (W m^-2 sr^-1 per unit albedo: what a white
Lambertian surface reflects, the unit of the probes' SH9), top image row at v = 0 of TEXCOORD_1
as glTF images are stored.
"""

from __future__ import annotations

import logging
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pyoidn
from scipy import ndimage

from seacabin.runtime.contract import LightmapData, NoLightmapData, SceneData, SkyData

from .. import hdri_world
from ..cycles_jobs import CyclesJob, file_ref
from ..errors import BakeError
from ..formats.exr import write_exr
from ..pipeline import StepContext
from ..texel_fill import pad
from . import sky as sky_step

log = logging.getLogger(__name__)

NAME = "lightmap"
DEPENDS: tuple[str, ...] = ("markers", "scene", "sky")
READS_BLEND = True  # the lights and the world come from the .blend
input_files = hdri_world.step_input_files  # an HDRI world's image is hashed into the key
MAP = LightmapData.FILE


@dataclass(frozen=True)
class Options:
    samples: int = 128  # Cycles samples per texel, per pass
    denoise: bool = True  # OpenImageDenoise, lightmap filter
    seed: int = 1
    world_map: int = 256  # importance-map size for the world (a smooth sky, no disc)
    # The bounces of the probes and of the fidelity reference (Cycles' defaults), the indirect
    # clamp lower: unclamped, a few paths per texel that find the sun or a lamp through the
    # mirror, the chrome or the copper left texels of up to 50x their neighbours. At the
    # reference's 10 the bedside lamp still left orange blotches a plank wide on the walls and
    # ceiling (gone with the lamps hidden from this pass): it lights the inside of its shade
    # about a hundred times brighter than the ceiling, and the rare bounce ray that finds it
    # is a firefly the denoiser spreads. At 4 they are faint; the cabin's preview (48 samples)
    # measured mean FLIP 0.118/0.135/0.136/0.148 -> 0.113/0.131/0.131/0.146 (interior, window,
    # mirror, table), sun-shadowed bias +0.18/-0.18/-0.08/-0.30 -> +0.08/-0.22/-0.12/-0.33 EV
    # (the clamped energy: 2 gave 0.111/0.129/0.129/0.145 and -0.34 EV on the table).
    paths: sky_step.LightPaths = sky_step.LightPaths(clamp_indirect=4.0)
    sky: sky_step.SkyModel = sky_step.SkyModel()
    sea: sky_step.SeaSurface = sky_step.SeaSurface()
    threads: int = 0  # 0: Cycles picks


# 48 samples: at 32 the preview's noise, denoised into blotches a plank wide, left the cabin's
# table view 0.151 from Cycles (mean FLIP), at 48 0.148 and 0.145 (seeds 1 and 2) for 4-10 s more.
PROFILES = {"preview": Options(samples=48), "final": Options()}


def atlas_parts(parallel: int) -> int:
    """Parts of the atlas per pass: the whole atlas where jobs run one at a time (each part
    pays Blender's start, the glTF import and the scene's sync), else one part per slot."""
    return max(1, parallel)


MARGIN = 2  # texels of Blender's EXTEND bake margin, grown here (extend_margin)
_WEIGHTS = np.array([[1, 2, 1], [2, 0, 2], [1, 2, 1]], np.float32)  # imbuf's, edges 2
_CROSS = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], np.float32)


def extend_margin(light: np.ndarray, filled: np.ndarray, passes: int) -> np.ndarray:
    """Blender's EXTEND bake margin (imbuf's IMB_filter_extend), grown here because the
    children bake without one (a part's margin would spill into another part's charts):
    `passes` times, every empty texel with a filled 4-neighbour takes the weighted mean of its
    filled 8-neighbours (edges 2, corners 1). Averaging across a narrow gap, it serves bilinear
    taps at chart borders better than the nearest texel alone (mean FLIP 0.006-0.009 lower on
    the cabin's presets)."""
    light, filled = light.copy(), filled.copy()
    for _ in range(passes):
        has = filled.astype(np.float32)
        grow = ~filled & (ndimage.correlate(has, _CROSS, mode="constant") > 0.0)
        if not grow.any():
            break
        wsum = ndimage.correlate(has, _WEIGHTS, mode="constant")
        acc = ndimage.correlate(light * has[..., None], _WEIGHTS[..., None], mode="constant")
        light[grow] = acc[grow] / wsum[grow][:, None]
        filled |= grow
    return light


def dilate_and_denoise(light: np.ndarray, denoise: bool) -> tuple[np.ndarray, float]:
    """Grow Blender's bake margin around the covered texels (exactly 0: the bake clears the
    others), fill the rest from the nearest of them, then denoise; returns the map and the
    fraction of texels the charts cover."""
    covered = light.sum(axis=2) > 0.0
    if not covered.any():
        return light, 0.0
    light = extend_margin(light, covered, MARGIN)
    light = pad(light, light.sum(axis=2) > 0.0)
    if denoise:
        light = pyoidn.denoise(
            np.ascontiguousarray(light, np.float32),
            hdr=True,
            filter_type=pyoidn.OIDN_FILTER_TYPE_RT_LIGHTMAP,
        )
    return np.maximum(light, 0.0).astype(np.float32), float(covered.mean())


def run(ctx: StepContext, options: Options) -> LightmapData | NoLightmapData:
    scene = ctx.deps["scene"]
    scene_data = scene.read(SceneData)
    atlas = scene_data.lightmap_atlas
    if atlas is None:
        log.info("lightmap: the scene step laid out no lightmap atlas")
        return NoLightmapData(file=None, reason="the scene step laid out no lightmap atlas")
    size = int(atlas.size)
    markers = ctx.deps["markers"].data
    passes = ("indirect", "direct")
    with (
        hdri_world.world_job(markers) as hdri,
        tempfile.TemporaryDirectory(prefix="seacabin-lightmap-") as tmp,
    ):
        world, world_files = hdri_world.as_file_refs(hdri)
        job = sky_step.base_job(ctx, "lightmap", options.sky, options.sea, world)
        # The sky step has resolved the sky's strength (measured when the world gives none).
        job["sky_defaults"]["strength"] = ctx.deps["sky"].read(SkyData).sky_strength
        job.update(
            blend=file_ref("blend"),
            gltf=file_ref("scene", scene_data.gltf),
            size=size,
            samples=options.samples,
            seed=options.seed,
            threads=options.threads,
            world_map=options.world_map,
            paths=asdict(options.paths),
        )
        # One Blender run per pass, and where the executor runs jobs side by side, per part of
        # the atlas too: independent Cycles jobs (a part's charts are its own, see
        # blender_scripts/bake_lightmap.py), summed here.
        parts = atlas_parts(ctx.cycles_parallel)
        jobs = [
            CyclesJob(
                "bake_lightmap",
                dict(job, part=[k, parts], out={name: file_ref(f"{name}-{k}")}),
                inputs={"blend": Path(ctx.blend), "scene": scene.dir, **world_files},
                outputs={f"{name}-{k}": Path(tmp) / f"{name}-{k}.npy"},
                source=Path(ctx.blend),
                label=f"lightmap {name}" + (f" part {k + 1}/{parts}" if parts > 1 else ""),
            )
            for name in passes
            for k in range(parts)
        ]
        results = ctx.run_cycles(jobs, lambda f: ctx.progress(0.9 * f))
        result = results[0]
        baked = [np.load(job.outputs[name]) for job in jobs for name in job.outputs]
    for plane in baked:
        if plane.shape != (size, size, 3) or not np.isfinite(plane).all():
            raise BakeError(ctx.blend, f"the lightmap bake gave {plane.shape} or non-finite texels")
    light = np.sum(baked, axis=0, dtype=np.float32)  # indirect + direct, every part
    light, covered = dilate_and_denoise(np.maximum(light, 0.0), options.denoise)
    write_exr(ctx.out_dir / MAP, light[::-1])  # Blender's rows go bottom up; files top down
    log.info(
        "lightmap: %d² texels at %g texels/m (%.0f%% covered), %d samples, mean %.4g",
        size,
        atlas.texels_per_metre,
        100 * covered,
        options.samples,
        float(light.mean()),
    )
    ctx.progress(1.0)
    return LightmapData(
        file=MAP,
        size=(size, size),
        texcoord=1,
        texels_per_metre=atlas.texels_per_metre,
        samples=options.samples,
        denoised=options.denoise,
        covered=covered,
        encoding="float32 RGB E/pi per unit albedo; top image row at TEXCOORD_1 v = 0",
        holds="indirect diffuse of sun, sky, lamps, emission + direct sky and emission",
        meshes=tuple(result["meshes"]),
    )
