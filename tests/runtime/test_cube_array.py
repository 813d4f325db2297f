"""runtime/cube_array.py against the cube maps it copies, through the driver's own samplers.

Independent computation: GL's samplerCube on each source cube. Three cubes of distinct random
texels and a full mip chain go into one CubeArray; for 4,096 seeded directions and levels of
detail (between mips too, so trilinear filtering across levels and faces is exercised) a
compute shader reads textureLod from every layer of the array and from the matching cube: the
values must be equal. A layer copied from the wrong cube, a level left out or a face order
changed shows as a mismatch on most directions.
"""

from __future__ import annotations

import moderngl
import numpy as np
import pytest

from seacabin.runtime.cube_array import CubeArray, set_array_sampler
from seacabin.runtime.ibl_textures import upload_cube_levels

N, LEVELS, LAYERS = 16, 5, 3

PROBE = """
#version 450 core
layout(local_size_x = 64) in;
uniform samplerCubeArray u_array;
uniform samplerCube u_cube0;
uniform samplerCube u_cube1;
uniform samplerCube u_cube2;
uniform int u_count;
layout(std430, binding = 0) readonly buffer In { vec4 dirs[]; };     // xyz, lod
layout(std430, binding = 1) writeonly buffer Out { vec4 values[]; };  // array, cube per layer
void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i >= u_count) return;
    vec3 d = dirs[i].xyz;
    float lod = dirs[i].w;
    values[6 * i + 0] = textureLod(u_array, vec4(d, 0.0), lod);
    values[6 * i + 1] = textureLod(u_cube0, d, lod);
    values[6 * i + 2] = textureLod(u_array, vec4(d, 1.0), lod);
    values[6 * i + 3] = textureLod(u_cube1, d, lod);
    values[6 * i + 4] = textureLod(u_array, vec4(d, 2.0), lod);
    values[6 * i + 5] = textureLod(u_cube2, d, lod);
}
"""


def _cube(ctx: moderngl.Context, rng: np.random.Generator) -> moderngl.TextureCube:
    """A cube of random texels at every level, uploaded as the baked cubes are (trilinear,
    seamless)."""
    levels = [rng.uniform(0, 1, (6, N >> i, N >> i, 4)).astype("f4") for i in range(LEVELS)]
    return upload_cube_levels(ctx, levels)


def test_every_layer_samples_as_its_cube(gl_ctx):
    ctx = gl_ctx
    rng = np.random.default_rng(11)
    cubes = [_cube(ctx, rng) for _ in range(LAYERS)]
    array = CubeArray(ctx, cubes, LEVELS)
    program = ctx.compute_shader(PROBE)
    count = 4096
    d = rng.normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lod = rng.uniform(0.0, LEVELS - 1.0, (count, 1))
    dirs = ctx.buffer(np.concatenate([d, lod], axis=1).astype("f4").tobytes())
    out = ctx.buffer(reserve=count * 6 * 16)
    dirs.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    array.use(4)
    set_array_sampler(program, "u_array", 4)
    for unit, cube in enumerate(cubes):
        cube.use(unit)
        program[f"u_cube{unit}"] = unit
    program["u_count"] = count
    program.run((count + 63) // 64)
    values = np.frombuffer(out.read(), np.float32).reshape(count, LAYERS, 2, 4)
    for obj in (program, dirs, out, *cubes):
        obj.release()
    array.release()
    np.testing.assert_allclose(values[:, :, 0], values[:, :, 1], atol=1e-6)
    # The layers differ from each other: each read its own cube.
    assert np.abs(values[:, 0, 0] - values[:, 1, 0]).mean() > 0.01


def test_cubes_of_another_size_are_refused(gl_ctx):
    ctx = gl_ctx
    small = ctx.texture_cube((N // 2, N // 2), 4, dtype="f4")
    large = ctx.texture_cube((N, N), 4, dtype="f4")
    with pytest.raises(ValueError, match="cube"):
        CubeArray(ctx, [large, small], 1)
    small.release()
    large.release()
