"""Every mip of every cube map the runtime uploads, read back from GL face by face and level
by level (glGetTextureSubImage), equals what the KTX2 file holds, bit for bit.

The files are written in the test from seeded random data (different on every face and level,
so a level left out, a face in the wrong slot or a level uploaded twice all show), for the
formats the bake writes; and a baked set with a sky, its display cube, two probes and the LUT
goes through load_lighting, so the cubes it hands the shaders are the ones checked, the
cube-map array of the probes and the sky (runtime/cube_array.py) among them; a probe of
another size than the sky is refused with the file named.
"""

from __future__ import annotations

import ctypes
import hashlib
import json

import moderngl
import numpy as np
import pytest

from seacabin.bake.formats.ktx2 import write_ktx2
from seacabin.runtime.bakeset import BakedSet, BakedSetError
from seacabin.runtime.contract import Box, BrdfLutData, IblData, IblProbe, IblSky, encode
from seacabin.runtime.environment import SKY_LAYER, load_lighting
from seacabin.runtime.gl_raw import gl_function
from seacabin.runtime.ibl_textures import load_cubemap

_U, _I = ctypes.c_uint, ctypes.c_int
GL_FORMAT = {2: 0x8227, 3: 0x1907, 4: 0x1908}  # GL_RG, GL_RGB, GL_RGBA
GL_TYPE = {np.dtype("float16"): 0x140B, np.dtype("float32"): 0x1406}


def random_levels(seed: int, size: int, count: int, channels: int, dtype) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [
        rng.uniform(-4.0, 60.0, (6, size >> m, size >> m, channels)).astype(dtype)
        for m in range(count)
    ]


def read_back(ctx: moderngl.Context, tex, level: int, face: int, size: int, channels: int, dtype):
    """One face of one level of a cube texture, as GL holds it."""
    get = gl_function(
        ctx,
        "glGetTextureSubImage",
        [_U, _I, _I, _I, _I, _I, _I, _I, _U, _U, _I, ctypes.c_void_p],
    )
    pixel_store = gl_function(ctx, "glPixelStorei", [_U, _I])
    bind_buffer = gl_function(ctx, "glBindBuffer", [_U, _U])
    bind_buffer(0x88EB, 0)  # GL_PIXEL_PACK_BUFFER: into client memory
    pixel_store(0x0D05, 1)  # GL_PACK_ALIGNMENT
    out = np.full((size, size, channels), np.nan, dtype)
    get(
        tex.glo,
        level,
        0,
        0,
        face,
        size,
        size,
        1,
        GL_FORMAT[channels],
        GL_TYPE[out.dtype],
        out.nbytes,
        out.ctypes.data,
    )
    return out


def level_count(ctx: moderngl.Context, tex) -> int:
    """Levels the texture samples from: GL_TEXTURE_MAX_LEVEL + 1 (base level 0)."""
    get = gl_function(ctx, "glGetTextureParameteriv", [_U, _U, ctypes.POINTER(_I)])
    value = _I(-1)
    get(tex.glo, 0x813D, ctypes.byref(value))  # GL_TEXTURE_MAX_LEVEL
    return value.value + 1


def assert_cube_matches(ctx, tex, levels: list[np.ndarray], what: str) -> None:
    channels = levels[0].shape[3]
    assert level_count(ctx, tex) == len(levels), f"{what}: mip count"
    for m, data in enumerate(levels):
        for face in range(6):
            got = read_back(ctx, tex, m, face, data.shape[1], channels, data.dtype)
            assert np.array_equal(got, data[face]), f"{what}: level {m} face {face} differs"
    assert ctx.error == "GL_NO_ERROR"


@pytest.mark.parametrize(
    "size, count, channels, dtype",
    [(32, 6, 4, np.float16), (16, 5, 3, np.float32), (8, 1, 4, np.float16), (16, 3, 2, np.float16)],
)
def test_every_level_and_face_uploaded(gl_ctx, tmp_path, size, count, channels, dtype):
    levels = random_levels(size * 10 + count, size, count, channels, dtype)
    path = tmp_path / "cube.ktx2"
    write_ktx2(path, levels)
    tex = load_cubemap(gl_ctx, path)
    try:
        assert_cube_matches(gl_ctx, tex, levels, path.name)
    finally:
        tex.release()


def _write_set(root, probe_b: tuple[int, int]) -> dict[str, list[np.ndarray]]:
    """A baked set's ibl and brdf_lut steps: a sky of 32² and 6 levels with a display cube of
    its own size, probe_a like the sky, probe_b of (size, levels)."""
    cubes = {
        "ibl/sky/specular.ktx2": random_levels(1, 32, 6, 4, np.float16),
        "ibl/sky/display.ktx2": random_levels(2, 16, 5, 4, np.float16),
        "ibl/probe_a/specular.ktx2": random_levels(3, 32, 6, 4, np.float16),
        "ibl/probe_b/specular.ktx2": random_levels(4, *probe_b, 4, np.float16),
    }
    lut = np.random.default_rng(5).uniform(0, 1, (1, 16, 16, 2)).astype(np.float16)
    files = {}
    for rel, levels in {**cubes, "ibl/brdf_lut.ktx2": [lut]}.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        write_ktx2(root / rel, levels)
        files[rel] = hashlib.sha256((root / rel).read_bytes()).hexdigest()
    sh = ((0.0, 0.0, 0.0),) * 9

    def env(name: str, size: int, n: int) -> dict:
        return dict(
            files=(f"ibl/{name}/specular.ktx2",),
            size=size,
            specular_levels=n,
            samples=1,
            sh9_irradiance=sh,
        )

    box = Box((-1.0, 0.0, -1.0), (1.0, 2.0, 1.0))
    probes = tuple(
        IblProbe(**env(name, size, n), name=name, position=(0.0, 1.0, 0.0), box=box)
        for name, size, n in (("probe_a", 32, 6), ("probe_b", *probe_b))
    )
    sky = IblSky(**env("sky", 32, 6), display="ibl/sky/display.ktx2")
    lut_data = BrdfLutData(BrdfLutData.FILE, 16, "R16G16_SFLOAT", "N.V", "roughness", "A", "B")
    steps = {
        "ibl": {"data": encode(IblData(sky, probes))},
        "brdf_lut": {"data": encode(lut_data)},
    }
    manifest = {"schema_version": 1, "files": files, "steps": steps}
    (root / "manifest.json").write_text(json.dumps(manifest))
    cubes["ibl/brdf_lut.ktx2"] = [lut]
    return cubes


def test_every_cube_the_environment_loads(gl_ctx, tmp_path):
    root = tmp_path / "set"
    cubes = _write_set(root, probe_b=(32, 6))
    lut = cubes.pop("ibl/brdf_lut.ktx2")[0]
    lighting = load_lighting(gl_ctx, BakedSet(root))
    uploaded = {
        "ibl/sky/specular.ktx2": lighting.sky.specular,
        "ibl/sky/display.ktx2": lighting.skybox,
        "ibl/probe_a/specular.ktx2": lighting.probes[0].specular,
        "ibl/probe_b/specular.ktx2": lighting.probes[1].specular,
    }
    for rel, tex in uploaded.items():
        assert_cube_matches(gl_ctx, tex, cubes[rel], rel)
    # The PBR pass's array: the probes in their slots, then the sky, every level and face.
    layers = ("probe_a", "probe_b", "sky")
    assert lighting.specular.layers == len(layers) and SKY_LAYER == layers.index("sky")
    for layer, name in enumerate(layers):
        for m, data in enumerate(cubes[f"ibl/{name}/specular.ktx2"]):
            for face in range(6):
                got = read_back(
                    gl_ctx, lighting.specular, m, 6 * layer + face, data.shape[1], 4, data.dtype
                )
                assert np.array_equal(got, data[face]), f"array layer {name}: level {m} {face}"
    assert np.array_equal(np.frombuffer(lighting.lut.read(), np.float16).reshape(16, 16, 2), lut[0])
    for tex in (*uploaded.values(), lighting.lut):
        tex.release()
    lighting.specular.release()


def test_a_probe_unlike_the_sky_is_refused(gl_ctx, tmp_path):
    root = tmp_path / "set"
    _write_set(root, probe_b=(16, 5))
    with pytest.raises(BakedSetError, match="probe_b/specular.ktx2.*16, 4, 'f2', 5"):
        load_lighting(gl_ctx, BakedSet(root))
