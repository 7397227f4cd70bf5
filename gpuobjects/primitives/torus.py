"""Tori (``type = "torus"``): ``center``, ``axis`` (3,), ``major_radius`` R and
``minor_radius`` r with 0 < r < R (a ring torus; the spindle and horn tori,
r >= R, are refused: their solid's surface meets itself on the axis).

The solid is ``D(x) <= r`` with ``D`` the distance from x to the core circle
(radius R about ``axis`` through ``center``): ``D^2 = (rho - R)^2 + z^2``,
``rho`` the distance from the axis and ``z`` the height along it. Along a line
the quartic ``(|x|^2 + R^2 - r^2)^2 - 4 R^2 rho^2`` has the sign of
``D - r`` (its other factor ``(rho + R)^2 + z^2 - r^2`` is positive when
r < R), so the crossings are found without the quartic's coefficients:

1. the ray origin is moved to its closest approach to the centre and the
   lengths divided by R (the coefficients have the object's scale, not the
   distance's), and the line is clipped to the bounding sphere of radius
   R + r;
2. ``h(t) = D^2 - r^2 = |x|^2 + R^2 - r^2 - 2 R rho(t)`` has
   ``h'' = 2 - 2 R rho''`` with ``rho'' = A m^2 / rho^3`` (A the squared length of
   the direction across the axis, m the line's least distance from the axis
   at t_m): ``rho`` is monotone on each side of t_m, so h has at most one
   inflection on each side, at ``rho^3 = R A m^2``, in closed form. The
   split points t_m and the inflections cut the line into at most four
   pieces on each of which h is convex or concave: at most two roots and
   one extremum each;
3. each piece's extremum is isolated by bisection on the monotone h'
   (safeguarded Newton), and each root by bisection on ``D - r`` between
   points of opposite sign (safeguarded Newton), all in the caller's
   precision, so that a thin tube (r = 1e-3 R) is never stepped over.

Twin and GLSL (``shaders/primitives/torus.glsl``) run the same steps. The
outward normal is the offset from the nearest point of the core circle.
Bounding area: the screen area of the bounding slab, the cylinder of radius
R + r and half height r about the axis (``axial_bound_vertex`` of
``shaders/primitives/axial.glsl``), not the whole square.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..errors import InputError
from ..lighting import Material
from . import naive
from .axial import frame_along
from .base import MeshLevels, Placement, Primitive, ViewTransform, perturb, scad_matrix
from .geometry import dot, normalized, unit, vec3
from .layout import Layout, Slot
from .meshing import at_size

TORUS_SECTIONS = ((8, 4), (16, 8), (32, 16), (64, 32), (128, 64), (256, 128), (512, 256), (1024, 512))
"""(major, minor) sections of the torus's mesh levels: 64 ... 1,048,576 triangles (trimesh's torus)."""
NEWTON_STEPS = 64
"""The most safeguarded Newton steps per bracket (each at least halves the bracket or converges)."""


M0 = 1e-20
"""The least distance from the axis a line is given (units of R): an exact pass through the
axis, a kink of rho, becomes two inflections the pieces split at (GLSL: ``TORUS_M0``)."""


def _eval(line, rows, t):
    """At t on the lines ``rows``: (D - k, h'/2, h''/2, D) with h = D^2 - k^2, rho(t) in the
    closed form sqrt(A (t - tm)^2 + m^2) (no cancellation near the axis)."""
    a, tm, m, uz, dz = (x[rows] for x in line[:5])
    k = line[5]
    s = t - tm
    rho = np.sqrt(a * s * s + m * m)
    rp = a * s / rho
    rpp = a * m * m / rho ** 3
    z = uz + t * dz
    dist = np.hypot(rho - 1.0, z)
    hp = (rho - 1.0) * rp + z * dz
    hpp = rp * rp + (rho - 1.0) * rpp + dz * dz
    return dist - k, hp, hpp, dist


def _bracket(lo, hi, f, active, floor=1e-300):
    """Vectorised safeguarded Newton on a monotone function in [lo, hi], for the ``active``
    rows only: ``f(t, rows) -> (value, slope)``; the sign at ``lo`` decides which end moves.
    Returns t (rows not ``active``: lo)."""
    out = lo.copy()
    rows = np.nonzero(active)[0]
    if len(rows) == 0:
        return out
    lo, hi = lo[rows].copy(), hi[rows].copy()
    v_lo = f(lo, rows)[0]
    t = 0.5 * (lo + hi)
    done = np.zeros(len(rows), dtype=bool)
    for _ in range(NEWTON_STEPS):
        v, s = f(t, rows)
        same = (v > 0.0) == (v_lo > 0.0)
        lo = np.where(~done & same, t, lo)
        hi = np.where(~done & ~same, t, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = t - v / s
        # a tiny Newton step counts only where the value is at its rounding floor too (a
        # slope spoilt by rounding near the axis makes tiny steps far from the root)
        tol = 2e-15 * np.maximum(np.abs(t), floor)
        small = np.abs(tn - t) <= tol
        at_floor = np.abs(v) <= 8.0 * 2e-15 * (1.0 + np.abs(t))
        tn = np.where((tn >= lo) & (tn <= hi) & ~(small & ~at_floor), tn, 0.5 * (lo + hi))
        converged = (small & at_floor) | (hi - lo <= tol) | (v == 0.0)
        t = np.where(done | (v == 0.0), t, tn)
        done |= converged
        if done.all():
            break
    out[rows] = t
    return out


def torus_crossings(u, d, ax, k):
    """Crossings t (units of R, relative to the closest approach) of the lines u + t d with the
    torus R = 1, r = k about unit axis ``ax``: (N, 4) sorted, +inf padded."""
    n = len(u)
    result = np.full((n, 4), np.inf)
    big = (1.0 + k) * (1.0 + 3.2e-14)          # the bounding sphere, a little wider: its ends are outside
    q0 = np.linalg.norm(u, axis=1)
    keep = np.nonzero(q0 <= big)[0]                 # the lines that reach the bounding sphere
    if len(keep) == 0:
        return result
    u, d, q0 = u[keep], d[keep], q0[keep]
    half = np.sqrt(np.maximum(0.0, (big - q0) * (big + q0)))
    uz, dz = u @ ax, d @ ax
    uxy = u - uz[:, None] * ax
    dxy = d - dz[:, None] * ax
    a = dot(dxy, dxy)
    with np.errstate(divide="ignore", invalid="ignore"):
        tm = np.where(a > 0.0, -dot(uxy, dxy) / np.where(a > 0.0, a, 1.0), 0.0)
        m = np.maximum(np.linalg.norm(uxy + tm[:, None] * dxy, axis=1), M0)
        star = np.cbrt(a * m * m)
        w = np.where((a > 0.0) & (star > m), np.sqrt(np.maximum(0.0, (star - m) * (star + m)) / np.where(a > 0, a, 1)),
                     0.0)
    splits = np.stack([-half, np.clip(tm - w, -half, half), np.clip(tm, -half, half), np.clip(tm + w, -half, half),
                       half], axis=1)
    line = (a, tm, m, uz, dz, k)

    def g(t, rows):
        v, hp, _, dist = _eval(line, rows, t)
        return v, hp / np.maximum(dist, 1e-300)

    def hprime(t, rows):
        _, hp, hpp, _ = _eval(line, rows, t)
        return hp, hpp

    every = np.arange(len(u))
    points = [splits[:, 0]]
    for i in range(4):
        lo, hi = splits[:, i], splits[:, i + 1]
        h_lo, h_hi = hprime(lo, every)[0], hprime(hi, every)[0]
        interior = (hi > lo) & ((h_lo > 0.0) != (h_hi > 0.0))
        points += [_bracket(lo, hi, hprime, interior, k), hi]
    pts = np.stack(points, axis=1)
    outside = np.stack([_eval(line, every, pts[:, j])[0] > 0.0 for j in range(pts.shape[1])], axis=1)
    out = np.full((len(u), pts.shape[1] - 1), np.inf)
    for j in range(pts.shape[1] - 1):
        change = (outside[:, j] != outside[:, j + 1]) & (pts[:, j + 1] > pts[:, j])
        if change.any():
            out[:, j] = np.where(change, _bracket(pts[:, j], pts[:, j + 1], g, change, k), np.inf)
    out.sort(axis=1)
    result[keep] = out[:, :4]
    return result


def torus_hits(origins, dirs, center, axis, major, minor):
    """Every crossing of the lines with the torus: t (R, 4) sorted, +inf padded; outward normals."""
    f = np.asarray(origins, dtype=np.float64) - center
    tc = -dot(f, dirs)
    u = (f + tc[:, None] * dirs) / major
    t = torus_crossings(u, dirs, axis, minor / major)
    with np.errstate(invalid="ignore"):
        x = u[:, None, :] + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs[:, None, :]
        z = x @ axis
        xy = x - z[..., None] * axis
        n = normalized(x - normalized(xy))
    n = np.where(np.isfinite(t)[..., None], n, 0.0)
    return t * major + tc[:, None], n


def torus_distance(points, center, axis, major, minor):
    """Exact unsigned distance to the torus surface: |D - r|."""
    p = np.asarray(points, dtype=np.float64) - center
    z = p @ axis
    rho = np.linalg.norm(p - z[:, None] * axis, axis=1)
    return np.abs(np.hypot(rho - major, z) - minor)


def _poly(c, t):
    return (((c[0] * t + c[1]) * t + c[2]) * t + c[3]) * t + c[4]


def _dpoly(c, t):
    return ((4 * c[0] * t + 3 * c[1]) * t + 2 * c[2]) * t + c[3]


def _cubic(c, t):
    return ((4 * c[0] * t + 3 * c[1]) * t + 2 * c[2]) * t + c[3]


def _dcubic(c, t):
    return (12 * c[0] * t + 6 * c[1]) * t + 2 * c[2]


def _bisect(f, lo, hi, A, steps=80):
    """A root of f between lo and hi (where f changes sign), by bisection in arithmetic A."""
    f_lo = f(lo)
    for _ in range(steps):
        mid = (lo + hi) / 2
        same = (f(mid) > 0) == (f_lo > 0)
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return (lo + hi) / 2


def _monotone_roots(f, cuts, A):
    """Roots of f between consecutive cut points where it changes sign (+inf elsewhere)."""
    out = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        change = (f(lo) > 0) != (f(hi) > 0)
        r = _bisect(f, lo, np.where(hi > lo, hi, lo), A)
        out.append(naive.keep(r, change & (hi > lo), A))
    return out


def _clamp(x, lo, hi):
    return np.where(x < lo, lo, np.where(x > hi, hi, x))


@dataclass(frozen=True, eq=False)
class Torus(Primitive):
    """A ring torus: ``center``, unit ``axis`` (3,), ``major_radius`` > ``minor_radius`` > 0."""

    TYPE = "torus"
    CSG_LEAF = True
    closed = True
    DEGENERATE = "minor / major = 1 - 1e-6 (the hole nearly closed: nearly a horn torus), zoomed to the hole"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("torus", "Torus", Slot("center", "vec3", doc="view space"), Slot("minor", "float"),
                    Slot("axis", "vec3", doc="unit"), Slot("major", "float"))
    bound_vertices = 6

    center: np.ndarray
    axis: np.ndarray
    major_radius: float
    minor_radius: float
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "center", vec3(self.center, "center"))
        object.__setattr__(self, "axis", unit(self.axis, "axis", "axis"))
        for key in ("major_radius", "minor_radius"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v > 0.0):
                raise InputError(f"must be finite and > 0, got {v:g}", key=key)
            object.__setattr__(self, key, float(v))
        if not self.minor_radius < self.major_radius:
            raise InputError(f"must be < major_radius ({self.major_radius:g}), got {self.minor_radius:g}: a spindle "
                             "or horn torus (minor >= major) is not drawn", key="minor_radius")

    @classmethod
    def make(cls, center, axis, major_radius, minor_radius, material=None, name=""):
        return cls(center, axis, major_radius, minor_radius, material or Material(), name)

    @classmethod
    def _read(cls, f):
        return dict(center=f.vector("center", 3), axis=f.vector("axis", 3, default=(0.0, 0.0, 1.0)),
                    major_radius=f.positive("major_radius"), minor_radius=f.positive("minor_radius"))

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        return torus_hits(origins, dirs, self.center, self.axis, self.major_radius, self.minor_radius)

    def contains(self, points):
        p = np.asarray(points, dtype=np.float64) - self.center
        z = p @ self.axis
        rho = np.linalg.norm(p - z[:, None] * self.axis, axis=1)
        return np.hypot(rho - self.major_radius, z) <= self.minor_radius

    def bounds(self):
        spread = np.sqrt(np.maximum(0.0, 1.0 - self.axis * self.axis))
        half = self.major_radius * spread + self.minor_radius
        return self.center - half, self.center + half

    def curvature_radius(self):
        return self.minor_radius

    def interior_point(self):
        e1 = np.cross(self.axis, [1.0, 0.0, 0.0] if abs(self.axis[0]) < 0.9 else [0.0, 1.0, 0.0])
        return self.center + self.major_radius * e1 / np.linalg.norm(e1)

    def gpu_params(self, view: ViewTransform):
        return self.LAYOUT.pack(center=view.point(self.center), minor=self.minor_radius,
                                axis=view.vector(self.axis), major=self.major_radius)

    # -- the mesh path -------------------------------------------------------------------
    @property
    def frame(self) -> np.ndarray:
        return frame_along(self.center, self.center + self.axis)

    def mesh_levels(self):
        """trimesh's torus at 8 x 4 to 1024 x 512 sections: 64 to 1,048,576 triangles."""
        return MeshLevels((f"{a} x {b} sections", partial(self._mesh, a, b)) for a, b in TORUS_SECTIONS)

    def _mesh(self, major_sections, minor_sections):
        import trimesh

        size = self.major_radius + self.minor_radius                   # built at unit size (meshing.at_size)
        mesh = trimesh.creation.torus(self.major_radius / size, self.minor_radius / size,
                                      major_sections=major_sections, minor_sections=minor_sections)
        return mesh.apply_transform(at_size(size, self.center, self.frame))

    def distance(self, points):
        """Exact: the distance to the core circle less the minor radius."""
        return torus_distance(points, self.center, self.axis, self.major_radius, self.minor_radius)

    def tessellate(self, segments=64):
        n = max(4, int(segments))
        return self._mesh(n, max(4, n // 2))

    def openscad(self, segments):
        return (f"multmatrix({scad_matrix(self.frame, self.center)}) rotate_extrude($fn = {segments}) "
                f"translate([{self.major_radius:.9g}, 0, 0]) circle(r = {self.minor_radius:.9g}, $fn = {segments});")

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        major = 0.7 * scale * jitter[0]
        minor = (1.0 - 1e-6) * major if degenerate else 0.28 * scale * jitter[1]
        return cls(at.point([0.0, 0.0, 0.0]), at.direction([0.0, 0.0, 1.0]), major, minor, material or Material())

    def degenerate_focus(self):
        lo, hi = self.bounds()
        return self.center.copy(), 0.5 * float(np.linalg.norm(hi - lo)) / (4.0 * (self.major_radius - self.minor_radius))

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("center",), lengths=("major_radius", "minor_radius", "axis"))

    def textbook_crossings(self, o, d, A):
        """The quartic ``(|x|^2 + R^2 - r^2)^2 = 4 R^2 (|x|^2 - (x.a)^2)`` in world coordinates,
        its roots isolated by the derivative cascade (the quadratic's roots split the cubic into
        monotone pieces, the cubic's roots the quartic's) inside the bounding sphere's textbook
        quadratic, each found by bisection."""
        c = naive.vec(self.center, A)
        ax = naive.vec(self.axis, A)
        R, r = A.scalar(self.major_radius), A.scalar(self.minor_radius)
        p = naive.sub(o, c)
        s, pd, pp = naive.dot(d, d), naive.dot(p, d), naive.dot(p, p)
        pa, da = naive.dot(p, ax), naive.dot(d, ax)
        K = pp + R * R - r * r
        R2 = 4 * R * R
        coef = (s * s, 4 * s * pd, 2 * s * K + 4 * pd * pd - R2 * s + R2 * da * da,
                4 * pd * K - 2 * R2 * pd + 2 * R2 * da * pa, K * K - R2 * pp + R2 * pa * pa)
        big = R + r
        t0, t1 = naive.quadratic(s, 2 * pd, pp - big * big, A)
        hit = t0 < A.scalar(np.inf)
        lo = np.where(hit, t0, 0)
        hi = np.where(hit, t1, 0)
        crit = naive.quadratic(12 * coef[0], 6 * coef[1], 2 * coef[2], A)
        crit = [np.where(c_ < A.scalar(np.inf), _clamp(c_, lo, hi), lo) for c_ in crit]
        c_lo = np.where(crit[0] < crit[1], crit[0], crit[1])
        c_hi = np.where(crit[0] < crit[1], crit[1], crit[0])
        cubic_roots = _monotone_roots(lambda t: _cubic(coef, t), [lo, c_lo, c_hi, hi], A)
        cuts = [lo]
        for x in cubic_roots:           # a missing root: an empty piece at the previous cut
            cuts.append(np.where(x < A.scalar(np.inf), x, cuts[-1]))
        cuts.append(hi)
        roots = _monotone_roots(lambda t: _poly(coef, t), cuts, A)
        return [naive.keep(t, hit, A) for t in roots]


__all__ = ["TORUS_SECTIONS", "Torus", "torus_crossings", "torus_distance", "torus_hits"]
