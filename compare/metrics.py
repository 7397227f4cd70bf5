"""What the sweep measures: a frame's image errors against the float64 twin,
and a mesh's geometric distance from the true surface.

The image metrics (:func:`image_metrics`) give the sweep's silhouette, depth,
normal and colour columns; the geometric ones (:func:`geometric_error`) its
``geom_err_*`` columns (the columns: :mod:`gpuobjects.compare.sweep`).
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
    return out


# -- geometric metrics ------------------------------------------------------------
def surface_distance(obj, points) -> np.ndarray:
    """Unsigned distance from points to the primitive's surface: exact for
    spheres, boxes and planar shapes' planes within them; elsewhere the
    first-order |f| / |grad f| of the implicit form (exact on the surface's
    tangent plane, which is where tessellation error lives)."""
    from ..primitives import Box, Circle, Parallelogram, Quadric, Sphere, Triangle

    p = np.asarray(points, dtype=np.float64)
    if isinstance(obj, Sphere):
        return np.abs(np.linalg.norm(p - obj.center, axis=1) - obj.radius)
    if isinstance(obj, Box):
        local = np.abs((p - obj.center) @ obj.axes.T) - obj.half_extents
        outside = np.linalg.norm(np.maximum(local, 0.0), axis=1)
        return np.where(np.all(local <= 0.0, axis=1), -local.max(axis=1), outside)
    if isinstance(obj, (Circle, Triangle, Parallelogram)):
        n = obj.normal / np.linalg.norm(obj.normal)
        origin = obj.center if isinstance(obj, Circle) else np.asarray(
            obj.vertices[0] if isinstance(obj, Triangle) else obj.corner)
        return np.abs((p - origin) @ n)
    if isinstance(obj, Quadric):
        g = np.linalg.norm(2.0 * obj.gradient(p), axis=1)
        d = np.abs(obj.f(p)) / np.maximum(g, 1e-300)
        if obj.bounds_box is not None:
            lo, hi = obj.bounds_box
            box = np.max(np.maximum(lo - p, p - hi), axis=1)
            d = np.where(np.abs(box) < d, np.abs(box), d) if obj.capped else d
        return d
    from ..primitives import Cone

    if isinstance(obj, Cone):
        return _axial_distance(obj, p)
    return _distance_by_hits(obj, p)


def _segment_distance(q, a, b):
    """Distance from 2D points q (N, 2) to the segment a-b."""
    ab = b - a
    t = np.clip(((q - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
    return np.linalg.norm(q - (a + t[:, None] * ab), axis=1)


def _axial_distance(obj, p):
    """Exact distance to a capped (or open) truncated cone or cylinder: in
    the half-plane of (distance along the axis, distance from it) the surface
    is the trapezoid's outline, its segments' distances are exact."""
    axis = obj.end - obj.start
    length = np.linalg.norm(axis)
    a = axis / length
    rel = p - obj.start
    s = rel @ a
    radial = np.linalg.norm(rel - s[:, None] * a, axis=1)
    q = np.stack([s, radial], axis=1)
    r0, r1 = obj.radii
    d = _segment_distance(q, np.array([0.0, r0]), np.array([length, r1]))
    if obj.capped:
        d = np.minimum(d, _segment_distance(q, np.array([0.0, 0.0]), np.array([0.0, r0])))
        d = np.minimum(d, _segment_distance(q, np.array([length, 0.0]), np.array([length, r1])))
    return d


def _distance_by_hits(obj, p):
    """Distance to the surface from points near it: the nearest crossing of
    six axis lines through each point (an upper bound, tight near the surface)."""
    best = np.full(len(p), np.inf)
    for axis in np.vstack([np.eye(3), -np.eye(3)]):
        d = np.broadcast_to(axis, p.shape).copy()
        t, _ = obj.hits(p, d)
        t = np.where(t >= 0.0, t, np.inf)
        best = np.minimum(best, t.min(axis=1))
    return best


def geometric_error(obj, mesh, samples=20000, seed=0) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    pts = np.vstack([mesh.vertices, mesh.triangles_center])
    if len(pts) > samples:
        pts = pts[rng.choice(len(pts), samples, replace=False)]
    d_mesh = surface_distance(obj, pts)
    lo, hi = obj.bounds()
    center, radius = 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo)
    d = rng.normal(size=(4096, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = center - 3.0 * radius * d + 0.6 * radius * rng.uniform(-1, 1, (4096, 3))
    t, _, _ = obj.first_hit(o, d, np.zeros(len(o)), np.full(len(o), 10.0 * radius))
    hit = np.isfinite(t)
    d_true = np.zeros(0)
    if hit.any():
        d_true = distance_to_mesh(mesh, (o[hit] + t[hit, None] * d[hit])[:2000])
    both = np.concatenate([d_mesh[np.isfinite(d_mesh)], d_true])
    return float(both.max()), float(both.mean())


def distance_to_mesh(mesh, points, k=24, samples=200_000, seed=0) -> np.ndarray:
    """Distance from points to a triangle mesh: the exact point-triangle
    distance to the candidate triangles under the k nearest of ``samples``
    (at least 40 per triangle) area-weighted surface samples, their edge
    neighbours, and under the k nearest triangle centres
    (scipy's KD-tree; long thin triangles such as a cylinder's sides and a
    fan's spokes are found by their samples, not their centres)."""
    import trimesh
    from scipy.spatial import cKDTree

    samples = int(min(max(samples, 40 * len(mesh.faces)), 4_000_000))
    pts, faces = trimesh.sample.sample_surface(mesh, samples, seed=seed)
    k1 = min(k, len(pts))
    k2 = min(k, len(mesh.faces))
    _, a = cKDTree(pts).query(points, k=k1)
    _, b = cKDTree(mesh.triangles_center).query(points, k=k2)
    cand = np.hstack([np.asarray(faces)[np.asarray(a).reshape(len(points), k1)],
                      np.asarray(b).reshape(len(points), k2)])
    # and the faces sharing an edge with a candidate (a point over a quad's
    # diagonal has its samples on the other half)
    pairs = np.asarray(mesh.face_adjacency)
    if len(pairs):
        both = np.vstack([pairs, pairs[:, ::-1]])
        both = both[np.argsort(both[:, 0], kind="stable")]
        first = np.searchsorted(both[:, 0], both[:, 0])
        slot = np.arange(len(both)) - first
        keep = slot < 3
        neighbours = np.tile(np.arange(len(mesh.faces))[:, None], (1, 3))
        neighbours[both[keep, 0], slot[keep]] = both[keep, 1]
        cand = np.hstack([cand, neighbours[cand].reshape(len(points), -1)])
    tri = mesh.triangles[cand].reshape(-1, 3, 3)
    rep = np.repeat(points, cand.shape[1], axis=0)
    closest = trimesh.triangles.closest_point(tri, rep)
    return np.linalg.norm(closest - rep, axis=1).reshape(len(points), -1).min(axis=1)
