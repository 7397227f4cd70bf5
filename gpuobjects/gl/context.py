"""The headless OpenGL context (moderngl standalone through EGL) and the few
GL calls moderngl does not wrap, made through the context's own loader."""

from __future__ import annotations

import ctypes
import os

import moderngl

from ..errors import GLContextError

INSTALL_HINT = (
    "install Mesa's EGL and OpenGL drivers, e.g. on Debian/Ubuntu: "
    "sudo apt-get install libegl1 libgl1-mesa-dri libegl-mesa0"
)

GL_LOWER_LEFT = 0x8CA1
GL_ZERO_TO_ONE = 0x935F
GL_NEGATIVE_ONE_TO_ONE = 0x935E
GL_TEXTURE_2D = 0x0DE1
GL_DEPTH_COMPONENT = 0x1902
GL_DEPTH_COMPONENT32F = 0x8CAC
GL_FLOAT = 0x1406
GL_COLOR = 0x1800
GL_CLIP_DISTANCE0 = 0x3000

_context: moderngl.Context | None = None


def get_context() -> moderngl.Context:
    """The process-wide headless context, created on first use.

    ``GPUOBJECTS_GL_BACKEND`` overrides the glcontext backend (default
    ``egl``). Raises :class:`GLContextError` with an install hint when no
    context can be made.
    """
    global _context
    if _context is None:
        backend = os.environ.get("GPUOBJECTS_GL_BACKEND", "egl")
        try:
            _context = moderngl.create_standalone_context(backend=backend, require=330)
        except Exception as exc:  # glcontext raises bare Exception on a missing library or display
            raise GLContextError(
                f"could not create a headless OpenGL 3.3 context through {backend.upper()} "
                f"({exc}); {INSTALL_HINT}"
            ) from None
    return _context


class RawGL:
    """GL entry points moderngl lacks, resolved through the context's loader."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        load = ctx.mglo._context.load_opengl_function
        u, i, p = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
        self.has_clip_control = ctx.version_code >= 450 or "GL_ARB_clip_control" in ctx.extensions
        self._clip_control = ctypes.CFUNCTYPE(None, u, u)(load("glClipControl")) \
            if self.has_clip_control else None
        self._bind_texture = ctypes.CFUNCTYPE(None, u, u)(load("glBindTexture"))
        self._tex_image_2d = ctypes.CFUNCTYPE(None, u, i, i, i, i, i, u, u, p)(load("glTexImage2D"))
        self._clear_buffer_iv = ctypes.CFUNCTYPE(None, u, i, ctypes.POINTER(i))(load("glClearBufferiv"))

    def clip_control(self, zero_to_one: bool) -> None:
        if self._clip_control is not None:
            self._clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE if zero_to_one else GL_NEGATIVE_ONE_TO_ONE)

    def make_depth_float32(self, texture: moderngl.Texture) -> None:
        """Re-specify a moderngl depth texture (24-bit) as GL_DEPTH_COMPONENT32F."""
        w, h = texture.size
        self._bind_texture(GL_TEXTURE_2D, texture.glo)
        self._tex_image_2d(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, w, h, 0, GL_DEPTH_COMPONENT, GL_FLOAT, None)
        self._bind_texture(GL_TEXTURE_2D, 0)

    def clear_int_attachment(self, index: int, value: int = 0) -> None:
        """glClearBufferiv on colour attachment ``index`` of the bound framebuffer
        (moderngl's clear writes float bits into integer attachments)."""
        data = (ctypes.c_int * 4)(value, value, value, value)
        self._clear_buffer_iv(GL_COLOR, index, data)


def renderer_string(ctx: moderngl.Context) -> str:
    return ctx.info.get("GL_RENDERER", "unknown")
