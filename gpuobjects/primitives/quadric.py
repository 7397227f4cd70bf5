"""General quadrics: the solid ``[x 1] Q [x 1]^T <= 0`` for a symmetric 4 x 4 ``Q``.

Two kinds, chosen from ``Q`` and ``bounds``:

* an **ellipsoid** (the upper-left 3 x 3 block positive definite) without
  ``bounds``: written as ``center + M u`` with ``|u| <= 1``; rays are cast in
  the unit-sphere frame with the sphere's stable forms, and the bounding
  area is the octagon around the silhouette ellipse (the paper's tangent
  circle of Algorithm 3, carried through ``M``).
* any other quadric (hyperboloids, paraboloids, cylinders, cones, the
  outside of an ellipsoid) **clipped to** ``bounds`` (a world-space box,
  required when the solid is unbounded): the quadratic is solved relative
  to the box centre, after moving the ray origin to its closest approach to
  that centre; the bounding area is the box's back faces. Capped by default
  (the solid ``Q <= 0`` inside the box, closed); ``capped = false`` shows
  only the quadric surface inside the box.

The outward normal is the gradient ``Q [x 1]^T`` (xyz part): ``Q <= 0`` is
inside. GPU layout (:data:`Quadric.LAYOUT`): an ellipsoid's centre and the columns of
M; a clipped quadric's box centre (the anchor), ``A``, ``q``, ``k`` with
``f(anchor + y) = y.A y + 2 q.y + k``, and the box's half axes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import MeshLevels, Placement, Primitive, ViewTransform, scad_matrix
from .geometry import box_interval, clipped_region_hits, dot, normalized, quadratic_region, sort_hits
from .layout import Layout, Slot
from .meshing import affine, ellipsoid_levels, icosphere_subdivisions, uv_levels
from .quadric_mesh import marching_quadric, refined_quadric
from .spheres import intersect_spheres


def _canonical(q, box):
    """``q`` seen from its own frame x = anchor + length * y, normalised to max |entry| = 1.

    The anchor is the box centre (length its half diagonal) or, when the
    quadratic part is invertible, the quadric's centre (length from its
    semi-axes); otherwise the origin and unit length.
    """
    a, lin = q[:3, :3], q[:3, 3]
    anchor, length = np.zeros(3), 1.0
    if box is not None:
        b = np.asarray(box, dtype=np.float64).reshape(2, 3)
        anchor, length = b.mean(axis=0), 0.5 * np.linalg.norm(b[1] - b[0])
    elif abs(np.linalg.det(a)) > 1e-300:
        anchor = -np.linalg.solve(a, lin)
        k = anchor @ a @ anchor + 2.0 * lin @ anchor + q[3, 3]
        lam = np.abs(np.linalg.eigvalsh(a)).max()
        length = np.sqrt(abs(k) / lam) if k != 0.0 else 1.0
    t = np.eye(4)
    t[:3, :3] *= length
    t[:3, 3] = anchor
    c = t.T @ q @ t
    return c / np.abs(c).max()


@dataclass(frozen=True, eq=False)
class Quadric(Primitive):
    """``matrix`` (4, 4) symmetric; ``bounds`` (2, 3) world box ``[lo, hi]`` or None; ``capped``;
    ``origin`` (3,): the world point the matrix's coordinates are measured from (default the
    world origin): ``[x - origin, 1] Q [x - origin, 1]^T <= 0``. A quadric far from the world
    origin needs it, as a world-space matrix holds a unit quadric 1e7 away in a constant term
    of ~1e14, of which float64 keeps 1e-2."""

    TYPE = "quadric"
    CSG_LEAF = True
    EXAMPLES = ("ellipsoid", "hyperboloid", "open hyperboloid")
    DEGENERATE = "ellipsoid with axis ratio 1e6 (1 : 1 : 1e-6)"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("quadric", "Quadric",
                    Slot("anchor", "vec3", doc="view space: ellipsoid centre, or box centre"),
                    Slot("ellipsoid", "bool"),
                    Slot("m", "vec3", 3, doc="ellipsoid: orthogonal semi-axes (the columns of M)"),
                    Slot("a_diag", "vec3", doc="clipped: A_xx, A_yy, A_zz (quadric_a)"),
                    Slot("k", "float"),
                    Slot("a_off", "vec3", doc="clipped: A_xy, A_xz, A_yz"),
                    Slot("capped", "bool"),
                    Slot("q", "vec3"),
                    Slot("half_axis", "vec3", 3, doc="clipped: the box's half axes"))

    matrix: np.ndarray
    bounds_box: np.ndarray | None = None
    capped: bool = True
    material: Material = field(default_factory=Material)
    name: str = ""
    origin: np.ndarray | None = None

    def __post_init__(self):
        origin = np.zeros(3) if self.origin is None else np.asarray(self.origin, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(origin)):
            raise InputError(f"must be finite, got {origin.tolist()}", key="origin")
        object.__setattr__(self, "origin", origin)
        q = np.asarray(self.matrix, dtype=np.float64)
        if q.shape != (4, 4) or not np.all(np.isfinite(q)) or not np.abs(q).max() > 0.0:
            raise InputError("must be a finite, non-zero 4 x 4 matrix", key="matrix")
        scale = np.abs(q).max()
        if not np.allclose(q, q.T, rtol=0.0, atol=1e-9 * scale):
            raise InputError("must be symmetric", key="matrix")
        q = 0.5 * (q + q.T) / scale
        if not np.abs(q[:3, :3]).max() > 0.0:
            raise InputError("its quadratic part (upper-left 3 x 3) is zero: a plane, not a quadric", key="matrix")
        # Judge degeneracy in the quadric's own frame (its centre or box, its
        # size): Q's entries have units 1/L^2, 1/L and 1, so comparing them
        # in world units would call a far or huge ellipsoid degenerate.
        c = _canonical(q, None if self.bounds_box is None else np.asarray(self.bounds_box) - origin)
        if np.abs(c[:3, :3]).max() < 1e-12:
            raise InputError("its quadratic part (upper-left 3 x 3) is zero: a plane, not a quadric", key="matrix")
        # Singular values below 1e-14 of the largest count as zero: an
        # ellipsoid's axis ratio R gives 1 / R^2, so ratios up to 1e7 pass.
        sv = np.linalg.svd(c, compute_uv=False)
        if np.sum(sv > 1e-14 * sv[0]) < 3:
            raise InputError("has rank < 3: a degenerate quadric (a pair of planes, a line or a point)",
                             key="matrix")
        object.__setattr__(self, "matrix", q)
        if self.bounds_box is not None:
            b = np.asarray(self.bounds_box, dtype=np.float64).reshape(2, 3)
            if not (np.all(np.isfinite(b)) and np.all(b[0] < b[1])):
                raise InputError(f"must be [[xmin, ymin, zmin], [xmax, ymax, zmax]] with min < max, got {b.tolist()}",
                                 key="bounds")
            object.__setattr__(self, "bounds_box", b)
            g = np.linspace(0.0, 1.0, 17)
            pts = b[0] + (b[1] - b[0]) * np.stack(np.meshgrid(g, g, g), axis=-1).reshape(-1, 3)
            if not np.any(self.f(pts) <= 0.0):
                raise InputError("the solid [x 1] Q [x 1]^T <= 0 is empty inside bounds", key="bounds")
        else:
            if not self.definite:
                raise InputError("the solid is unbounded (not an ellipsoid): give bounds = "
                                 "[[xmin, ymin, zmin], [xmax, ymax, zmax]]", key="bounds")
            if not self.capped:
                raise InputError("capped = false needs bounds (an ellipsoid is always closed)", key="capped")
            center = origin - np.linalg.solve(q[:3, :3], q[:3, 3])
            k = self.f(center[None])[0]
            if not k < 0.0:
                raise InputError("the ellipsoid is empty or a single point", key="matrix")

    @classmethod
    def _read(cls, f):
        return dict(matrix=f.matrix("matrix", (4, 4)), bounds_box=f.matrix("bounds", (2, 3), default=None),
                    capped=f.boolean("capped", True), origin=f.vector("origin", 3, default=None))

    # -- shape ----------------------------------------------------------------
    @property
    def definite(self) -> bool:
        return bool(np.all(np.linalg.eigvalsh(self.matrix[:3, :3]) > 0.0))

    @property
    def is_ellipsoid(self) -> bool:
        """Drawn as an ellipsoid (unit-sphere frame), not clipped to a box."""
        return self.bounds_box is None

    @property
    def closed(self) -> bool:
        return self.is_ellipsoid or self.capped

    @property
    def bound_vertices(self) -> int:
        return 18 if self.is_ellipsoid else 36

    def f(self, points):
        """(N,) values of the normalised quadric at world points (N, 3)."""
        a, q, k = self.matrix[:3, :3], self.matrix[:3, 3], self.matrix[3, 3]
        p = np.asarray(points, dtype=np.float64) - self.origin
        return dot(p @ a, p) + 2.0 * p @ q + k

    def gradient(self, points):
        """(N, 3) gradient of :meth:`f` / 2 at world points (outward, not normalised)."""
        p = np.asarray(points, dtype=np.float64) - self.origin
        return p @ self.matrix[:3, :3] + self.matrix[:3, 3]

    @functools.cached_property
    def ellipsoid(self):
        """(center (3,), M (3, 3)): the solid is ``center + M u``, ``|u| <= 1``; M's columns orthogonal."""
        a, q = self.matrix[:3, :3], self.matrix[:3, 3]
        center = self.origin - np.linalg.solve(a, q)
        k = self.f(center[None])[0]
        lam, vecs = np.linalg.eigh(a)
        return center, vecs * np.sqrt(-k / lam)

    @functools.cached_property
    def local(self):
        """(anchor (3,), A (3, 3), q (3,), k): ``f(anchor + y) = y.A y + 2 q.y + k``, max|A| = 1."""
        anchor = self.bounds_box.mean(axis=0)
        a, q, k = self.matrix[:3, :3], self.matrix[:3, 3], self.matrix[3, 3]
        y = anchor - self.origin
        ql = a @ y + q
        kl = y @ a @ y + 2.0 * q @ y + k
        s = np.abs(a).max()
        return anchor, a / s, ql / s, kl / s

    # -- twin -----------------------------------------------------------------
    def hits(self, origins, dirs):
        if self.is_ellipsoid:
            return self._ellipsoid_hits(origins, dirs)
        anchor, a, q, k = self.local
        f = origins - anchor
        tc = -dot(f, dirs)
        fs = f + tc[:, None] * dirs
        qa = dot(dirs @ a, dirs)
        qb = dot(dirs, fs @ a + q)
        qc = dot(fs @ a, fs) + 2.0 * fs @ q + k
        lo0, hi0, lo1, hi1 = quadratic_region(qa, qb, qc)
        half = 0.5 * (self.bounds_box[1] - self.bounds_box[0])
        clip = box_interval(fs, dirs, np.zeros(3), np.eye(3), half)

        def gradient(t):
            with np.errstate(invalid="ignore"):
                return normalized((fs + t[:, None] * dirs) @ a + q)

        t, n = clipped_region_hits([(lo0, hi0), (lo1, hi1)], clip, gradient, self.capped)
        return t + tc[:, None], n

    def _ellipsoid_hits(self, origins, dirs):
        center, m = self.ellipsoid
        inv = np.linalg.inv(m)
        ou = (origins - center) @ inv.T
        du = dirs @ inv.T
        scale = np.linalg.norm(du, axis=1)
        t0, t1 = intersect_spheres(ou, du / scale[:, None], np.zeros((1, 3)), np.ones(1))
        t = np.stack([t0[:, 0], t1[:, 0]], axis=1) / scale[:, None]
        with np.errstate(invalid="ignore"):
            u = ou[:, None, :] + (t * scale[:, None])[..., None] * (du / scale[:, None])[:, None, :]
            n = normalized(u @ inv)                 # M^-T u: the gradient in world space
        return sort_hits(t, n)

    def contains(self, points):
        """(N,) bool: inside the solid ``f <= 0`` (and the bounds box)."""
        inside = self.f(points) <= 0.0
        if self.bounds_box is not None:
            inside &= np.all((points >= self.bounds_box[0]) & (points <= self.bounds_box[1]), axis=1)
        return inside

    def bounds(self):
        if self.is_ellipsoid:
            center, m = self.ellipsoid
            half = np.linalg.norm(m, axis=1)
            return center - half, center + half
        return self.bounds_box[0].copy(), self.bounds_box[1].copy()

    def gpu_params(self, view: ViewTransform):
        if self.is_ellipsoid:
            center, m = self.ellipsoid
            return self.LAYOUT.pack(anchor=view.point(center), ellipsoid=1.0,
                                    m=[view.vector(m[:, i]) for i in range(3)])
        anchor, a, q, k = self.local
        r = view.rotation
        av = r @ a @ r.T
        half = 0.5 * (self.bounds_box[1] - self.bounds_box[0])
        return self.LAYOUT.pack(anchor=view.point(anchor), a_diag=[av[0, 0], av[1, 1], av[2, 2]], k=k,
                                a_off=[av[0, 1], av[0, 2], av[1, 2]], capped=float(self.capped), q=r @ q,
                                half_axis=[r[:, i] * half[i] for i in range(3)])

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self):
        if self.is_ellipsoid:
            return ellipsoid_levels(*self.ellipsoid)
        grids = [(f"grid {n}", functools.partial(marching_quadric, self, n)) for n in (8, 16, 32, 64, 128, 256)]
        return MeshLevels(grids + [("grid 256 subdivided", functools.partial(refined_quadric, self, 256, 1))])

    def mesh_families(self):
        return {"uv sphere": uv_levels(*self.ellipsoid)} if self.is_ellipsoid else {}

    def distance(self, points):
        """|f| / |grad f|, first order (exact on the tangent plane, where tessellation
        error lives), or the distance to the box where that is nearer (capped)."""
        p = np.asarray(points, dtype=np.float64)
        g = np.linalg.norm(2.0 * self.gradient(p), axis=1)
        d = np.abs(self.f(p)) / np.maximum(g, 1e-300)
        if self.bounds_box is not None:
            lo, hi = self.bounds_box
            box = np.max(np.maximum(lo - p, p - hi), axis=1)
            d = np.where(np.abs(box) < d, np.abs(box), d) if self.capped else d
        return d

    def tessellate(self, segments=64):
        import trimesh

        if self.is_ellipsoid:
            center, axes = self.ellipsoid
            return trimesh.creation.icosphere(icosphere_subdivisions(segments), 1.0).apply_transform(
                affine(axes, center))
        return marching_quadric(self, max(16, min(256, segments)))       # a grid of ``segments`` cells

    def openscad(self, segments):
        if not self.is_ellipsoid:
            raise NotImplementedError("OpenSCAD has no quadric clipped to a box")
        center, axes = self.ellipsoid
        return f"multmatrix({scad_matrix(axes, center)}) sphere(r = 1, $fn = {segments});"

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        material = material or Material()
        t = np.eye(4)
        t[:3, :3] = at.scale * at.rotation
        ti = np.linalg.inv(t)
        if variant in ("", "ellipsoid") or degenerate:
            axes = [1.0, 1.0, 1e-6] if degenerate else [jitter[0], 0.6 * jitter[1], 0.4 * jitter[2]]
            q = np.diag([1.0 / a ** 2 for a in axes] + [-1.0])
            return cls(ti.T @ q @ ti, None, True, material, origin=at.offset)
        q = np.diag([1.0, 1.0, -1.0 * jitter[0], -0.25])
        corners = np.array([at.point(c) for c in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)])
        box = np.stack([corners.min(axis=0), corners.max(axis=0)])
        return cls(ti.T @ q @ ti, box, variant == "hyperboloid", material, origin=at.offset)

    def perturbed(self, eye, rng, ulp):
        """Its frame rounded about its centre, its centre moved by a rounding."""
        lo, hi = self.bounds()
        c = 0.5 * (np.asarray(lo) + hi)
        cl = c - self.origin
        t = np.eye(4)
        t[:3, :3] += ulp * rng.choice([-1.0, 1.0], (3, 3))
        t[:3, 3] = cl - t[:3, :3] @ cl
        ti = np.linalg.inv(t)
        move = ulp * np.abs(c - eye) * rng.choice([-1.0, 1.0], 3)
        box = None if self.bounds_box is None else self.bounds_box + move
        return replace(self, matrix=ti.T @ self.matrix @ ti, bounds_box=box, origin=self.origin + move)

    def textbook_crossings(self, o, d, A):
        """The homogeneous quadratic in the matrix's own coordinates, roots clipped to the box."""
        q = [[A.scalar(v) for v in row] for row in self.matrix]
        origin = naive.vec(self.origin, A)
        o = naive.sub(o, origin)
        oh = (o[0], o[1], o[2], A.scalar(1.0))
        dh = (d[0], d[1], d[2], A.scalar(0.0))
        roots = naive.quadratic(_form(q, dh, dh), 2 * _form(q, dh, oh), _form(q, oh, oh), A)
        if self.bounds_box is None:
            return roots
        lo, hi = naive.sub(naive.vec(self.bounds_box[0], A), origin), naive.sub(naive.vec(self.bounds_box[1], A), origin)

        def in_box(p, skip=None):
            ok = True
            for i in range(3):
                if i != skip:
                    ok = ok & (p[i] >= lo[i]) & (p[i] <= hi[i])
            return ok

        out = []
        for t in roots:
            p, finite = naive.point(o, d, t)
            out.append(naive.keep(t, finite & in_box(p), A))
        if self.capped:
            for i in range(3):
                for bound in (lo[i], hi[i]):
                    t = (bound - o[i]) / naive.safe(d[i])
                    p, finite = naive.point(o, d, t)
                    ph = (p[0], p[1], p[2], A.scalar(1.0))
                    out.append(naive.keep(t, (d[i] != 0) & in_box(p, skip=i) & (_form(q, ph, ph) <= 0), A))
        return out


def _form(q, x, y):
    """x^T Q y for homogeneous 4-vectors given as 4-tuples."""
    total = 0
    for i in range(4):
        row = 0
        for j in range(4):
            if q[i][j] != 0:
                row = row + q[i][j] * y[j]
        total = total + x[i] * row
    return total


__all__ = ["Quadric"]
