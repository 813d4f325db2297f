"""Distance cubes of the static lamps, for their shadows (step `shadow`).

A lamp is static like the sun, so its visibility is baked once: six 90-degree faces around the
lamp, each an R32F image of the radial distance from the lamp to the nearest caster (metres;
`EMPTY` where no surface is). Faces follow the OpenGL cube-map convention (+X, -X, +Y, -Y, +Z,
-Z, the view of each face the one OpenGL's cube lookup implies: up is -Y for the side faces, +Z
for +Y and -Z for -Y), and each face's rows are stored in framebuffer order (row 0 is t = 0),
so uploading the rows as they are reproduces what rendering into the cube would have left.
A point lamp and a spot lamp get the same cube: one lookup path in the shader, and a spot's
cone may be wider than one face (the cabin's pendant opens 130 degrees).

The file is one EXR per lamp, the six faces stacked top to bottom in that order (height 6N),
channel "Z"; rows of the file are the faces' rows as stored, without any flip.
"""

from __future__ import annotations

import moderngl
import numpy as np

from seacabin.runtime.gl import check_gl_error, create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.gltf_model import Model
from seacabin.runtime.mathutil import gl_bytes, look_at, perspective

EMPTY = 1.0e4  # metres: "no caster in this direction"
NEAR = 0.002  # metres; a lamp's own bulb may be a few millimetres away
FAR = 200.0
# (direction, up) of each face in the OpenGL cube-map convention.
FACES = (
    ((1, 0, 0), (0, -1, 0)),
    ((-1, 0, 0), (0, -1, 0)),
    ((0, 1, 0), (0, 0, 1)),
    ((0, -1, 0), (0, 0, -1)),
    ((0, 0, 1), (0, -1, 0)),
    ((0, 0, -1), (0, -1, 0)),
)


def face_view_proj(position, face: int) -> np.ndarray:
    direction, up = FACES[face]
    eye = np.asarray(position, np.float64)
    return perspective(np.pi / 2, 1.0, NEAR, FAR) @ look_at(eye, eye + direction, up)


def caster_triangles(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """Positions and indices of every opaque or masked primitive (BLEND lets light through)."""
    casters = [p for p in model.primitives if model.materials[p.material].alpha_mode != "BLEND"]
    if not casters:
        return np.zeros((0, 3), "f4"), np.zeros(0, "u4")
    positions = np.concatenate([p.positions for p in casters]).astype("f4")
    offsets = np.cumsum([0] + [len(p.positions) for p in casters[:-1]])
    indices = np.concatenate([p.indices + o for p, o in zip(casters, offsets, strict=True)])
    return positions, indices.astype("u4")


def render_cubes(model: Model, positions: list, size: int, radius: float) -> list[np.ndarray]:
    """One (6 * size, size) float32 array of radial distances per lamp position; surfaces
    within `radius` of a lamp (inside its emitting sphere) do not cast."""
    verts, indices = caster_triangles(model)
    if len(indices) == 0:
        return [np.full((6 * size, size), EMPTY, np.float32) for _ in positions]
    ctx = create_headless_context()
    cubes = []
    try:
        program = ProgramCache(ctx).program("lamp_depth.glsl", "lamp_depth.glsl")
        color = ctx.texture((size, size), 1, dtype="f4")
        depth = ctx.depth_renderbuffer((size, size))
        fbo = ctx.framebuffer([color], depth)
        vao = ctx.vertex_array(
            program, [(ctx.buffer(verts.tobytes()), "3f", "in_position")], ctx.buffer(indices)
        )
        fbo.use()
        ctx.viewport = (0, 0, size, size)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)  # both faces cast: a shade is one open surface
        for position in positions:
            program["u_lamp_pos"] = tuple(float(v) for v in position)
            program["u_lamp_radius"] = float(radius)
            faces = []
            for face in range(6):
                program["u_view_proj"].write(gl_bytes(face_view_proj(position, face)))
                fbo.clear(EMPTY, EMPTY, EMPTY, EMPTY, depth=1.0)
                vao.render(moderngl.TRIANGLES)
                faces.append(np.frombuffer(color.read(), np.float32).reshape(size, size))
            check_gl_error(ctx, "lamp distance cube")
            cubes.append(np.concatenate(faces).copy())
    finally:
        ctx.release()
    return cubes
