"""Parallelograms (``type = "parallelogram"``): a ``corner`` (3,) and two edge
vectors ``edge1``, ``edge2`` (3,), not parallel. The dual vectors give a point's
edge coordinates; the unit normal is formed in float64, as float32's cross
product of a sliver's edges is off by percents. Bound: the parallelogram
widened by half a pixel."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import Placement, Primitive, ViewTransform, perturb
from .geometry import vec3
from .layout import Layout, Slot
from .meshing import flat_levels
from .planar import dual_basis, one_hit, plane_distance, plane_hit, sliver_focus


@dataclass(frozen=True, eq=False)
class Parallelogram(Primitive):
    """``corner`` (3,) and two edge vectors ``edge1``, ``edge2`` (3,), not parallel."""

    TYPE = "parallelogram"
    DEGENERATE = "a sliver: height / width = 1e-6, zoomed to it"
    FLOAT32_LIMITED = {"degenerate": None}
    LAYOUT = Layout("parallelogram", "Parallelogram", Slot("corner", "vec3", doc="view space"),
                    Slot("edge1", "vec3"), Slot("edge2", "vec3"),
                    Slot("dual1", "vec3", doc="dot(p - corner, dual_i) = edge coordinate i of p"),
                    Slot("dual2", "vec3"), Slot("normal", "vec3", doc="unit, formed in float64"))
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

    @property
    def vertices(self) -> np.ndarray:
        """(4, 3) corners, counter-clockwise seen from the normal's side."""
        c, e1, e2 = self.corner, self.edge1, self.edge2
        return np.stack([c, c + e1, c + e1 + e2, c + e2])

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
        return self.LAYOUT.pack(corner=view.point(self.corner), edge1=view.vector(self.edge1),
                                edge2=view.vector(self.edge2), dual1=view.vector(d1), dual2=view.vector(d2),
                                normal=view.vector(self.normal))

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        import trimesh

        return flat_levels(trimesh.Trimesh(self.vertices, [[0, 1, 2], [0, 2, 3]], process=False))

    def distance(self, points):
        return plane_distance(points, self.corner, self.normal)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        if degenerate:
            return cls(at.point([-0.9, 0, 0]), at.vector([1.8, 0, 0]), at.vector([0.3, 1.8e-6, 0]),
                       material or Material())
        return cls(at.point([-0.9, -0.8, 0]), at.vector([1.8 * jitter[0], 0.2, 0]), at.vector([0.5, 1.6 * jitter[1], 0]),
                   material or Material())

    def degenerate_focus(self):
        return sliver_focus(self, self.corner + 0.5 * (self.edge1 + self.edge2))

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("corner",), lengths=("edge1", "edge2"))

    def textbook_crossings(self, o, d, A):
        return naive.moller_trumbore(naive.vec(self.corner, A), naive.vec(self.edge1, A), naive.vec(self.edge2, A),
                                     o, d, A, parallelogram=True)

    def flat_face(self):
        return self.corner + 0.5 * (self.edge1 + self.edge2), self.normal


__all__ = ["Parallelogram"]
