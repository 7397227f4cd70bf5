"""The order a sphere set is stored and cast in by the splat path
(gpuobjects/gl/sphere_splat.py): a grid of cells, each cell's spheres in work
groups of up to 64, and a bounding sphere per group for the group cull
(``passes/spheres_groups.comp``) and for the points path's quads
(:func:`point_groups`). Computed once per upload, on the CPU; per frame, the
overdraw estimate that picks the frame's culling phases, and the groups the
points path's quads can leave out."""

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
        return cls.of_spheres(obj.centers, obj.radii, *obj.bounds(), cell_spheres)

    @classmethod
    def of_spheres(cls, centers: np.ndarray, radii: np.ndarray, lo, hi, cell_spheres: int) -> "SetCells":
        """The cells of any spheres within the box ``lo``, ``hi``: a sphere set's, or the
        bounding spheres of an instanced set's members (:mod:`gpuobjects.gl.set_splat`)."""
        n = len(centers)
        dim = int(np.clip(round((n / cell_spheres) ** (1.0 / 3.0)), 1, 32))
        size = np.maximum(hi - lo, 1e-300)
        ijk = np.clip(((centers - lo) / size * dim).astype(np.int64), 0, dim - 1)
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
        r2 = np.bincount(cell_of, weights=radii[order] ** 2, minlength=len(groups))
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


def point_groups(bounds: np.ndarray, view_from_object: np.ndarray, camera, max_size: float) -> np.ndarray:
    """(G,) bool: the work groups (``bounds``, :func:`group_bounds`) all of whose spheres the
    points path surely draws as points (``sphere_as_point`` in ``primitives/sphere_splat.glsl``,
    with margins far beyond float32 rounding), so that its quads can leave them out. A sphere
    inside a group's bounding sphere projects inside the bound's projection, so its box of
    pixels lies inside the bound's box: the bound wholly beyond near and before far, its box
    two pixels inside the viewport (each sphere's box, and so its centre, with it) and two
    pixels under ``max_size`` wide, in float64 by ``splat_box``'s formulas."""
    cam = camera
    res = np.array([cam.width, cam.height], dtype=np.float64)
    c = bounds[:, :3].astype(np.float64) @ view_from_object[:3, :3].T + view_from_object[:3, 3]
    r = bounds[:, 3].astype(np.float64)
    depth = -c[:, 2]
    ok = (depth - r >= cam.near * (1.0 + 1e-3)) & (depth + r <= cam.far * (1.0 - 1e-3))
    scale = 0.5 * res / cam.half_extent                                # pixels per unit of slope (or length)
    if cam.orthographic:
        lo = (c[:, :2] - r[:, None]) * scale + 0.5 * res
        hi = (c[:, :2] + r[:, None]) * scale + 0.5 * res
    else:
        # the tangent lines through the eye per screen axis (Mara and McGuire 2013); where the
        # near test fails the values are not used
        d, rr = np.maximum(depth, r * (1.0 + 1e-3) + 1e-300)[:, None], r[:, None]
        t = np.sqrt(c[:, :2] ** 2 + (d - rr) * (d + rr))
        lo = (t * c[:, :2] - rr * d) / (t * d + rr * c[:, :2]) * scale + 0.5 * res
        hi = (t * c[:, :2] + rr * d) / (t * d - rr * c[:, :2]) * scale + 0.5 * res
    ok &= np.all(lo >= 2.0, axis=1) & np.all(hi <= res - 2.0, axis=1)
    ok &= (hi - lo).max(axis=1) + 1.0 + 2.0 / 64.0 + 2.0 <= max_size
    return ok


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
