"""What the planar GPU Objects share (circle, triangle, parallelogram, conic).

Each is one-sided in geometry but lit on the side it is seen from; its
outward normal (the ``normal`` attachment) is the plane normal it defines:
``normal`` for a circle, ``(v1 - v0) x (v2 - v0)`` for a triangle,
``edge1 x edge2`` for a parallelogram and ``u x v`` for a conic. Their
bounding area is the shape's own outline in its plane, widened outward by
half a pixel (the paper's "one pixel wider triangle", an octagon around a
circle, a rectangle around a conic's region).
"""

from __future__ import annotations

import numpy as np


def plane_hit(origins, dirs, point, normal):
    """Where lines meet the plane through ``point``: ``t`` (R,), NaN if parallel,
    and the hit relative to ``point`` (R, 3) (what the GLSL ``plane_hit`` gives)."""
    den = dirs @ normal
    with np.errstate(invalid="ignore", divide="ignore"):
        t = ((point - origins) @ normal) / den
        t = np.where(den == 0.0, np.nan, t)
        rel = (origins - point) + t[:, None] * dirs
    return t, rel


def one_hit(t, inside, normal):
    t = np.where(inside & np.isfinite(t), t, np.inf)
    n = np.where(np.isfinite(t)[:, None], normal, np.nan)
    return t[:, None], n[:, None, :]


def dual_basis(u, v):
    """Vectors u*, v* in the plane of u, v with u*.u = v*.v = 1, u*.v = v*.u = 0."""
    g = np.array([[u @ u, u @ v], [u @ v, v @ v]])
    gi = np.linalg.inv(g)
    return gi[0, 0] * u + gi[0, 1] * v, gi[1, 0] * u + gi[1, 1] * v


def watertight_triangle(origins, dirs, p0, p1, p2):
    """Woop et al. 2013, float64, both sides: ``t`` (R,) of the hit or NaN.

    The ray is permuted so its largest direction component is z, sheared to
    +z, and the three 2D edge functions are evaluated on the vertices
    relative to the origin; a hit needs all three of one sign. Edges shared
    by two triangles are never missed by both.
    """
    kz = np.argmax(np.abs(dirs), axis=1)
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    rows = np.arange(len(dirs))
    flip = dirs[rows, kz] < 0.0
    kx, ky = np.where(flip, ky, kx), np.where(flip, kx, ky)
    dz = dirs[rows, kz]
    sx, sy, sz = dirs[rows, kx] / dz, dirs[rows, ky] / dz, 1.0 / dz
    pts = []
    for p in (p0, p1, p2):
        a = p - origins
        az = a[rows, kz]
        pts.append((a[rows, kx] - sx * az, a[rows, ky] - sy * az, sz * az))
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = pts
    u = cx * by - cy * bx
    v = ax * cy - ay * cx
    w = bx * ay - by * ax
    miss = ((u < 0) | (v < 0) | (w < 0)) & ((u > 0) | (v > 0) | (w > 0))
    det = u + v + w
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (u * az + v * bz + w * cz) / det
    return np.where(miss | (det == 0.0), np.nan, t)


def plane_distance(points, origin, normal) -> np.ndarray:
    """|distance| from points to the plane through ``origin`` with unit ``normal``
    (the flat shapes' mesh error lies in their plane's outline, not off it)."""
    return np.abs((np.asarray(points, dtype=np.float64) - origin) @ normal)


def sliver_focus(obj, center):
    """The point and zoom that make a 1e-6-wide sliver span tens of pixels (the stress matrix)."""
    lo, hi = obj.bounds()
    return center, 0.5 * float(np.linalg.norm(hi - lo)) / 4e-6


__all__ = ["dual_basis", "one_hit", "plane_distance", "plane_hit", "sliver_focus", "watertight_triangle"]
