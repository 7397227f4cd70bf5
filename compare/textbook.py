"""Textbook ray casting of every primitive, in any number system.

The formulas here are the ones a first implementation writes: the quadratic
``(-b +- sqrt(b^2 - 4ac)) / 2a`` in world coordinates, slabs as world planes
``n . x <= w``, Moller-Trumbore for triangles. They are written once,
vectorised over rays, and run in two number systems (:class:`Arithmetic`):

* ``FLOAT32``: NumPy float32 on world-space data, the *naive* formulation
  the stress matrix (:mod:`gpuobjects.compare.stress`) sets against the
  robust renderer: no camera-relative coordinates, no stable quadratic;
* ``exact()``: mpmath at 40 significant digits on the very float64 inputs
  the twin sees, the arbitrary-precision *oracle* the float64 twin is
  checked against (cancellation in ``b^2 - 4ac`` costs at most the 16
  digits a float64 input carries, which 40 digits absorb).

``first_hit(obj, origins, dirs, t_min, t_max, arith)`` returns the ray
parameter of the nearest crossing in [t_min, t_max] (+inf on a miss), as
float64. Semantics follow the twin (``gpuobjects.primitives``): closed
solids are their surfaces, CSG shows the first change of the tree's inside
state.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
import numpy as np

from gpuobjects.primitives import (Box, Circle, Cone, Conic, Csg, Parallelepiped, Parallelogram, Quadric, Sphere,
                                   Tetrahedron, Triangle)
from gpuobjects.primitives.csg_tree import OPS


@dataclass(frozen=True)
class Arithmetic:
    """A number system for vectorised code: arrays of its numbers over rays."""

    name: str
    array: object           # float64 ndarray -> array in this system
    scalar: object          # float -> scalar in this system
    sqrt: object
    to_float: object        # array -> float64 ndarray

    def where(self, cond, a, b):
        return np.where(cond, a, b)


FLOAT32 = Arithmetic(
    "float32",
    array=lambda x: np.asarray(x, dtype=np.float32),
    scalar=np.float32,
    sqrt=np.sqrt,
    to_float=lambda x: np.asarray(x, dtype=np.float64),
)


def exact(digits: int = 40) -> Arithmetic:
    """mpmath arithmetic with ``digits`` significant digits (sets mpmath's global precision)."""
    mpmath.mp.dps = digits
    to_mpf = np.vectorize(mpmath.mpf, otypes=[object])
    return Arithmetic(
        f"mpmath {digits} digits",
        array=lambda x: to_mpf(np.asarray(x, dtype=np.float64)),
        scalar=lambda x: mpmath.mpf(float(x)),
        sqrt=np.vectorize(mpmath.sqrt, otypes=[object]),
        to_float=lambda x: np.array([float(v) for v in np.ravel(x)]).reshape(np.shape(x)),
    )


# -- vectors are tuples of three components (arrays over rays, or scalars) ---------
def _v(p, A):
    return tuple(A.scalar(c) for c in np.asarray(p, dtype=np.float64).reshape(3))


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _safe(den):
    """``den`` with zeros replaced by one (the caller masks those rays)."""
    return np.where(den == 0, 1, den)


def _inf_like(x, A):
    return np.where(np.ones(np.shape(x), dtype=bool), A.scalar(np.inf), x)


# -- crossings along the whole line, +inf where absent ----------------------------
def _quadratic(a, b, c, A):
    """Both roots of a t^2 + b t + c = 0, the textbook way."""
    disc = b * b - 4 * a * c
    real = disc >= 0
    s = A.sqrt(np.where(real, disc, 0))
    den = _safe(2 * a)
    inf = A.scalar(np.inf)
    linear = a == 0
    lin = -c / _safe(b)
    t0 = np.where(linear, np.where(b == 0, inf, lin), np.where(real, (-b - s) / den, inf))
    t1 = np.where(linear, inf, np.where(real, (-b + s) / den, inf))
    return [t0, t1]


def _keep(t, ok, A):
    return np.where(ok, t, A.scalar(np.inf))


def _point(o, d, t):
    finite = np.isfinite(np.asarray(t, dtype=np.float64))
    tt = np.where(finite, t, 0)
    return _add(o, _mul(d, tt)), finite


def _sphere(s: Sphere, o, d, A):
    c = _v(s.center, A)
    r = A.scalar(s.radius)
    oc = _sub(o, c)
    return _quadratic(_dot(d, d), 2 * _dot(d, oc), _dot(oc, oc) - r * r, A)


def _quadric_form(q, x, y):
    """x^T Q y for homogeneous 4-vectors given as 4-tuples."""
    total = 0
    for i in range(4):
        row = 0
        for j in range(4):
            if q[i][j] != 0:
                row = row + q[i][j] * y[j]
        total = total + x[i] * row
    return total


def _quadric(qd: Quadric, o, d, A):
    q = [[A.scalar(v) for v in row] for row in qd.matrix]
    origin = _v(qd.origin, A)
    o = _sub(o, origin)                 # the matrix's own coordinates
    oh = (o[0], o[1], o[2], A.scalar(1.0))
    dh = (d[0], d[1], d[2], A.scalar(0.0))
    roots = _quadratic(_quadric_form(q, dh, dh), 2 * _quadric_form(q, dh, oh), _quadric_form(q, oh, oh), A)
    if qd.bounds_box is None:
        return roots
    lo, hi = _sub(_v(qd.bounds_box[0], A), origin), _sub(_v(qd.bounds_box[1], A), origin)

    def in_box(p, skip=None):
        ok = True
        for i in range(3):
            if i != skip:
                ok = ok & (p[i] >= lo[i]) & (p[i] <= hi[i])
        return ok

    out = []
    for t in roots:
        p, finite = _point(o, d, t)
        out.append(_keep(t, finite & in_box(p), A))
    if qd.capped:
        for i in range(3):
            for bound in (lo[i], hi[i]):
                t = (bound - o[i]) / _safe(d[i])
                p, finite = _point(o, d, t)
                ph = (p[0], p[1], p[2], A.scalar(1.0))
                out.append(_keep(t, (d[i] != 0) & in_box(p, skip=i) & (_quadric_form(q, ph, ph) <= 0), A))
    return out


def _cone(cn: Cone, o, d, A):
    a = _v(cn.start, A)
    axis = np.asarray(cn.end, dtype=np.float64) - cn.start
    length = float(np.linalg.norm(axis))
    w = _v(axis / length, A)
    L = A.scalar(length)
    r0, r1 = (A.scalar(r) for r in cn.radii)
    k = (r1 - r0) / L
    oa = _sub(o, a)
    h0, hd = _dot(oa, w), _dot(d, w)
    qa = _dot(d, d) - hd * hd - k * k * hd * hd
    qb = 2 * (_dot(oa, d) - h0 * hd - k * hd * (r0 + k * h0))
    qc = _dot(oa, oa) - h0 * h0 - (r0 + k * h0) * (r0 + k * h0)
    out = []
    for t in _quadratic(qa, qb, qc, A):
        p, finite = _point(o, d, t)
        h = _dot(_sub(p, a), w)
        out.append(_keep(t, finite & (h >= 0) & (h <= L) & (r0 + k * h >= 0), A))
    if cn.capped:
        for level, r in ((A.scalar(0.0), r0), (L, r1)):
            t = (level - h0) / _safe(hd)
            p, finite = _point(o, d, t)
            pa = _sub(p, a)
            h = _dot(pa, w)
            radial = _dot(pa, pa) - h * h
            out.append(_keep(t, (hd != 0) & finite & (radial <= r * r), A))
    return out


def _halfspaces(planes, o, d, A):
    """Entry and exit of the convex set n_k . (x - p_k) <= e_k (Cyrus-Beck), for
    ``planes`` of (n, p, e) given in float64 and combined in ``A`` (so that the
    oracle forms the offsets n . p exactly, however far p lies)."""
    lo = _inf_like(o[0], A) * -1
    hi = _inf_like(o[0], A)
    empty = np.zeros(np.shape(o[0]), dtype=bool)
    for n, p, e in planes:
        n = _v(n, A)
        nd = _dot(n, d)
        num = A.scalar(e) - _dot(n, _sub(o, _v(p, A)))
        t = num / _safe(nd)
        lo = np.where(nd < 0, np.where(t > lo, t, lo), lo)
        hi = np.where(nd > 0, np.where(t < hi, t, hi), hi)
        empty = empty | ((nd == 0) & (num < 0))
    ok = ~empty & (lo <= hi)
    return [_keep(lo, ok, A), _keep(hi, ok, A)]


def _box_planes(b: Box):
    return [(s * a, b.center, h) for s in (1.0, -1.0) for a, h in zip(b.axes, b.half_extents)]


def _parallelepiped_planes(p: Parallelepiped):
    n, w = p.slabs()
    return [(s * ni, p.center, wi) for s in (1.0, -1.0) for ni, wi in zip(n, w)]


def _tetrahedron_planes(t: Tetrahedron):
    n, _ = t.planes()
    return [(n[i], t.vertices[face[0]], 0.0) for i, face in enumerate(t.FACES)]


def _triangle(tr: Triangle, o, d, A, parallelogram=False):
    if parallelogram:
        v0 = _v(tr.corner, A)
        e1, e2 = _v(tr.edge1, A), _v(tr.edge2, A)
    else:
        v0, v1, v2 = (_v(v, A) for v in tr.vertices)
        e1, e2 = _sub(v1, v0), _sub(v2, v0)
    p = _cross(d, e2)
    det = _dot(e1, p)
    inv = 1 / _safe(det)
    s = _sub(o, v0)
    u = _dot(s, p) * inv
    q = _cross(s, e1)
    v = _dot(d, q) * inv
    t = _dot(e2, q) * inv
    inside = (u >= 0) & (u <= 1) & (v >= 0) & ((v <= 1) if parallelogram else (u + v <= 1))
    return [_keep(t, (det != 0) & inside, A)]


def _plane(origin, normal, o, d, A):
    n = _v(normal, A)
    c = _v(origin, A)
    nd = _dot(n, d)
    t = _dot(n, _sub(c, o)) / _safe(nd)
    p, _ = _point(o, d, np.where(nd != 0, t, 0))
    return t, nd != 0, p


def _circle(ci: Circle, o, d, A):
    t, ok, p = _plane(ci.center, ci.normal, o, d, A)
    rel = _sub(p, _v(ci.center, A))
    r = A.scalar(ci.radius)
    return [_keep(t, ok & (_dot(rel, rel) <= r * r), A)]


def _conic(cn: Conic, o, d, A):
    normal = np.cross(cn.u, cn.v)
    t, ok, p = _plane(cn.origin, normal / np.linalg.norm(normal), o, d, A)
    u, v, n = _v(cn.u, A), _v(cn.v, A), _v(normal, A)
    vn, nu = _cross(v, n), _cross(n, u)
    rel = _sub(p, _v(cn.origin, A))
    x = _dot(rel, vn) / _dot(u, vn)
    y = _dot(rel, nu) / _dot(v, nu)
    m = [[A.scalar(c) for c in row] for row in cn.matrix]
    f = m[0][0] * x * x + 2 * m[0][1] * x * y + m[1][1] * y * y + 2 * (m[0][2] * x + m[1][2] * y) + m[2][2]
    inside = ok & (f <= 0)
    if cn.extent is not None:
        ex, ey = (A.scalar(e) for e in cn.extent)
        inside = inside & (abs(x) <= ex) & (abs(y) <= ey)
    return [_keep(t, inside, A)]


def crossings(obj, o, d, A) -> list:
    """Every crossing of ``obj``'s surface along the lines (list of (R,) arrays, +inf where none)."""
    if isinstance(obj, Sphere):
        return _sphere(obj, o, d, A)
    if isinstance(obj, Quadric):
        return _quadric(obj, o, d, A)
    if isinstance(obj, Cone):
        return _cone(obj, o, d, A)
    if isinstance(obj, Box):
        return _halfspaces(_box_planes(obj), o, d, A)
    if isinstance(obj, Parallelepiped):
        return _halfspaces(_parallelepiped_planes(obj), o, d, A)
    if isinstance(obj, Tetrahedron):
        return _halfspaces(_tetrahedron_planes(obj), o, d, A)
    if isinstance(obj, Triangle):
        return _triangle(obj, o, d, A)
    if isinstance(obj, Parallelogram):
        return _triangle(obj, o, d, A, parallelogram=True)
    if isinstance(obj, Circle):
        return _circle(obj, o, d, A)
    if isinstance(obj, Conic):
        return _conic(obj, o, d, A)
    raise TypeError(f"no textbook formulation for {type(obj).__name__}")


def _first_in_range(ts, t_min, t_max, A):
    best = _inf_like(t_min, A)
    for t in ts:
        ok = (t >= t_min) & (t <= t_max) & (t < best)
        best = np.where(ok, t, best)
    return best


def _csg_first(csg: Csg, o, d, t_min, t_max, A):
    """The first change of the tree's inside state in [t_min, t_max], by the
    project's CSG rule (``gpuobjects.primitives.csg``): all leaves' crossings in
    order, each toggling its leaf's bit (every leaf is bounded, so all bits are
    clear at t = -inf, and those before t_min give the state there); crossings
    within ``merge_window`` of a group's first are one event, whose surface is
    the lowest leaf whose crossing alone changes the state. One ray at a time
    (the events are few)."""
    events = []
    for i, leaf in enumerate(csg.leaves):
        events += [(t, i) for t in crossings(leaf, o, d, A)]
    t = np.stack([e[0] for e in events])
    leaf = np.array([e[1] for e in events])
    window = A.scalar(csg.merge_window)
    best = _inf_like(t_min, A).copy()
    for r in range(t.shape[1]):
        finite = [k for k in range(len(t)) if np.isfinite(float(t[k, r]))]
        order = sorted(finite, key=lambda k: (t[k, r], leaf[k]))
        bits = [False] * len(csg.leaves)
        j = 0
        while j < len(order) and t[order[j], r] < t_min[r]:      # before t_min: the state there
            bits[leaf[order[j]]] = not bits[leaf[order[j]]]
            j += 1
        inside = _scalar_tree(csg.codes, bits)
        while j < len(order):
            first = t[order[j], r]
            group = [order[j]]
            j += 1
            while j < len(order) and t[order[j], r] <= first + window:
                group.append(order[j])
                j += 1
            after = list(bits)
            for k in group:
                after[leaf[k]] = not after[leaf[k]]
            now = _scalar_tree(csg.codes, after)
            if now != inside and first <= t_max[r]:
                lone = []
                for k in group:
                    flipped = list(bits)
                    flipped[leaf[k]] = not flipped[leaf[k]]
                    if _scalar_tree(csg.codes, flipped) != inside:
                        lone.append(k)
                pick = min(lone or group, key=lambda k: (leaf[k], t[k, r]))
                best[r] = t[pick, r]
                break
            bits, inside = after, now
    return best


def _scalar_tree(codes, bits):
    stack = []
    for c in codes:
        if c < 32:
            stack.append(bits[c])
        else:
            a = stack.pop()
            b = stack.pop()
            stack.append((b or a) if c == OPS["union"] else (b and a) if c == OPS["intersection"] else (b and not a))
    return stack[0]


def first_hit(obj, origins, dirs, t_min, t_max, A: Arithmetic) -> np.ndarray:
    """Nearest crossing in [t_min, t_max] per ray (float64, +inf on a miss), computed in ``A``."""
    o = tuple(A.array(origins[:, i]) for i in range(3))
    d = tuple(A.array(dirs[:, i]) for i in range(3))
    lo, hi = A.array(t_min), A.array(t_max)
    with np.errstate(all="ignore"):
        if isinstance(obj, Csg):
            best = _csg_first(obj, o, d, lo, hi, A)
        else:
            best = _first_in_range(crossings(obj, o, d, A), lo, hi, A)
        return A.to_float(best)
