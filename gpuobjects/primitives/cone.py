"""Cones: the truncated cone ``type = "cone"`` along an axis segment.

``start``, ``end`` (3,), ``start_radius``, ``end_radius`` >= 0 (not both 0; a
0 radius is an apex), ``capped`` (default true: a closed solid, usable in
CSG; ``false`` leaves the tube open and shows its inside). The solver, bound
and mesh path are shared with the cylinder (:mod:`gpuobjects.primitives.axial`,
``shaders/primitives/axial.glsl``). Bounding area: the screen-space
quadrilateral along the projected axis that holds the octagons around both
caps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..lighting import Material
from .axial import AxialSolid, axial_layout_values, frame_along
from .base import Placement, Primitive, ViewTransform
from .geometry import vec3
from .layout import Layout, Slot
from .meshing import at_size

AXIAL_SLOTS = (Slot("mid", "vec3", doc="view space, midpoint of the axis segment"), Slot("half_length", "float"),
               Slot("axis", "vec3", doc="unit, start -> end"), Slot("capped", "bool"))
"""The slots the cone and the cylinder share (their chunks build an ``Axial`` from them)."""


def check_axis(start, end):
    length = np.linalg.norm(end - start)
    if not length > 1e-14 * max(np.abs(start).max(), np.abs(end).max()):
        raise InputError("start and end are the same point: the axis has zero length", key="end")


def set_spine(obj, *positive: str) -> None:
    """In a frozen solid's ``__post_init__``: its ``start`` and ``end`` as float64 3-vectors
    that are apart, and each field named in ``positive`` a finite float > 0 (cones, cylinders,
    capsules)."""
    object.__setattr__(obj, "start", vec3(obj.start, "start"))
    object.__setattr__(obj, "end", vec3(obj.end, "end"))
    check_axis(obj.start, obj.end)
    for key in positive:
        r = getattr(obj, key)
        if not (np.isfinite(r) and r > 0.0):
            raise InputError(f"must be finite and > 0, got {r:g}", key=key)
        object.__setattr__(obj, key, float(r))


@dataclass(frozen=True, eq=False)
class Cone(AxialSolid, Primitive):
    """A truncated cone: ``start``, ``end`` (3,), ``start_radius``, ``end_radius`` >= 0
    (not both 0; a 0 radius is an apex), ``capped`` (default true)."""

    TYPE = "cone"
    CSG_LEAF = True
    EXAMPLES = ("", "apex")
    DEGENERATE = "apex in view, 10x zoom on it"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("cone", "Cone", *AXIAL_SLOTS, Slot("r0", "float", doc="radius at start (mid - half_length axis)"),
                    Slot("r1", "float", doc="radius at end"))
    bound_vertices = 6
    RADIUS_FIELDS = ("start_radius", "end_radius")
    """The lengths its float32 rounding moves (``perturbed``)."""

    start: np.ndarray
    end: np.ndarray
    start_radius: float
    end_radius: float
    capped: bool = True
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        set_spine(self)
        for key in ("start_radius", "end_radius"):
            r = getattr(self, key)
            if not (np.isfinite(r) and r >= 0.0):
                raise InputError(f"must be finite and >= 0, got {r:g}", key=key)
            object.__setattr__(self, key, float(r))
        if self.start_radius == 0.0 and self.end_radius == 0.0:
            raise InputError("both radii are 0: the cone is a line segment", key="end_radius")

    @classmethod
    def _read(cls, f):
        return dict(start=f.vector("start", 3), end=f.vector("end", 3),
                    start_radius=f.number("start_radius", minimum=0.0),
                    end_radius=f.number("end_radius", minimum=0.0), capped=f.boolean("capped", True))

    @property
    def radii(self) -> tuple[float, float]:
        return self.start_radius, self.end_radius

    def gpu_params(self, view: ViewTransform):
        return self.LAYOUT.pack(**axial_layout_values(view, self.start, self.end), capped=float(self.capped),
                                r0=self.start_radius, r1=self.end_radius)

    # -- the mesh path -------------------------------------------------------------------
    def tessellate(self, segments=64):
        """A revolution of the trapezoid (0, 0) - (r0, 0) - (r1, L) - (0, L) about the axis."""
        import trimesh

        length = float(np.linalg.norm(self.end - self.start))
        size = max(length, self.start_radius, self.end_radius)        # built at unit size (meshing.at_size)
        profile = np.array([[0.0, 0.0], [self.start_radius, 0.0], [self.end_radius, length], [0.0, length]]) / size
        mesh = trimesh.creation.revolve(profile, sections=segments)
        return mesh.apply_transform(at_size(size, self.start, frame_along(self.start, self.end)))

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        material = material or Material()
        if variant == "apex" or degenerate:
            return cls(at.point([0, -1, 0]), at.point([0, 1, 0]), 0.8 * scale, 0.0, True, material)
        return cls(at.point([0, -1, 0]), at.point([0, jitter[0], 0]), 0.8 * scale * jitter[1], 0.15 * scale, True,
                   material)

    def degenerate_focus(self):
        return self.end, 10.0


__all__ = ["AXIAL_SLOTS", "Cone"]
