"""What every analytic GPU Object shares: the base class, float64 geometry
helpers used by the twins, and the GPU packing convention.

GPU layout: each primitive packs into ``PRIM_VEC4S`` ``vec4`` values in
*view space* (camera-relative, computed on the CPU in float64 and cast to
float32 once), uploaded as ``uniform vec4 u_prim[PRIM_VEC4S]`` and unpacked
by ``unpack_<name>()`` in ``shaders/primitives/<name>.glsl``. The same
layout will be read from a buffer for CSG.

Twin convention: ``hits(origins, dirs)`` returns every crossing of the
surface along the whole line ``origins + t dirs`` (``t`` of any sign),
sorted, padded with +inf, and the outward unit normal at each. For a closed
solid the crossings alternate entry, exit, so consecutive pairs are the
spans later CSG combines (:meth:`Primitive.spans`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

PRIM_VEC4S = 12         # must equal PRIM_VEC4S in shaders/common/primitive.glsl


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


class ViewTransform:
    """A rigid ``view_from_world`` applied in float64: points and directions.

    ``from_eye`` says where the GPU casts an object's rays from (decided per
    object by :meth:`for_object`): True, from the eye; False, from each
    ray's point nearest the object's anchor (``ray_near`` in
    ``shaders/common/camera.glsl``), for objects more than ``FAR_SIZES``
    of their size away. Planar offsets that rounding makes sensitive are
    packed relative to :meth:`reference`: the eye (exact in float64, so a
    face seen 1e-6 rad above its plane keeps its tiny offset) or the anchor
    (so a far object's faces do not each carry ulps of the distance).
    """

    FAR_SIZES = 64.0

    def __init__(self, view_from_world, from_eye: bool = True, anchor=None):
        m = np.asarray(view_from_world, dtype=np.float64)
        self.matrix = m
        self.rotation = m[:3, :3]
        self.translation = m[:3, 3]
        self.from_eye = from_eye
        self.anchor = None if anchor is None else np.asarray(anchor, dtype=np.float64)

    def for_object(self, lo, hi) -> "ViewTransform":
        """This transform with the casting origin chosen for an object of bounds [lo, hi]."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        anchor = 0.5 * (lo + hi)
        size = 0.5 * float(np.linalg.norm(hi - lo))
        far = float(np.linalg.norm(self.point(anchor))) > self.FAR_SIZES * size
        return ViewTransform(self.matrix, from_eye=not far, anchor=anchor)

    def reference(self) -> np.ndarray:
        """The view-space point sensitive offsets are packed relative to (see the class)."""
        if self.from_eye or self.anchor is None:
            return np.zeros(3)
        return self.point(self.anchor)

    def point(self, p):
        return self.rotation @ np.asarray(p, dtype=np.float64) + self.translation

    def vector(self, v):
        return self.rotation @ np.asarray(v, dtype=np.float64)


def pack(*rows) -> np.ndarray:
    """``PRIM_VEC4S`` x 4 float32 from up to ``PRIM_VEC4S`` rows of <= 4 numbers each."""
    out = np.zeros((PRIM_VEC4S, 4), dtype=np.float64)
    for i, row in enumerate(rows):
        row = np.ravel(np.asarray(row, dtype=np.float64))
        out[i, :len(row)] = row
    return out.astype(np.float32)


# -- the base class ---------------------------------------------------------------
class Primitive:
    """Base of the analytic GPU Objects drawn by the generic primitive pass.

    Subclasses are frozen dataclasses with ``material`` and ``name`` fields
    and define:

    * ``TYPE`` (scene type), ``SHADER`` (``shaders/primitives/<SHADER>.glsl``),
      ``STRUCT`` (its GLSL struct name);
    * ``hits(origins, dirs)``, ``gpu_params(view)``, ``bounds()``;
    * ``bound_vertices`` (vertices of its bounding area, drawn as triangles);
    * ``closed`` (a solid: spans are defined, CSG may use it).
    """

    TYPE = ""
    SHADER = ""
    STRUCT = ""
    closed = False

    def first_hit(self, origins, dirs, t_min, t_max):
        t, n = self.hits(origins, dirs)
        best, normal = first_in_range(t, n, t_min, t_max)
        return best, normal, normal

    def spans(self, origins, dirs) -> np.ndarray:
        """(R, S, 2) entry and exit ``t`` of each span along the whole line, NaN if none."""
        if not self.closed:
            raise TypeError(f"{self.TYPE} is not a closed solid; it has no spans")
        t, _ = self.hits(origins, dirs)
        k = t.shape[1] // 2 * 2
        s = t[:, :k].reshape(len(t), -1, 2).copy()
        s[~np.isfinite(s).all(axis=2)] = np.nan
        return s

    def shader_defines(self) -> dict:
        """The defines binding the generic primitive pass to this primitive's chunk."""
        name = self.SHADER
        defines = {"PRIM_TYPE": self.STRUCT, "PRIM_UNPACK": f"unpack_{name}",
                   "PRIM_INTERSECT": f"intersect_{name}", "PRIM_BOUND": f"{name}_bound_vertex"}
        if self.closed:
            defines["PRIM_SPANS"] = f"spans_{name}"
            defines["PRIM_HITS"] = f"hits_{name}"
        return defines

    # -- scene files --------------------------------------------------------------
    @classmethod
    def from_fields(cls, f, context):
        """Read an ``[[object]]`` table: the subclass's ``_read(f)`` keys plus
        material and name, then ``_build`` (by default the constructor)."""
        material = context.material(f)
        name = f.string("name", "")
        try:
            kwargs = cls._read(f)
            f.finish()
            return cls._build(material=material, name=name, **kwargs)
        except InputError as exc:
            raise located(exc, f) from None

    @classmethod
    def _build(cls, **kwargs):
        return cls(**kwargs)


def located(exc: InputError, f) -> InputError:
    """``exc`` with the file and object of the Fields ``f`` it arose from."""
    return exc.located(file=f.file, where=f.where)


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
