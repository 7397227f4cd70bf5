"""Convex polytopes: box, parallelepiped and tetrahedron (closed solids).

A line crosses a convex polytope in one span: the latest entry through a
face plane and the earliest exit (slabs for box and parallelepiped, after
Majercik et al. 2018 and pbrt; four half-spaces for a tetrahedron). Their
bounding area is their own back faces, rasterised with the near plane as a
clip distance: the back faces cover exactly the pixels whose ray leaves the
solid beyond the near plane, one fragment per covered pixel, and still cover
the screen when the camera is inside.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..lighting import Material
from .base import Primitive, ViewTransform, basis, box_interval, pack, planes_interval, rotation_matrix, sort_hits, unit, vec3


def _span_hits(lo, hi, n_lo, n_hi):
    return sort_hits(np.stack([lo, hi], axis=1), np.stack([n_lo, n_hi], axis=1))


_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)


def _slab_offsets(view: ViewTransform, center, normals, widths):
    """Rows ``(reference, 0), (lo0, hi0, lo1, hi1), (lo2, hi2)``: slab i holds
    ``lo_i <= n_i . (x - reference) <= hi_i`` in view space, formed in float64."""
    c = view.point(center) - view.reference()
    offsets = []
    for n, w in zip(normals, widths):
        m = view.vector(n) @ c
        offsets += [m - w, m + w]
    return [*view.reference(), 0.0], offsets[:4], offsets[4:]


@dataclass(frozen=True, eq=False)
class Box(Primitive):
    """``center`` (3,), ``half_extents`` (3,) > 0, ``rotation`` (3, 3) box-to-world.

    Scene key ``rotation``: a 3 x 3 rotation matrix or ``[ax, ay, az, degrees]``.
    GPU: ``(center, 0), (axis_i, half_i)`` for i = 0, 1, 2, then the slabs'
    offsets from the view's reference point (:func:`_slab_offsets`).
    """

    TYPE = "box"
    SHADER = "box"
    STRUCT = "Box"
    closed = True
    bound_vertices = 36

    center: np.ndarray
    half_extents: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "center", vec3(self.center, "center"))
        h = vec3(self.half_extents, "half_extents")
        if not np.all(h > 0.0):
            raise InputError(f"must all be > 0, got {h.tolist()}", key="half_extents")
        object.__setattr__(self, "half_extents", h)
        object.__setattr__(self, "rotation", rotation_matrix(self.rotation))

    @classmethod
    def _read(cls, f):
        rotation = f.table.get("rotation")
        shape = (4,) if isinstance(rotation, list) and rotation and not isinstance(rotation[0], list) else (3, 3)
        return dict(center=f.vector("center", 3), half_extents=f.vector("half_extents", 3),
                    rotation=f.matrix("rotation", shape, default=np.eye(3)))

    @property
    def axes(self) -> np.ndarray:
        """(3, 3) rows: the box's unit axes in world space."""
        return self.rotation.T

    def hits(self, origins, dirs):
        return _span_hits(*box_interval(origins, dirs, self.center, self.axes, self.half_extents))

    def contains(self, points):
        local = (points - self.center) @ self.axes.T
        return np.all(np.abs(local) <= self.half_extents, axis=1)

    def corners(self) -> np.ndarray:
        return self.center + (_CORNERS * self.half_extents) @ self.axes

    def bounds(self):
        c = self.corners()
        return c.min(axis=0), c.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        return pack(view.point(self.center), *([*view.vector(a), h] for a, h in zip(self.axes, self.half_extents)),
                    *_slab_offsets(view, self.center, self.axes, self.half_extents))


@dataclass(frozen=True, eq=False)
class Parallelepiped(Primitive):
    """``corner`` (3,) and three edge vectors ``edge1``, ``edge2``, ``edge3``, not coplanar.

    GPU: ``(center, 0), (n_i, w_i)`` (unit face normals and slab half widths:
    ``|n_i . (x - center)| <= w_i``), ``(edge_i / 2, 0)``.
    """

    TYPE = "parallelepiped"
    SHADER = "parallelepiped"
    STRUCT = "Parallelepiped"
    closed = True
    bound_vertices = 36

    corner: np.ndarray
    edge1: np.ndarray
    edge2: np.ndarray
    edge3: np.ndarray
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        for key in ("corner", "edge1", "edge2", "edge3"):
            object.__setattr__(self, key, vec3(getattr(self, key), key))
        e = self.edges
        scale = np.prod(np.linalg.norm(e, axis=1))
        if not abs(np.linalg.det(e)) > 1e-12 * scale:
            raise InputError("the three edges are coplanar or zero (a flat parallelepiped)", key="edge3")

    @classmethod
    def _read(cls, f):
        return {k: f.vector(k, 3) for k in ("corner", "edge1", "edge2", "edge3")}

    @property
    def edges(self) -> np.ndarray:
        return np.stack([self.edge1, self.edge2, self.edge3])

    @property
    def center(self) -> np.ndarray:
        return self.corner + 0.5 * self.edges.sum(axis=0)

    def slabs(self):
        """(3, 3) unit normals n_i (n_i . edge_i > 0) and (3,) half widths w_i."""
        e = self.edges
        normals = np.stack([np.cross(e[(i + 1) % 3], e[(i + 2) % 3]) for i in range(3)])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        widths = 0.5 * np.einsum("ik,ik->i", normals, e)
        normals *= np.sign(widths)[:, None]
        return normals, np.abs(widths)

    def hits(self, origins, dirs):
        normals, widths = self.slabs()
        return _span_hits(*box_interval(origins, dirs, self.center, normals, widths))

    def contains(self, points):
        normals, widths = self.slabs()
        return np.all(np.abs((points - self.center) @ normals.T) <= widths, axis=1)

    def corners(self) -> np.ndarray:
        return self.center + 0.5 * _CORNERS @ self.edges

    def bounds(self):
        c = self.corners()
        return c.min(axis=0), c.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        normals, widths = self.slabs()
        return pack(view.point(self.center), *([*view.vector(n), w] for n, w in zip(normals, widths)),
                    *(view.vector(0.5 * e) for e in self.edges), *_slab_offsets(view, self.center, normals, widths))


@dataclass(frozen=True, eq=False)
class Tetrahedron(Primitive):
    """Four ``vertices`` (4, 3), not coplanar; or, in a scene file, the
    regular form of the paper: ``apex``, ``direction`` (apex towards the
    opposite face) and ``side``. The first base vertex lies along the first
    axis of :func:`gpuobjects.primitives.base.basis` of the direction.

    GPU: the four vertices (positively oriented; their w holds the incentre
    and inradius), the four outward face planes ``(n, w)`` and the view's
    reference point r: inside where ``n . (x - r) <= w``.
    """

    TYPE = "tetrahedron"
    SHADER = "tetrahedron"
    STRUCT = "Tetrahedron"
    closed = True
    bound_vertices = 12

    vertices: np.ndarray
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        v = np.asarray(self.vertices, dtype=np.float64).reshape(4, 3)
        if not np.all(np.isfinite(v)):
            raise InputError("vertices must be finite", key="vertices")
        e = v[1:] - v[0]
        volume = np.linalg.det(e)
        longest = max(np.linalg.norm(v[i] - v[j]) for i in range(4) for j in range(i))
        if not abs(volume) > 1e-12 * longest ** 3:
            raise InputError(f"the four vertices are coplanar (a flat tetrahedron): {v.tolist()}", key="vertices")
        if volume < 0.0:
            v = v[[0, 2, 1, 3]]
        object.__setattr__(self, "vertices", v)

    @classmethod
    def regular(cls, apex, direction, side, material=None, name=""):
        apex = vec3(apex, "apex")
        d = unit(direction, "direction", "direction")
        if not (np.isfinite(side) and side > 0.0):
            raise InputError(f"must be finite and > 0, got {side:g}", key="side")
        height = side * np.sqrt(2.0 / 3.0)
        base = apex + height * d
        e1, e2 = basis(d)
        angles = np.array([0.0, 2.0, 4.0]) * np.pi / 3.0
        ring = base + (side / np.sqrt(3.0)) * (np.cos(angles)[:, None] * e1 + np.sin(angles)[:, None] * e2)
        return cls(np.vstack([apex, ring]), material or Material(), name)

    @classmethod
    def _read(cls, f):
        if f.has("vertices"):
            for key in ("apex", "direction", "side"):
                if f.has(key):
                    raise f.error(key, "give either 'vertices' or the regular form (apex, direction, side), not both")
            return dict(vertices=f.matrix("vertices", (4, 3)))
        return dict(apex=f.vector("apex", 3), direction=f.vector("direction", 3), side=f.positive("side"))

    @classmethod
    def _build(cls, **kwargs):
        return cls(**kwargs) if "vertices" in kwargs else cls.regular(**kwargs)

    FACES = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))      # outward, counter-clockwise

    def planes(self):
        """(4, 3) outward unit normals and (4,) offsets: inside where ``n . x <= w``."""
        v = self.vertices
        n = np.stack([np.cross(v[b] - v[a], v[c] - v[a]) for a, b, c in self.FACES])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        w = np.einsum("ik,ik->i", n, v[[f[0] for f in self.FACES]])
        return n, w

    def hits(self, origins, dirs):
        n, w = self.planes()
        anchor = self.vertices.mean(axis=0)
        return _span_hits(*planes_interval(origins - anchor, dirs, n, w - n @ anchor))

    def contains(self, points):
        n, w = self.planes()
        return np.all(points @ n.T <= w, axis=1)

    def bounds(self):
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def insphere(self):
        """(centre (3,), radius) of the inscribed sphere."""
        v = self.vertices
        areas = np.array([0.5 * np.linalg.norm(np.cross(v[b] - v[a], v[c] - v[a])) for a, b, c in self.FACES])
        center = (areas[:, None] * v).sum(axis=0) / areas.sum()      # face i is opposite vertex i
        volume = abs(np.linalg.det(v[1:] - v[0])) / 6.0
        return center, 3.0 * volume / areas.sum()

    def gpu_params(self, view: ViewTransform):
        n, w = self.planes()
        pts = [view.point(p) for p in self.vertices]
        nv = [view.vector(x) for x in n]
        center, radius = self.insphere()
        c = view.point(center)
        # Offsets from the view's reference point (ViewTransform.reference),
        # formed in float64.
        ref = view.reference()
        return pack(*([*pts[i], (*c, radius)[i]] for i in range(4)),
                    *([*nv[i], nv[i] @ (pts[self.FACES[i][0]] - ref)] for i in range(4)), ref)


__all__ = ["Box", "Parallelepiped", "Tetrahedron"]
