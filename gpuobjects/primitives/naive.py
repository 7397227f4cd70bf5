"""The textbook formulas, in any number system: what each kind's
``textbook_crossings`` is written with.

These are the forms a first implementation writes: the quadratic
``(-b +- sqrt(b^2 - 4ac)) / 2a`` in world coordinates, slabs as world planes
``n . x <= w``, Moller-Trumbore for triangles. They are vectorised over rays
and generic in the arithmetic ``A`` (an object with ``scalar``, ``sqrt``:
:class:`gpuobjects.compare.textbook.Arithmetic`), so that the stress matrix
runs them in float32 (the *naive* renderer it sets against the robust one)
and in mpmath (the *oracle* the float64 twin is checked against).

Vectors are tuples of three components, each an array over rays or a scalar.
"""

from __future__ import annotations

import numpy as np


def vec(p, A):
    return tuple(A.scalar(c) for c in np.asarray(p, dtype=np.float64).reshape(3))


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def safe(den):
    """``den`` with zeros replaced by one (the caller masks those rays)."""
    return np.where(den == 0, 1, den)


def inf_like(x, A):
    return np.where(np.ones(np.shape(x), dtype=bool), A.scalar(np.inf), x)


def quadratic(a, b, c, A):
    """Both roots of a t^2 + b t + c = 0, the textbook way (+inf where none)."""
    disc = b * b - 4 * a * c
    real = disc >= 0
    s = A.sqrt(np.where(real, disc, 0))
    den = safe(2 * a)
    inf = A.scalar(np.inf)
    linear = a == 0
    lin = -c / safe(b)
    t0 = np.where(linear, np.where(b == 0, inf, lin), np.where(real, (-b - s) / den, inf))
    t1 = np.where(linear, inf, np.where(real, (-b + s) / den, inf))
    return [t0, t1]


def keep(t, ok, A):
    return np.where(ok, t, A.scalar(np.inf))


def point(o, d, t):
    """``o + t d`` where ``t`` is finite (0 elsewhere), and where it is."""
    finite = np.isfinite(np.asarray(t, dtype=np.float64))
    tt = np.where(finite, t, 0)
    return add(o, mul(d, tt)), finite


def halfspaces(planes, o, d, A):
    """Entry and exit of the convex set n_k . (x - p_k) <= e_k (Cyrus-Beck), for
    ``planes`` of (n, p, e) given in float64 and combined in ``A`` (so that the
    oracle forms the offsets n . p exactly, however far p lies)."""
    lo = inf_like(o[0], A) * -1
    hi = inf_like(o[0], A)
    empty = np.zeros(np.shape(o[0]), dtype=bool)
    for n, p, e in planes:
        n = vec(n, A)
        nd = dot(n, d)
        num = A.scalar(e) - dot(n, sub(o, vec(p, A)))
        t = num / safe(nd)
        lo = np.where(nd < 0, np.where(t > lo, t, lo), lo)
        hi = np.where(nd > 0, np.where(t < hi, t, hi), hi)
        empty = empty | ((nd == 0) & (num < 0))
    ok = ~empty & (lo <= hi)
    return [keep(lo, ok, A), keep(hi, ok, A)]


def moller_trumbore(v0, e1, e2, o, d, A, parallelogram=False):
    """Moller-Trumbore on the triangle (or parallelogram) at ``v0`` with edges
    ``e1``, ``e2`` (vectors in ``A``): [t]."""
    p = cross(d, e2)
    det = dot(e1, p)
    inv = 1 / safe(det)
    s = sub(o, v0)
    u = dot(s, p) * inv
    q = cross(s, e1)
    v = dot(d, q) * inv
    t = dot(e2, q) * inv
    inside = (u >= 0) & (u <= 1) & (v >= 0) & ((v <= 1) if parallelogram else (u + v <= 1))
    return [keep(t, (det != 0) & inside, A)]


def plane(origin, normal, o, d, A):
    """Where the lines meet the plane through ``origin``: (t, not parallel, point)."""
    n = vec(normal, A)
    c = vec(origin, A)
    nd = dot(n, d)
    t = dot(n, sub(c, o)) / safe(nd)
    p, _ = point(o, d, np.where(nd != 0, t, 0))
    return t, nd != 0, p


def first_in_range(ts, t_min, t_max, A):
    """The least of the crossings ``ts`` within [t_min, t_max] (+inf where none)."""
    best = inf_like(t_min, A)
    for t in ts:
        ok = (t >= t_min) & (t <= t_max) & (t < best)
        best = np.where(ok, t, best)
    return best


__all__ = ["add", "cross", "dot", "first_in_range", "halfspaces", "inf_like", "keep", "moller_trumbore", "mul",
           "plane", "point", "quadratic", "safe", "sub", "vec"]
