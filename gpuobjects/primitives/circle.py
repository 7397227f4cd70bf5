"""Circles (disks, ``type = "circle"``): ``center`` (3,), ``radius`` > 0 and a
``normal`` (3,) (any length, not zero). Bound: the circumscribed octagon."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import MeshLevels, Placement, Primitive, ViewTransform, perturb
from .geometry import dot, unit, vec3
from .layout import Layout, Slot
from .meshing import SECTIONS, disk
from .planar import one_hit, plane_distance, plane_hit


@dataclass(frozen=True, eq=False)
class Circle(Primitive):
    """A disk: ``center`` (3,), ``radius`` > 0, ``normal`` (3,) (any length, not zero)."""

    TYPE = "circle"
    LAYOUT = Layout("circle", "Circle", Slot("center", "vec3", doc="view space"), Slot("radius", "float"),
                    Slot("normal", "vec3", doc="unit, outward"))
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
        return self.LAYOUT.pack(center=view.point(self.center), radius=self.radius, normal=view.vector(self.normal))

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        return MeshLevels((f"{n}-gon", partial(disk, self.center, self.radius, self.normal, n)) for n in SECTIONS)

    def distance(self, points):
        return plane_distance(points, self.center, self.normal)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        return cls(at.point([0, 0, 0]), scale * jitter[0], at.direction([0, 0, 1]), material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("center",), lengths=("radius",))

    def textbook_crossings(self, o, d, A):
        t, ok, p = naive.plane(self.center, self.normal, o, d, A)
        rel = naive.sub(p, naive.vec(self.center, A))
        r = A.scalar(self.radius)
        return [naive.keep(t, ok & (naive.dot(rel, rel) <= r * r), A)]

    def flat_face(self):
        return self.center, self.normal


__all__ = ["Circle"]
