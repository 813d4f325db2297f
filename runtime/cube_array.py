"""Cube maps of one size copied into a cube-map array texture (GL_TEXTURE_CUBE_MAP_ARRAY).

Why an array: pbr_lighting.glsl reads the probes' and the sky's prefiltered light from one
sampler, a layer each, in a loop that ends after the last layer a pixel weighs. Three
samplerCube lookups behind `if`s cost a software rasterizer all three everywhere (it runs both
sides of a branch), the loop only the ones some pixel of its 8-pixel vector needs: inside the
room probe's box, one (frames 20-50 ms faster on llvmpipe, identical pixels: the README's
"Performance on a CPU").

Hand-written because moderngl 5.13 has no cube-map arrays: the texture is made and filled
through the context's own GL entry points (runtime/gl_raw.py), the cubes' levels copied on the
GPU with glCopyImageSubData (GL 4.3), and the sampler uniform set with glProgramUniform1i,
since moderngl does not know the sampler type.
"""

from __future__ import annotations

import ctypes

import moderngl

from .gl_raw import gl_function

GL_TEXTURE_CUBE_MAP = 0x8513
GL_TEXTURE_CUBE_MAP_ARRAY = 0x9009
GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER = 0x2801, 0x2800
GL_LINEAR, GL_LINEAR_MIPMAP_LINEAR = 0x2601, 0x2703
# moderngl (dtype, components) -> the sized internal format it allocates; the array must match
# for glCopyImageSubData.
_INTERNAL = {
    ("f2", 3): 0x881B,  # GL_RGB16F
    ("f2", 4): 0x881A,  # GL_RGBA16F
    ("f4", 3): 0x8815,  # GL_RGB32F
    ("f4", 4): 0x8814,  # GL_RGBA32F
}

_u, _i = ctypes.c_uint, ctypes.c_int


class CubeArray:
    """Layer i holds cubes[i], every level of it; trilinear, seamless (as the cubes are)."""

    def __init__(self, ctx: moderngl.Context, cubes: list[moderngl.TextureCube], levels: int):
        first = cubes[0]
        for cube in cubes[1:]:
            if (cube.size, cube.components, cube.dtype) != (
                first.size,
                first.components,
                first.dtype,
            ):
                raise ValueError(
                    f"cube {cube.size} x {cube.components} {cube.dtype} in an array of "
                    f"{first.size} x {first.components} {first.dtype}"
                )
        internal = _INTERNAL.get((first.dtype, first.components))
        if internal is None:
            raise ValueError(f"no cube-map array of {first.components} x {first.dtype}")
        self.layers = len(cubes)
        gen = gl_function(ctx, "glCreateTextures", (_u, _i, ctypes.POINTER(_u)))
        storage = gl_function(ctx, "glTextureStorage3D", (_u, _i, _u, _i, _i, _i))
        parameter = gl_function(ctx, "glTextureParameteri", (_u, _u, _i))
        copy = gl_function(
            ctx, "glCopyImageSubData", (_u, _u, _i, _i, _i, _i, _u, _u, _i, _i, _i, _i, _i, _i, _i)
        )
        self._bind = gl_function(ctx, "glBindTextureUnit", (_u, _u))
        self._delete = gl_function(ctx, "glDeleteTextures", (_i, ctypes.POINTER(_u)))
        name = _u()
        gen(GL_TEXTURE_CUBE_MAP_ARRAY, 1, ctypes.byref(name))
        self.glo = name.value
        size = first.size[0]
        storage(self.glo, levels, internal, size, size, 6 * len(cubes))
        for layer, cube in enumerate(cubes):
            for level in range(levels):
                s = max(size >> level, 1)
                source = (cube.glo, GL_TEXTURE_CUBE_MAP, level, 0, 0, 0)
                target = (self.glo, GL_TEXTURE_CUBE_MAP_ARRAY, level, 0, 0, 6 * layer)
                copy(*source, *target, s, s, 6)  # all six faces of the level
        parameter(self.glo, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR)
        parameter(self.glo, GL_TEXTURE_MAG_FILTER, GL_LINEAR)
        err = ctx.error
        if err != "GL_NO_ERROR":
            self.release()
            raise RuntimeError(f"OpenGL error {err} filling a cube-map array")

    def use(self, unit: int) -> None:
        self._bind(unit, self.glo)

    def release(self) -> None:
        if self.glo:
            self._delete(1, ctypes.byref(_u(self.glo)))
            self.glo = 0


def set_array_sampler(program: moderngl.Program, name: str, unit: int) -> None:
    """Point `program`'s samplerCubeArray uniform `name` at texture unit `unit` (moderngl does
    not know the type: it would write the wrong size)."""
    ctx = program.ctx
    location = gl_function(ctx, "glGetUniformLocation", (_u, ctypes.c_char_p), _i)
    set_int = gl_function(ctx, "glProgramUniform1i", (_u, _i, _i))
    at = location(program.glo, name.encode())
    if at >= 0:  # the compiler drops what a build does not use
        set_int(program.glo, at, unit)
