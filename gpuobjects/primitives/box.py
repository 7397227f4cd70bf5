"""Boxes (``type = "box"``): ``center``, ``half_extents`` (3,) > 0 and a
``rotation`` (a 3 x 3 rotation matrix or ``[ax, ay, az, degrees]``), box to
world. Three slabs; bounding area, its back faces (:mod:`gpuobjects.primitives.polytope`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import Placement, Primitive, ViewTransform, perturb, scad_matrix
from .geometry import box_interval, rotation_matrix, vec3
from .layout import Layout, Slot
from .meshing import affine, flat_levels
from .polytope import CORNERS, slab_offsets, slab_planes, span_hits


@dataclass(frozen=True, eq=False)
class Box(Primitive):
    """``center`` (3,), ``half_extents`` (3,) > 0, ``rotation`` (3, 3) box-to-world."""

    TYPE = "box"
    CSG_LEAF = True
    closed = True
    DEGENERATE = "a sheet, thickness / width = 1.4e-6"
    LAYOUT = Layout("box", "Box", Slot("center", "vec3", doc="view space"), Slot("axis", "vec3", 3, doc="unit"),
                    Slot("half_extents", "vec3"),
                    Slot("ref", "vec3", doc="the slabs: lo[i] <= dot(axis[i], x - ref) <= hi[i] (slab_hits)"),
                    Slot("lo", "vec3"), Slot("hi", "vec3"))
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

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        return span_hits(*box_interval(origins, dirs, self.center, self.axes, self.half_extents))

    def contains(self, points):
        local = (points - self.center) @ self.axes.T
        return np.all(np.abs(local) <= self.half_extents, axis=1)

    def corners(self) -> np.ndarray:
        return self.center + (CORNERS * self.half_extents) @ self.axes

    def bounds(self):
        c = self.corners()
        return c.min(axis=0), c.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        return self.LAYOUT.pack(center=view.point(self.center), axis=[view.vector(a) for a in self.axes],
                                half_extents=self.half_extents,
                                **slab_offsets(view, self.center, self.axes, self.half_extents))

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        return flat_levels(self.tessellate())

    def distance(self, points):
        local = np.abs((np.asarray(points) - self.center) @ self.axes.T) - self.half_extents
        outside = np.linalg.norm(np.maximum(local, 0.0), axis=1)
        return np.where(np.all(local <= 0.0, axis=1), -local.max(axis=1), outside)

    def tessellate(self, segments=64):
        import trimesh

        return trimesh.creation.box(extents=2.0 * self.half_extents, transform=affine(self.rotation, self.center))

    def openscad(self, segments):
        return (f"multmatrix({scad_matrix(self.rotation, self.center)}) "
                f"cube([{', '.join(f'{2 * h:.9g}' for h in self.half_extents)}], center = true);")

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        half = np.array([0.7, 0.5, 1e-6]) if degenerate else np.array([0.7, 0.5, 0.4]) * np.asarray(jitter)
        return cls(at.point([0, 0, 0]), scale * half, at.rotation, material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("center",), lengths=("half_extents",))

    def textbook_crossings(self, o, d, A):
        return naive.halfspaces(slab_planes(self.center, self.axes, self.half_extents), o, d, A)

    def flat_face(self):
        return self.center + self.axes[1] * self.half_extents[1], self.axes[1]


__all__ = ["Box"]
