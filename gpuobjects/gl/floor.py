"""The floor of a frame: what any frame of a size must cost on this context,
measured beside the frames (``gpuobjects bench --json``: ``floor_ms`` and
``x_floor``; the peers benchmark, per row).

A floor frame (:meth:`FloorProbe.draw`) is

1. the clear of the frame's attachments (colour, object id, normals where the
   frame has them, depth: :meth:`RenderTarget.clear`, as every frame begins);
2. one full-screen pass that writes every attachment and depth at every
   pixel, with the depth test on (``passes/floor.frag``), as a resolve or any
   pass covering the frame must;
3. where the scene uses the splat path (``atomics``), one compute pass of one
   atomic per pixel into a cleared buffer of one word per pixel
   (``passes/floor.comp``), as the splat path's depth pass keeps its nearest
   depth;
4. at ``camera.samples`` N > 1, the clear of the colour pass of N samples,
   the full-screen pass into it and its box filter into the frame's colour.

Nothing is computed, so a frame can come near this and never under it; the
ratio ``x_floor = median_ms / floor_ms``, both measured in one process, says
how far a frame is from it on any machine.
"""

from __future__ import annotations

import statistics
import time

import moderngl
import numpy as np

from ..camera import Camera
from .frame import RenderTarget
from .shaders import ProgramCache

FILL = ("passes/background.vert", "passes/floor.frag")
ATOMICS = "passes/floor.comp"
COLOR = (0.25, 0.5, 0.75, 1.0)
"""What the full-screen pass writes: this colour, object id 1, the depth half way (window depth 0.5)."""
OBJECT_ID = 1
DEPTH = 0.5


class FloorProbe:
    """The floor passes of one renderer (:class:`~gpuobjects.gl.renderer.Renderer`), drawn into
    its targets; the atomics' buffer of each frame size made once."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.ctx = renderer.ctx
        # its own programs, apart from the frame's (``bench --json`` counts those)
        self.programs = ProgramCache(renderer.ctx, renderer.programs.library)
        self._words: dict[int, moderngl.Buffer] = {}
        self._vaos: dict[int, moderngl.VertexArray] = {}

    def words(self, pixels: int) -> moderngl.Buffer:
        """The atomics' buffer of ``pixels`` words (what the tests read back)."""
        if pixels not in self._words:
            self._words[pixels] = self.ctx.buffer(reserve=4 * pixels)
        return self._words[pixels]

    def _fill(self, program, fbo: moderngl.Framebuffer, size) -> None:
        fbo.use()
        self.ctx.viewport = (0, 0, *size)
        vao = self._vaos.get(id(program))
        if vao is None:
            vao = self._vaos[id(program)] = self.ctx.vertex_array(program.prog, [])
        vao.render(moderngl.TRIANGLES, vertices=3)

    def draw(self, target: RenderTarget, camera: Camera, atomics: bool) -> None:
        """One floor frame into ``target`` at ``camera``'s size and samples (no read-back)."""
        r = self.renderer
        r._begin(target, (0.0, 0.0, 0.0), camera)
        fill = self.programs.get(*FILL, {"OUTPUT_NORMAL": None} if target.normals else {})
        fill.set(u_floor_color=COLOR, u_object_id=OBJECT_ID, u_floor_depth=DEPTH)
        self._fill(fill, target.fbo, target.size)
        if atomics:
            pixels = target.size[0] * target.size[1]
            words = self.words(pixels)
            r.raw.fill_buffer(words, 0)
            words.bind_to_storage_buffer(1)
            add = self.programs.compute(ATOMICS)
            add.set(u_pixels=pixels)
            add.prog.run(-(-pixels // 64))
            self.ctx.memory_barrier()
        if camera.samples > 1:
            ms = r.multisample_target(camera.width, camera.height, camera.samples)
            ms.clear((0.0, 0.0, 0.0), camera.depth_clear)
            self._fill(fill, ms.fbo, ms.size)
            target.color_fbo.use()
            self.ctx.viewport = (0, 0, *target.size)
            ms.resolve(r.programs, r._resolve_vaos, target.color_fbo)
            self.ctx.enable(moderngl.DEPTH_TEST)

    def measure(self, target: RenderTarget, camera: Camera, atomics: bool, frames: int = 20,
                warmup: int = 3) -> float:
        """The median milliseconds of ``frames`` floor frames after ``warmup`` untimed ones, each
        the wall clock around the draw and ``glFinish``, as :meth:`Renderer.time_frames` times a
        frame."""
        for _ in range(warmup):
            self.draw(target, camera, atomics)
        self.ctx.finish()
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            self.draw(target, camera, atomics)
            self.ctx.finish()
            times.append((time.perf_counter() - start) * 1e3)
        return statistics.median(times)

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        for buf in self._words.values():
            buf.release()
        self._vaos.clear()
        self._words.clear()
        self.programs.release()


def uses_atomics(gpu_scene) -> bool:
    """Whether a scene draws a sphere, cylinder or ellipsoid set by a splat path (its floor has
    the atomics): by the path its last frame took where it drew one (``auto`` may draw a splat
    set's frame by points or quads), else by the set's."""
    return any((getattr(p, "frame_path", None) or getattr(p, "path", None)) == "splat" for p in gpu_scene.passes)


def expected_words(pixels: int) -> np.ndarray:
    """What the atomics leave: each pixel's index + 1."""
    return np.arange(1, pixels + 1, dtype=np.uint32)


__all__ = ["COLOR", "DEPTH", "FloorProbe", "OBJECT_ID", "expected_words", "uses_atomics"]
