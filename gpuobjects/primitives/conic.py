"""The conic: a region of a plane bounded by a conic section.

Lit on the side it is seen from, as the other planar shapes
(:mod:`gpuobjects.primitives.planar`); its outward normal is ``u x v``, its
bounding area one rectangle around its region in its plane (two for a
hyperbola's branches), widened outward by half a pixel.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..lighting import Material
from . import naive
from .base import MeshLevel, MeshLevels, Placement, Primitive, ViewTransform, perturb
from .geometry import vec3
from .layout import Layout, Slot
from .planar import dual_basis, one_hit, plane_hit

if TYPE_CHECKING:
    import trimesh


CONIC_RTOL = 1e-14
"""Relative tolerance of the conic classification, scale-free: the quadratic
part's eigenvalues go as the axes' inverse squares, so an ellipse of axis
ratio up to 1e7 given through its matrix is an ellipse (as for quadrics)."""


def _central(a2) -> bool:
    """The quadratic part ``a2`` (2 x 2) is invertible relative to its own size:
    a central conic (ellipse, hyperbola), not a parabola."""
    lam = np.abs(np.linalg.eigvalsh(a2))
    return bool(lam.min() > CONIC_RTOL * lam.max())


def _degenerate(c) -> bool:
    """A point, a line or a pair of lines, judged scale-free: a central conic whose
    value at its centre, ``c22 - b.A^-1.b``, cancels to nothing against its terms;
    a parabola whose linear part has no component along the quadratic part's null
    direction (then it is two parallel lines or none)."""
    a2, b, k = c[:2, :2], c[:2, 2], c[2, 2]
    if _central(a2):
        centre = -np.linalg.solve(a2, b)
        at_centre = k + b @ centre
        return bool(abs(at_centre) <= CONIC_RTOL * (abs(k) + abs(b @ centre)))
    lam, vecs = np.linalg.eigh(a2)
    null = vecs[:, int(np.argmin(np.abs(lam)))]
    return bool(abs(b @ null) <= 1e-6 * np.linalg.norm(b)) if np.any(b) else True


@dataclass(frozen=True, eq=False)
class Conic(Primitive):
    """The region ``[x y 1] C [x y 1]^T <= 0`` of a plane, where a point is
    ``origin + x u + y v``; clipped to ``|x| <= extent[0], |y| <= extent[1]``.

    ``matrix`` C is 3 x 3 symmetric and non-singular. An ellipse (the 2 x 2
    part positive definite) is bounded and needs no ``extent``; a parabola
    or hyperbola region, or the outside of an ellipse, is unbounded and must
    give one. GPU (:attr:`LAYOUT`): the plane's origin and dual vectors, C,
    and the bounding rectangles (centre, two half axes): one, or two for the
    two branches of a hyperbola.
    """

    TYPE = "conic"
    EXAMPLES = ("ellipse", "parabola", "hyperbola")
    DEGENERATE = "ellipse with axis ratio 1e6, zoomed to it"
    FLOAT32_LIMITED = {"degenerate": None}
    LAYOUT = Layout("conic", "Conic", Slot("origin", "vec3", doc="view space: point (x, y) is origin + x u + y v"),
                    Slot("extent", "vec2"), Slot("dual_u", "vec3", doc="x = dot(p - origin, dual_u)"),
                    Slot("dual_v", "vec3"), Slot("clipped", "bool"),
                    Slot("c0", "vec3", doc="C00, C01, C02 (C normalised to max |C| = 1)"),
                    Slot("c1", "vec3", doc="C11, C12, C22"),
                    Slot("rects", "int", doc="bounding rectangles: 1, or 2 for a hyperbola's branches"),
                    Slot("rect_center", "vec3", 2, doc="view space"), Slot("rect_a", "vec3", 2),
                    Slot("rect_b", "vec3", 2))
    bound_vertices = 12

    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    matrix: np.ndarray
    extent: np.ndarray | None = None
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        for key in ("origin", "u", "v"):
            object.__setattr__(self, key, vec3(getattr(self, key), key))
        if not np.linalg.norm(np.cross(self.u, self.v)) > 1e-12 * np.linalg.norm(self.u) * np.linalg.norm(self.v):
            raise InputError("u and v are zero or parallel: they must span the conic's plane", key="v")
        c = np.asarray(self.matrix, dtype=np.float64).reshape(3, 3)
        scale = np.abs(c).max()
        if not np.all(np.isfinite(c)) or scale == 0.0:
            raise InputError("must be a finite, non-zero 3 x 3 matrix", key="matrix")
        if not np.allclose(c, c.T, rtol=0.0, atol=1e-9 * scale):
            raise InputError("must be symmetric", key="matrix")
        c = 0.5 * (c + c.T) / scale
        if np.abs(c[:2, :2]).max() < 1e-12:
            raise InputError("its quadratic part (upper-left 2 x 2) is zero: a line, not a conic", key="matrix")
        if _degenerate(c):
            raise InputError("is singular: a degenerate conic (a point, a line or a pair of lines)", key="matrix")
        object.__setattr__(self, "matrix", c)
        if self.extent is not None:
            e = np.asarray(self.extent, dtype=np.float64).reshape(2)
            if not (np.all(np.isfinite(e)) and np.all(e > 0.0)):
                raise InputError(f"must be two numbers > 0, got {e.tolist()}", key="extent")
            object.__setattr__(self, "extent", e)
        elif not self.is_ellipse:
            raise InputError("the region is unbounded (a parabola, a hyperbola or the outside of an ellipse): "
                             "give extent = [half width, half height] in the plane's x, y", key="extent")
        object.__setattr__(self, "_rect", self._bounding_rect())

    @classmethod
    def _read(cls, f):
        return dict(origin=f.vector("origin", 3), u=f.vector("u", 3), v=f.vector("v", 3),
                    matrix=f.matrix("matrix", (3, 3)), extent=f.vector("extent", 2, default=None))

    @property
    def is_ellipse(self) -> bool:
        return bool(np.all(np.linalg.eigvalsh(self.matrix[:2, :2]) > 0.0))

    @property
    def kind(self) -> str:
        det2 = np.linalg.det(self.matrix[:2, :2])
        if self.is_ellipse:
            return "ellipse"
        if not _central(self.matrix[:2, :2]):
            return "parabola"
        return "hyperbola" if det2 < 0 else "ellipse (outside)"

    def f(self, x, y):
        c = self.matrix
        return c[0, 0] * x * x + 2 * c[0, 1] * x * y + c[1, 1] * y * y + 2 * (c[0, 2] * x + c[1, 2] * y) + c[2, 2]

    def _bounding_rect(self):
        """[(centre (2,), half axis a (2,), half axis b (2,)), ...]: one or two rectangles in plane coordinates."""
        c = self.matrix
        candidates = []
        if self.is_ellipse:
            a2 = c[:2, :2]
            x0 = -np.linalg.solve(a2, c[:2, 2])
            k = c[2, 2] + c[:2, 2] @ x0
            if not k < 0.0:
                raise InputError("the ellipse is empty (no real points)", key="matrix")
            lam, vecs = np.linalg.eigh(a2)
            s = np.sqrt(-k / lam)
            candidates.append([(x0, vecs[:, 0] * s[0], vecs[:, 1] * s[1])])
            half = np.sqrt(-k * np.diag(np.linalg.inv(a2)))
            lo, hi = x0 - half, x0 + half
        else:
            lo, hi = np.full(2, -np.inf), np.full(2, np.inf)
        if self.extent is not None:
            lo, hi = np.maximum(lo, -self.extent), np.minimum(hi, self.extent)
            if np.any(lo >= hi):
                raise InputError("the region lies wholly outside extent", key="extent")
            box = self._region_box(lo, hi)
            if box is None:
                raise InputError("the region [x y 1] C [x y 1]^T <= 0 is empty within extent", key="extent")
            candidates.append(self._split_rects(*box))
        return min(candidates, key=lambda rects: sum(abs(a[0] * b[1] - a[1] * b[0]) for _, a, b in rects))

    def _split_rects(self, lo, hi):
        """One or two rectangles covering the region in [lo, hi]: the whole
        box, or its halves split at the conic's centre or the box's middle
        (two branches of a hyperbola need two), whichever has less area."""
        def rect(a, b):
            mid, half = 0.5 * (a + b), 0.5 * (b - a)
            return (mid, np.array([half[0], 0.0]), np.array([0.0, half[1]]))

        options = [[rect(lo, hi)]]
        splits = [0.5 * (lo + hi)]
        a2 = self.matrix[:2, :2]
        if _central(a2):
            splits.append(-np.linalg.solve(a2, self.matrix[:2, 2]))
        for point in splits:
            for axis in (0, 1):
                if not lo[axis] < point[axis] < hi[axis]:
                    continue
                upper_lo, lower_hi = lo.copy(), hi.copy()
                upper_lo[axis] = lower_hi[axis] = point[axis]
                halves = [self._region_box(lo, lower_hi), self._region_box(upper_lo, hi)]
                options.append([rect(*h) for h in halves if h is not None])
        return min(options, key=lambda rects: sum(4 * a[0] * b[1] for _, a, b in rects))

    def _region_box(self, lo, hi):
        """Exact (lo, hi) bounds of the region inside the box [lo, hi], or None if empty.

        The region's outline is made of conic arcs and box edges, so its
        extremes lie among: box corners inside it, conic-edge crossings, and
        the conic's own x- and y-extreme points inside the box.
        """
        c = self.matrix
        pts = [np.array([x, y]) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]
        pts = [p for p in pts if self.f(*p) <= 0.0]

        def roots(a, b, cc):                      # a t^2 + 2 b t + cc = 0
            if a == 0.0:
                return [] if b == 0.0 else [-cc / (2.0 * b)]
            d = b * b - a * cc
            return [] if d < 0.0 else [(-b - np.sqrt(d)) / a, (-b + np.sqrt(d)) / a]

        for x in (lo[0], hi[0]):                  # crossings with vertical edges
            pts += [np.array([x, y]) for y in roots(c[1, 1], c[0, 1] * x + c[1, 2],
                                                    c[0, 0] * x * x + 2 * c[0, 2] * x + c[2, 2])]
        for y in (lo[1], hi[1]):                  # with horizontal edges
            pts += [np.array([x, y]) for x in roots(c[0, 0], c[0, 1] * y + c[0, 2],
                                                    c[1, 1] * y * y + 2 * c[1, 2] * y + c[2, 2])]
        # x-extremes: df/dy = 0, y = -(c01 x + c12) / c11; y-extremes: df/dx = 0
        for i, j in ((0, 1), (1, 0)):
            if c[j, j] != 0.0:
                # the other coordinate as  o = m * s + e  along the line df/d(other) = 0
                m, e = -c[i, j] / c[j, j], -c[j, 2] / c[j, j]
                a = c[i, i] + 2 * c[i, j] * m + c[j, j] * m * m
                b = c[i, j] * e + c[j, j] * m * e + c[i, 2] + c[j, 2] * m
                cc = c[j, j] * e * e + 2 * c[j, 2] * e + c[2, 2]
                for t in roots(a, b, cc):
                    p = np.empty(2)
                    p[i], p[j] = t, m * t + e
                    pts.append(p)
        tol = 1e-9 * max(1.0, np.abs(lo).max(), np.abs(hi).max())
        pts = [p for p in pts if np.all(p >= lo - tol) and np.all(p <= hi + tol)]
        if not pts:
            g = np.linspace(0.0, 1.0, 65)       # a region wholly inside, touching nothing
            x, y = np.meshgrid(lo[0] + g * (hi[0] - lo[0]), lo[1] + g * (hi[1] - lo[1]))
            return None if not np.any(self.f(x, y) <= 0.0) else (lo, hi)
        pts = np.array(pts)
        pad = 1e-9 * (hi - lo)
        return np.maximum(pts.min(axis=0) - pad, lo), np.minimum(pts.max(axis=0) + pad, hi)

    @property
    def normal(self):
        n = np.cross(self.u, self.v)
        return n / np.linalg.norm(n)

    def plane_point(self, xy):
        xy = np.asarray(xy, dtype=np.float64)
        return self.origin + xy[..., :1] * self.u + xy[..., 1:2] * self.v

    def hits(self, origins, dirs):
        n = self.normal
        t, rel = plane_hit(origins, dirs, self.origin, n)
        us, vs = dual_basis(self.u, self.v)
        with np.errstate(invalid="ignore"):
            x, y = rel @ us, rel @ vs
            inside = self.f(x, y) <= 0.0
            if self.extent is not None:
                inside &= (np.abs(x) <= self.extent[0]) & (np.abs(y) <= self.extent[1])
        return one_hit(t, inside, n)

    def bounds(self):
        corners = np.concatenate([self.plane_point(center + np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]])
                                                   @ np.stack([a, b])) for center, a, b in self._rect])
        return corners.min(axis=0), corners.max(axis=0)

    def gpu_params(self, view: ViewTransform):
        us, vs = dual_basis(self.u, self.v)
        c = self.matrix
        centers, rect_a, rect_b = [], [], []
        for center, a, b in self._rect:
            centers.append(view.point(self.plane_point(center)))
            rect_a.append(view.vector(a[0] * self.u + a[1] * self.v))
            rect_b.append(view.vector(b[0] * self.u + b[1] * self.v))
        pad = [np.zeros(3)] * (2 - len(self._rect))
        return self.LAYOUT.pack(origin=view.point(self.origin),
                                extent=self.extent if self.extent is not None else (0.0, 0.0),
                                dual_u=view.vector(us), dual_v=view.vector(vs), clipped=float(self.extent is not None),
                                c0=[c[0, 0], c[0, 1], c[0, 2]], c1=[c[1, 1], c[1, 2], c[2, 2]],
                                rects=float(len(self._rect)), rect_center=centers + pad, rect_a=rect_a + pad,
                                rect_b=rect_b + pad)

    # -- the mesh path -------------------------------------------------------------------
    def distance(self, points):
        """The distance off the plane, and in it, where the point lies outside the region,
        the first-order |f| / |grad f| to the conic (exact on the curve) or the distance
        to the extent's box edge where that is nearer."""
        p = np.asarray(points, dtype=np.float64) - self.origin
        off = p @ self.normal
        us, vs = dual_basis(self.u, self.v)
        x, y = p @ us, p @ vs
        m = self.matrix
        f = self.f(x, y)
        grad = 2.0 * np.stack([m[0, 0] * x + m[0, 1] * y + m[0, 2], m[0, 1] * x + m[1, 1] * y + m[1, 2]], axis=1)
        world = grad[:, :1] * us + grad[:, 1:] * vs          # the in-plane gradient in world units
        outside = np.maximum(f, 0.0) / np.maximum(np.linalg.norm(world, axis=1), 1e-300)
        if self.extent is not None:
            box = np.maximum(np.abs(x) - self.extent[0], 0.0) * np.linalg.norm(self.u) + \
                np.maximum(np.abs(y) - self.extent[1], 0.0) * np.linalg.norm(self.v)
            outside = np.maximum(outside, box)
        return np.hypot(off, outside)

    def mesh_levels(self):
        """Marching squares on grids of 8 to 8,192 cells, and the 512 grid's contours refined
        onto the curve 16 to 256 times, the two families merged coarse to fine by triangle count
        (:meth:`MeshLevels.merged`; the grids first on a tie). A refined level's count is
        ``k`` times the 512 grid's (each contour edge split ``k`` times, one fan triangle an
        edge), so placing it builds that grid, not it: the coarse levels are had without the
        grid of 8,192 or the 64 and 256 refinements, which take seconds."""
        grids = [MeshLevel(f"grid {n}", partial(conic_mesh, self, n)) for n in (8, 32, 128, 512, 2048, 8192)]
        refined = [MeshLevel(f"grid 512 x {k} on the curve", partial(conic_mesh, self, 512, k),
                             faces=partial(_times_faces, grids[3], k)) for k in (16, 64, 256)]
        return MeshLevels.merged(grids, refined)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        material = material or Material()
        o, u, v = at.point([0, 0, 0]), at.vector([1, 0, 0]), at.vector([0, 1, 0])
        if degenerate:      # the unit circle in a frame squeezed 1e6 times along v
            return cls(o, u, at.vector([0, 1e-6, 0]), np.diag([1.0, 1.0, -1.0]), None, material)
        if variant == "parabola":
            return cls(o, u, v, [[0.0, 0.0, -0.5], [0.0, 1.0, 0.0], [-0.5, 0.0, -0.8]], [1.2, 1.1 * jitter[0]],
                       material)
        if variant == "hyperbola":
            return cls(o, u, v, [[-1.0, 0.0, 0.0], [0.0, 1.5, 0.0], [0.0, 0.0, 0.05]], [1.3, 1.0 * jitter[0]],
                       material)
        return cls(o, u, v, [[1.0, 0.3, 0.1], [0.3, 2.5 * jitter[0], 0.0], [0.1, 0.0, -1.0]], None, material)

    def degenerate_focus(self):
        lo, hi = self.bounds()
        return 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo)) / 6e-6

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("origin",), lengths=("u", "v"))

    def textbook_crossings(self, o, d, A):
        t, ok, p = naive.plane(self.origin, self.normal, o, d, A)
        u, v, n = naive.vec(self.u, A), naive.vec(self.v, A), naive.vec(self.normal, A)
        vn, nu = naive.cross(v, n), naive.cross(n, u)
        rel = naive.sub(p, naive.vec(self.origin, A))
        x = naive.dot(rel, vn) / naive.dot(u, vn)
        y = naive.dot(rel, nu) / naive.dot(v, nu)
        m = [[A.scalar(c) for c in row] for row in self.matrix]
        f = m[0][0] * x * x + 2 * m[0][1] * x * y + m[1][1] * y * y + 2 * (m[0][2] * x + m[1][2] * y) + m[2][2]
        inside = ok & (f <= 0)
        if self.extent is not None:
            ex, ey = (A.scalar(e) for e in self.extent)
            inside = inside & (abs(x) <= ex) & (abs(y) <= ey)
        return [naive.keep(t, inside, A)]

    def flat_face(self):
        return self.plane_point(self._rect[0][0]), self.normal


def conic_mesh(c: Conic, n: int, refine: int = 1) -> trimesh.Trimesh:
    """The conic's region on an n x n grid of its rectangles by marching squares, triangulated
    as a fan of each contour around its centroid (regions are star-shaped from it here).
    ``refine`` > 1 splits every contour edge that many times and moves the new
    points onto the conic (Newton along the gradient of f), so levels beyond
    what a grid can hold stay on the curve."""
    from skimage.measure import find_contours

    from .meshing import merged

    tris = []
    for mid, a, b in c._bounding_rect():
        half = np.abs(a) + np.abs(b)
        lo, hi = mid - 1.02 * half, mid + 1.02 * half
        xs = np.linspace(lo[0], hi[0], n)
        ys = np.linspace(lo[1], hi[1], n)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        field_ = np.maximum(c.f(gx.ravel(), gy.ravel()).reshape(n, n), -1.0)
        if c.extent is not None:
            ex, ey = c.extent
            field_ = np.maximum(field_, np.maximum(np.abs(gx) - ex, np.abs(gy) - ey))
        for contour in find_contours(field_, 0.0):
            px = lo[0] + contour[:, 0] * (hi[0] - lo[0]) / (n - 1)
            py = lo[1] + contour[:, 1] * (hi[1] - lo[1]) / (n - 1)
            if refine > 1:
                s = np.arange(refine) / refine
                px = np.concatenate([(1 - s) * a + s * b for a, b in zip(px[:-1], px[1:])] + [px[-1:]])
                py = np.concatenate([(1 - s) * a + s * b for a, b in zip(py[:-1], py[1:])] + [py[-1:]])
                px, py = _onto_conic(c, px, py)
            cx, cy = px.mean(), py.mean()
            for i in range(len(px) - 1):
                tris.append([(cx, cy), (px[i], py[i]), (px[i + 1], py[i + 1])])
    tris = np.asarray(tris)
    world = c.origin + tris[..., :1] * c.u + tris[..., 1:] * c.v
    mesh = merged(world.reshape(-1, 3), np.arange(3 * len(tris)).reshape(-1, 3))
    normal = np.cross(c.u, c.v)
    flip = mesh.face_normals @ normal < 0
    mesh.faces[flip] = mesh.faces[flip][:, ::-1]
    return mesh


def _times_faces(level: MeshLevel, k: int) -> int:
    return k * level.faces


def _onto_conic(c: Conic, x, y, iterations=3):
    """Points moved onto f(x, y) = 0 along the gradient, except where the
    extent's box edge is nearer (those stay: they are the region's border)."""
    m = c.matrix
    for _ in range(iterations):
        f = c.f(x, y)
        gx = 2.0 * (m[0, 0] * x + m[0, 1] * y + m[0, 2])
        gy = 2.0 * (m[0, 1] * x + m[1, 1] * y + m[1, 2])
        gg = np.where(gx * gx + gy * gy > 0, gx * gx + gy * gy, 1.0)
        nx, ny = x - f * gx / gg, y - f * gy / gg
        if c.extent is not None:
            ex, ey = c.extent
            border = (np.abs(x) >= ex * (1 - 1e-9)) | (np.abs(y) >= ey * (1 - 1e-9))
            nx, ny = np.where(border, x, nx), np.where(border, y, ny)
        x, y = nx, ny
    return x, y


__all__ = ["Conic"]
