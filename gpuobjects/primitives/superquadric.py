"""Superquadrics (``type = "superquadric"``): Barr's superellipsoid, the glyph of tensor
fields. ``center``, ``axes`` (three semi-axes a, b, c > 0), ``rotation`` (as the box:
a 3 x 3 rotation matrix or ``[ax, ay, az, degrees]``, superquadric to world, default
none) and the exponents ``e1`` (north-south, along the local z) and ``e2`` (east-west,
in the local xy plane), each in [E_MIN, 2].

In the unit frame (the local point divided by the axes) the solid is

    F = (|x|^(2/e2) + |y|^(2/e2))^(e2/e1) + |z|^(2/e1) <= 1.

The renderer works with the degree-1 gauge ``h = F^(e1/2)``: nested p-norms,
``h = || (||(x, y)||_p2, z) ||_p1`` with p2 = 2/e2 and p1 = 2/e1, each computed
hypot-style as ``m (1 + (u/m)^p)^(1/p)``, m the larger of the two (no overflow or
underflow for any exponent). For e <= 2 both p >= 1, so h is a norm: convex along any
line, and h >= the max norm, so the solid lies in the box [-1, 1]^3:

1. the ray origin is moved to its closest approach to the centre, taken to the unit
   frame and clipped to the box (a miss outside it);
2. from the box entry (h >= 1 there) Newton on ``h(t) - 1`` converges monotonically
   from the left, never past the root (a convex function lies above its tangents); a
   slope >= 0 with h > 1 is a miss (the minimum lies behind). The exit is the same
   from the box exit backwards. Steps are capped (a grazing ray converges linearly)
   and stop on a step under the precision's resolution in the unit frame;
3. the outward normal is the gradient of h, taken back to world space.

Exponents above 2 make the solid non-convex (a star with concave faces): refused
(exit 2), as is any exponent below E_MIN (see there). GL and the twin run the same
steps (``shaders/primitives/superquadric.glsl``; its double variant evaluates the
powers by its own exp2 and log2, GLSL having none in double). Bounding area: the
rotated box's back faces (as the box kind's). Mesh levels: icospheres carried onto the
surface by Barr's parametric form with signed powers (exact surface points).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import MeshLevels, Placement, Primitive, ViewTransform, perturb
from .geometry import rotation_matrix, vec3
from .layout import Layout, Slot
from .meshing import ICO_LEVELS

E_MIN = 1e-3
"""The least exponent taken, a chosen floor rather than a failure point. The powers lose
nothing at any exponent (the hypot form: a relative error d of log2 in the exponent's product
makes at most d ln 2 of h), but at 1e-3 the edges are rounded over e ln 2 / 2 = 3.5e-4 of a
semi-axis, under a pixel of a framed 1024-pixel view: a smaller exponent draws the same box
with a sharper edge no framed frame shows, and is not tested (the stress matrix's degenerate
cell checks 1e-3 against the twin and mpmath). Below it: use ``type = "box"``."""
E_MAX = 2.0
"""The largest exponent taken: above 2 the p-norms have p < 1, h is no norm and the solid is
not convex (a line can cross it four times), which the convex Newton of the module relies on."""
NEWTON_STEPS = 64
"""The most Newton steps per crossing in the twin (GLSL: ``SQ_STEPS``)."""
STEP_EPS = 4e-16
"""A Newton step under this (in the unit frame) ends the iteration: float64's resolution there."""
GOLDEN_STEPS = 90
"""Golden-section steps of the textbook formulation's minimum (0.618^90 of the chord: past
float64's last bit); its roots are then bisected 64 times."""


def pnorm(u, v, p):
    """||(u, v)||_p for u, v >= 0, hypot-style (no overflow or underflow for any p >= 1)."""
    m = np.maximum(u, v)
    s = np.minimum(u, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(m > 0.0, s / np.where(m > 0.0, m, 1.0), 0.0)
    return m * (1.0 + r ** p) ** (1.0 / p)


def _ratio_pow(u, n, q):
    """(u / n)^q for 0 <= u <= n (0 where n = 0; 1 where q = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(n > 0.0, np.minimum(u / np.where(n > 0.0, n, 1.0), 1.0), 0.0)
    return np.where(q == 0.0, 1.0, r ** q)


def gauge(x, p1, p2):
    """h (..., ) at unit-frame points x (..., 3), and its gradient (..., 3)."""
    ax, ay, az = np.abs(x[..., 0]), np.abs(x[..., 1]), np.abs(x[..., 2])
    n2 = pnorm(ax, ay, p2)
    h = pnorm(n2, az, p1)
    outer = _ratio_pow(n2, h, p1 - 1.0)
    g = np.stack([outer * _ratio_pow(ax, n2, p2 - 1.0) * np.sign(x[..., 0]),
                  outer * _ratio_pow(ay, n2, p2 - 1.0) * np.sign(x[..., 1]),
                  _ratio_pow(az, h, p1 - 1.0) * np.sign(x[..., 2])], axis=-1)
    return h, g


def barr_points(u, e1, e2):
    """Barr's parametric form with signed powers on unit-sphere points u (N, 3): the unit-frame
    surface point at latitude asin(z) and longitude atan2(y, x) (h = 1 there exactly)."""
    u = np.asarray(u, dtype=np.float64)
    rho = np.hypot(u[:, 0], u[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        cw = np.where(rho > 0.0, u[:, 0] / np.where(rho > 0.0, rho, 1.0), 1.0)
        sw = np.where(rho > 0.0, u[:, 1] / np.where(rho > 0.0, rho, 1.0), 0.0)

    def spow(v, e):
        return np.sign(v) * np.abs(v) ** e

    ce = rho ** e1
    return np.stack([ce * spow(cw, e2), ce * spow(sw, e2), spow(u[:, 2], e1)], axis=1)


def _newton(q, v, p1, p2, t, t_end, forward, active):
    """Newton on h(q + t v) - 1 from t towards t_end, per row; returns (t, hit)."""
    sign = 1.0 if forward else -1.0
    vmax = np.abs(v).max(axis=1)
    hit = np.zeros(len(q), dtype=bool)
    done = ~active
    t = t.copy()
    for _ in range(NEWTON_STEPS):
        x = q + t[:, None] * v
        h, g = gauge(x, p1, p2)
        slope = np.einsum("rk,rk->r", g, v)
        f = h - 1.0
        inside = ~done & (f <= 0.0)
        hit |= inside
        done |= inside
        wrong = ~done & (sign * slope >= 0.0)          # the minimum lies behind: a miss
        done |= wrong
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(done, 0.0, -f / np.where(slope != 0.0, slope, 1.0))
        tn = t + step
        beyond = ~done & (sign * (tn - t_end) > 0.0)
        done |= beyond
        small = ~done & (np.abs(step) * vmax <= STEP_EPS * np.maximum(1.0, np.abs(tn) * vmax))
        t = np.where(done, t, tn)
        hit |= small
        done |= small
        if done.all():
            break
    else:
        # out of steps (a grazing ray): a crossing where h is at its rounding floor
        x = q + t[:, None] * v
        left = ~done & (gauge(x, p1, p2)[0] - 1.0 <= 64.0 * np.finfo(float).eps)
        hit |= left
    return t, hit


def superquadric_crossings(q, v, p1, p2):
    """Entry and exit t of the lines q + t v (unit frame) with h <= 1: (N, 2), +inf padded, and
    the unit-frame gradients at them (N, 2, 3)."""
    n = len(q)
    with np.errstate(divide="ignore", invalid="ignore"):
        safe = np.where(v != 0.0, v, 1.0)
        a = (-1.0 - q) / safe
        b = (1.0 - q) / safe
        lo_i = np.where(v != 0.0, np.minimum(a, b), np.where(np.abs(q) <= 1.0, -np.inf, np.inf))
        hi_i = np.where(v != 0.0, np.maximum(a, b), np.where(np.abs(q) <= 1.0, np.inf, -np.inf))
    lo, hi = lo_i.max(axis=1), hi_i.min(axis=1)
    active = (lo <= hi) & np.isfinite(lo) & np.isfinite(hi)
    lo = np.where(active, lo, 0.0)
    hi = np.where(active, hi, 0.0)
    t0, hit0 = _newton(q, v, p1, p2, lo, hi, True, active)
    t1, hit1 = _newton(q, v, p1, p2, hi, lo, False, active & hit0)
    hit = hit0 & hit1 & (t1 >= t0)
    t = np.full((n, 2), np.inf)
    t[hit, 0], t[hit, 1] = t0[hit], t1[hit]
    g = np.zeros((n, 2, 3))
    for j, tj in enumerate((t0, t1)):
        g[hit, j] = gauge(q[hit] + tj[hit, None] * v[hit], p1, p2)[1]
    return t, g


@dataclass(frozen=True, eq=False)
class Superquadric(Primitive):
    """``center`` (3,), semi-axes ``axes`` (3,) > 0, ``rotation`` (3, 3) superquadric-to-world,
    exponents ``e1`` (along the local z) and ``e2`` (in the local xy plane) in [E_MIN, 2]."""

    TYPE = "superquadric"
    CSG_LEAF = True
    closed = True
    DEGENERATE = "e1 = e2 = 1e-3 (E_MIN): a box with edges rounded over 3.5e-4 of a semi-axis"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("superquadric", "Superquadric", Slot("center", "vec3", doc="view space"),
                    Slot("p1", "float", doc="2 / e1"), Slot("axis", "vec3", 3, doc="unit, view space: local x, y, z"),
                    Slot("axes", "vec3", doc="semi-axes"), Slot("p2", "float", doc="2 / e2"))
    bound_vertices = 36

    center: np.ndarray
    axes: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    e1: float = 1.0
    e2: float = 1.0
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "center", vec3(self.center, "center"))
        a = vec3(self.axes, "axes")
        if not np.all(a > 0.0):
            raise InputError(f"must all be > 0, got {a.tolist()}", key="axes")
        object.__setattr__(self, "axes", a)
        object.__setattr__(self, "rotation", rotation_matrix(self.rotation))
        for key in ("e1", "e2"):
            e = float(getattr(self, key))
            if not (np.isfinite(e) and E_MIN <= e <= E_MAX):
                raise InputError(f"must be in [{E_MIN:g}, {E_MAX:g}], got {e:g}: above 2 the solid is not convex "
                                 f"(the caster relies on it); below {E_MIN:g} it is a box to any framed view (use type = "
                                 "\"box\"; docs/implicit.md, Superquadrics)", key=key)
            object.__setattr__(self, key, e)

    @classmethod
    def make(cls, center, axes, rotation=None, e1=1.0, e2=1.0, material=None, name=""):
        return cls(center, axes, np.eye(3) if rotation is None else rotation, e1, e2, material or Material(), name)

    @classmethod
    def _read(cls, f):
        rotation = f.table.get("rotation")
        shape = (4,) if isinstance(rotation, list) and rotation and not isinstance(rotation[0], list) else (3, 3)
        return dict(center=f.vector("center", 3), axes=f.vector("axes", 3),
                    rotation=f.matrix("rotation", shape, default=np.eye(3)),
                    e1=f.number("e1"), e2=f.number("e2"))

    @property
    def p1(self) -> float:
        return 2.0 / self.e1

    @property
    def p2(self) -> float:
        return 2.0 / self.e2

    @property
    def frame_axes(self) -> np.ndarray:
        """(3, 3) rows: the local unit axes in world space."""
        return self.rotation.T

    def local(self, points) -> np.ndarray:
        """World points (N, 3) in the unit frame."""
        return ((np.asarray(points, dtype=np.float64) - self.center) @ self.rotation) / self.axes

    def gauge(self, points):
        """h at world points (N,) and its world-space gradient (N, 3)."""
        h, g = gauge(self.local(points), self.p1, self.p2)
        return h, (g / self.axes) @ self.rotation.T

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        o = np.asarray(origins, dtype=np.float64)
        d = np.asarray(dirs, dtype=np.float64)
        f = o - self.center
        with np.errstate(divide="ignore", invalid="ignore"):
            tc = -np.einsum("rk,rk->r", f, d) / np.einsum("rk,rk->r", d, d)
        u = f + tc[:, None] * d
        q = (u @ self.rotation) / self.axes
        v = (d @ self.rotation) / self.axes
        t, g = superquadric_crossings(q, v, self.p1, self.p2)
        n = (g / self.axes) @ self.rotation.T
        with np.errstate(invalid="ignore", divide="ignore"):
            n = n / np.linalg.norm(n, axis=-1, keepdims=True)
        n = np.where(np.isfinite(t)[..., None], n, 0.0)
        return t + tc[:, None], n

    def contains(self, points):
        return gauge(self.local(points), self.p1, self.p2)[0] <= 1.0

    def corners(self) -> np.ndarray:
        from .polytope import CORNERS

        return self.center + (CORNERS * self.axes) @ self.frame_axes

    def bounds(self):
        c = self.corners()
        return c.min(axis=0), c.max(axis=0)

    def interior_point(self):
        return self.center.copy()

    def gpu_params(self, view: ViewTransform):
        return self.LAYOUT.pack(center=view.point(self.center), p1=self.p1,
                                axis=[view.vector(a) for a in self.frame_axes], axes=self.axes, p2=self.p2)

    # -- the mesh path -------------------------------------------------------------------
    def _mesh(self, subdivisions):
        import trimesh

        sphere = trimesh.creation.icosphere(subdivisions, 1.0)
        unit_points = barr_points(sphere.vertices, self.e1, self.e2)
        world = (unit_points * self.axes) @ self.rotation.T + self.center
        return trimesh.Trimesh(world, sphere.faces, process=False)

    def mesh_levels(self):
        """Icospheres of 0 to 8 subdivisions (20 to 1,310,720 triangles) carried onto the surface by
        Barr's parametric form (signed powers of the latitude's and longitude's cosines and sines)."""
        return MeshLevels((f"icosphere {s}", partial(self._mesh, s)) for s in ICO_LEVELS)

    def distance(self, points):
        """First order: |h - 1| / |grad h| (exact on the surface, h being smooth off the edges)."""
        h, g = self.gauge(points)
        return np.abs(h - 1.0) / np.linalg.norm(g, axis=1)

    def tessellate(self, segments=64):
        from .meshing import icosphere_subdivisions

        return self._mesh(icosphere_subdivisions(segments))

    def openscad(self, segments):
        mesh = self.tessellate(segments)
        points = ", ".join("[" + ", ".join(f"{c:.9g}" for c in p) + "]" for p in mesh.vertices)
        faces = ", ".join("[" + ", ".join(str(int(i)) for i in f[::-1]) + "]" for f in mesh.faces)
        return f"polyhedron(points = [{points}], faces = [{faces}]);"

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        axes = scale * np.array([0.8, 0.6, 0.5]) * np.asarray(jitter)
        e1, e2 = (E_MIN, E_MIN) if degenerate else (0.5 * jitter[2], 1.3 * jitter[0])
        return cls(at.point([0.0, 0.0, 0.0]), axes, at.rotation, e1, e2, material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("center",), lengths=("axes",))

    def textbook_crossings(self, o, d, A):
        """F = (|x|^(2/e2) + |y|^(2/e2))^(e2/e1) + |z|^(2/e1) - 1 on the world ray taken to the unit
        frame, unnormalised powers: F is quasi-convex along a line (a power of the norm h), so its
        minimum over the bounding box's chord is found by golden section and a root on each side
        of it by bisection."""
        c = naive.vec(self.center, A)
        rows = [naive.vec(self.rotation[:, i] / self.axes[i], A) for i in range(3)]
        p = naive.sub(o, c)
        q = tuple(naive.dot(r, p) for r in rows)
        v = tuple(naive.dot(r, d) for r in rows)
        planes = []
        for i in range(3):
            n = self.rotation[:, i]
            planes += [(-n, self.center - self.axes[i] * n, 0.0), (n, self.center + self.axes[i] * n, 0.0)]
        t0, t1 = naive.halfspaces(planes, o, d, A)
        inf = A.scalar(np.inf)
        hit = t0 < inf
        t0 = np.where(hit, t0, 0)
        t1 = np.where(hit, t1, 0)
        ex2, ex1, ratio = A.scalar(2.0 / self.e2), A.scalar(2.0 / self.e1), A.scalar(self.e2 / self.e1)

        def F(t):
            x, y, z = (np.abs(q[i] + v[i] * t) for i in range(3))
            return (x ** ex2 + y ** ex2) ** ratio + z ** ex1 - 1

        golden = A.scalar((np.sqrt(5.0) - 1.0) / 2.0)
        a, b = t0, t1
        for _ in range(GOLDEN_STEPS):
            m1 = b - golden * (b - a)
            m2 = a + golden * (b - a)
            left = F(m1) < F(m2)
            a, b = np.where(left, a, m1), np.where(left, m2, b)
        tmin = (a + b) / 2
        inside = hit & (F(tmin) <= 0)

        def bisect(lo, hi, lo_out):
            for _ in range(64):
                mid = (lo + hi) / 2
                same = (F(mid) > 0) == lo_out
                lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
            return (lo + hi) / 2

        entry = np.where(F(t0) <= 0, t0, bisect(t0, tmin, True))
        exit_ = np.where(F(t1) <= 0, t1, bisect(tmin, t1, False))
        return [naive.keep(entry, inside, A), naive.keep(exit_, inside, A)]


__all__ = ["E_MAX", "E_MIN", "Superquadric", "barr_points", "gauge", "pnorm", "superquadric_crossings"]
