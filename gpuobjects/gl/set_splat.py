"""The compute splat path of an instanced set (cylinder and ellipsoid sets), for
:class:`~gpuobjects.gl.instance_pass.InstancePass`: the sphere sets' idea
(gpuobjects/gl/sphere_splat.py, docs/sphere-sets.md) made kind-generic. The generic
passes, ``passes/sets_splat.comp`` and ``passes/sets_resolve.frag``, take the kind's
chunk in front (``SPLAT_CHUNK`` of the kind: ``primitives/cylinders_splat.glsl``,
``primitives/ellipsoids_splat.glsl``; ``common/set_splat.glsl`` says what a chunk gives),
so each kind contributes its member, box of pixels, cast and colour, and nothing else.

A frame, in order (:meth:`SetSplat.draw`):

1. the frame size's per-pixel words (depth bits, member index), clear: the last frame's
   resolve left them so;
2. the depth pass: one invocation per member casts its box of pixels, keeping the
   nearest window depth per pixel by an atomic; members wider than ``set_max_side``
   pixels or not wholly beyond near are listed for the quads;
3. the index pass: the members that were nearest somewhere when their depth went in,
   cast again, the largest index of those whose depth is the pixel's final one kept
   (ties by index, never by timing);
4. the resolve, one full-screen triangle scissored to the set's rectangle: each
   pixel shaded once, its depth the splat's, depth-tested with everything else;
5. the listed members by the kind's instanced quads, indirectly (``SET_PULLED``:
   their rows pulled from the set's buffer), their count left on the GPU.

Nothing is cleared between frames: the index pass clears each flag it reads and the
resolve each pixel's words it shades (every pixel a member hit has its index). A
glClearBufferData between the draws of a multisampled frame's samples lost the samples
drawn before it on llvmpipe (the frames of tests/test_set_splat.py's multisampled test
kept only the last sample's colour). The likely cause, found later on the sphere sets'
path: a clear waits for the shader writes before it only across a memory barrier
(GL_BUFFER_UPDATE_BARRIER_BIT), and that path lost one sample in about a hundred frames
until it put one before its clears (gpuobjects/gl/sphere_splat.py, ``_begin``).

Unlike the sphere sets' path it has no cells, phases, tile cull or repair: two casts
of each member that ever led a pixel buy a frame that no race can leave wrong
(docs/performance.md, "Instanced sets: the splat path").
"""

from __future__ import annotations

import moderngl
import numpy as np

from .device import Buffers, Device, VertexArrays
from .shaders import COMPUTE_VERSION, gl_matrix
from .view import View

SPLAT = "passes/sets_splat.comp"
RESOLVE = "passes/sets_resolve.frag"
FULL_SCREEN = "passes/background.vert"
CAMERA_UNIFORMS = ("u_half_extent", "u_resolution", "u_near", "u_far", "u_depth_scale", "u_clip_from_view",
                   "u_sample_position")
MAX_GROUPS_X = 65535
"""GL's least maximum work-group count per dimension: larger sets dispatch in rows of groups."""


def splat_memory(count: int, width: int, height: int) -> int:
    """Bytes the splat path allocates beside the set's rows: two words a pixel, the
    quads' list (a word a member and its 16-byte command) and a bit a member."""
    return 8 * width * height + 16 + 4 * count + 4 * -(-count // 32)


class SetSplat:
    """The splat path of one instanced set: ``obj`` (its kind's ``SPLAT_CHUNK`` and rows),
    the rows' and colours' buffers as the pass uploaded them, and the pass's material
    setup (``material``: a callable of the view giving defines and uniforms)."""

    def __init__(self, device: Device, buffers: Buffers, obj, rows: moderngl.Buffer,
                 colors: moderngl.Buffer | None, world_from_object: np.ndarray, object_id: int, material):
        self.device = device
        self.ctx = device.ctx
        self.programs = device.programs
        self.buffers = buffers
        self.obj = obj
        self.count = len(obj)
        self.rows = rows
        self.colors = colors
        self.world_from_object = world_from_object
        self.object_id = object_id
        self.material = material
        self.chunks = (obj.SPLAT_CHUNK,)
        self.vaos = VertexArrays(device.ctx)
        self._pixels: dict[tuple[int, int, int], tuple[moderngl.Buffer, moderngl.Buffer]] = {}
        """Per frame size and depth clear value, the pixels' depth bits and member index + 1."""
        self._big = buffers.reserve(16 + 4 * self.count)
        self._won = buffers.upload(np.zeros(-(-self.count // 32), dtype=np.uint32))

    def draw(self, view: View) -> None:
        cam = view.camera
        # clear: nothing drawn (orthographic depth runs the other way, camera.py)
        clear = int(np.array(cam.depth_clear, dtype=np.float32).view(np.uint32))
        key = (cam.width, cam.height, clear)
        if key not in self._pixels:
            pixels = cam.width * cam.height
            self._pixels[key] = (self.buffers.upload(np.full(pixels, clear, dtype=np.uint32)),
                                 self.buffers.upload(np.zeros(pixels, dtype=np.uint32)))
        depth, index = self._pixels[key]
        self._big.write(np.array([self.obj.BOUND_VERTICES, 0, 0, 0], dtype=np.uint32).tobytes())
        self.rows.bind_to_storage_buffer(0)
        for binding, buf in ((1, depth), (2, index), (3, self._big), (4, self._won)):
            buf.bind_to_storage_buffer(binding)
        if self.colors is not None:
            self.colors.bind_to_storage_buffer(16)
        defines, uniforms = self.material(view)
        view_from_object = gl_matrix(view.view_from(self.world_from_object))
        # the depth and index passes read the camera and the kind's own uniforms, no material
        splat = self.programs.compute(SPLAT, {**view.defines, **self.obj.instance_defines()}, chunks=self.chunks)
        groups = -(-self.count // 64)
        rows_of_groups = -(-groups // MAX_GROUPS_X)
        camera = {k: view.uniforms[k] for k in CAMERA_UNIFORMS if k in view.uniforms}
        splat.set(**camera, **self.obj.instance_uniforms(), u_view_from_object=view_from_object, u_count=self.count,
                  u_max_side=self.device.options.set_max_side)
        for k in (0, 1):
            splat.set(u_pass=k)
            splat.prog.run(min(groups, MAX_GROUPS_X), rows_of_groups)
            self.ctx.memory_barrier()
        resolve = self.programs.get(FULL_SCREEN, RESOLVE, {**view.defines, **defines}, chunks=self.chunks,
                                    version=COMPUTE_VERSION)
        resolve.set(**view.uniforms, **uniforms, u_object_id=self.object_id, u_view_from_object=view_from_object,
                    u_depth_clear=clear)
        self.ctx.scissor = view.screen_rect(*self.obj.bounds())
        try:
            self.vaos.get(resolve, []).render(moderngl.TRIANGLES, vertices=3)
        finally:
            self.ctx.scissor = None
        self.ctx.memory_barrier()           # the resolve's clears, before the next frame's passes
        # the wide members, by the kind's quads
        quads = self.programs.get(*self.obj.PROGRAM, {**view.defines, **defines, "SET_PULLED": None},
                                  version=COMPUTE_VERSION)
        quads.set(**view.uniforms, **uniforms, u_object_id=self.object_id, u_view_from_object=view_from_object)
        self.vaos.get(quads, []).render_indirect(self._big, moderngl.TRIANGLES, count=1)

    def wide_members(self) -> int:
        """How many members the last frame sent to the quads (reads the GPU's counter)."""
        return int(np.frombuffer(self._big.read(4, offset=4), dtype=np.uint32)[0])

    def release(self) -> None:
        self.vaos.release()


__all__ = ["SetSplat", "splat_memory"]
