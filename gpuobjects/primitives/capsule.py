"""Capsules (``type = "capsule"``): ``start``, ``end`` (3,), ``radius`` > 0.

The solid of points within ``radius`` of the segment ``start``-``end``: a
cylinder's lateral surface between the end planes and a hemisphere at each
end (USD's ``UsdGeomCapsule``, whose ``height`` is the segment's length). It
is convex, so a line crosses it at most twice: the entry is the earliest of
the entries of its three pieces (the lateral surface where it lies between
the end planes, and the two whole spheres), the exit the latest of their
exits. A cap disk of the finite cylinder lies inside its sphere, so leaving
it out changes neither, and as the spheres lie inside the infinite cylinder
a lateral crossing between the planes is the capsule's own: the piece is
chosen by that place, the spheres only where the lateral crossing lies beyond
the planes. Twin and GLSL (``shaders/primitives/capsule.glsl``)
solve the lateral quadratic after moving the ray origin to its closest
approach to the midpoint (the cylinder's form) and the spheres in the stable
forms of :mod:`gpuobjects.primitives.sphere`. Bounding area: the axial
solids' quadrilateral around a cylinder reaching ``radius`` beyond both ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..lighting import Material
from . import naive
from .axial import axis_frame, frame_along
from .base import MeshLevels, Placement, Primitive, ViewTransform, perturb, scad_matrix
from .cone import set_spine
from .geometry import dot, normalized, quadratic_region
from .layout import Layout, Slot
from .meshing import at_size
from .spheres import paired_sphere_hits

CAPSULE_RINGS = (4, 8, 16, 32, 64, 128, 256, 512)
"""Facets around the circle (and latitude rings of each cap) of the capsule's mesh levels:
32 ... 524,288 triangles (trimesh's capsule)."""


def segment_distance(points, start, end) -> np.ndarray:
    """(N,) distance from points to the segment start-end."""
    ab = end - start
    rel = np.asarray(points, dtype=np.float64) - start
    s = np.clip(rel @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(rel - s[:, None] * ab, axis=1)


def capsule_hits(origins, dirs, start, end, radius):
    """Entry and exit of lines with the capsule: t (R, 2) (+inf where it misses), outward
    normals (R, 2, 3)."""
    a, half, tc, fs, fa, da, fp, dp = axis_frame(origins, dirs, start, end)
    lo, hi, _, _ = quadratic_region(dot(dp, dp), dot(fp, dp), dot(fp, fp) - radius * radius)
    with np.errstate(invalid="ignore"):
        lat_in = np.where(np.abs(fa + lo * da) <= half, lo, np.inf)
        lat_out = np.where(np.abs(fa + hi * da) <= half, hi, -np.inf)
    n = len(origins)
    rs = np.full(n, radius)
    t0, n0 = paired_sphere_hits(fs, dirs, np.broadcast_to(-half * a, fs.shape), rs)
    t1, n1 = paired_sphere_hits(fs, dirs, np.broadcast_to(half * a, fs.shape), rs)
    # The lateral crossing where it lies between the end planes (the spheres lie inside the
    # infinite cylinder), else the nearer sphere's: decided by place, not by comparing t, as
    # near a seam the crossings agree to second order and their normals only to first.
    s_in = np.where(np.isfinite(lat_in), -1, np.where(t0[:, 0] <= t1[:, 0], 1, 2))
    s_out = np.where(np.isfinite(lat_out), -1, np.where(np.nan_to_num(t0[:, 1], posinf=-np.inf)
                                                       >= np.nan_to_num(t1[:, 1], posinf=-np.inf), 1, 2))
    k_in = np.where(s_in < 0, 0, s_in)
    k_out = np.where(s_out < 0, 0, s_out)
    entries = np.stack([lat_in, t0[:, 0], t1[:, 0]], axis=1)
    exits = np.stack([lat_out, t0[:, 1], t1[:, 1]], axis=1)
    rows = np.arange(n)
    t_in, t_out = entries[rows, k_in], exits[rows, k_out]

    def lateral(t):
        with np.errstate(invalid="ignore"):
            return normalized(fp + t[:, None] * dp)

    normal_in = np.select([k_in[:, None] == 0, k_in[:, None] == 1], [lateral(t_in), n0[:, 0]], n1[:, 0])
    normal_out = np.select([k_out[:, None] == 0, k_out[:, None] == 1], [lateral(t_out), n0[:, 1]], n1[:, 1])
    hit = np.isfinite(t_in)
    t = np.where(hit[:, None], np.stack([t_in, t_out], axis=1) + tc[:, None], np.inf)
    normals = np.where(hit[:, None, None], np.stack([normal_in, normal_out], axis=1), 0.0)
    return t, normals


@dataclass(frozen=True, eq=False)
class Capsule(Primitive):
    """A capsule: ``start``, ``end`` (3,), the ends of its spine, and ``radius`` > 0."""

    TYPE = "capsule"
    CSG_LEAF = True
    closed = True
    DEGENERATE = "radius / length = 1e-6, zoomed to the needle"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("capsule", "Capsule", Slot("mid", "vec3", doc="view space, midpoint of the spine"),
                    Slot("half_length", "float"), Slot("axis", "vec3", doc="unit, start -> end"),
                    Slot("radius", "float"))
    bound_vertices = 6

    start: np.ndarray
    end: np.ndarray
    radius: float
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        set_spine(self, "radius")

    @classmethod
    def make(cls, start, end, radius, material=None, name=""):
        return cls(start, end, radius, material or Material(), name)

    @classmethod
    def _read(cls, f):
        return dict(start=f.vector("start", 3), end=f.vector("end", 3), radius=f.positive("radius"))

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        return capsule_hits(origins, dirs, self.start, self.end, self.radius)

    def contains(self, points):
        return segment_distance(points, self.start, self.end) <= self.radius

    def bounds(self):
        return np.minimum(self.start, self.end) - self.radius, np.maximum(self.start, self.end) + self.radius

    def gpu_params(self, view: ViewTransform):
        axis = self.end - self.start
        return self.LAYOUT.pack(mid=view.point(0.5 * (self.start + self.end)), half_length=0.5 * self.length,
                                axis=view.vector(axis / self.length), radius=self.radius)

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        """trimesh's capsule at 4 to 512 facets around (and rings per cap): 32 to 524,288 triangles."""
        return MeshLevels((f"{n} sections", partial(self.tessellate, n)) for n in CAPSULE_RINGS)

    def distance(self, points):
        """Exact: the distance to the spine less the radius."""
        return np.abs(segment_distance(points, self.start, self.end) - self.radius)

    def tessellate(self, segments=64):
        import trimesh

        n = max(4, int(segments))
        size = 0.5 * self.length + self.radius                          # built at unit size (meshing.at_size)
        mesh = trimesh.creation.capsule(height=self.length / size, radius=self.radius / size, count=[n, n])
        return mesh.apply_transform(at_size(size, 0.5 * (self.start + self.end), frame_along(self.start, self.end)))

    def openscad(self, segments):
        return (f"multmatrix({scad_matrix(frame_along(self.start, self.end), self.start)}) hull() "
                f"for (z = [0, {self.length:.9g}]) translate([0, 0, z]) sphere(r = {self.radius:.9g}, $fn = {segments});")

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        radius = scale * (2e-6 if degenerate else 0.4 * jitter[1])
        return cls(at.point([0, -0.6, 0]), at.point([0.2, 0.6 * jitter[0], 0]), radius, material or Material())

    def degenerate_focus(self):
        lo, hi = self.bounds()
        return 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo)) / 4e-6

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("start", "end"), lengths=("radius",))

    def textbook_crossings(self, o, d, A):
        """The textbook quadratics: the infinite cylinder's from ``start``, kept between the end
        planes, and each end's sphere, kept beyond its plane."""
        s = naive.vec(self.start, A)
        length = self.length
        w = naive.vec((self.end - self.start) / length, A)
        L = A.scalar(length)
        r = A.scalar(self.radius)
        os_ = naive.sub(o, s)
        h0, hd = naive.dot(os_, w), naive.dot(d, w)
        qa = naive.dot(d, d) - hd * hd
        qb = 2 * (naive.dot(os_, d) - h0 * hd)
        qc = naive.dot(os_, os_) - h0 * h0 - r * r
        out = []
        for t in naive.quadratic(qa, qb, qc, A):
            p, finite = naive.point(o, d, t)
            h = naive.dot(naive.sub(p, s), w)
            out.append(naive.keep(t, finite & (h >= 0) & (h <= L), A))
        for center, beyond in ((self.start, lambda h: h < 0), (self.end, lambda h: h > L)):
            c = naive.vec(center, A)
            oc = naive.sub(o, c)
            for t in naive.quadratic(naive.dot(d, d), 2 * naive.dot(d, oc), naive.dot(oc, oc) - r * r, A):
                p, finite = naive.point(o, d, t)
                h = naive.dot(naive.sub(p, s), w)
                out.append(naive.keep(t, finite & beyond(h), A))
        return out


__all__ = ["CAPSULE_RINGS", "Capsule", "capsule_hits", "segment_distance"]
