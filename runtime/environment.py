"""The baked lighting environment on the GPU: sky and probe cubes, SH9, the BRDF LUT.

Reads the `ibl` and `brdf_lut` steps of the baked set (bake/steps/ibl.py, brdf_lut.py). Probes
are looked up with box projection inside their influence box; elsewhere the sky is used. The
PBR pass reads every prefiltered cube from one cube-map array (runtime/cube_array.py): the
probes' in their slots, then the sky's; the bake makes them all one size.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from .bakeset import BakedSet, BakedSetError
from .contract import BrdfLutData, IblData, IblEnvironment, IblProbe
from .cube_array import CubeArray
from .ibl_textures import KTX2Error, load_cubemap, load_lut

MAX_PROBES = 2  # the shader's probe slots (the cabin has a room and a terrace probe)
SKY_LAYER = MAX_PROBES  # the sky's layer of Lighting.specular; slots without a probe repeat it


@dataclass
class Environment:
    specular: moderngl.TextureCube
    levels: int
    sh9: np.ndarray  # (9, 3) irradiance coefficients, E/pi convention
    position: np.ndarray | None = None  # probes only
    box_min: np.ndarray | None = None
    box_max: np.ndarray | None = None


@dataclass
class Lighting:
    sky: Environment
    probes: list[Environment]
    lut: moderngl.Texture
    skybox: moderngl.TextureCube
    horizon_radiance: np.ndarray | None
    specular: CubeArray  # layers: the probes' prefiltered cubes, then the sky's (SKY_LAYER)


def _cube(ctx, bakeset: BakedSet, rel: str) -> moderngl.TextureCube:
    path = bakeset.path(rel)
    try:
        return load_cubemap(ctx, path)
    except KTX2Error as exc:
        raise BakedSetError(exc.path, exc.problem) from None


def _file(bakeset: BakedSet, env: IblEnvironment, name: str) -> str:
    for rel in env.files:
        if rel.rsplit("/", 1)[-1] == name:
            return rel
    raise BakedSetError(bakeset.root / "manifest.json", f"steps.ibl.data: no {name} in {env.files}")


def _environment(ctx, bakeset: BakedSet, data: IblEnvironment) -> Environment:
    sh = np.asarray(data.sh9_irradiance, np.float32)
    if sh.shape != (9, 3):
        raise BakedSetError(bakeset.path(_file(bakeset, data, "sh9.json")), "SH9 is not 9 RGB")
    specular = _cube(ctx, bakeset, _file(bakeset, data, "specular.ktx2"))
    env = Environment(specular, data.specular_levels, sh)
    if isinstance(data, IblProbe):
        env.position = np.asarray(data.position, np.float32)
        env.box_min = np.asarray(data.box.min, np.float32)
        env.box_max = np.asarray(data.box.max, np.float32)
    return env


def _layout(env: Environment) -> tuple:
    cube = env.specular
    return (cube.size[0], cube.components, cube.dtype, env.levels)


def load_lighting(ctx: moderngl.Context, bakeset: BakedSet) -> Lighting | None:
    """The IBL resources, or None when the set was baked without the ibl step."""
    if not (bakeset.has_step(IblData.STEP) and bakeset.has_step(BrdfLutData.STEP)):
        return None
    data = bakeset.read(IblData)
    sky = _environment(ctx, bakeset, data.sky)
    probes = [_environment(ctx, bakeset, p) for p in data.probes]
    lut_path = bakeset.path(bakeset.read(BrdfLutData).file)
    try:
        lut = load_lut(ctx, lut_path)
    except KTX2Error as exc:
        raise BakedSetError(exc.path, exc.problem) from None
    display = data.sky.display
    skybox = _cube(ctx, bakeset, display) if display else sky.specular
    horizon = data.sky.horizon_radiance
    probes = probes[:MAX_PROBES]
    for env, probe in zip(probes, data.probes, strict=False):
        if _layout(env) != _layout(sky):
            raise BakedSetError(
                bakeset.path(_file(bakeset, probe, "specular.ktx2")),
                f"specular cube is {_layout(env)}, the sky's {_layout(sky)} (size, channels, "
                "type, levels): one set bakes them alike",
            )
    slots = [env.specular for env in probes] + [sky.specular] * (MAX_PROBES - len(probes))
    specular = CubeArray(ctx, [*slots, sky.specular], sky.levels)
    horizon_radiance = np.asarray(horizon) if horizon else None
    return Lighting(sky, probes, lut, skybox, horizon_radiance, specular)
