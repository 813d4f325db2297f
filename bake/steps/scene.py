"""Step `scene`: the .blend as glTF 2.0 with baked PBR materials (scene.gltf, .bin, textures/).

A first child job (blender_scripts/export_scene.py) cleans the meshes (pymeshlab), gives the
ones with unusable UVs a fresh layout (xatlas), exports the geometry and saves the prepared
meshes; then Cycles bakes every material from that copy (blender_scripts/bake_scene_maps.py:
base colour, roughness, metallic, emission, normal, AO), all passes in one child, or one child
per pass where the executor runs jobs side by side (`pass_groups`). Here the baked planes are
padded and written as PNGs (bake/arm.py) and the glTF materials are pointed at them
(bake/gltf_materials.py).

Padding: every texel that no triangle covers takes the value of the nearest covered texel (an
exact Euclidean nearest-texel fill, scipy's distance transform), so bilinear filtering and
every mip level sample chart colour, never the background.
"""

from __future__ import annotations

import logging
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seacabin.blender_scripts.material_passes import PASSES
from seacabin.runtime.contract import LightmapAtlas, MaterialFiles, SceneData

from ..arm import write_arm_png, write_normal_png, write_srgb_png
from ..cycles_jobs import CyclesJob, file_ref
from ..errors import BakeError
from ..gltf_materials import MaterialTextures, apply_baked_materials, fix_tangents
from ..pipeline import StepContext
from ..texel_fill import pad

log = logging.getLogger(__name__)

NAME = "scene"
DEPENDS: tuple[str, ...] = ("markers",)
READS_BLEND = True


@dataclass(frozen=True)
class Options:
    resolution: int = 1024  # texels per side of every baked map (a power of two)
    # Cycles samples for base colour, roughness, metallic, emission and normal: each routes the
    # shader's own value (no light, no random ray), so one sample at the texel centre is exact.
    samples: int = 1
    ao_samples: int = 128  # Cycles samples for ambient occlusion
    ao_distance: float = 0.5  # m; contact occlusion only: the probes carry room-scale shadowing
    padding: int = 8  # texels between charts of a fresh xatlas layout
    merge_distance: float = 1e-5  # m; vertices closer than this are one vertex
    bits: int = 8  # PNG bits per channel (8 or 16)
    threads: int = 2  # Cycles CPU threads
    # The lightmap atlas (TEXCOORD_1, baked by step `lightmap`): one xatlas atlas for the whole
    # scene at this density in texels per metre of surface; 0: no lightmap UVs.
    lightmap_texels_per_metre: float = 16.0
    lightmap_padding: int = 2  # texels between charts (the lightmap bake dilates into them)


# The preview's lightmap has the final's density (16 texels/m): at 10 texels/m the cabin's mirror
# and table views measured 0.013 and 0.009 further from Cycles (mean FLIP, bake/fidelity.py).
# Its maps are 512²: at 256² the planks' grain is lost and the table view measured 0.006 further.
PROFILES = {
    "preview": Options(resolution=512, ao_samples=16, padding=4),
    "final": Options(),
}

# Planes a material's textures are made from when no texel of it was covered (a tiny piece).
_EMPTY = {
    "base_color": 0.8,
    "normal": (0.5, 0.5, 1.0),
    "roughness": 0.5,
    "metallic": 0.0,
    "emission": (0.0, 0.0, 0.0),
    "ao": 1.0,
}


def _file_stem(name: str, taken: set[str]) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "material"
    base, k = stem, 1
    while stem.lower() in taken:
        k += 1
        stem = f"{base}_{k}"
    taken.add(stem.lower())
    return stem


def write_textures(maps: dict[str, dict[str, np.ndarray]], out_dir: Path, bits: int) -> dict:
    """The children's planes per material -> textures/<material>_{base,normal,arm,emissive}.png."""
    textures: dict[str, MaterialTextures] = {}
    taken: set[str] = set()
    for mat in sorted(maps):
        planes = dict(maps[mat])
        coverage = planes.pop("coverage")
        if not coverage.any():
            log.warning("material '%s' covers no texel; its textures are constants", mat)
            shape = coverage.shape
            planes = {
                k: np.broadcast_to(np.asarray(v, np.float32), (*shape, np.size(v)))
                for k, v in _EMPTY.items()
            }
            coverage = np.ones(shape, bool)
        planes = {k: pad(v, coverage) for k, v in planes.items()}
        stem = _file_stem(mat, taken)
        # Emission: an sRGB texture of the radiance over its brightest texel, which becomes
        # the emissive strength (KHR_materials_emissive_strength), so the glTF holds > 1.
        emission = planes.get("emission", np.zeros((1, 1, 3), np.float32))
        strength = float(emission.max())
        tex = MaterialTextures(
            f"textures/{stem}_base.png",
            f"textures/{stem}_normal.png",
            f"textures/{stem}_arm.png",
            f"textures/{stem}_emissive.png" if strength > 0.0 else None,
            strength,
        )
        if tex.emissive:
            write_srgb_png(out_dir / tex.emissive, emission / strength, bits)
        write_srgb_png(out_dir / tex.base_color, planes["base_color"], bits)
        write_normal_png(out_dir / tex.normal, planes["normal"], bits)
        write_arm_png(
            out_dir / tex.arm, planes["ao"], planes["roughness"], planes["metallic"], bits
        )
        textures[mat] = tex
    return textures


def pass_groups(parallel: int) -> list[tuple[str, ...]]:
    """The material passes as Cycles jobs: all in one child where jobs run one at a time
    (each child pays Blender's start, the copy's load and the proxy), one child per pass where
    the executor runs several side by side (a Dask cluster)."""
    return [PASSES] if parallel <= 1 else [(name,) for name in PASSES]


def run(ctx: StepContext, options: Options) -> SceneData:
    res = options.resolution
    if res < 1 or res & (res - 1):
        raise BakeError(f"bake/steps/{NAME}.py", f"resolution {res} is not a power of two")
    with tempfile.TemporaryDirectory(prefix="seacabin-maps-") as tmp:
        prepared = Path(tmp) / "prepared.blend"
        export = CyclesJob(
            "export_scene",
            {
                "blend": file_ref("blend"),
                "out_dir": file_ref("export"),
                "prepared": file_ref("prepared"),
                "resolution": res,
                "padding": options.padding,
                "merge_distance": options.merge_distance,
                "lightmap_texels_per_metre": options.lightmap_texels_per_metre,
                "lightmap_padding": options.lightmap_padding,
            },
            inputs={"blend": Path(ctx.blend)},
            outputs={"export": ctx.out_dir, "prepared": prepared},
            source=Path(ctx.blend),
            label="scene export",
        )
        [result] = ctx.run_cycles([export], lambda f: ctx.progress(0.2 * f))
        bake = {
            "prepared": file_ref("prepared"),
            "objects": result["objects"],
            "maps_dir": file_ref("maps"),
            "resolution": res,
            "samples": options.samples,
            "ao_samples": options.ao_samples,
            "ao_distance": options.ao_distance,
            "threads": options.threads,
        }
        groups = pass_groups(ctx.cycles_parallel)
        jobs = [
            CyclesJob(
                "bake_scene_maps",
                dict(bake, passes=list(group)),
                inputs={"prepared": prepared},
                outputs={"maps": Path(tmp) / "maps" / "-".join(group)},
                source=Path(ctx.blend),
                # The timeline (bench/bench_dask.py) files a job under its label's first word.
                label=f"scene material {'+'.join(group) if len(group) < len(PASSES) else 'maps'}",
            )
            for group in groups
        ]
        baked = ctx.run_cycles(jobs, lambda f: ctx.progress(0.2 + 0.7 * f))
        planes: dict[str, dict[str, np.ndarray]] = {}
        for job, maps in zip(jobs, baked, strict=True):
            for mat, fname in maps["maps"].items():
                with np.load(job.outputs["maps"] / fname) as npz:
                    planes.setdefault(mat, {}).update(npz)
        ctx.progress(0.9)
        textures = write_textures(planes, ctx.out_dir, options.bits)
    markers = ctx.deps["markers"].data if "markers" in ctx.deps else None
    atlas = result.get("lightmap_atlas")  # TEXCOORD_1, or None without lightmap UVs
    untextured = apply_baked_materials(ctx.out_dir / SceneData.GLTF, textures, markers)
    tangents = fix_tangents(ctx.out_dir / SceneData.GLTF)
    return SceneData(
        gltf=SceneData.GLTF,
        light_units="KHR_lights_punctual: sun lux, lamps candela (683 lm/W)",
        materials={m: MaterialFiles(**vars(t)) for m, t in sorted(textures.items())},
        untextured_materials=tuple(untextured),
        zero_tangents_replaced=tangents,
        meshes=result["meshes"],
        lightmap_atlas=LightmapAtlas(**atlas) if atlas else None,
    )
