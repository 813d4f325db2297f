"""Texture orientation: glTF puts uv (0, 0) at the image's top-left corner (glTF 2.0, 3.8.4.1),
so sampling a loaded texture at uv must return the image pixel at (u * width, v * height)
counted from the top-left. Checked by sampling in a shader at the four corner texels."""

from __future__ import annotations

import moderngl
import numpy as np
from PIL import Image

from seacabin.runtime.gltf_model import TextureRef
from seacabin.runtime.scene import load_texture

SAMPLE = """
#version 450 core
layout(local_size_x = 4) in;
uniform sampler2D tex;
layout(std430, binding = 0) buffer Out { vec4 result[]; };
const vec2 UV[4] = vec2[](vec2(0.25, 0.25), vec2(0.75, 0.25), vec2(0.25, 0.75), vec2(0.75, 0.75));
void main() { result[gl_LocalInvocationID.x] = textureLod(tex, UV[gl_LocalInvocationID.x], 0); }
"""


def test_uv_origin_is_the_top_left_of_the_image(gl_ctx, tmp_path):
    image = np.zeros((2, 2, 4), np.uint8)
    image[..., 3] = 255
    image[0, 0, 0] = 255  # top-left red
    image[0, 1, 1] = 255  # top-right green
    image[1, 0, 2] = 255  # bottom-left blue
    image[1, 1] = 255  # bottom-right white
    path = tmp_path / "corners.png"
    Image.fromarray(image, "RGBA").save(path)
    tex = load_texture(gl_ctx, TextureRef(path, srgb=False))
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    program = gl_ctx.compute_shader(SAMPLE)
    out = gl_ctx.buffer(reserve=4 * 16)
    out.bind_to_storage_buffer(0)
    tex.use(0)
    program["tex"] = 0
    program.run(1)
    got = np.frombuffer(out.read(), np.float32).reshape(4, 4)[:, :3]
    want = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], np.float32)
    np.testing.assert_allclose(got, want, atol=1e-3)
