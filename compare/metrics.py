"""What the sweep measures of a frame: its image errors against the float64 twin.

The image metrics (:func:`image_metrics`) give the sweep's silhouette, depth,
normal and colour columns (the columns: :mod:`gpuobjects.compare.sweep`); a
mesh's distance from the true surface, its ``geom_err_*`` columns, is the
mesh path's own (:func:`gpuobjects.primitives.meshing.geometric_error`, each
kind's ``distance``).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage


# -- image metrics ------------------------------------------------------------------
def rays_at(camera, col, row):
    """World-space primary rays through window points (``col``, ``row`` in
    pixels from the top-left corner; pixel centres are at .5)."""
    w, h = camera.resolution
    x = 2.0 * np.asarray(col, dtype=np.float64) / w - 1.0
    y = 1.0 - 2.0 * np.asarray(row, dtype=np.float64) / h
    hx, hy = camera.half_extent
    r = camera.world_from_view()[:3, :3]
    if camera.orthographic:
        origins = np.stack([x * hx, y * hy, np.zeros_like(x)], axis=-1) @ r.T + camera.eye
        dirs = np.broadcast_to(-r[:, 2], origins.shape).copy()
    else:
        dirs = np.stack([x * hx, y * hy, -np.ones_like(x)], axis=-1)
        dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
        dirs = dirs @ r.T
        origins = np.broadcast_to(camera.eye, dirs.shape).copy()
    return origins, dirs


def covered(scene, camera, col, row) -> np.ndarray:
    """Whether the twin sees any object through window points (col, row)."""
    o, d = rays_at(camera, col, row)
    cos = d @ camera.forward
    hit = np.zeros(len(o), dtype=bool)
    for obj in scene.objects:
        t, _, _ = obj.first_hit(o, d, camera.near / cos, camera.far / cos)
        hit |= np.isfinite(t)
    return hit


def silhouette_error(coverage, truth, scene=None, camera=None, directions=16, steps=14, cap=4000, seed=0):
    """(max, mean) over the pixels whose coverage differs from the twin's of
    the distance in pixels from the pixel centre to the true silhouette.

    With ``scene`` and ``camera`` the distance is found to 1e-4 px by
    bisecting the twin's coverage along ``directions`` directions from each
    such pixel (at most ``cap`` of them, sampled); without them it is the
    whole-pixel distance to the nearest pixel centre the twin classes
    otherwise, less half a pixel."""
    wrong = coverage != truth
    if not wrong.any():
        return 0.0, 0.0
    to_outside = ndimage.distance_transform_edt(truth)
    to_inside = ndimage.distance_transform_edt(~truth)
    whole = np.where(truth, to_outside, to_inside)
    rows, cols = np.nonzero(wrong)
    if scene is None:
        depth = whole[rows, cols] - 0.5
        return float(depth.max()), float(depth.mean())
    if len(rows) > cap:
        pick = np.random.default_rng(seed).choice(len(rows), cap, replace=False)
        rows, cols = rows[pick], cols[pick]
    inside = truth[rows, cols]
    reach = whole[rows, cols] + 1.0
    best = np.full(len(rows), np.inf)
    for a in np.arange(directions) * (2.0 * np.pi / directions):
        lo = np.zeros(len(rows))
        hi = reach.copy()
        far_side = covered(scene, camera, cols + 0.5 + hi * np.cos(a), rows + 0.5 + hi * np.sin(a)) != inside
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            flip = covered(scene, camera, cols + 0.5 + mid * np.cos(a), rows + 0.5 + mid * np.sin(a)) != inside
            hi = np.where(flip, mid, hi)
            lo = np.where(flip, lo, mid)
        best = np.minimum(best, np.where(far_side, hi, np.inf))
    best = np.where(np.isfinite(best), best, reach)
    return float(best.max()), float(best.mean())


def edges(ids, depth, normal=None):
    """Pixels next to the twin's silhouettes, depth jumps (2 %) and, given
    normals, creases (normals 20 degrees apart), dilated by one pixel."""
    d = np.where(np.isfinite(depth), depth, 1e30)
    n = np.nan_to_num(normal) if normal is not None else np.zeros((*d.shape, 3))
    edge = np.zeros(ids.shape, dtype=bool)
    for axis in (0, 1):
        a = np.take(d, range(d.shape[axis] - 1), axis)
        b = np.take(d, range(1, d.shape[axis]), axis)
        ia = np.take(ids, range(ids.shape[axis] - 1), axis)
        ib = np.take(ids, range(1, ids.shape[axis]), axis)
        na = np.take(n, range(n.shape[axis] - 1), axis)
        nb = np.take(n, range(1, n.shape[axis]), axis)
        crease = (np.einsum("...k,...k->...", na, nb) < np.cos(np.radians(20.0))) if normal is not None else False
        jump = (np.abs(a - b) > 0.02 * np.minimum(a, b)) | (ia != ib) | crease
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis] = slice(0, -1)
        hi[axis] = slice(1, None)
        edge[tuple(lo)] |= jump
        edge[tuple(hi)] |= jump
    return ndimage.binary_dilation(edge)


COVERAGE_SUB = 8
"""Sub-pixel rays per side of the twin's area coverage (:func:`coverage_error`)."""


def coverage_error(frame, ref, scene, camera, sub: int = COVERAGE_SUB) -> tuple[float, float]:
    """Mean and max ``|alpha - area coverage|`` over the pixels next to the twin's silhouette:
    the frame's alpha (a fraction at N samples, 0 or 1 at one) against the share of the
    pixel's area the true object covers, by ``sub`` x ``sub`` twin rays in each. (0, 0) without
    a scene or where the frame has no silhouette."""
    if scene is None or camera is None:
        return 0.0, 0.0
    truth = ref.coverage
    band = ndimage.binary_dilation(truth) & ndimage.binary_dilation(~truth)
    rows, cols = np.nonzero(band)
    if len(rows) == 0:
        return 0.0, 0.0
    area = np.zeros(len(rows))
    for i in range(sub):
        for j in range(sub):
            area += covered(scene, camera, cols + (j + 0.5) / sub, rows + (i + 0.5) / sub)
    area /= sub * sub
    err = np.abs(frame.color[rows, cols, 3].astype(np.float64) - area)
    return float(err.mean()), float(err.max())


def image_metrics(frame, ref, scene=None, camera=None) -> dict:
    truth = ref.coverage
    s_max, s_mean = silhouette_error(frame.coverage, truth, scene, camera)
    same = frame.coverage & truth & ~edges(ref.object_id, ref.depth, ref.normal)
    out = dict(silhouette_err_px=s_max, silhouette_err_px_mean=s_mean, depth_err_rel_max=0.0,
               normal_err_deg_max=0.0)
    if same.any():
        out["depth_err_rel_max"] = float((np.abs(frame.depth[same] - ref.depth[same]) / ref.depth[same]).max())
        a = frame.normal[same].astype(np.float64)
        a /= np.linalg.norm(a, axis=-1, keepdims=True)
        cos = np.clip(np.einsum("rk,rk->r", a, ref.normal[same]), -1.0, 1.0)
        out["normal_err_deg_max"] = float(np.degrees(np.arccos(cos)).max())
    either = frame.coverage | truth
    diff = frame.color[either, :3] - ref.color[either, :3]
    out["color_rmse"] = float(np.sqrt(np.mean(diff ** 2))) if either.any() else 0.0
    out["coverage_err_mean"], out["coverage_err_max"] = coverage_error(frame, ref, scene, camera)
    return out
