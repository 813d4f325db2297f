"""The G-buffer's packing (runtime/shaders/gbuffer_pack.glsl) and its numpy decoder
(runtime/gbuffer.py decode) against the values packed: a full-screen pass packs a Surface made
from each pixel's coordinates, by a formula numpy evaluates too, into targets of the G-buffer's
formats. Unit vectors come back within 1e-4 rad, roughness, metallic and base colour within a
unorm16 step, the lightmap within half-float rounding, the bits exactly; a zero face normal
comes back as the geometric one, as the sun shadow would take it."""

from __future__ import annotations

import moderngl
import numpy as np

from seacabin.runtime.gbuffer import LAYOUT, GBuffer, decode
from seacabin.runtime.glsl import resolve

SIZE = 64

VERTEX = """#version 450 core
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2) * 2.0 - 1.0;
    gl_Position = vec4(p, 0.0, 1.0);
}
"""

MAIN = """
layout(location = 0) out vec4 out_world_ao;
layout(location = 1) out uvec4 out_normals;
layout(location = 2) out uvec4 out_material;
void main() {
    vec2 q = floor(gl_FragCoord.xy);
    Surface s;
    s.world = vec3(q, -q.x) * 0.25;
    s.ao = q.y / 63.0;
    s.N = normalize(vec3(sin(0.37 * q.x), cos(0.29 * q.y), sin(0.37 * q.x + 0.29 * q.y) - 0.2));
    s.Ng = normalize(vec3(cos(0.11 * q.y) - 0.3, sin(0.53 * q.x), cos(0.2 * q.x)));
    s.face = mod(q.x, 5.0) == 0.0 ? vec3(0.0) : vec3(q.y - 30.0, 0.01 * q.x, 3.0);
    s.roughness = q.x / 63.0;
    s.metallic = q.y / 63.0;
    s.base = vec3(q.x / 63.0, q.y / 63.0, fract(q.x * q.y / 97.0));
    s.lightmap = vec3(3.7 * q.x, 0.013 * q.y, 100.0 / (1.0 + q.x));
    s.lamp_mask = (int(q.x) * 7 + int(q.y)) & 0xFF;
    s.has_lightmap = ((int(q.x) ^ int(q.y)) & 1) == 1;
    out_world_ao = vec4(s.world, s.ao);
    out_normals = pack_normals(s);
    out_material = pack_material(s, (int(q.x) + int(q.y)) & 7);
}
"""


def _expected() -> dict[str, np.ndarray]:
    y, x = np.mgrid[0:SIZE, 0:SIZE].astype(np.float64)  # rows bottom first, as GL reads
    unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    N = unit(np.stack([np.sin(0.37 * x), np.cos(0.29 * y), np.sin(0.37 * x + 0.29 * y) - 0.2], -1))
    Ng = unit(np.stack([np.cos(0.11 * y) - 0.3, np.sin(0.53 * x), np.cos(0.2 * x)], -1))
    face = unit(np.stack([y - 30.0, 0.01 * x, np.full_like(x, 3.0)], -1))
    face[x % 5 == 0] = Ng[x % 5 == 0]
    xi, yi = x.astype(int), y.astype(int)
    return {
        "world": np.stack([x, y, -x], -1) * 0.25,
        "ao": y / 63.0,
        "N": N,
        "Ng": Ng,
        "face": face,
        "roughness": x / 63.0,
        "metallic": y / 63.0,
        "base": np.stack([x / 63.0, y / 63.0, np.mod(x * y / 97.0, 1.0)], -1),
        "lightmap": np.stack([3.7 * x, 0.013 * y, 100.0 / (1.0 + x)], -1),
        "lamp_mask": (xi * 7 + yi) & 0xFF,
        "light_class": (xi + yi) & 7,
        "lightmapped": ((xi ^ yi) & 1) == 1,
    }


def test_packed_surfaces_decode_to_what_was_packed(gl_ctx):
    ctx = gl_ctx
    fragment = resolve("gbuffer_pack.glsl", "FRAGMENT", {"LAMP_COUNT": 1}) + MAIN
    program = ctx.program(vertex_shader=VERTEX, fragment_shader=fragment)
    textures = [ctx.texture((SIZE, SIZE), 4, dtype=dtype) for _, dtype in LAYOUT]
    fbo = ctx.framebuffer(color_attachments=textures)
    vao = ctx.vertex_array(program, [])
    fbo.use()
    ctx.viewport = (0, 0, SIZE, SIZE)
    vao.render(moderngl.TRIANGLES, vertices=3)
    got = decode(GBuffer(fbo, textures, fbo))
    for obj in (vao, program, fbo, *textures):
        obj.release()
    want = _expected()
    for key in ("N", "Ng", "face"):
        cos = np.clip(np.sum(got[key] * want[key], -1), -1.0, 1.0)
        assert np.arccos(cos).max() < 1e-4, key
    for key in ("roughness", "metallic", "base"):
        assert np.abs(got[key] - want[key]).max() <= 0.6 / 65535 + 1e-6, key
    assert np.all(np.abs(got["lightmap"] - want["lightmap"]) <= 2.0**-11 * want["lightmap"] + 1e-7)
    assert np.allclose(got["world"], want["world"]) and np.allclose(got["ao"], want["ao"])
    for key in ("lamp_mask", "light_class", "lightmapped"):
        assert np.array_equal(got[key], want[key]), key
