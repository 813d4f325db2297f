"""lamp_shadow.glsl's early-outs (the cube bounds, runtime/lamp_shadows.py) give the very
visibility the taps give: lamp_visibility run on the GPU for 65,536 receivers with the bounds
on must equal, exactly, the same call with them off, which always takes every tap.

Independent computation: the shader's own taps, without the bounds. The lamp is a small
sphere in a lampshade, as the cabin's bedside lamp is: a band around it at 0.12 m from 40 degrees
below to 40 degrees above its equator, open above and below, in a room (a 4 m box) with a
stool-sized blocker under it. Receivers lie on the room's walls, floor and ceiling, many of
them near the shade's rims, where the penumbra is: so an early-out that calls the umbra too
soon, or that misses one of its conditions, darkens receivers the taps light a little. And
for the comparison to test the early-outs at all, most receivers behind the shade must be
dark and some near the rims partly lit.
"""

from __future__ import annotations

import moderngl
import numpy as np

from seacabin.runtime import lamp_shadows
from seacabin.runtime.glsl import resolve
from seacabin.runtime.lamp_shadows import (
    BOUNDS_SIZE,
    BOUNDS_TILE,
    LampShadows,
    bind_lamp_shadows,
    cube_bounds,
)

N = 512  # cube texels a side, as the cabin's
SIDE = 256  # receivers: SIDE x SIDE
RADIUS = 0.03  # the lamp's, metres
SHADE = 0.12  # metres from the lamp
RIM = np.radians(40.0)  # the shade's rims, above and below the lamp's equator
ROOM = 2.0  # half-size of the room, metres

HARNESS = """
uniform sampler2D u_world;
uniform sampler2D u_normal;
uniform vec3 u_lamp;
uniform int u_index;  // a uniform, not 0: the compiler would cut the lamp arrays to one
out vec4 out_visibility;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 world = texelFetch(u_world, p, 0).xyz;
    vec3 Ng = texelFetch(u_normal, p, 0).xyz;
    out_visibility = vec4(lamp_visibility(u_index, u_lamp, world, Ng));
}
"""


def _room_distance(d: np.ndarray) -> np.ndarray:
    """Distance from the lamp (at the origin) to the room box along unit directions d."""
    return ROOM / np.max(np.abs(d), axis=-1)


def _stool_distance(d: np.ndarray) -> np.ndarray:
    """Distance to a sphere of 0.25 m at 0.8 m below the lamp, inf where missed."""
    centre, r = np.array([0.0, -0.8, 0.0]), 0.25
    b = d @ centre
    disc = b * b - (centre @ centre - r * r)
    t = b - np.sqrt(np.maximum(disc, 0.0))
    return np.where((disc >= 0.0) & (t > 0.0), t, np.inf)  # ahead of the lamp only


def _distance(d: np.ndarray) -> np.ndarray:
    elevation = np.arcsin(np.clip(d[..., 1], -1.0, 1.0))
    scene = np.minimum(_room_distance(d), _stool_distance(d))
    return np.where(np.abs(elevation) <= RIM, SHADE, scene)


def _cube() -> np.ndarray:
    """(6, N, N) float32 distances at texel centres, rows in OpenGL order (t = 0 first)."""
    centres = (np.arange(N) + 0.5) / N
    t, s = np.meshgrid(centres, centres, indexing="ij")
    return _distance(lamp_shadows._face_directions(s, t)).astype(np.float32)


def _receivers(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """World points on the room's surfaces and their inward normals, (SIDE², 3) each: half
    uniform in direction, half within 0.3 rad of a rim."""
    count = SIDE * SIDE
    d = rng.normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    near = count // 2
    azimuth = rng.uniform(0.0, 2.0 * np.pi, near)
    elevation = rng.choice([-RIM, RIM], near) + rng.uniform(-0.3, 0.3, near)
    ring = np.cos(elevation)
    d[:near] = np.stack([ring * np.cos(azimuth), np.sin(elevation), ring * np.sin(azimuth)], 1)
    world = d * _room_distance(d)[:, None]
    axis = np.argmax(np.abs(world), axis=1)
    normal = np.zeros_like(world)
    normal[np.arange(count), axis] = -np.sign(world[np.arange(count), axis])
    return world.astype(np.float32), normal.astype(np.float32)


def _texture(ctx: moderngl.Context, values: np.ndarray) -> moderngl.Texture:
    rgba = np.concatenate([values, np.zeros((len(values), 1), np.float32)], axis=1)
    texture = ctx.texture((SIDE, SIDE), 4, rgba.tobytes(), dtype="f4")
    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return texture


def test_early_outs_equal_the_taps(gl_ctx):
    ctx = gl_ctx
    cube = _cube()
    shadows = LampShadows(
        faces=lamp_shadows._faces(ctx, cube),
        layer=[0] + [-1] * (lamp_shadows.MAX_LAMPS - 1),
        radius=[RADIUS] + [0.0] * (lamp_shadows.MAX_LAMPS - 1),
        texel_angle=2.0 / N,
        bounds=lamp_shadows._faces(ctx, cube_bounds(cube, BOUNDS_SIZE, BOUNDS_TILE)),
    )
    vertex = resolve("pbr_deferred.glsl", "VERTEX")  # the deferred pass's full-screen triangle
    program = ctx.program(
        vertex_shader=vertex, fragment_shader=resolve("lamp_shadow.glsl", "FRAGMENT") + HARNESS
    )
    world, normal = _receivers(np.random.default_rng(5))
    textures = [_texture(ctx, world), _texture(ctx, normal)]
    names = ("u_world", "u_normal")
    for unit, (texture, name) in enumerate(zip(textures, names, strict=True), start=1):
        texture.use(unit)
        program[name] = unit
    program["u_lamp"] = (0.0, 0.0, 0.0)
    program["u_index"] = 0
    target = ctx.texture((SIDE, SIDE), 1, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[target])
    vao = ctx.vertex_array(program, [])
    results = []
    for fast in (False, True):
        bind_lamp_shadows(program, shadows, True, fast_paths=fast)
        fbo.use()
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        fbo.clear()
        vao.render(moderngl.TRIANGLES, vertices=3)
        results.append(np.frombuffer(target.read(), np.float32).copy())
    for obj in (vao, fbo, target, program, *textures):
        obj.release()
    shadows.release()
    taps, early = results
    elevation = np.arcsin(world[:, 1] / np.linalg.norm(world, axis=1))
    behind = np.abs(elevation) < RIM - 0.3
    # The scene tests what it should: the shade's umbra dark, some penumbra near its rims.
    assert np.mean(taps[behind] == 0.0) > 0.95
    assert np.sum((taps > 0.0) & (taps < 1.0)) > 1000
    differ = np.flatnonzero(taps != early)
    assert len(differ) == 0, (
        f"{len(differ)} of {len(taps)} receivers differ, e.g. taps {taps[differ[:5]]} vs "
        f"early-outs {early[differ[:5]]} at elevations {np.degrees(elevation[differ[:5]])}"
    )
