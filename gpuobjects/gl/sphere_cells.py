"""The order a sphere set is stored and cast in by the splat path
(gpuobjects/gl/sphere_splat.py): a grid of cells, each cell's spheres in work
groups of up to 64, and a bounding sphere per group for the group cull
(``passes/spheres_groups.comp``). Computed once per upload, on the CPU; per
frame, the overdraw estimate that picks the frame's culling phases."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..primitives import SphereSet


@dataclass(frozen=True)
class SetCells:
    """A sphere set sorted into a grid of cells, the order the splat path works in.

    order : (N,) int64, the set's sphere at each position of the sorted copy
    centers : (C, 3) float64, the cells' centres
    groups : list of C (G_c, 2) uint32, per cell its work groups: first sphere
        (in sorted order), count <= 64
    flat : (G, 2) uint32, the same groups as one array, count | group id << 8
    group_cells : (G,) int64, each group's cell
    r2 : (C,) float64, per cell the sum of its spheres' squared radii (the
        frame's overdraw estimate)
    """

    order: np.ndarray
    centers: np.ndarray
    groups: list
    flat: np.ndarray
    group_cells: np.ndarray
    r2: np.ndarray

    @classmethod
    def of(cls, obj: SphereSet, cell_spheres: int) -> "SetCells":
        """About ``cell_spheres`` spheres per cell, at most 32 cells an axis."""
        n = len(obj)
        dim = int(np.clip(round((n / cell_spheres) ** (1.0 / 3.0)), 1, 32))
        lo, hi = obj.bounds()
        size = np.maximum(hi - lo, 1e-300)
        ijk = np.clip(((obj.centers - lo) / size * dim).astype(np.int64), 0, dim - 1)
        cell = (ijk[:, 2] * dim + ijk[:, 1]) * dim + ijk[:, 0]
        order = np.argsort(cell, kind="stable")
        counts = np.bincount(cell, minlength=dim ** 3)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        grid = (np.arange(dim) + 0.5) / dim
        gz, gy, gx = np.meshgrid(grid, grid, grid, indexing="ij")
        centers = lo + size * np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
        groups = []
        for start, count in zip(starts, counts):
            firsts = np.arange(start, start + count, 64)
            groups.append(np.stack([firsts, np.minimum(64, start + count - firsts)], axis=1).astype(np.uint32))
        flat = np.concatenate(groups)
        flat[:, 1] |= np.arange(len(flat), dtype=np.uint32) << 8
        cell_of = np.repeat(np.arange(len(groups)), [int(g[:, 1].sum()) for g in groups])
        r2 = np.bincount(cell_of, weights=obj.radii[order] ** 2, minlength=len(groups))
        group_cells = np.repeat(np.arange(len(groups)), [len(g) for g in groups])
        return cls(order, centers, groups, flat, group_cells, r2)

    def overdraw(self, camera, rect) -> float:
        """The spheres' projected area over the set's screen rectangle ``rect`` (x, y, w, h;
        None: the whole view; :meth:`~gpuobjects.gl.view.View.screen_rect`). Perspective: per
        cell, its squared radii at the cell's depth; orthographic: at scale."""
        cam = camera
        area = float(rect[2] * rect[3]) if rect is not None else float(cam.width * cam.height)
        if cam.orthographic:
            scale = cam.height / cam.view_height
            projected = np.pi * scale ** 2 * self.r2.sum()
        else:
            depth = np.maximum((self.centers - cam.eye) @ cam.forward, cam.near)
            focal = 0.5 * cam.height / np.tan(np.radians(cam.fov_y) / 2.0)
            projected = np.pi * focal ** 2 * float((self.r2 / depth ** 2).sum())
        return projected / max(area, 1.0)


def group_bounds(packed: np.ndarray, groups: np.ndarray, chunk: int = 1 << 14) -> np.ndarray:
    """(G, 4) float32: per group (the groups tile the sorted set in order), a sphere holding
    every sphere of it (centre - anchor, radius), from the middle of their centres' box,
    widened by 1e-5 of its reach for float32 rounding on the GPU. ``chunk`` groups at a time
    (float64 temporaries of a whole 1e7 set would add 0.7 GB)."""
    out = np.empty((len(groups), 4), dtype=np.float32)
    for g0 in range(0, len(groups), chunk):
        part = groups[g0:g0 + chunk]
        base = int(part[0, 0])
        counts = (part[:, 1] & 0xFF).astype(np.int64)
        starts = part[:, 0].astype(np.int64) - base
        spheres = packed[base:base + int(counts.sum())]
        c = spheres[:, :3].astype(np.float64)
        mid = 0.5 * (np.minimum.reduceat(c, starts, axis=0) + np.maximum.reduceat(c, starts, axis=0))
        reach = np.linalg.norm(c - np.repeat(mid, counts, axis=0), axis=1) + spheres[:, 3]
        radius = np.maximum.reduceat(reach, starts)
        radius += 1e-5 * (radius + np.abs(mid).max(axis=1))
        out[g0:g0 + chunk, :3] = mid
        out[g0:g0 + chunk, 3] = radius
    return out
