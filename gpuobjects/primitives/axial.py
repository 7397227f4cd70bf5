"""What cylinders and cones (truncated cones) share: the solid ``|p_perp| <= r(s)``
between the planes through ``start`` and ``end`` perpendicular to the axis,
``r`` linear from ``r0`` at ``start`` to ``r1`` at ``end``.

Functions of plain data, used by :mod:`gpuobjects.primitives.cylinder` and
:mod:`gpuobjects.primitives.cone` (the GLSL twin: ``shaders/primitives/axial.glsl``).
Twin and GLSL solve the same quadratic in the stable form, after moving the
ray origin to the ray's closest approach to the axis midpoint so the
coefficients have the object's scale, not the distance's.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from . import naive
from .base import MeshLevels, perturb, scad_matrix
from .geometry import clipped_region_hits, dot, normalized, quadratic_region, slab_interval


def axis_frame(origins, dirs, start, end):
    """The lines (``origins``, ``dirs`` (R, 3)) seen from their closest approach to the midpoint
    of the axis ``start``-``end``: the unit axis ``a`` and half its length, the shift ``tc``
    (R,) along each line to that approach ``fs`` (R, 3, relative to the midpoint), the
    components of ``fs`` and of the direction along the axis (``fa``, ``da``) and across it
    (``fp``, ``dp``). The axial solids' and the capsule's quadratics are set up in it
    (``AXIS_FRAME`` in ``shaders/primitives/axial.glsl``, the same expressions)."""
    axis = end - start
    length = np.linalg.norm(axis)
    a = axis / length
    # origins - start and end - start are exact for an axis near the origins (as far from the
    # world origin as you like); the midpoint 0.5 (start + end) itself rounds at the
    # coordinates' size (2e-9 at 1e7, a 1e-9 error in t there).
    f = (origins - start) - 0.5 * axis
    tc = -dot(f, dirs)
    fs = f + tc[:, None] * dirs
    fa = fs @ a
    da = dirs @ a
    return a, 0.5 * length, tc, fs, fa, da, fs - fa[:, None] * a, dirs - da[:, None] * a


def axial_hits(origins, dirs, start, end, r0, r1, capped):
    """Crossings of lines with a truncated cone (cylinder when r0 == r1): sorted (t, n)."""
    a, half, tc, fs, fa, da, fp, dp = axis_frame(origins, dirs, start, end)
    k = (r1 - r0) / (2.0 * half)                # radius slope per unit along the axis
    rm = 0.5 * (r0 + r1)
    rho = rm + k * fa
    qa = dot(dp, dp) - k * k * da * da
    qb = dot(fp, dp) - k * da * rho
    qc = dot(fp, fp) - rho * rho
    lo0, hi0, lo1, hi1 = quadratic_region(qa, qb, qc)
    s0, s1, upper = slab_interval(-half - fa, half - fa, da)
    n0 = np.where(upper[:, None], a, -a)

    def lateral(t):
        with np.errstate(invalid="ignore"):
            p = fs + t[:, None] * dirs
            s = p @ a
            perp = p - s[:, None] * a
            return normalized(perp - (k * (rm + k * s))[:, None] * a)

    t, n = clipped_region_hits([(lo0, hi0), (lo1, hi1)], (s0, s1, n0, -n0), lateral, capped)
    return t + tc[:, None], n


def axial_contains(points, start, end, r0, r1):
    """(N,) bool: points inside the solid (capped or not, the tube's solid)."""
    axis = end - start
    length = np.linalg.norm(axis)
    a = axis / length
    rel = (points - start) - 0.5 * axis
    s = rel @ a
    perp = np.linalg.norm(rel - s[:, None] * a, axis=1)
    return (np.abs(s) <= 0.5 * length) & (perp <= 0.5 * (r0 + r1) + (r1 - r0) / length * s)


def axial_bounds(start, end, r0, r1):
    a = (end - start) / np.linalg.norm(end - start)
    spread = np.sqrt(np.maximum(0.0, 1.0 - a * a))
    lo = np.minimum(start - r0 * spread, end - r1 * spread)
    hi = np.maximum(start + r0 * spread, end + r1 * spread)
    return lo, hi


def axial_layout_values(view, start, end) -> dict:
    """The slots both layouts share: the axis segment's midpoint, half length and unit axis, view space."""
    axis = end - start
    length = np.linalg.norm(axis)
    return dict(mid=view.point(0.5 * (start + end)), half_length=0.5 * length, axis=view.vector(axis / length))


def _segment_distance(q, a, b):
    """Distance from 2D points q (N, 2) to the segment a-b."""
    ab = b - a
    t = np.clip(((q - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
    return np.linalg.norm(q - (a + t[:, None] * ab), axis=1)


def axial_distance(points, start, end, r0, r1, capped):
    """Exact distance to the surface: in the half-plane of (distance along the
    axis, distance from it) the surface is the trapezoid's outline, and its
    segments' distances are exact."""
    p = np.asarray(points, dtype=np.float64)
    axis = end - start
    length = np.linalg.norm(axis)
    a = axis / length
    rel = p - start
    s = rel @ a
    radial = np.linalg.norm(rel - s[:, None] * a, axis=1)
    q = np.stack([s, radial], axis=1)
    d = _segment_distance(q, np.array([0.0, r0]), np.array([length, r1]))
    if capped:
        d = np.minimum(d, _segment_distance(q, np.array([0.0, 0.0]), np.array([0.0, r0])))
        d = np.minimum(d, _segment_distance(q, np.array([length, 0.0]), np.array([length, r1])))
    return d


def axial_textbook(o, d, A, start, end, r0, r1, capped):
    """The textbook quadratic of the cone's lateral surface from ``start``, and the caps' planes."""
    a = naive.vec(start, A)
    axis = np.asarray(end, dtype=np.float64) - start
    length = float(np.linalg.norm(axis))
    w = naive.vec(axis / length, A)
    L = A.scalar(length)
    r0, r1 = A.scalar(r0), A.scalar(r1)
    k = (r1 - r0) / L
    oa = naive.sub(o, a)
    h0, hd = naive.dot(oa, w), naive.dot(d, w)
    qa = naive.dot(d, d) - hd * hd - k * k * hd * hd
    qb = 2 * (naive.dot(oa, d) - h0 * hd - k * hd * (r0 + k * h0))
    qc = naive.dot(oa, oa) - h0 * h0 - (r0 + k * h0) * (r0 + k * h0)
    out = []
    for t in naive.quadratic(qa, qb, qc, A):
        p, finite = naive.point(o, d, t)
        h = naive.dot(naive.sub(p, a), w)
        out.append(naive.keep(t, finite & (h >= 0) & (h <= L) & (r0 + k * h >= 0), A))
    if capped:
        for level, r in ((A.scalar(0.0), r0), (L, r1)):
            t = (level - h0) / naive.safe(hd)
            p, finite = naive.point(o, d, t)
            pa = naive.sub(p, a)
            h = naive.dot(pa, w)
            radial = naive.dot(pa, pa) - h * h
            out.append(naive.keep(t, (hd != 0) & finite & (radial <= r * r), A))
    return out


def frame_along(start, end) -> np.ndarray:
    """(3, 3) columns x, y, z: a right-handed frame whose z runs from ``start`` to ``end``."""
    z = (end - start) / np.linalg.norm(end - start)
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def axial_openscad(start, end, r0, r1, segments) -> str:
    length = float(np.linalg.norm(end - start))
    return (f"multmatrix({scad_matrix(frame_along(start, end), start)}) "
            f"cylinder(h = {length:.9g}, r1 = {r0:.9g}, r2 = {r1:.9g}, $fn = {segments});")


class AxialSolid:
    """The methods the cone and the cylinder share, written once over ``start``, ``end``,
    ``radii`` (r0, r1) and ``capped`` (a mixin of behaviour, not a kind: neither kind is
    the other's subclass, so no test of the one's class holds for the other)."""

    @property
    def closed(self) -> bool:
        return self.capped

    def hits(self, origins, dirs):
        return axial_hits(origins, dirs, self.start, self.end, *self.radii, self.capped)

    def contains(self, points):
        return axial_contains(points, self.start, self.end, *self.radii)

    def bounds(self):
        return axial_bounds(self.start, self.end, *self.radii)

    def distance(self, points):
        return axial_distance(points, self.start, self.end, *self.radii, self.capped)

    def mesh_levels(self):
        """``tessellate`` at 4 to 262,144 sections."""
        from .meshing import SECTIONS

        return MeshLevels((f"{n} sections", partial(self.tessellate, n)) for n in SECTIONS)

    def openscad(self, segments):
        return axial_openscad(self.start, self.end, *self.radii, segments)

    def textbook_crossings(self, o, d, A):
        return axial_textbook(o, d, A, self.start, self.end, *self.radii, self.capped)

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("start", "end"), lengths=self.RADIUS_FIELDS)


__all__ = ["AxialSolid", "axial_bounds", "axial_contains", "axial_distance", "axial_hits", "axial_layout_values",
           "axial_openscad", "axial_textbook", "frame_along"]
