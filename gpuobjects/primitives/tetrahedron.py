"""Tetrahedra (``type = "tetrahedron"``): four ``vertices`` (4, 3), not coplanar,
or the paper's regular form ``apex``, ``direction`` (apex towards the
opposite face) and ``side``. Four half-spaces; which faces a line passes
through is decided from the vertices (``shaders/primitives/tetrahedron.glsl``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import Placement, Primitive, ViewTransform, distance_to_triangles, perturb
from .geometry import basis, planes_interval, unit, vec3
from .layout import Layout, Slot
from .meshing import at_size, flat_levels
from .polytope import span_hits


@dataclass(frozen=True, eq=False)
class Tetrahedron(Primitive):
    """Four ``vertices`` (4, 3), not coplanar (stored positively oriented); or
    :meth:`regular`. The first base vertex of the regular form lies along the
    first axis of :func:`gpuobjects.primitives.geometry.basis` of the direction.

    GPU: the four vertices, the four outward face planes ``(n, w)`` with
    offsets from the view's reference point r (inside where ``n . (x - r) <= w``),
    and the inscribed sphere (the bound's margin)."""

    TYPE = "tetrahedron"
    CSG_LEAF = True
    closed = True
    DEGENERATE = "a sliver: height / base = 1e-6"
    LAYOUT = Layout("tetrahedron", "Tetrahedron", Slot("vertex", "vec3", 4, doc="view space, positively oriented"),
                    Slot("plane", "vec4", 4, doc="outward unit normal, offset: inside where dot(n, x - ref) <= w"),
                    Slot("incenter", "vec3", doc="centre of the inscribed sphere (for the bound's margin)"),
                    Slot("inradius", "float"),
                    Slot("ref", "vec3", doc="the view's reference point (the eye, or a far object's anchor)"))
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

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        n, _ = self.planes()
        anchor = self.vertices.mean(axis=0)
        # the offsets from the anchor as n . (v - anchor), exact differences: n . v - n . anchor
        # cancels at the coordinates' size (1e-9 at 1e7, 2e-10 of t there)
        w = np.einsum("ik,ik->i", n, self.vertices[[f[0] for f in self.FACES]] - anchor)
        return span_hits(*planes_interval(origins - anchor, dirs, n, w))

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
        n, _ = self.planes()
        pts = [view.point(p) for p in self.vertices]
        nv = [view.vector(x) for x in n]
        center, radius = self.insphere()
        # offsets from the view's reference point (ViewTransform.reference), formed in float64
        ref = view.reference()
        return self.LAYOUT.pack(vertex=pts, plane=[[*nv[i], nv[i] @ (pts[self.FACES[i][0]] - ref)] for i in range(4)],
                                incenter=view.point(center), inradius=radius, ref=ref)

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        return flat_levels(self.tessellate())

    def distance(self, points):
        """Exact: the nearest point of its faces' triangles."""
        return distance_to_triangles(points, self.tessellate().triangles)

    def tessellate(self, segments=64):
        import trimesh

        v = np.asarray(self.vertices, dtype=np.float64)
        center = v.mean(axis=0)
        size = float(np.linalg.norm(v - center, axis=1).max())          # qhull at unit size (meshing.at_size)
        return trimesh.convex.convex_hull((v - center) / size).apply_transform(at_size(size, center))

    def openscad(self, segments):
        pts = ", ".join("[" + ", ".join(f"{v:.9g}" for v in p) + "]" for p in np.asarray(self.vertices))
        return f"polyhedron(points = [{pts}], faces = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]);"

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        material = material or Material()
        if degenerate:
            return cls([at.point([0, 1e-6, 0]), at.point([-0.9, 0, 0.5]), at.point([0.9, 0, 0.5]),
                        at.point([0, 0, -0.9])], material)
        return cls([at.point([0, 1.0, 0]), at.point([-0.9, -0.5, 0.5]), at.point([0.9 * jitter[0], -0.5, 0.5]),
                    at.point([0, -0.5, -0.9 * jitter[1]])], material)

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("vertices",))

    def textbook_crossings(self, o, d, A):
        n, _ = self.planes()
        return naive.halfspaces([(n[i], self.vertices[face[0]], 0.0) for i, face in enumerate(self.FACES)], o, d, A)

    def flat_face(self):
        n, _ = self.planes()
        return self.vertices[list(self.FACES[0])].mean(axis=0), n[0]


__all__ = ["Tetrahedron"]
