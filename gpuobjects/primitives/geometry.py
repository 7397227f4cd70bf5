"""Float64 geometry the twins share: vectors, frames, the stable quadratic's
regions, slabs, and the crossings of clipped regions (each with its GLSL twin
in ``shaders/common/primitive.glsl``).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


# -- small float64 helpers ------------------------------------------------------
def vec3(value, key) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(v)):
        raise InputError(f"must be finite, got {v.tolist()}", key=key)
    return v


def unit(v, key, what="vector") -> np.ndarray:
    v = vec3(v, key)
    n = np.linalg.norm(v)
    if not n > 0.0:
        raise InputError(f"the {what} must not be zero", key=key)
    return v / n


def basis(n) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``n`` to a right-handed orthonormal frame."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def rotation_matrix(value, key="rotation") -> np.ndarray:
    """A rotation from a 3 x 3 orthonormal matrix or ``[ax, ay, az, degrees]`` (axis and angle)."""
    m = np.asarray(value, dtype=np.float64)
    if m.shape == (4,):
        axis = unit(m[:3], key, "rotation axis")
        a = np.radians(m[3])
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        return np.eye(3) + np.sin(a) * k + (1.0 - np.cos(a)) * (k @ k)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise InputError("must be a 3 x 3 rotation matrix or [axis x, y, z, angle in degrees]", key=key)
    if not np.allclose(m @ m.T, np.eye(3), atol=1e-6) or np.linalg.det(m) < 0.0:
        raise InputError("must be a proper rotation (orthonormal, determinant +1)", key=key)
    return m


def dot(a, b):
    return np.einsum("...k,...k->...", a, b)


def normalized(v):
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def quadratic_region(a, bh, c):
    """Where ``a t^2 + 2 bh t + c <= 0`` along a line, for arrays of coefficients.

    Returns ``(lo0, hi0, lo1, hi1)`` (R,): the set is ``[lo0, hi0] U [lo1, hi1]``
    with +-inf ends and NaN for an empty piece. Roots by the stable quadratic
    ``q = -(bh + sign(bh) sqrt(bh^2 - a c)); t = q / a, c / q``.
    """
    disc = bh * bh - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.sqrt(np.maximum(disc, 0.0))
        q = -(bh + np.copysign(s, bh))
        ra = np.where(q == 0.0, 0.0, c / q)
        rb = q / a
        t0 = np.minimum(ra, rb)
        t1 = np.maximum(ra, rb)
        lin = -c / (2.0 * bh)
    nan = np.full(np.shape(a), np.nan)
    inf = np.full(np.shape(a), np.inf)
    real = disc >= 0.0
    pos, neg, zero = a > 0.0, a < 0.0, a == 0.0
    lo0 = np.where(pos & real, t0, np.where(neg, -inf, nan))
    hi0 = np.where(pos & real, t1, np.where(neg & real, t0, np.where(neg, inf, nan)))
    lo1 = np.where(neg & real, t1, nan)
    hi1 = np.where(neg & real, inf, nan)
    # a == 0: the linear case 2 bh t + c <= 0
    lo0 = np.where(zero, np.where(bh < 0.0, lin, np.where((bh == 0.0) & (c <= 0.0), -inf,
                                                               np.where(bh > 0.0, -inf, nan))), lo0)
    hi0 = np.where(zero, np.where(bh > 0.0, lin, np.where((bh == 0.0) & (c > 0.0), nan, inf)), hi0)
    return lo0, hi0, lo1, hi1


def slab_interval(num_lo, num_hi, den):
    """``t`` range where ``num_lo <= t * den <= num_hi`` (a slab crossed by a line).

    Returns (lo, hi, lo_is_upper): ``lo_is_upper`` tells, per ray, whether the
    entry is through the upper plane (``+`` side) rather than the lower one.
    Empty where den == 0 and the line lies outside: (nan, nan).
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        ta = num_lo / den
        tb = num_hi / den
    lo = np.minimum(ta, tb)
    hi = np.maximum(ta, tb)
    parallel = den == 0.0
    inside = (num_lo <= 0.0) & (num_hi >= 0.0)
    lo = np.where(parallel, np.where(inside, -np.inf, np.nan), lo)
    hi = np.where(parallel, np.where(inside, np.inf, np.nan), hi)
    return lo, hi, den < 0.0


def first_in_range(t, n, t_min, t_max):
    """From sorted hits ``t`` (R, K) pick the first in [t_min, t_max]; (t (R,), n (R, 3))."""
    with np.errstate(invalid="ignore"):
        ok = (t >= t_min[:, None]) & (t <= t_max[:, None])
    k = np.argmax(ok, axis=1)
    rows = np.arange(len(t))
    found = ok[rows, k]
    best = np.where(found, t[rows, k], np.inf)
    normal = np.where(found[:, None], n[rows, k], np.nan)
    return best, normal


def sort_hits(t, n):
    """Sort hits (R, K) by t, NaN treated as +inf, normals along."""
    t = np.where(np.isnan(t), np.inf, t)
    order = np.argsort(t, axis=1, kind="stable")
    return np.take_along_axis(t, order, axis=1), np.take_along_axis(n, order[..., None], axis=1)


# -- solids: a lateral region clipped to a slab or a box ------------------------
def box_interval(origins, dirs, center, axes, half):
    """Where lines cross an oriented box: (lo, hi, n_lo, n_hi).

    ``axes`` (3, 3) rows are the box's unit axes, ``half`` (3,) its half
    extents. ``n_lo``/``n_hi`` (R, 3) are the outward normals of the faces
    entered and left. NaN where the line misses.
    """
    rel = origins - center
    lo = np.full(len(origins), -np.inf)
    hi = np.full(len(origins), np.inf)
    n_lo = np.full((len(origins), 3), np.nan)
    n_hi = np.full((len(origins), 3), np.nan)
    for i in range(3):
        o_i = rel @ axes[i]
        d_i = dirs @ axes[i]
        a, b, upper = slab_interval(-half[i] - o_i, half[i] - o_i, d_i)
        entry_n = np.where(upper[:, None], axes[i], -axes[i])
        with np.errstate(invalid="ignore"):
            better_lo = a > lo
            better_hi = b < hi
        n_lo = np.where(better_lo[:, None], entry_n, n_lo)
        n_hi = np.where(better_hi[:, None], -entry_n, n_hi)
        lo = np.where(better_lo | np.isnan(a), a, lo)
        hi = np.where(better_hi | np.isnan(b), b, hi)
    with np.errstate(invalid="ignore"):
        empty = ~(lo <= hi)
    lo[empty] = hi[empty] = np.nan
    return lo, hi, n_lo, n_hi


def planes_interval(origins, dirs, normals, offsets):
    """Where lines lie inside the convex set ``normals[i] . x <= offsets[i]``: (lo, hi, n_lo, n_hi)."""
    lo = np.full(len(origins), -np.inf)
    hi = np.full(len(origins), np.inf)
    n_lo = np.full((len(origins), 3), np.nan)
    n_hi = np.full((len(origins), 3), np.nan)
    empty = np.zeros(len(origins), dtype=bool)
    for n, w in zip(normals, offsets):
        num = w - origins @ n
        den = dirs @ n
        with np.errstate(invalid="ignore", divide="ignore"):
            t = num / den
        entering = den < 0.0
        leaving = den > 0.0
        empty |= (den == 0.0) & (num < 0.0)
        better_lo = entering & (t > lo)
        better_hi = leaving & (t < hi)
        lo = np.where(better_lo, t, lo)
        hi = np.where(better_hi, t, hi)
        n_lo = np.where(better_lo[:, None], n, n_lo)
        n_hi = np.where(better_hi[:, None], n, n_hi)
    empty |= ~(lo <= hi)
    lo[empty] = hi[empty] = np.nan
    return lo, hi, n_lo, n_hi


def clipped_region_hits(pieces, clip, lateral_normal, capped):
    """Crossings of (lateral region) clipped to ``clip = (lo, hi, n_lo, n_hi)``.

    ``pieces``: [(lo, hi), ...] from :func:`quadratic_region`. Capped: the
    boundary of the solid (lateral surface inside the clip, clip faces
    inside the lateral region). Open: only the lateral surface inside the clip.
    Returns sorted (t (R, K), n (R, K, 3)).
    """
    s0, s1, n0, n1 = clip
    ts, ns = [], []
    for lo, hi in pieces:
        with np.errstate(invalid="ignore"):
            if capped:
                a = np.maximum(lo, s0)
                b = np.minimum(hi, s1)
                ok = a <= b
                na = np.where((lo >= s0)[:, None], lateral_normal(a), n0)
                nb = np.where((hi <= s1)[:, None], lateral_normal(b), n1)
                ts += [np.where(ok, a, np.nan), np.where(ok, b, np.nan)]
                ns += [na, nb]
            else:
                for end in (lo, hi):
                    ok = np.isfinite(end) & (end >= s0) & (end <= s1)
                    ts.append(np.where(ok, end, np.nan))
                    ns.append(lateral_normal(end))
    return sort_hits(np.stack(ts, axis=1), np.stack(ns, axis=1))
