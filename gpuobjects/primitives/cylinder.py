"""Cylinders (``type = "cylinder"``): ``start``, ``end`` (3,), ``radius`` > 0,
``capped`` (default true). The axial solver, bound and mesh path are shared
with the cone (:mod:`gpuobjects.primitives.axial`); the GLSL crossings are
written out for one radius (``shaders/primitives/cylinder.glsl``), the form
CSG leans on."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..lighting import Material
from .axial import AxialSolid, axial_layout_values
from .base import Placement, Primitive, ViewTransform
from .cone import AXIAL_SLOTS, set_spine
from .layout import Layout, Slot
from .meshing import at_size


@dataclass(frozen=True, eq=False)
class Cylinder(AxialSolid, Primitive):
    """A cylinder: ``start``, ``end`` (3,), ``radius`` > 0, ``capped`` (default true)."""

    TYPE = "cylinder"
    CSG_LEAF = True
    EXAMPLES = ("", "open")
    DEGENERATE = "radius / length = 1e-6, zoomed to the needle"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("cylinder", "Cylinder", *AXIAL_SLOTS, Slot("radius", "float"))
    bound_vertices = 6
    RADIUS_FIELDS = ("radius",)
    """The lengths its float32 rounding moves (``perturbed``)."""

    start: np.ndarray
    end: np.ndarray
    radius: float
    capped: bool = True
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        set_spine(self, "radius")

    @classmethod
    def make(cls, start, end, radius, capped=True, material=None, name=""):
        return cls(start, end, radius, capped, material or Material(), name)

    @classmethod
    def _read(cls, f):
        return dict(start=f.vector("start", 3), end=f.vector("end", 3), radius=f.positive("radius"),
                    capped=f.boolean("capped", True))

    @property
    def radii(self) -> tuple[float, float]:
        return self.radius, self.radius

    def gpu_params(self, view: ViewTransform):
        return self.LAYOUT.pack(**axial_layout_values(view, self.start, self.end), capped=float(self.capped),
                                radius=self.radius)

    # -- the mesh path -------------------------------------------------------------------
    def tessellate(self, segments=64):
        import trimesh

        # built at unit size about the origin, then moved (meshing.at_size: trimesh's creators
        # work in absolute tolerances); trimesh turns it about its axis as before
        mid = 0.5 * (self.start + self.end)
        size = max(float(np.linalg.norm(self.end - self.start)), self.radius)
        mesh = trimesh.creation.cylinder(self.radius / size, segment=np.stack([self.start - mid, self.end - mid]) / size,
                                         sections=segments)
        return mesh.apply_transform(at_size(size, mid))

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        radius = scale * (2e-6 if degenerate else 0.5 * jitter[1])
        return cls(at.point([0, -1, 0]), at.point([0.2, jitter[0], 0]), radius, variant != "open",
                   material or Material())

    def degenerate_focus(self):
        lo, hi = self.bounds()
        return 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo)) / 4e-6


__all__ = ["Cylinder"]
