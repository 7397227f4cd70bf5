"""Planar GPU Objects: circle (disk), triangle, parallelogram (and, in
:mod:`gpuobjects.primitives.conic`, the conic, which shares their plane hit).

Each is one-sided in geometry but lit on the side it is seen from; its
outward normal (the ``normal`` attachment) is the plane normal it defines:
``normal`` for a circle, ``(v1 - v0) x (v2 - v0)`` for a triangle,
``edge1 x edge2`` for a parallelogram and ``u x v`` for a conic. Their
bounding area is the shape's own outline in its plane, widened outward by
half a pixel (the paper's "one pixel wider triangle", an octagon around a
circle, a rectangle around a conic's region).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..lighting import Material
from .base import Primitive, ViewTransform, dot, pack, unit, vec3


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


@dataclass(frozen=True, eq=False)
class Circle(Primitive):
    """A disk: ``center`` (3,), ``radius`` > 0, ``normal`` (3,) (any length, not zero).

    GPU: ``(center, radius), (normal, 0)``. Bound: the circumscribed octagon.
    """

    TYPE = "circle"
    SHADER = "circle"
    STRUCT = "Circle"
    bound_vertices = 18

    center: np.ndarray
    radius: float
    normal: np.ndarray
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "center", vec3(self.center, "center"))
        object.__setattr__(self, "normal", unit(self.normal, "normal", "normal"))
        if not (np.isfinite(self.radius) and self.radius > 0.0):
            raise InputError(f"must be finite and > 0, got {self.radius:g}", key="radius")
        object.__setattr__(self, "radius", float(self.radius))

    @classmethod
    def _read(cls, f):
        return dict(center=f.vector("center", 3), radius=f.positive("radius"), normal=f.vector("normal", 3))

    def hits(self, origins, dirs):
        t, rel = plane_hit(origins, dirs, self.center, self.normal)
        with np.errstate(invalid="ignore"):
            inside = dot(rel, rel) <= self.radius * self.radius
        return one_hit(t, inside, self.normal)

    def bounds(self):
        half = self.radius * np.sqrt(np.maximum(0.0, 1.0 - self.normal ** 2))
        return self.center - half, self.center + half

    def gpu_params(self, view: ViewTransform):
        return pack([*view.point(self.center), self.radius], view.vector(self.normal))


@dataclass(frozen=True, eq=False)
class Triangle(Primitive):
    """A triangle ``vertices`` (3, 3). Watertight ray test (Woop, Benthin, Wald 2013).

    GPU: the three vertices and the unit normal. Bound: the triangle, each edge moved out by half a pixel.
    """

    TYPE = "triangle"
    SHADER = "triangle"
    STRUCT = "Triangle"
    bound_vertices = 3

    vertices: np.ndarray
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        v = np.asarray(self.vertices, dtype=np.float64).reshape(3, 3)
        if not np.all(np.isfinite(v)):
            raise InputError("vertices must be finite", key="vertices")
        e1, e2 = v[1] - v[0], v[2] - v[0]
        longest = max(np.linalg.norm(e1), np.linalg.norm(e2), np.linalg.norm(v[2] - v[1]))
        if not np.linalg.norm(np.cross(e1, e2)) > 1e-12 * longest * longest:
            raise InputError(f"the three vertices are collinear (a degenerate triangle): {v.tolist()}",
                             key="vertices")
        object.__setattr__(self, "vertices", v)

    @classmethod
    def _read(cls, f):
        return dict(vertices=f.matrix("vertices", (3, 3)))

    @property
    def normal(self):
        v = self.vertices
        n = np.cross(v[1] - v[0], v[2] - v[0])
        return n / np.linalg.norm(n)

    def hits(self, origins, dirs):
        t = watertight_triangle(origins, dirs, *self.vertices)
        return one_hit(t, np.isfinite(t), self.normal)

    def bounds(self):
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        v = self.vertices
        n = np.cross(v[1] - v[0], v[2] - v[0])
        return pack(*(view.point(p) for p in v), view.vector(n / np.linalg.norm(n)))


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


@dataclass(frozen=True, eq=False)
class Parallelogram(Primitive):
    """``corner`` (3,) and two edge vectors ``edge1``, ``edge2`` (3,), not parallel.

    GPU: ``corner, edge1, edge2, dual1, dual2, normal`` (the dual vectors give
    the edge coordinates of a point; the unit normal is formed in float64,
    as float32's cross product of a sliver's edges is off by percents). Bound: the parallelogram widened by half a pixel.
    """

    TYPE = "parallelogram"
    SHADER = "parallelogram"
    STRUCT = "Parallelogram"
    bound_vertices = 6

    corner: np.ndarray
    edge1: np.ndarray
    edge2: np.ndarray
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        for key in ("corner", "edge1", "edge2"):
            object.__setattr__(self, key, vec3(getattr(self, key), key))
        a, b = np.linalg.norm(self.edge1), np.linalg.norm(self.edge2)
        if not np.linalg.norm(np.cross(self.edge1, self.edge2)) > 1e-12 * a * b:
            raise InputError("edge1 and edge2 are zero or parallel (a degenerate parallelogram)", key="edge2")

    @classmethod
    def _read(cls, f):
        return dict(corner=f.vector("corner", 3), edge1=f.vector("edge1", 3), edge2=f.vector("edge2", 3))

    @property
    def normal(self):
        n = np.cross(self.edge1, self.edge2)
        return n / np.linalg.norm(n)

    def hits(self, origins, dirs):
        n = self.normal
        t, rel = plane_hit(origins, dirs, self.corner, n)
        d1, d2 = dual_basis(self.edge1, self.edge2)
        with np.errstate(invalid="ignore"):
            a, b = rel @ d1, rel @ d2
            inside = (a >= 0.0) & (a <= 1.0) & (b >= 0.0) & (b <= 1.0)
        return one_hit(t, inside, n)

    def bounds(self):
        c = self.corner + np.array([[0, 0], [1, 0], [0, 1], [1, 1]]) @ np.stack([self.edge1, self.edge2])
        return c.min(axis=0), c.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        d1, d2 = dual_basis(self.edge1, self.edge2)
        return pack(view.point(self.corner), view.vector(self.edge1), view.vector(self.edge2),
                    view.vector(d1), view.vector(d2), view.vector(self.normal))


__all__ = ["Circle", "Parallelogram", "Triangle", "dual_basis", "one_hit", "plane_hit", "watertight_triangle"]
