"""Finite cylinders and cones (truncated cones) along an axis segment.

Both are the solid ``|p_perp| <= r(s)`` between the planes through ``start``
and ``end`` perpendicular to the axis, with ``r`` linear from
``start_radius`` to ``end_radius`` (a cylinder has one radius). Capped by
default (a closed solid, usable in CSG); ``capped = false`` leaves the tube
open and shows its inside.

Twin and GLSL solve the same quadratic in the stable form, after moving the
ray origin to the ray's closest approach to the axis midpoint so the
coefficients have the object's scale, not the distance's. GPU layout:
``(mid, half_length), (axis, capped), (start_radius, end_radius)``.
Bounding area: the screen-space rectangle along the projected axis that
holds the octagons around both caps (a billboard along the axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..lighting import Material
from .base import (Primitive, ViewTransform, clipped_region_hits, dot, normalized, pack, quadratic_region,
                   slab_interval, vec3)


def axial_hits(origins, dirs, start, end, r0, r1, capped):
    """Crossings of lines with a truncated cone (cylinder when r0 == r1): sorted (t, n)."""
    axis = end - start
    length = np.linalg.norm(axis)
    a = axis / length
    half = 0.5 * length
    mid = 0.5 * (start + end)
    k = (r1 - r0) / length                      # radius slope per unit along the axis
    rm = 0.5 * (r0 + r1)
    f = origins - mid
    tc = -dot(f, dirs)
    fs = f + tc[:, None] * dirs                  # closest approach to the midpoint
    fa = fs @ a
    da = dirs @ a
    fp = fs - fa[:, None] * a
    dp = dirs - da[:, None] * a
    rho = rm + k * fa
    qa = dot(dp, dp) - k * k * da * da
    qb = dot(fp, dp) - k * da * rho
    qc = dot(fp, fp) - rho * rho
    lo0, hi0, lo1, hi1 = quadratic_region(qa, qb, qc)
    s0, s1, upper = slab_interval(-half - fa, half - fa, da)
    n0 = np.where(upper[:, None], a, -a)

    def lateral(t):
        with np.errstate(invalid="ignore"):
            p = fs + t[:, None] * dirs
            s = p @ a
            perp = p - s[:, None] * a
            return normalized(perp - (k * (rm + k * s))[:, None] * a)

    t, n = clipped_region_hits([(lo0, hi0), (lo1, hi1)], (s0, s1, n0, -n0), lateral, capped)
    return t + tc[:, None], n


@dataclass(frozen=True, eq=False)
class Cone(Primitive):
    """A truncated cone: ``start``, ``end`` (3,), ``start_radius``, ``end_radius`` >= 0
    (not both 0; a 0 radius is an apex), ``capped`` (default true)."""

    TYPE = "cone"
    SHADER = "cone"
    STRUCT = "Cone"
    bound_vertices = 6

    start: np.ndarray
    end: np.ndarray
    start_radius: float
    end_radius: float
    capped: bool = True
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "start", vec3(self.start, "start"))
        object.__setattr__(self, "end", vec3(self.end, "end"))
        length = np.linalg.norm(self.end - self.start)
        if not length > 1e-14 * max(np.abs(self.start).max(), np.abs(self.end).max()):
            raise InputError("start and end are the same point: the axis has zero length", key="end")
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
    def closed(self) -> bool:
        return self.capped

    @property
    def radii(self) -> tuple[float, float]:
        return self.start_radius, self.end_radius

    def hits(self, origins, dirs):
        return axial_hits(origins, dirs, self.start, self.end, *self.radii, self.capped)

    def contains(self, points):
        """(N,) bool: points inside the solid (capped or not, the tube's solid)."""
        axis = self.end - self.start
        length = np.linalg.norm(axis)
        a = axis / length
        rel = points - 0.5 * (self.start + self.end)
        s = rel @ a
        perp = np.linalg.norm(rel - s[:, None] * a, axis=1)
        r0, r1 = self.radii
        return (np.abs(s) <= 0.5 * length) & (perp <= 0.5 * (r0 + r1) + (r1 - r0) / length * s)

    def bounds(self):
        a = (self.end - self.start) / np.linalg.norm(self.end - self.start)
        spread = np.sqrt(np.maximum(0.0, 1.0 - a * a))
        r0, r1 = self.radii
        lo = np.minimum(self.start - r0 * spread, self.end - r1 * spread)
        hi = np.maximum(self.start + r0 * spread, self.end + r1 * spread)
        return lo, hi

    def gpu_params(self, view: ViewTransform):
        axis = self.end - self.start
        length = np.linalg.norm(axis)
        r0, r1 = self.radii
        return pack([*view.point(0.5 * (self.start + self.end)), 0.5 * length],
                    [*view.vector(axis / length), float(self.capped)], [r0, r1])


@dataclass(frozen=True, eq=False)
class Cylinder(Cone):
    """A cylinder: ``start``, ``end`` (3,), ``radius`` > 0, ``capped`` (default true)."""

    TYPE = "cylinder"
    SHADER = "cylinder"
    STRUCT = "Cylinder"

    start_radius: float = 1.0
    end_radius: float = 1.0

    @classmethod
    def make(cls, start, end, radius, capped=True, material=None, name=""):
        if not (np.isfinite(radius) and radius > 0.0):
            raise InputError(f"must be finite and > 0, got {radius:g}", key="radius")
        return cls(start, end, radius, radius, capped, material or Material(), name)

    @property
    def radius(self) -> float:
        return self.start_radius

    @classmethod
    def _read(cls, f):
        return dict(start=f.vector("start", 3), end=f.vector("end", 3), radius=f.positive("radius"),
                    capped=f.boolean("capped", True))

    @classmethod
    def _build(cls, **kwargs):
        return cls.make(**kwargs)


__all__ = ["Cone", "Cylinder", "axial_hits"]
