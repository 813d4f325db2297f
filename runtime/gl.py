"""OpenGL context creation and error checks shared by the viewer, the bake and the tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import moderngl

from .record_codec import BakedSetError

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


def max_texture_size(ctx: moderngl.Context) -> int:
    """GL_MAX_TEXTURE_SIZE: the widest 2D texture this GL takes (16384 on llvmpipe)."""
    return int(ctx.info["GL_MAX_TEXTURE_SIZE"])


def upload_texture_2d(
    ctx: moderngl.Context,
    path: Path | str,
    size: tuple[int, int],
    components: int,
    data: bytes,
    finish: Callable[[moderngl.Texture], None] | None = None,
    **kwargs,
) -> moderngl.Texture:
    """`ctx.texture(size, components, data, **kwargs)`, then `finish(texture)` (mipmaps,
    filters), with a failure named by the file it came from: a size above the GL's limit is
    refused before anything is allocated, and a GL error right after the upload (an
    allocation the driver refused, a format it does not take) is that file's, not the next
    texture's. Raises BakedSetError(path, problem)."""
    limit = max_texture_size(ctx)
    if max(size) > limit:
        w, h = size
        raise BakedSetError(path, f"image is {w}x{h}, above this GPU's GL_MAX_TEXTURE_SIZE {limit}")
    check_gl_error(ctx, f"before uploading {path}")  # an earlier error is not this file's
    try:
        texture = ctx.texture(size, components, data, **kwargs)
    except moderngl.Error as exc:
        raise BakedSetError(path, f"texture upload failed ({' '.join(str(exc).split())})") from None
    if finish is not None:
        finish(texture)
    err = ctx.error
    if err != "GL_NO_ERROR":
        texture.release()
        raise BakedSetError(path, f"texture upload failed ({err})")
    return texture
