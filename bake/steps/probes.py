"""Step `probes`: an equirectangular float EXR panorama of the room at each probe marker.

Cycles renders the .blend itself: its procedural materials, its lamps and the sun lamp lighting
every surface they reach, under the same physical sky world as step `sky` (settings from the
.blend world, sun from the sun marker, disc off) and the same sea plane outside the windows.
Light is counted once: the sky has no disc and every lamp, the sun included, is hidden from
camera rays (they are analytic lights at runtime), so a probe holds only light that surfaces
and the sky send toward it. Mirrors stay: a mirror is a real reflector, what it shows is light
that really arrives from its direction.

Writes `env/probe_<name>.exr` per marker (linear scene-referred RGB float32, width 2:1) in the
equirectangular convention documented in bake/steps/sky.py: u = 0.5 + atan2(z, x) / 2pi,
v = acos(y) / pi (top row straight up, +Y in glTF), centre column looking along +X.
"""

from __future__ import annotations

import hashlib
import logging
import re
from dataclasses import dataclass, replace
from pathlib import Path

from seacabin.runtime.contract import MarkersData, ProbePanorama, ProbesData

from .. import hdri_world
from ..cycles_jobs import CyclesJob, file_ref
from ..errors import BakeError
from ..formats.exr import write_exr
from ..ibl.cubemap import read_panorama
from ..pipeline import StepContext
from .sky import (
    MAPPING,
    LightPaths,
    SeaSurface,
    SkyModel,
    base_job,
    check_options,
    gltf_to_blender,
    render_job,
)

log = logging.getLogger(__name__)

NAME = "probes"
DEPENDS: tuple[str, ...] = ("markers",)
READS_BLEND = True
input_files = hdri_world.step_input_files  # an HDRI world's image is hashed into the key
_SAFE = re.compile(r"[^A-Za-z0-9_.-]")


@dataclass(frozen=True)
class Options:
    width: int = 1024  # height is width / 2
    # 32, as the preview: at 128 the final's two probes were 13% done after 4 minutes on 2 cores.
    # 1024 x 512 at 32 samples puts as many samples per solid angle as 512 x 256 at 128, and
    # the cube (512² faces) keeps its sharper mips; per pixel the denoised room probe is 7.9%
    # off a 512-sample render where 128 samples were 5.6% off (256 x 128, measured).
    samples: int = 32
    seed: int = 1
    denoise: bool = True  # OpenImageDenoise with albedo and normal passes
    # Cycles' default path limits; its default indirect clamp (10): only sun-through-glossy
    # paths get near it, and it keeps them from becoming denoiser blotches at preview sample
    # counts. Diffuse interreflection in a lit room stays far below it.
    paths: LightPaths = LightPaths(clamp_indirect=10.0)
    sky: SkyModel = SkyModel()
    sea: SeaSurface = SeaSurface()
    world_map: int = 256  # importance-map size for the world (a smooth sky, no disc)
    threads: int = 0  # 0: Cycles picks
    # Cycles adaptive sampling (0: off): pixels whose noise estimate is under this stop early
    # (sky through the windows, plain lit walls), the rest take `samples`; then the denoiser.
    adaptive_threshold: float = 0.01
    adaptive_min_samples: int = 16  # before a pixel may stop (0: Cycles' own, 64 at 0.01)


PROFILES = {"preview": Options(width=256), "final": Options()}


def probe_file(name: str) -> str:
    """A file name unique to `name`: the name made safe, plus a short hash of the name itself,
    so names that differ only in characters the safe form drops (non-ASCII) stay apart."""
    digest = hashlib.sha256(name.encode("utf-8")).hexdigest()[:8]
    return f"env/probe_{_SAFE.sub('_', name)}_{digest}.exr"


def run(ctx: StepContext, options: Options) -> ProbesData:
    check_options(options.width, options.samples, f"bake/steps/{NAME}.py")
    probes = ctx.deps["markers"].read(MarkersData).probes
    out = tuple(ProbePanorama(p.name, p.position, p.box, probe_file(p.name)) for p in probes)
    files = [e.file for e in out]
    if len(set(files)) != len(files):
        raise BakeError(ctx.blend, f"probe names collide as file names: {sorted(files)}")
    summary = ProbesData(
        width=options.width,
        height=options.width // 2,
        samples=options.samples,
        denoise=options.denoise,
        mapping=MAPPING,
        probes=out,
    )
    if not out:
        log.info("probes: the scene has no probe markers")
        return summary
    with hdri_world.world_job(ctx.deps["markers"].data) as hdri:
        world, world_files = hdri_world.as_file_refs(hdri)
        job = base_job(ctx, "probes", options.sky, options.sea, world)
        job.update(blend=file_ref("blend"), render=render_job(options))
        positions = [gltf_to_blender(e.position) for e in out]
        # The sea plane is centred under all the probes, so every probe's own job sees the same
        # sea.
        centre = [sum(p[i] for p in positions) / len(positions) for i in (0, 1)]
        # One Blender run per probe: independent Cycles jobs an executor may run side by side.
        jobs = [
            CyclesJob(
                "render_environment",
                dict(
                    job,
                    sea_centre=centre,
                    probes=[{"name": e.name, "position": position, "file": file_ref("panorama")}],
                ),
                inputs={"blend": Path(ctx.blend), **world_files},
                outputs={"panorama": ctx.out_dir / e.file},
                source=Path(ctx.blend),
                label=f"probes {e.name}",
            )
            for e, position in zip(out, positions, strict=True)
        ]
        results = ctx.run_cycles(jobs, lambda f: ctx.progress(0.95 * f))
    result = results[0]
    for e in out:
        if not (ctx.out_dir / e.file).is_file():
            raise BakeError(ctx.out_dir / e.file, "Cycles wrote no probe panorama")
        # Pixels only: Cycles stamps render time and date, which would break reproducibility.
        write_exr(ctx.out_dir / e.file, read_panorama(ctx.out_dir / e.file))
    log.info("probes: %d panoramas, %dx%d", len(out), options.width, options.width // 2)
    ctx.progress(1.0)
    return replace(summary, sky_type=result["sky"]["sky_type"])
