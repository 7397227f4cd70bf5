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
GL_MAX_SHADER_STORAGE_BLOCK_SIZE = 0x90DE
GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS = 0x90DD
GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS = 0x90D6
GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS = 0x90DA
GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS = 0x90DB
GL_GPU_MEMORY_INFO_CURRENT_AVAILABLE_VIDMEM_NVX = 0x9049
GL_VBO_FREE_MEMORY_ATI = 0x87FB
GL_COPY_WRITE_BUFFER = 0x8F37
GL_R32UI = 0x8236
GL_RED_INTEGER = 0x8D94
GL_UNSIGNED_INT = 0x1405
GL_TEXTURE_2D_MULTISAMPLE = 0x9100
GL_RGBA32F = 0x8814
GL_SAMPLES = 0x80A9
GL_NUM_SAMPLE_COUNTS = 0x9380
GL_SAMPLE_POSITION = 0x8E50
GL_SAMPLE_MASK = 0x8E51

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
        self._get_integer64_v = ctypes.CFUNCTYPE(None, u, ctypes.POINTER(ctypes.c_int64))(load("glGetInteger64v"))
        self._bind_buffer = ctypes.CFUNCTYPE(None, u, u)(load("glBindBuffer"))
        self._clear_buffer_data = ctypes.CFUNCTYPE(None, u, u, u, u, p)(load("glClearBufferData")) \
            if ctx.version_code >= 430 else None
        f = ctypes.c_float
        self._get_integer_v = ctypes.CFUNCTYPE(None, u, ctypes.POINTER(i))(load("glGetIntegerv"))
        self._tex_image_2d_multisample = ctypes.CFUNCTYPE(None, u, i, u, i, i, ctypes.c_ubyte)(
            load("glTexImage2DMultisample"))
        self._get_multisample_fv = ctypes.CFUNCTYPE(None, u, u, ctypes.POINTER(f))(load("glGetMultisamplefv"))
        self._sample_mask_i = ctypes.CFUNCTYPE(None, u, u)(load("glSampleMaski"))
        self._enable = ctypes.CFUNCTYPE(None, u)(load("glEnable"))
        self._disable = ctypes.CFUNCTYPE(None, u)(load("glDisable"))
        self._is_enabled = ctypes.CFUNCTYPE(ctypes.c_ubyte, u)(load("glIsEnabled"))
        self.has_sample_shading = ctx.version_code >= 400 or "GL_ARB_sample_shading" in ctx.extensions
        self._copy_image_sub_data = ctypes.CFUNCTYPE(None, u, u, i, i, i, i, u, u, i, i, i, i, i, i, i)(
            load("glCopyImageSubData")) if ctx.version_code >= 430 else None
        self._get_internalformat_iv = ctypes.CFUNCTYPE(None, u, u, u, i, ctypes.POINTER(i))(
            load("glGetInternalformativ")) if ctx.version_code >= 420 else None

    def clip_control(self, zero_to_one: bool) -> None:
        if self._clip_control is not None:
            self._clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE if zero_to_one else GL_NEGATIVE_ONE_TO_ONE)

    def make_depth_float32(self, texture: moderngl.Texture) -> None:
        """Re-specify a moderngl depth texture (24-bit) as GL_DEPTH_COMPONENT32F."""
        w, h = texture.size
        self._bind_texture(GL_TEXTURE_2D, texture.glo)
        self._tex_image_2d(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, w, h, 0, GL_DEPTH_COMPONENT, GL_FLOAT, None)
        self._bind_texture(GL_TEXTURE_2D, 0)

    def copy_depth(self, source: moderngl.Texture, dest: moderngl.Texture, width: int, height: int,
                   x: int = 0, y: int = 0) -> None:
        """Copy ``width`` x ``height`` texels of depth texture ``source`` into ``dest`` at (x, y)
        (glCopyImageSubData, GL 4.3: shadow maps, gpuobjects/gl/shadows.py)."""
        if self._copy_image_sub_data is None:
            raise RuntimeError("shadow maps need GL 4.3 (glCopyImageSubData); this context is "
                               f"{self.ctx.version_code}")
        self._copy_image_sub_data(source.glo, GL_TEXTURE_2D, 0, 0, 0, 0, dest.glo, GL_TEXTURE_2D, 0, x, y, 0,
                                  width, height, 1)

    def make_depth_float32_multisample(self, texture: moderngl.Texture, samples: int) -> None:
        """Re-specify a moderngl multisampled depth texture (24-bit) as GL_DEPTH_COMPONENT32F."""
        w, h = texture.size
        self._bind_texture(GL_TEXTURE_2D_MULTISAMPLE, texture.glo)
        self._tex_image_2d_multisample(GL_TEXTURE_2D_MULTISAMPLE, samples, GL_DEPTH_COMPONENT32F, w, h, 1)
        self._bind_texture(GL_TEXTURE_2D_MULTISAMPLE, 0)

    def get_integer(self, pname: int) -> int:
        data = (ctypes.c_int * 4)()
        self._get_integer_v(pname, data)
        return int(data[0])

    def framebuffer_samples(self) -> int:
        """GL_SAMPLES of the bound draw framebuffer (0 or 1: not multisampled)."""
        return self.get_integer(GL_SAMPLES)

    def sample_position(self, index: int) -> tuple[float, float]:
        """Where sample ``index`` of the bound framebuffer's pixels lies, in [0, 1)^2, y up."""
        data = (ctypes.c_float * 2)()
        self._get_multisample_fv(GL_SAMPLE_POSITION, index, data)
        return float(data[0]), float(data[1])

    def sample_counts(self, max_samples: int) -> tuple[int, ...]:
        """The sample counts both the frame's colour (RGBA32F) and depth (32-bit float) formats
        multisample at (GL 4.2's internal format query; before it, the powers of two up to
        ``max_samples``, what GL 3.3 promises)."""
        if self._get_internalformat_iv is None:
            return tuple(n for n in (2, 4, 8, 16, 32) if n <= max_samples)
        counts = None
        for fmt in (GL_RGBA32F, GL_DEPTH_COMPONENT32F):
            n = (ctypes.c_int * 1)()
            self._get_internalformat_iv(GL_TEXTURE_2D_MULTISAMPLE, fmt, GL_NUM_SAMPLE_COUNTS, 1, n)
            values = (ctypes.c_int * max(n[0], 1))()
            if n[0]:
                self._get_internalformat_iv(GL_TEXTURE_2D_MULTISAMPLE, fmt, GL_SAMPLES, n[0], values)
            these = {int(v) for v in values[:n[0]] if v > 1}
            counts = these if counts is None else counts & these
        return tuple(sorted(counts or ()))

    def is_enabled(self, capability: int) -> bool:
        return bool(self._is_enabled(capability))

    def sample_mask(self, mask: int | None) -> None:
        """Let only the samples of ``mask`` be written (None: all, the mask disabled)."""
        if mask is None:
            self._disable(GL_SAMPLE_MASK)
            return
        self._enable(GL_SAMPLE_MASK)
        self._sample_mask_i(0, mask)

    def get_integer64(self, pname: int, count: int = 1) -> list[int]:
        data = (ctypes.c_int64 * max(count, 4))()
        self._get_integer64_v(pname, data)
        return list(data[:count])

    def storage_block_limit(self) -> int:
        """GL_MAX_SHADER_STORAGE_BLOCK_SIZE in bytes (0 without GL 4.3)."""
        if self.ctx.version_code < 430:
            return 0
        return int(self.get_integer64(GL_MAX_SHADER_STORAGE_BLOCK_SIZE)[0])

    def storage_buffer_limits(self) -> tuple[int, int, int, int]:
        """(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, and the storage blocks a vertex, a fragment and
        a compute shader may use): GL 4.3 promises only (8, 0, 0, 8); zeros before it."""
        if self.ctx.version_code < 430:
            return (0, 0, 0, 0)
        return tuple(int(self.get_integer64(p)[0]) for p in (
            GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS,
            GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS, GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS))

    def available_memory(self) -> tuple[int, str] | None:
        """(bytes, where it was read) of memory free for GL buffers now, or None where unknown:
        NVX_gpu_memory_info or ATI_meminfo where the driver has them; for Mesa's
        software rasterisers (their buffers live in system memory), MemAvailable."""
        extensions = self.ctx.extensions
        if "GL_NVX_gpu_memory_info" in extensions:
            return 1024 * self.get_integer64(GL_GPU_MEMORY_INFO_CURRENT_AVAILABLE_VIDMEM_NVX)[0], \
                "GL_NVX_gpu_memory_info"
        if "GL_ATI_meminfo" in extensions:
            return 1024 * self.get_integer64(GL_VBO_FREE_MEMORY_ATI, 4)[0], "GL_ATI_meminfo"
        renderer = self.ctx.info.get("GL_RENDERER", "")
        if "llvmpipe" in renderer or "softpipe" in renderer:
            try:
                with open("/proc/meminfo") as f:
                    for line in f:
                        if line.startswith("MemAvailable:"):
                            return 1024 * int(line.split()[1]), f"MemAvailable ({renderer.split()[0]} keeps " \
                                                                "buffers in system memory)"
            except OSError:
                return None
        return None

    def fill_buffer(self, buffer: moderngl.Buffer, word: int) -> None:
        """Every 32-bit word of ``buffer`` set to ``word``: glClearBufferData
        (GL 4.3), done where the buffer lives. moderngl's ``Buffer.clear``
        maps the buffer and copies its chunk in from the CPU: 3 ms a
        megabyte on llvmpipe, against 0.02 ms."""
        if self._clear_buffer_data is None:
            buffer.clear(chunk=int(word).to_bytes(4, "little"))
            return
        value = ctypes.c_uint(word)
        self._bind_buffer(GL_COPY_WRITE_BUFFER, buffer.glo)
        self._clear_buffer_data(GL_COPY_WRITE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, ctypes.byref(value))
        self._bind_buffer(GL_COPY_WRITE_BUFFER, 0)

    def clear_int_attachment(self, index: int, value: int = 0) -> None:
        """glClearBufferiv on colour attachment ``index`` of the bound framebuffer
        (moderngl's clear writes float bits into integer attachments)."""
        data = (ctypes.c_int * 4)(value, value, value, value)
        self._clear_buffer_iv(GL_COLOR, index, data)


def renderer_string(ctx: moderngl.Context) -> str:
    return ctx.info.get("GL_RENDERER", "unknown")
