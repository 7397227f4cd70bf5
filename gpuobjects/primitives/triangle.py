"""Triangles (``type = "triangle"``): ``vertices`` (3, 3), by the watertight
ray test (Woop, Benthin, Wald 2013). Bound: the triangle, each edge moved out
by half a pixel."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import Placement, Primitive, ViewTransform, perturb
from .layout import Layout, Slot
from .meshing import flat_levels
from .planar import one_hit, plane_distance, sliver_focus, watertight_triangle


@dataclass(frozen=True, eq=False)
class Triangle(Primitive):
    """A triangle ``vertices`` (3, 3)."""

    TYPE = "triangle"
    DEGENERATE = "a sliver: height / base = 1e-6, zoomed to it"
    FLOAT32_LIMITED = {"degenerate": None}
    LAYOUT = Layout("triangle", "Triangle",
                    Slot("v0", "vec3", doc="view space, counter-clockwise seen from the normal's side"),
                    Slot("v1", "vec3"), Slot("v2", "vec3"),
                    Slot("normal", "vec3", doc="unit, formed in float64 (float32's cross product of a sliver's "
                                               "edges is off by percents)"))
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
        return self.LAYOUT.pack(v0=view.point(v[0]), v1=view.point(v[1]), v2=view.point(v[2]),
                                normal=view.vector(self.normal))

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        import trimesh

        return flat_levels(trimesh.Trimesh(self.vertices, [[0, 1, 2]], process=False))

    def distance(self, points):
        return plane_distance(points, self.vertices[0], self.normal)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        if degenerate:
            return cls([at.point([-1, 0, 0]), at.point([1, 0, 0]), at.point([0.2, 2e-6, 0])], material or Material())
        return cls([at.point([-1.0, -0.8, 0]), at.point([1.1 * jitter[0], -0.7, 0]), at.point([0.1, jitter[1], 0])],
                   material or Material())

    def degenerate_focus(self):
        return sliver_focus(self, self.vertices.mean(axis=0))

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("vertices",))

    def textbook_crossings(self, o, d, A):
        v0, v1, v2 = (naive.vec(v, A) for v in self.vertices)
        return naive.moller_trumbore(v0, naive.sub(v1, v0), naive.sub(v2, v0), o, d, A)

    def flat_face(self):
        return self.vertices.mean(axis=0), self.normal


__all__ = ["Triangle"]
