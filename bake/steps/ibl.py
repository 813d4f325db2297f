"""Step `ibl`: the Cycles panoramas (steps sky and probes) turned into what IBL samples.

For the sky and for each probe: an HDR cube map with its box-filtered mip chain, the
GGX-prefiltered specular cube (mip m = perceptual roughness m/(levels-1)), the 32^2 irradiance
cube and the SH9 coefficients (bake.ibl.ibl_set.write_ibl_set, the same code as the standalone
`seacabin-bake env`). The skybox cube comes from the sky panorama that shows the sun disc; the
IBL ones never hold it (light is counted once).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from seacabin.runtime.contract import IblData, IblEnvironment, IblProbe, IblSky, ProbesData, SkyData

from ..formats.ktx2 import write_ktx2
from ..ibl import cubemap, ibl_set
from ..ibl.cubemap import read_panorama
from ..pipeline import StepContext

NAME = "ibl"
DEPENDS: tuple[str, ...] = ("sky", "probes")
READS_BLEND = False


@dataclass(frozen=True)
class Options:
    size: int = ibl_set.EnvOptions.size  # cube face size of the sky and probe cubes
    samples: int = ibl_set.EnvOptions.samples  # importance samples per sampled specular texel


PROFILES = {"preview": Options(size=128, samples=256), "final": Options()}


def _env(gl, pano_path: Path, out_dir: Path, options: Options, progress) -> IblEnvironment:
    faces = cubemap.equirect_to_cube(read_panorama(pano_path), options.size)
    env = ibl_set.EnvOptions(size=options.size, samples=options.samples)
    summary = ibl_set.write_ibl_set(gl, faces, out_dir, env, progress)
    rel = out_dir.name
    return IblEnvironment(
        files=tuple(f"ibl/{rel}/{f}" for f in summary["files"]),
        size=summary["size"],
        specular_levels=summary["specular_levels"],
        samples=summary["samples"],
        sh9_irradiance=tuple(tuple(c) for c in summary["sh9_irradiance"]),
    )


def run(ctx: StepContext, options: Options) -> IblData:
    from seacabin.runtime.gl import create_headless_context

    sky_result = ctx.deps["sky"]
    sky_data = sky_result.read(SkyData)
    probes = ctx.deps["probes"].read(ProbesData).probes
    gl = create_headless_context()
    out = ctx.out_dir / "ibl"
    total = 1 + len(probes)
    try:
        sky_env = _env(gl, sky_result.path(sky_data.file), out / "sky", options, ctx.progress)
        display = None
        if sky_data.display_file:
            faces = cubemap.equirect_to_cube(
                read_panorama(sky_result.path(sky_data.display_file)), options.size
            )
            write_ktx2(out / "sky" / "display.ktx2", ibl_set.half_rgba([faces]))
            display = "ibl/sky/display.ktx2"
        sky = IblSky(**vars(sky_env), horizon_radiance=sky_data.horizon_radiance, display=display)
        envs = []
        for i, probe in enumerate(probes):
            progress = lambda f, i=i: ctx.progress((i + 1 + f) / total)  # noqa: E731
            name = Path(probe.file).stem  # probe_<safe name>
            env = _env(gl, ctx.deps["probes"].path(probe.file), out / name, options, progress)
            envs.append(
                IblProbe(**vars(env), name=probe.name, position=probe.position, box=probe.box)
            )
    finally:
        gl.release()
    return IblData(sky=sky, probes=tuple(envs))
