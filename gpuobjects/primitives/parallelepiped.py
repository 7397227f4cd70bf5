"""Parallelepipeds (``type = "parallelepiped"``): a ``corner`` (3,) and three
edge vectors ``edge1``, ``edge2``, ``edge3``, not coplanar. Three slabs from the
face normals; which faces a line passes through is decided from the corners
(``shaders/primitives/parallelepiped.glsl``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import Placement, Primitive, ViewTransform, distance_to_triangles, perturb, scad_matrix
from .geometry import box_interval, vec3
from .layout import Layout, Slot
from .meshing import affine, flat_levels
from .polytope import CORNERS, slab_offsets, slab_planes, span_hits


@dataclass(frozen=True, eq=False)
class Parallelepiped(Primitive):
    """``corner`` (3,) and three edge vectors ``edge1``, ``edge2``, ``edge3``, not coplanar."""

    TYPE = "parallelepiped"
    CSG_LEAF = True
    closed = True
    DEGENERATE = "thickness / width = 1e-6"
    LAYOUT = Layout("parallelepiped", "Parallelepiped", Slot("center", "vec3", doc="view space"),
                    Slot("normal", "vec3", 3, doc="unit face normals: |dot(normal[i], x - center)| <= width[i]"),
                    Slot("width", "vec3"), Slot("half_edge", "vec3", 3, doc="edge_i / 2"),
                    Slot("ref", "vec3", doc="the slabs: lo[i] <= dot(normal[i], x - ref) <= hi[i] (slab_hits)"),
                    Slot("lo", "vec3"), Slot("hi", "vec3"))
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

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        normals, widths = self.slabs()
        return span_hits(*box_interval(origins, dirs, self.center, normals, widths))

    def contains(self, points):
        normals, widths = self.slabs()
        return np.all(np.abs((points - self.center) @ normals.T) <= widths, axis=1)

    def corners(self) -> np.ndarray:
        return self.center + 0.5 * CORNERS @ self.edges

    def bounds(self):
        c = self.corners()
        return c.min(axis=0), c.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        normals, widths = self.slabs()
        return self.LAYOUT.pack(center=view.point(self.center), normal=[view.vector(n) for n in normals],
                                width=widths, half_edge=[view.vector(0.5 * e) for e in self.edges],
                                **slab_offsets(view, self.center, normals, widths))

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        return flat_levels(self.tessellate())

    def distance(self, points):
        """Exact: the nearest point of its faces' triangles."""
        return distance_to_triangles(points, self.tessellate().triangles)

    def tessellate(self, segments=64):
        import trimesh

        mesh = trimesh.creation.box(extents=[1.0, 1.0, 1.0], transform=affine(self.edges.T, self.center))
        mesh.fix_normals()
        return mesh

    def openscad(self, segments):
        return f"multmatrix({scad_matrix(self.edges.T, self.center)}) cube(1, center = true);"

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        j = jitter
        third = [0.2, 0.1, 1e-6] if degenerate else [0.2, 0.1, 0.8 * j[2]]
        return cls(at.point([-0.6, -0.5, 0.0 if degenerate else -0.4]), at.vector([1.2 * j[0], 0, 0]),
                   at.vector([0.3, 1.0 * j[1], 0]), at.vector(third), material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("corner",), lengths=("edge1", "edge2", "edge3"))

    def textbook_crossings(self, o, d, A):
        n, w = self.slabs()
        return naive.halfspaces(slab_planes(self.center, n, w), o, d, A)

    def flat_face(self):
        n, _ = self.slabs()
        return self.center + 0.5 * self.edges[1] * np.sign(n[1] @ self.edges[1]), n[1]


__all__ = ["Parallelepiped"]
