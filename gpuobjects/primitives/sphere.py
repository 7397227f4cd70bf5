"""One sphere (``type = "sphere"``): ``center``, ``radius`` > 0.

Drawn by the sphere-set pass as a set of one (:meth:`Sphere.as_sphere_set`);
as a CSG leaf by its chunk ``shaders/primitives/sphere.glsl``, in the
stable forms (the closest-approach discriminant, the stable quadratic) that
the twin here shares with sphere sets (:func:`~gpuobjects.primitives.spheres.paired_sphere_hits`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from ..errors import InputError
from ..lighting import Material
from .base import Placement, Primitive, perturb
from .geometry import vec3
from .layout import Layout, Slot
from .meshing import ellipsoid_levels, icosphere_subdivisions, uv_levels
from .spheres import SphereSet, paired_sphere_hits, sphere_textbook


@dataclass(frozen=True, eq=False)
class Sphere(Primitive):
    """A sphere: ``center`` (3,), ``radius`` > 0."""

    TYPE = "sphere"
    DRAWN_BY = "spheres"
    CSG_LEAF = True
    OWN_INTERSECT = True
    closed = True
    LAYOUT = Layout("sphere", "Sphere", Slot("center", "vec3", doc="view space"), Slot("radius", "float"))
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}

    center: np.ndarray
    radius: float
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "center", vec3(self.center, "center"))
        r = float(self.radius)
        if not (np.isfinite(r) and r > 0.0):
            raise InputError(f"radius must be finite and > 0 (sphere 0 has {r:g})", key="radius")
        object.__setattr__(self, "radius", r)

    @classmethod
    def make(cls, center, radius, material=None, name=""):
        return cls(center, radius, material or Material(), name)

    @classmethod
    def _read(cls, f):
        return dict(center=f.vector("center", 3), radius=f.positive("radius"))

    @functools.cached_property
    def sphere_set(self) -> SphereSet:
        return SphereSet(self.center.reshape(1, 3), np.array([self.radius]), self.material, self.name)

    def as_sphere_set(self) -> SphereSet:
        """What the sphere-set pass draws: a set of this one sphere."""
        return self.sphere_set

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        """Both crossings of each line (t (R, 2), normals (R, 2, 3))."""
        return paired_sphere_hits(origins, dirs, np.broadcast_to(self.center, origins.shape),
                                  np.full(len(origins), self.radius))

    def first_hit(self, origins, dirs, t_min, t_max):
        return self.sphere_set.first_hit(origins, dirs, t_min, t_max)

    def curvature_radius(self) -> float:
        return self.radius

    def contains(self, points):
        return np.linalg.norm(points - self.center, axis=-1) <= self.radius

    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    def gpu_params(self, view):
        return self.LAYOUT.pack(center=view.point(self.center), radius=self.radius)

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        return ellipsoid_levels(self.center, self.radius * np.eye(3))

    def mesh_families(self):
        return {"uv sphere": uv_levels(self.center, self.radius * np.eye(3))}

    def distance(self, points):
        return np.abs(np.linalg.norm(np.asarray(points) - self.center, axis=1) - self.radius)

    def tessellate(self, segments=64):
        import trimesh

        return trimesh.creation.icosphere(icosphere_subdivisions(segments), self.radius).apply_translation(self.center)

    def openscad(self, segments):
        return f"translate([{', '.join(f'{v:.9g}' for v in self.center)}]) sphere(r = {self.radius:.9g}, $fn = {segments});"

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        return cls(at.point([0, 0, 0]), scale * jitter[0], material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("center",), lengths=("radius",))

    def textbook_crossings(self, o, d, A):
        return sphere_textbook(self.center, self.radius, o, d, A)


__all__ = ["Sphere"]
