"""OpenGL context creation and error checks shared by the viewer, the bake and the tests."""

from __future__ import annotations

import moderngl

GL_VERSION = 450  # compute shaders (prefilter, FFT) need 4.3+; llvmpipe offers 4.5 core


def create_headless_context(require: int = GL_VERSION) -> moderngl.Context:
    """A standalone context through EGL: works with no display (Mesa llvmpipe on CPU)."""
    return moderngl.create_standalone_context(backend="egl", require=require)


_SOFTWARE_RASTERIZERS = ("llvmpipe", "softpipe", "swrast", "swiftshader")


def is_software_rasterizer(ctx: moderngl.Context) -> bool:
    """True on CPU rasterizers (Mesa llvmpipe/softpipe/swrast, SwiftShader): there some GPU
    features (anisotropic filtering, timer queries) cost or mean something else."""
    renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
    return any(name in renderer for name in _SOFTWARE_RASTERIZERS)


def check_gl_error(ctx: moderngl.Context, where: str = "") -> None:
    """Raise if the context holds a GL error, so that failures surface where they happen."""
    err = ctx.error
    if err != "GL_NO_ERROR":
        raise RuntimeError(f"OpenGL error {err}{' in ' + where if where else ''}")
