"""runtime/shaders/cube_face.glsl against OpenGL's own cube-map lookup.

Independent computation: the driver's samplerCube. Six faces of distinct texel values are
uploaded once as a cube map and once as a 2D array; for 6,000 seeded directions (uniform on the
sphere, plus directions close to every face edge and corner) the texel the cube lookup reads
must be the one cube_face_coord picks in the array (nearest filtering, so values match exactly).
Only directions within float rounding of a texel border may differ: at most 0.2% of them. A
wrong face order, a flipped s or t, or a swapped axis misses on a sixth of the sphere or more.
"""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np

from seacabin.runtime.glsl import SHADER_DIR

N = 16
PROBE = Path(__file__).with_name("cube_face_probe.glsl")


def _directions(rng: np.random.Generator) -> np.ndarray:
    uniform = rng.normal(size=(4000, 3))
    # Near edges and corners: two or three components of nearly equal magnitude.
    signs = rng.choice([-1.0, 1.0], size=(2000, 3))
    near = signs * (1.0 + rng.uniform(-0.05, 0.05, size=(2000, 3)))
    near[:1000, rng.integers(0, 3)] *= rng.uniform(0, 1, 1000)  # edges, not only corners
    d = np.concatenate([uniform, near])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_cube_face_coord_reads_the_texel_gl_reads(gl_ctx):
    ctx = gl_ctx
    faces = np.arange(6 * N * N, dtype=np.float32).reshape(6, N, N)  # every texel distinct
    cube = ctx.texture_cube((N, N), 1, faces.tobytes(), dtype="f4")
    array = ctx.texture_array((N, N, 6), 1, faces.tobytes(), dtype="f4")
    for tex in (cube, array):
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    array.repeat_x = array.repeat_y = False
    source = "#version 450 core\n" + (SHADER_DIR / "cube_face.glsl").read_text()
    program = ctx.compute_shader(source + PROBE.read_text())
    dirs = _directions(np.random.default_rng(7))
    d4 = np.concatenate([dirs, np.zeros((len(dirs), 1))], axis=1).astype(np.float32)
    dir_buf = ctx.buffer(d4.tobytes())
    out = ctx.buffer(reserve=len(dirs) * 8)
    dir_buf.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    cube.use(0)
    array.use(1)
    program["u_cube"] = 0
    program["u_array"] = 1
    program.run((len(dirs) + 63) // 64)
    values = np.frombuffer(out.read(), np.float32).reshape(-1, 2)
    for obj in (cube, array, program, dir_buf, out):
        obj.release()
    miss = values[:, 0] != values[:, 1]
    assert miss.mean() <= 0.002, f"{miss.sum()} of {len(dirs)} directions read another texel"
    # Every face was hit (the test covers the whole sphere).
    assert len(np.unique(values[:, 0] // (N * N))) == 6
