"""Sets as exact occluders (docs/shadows.md): the members of a frame's sphere, cylinder and
ellipsoid sets (a molecule's atoms and bonds among them) in one grid of cells, which an exact
shadow ray walks cell by cell from its point towards the light
(``shaders/lighting/set_occluders.glsl``), testing only the members listed in the cells it
crosses by their kind's own routine, and stopping at the first it meets. Without it a set cast
through a map of its own, its shadows' edges as coarse as the map's texels and the thin gaps
between its members lost.

Each member is its kind's rows (``occluder_rows`` of :class:`~gpuobjects.primitives.SphereSet`,
:class:`~gpuobjects.primitives.CylinderSet`, :class:`~gpuobjects.primitives.ellipsoids.EllipsoidSet`:
1, 2 and 3 ``vec4``) from the grid's corner, listed in every cell its bounding sphere's box
reaches; an entry is the member's first row and its kind (:data:`KINDS`) in the top two bits.
Built once per uploaded scene and set of occluding sets, on the CPU (:meth:`OccluderGrid.of`);
kept on the GPU in three storage buffers (:data:`BINDINGS`). A frame that has no set under an
exact light makes none of it: no define, no buffer.

Twin: :func:`gpuobjects.reference.light_visibility` (every object of the scene casts there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BINDINGS = (18, 19, 20)
"""The storage bindings of the rows, the cells and the entries (above every pass's own, 0 to
17: ``shaders/lighting/set_occluders.glsl`` names the same)."""
DOUBLE_BINDING = 21
"""The binding of the rows' float32 residuals (float64 less float32), added to them in double
under ``SHADOW_PRECISE``: a frame zoomed past float32's rounding of the members, cast against
them to 48 bits as the sets themselves are drawn in double then. Two float32 halves, not a
``dvec4``: the residuals' buffer is no larger than the rows', so within the same storage block
size."""
STORAGE = (DOUBLE_BINDING + 1, 12)
"""What a frame that walks the grid binds at once: binding points up to 21, and at most 12
storage blocks in a fragment shader (the splat paths' resolve's 8 and the grid's 4,
:data:`gpuobjects.gl.device.SPLAT_STORAGE`; tests/test_shadows.py reads the shaders to hold
this to them). A context with fewer casts the sets through the map (``Shadows.set_grid``)."""
KINDS = ("spheres", "cylinders", "ellipsoids")
"""The member kinds, by their code in an entry's top two bits (``OCC_SETS_HAS_<KIND>``)."""
KIND_SHIFT = 30
CELL_MEMBERS = 0.5
"""Members' centres a cell holds, on average over the grid's box: fewer cells walk longer
lists, more cells walk more steps. Frames under an exact light, llvmpipe, 2026-12-25 (ms at
0.25 / 0.5 / 1 / 2): the ball and stick molecule 154 / 170 / 218 (and 278 at 4), the bunny's
spheres 97 / 96 / 99 / 116, the 36,597-atom molecule 74 / 69 / 71 / 81."""
CELL_RADII = 2.0
"""A cell's side is at least this many of the members' median bounding radius: a walk tests
about (side + 2 radii)^3 / side of members per unit of density and length, least at a side of
one radius, where a member is listed in 27 cells; at two, 8, for a sixth more tests."""
MAX_DIM = 128
"""Cells along an axis at most (a ray crosses at most the sum of the three)."""
PAD = 1e-3
"""A member is listed in every cell its bounding sphere's box, grown by this share of a cell,
overlaps: the walk steps cells in float32 and may read the neighbour of a boundary it crosses
within rounding."""


def member_sets(obj) -> tuple:
    """The sets ``obj`` casts by: itself, or a molecule's parts (its atoms and bonds)."""
    return tuple(getattr(obj, "parts", (obj,)))


@dataclass(frozen=True)
class OccluderGrid:
    """The members of the sets of objects ``objects`` (each a set or a molecule) in one grid.

    origin : (3,) float64, the grid's lowest corner (world)
    cell : (3,) float64, a cell's size
    dims : (3,) int, cells along x, y, z
    rows : (R, 4) float32, every object's members' rows in turn (from ``origin``)
    residuals : (R, 4) float32, what float32 left out of them: rows + residuals in double is
        float64's to 2^-48 of each value
    firsts : (O + 1,) int, the row each object's members begin at (the last: R)
    kinds : tuple of the kinds present (:data:`KINDS`)
    cells : (C, 2) uint32, per cell (x fastest, then y, then z) its first entry and count; with
        more than one kind, (C, 4): its first entry and a count per kind of :data:`KINDS`
        (``OCC_SETS_MIXED``)
    entries : (E,) uint32, the members listed per cell in the cells' order, by kind within a cell
        where there are several: first row | kind << 30
    """

    origin: np.ndarray
    cell: np.ndarray
    dims: np.ndarray
    rows: np.ndarray
    residuals: np.ndarray
    firsts: np.ndarray
    kinds: tuple
    cells: np.ndarray
    entries: np.ndarray

    @classmethod
    def of(cls, objects) -> "OccluderGrid":
        parts = [(i, s) for i, obj in enumerate(objects) for s in member_sets(obj)]
        spheres = [s.instance_spheres() for _, s in parts]
        centers = np.concatenate([c for c, _ in spheres])
        radii = np.concatenate([r for _, r in spheres])
        lo = (centers - radii[:, None]).min(axis=0)
        hi = (centers + radii[:, None]).max(axis=0)
        rows, words, firsts, at = [], [], [0] * (len(objects) + 1), 0
        for i, s in parts:
            r = s.occluder_rows(lo).reshape(len(s), -1, 4)
            kind = KINDS.index(s.TYPE)
            words.append((at + r.shape[1] * np.arange(len(s))) | (kind << KIND_SHIFT))
            rows.append(r.reshape(-1, 4))
            at += len(rows[-1])
            firsts[i + 1] = at
        if at >= 1 << KIND_SHIFT:
            raise ValueError(f"the sets' {at} rows are beyond the grid's 2^{KIND_SHIFT}")
        rows = np.concatenate(rows)
        words = np.concatenate(words).astype(np.uint32)
        extent = hi - lo
        extent = np.maximum(extent, 1e-6 * max(float(extent.max()), 1e-300))
        side = max((float(np.prod(extent)) * CELL_MEMBERS / len(centers)) ** (1.0 / 3.0),
                   CELL_RADII * float(np.median(radii)))
        dims = np.clip(np.ceil(extent / side), 1, MAX_DIM).astype(np.int64)
        cell = extent / dims
        # each member's box of cells, grown by PAD of a cell, then every (member, cell) pair
        pad = PAD * cell
        first = np.clip(np.floor((centers - radii[:, None] - pad - lo) / cell), 0, dims - 1).astype(np.int64)
        last = np.clip(np.floor((centers + radii[:, None] + pad - lo) / cell), 0, dims - 1).astype(np.int64)
        span = last - first + 1
        per = np.prod(span, axis=1)
        owner = np.repeat(np.arange(len(centers)), per)
        local = np.arange(int(per.sum())) - np.repeat(np.cumsum(per) - per, per)
        sx, sy = span[owner, 0], span[owner, 1]
        ijk = first[owner] + np.stack([local % sx, (local // sx) % sy, local // (sx * sy)], axis=1)
        cell_id = (ijk[:, 2] * dims[1] + ijk[:, 1]) * dims[0] + ijk[:, 0]
        kinds = tuple(k for k in KINDS if any(s.TYPE == k for _, s in parts))
        n_cells = int(np.prod(dims))
        if len(kinds) > 1:                     # a cell's members by kind: (first, a count per kind)
            key = cell_id * len(KINDS) + (words[owner] >> KIND_SHIFT)
            order = np.argsort(key, kind="stable")
            per_kind = np.bincount(key, minlength=len(KINDS) * n_cells).reshape(n_cells, len(KINDS))
        else:
            order = np.argsort(cell_id, kind="stable")
            per_kind = np.bincount(cell_id, minlength=n_cells)[:, None]
        counts = per_kind.sum(axis=1)
        starts = np.cumsum(counts) - counts
        head = rows.astype(np.float32)
        return cls(lo, cell, dims, head, (rows - head).astype(np.float32), np.array(firsts), kinds,
                   np.concatenate([starts[:, None], per_kind], axis=1).astype(np.uint32), words[owner[order]])

    def bytes(self) -> int:
        """What the grid takes on the GPU (the residuals, made for a frame in double, apart)."""
        return self.rows.nbytes + self.cells.nbytes + self.entries.nbytes

    def listed(self, cell_index) -> np.ndarray:
        """The entries listed in cell ``cell_index`` (x, y, z): tests."""
        i, j, k = cell_index
        start, *counts = self.cells[(k * self.dims[1] + j) * self.dims[0] + i]
        return self.entries[int(start):int(start) + int(sum(counts))]


def grid_from_world(grid: OccluderGrid) -> np.ndarray:
    """The 4 x 4 float64 translation from world to the grid's coordinates (its corner at 0)."""
    m = np.eye(4)
    m[:3, 3] = -grid.origin
    return m


__all__ = ["BINDINGS", "DOUBLE_BINDING", "KINDS", "STORAGE", "OccluderGrid", "grid_from_world", "member_sets"]
