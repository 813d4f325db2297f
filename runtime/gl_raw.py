"""The few OpenGL calls moderngl 5.13 does not expose: stencil state and depth-stencil buffers.

Hand-written because moderngl has no stencil API and PyOpenGL would need its platform guessed
(EGL headless, GLX/WGL in a window); the context's own loader (glcontext) gives us the function
pointers for whichever backend made it, and ctypes calls them.
"""

from __future__ import annotations

import ctypes

import moderngl

GL_STENCIL_TEST = 0x0B90
GL_KEEP, GL_REPLACE, GL_INCR = 0x1E00, 0x1E01, 0x1E02
GL_NEVER, GL_LESS, GL_EQUAL, GL_ALWAYS, GL_NOTEQUAL = 0x0200, 0x0201, 0x0202, 0x0207, 0x0205
GL_RENDERBUFFER = 0x8D41
GL_FRAMEBUFFER = 0x8D40
GL_DEPTH24_STENCIL8 = 0x88F0
GL_DEPTH_STENCIL_ATTACHMENT = 0x821A
GL_STENCIL_BUFFER_BIT = 0x0400
GL_CLIP_DISTANCE0 = 0x3000
GL_STENCIL_INDEX = 0x1901
GL_UNSIGNED_BYTE = 0x1401
GL_PACK_ALIGNMENT = 0x0D05
GL_READ_FRAMEBUFFER = 0x8CA8

_u = ctypes.c_uint
_i = ctypes.c_int
_SIGNATURES = {
    "glEnable": (_u,),
    "glDisable": (_u,),
    "glStencilFunc": (_u, _i, _u),
    "glStencilOp": (_u, _u, _u),
    "glStencilMask": (_u,),
    "glClearStencil": (_i,),
    "glClear": (_u,),
    "glGenRenderbuffers": (_i, ctypes.POINTER(_u)),
    "glDeleteRenderbuffers": (_i, ctypes.POINTER(_u)),
    "glBindRenderbuffer": (_u, _u),
    "glRenderbufferStorage": (_u, _u, _i, _i),
    "glBindFramebuffer": (_u, _u),
    "glFramebufferRenderbuffer": (_u, _u, _u, _u),
    "glColorMask": (ctypes.c_ubyte,) * 4,
    "glDepthMask": (ctypes.c_ubyte,),
    "glPixelStorei": (_u, _i),
    "glReadPixels": (_i, _i, _i, _i, _u, _u, ctypes.c_void_p),
}
_RETURNING = {  # name: (return type, argument types)
    "glIsEnabled": (ctypes.c_ubyte, (_u,)),
}


def gl_function(ctx: moderngl.Context, name: str, argtypes, restype=None):
    """A GL entry point of `ctx` as a ctypes function. The loader moderngl made the context with,
    glcontext (standalone) or DefaultLoader (a window), offers load_opengl_function(name)."""
    address = ctx.mglo._context.load_opengl_function(name)
    if not address:
        raise RuntimeError(f"OpenGL function {name} is not available")
    return ctypes.CFUNCTYPE(restype, *argtypes)(address)


class RawGL:
    """ctypes functions bound to one moderngl context's GL."""

    def __init__(self, ctx: moderngl.Context) -> None:
        for name, args in _SIGNATURES.items():
            setattr(self, name[2:], gl_function(ctx, name, args))
        for name, (restype, args) in _RETURNING.items():
            setattr(self, name[2:], gl_function(ctx, name, args, restype))

    def depth_stencil_renderbuffer(self, fbo: moderngl.Framebuffer, size: tuple[int, int]) -> int:
        """Attach a new DEPTH24_STENCIL8 renderbuffer to `fbo`; returns its GL name."""
        rb = _u(0)
        self.GenRenderbuffers(1, ctypes.byref(rb))
        self.BindRenderbuffer(GL_RENDERBUFFER, rb.value)
        self.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, size[0], size[1])
        self.BindRenderbuffer(GL_RENDERBUFFER, 0)
        self.attach_depth_stencil(fbo, rb.value)
        return rb.value

    def attach_depth_stencil(self, fbo: moderngl.Framebuffer, name: int) -> None:
        """Attach the depth-stencil renderbuffer `name` to `fbo` (several may share one)."""
        self.BindFramebuffer(GL_FRAMEBUFFER, fbo.glo)
        self.FramebufferRenderbuffer(
            GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, name
        )

    def delete_renderbuffer(self, name: int) -> None:
        self.DeleteRenderbuffers(1, ctypes.byref(_u(name)))

    def read_stencil(self, fbo: moderngl.Framebuffer, size: tuple[int, int]) -> bytes:
        """The stencil values of `fbo`, one byte a pixel, bottom row first (glReadPixels)."""
        w, h = size
        out = ctypes.create_string_buffer(w * h)
        self.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo.glo)
        self.PixelStorei(GL_PACK_ALIGNMENT, 1)
        self.ReadPixels(0, 0, w, h, GL_STENCIL_INDEX, GL_UNSIGNED_BYTE, out)
        self.PixelStorei(GL_PACK_ALIGNMENT, 4)
        return out.raw
