"""The compute splat path of a sphere set (``passes/spheres_splat.comp`` and the
passes beside it): its cell order, its per-frame buffers and the frame's
dispatches, for :class:`~gpuobjects.gl.sphere_pass.SpherePass`.

A frame, in order (:meth:`SplatPath.draw`):

1. the buffers of the frame size, the groups nearest cell first, the clears
   (:meth:`SplatPath._begin`);
2. the depth passes: the spheres the last frame showed, then the set in
   phases, each phase's groups culled whole first, the later phases against
   the tiles' farthest depths (:meth:`SplatPath._cast`);
3. the ties (:meth:`SplatPath._settle_ties`);
4. the resolve, which shades each pixel once and marks the pixels a lost race
   left wrong, then the repair of those (:meth:`SplatPath._resolve`); for a
   sparse set, over the tiles that hold a splat only; for a dense one, both
   list the spheres they shade, for the next frame
   (:class:`~gpuobjects.gl.sphere_seen.ShownSpheres`);
5. the wide spheres, by an indirect instanced-quad draw (:meth:`SplatPath._draw_wide`).
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from ..lighting import Material
from .device import Buffers, Device, SplatOptions, VertexArrays
from .shaders import COMPUTE_VERSION, gl_matrix
from .sphere_cells import SetCells, group_bounds
from .sphere_seen import ShownSpheres
from .view import EMPTY_LIST, View, material_setup

QUADS = ("passes/spheres.vert", "passes/spheres.frag")
"""The sphere quads' programs (the quads path, and the splat path's wide spheres)."""


@dataclass(frozen=True)
class UploadedSet:
    """A sphere set as its pass uploaded it, what the splat path draws from: the
    spheres' buffer (one vec4 each, in the cells' order), their count, float64
    ``world_from_object`` (the anchor), material, object id, world bounds, the
    cells, the packed array itself and, for a set with colours, their buffer
    (4 bytes a sphere, the same order; ``SET_COLORS``)."""

    instances: moderngl.Buffer
    count: int
    world_from_object: np.ndarray
    material: Material
    object_id: int
    bounds: tuple
    cells: SetCells
    packed: np.ndarray
    colors: moderngl.Buffer | None = None

@dataclass
class _Frame:
    """What one splat frame's steps share."""

    view: View
    windows: list
    starts: np.ndarray          # per window, its first and end group in the frame's order
    ends: np.ndarray
    tiles: tuple                # 8 x 8 tiles across, down
    buffers: tuple              # depth, index, tile depths, tile marks, tile list
    rect: tuple | None          # the set's screen rectangle (None: the whole view)
    overdraw: float             # the spheres' projected area over that rectangle (SetCells.overdraw)
    tile_held: moderngl.Buffer | None   # the resolve drawn tile by tile: the tiles' flags
    camera_uniforms: dict
    common: dict                # the depth passes' uniforms
    view_from_object: bytes
    material: tuple             # the shading programs' defines and uniforms (material_setup)


class SplatPath:
    """The splat path of one sphere set (:class:`UploadedSet`, drawn by
    :class:`~gpuobjects.gl.sphere_pass.SpherePass`): one
    invocation per sphere casts its box of pixels and keeps the nearest exact
    depth per pixel in a storage buffer, and the winning sphere's index beside
    it; a full-screen pass checks that index against the depth, shades each
    pixel once and writes that depth into the shared frame
    (``passes/spheres_resolve.frag``). Ties and lost races are settled by small
    indirect passes (``passes/spheres_ties.comp``; the repair,
    ``SPLAT_PASS 1``), so the result never depends on timing. Spheres wider
    than ``max_side`` pixels (or not wholly beyond near) go to an indirect
    instanced-quad draw. Needs GL 4.3; its storage: :meth:`splat_memory`; its
    choices: :class:`~gpuobjects.gl.device.SplatOptions`.

    Keeps state between frames (the spheres each frame size last showed); the
    frames do not depend on it.
    """

    SPLAT = "passes/spheres_splat.comp"
    TILES = "passes/spheres_tiles.comp"
    TIES = "passes/spheres_ties.comp"
    GROUPS = "passes/spheres_groups.comp"
    RESOLVE = "passes/spheres_resolve.frag"
    FULL_SCREEN = "passes/background.vert"
    REPAIR_TILES = "passes/spheres_tiles.vert"

    LIVE_OFFSET = 256
    """Where the group cull's list starts in its buffer, after its DispatchIndirectCommand: the
    largest storage-block offset alignment GL allows."""

    def __init__(self, device: Device, buffers: Buffers, spheres: UploadedSet, options: SplatOptions):
        self.device = device
        self.ctx = device.ctx
        self.programs = device.programs
        self.buffers = buffers
        self.spheres = spheres
        self.options = options
        self.storage_limit = device.limits.storage_block if device.limits.has_compute else None
        self.cells = spheres.cells
        self.count = spheres.count
        self.bounds = group_bounds(spheres.packed, self.cells.flat)
        self.vaos = VertexArrays(device.ctx)
        self._windows = None
        self._frame_buffers: dict[tuple[int, int], tuple[moderngl.Buffer, ...]] = {}
        self.shown = ShownSpheres(device, buffers, self.count)
        self._big = None
        self._survivors = None
        self._held: dict[tuple[int, int], moderngl.Buffer] = {}
        self.last_overdraw = None
        """The last frame's overdraw estimate (:meth:`SetCells.overdraw`), what its choices went by."""

    @classmethod
    def splat_memory(cls, count: int, width: int, height: int, storage_limit: int | None = None,
                     options: SplatOptions = SplatOptions()) -> int:
        """An upper bound of the bytes the splat path allocates beside the spheres' 16 each, for
        ``count`` spheres at ``width`` x ``height`` (bound in windows within ``storage_limit``):
        what :meth:`draw` reserves, with the buffers only dense sets use (the survivors, the
        shown spheres' lists) counted too."""
        pixels, tiles = width * height, -(-width // 8) * -(-height // 8)
        cells = int(np.clip(round((count / options.cell_spheres) ** (1.0 / 3.0)), 1, 32)) ** 3
        groups = -(-count // 64) + cells                    # a partial group per cell at most
        bits = 4 * -(-count // 32)
        stride = (storage_limit // 16 - 64) // 64 * 64 if storage_limit else count
        windows = -(-count // max(stride, 64)) if storage_limit and 16 * count > storage_limit else 1
        return (8 * pixels + 16 * tiles + bits + (8 + 16 + 8) * groups + cls.LIVE_OFFSET
                + 16 + 4 * min(count, options.big_capacity) + 32 * windows + 16 + 16 * options.tie_capacity
                + 16 + 4 * min(count, options.survivor_capacity) + 2 * (16 + 4 * min(count, pixels)) + 2 * bits)

    # -- windows ----------------------------------------------------------------
    def windows(self) -> list[tuple[int, int]]:
        """(first sphere, spheres owned) of each window the splat path binds: one
        for a set that fits a storage buffer, else strides of ``limit / 16 - 64``
        spheres (a multiple of 64), each bound 64 spheres longer so that a work
        group starting in it ends in it too. Fixed for the pass: computed once."""
        if self._windows is None:
            self._windows = self._split_windows()
        return self._windows

    def _split_windows(self) -> list[tuple[int, int]]:
        n = self.count
        limit = self.storage_limit
        if limit is None or 16 * n <= limit:
            return [(0, n)]
        stride = (limit // 16 - 64) // 64 * 64
        if stride < 64:
            raise ValueError(f"a storage buffer limit of {limit} bytes holds no window of spheres")
        return [(base, min(stride, n - base)) for base in range(0, n, stride)]

    def _bind_window(self, base: int, owned: int) -> None:
        size = 16 * min(owned + 64, self.count - base)
        self.spheres.instances.bind_to_storage_buffer(0, offset=16 * base, size=size)
        if self.spheres.colors is not None:
            self.spheres.colors.bind_to_storage_buffer(16, offset=4 * base, size=size // 4)

    # -- the frame --------------------------------------------------------------
    def draw(self, view: View) -> bool:
        """Draw the frame; True where the wide spheres' list overflowed and the whole
        set must be drawn by quads as well (only possible beyond ``big_capacity`` spheres)."""
        frame = self._begin(view)
        seen = self._cast(frame)
        self._settle_ties(frame)
        if seen is not None:                # the spheres this frame shows, for the next
            written = self.shown.begin(seen)
        self._resolve(frame, record=seen is not None)
        if seen is not None:
            self.shown.end(seen, written)
        return self._draw_wide(frame)

    def _begin(self, view: View) -> _Frame:
        """The frame size's buffers, the groups in this frame's order, the clears and bindings."""
        buffers, cam, opt = self.buffers, view.camera, self.options
        size = (cam.width, cam.height)
        tiles_x, tiles_y = -(-cam.width // 8), -(-cam.height // 8)
        if size not in self._frame_buffers:
            self._frame_buffers[size] = (buffers.reserve(4 * cam.width * cam.height),
                                         buffers.reserve(4 * cam.width * cam.height),
                                         buffers.reserve(4 * tiles_x * tiles_y),
                                         buffers.reserve(4 * tiles_x * tiles_y),
                                         buffers.reserve(4 * tiles_x * tiles_y))
        depth, index, tiles, tile_marks, tile_list = self._frame_buffers[size]
        capacity = min(self.count, opt.big_capacity)
        windows = self.windows()
        if self._big is None:
            self._big = buffers.reserve(16 + 4 * capacity)
            self._won = buffers.reserve(4 * (-(-self.count // 32)))
            self._groups = buffers.reserve(8 * len(self.cells.flat))
            self._group_bounds = buffers.upload(self.bounds)
            # a culled phase's groups left by the group cull: its DispatchIndirectCommand, then
            # (at LIVE_OFFSET) the groups
            self._live = buffers.reserve(self.LIVE_OFFSET + 8 * len(self.cells.flat))
            self._commands = buffers.reserve(4 * 8 * len(windows))
            self._ties = buffers.reserve(16 + 16 * opt.tie_capacity)
        # the cells nearest first: their groups in that order, window by window
        cell_depth = (self.cells.centers - cam.eye) @ cam.forward
        groups = self.cells.flat[np.argsort(cell_depth[self.cells.group_cells], kind="stable")]
        if len(windows) > 1:
            window_of = groups[:, 0] // windows[0][1]
            groups = groups[np.argsort(window_of, kind="stable")]
            ends = np.cumsum(np.bincount(window_of, minlength=len(windows)))
        else:
            ends = np.array([len(groups)])
        starts = np.concatenate([[0], ends[:-1]])
        # A barrier before this frame's writes and clears: a buffer write or clear waits for the
        # shader writes before it only across one (GL_BUFFER_UPDATE_BARRIER_BIT), and the last
        # sample's or frame's resolve, repair and wide quads wrote the pixels' words and armed the
        # repair's commands after the last barrier. Without it, about one 4-sample frame in a
        # hundred on llvmpipe lost one sample of a pixel (tests/test_set_colors.py).
        self.ctx.memory_barrier()
        self._groups.write(groups.tobytes())
        # The repair's indirect commands, disarmed (no instance, no work group in y) until the
        # resolve marks a pixel: per window a DrawArraysIndirectCommand (moderngl's 20-byte
        # stride), then per window a DispatchIndirectCommand.
        self._commands.write(np.concatenate([np.tile(np.array([4, 0, 0, 0, 0], dtype=np.uint32), len(windows)),
                                             np.stack([ends - starts, np.zeros_like(ends), np.ones_like(ends)],
                                                      axis=1).astype(np.uint32).ravel()]).tobytes())
        # cleared: nothing drawn (orthographic depth runs the other way, camera.py)
        raw = self.device.raw
        raw.fill_buffer(depth, int(np.array(cam.depth_clear, dtype=np.float32).view(np.uint32)))
        raw.fill_buffer(index, 0)
        raw.fill_buffer(self._won, 0)
        raw.fill_buffer(tile_marks, 0)
        self._big.write(np.array([4, 0, 0, 0], dtype=np.uint32).tobytes())
        self._ties.write(EMPTY_LIST)
        for binding, buf in enumerate((depth, index, self._big, self._won, self._groups, tiles, tile_marks,
                                       self._commands, tile_list, self._ties), start=1):
            buf.bind_to_storage_buffer(binding)      # binding 0, the spheres: a window at a time
        self._group_bounds.bind_to_storage_buffer(14)
        self._live.bind_to_storage_buffer(15)
        view_from_object = gl_matrix(view.view_from(self.spheres.world_from_object))
        camera_uniforms = {k: view.uniforms[k] for k in ("u_half_extent", "u_resolution", "u_near", "u_far",
                                                          "u_depth_scale", "u_clip_from_view", "u_sample_position")
                           if k in view.uniforms}
        common = dict(**camera_uniforms, u_view_from_object=view_from_object, u_big_capacity=capacity,
                      u_max_side=opt.max_side, u_tiles_x=tiles_x, u_tie_capacity=opt.tie_capacity)
        rect = view.screen_rect(*self.spheres.bounds)
        self.last_overdraw = self.cells.overdraw(cam, rect)
        held = None
        if self.last_overdraw < opt.tile_resolve_overdraw:     # a sparse set: the resolve tile by tile
            if size not in self._held:
                self._held[size] = buffers.reserve(4 * tiles_x * tiles_y)
            held = self._held[size]
            raw.fill_buffer(held, 0)
            held.bind_to_storage_buffer(17)
        return _Frame(view, windows, starts, ends, (tiles_x, tiles_y), (depth, index, tiles, tile_marks, tile_list),
                      rect, self.last_overdraw, held, camera_uniforms, common, view_from_object,
                      self._material(view))

    def _material(self, view: View) -> tuple[dict, dict]:
        """The shading programs' defines and uniforms: the material's, and ``SET_COLORS``
        where the set has colours (bound at 16, window by window: :meth:`_bind_window`)."""
        defines, uniforms = material_setup(view, self.spheres.material)
        if self.spheres.colors is not None:
            defines = {**defines, "SET_COLORS": None}
        return defines, uniforms

    def _cast(self, frame: _Frame) -> dict | None:
        """The depth passes. Returns the frame size's lists of shown spheres where this frame
        draws by them (dense sets of large spheres, one window), else None."""
        view, cam = frame.view, frame.view.camera
        tiles_x, tiles_y = frame.tiles
        camera_uniforms, common = frame.camera_uniforms, frame.common
        opt = self.options
        late = {"SPLAT_LATE_STORES": None} if opt.late_stores else {}
        if frame.tile_held is not None:
            late["SPLAT_MARK_TILES"] = None
        reduce = self.programs.compute(self.TILES, view.defines)
        group_cull = self.programs.compute(self.GROUPS, view.defines)
        rect = frame.rect
        overdraw = frame.overdraw
        dense = overdraw >= opt.cull_overdraw
        # dense sets of spheres of a few pixels and more: the culled phases compacted, and the spheres
        # the last frame showed drawn first (tiny spheres cost more in the extra passes than they save)
        area = float(rect[2] * rect[3]) if rect is not None else float(cam.width * cam.height)
        compacted = dense and overdraw * area / self.count >= opt.compact_pixels
        seen = self.shown.buffers((cam.width, cam.height)) \
            if compacted and opt.two_phase and len(frame.windows) == 1 else None
        listed = seen is not None and seen["last"] is not None
        phases = opt.phases_listed if listed else opt.phases if dense else opt.phases_thin
        skip = {"SPLAT_SKIP_LISTED": None} if listed else {}
        splat = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 0, **skip, **late})
        cast_list = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 0, "SPLAT_LISTED": None,
                                                       **late}) if compacted else None
        compact = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 0, "SPLAT_COMPACT": None, **skip,
                                                     **late}) if opt.compact and compacted else None
        # (within one storage block, as the windows are)
        limit = self.storage_limit
        survivors_capacity = min(self.count, opt.survivor_capacity, (limit - 16) // 4 if limit else self.count)
        if compacted and self._survivors is None:
            self._survivors = self.buffers.reserve(16 + 4 * survivors_capacity)
        if compacted:
            self._survivors.bind_to_storage_buffer(13)
        if listed:                          # first the spheres the last frame showed, unculled
            self.spheres.instances.bind_to_storage_buffer(0)
            seen["lists"][seen["last"]].bind_to_storage_buffer(11)
            seen["bits"][seen["last"]].bind_to_storage_buffer(12)
            cast_list.set(**common, u_group_offset=0, u_cull=0, u_sphere_base=0)
            cast_list.prog.run_indirect(seen["lists"][seen["last"]])
            self.ctx.memory_barrier()
        for w, ((base, owned), g0, g1) in enumerate(zip(frame.windows, frame.starts, frame.ends)):
            if g1 == g0:
                continue
            self._bind_window(base, owned)
            bounds = sorted({int(g0 + round(f * (g1 - g0))) for f in phases})
            for k, (first, last) in enumerate(zip(bounds[:-1], bounds[1:])):
                cull = k > 0 or w > 0 or listed
                if cull:
                    reduce.set(**camera_uniforms, u_tiles_x=tiles_x)
                    reduce.prog.run(-(-tiles_x // 8), -(-tiles_y // 8))
                    self.ctx.memory_barrier()
                if opt.group_cull:
                    # the groups whose bounds lie in view (and, culling, that the tiles do not
                    # hide), then their spheres one by one
                    self._live.write(EMPTY_LIST)
                    group_cull.set(**camera_uniforms, u_view_from_object=frame.view_from_object, u_tiles_x=tiles_x,
                                   u_group_offset=first, u_group_count=last - first, u_cull=int(cull))
                    group_cull.prog.run(-(-(last - first) // 64))
                    self.ctx.memory_barrier()
                    self._live.bind_to_storage_buffer(5, offset=self.LIVE_OFFSET)
                offset = 0 if opt.group_cull else first
                if not cull:
                    splat.set(**common, u_group_offset=offset, u_cull=0, u_sphere_base=base)
                    self._run_groups(splat, last - first)
                elif compact is not None:
                    # the survivors of the cull listed, then cast 64 to a group
                    self._survivors.write(EMPTY_LIST)
                    compact.set(**common, u_group_offset=offset, u_cull=1, u_sphere_base=base,
                                u_survivor_capacity=survivors_capacity)
                    self._run_groups(compact, last - first)
                    self.ctx.memory_barrier()
                    self._survivors.bind_to_storage_buffer(11)
                    cast_list.set(**common, u_group_offset=0, u_cull=0, u_sphere_base=base)
                    cast_list.prog.run_indirect(self._survivors)
                else:
                    splat.set(**common, u_group_offset=offset, u_cull=1, u_sphere_base=base)
                    self._run_groups(splat, last - first)
                self.ctx.memory_barrier()
                self._groups.bind_to_storage_buffer(5)
        return seen

    def _run_groups(self, program, count: int) -> None:
        """A depth pass over a phase's ``count`` groups: indirect over those the group cull left
        (bound at 5 from ``LIVE_OFFSET`` on), or directly from ``u_group_offset``."""
        if self.options.group_cull:
            program.prog.run_indirect(self._live)
        else:
            program.prog.run(count)

    def _settle_ties(self, frame: _Frame) -> None:
        """The ties the depth pass listed: the larger index where their depth stayed."""
        ties = self.programs.compute(self.TIES, frame.view.defines)
        for base, owned in frame.windows:
            self._bind_window(base, owned)
            ties.set(**frame.camera_uniforms, u_view_from_object=frame.view_from_object, u_sphere_base=base,
                     u_sphere_owned=owned, u_tie_capacity=self.options.tie_capacity)
            ties.prog.run_indirect(self._ties)
        self.ctx.memory_barrier()

    def _resolve(self, frame: _Frame, record: bool = False) -> None:
        """The resolve, window by window, then the repair and its draw: no work unless the
        resolve marked a pixel. ``record``: both list the spheres they shade (``SEEN_RECORD``)."""
        view, windows, opt = frame.view, frame.windows, self.options
        defines, uniforms = frame.material
        if record:
            defines = {**defines, "SEEN_RECORD": None}
        shared = dict(**view.uniforms, **uniforms, u_object_id=self.spheres.object_id,
                      u_view_from_object=frame.view_from_object, u_tiles_x=frame.tiles[0], u_windows=len(windows))
        self.ctx.scissor = frame.rect
        try:
            mark_all = {"RESOLVE_MARK_ALL": None} if opt.mark_every_pixel else {}
            if frame.tile_held is not None:
                # a sparse set: one quad per tile of its rectangle that a sphere flagged
                cam = view.camera
                x, y, w, h = frame.rect if frame.rect is not None else (0, 0, cam.width, cam.height)
                first = (x // 8, y // 8)
                count = (-(-(x + w) // 8) - first[0], -(-(y + h) // 8) - first[1])
                frame.tile_held.bind_to_storage_buffer(17)
                resolve = self.programs.get(self.REPAIR_TILES, self.RESOLVE,
                                            {**view.defines, **defines, **mark_all, "TILES_HELD": None},
                                            version=COMPUTE_VERSION)
                for base, owned in windows:
                    if count[0] <= 0 or count[1] <= 0:
                        break
                    self._bind_window(base, owned)
                    resolve.set(**shared, u_sphere_base=base, u_sphere_owned=owned, u_tie_capacity=opt.tie_capacity,
                                u_tile_origin=first, u_tile_count_x=count[0])
                    self.vaos.get(resolve, []).render(moderngl.TRIANGLE_STRIP, vertices=4,
                                                      instances=count[0] * count[1])
            else:
                resolve = self.programs.get(self.FULL_SCREEN, self.RESOLVE, {**view.defines, **defines, **mark_all},
                                            version=COMPUTE_VERSION)
                for base, owned in windows:
                    self._bind_window(base, owned)
                    resolve.set(**shared, u_sphere_base=base, u_sphere_owned=owned, u_tie_capacity=opt.tie_capacity)
                    self.vaos.get(resolve, []).render(moderngl.TRIANGLES, vertices=3)
            self.ctx.memory_barrier()
            repair = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 1})
            for w, ((base, owned), g0) in enumerate(zip(windows, frame.starts)):
                self._bind_window(base, owned)
                repair.set(**frame.common, u_group_offset=int(g0), u_cull=0, u_sphere_base=base)
                repair.prog.run_indirect(self._commands, offset=4 * (5 * len(windows) + 3 * w))
            self.ctx.memory_barrier()
            repaired = self.programs.get(self.REPAIR_TILES, self.RESOLVE,
                                         {**view.defines, **defines, "RESOLVE_REPAIRED": None},
                                         version=COMPUTE_VERSION)
            for w, (base, owned) in enumerate(windows):
                self._bind_window(base, owned)
                repaired.set(**shared, u_sphere_base=base, u_sphere_owned=owned)
                self.vaos.get(repaired, []).render_indirect(self._commands, moderngl.TRIANGLE_STRIP, count=1,
                                                                 first=w)
        finally:
            self.ctx.scissor = None

    def _draw_wide(self, frame: _Frame) -> bool:
        """The spheres wider than ``max_side`` by indirect instanced quads, their count left on
        the GPU (no read back, no stall); where their list overflowed (only possible beyond
        ``big_capacity`` spheres), nothing: True asks the pass to draw the whole set by quads."""
        view, capacity = frame.view, self.options.big_capacity
        if self.count > capacity and self.wide_spheres() > capacity:
            return True
        defines, uniforms = frame.material
        quads = self.programs.get(*QUADS,
                                  {**view.defines, **defines, "SPHERES_PULLED": None}, version=COMPUTE_VERSION)
        for base, owned in frame.windows:
            self._bind_window(base, owned)
            quads.set(**view.uniforms, **uniforms, u_object_id=self.spheres.object_id,
                      u_view_from_object=frame.view_from_object, u_sphere_base=base, u_sphere_owned=owned)
            self.vaos.get(quads, []).render_indirect(self._big, moderngl.TRIANGLE_STRIP, count=1)
        return False

    def pixel_words(self, size: tuple[int, int]) -> np.ndarray:
        """The last frame of ``size``'s per-pixel words (uint32, row-major from the bottom row): the
        winning sphere's position in the GPU's copy + 1 (0: none) in the low 31 bits, the resolve's
        repair mark in the top bit (what the tests read of a frame's decisions)."""
        return np.frombuffer(self._frame_buffers[size][1].read(), dtype=np.uint32)

    def wide_spheres(self) -> int:
        """How many spheres the last frame sent to the quads (reads the GPU's counter)."""
        if self._big is None:
            return 0
        return int(np.frombuffer(self._big.read(4, offset=4), dtype=np.uint32)[0])
