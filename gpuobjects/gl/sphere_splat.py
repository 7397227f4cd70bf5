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
   left wrong, then the repair of those (:meth:`SplatPath._resolve`);
5. the spheres this frame showed, listed for the next (:class:`~gpuobjects.gl.sphere_seen.ShownSpheres`);
6. the wide spheres, by an indirect instanced-quad draw (:meth:`SplatPath._draw_wide`).
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from .shaders import COMPUTE_VERSION, gl_matrix
from .sphere_cells import SetCells, group_bounds
from .sphere_seen import ShownSpheres
from .view import EMPTY_LIST, View, material_setup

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
    camera_uniforms: dict
    common: dict                # the depth passes' uniforms
    view_from_object: bytes
    material: tuple             # the shading programs' defines and uniforms (material_setup)


class SplatPath:
    """The splat path of one :class:`~gpuobjects.gl.sphere_pass.SpherePass`: one
    invocation per sphere casts its box of pixels and keeps the nearest exact
    depth per pixel in a storage buffer, and the winning sphere's index beside
    it; a full-screen pass checks that index against the depth, shades each
    pixel once and writes that depth into the shared frame
    (``passes/spheres_resolve.frag``). Ties and lost races are settled by small
    indirect passes (``passes/spheres_ties.comp``; the repair,
    ``SPLAT_PASS 1``), so the result never depends on timing. Spheres wider
    than ``max_side`` pixels (or not wholly beyond near) go to an indirect
    instanced-quad draw. Needs GL 4.3; its storage: :meth:`splat_memory`.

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

    BIG_CAPACITY = 1 << 20
    """Wide spheres listed for the quads, 4 bytes each; beyond them, the frame is drawn by quads as well."""

    CELL_SPHERES = 256
    """About this many spheres per cell of the grid that orders the splat path's work."""

    PHASES = (0.0, 1.0 / 16.0, 0.25, 0.5, 1.0)
    """Fractions of the work groups (nearest cells first) after which the tiles' farthest depths
    are gathered, and the groups after that skip the spheres those tiles already hide."""
    PHASES_THIN = (0.0, 0.25, 1.0)
    """The phases of a set whose spheres' projected area is under ``CULL_OVERDRAW`` times its
    screen rectangle: little of it can be hidden, and each phase costs a pass over the tiles."""
    CULL_OVERDRAW = 6.0

    TWO_PHASE = True
    """Dense sets (see ``CULL_OVERDRAW``) drawn by one window: the spheres the last frame of the
    same size showed are cast first, unculled, and the rest after them against the tiles they
    leave (:class:`~gpuobjects.gl.sphere_seen.ShownSpheres`); the frame is the same either way."""

    COMPACT = True
    """Each culled phase in two dispatches: the cull lists the spheres it leaves, and the second
    casts them 64 to a work group (``SPLAT_COMPACT``)."""
    COMPACT_PIXELS = 12.0
    """Compaction and the two phases only where a sphere covers this many pixels on average
    (estimated per frame): measured, the molecule's 124 and 99,130 spheres' 60 gain a third of the
    frame; the million's 3 and the bunny's 16 (not dense) lose time to the extra passes."""
    SURVIVOR_CAPACITY = 1 << 20
    """Entries of that list (4 bytes each); a survivor beyond them is cast by the cull's dispatch."""

    GROUP_CULL = True
    """Before each phase, its work groups culled whole by their bounding spheres
    (``passes/spheres_groups.comp``): out of view, and in culled phases hidden by the tiles;
    the rest run indirect."""
    LIVE_OFFSET = 256
    """Where the group cull's list starts in its buffer, after its DispatchIndirectCommand: the
    largest storage-block offset alignment GL allows."""

    TIE_CAPACITY = 4096
    """Ties (a sphere meeting a stored depth equal to its own) settled per frame by their own
    pass, 16 bytes each; beyond them, the whole frame goes through the repair."""

    MARK_EVERY_PIXEL = False
    """Tests: the resolve marks every pixel, so that all go through the repair and its draw."""
    LATE_STORES = False
    """Tests: the depth pass stores every sphere's index at every pixel it hits (but ties), as if
    each store had landed last after a lost race; the resolve must mark every pixel left with a
    wrong index."""

    def __init__(self, owner, cells: SetCells, packed: np.ndarray):
        self.owner = owner
        self.ctx = owner.ctx
        self.programs = owner.programs
        self.cells = cells
        self.count = len(packed)
        self.bounds = group_bounds(packed, cells.flat)
        self._windows = None
        self._frame_buffers: dict[tuple[int, int], tuple[moderngl.Buffer, ...]] = {}
        self.shown = ShownSpheres(owner, self.count)
        self._big = None
        self._survivors = None

    @classmethod
    def splat_memory(cls, count: int, width: int, height: int, storage_limit: int | None = None) -> int:
        """An upper bound of the bytes the splat path allocates beside the spheres' 16 each, for
        ``count`` spheres at ``width`` x ``height`` (bound in windows within ``storage_limit``):
        what :meth:`draw` reserves, with the buffers only dense sets use (the survivors, the
        shown spheres' lists) counted too."""
        pixels, tiles = width * height, -(-width // 8) * -(-height // 8)
        cells = int(np.clip(round((count / cls.CELL_SPHERES) ** (1.0 / 3.0)), 1, 32)) ** 3
        groups = -(-count // 64) + cells                    # a partial group per cell at most
        bits = 4 * -(-count // 32)
        stride = (storage_limit // 16 - 64) // 64 * 64 if storage_limit else count
        windows = -(-count // max(stride, 64)) if storage_limit and 16 * count > storage_limit else 1
        return (8 * pixels + 12 * tiles + bits + (8 + 16 + 8) * groups + cls.LIVE_OFFSET
                + 16 + 4 * min(count, cls.BIG_CAPACITY) + 32 * windows + 16 + 16 * cls.TIE_CAPACITY
                + 16 + 4 * min(count, cls.SURVIVOR_CAPACITY) + 2 * (16 + 4 * min(count, pixels)) + 2 * bits)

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
        limit = self.owner.storage_limit
        if limit is None or 16 * n <= limit:
            return [(0, n)]
        stride = (limit // 16 - 64) // 64 * 64
        if stride < 64:
            raise ValueError(f"a storage buffer limit of {limit} bytes holds no window of spheres")
        return [(base, min(stride, n - base)) for base in range(0, n, stride)]

    def _bind_window(self, base: int, owned: int) -> None:
        size = 16 * min(owned + 64, self.count - base)
        self.owner.instances.bind_to_storage_buffer(0, offset=16 * base, size=size)

    # -- the frame --------------------------------------------------------------
    def draw(self, view: View) -> None:
        frame = self._begin(view)
        seen = self._cast(frame)
        self._settle_ties(frame)
        self._resolve(frame)
        if seen is not None:                # the spheres this frame shows, for the next
            self.shown.record(view, seen, frame.rect)
        self._draw_wide(frame)

    def _begin(self, view: View) -> _Frame:
        """The frame size's buffers, the groups in this frame's order, the clears and bindings."""
        owner, cam = self.owner, view.camera
        size = (cam.width, cam.height)
        tiles_x, tiles_y = -(-cam.width // 8), -(-cam.height // 8)
        if size not in self._frame_buffers:
            self._frame_buffers[size] = (owner.reserve(4 * cam.width * cam.height),
                                         owner.reserve(4 * cam.width * cam.height),
                                         owner.reserve(4 * tiles_x * tiles_y),
                                         owner.reserve(4 * tiles_x * tiles_y),
                                         owner.reserve(4 * tiles_x * tiles_y))
        depth, index, tiles, tile_marks, tile_list = self._frame_buffers[size]
        capacity = min(self.count, self.BIG_CAPACITY)
        windows = self.windows()
        if self._big is None:
            self._big = owner.reserve(16 + 4 * capacity)
            self._won = owner.reserve(4 * (-(-self.count // 32)))
            self._groups = owner.reserve(8 * len(self.cells.flat))
            self._group_bounds = owner.buffer(self.bounds)
            # a culled phase's groups left by the group cull: its DispatchIndirectCommand, then
            # (at LIVE_OFFSET) the groups
            self._live = owner.reserve(self.LIVE_OFFSET + 8 * len(self.cells.flat))
            self._commands = owner.reserve(4 * 8 * len(windows))
            self._ties = owner.reserve(16 + 16 * self.TIE_CAPACITY)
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
        self._groups.write(groups.tobytes())
        # The repair's indirect commands, disarmed (no instance, no work group in y) until the
        # resolve marks a pixel: per window a DrawArraysIndirectCommand (moderngl's 20-byte
        # stride), then per window a DispatchIndirectCommand.
        self._commands.write(np.concatenate([np.tile(np.array([4, 0, 0, 0, 0], dtype=np.uint32), len(windows)),
                                             np.stack([ends - starts, np.zeros_like(ends), np.ones_like(ends)],
                                                      axis=1).astype(np.uint32).ravel()]).tobytes())
        # cleared: nothing drawn (orthographic depth runs the other way, camera.py)
        raw = owner.raw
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
        view_from_object = gl_matrix(view.view_from(owner.world_from_object))
        camera_uniforms = {k: view.uniforms[k] for k in ("u_half_extent", "u_resolution", "u_near", "u_far",
                                                          "u_depth_scale", "u_clip_from_view")}
        common = dict(**camera_uniforms, u_view_from_object=view_from_object, u_big_capacity=capacity,
                      u_max_side=owner.max_side, u_tiles_x=tiles_x, u_tie_capacity=self.TIE_CAPACITY)
        return _Frame(view, windows, starts, ends, (tiles_x, tiles_y), (depth, index, tiles, tile_marks, tile_list),
                      view.screen_rect(*self.owner.obj.bounds()), camera_uniforms, common, view_from_object,
                      material_setup(view, owner.obj.material))

    def _cast(self, frame: _Frame) -> dict | None:
        """The depth passes. Returns the frame size's lists of shown spheres where this frame
        draws by them (dense sets of large spheres, one window), else None."""
        view, cam = frame.view, frame.view.camera
        tiles_x, tiles_y = frame.tiles
        camera_uniforms, common = frame.camera_uniforms, frame.common
        late = {"SPLAT_LATE_STORES": None} if self.LATE_STORES else {}
        reduce = self.programs.compute(self.TILES, view.defines)
        group_cull = self.programs.compute(self.GROUPS, view.defines)
        rect = frame.rect
        overdraw = self.cells.overdraw(cam, rect)
        dense = overdraw >= self.CULL_OVERDRAW
        phases = self.PHASES if dense else self.PHASES_THIN
        # dense sets of spheres of a few pixels and more: the culled phases compacted, and the spheres
        # the last frame showed drawn first (tiny spheres cost more in the extra passes than they save)
        area = float(rect[2] * rect[3]) if rect is not None else float(cam.width * cam.height)
        compacted = dense and overdraw * area / self.count >= self.COMPACT_PIXELS
        seen = self.shown.buffers((cam.width, cam.height)) \
            if compacted and self.TWO_PHASE and len(frame.windows) == 1 else None
        listed = seen is not None and seen["last"] is not None
        skip = {"SPLAT_SKIP_LISTED": None} if listed else {}
        splat = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 0, **skip, **late})
        cast_list = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 0, "SPLAT_LISTED": None,
                                                       **late}) if compacted else None
        compact = self.programs.compute(self.SPLAT, {**view.defines, "SPLAT_PASS": 0, "SPLAT_COMPACT": None, **skip,
                                                     **late}) if self.COMPACT and compacted else None
        # (within one storage block, as the windows are)
        limit = self.owner.storage_limit
        survivors_capacity = min(self.count, self.SURVIVOR_CAPACITY, (limit - 16) // 4 if limit else self.count)
        if compacted and self._survivors is None:
            self._survivors = self.owner.reserve(16 + 4 * survivors_capacity)
        if compacted:
            self._survivors.bind_to_storage_buffer(13)
        if listed:                          # first the spheres the last frame showed, unculled
            self.owner.instances.bind_to_storage_buffer(0)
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
                if self.GROUP_CULL:
                    # the groups whose bounds lie in view (and, culling, that the tiles do not
                    # hide), then their spheres one by one
                    self._live.write(EMPTY_LIST)
                    group_cull.set(**camera_uniforms, u_view_from_object=frame.view_from_object, u_tiles_x=tiles_x,
                                   u_group_offset=first, u_group_count=last - first, u_cull=int(cull))
                    group_cull.prog.run(-(-(last - first) // 64))
                    self.ctx.memory_barrier()
                    self._live.bind_to_storage_buffer(5, offset=self.LIVE_OFFSET)
                offset = 0 if self.GROUP_CULL else first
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
        if self.GROUP_CULL:
            program.prog.run_indirect(self._live)
        else:
            program.prog.run(count)

    def _settle_ties(self, frame: _Frame) -> None:
        """The ties the depth pass listed: the larger index where their depth stayed."""
        ties = self.programs.compute(self.TIES, frame.view.defines)
        for base, owned in frame.windows:
            self._bind_window(base, owned)
            ties.set(**frame.camera_uniforms, u_view_from_object=frame.view_from_object, u_sphere_base=base,
                     u_sphere_owned=owned, u_tie_capacity=self.TIE_CAPACITY)
            ties.prog.run_indirect(self._ties)
        self.ctx.memory_barrier()

    def _resolve(self, frame: _Frame) -> None:
        """The resolve, window by window, then the repair and its draw: no work unless the
        resolve marked a pixel."""
        owner, view, windows = self.owner, frame.view, frame.windows
        defines, uniforms = frame.material
        shared = dict(**view.uniforms, **uniforms, u_object_id=owner.object_id,
                      u_view_from_object=frame.view_from_object, u_tiles_x=frame.tiles[0], u_windows=len(windows))
        self.ctx.scissor = frame.rect
        try:
            mark_all = {"RESOLVE_MARK_ALL": None} if self.MARK_EVERY_PIXEL else {}
            resolve = self.programs.get(self.FULL_SCREEN, self.RESOLVE, {**view.defines, **defines, **mark_all},
                                        version=COMPUTE_VERSION)
            for base, owned in windows:
                self._bind_window(base, owned)
                resolve.set(**shared, u_sphere_base=base, u_sphere_owned=owned, u_tie_capacity=self.TIE_CAPACITY)
                owner.vertex_array(resolve, []).render(moderngl.TRIANGLES, vertices=3)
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
                owner.vertex_array(repaired, []).render_indirect(self._commands, moderngl.TRIANGLE_STRIP, count=1,
                                                                 first=w)
        finally:
            self.ctx.scissor = None

    def _draw_wide(self, frame: _Frame) -> None:
        """The spheres wider than ``max_side`` by indirect instanced quads, their count left on
        the GPU (no read back, no stall); where their list overflowed (only possible beyond
        ``BIG_CAPACITY`` spheres), the whole set by quads."""
        owner, view = self.owner, frame.view
        if self.count > self.BIG_CAPACITY and self.wide_spheres() > self.BIG_CAPACITY:
            owner.draw_raster(view)
            return
        defines, uniforms = frame.material
        quads = self.programs.get(owner.VERTEX, owner.FRAGMENT,
                                  {**view.defines, **defines, "SPHERES_PULLED": None}, version=COMPUTE_VERSION)
        for base, owned in frame.windows:
            self._bind_window(base, owned)
            quads.set(**view.uniforms, **uniforms, u_object_id=owner.object_id,
                      u_view_from_object=frame.view_from_object, u_sphere_base=base, u_sphere_owned=owned)
            owner.vertex_array(quads, []).render_indirect(self._big, moderngl.TRIANGLE_STRIP, count=1)

    def wide_spheres(self) -> int:
        """How many spheres the last frame sent to the quads (reads the GPU's counter)."""
        if self._big is None:
            return 0
        return int(np.frombuffer(self._big.read(4, offset=4), dtype=np.uint32)[0])
