"""The twin's broad phase for sets: which members each ray can meet, conservatively.

A set's twin (:mod:`gpuobjects.primitives.spheres`, ``cylinders``, ``ellipsoids``) tests a
ray exactly only against the members this module hands it, so that a render of a set of
thousands of members costs the rays times the few members near each, not times them all.
The exact float64 tests are the brute force's own, on the same numbers in the same order:
the index only leaves out members whose exact test cannot hit, so every ``t``, normal and
member index, ties included, is the brute force's (tests/test_set_index.py holds them to
``np.array_equal``).

How: the members' bounding spheres (``instance_spheres``) are sorted along a Morton curve
and cut into clusters of :data:`CLUSTER`, each with a sphere around its members' spheres.
The rays are sorted along a Morton curve of their origins across and their directions
(gnomonic, or octahedral for rays all ways), both about their mean direction, and cut into blocks of :data:`RAY_BLOCK`
(a tile of pixels for a camera's rays). A run of rays is bounded by a cone: an apex ball
around its origins and the half angle around its mean direction that holds every
direction. A block keeps the clusters, then the members, its cone reaches; it is halved
down to :data:`LEAF` rays, each half keeping those of its parent's candidates its own cone
reaches, and each ray of a leaf keeps those its own line (or ray) reaches. "Reaches": the
distance from the centre to the cone (both ways along the axis for the tests that take
the whole line, or where a ray may start behind its origin; forward otherwise), less the
apex ball, is at most the radius grown by :data:`PAD` of the distances involved (the
rounding of the exact tests' differences of squares, ~sqrt(eps), with room to spare). A
run whose rays are not coherent (half angle past 90 degrees) keeps every candidate: slower,
never wrong.

Memory: one block's pairs at a time (spheres), or the pairs that pass the brute force's own
line test (cylinders, ellipsoids: the rows it casts), never rays times members.

Rays the index cannot bound (not finite, not float64 rows, directions far from unit
length) take the brute force; so do sets under :data:`MIN_MEMBERS`.
"""

from __future__ import annotations

import functools

import numpy as np

from .geometry import first_in_range

MIN_MEMBERS = {"spheres": 64, "cylinders": 512, "ellipsoids": 512}
"""Per kind, sets smaller than this take the brute force: below it the index's fixed cost of
a call is more than the tests it saves (measured at 80 x 64 rays on blob-like sets: spheres
gain from about 64, cylinders and ellipsoids, whose exact tests stay one call per member
either way, only from a few hundred)."""
RAY_BLOCK = 256
"""Rays per block (a Morton-ordered run: a 16 x 16 tile of a camera's pixels)."""
LEAF = 16
"""Rays of a run where the halving stops and each ray is taken by itself."""
PAIRS = 1 << 18
"""Pairs a leaf's rays are tested in at a time (bounds the temporaries: ~50 MB)."""
CLUSTER = 32
"""Members per cluster (the first level of the cull)."""
PAD = 4e-7
"""Relative growth of every bounding sphere, times its distance from the block's apex plus
radii: covers the exact tests' rounding (the line-to-centre distance from a difference
of squares, wrong by up to ~sqrt(8 eps) of the distance) with a factor of ten to spare."""
ANGLE_PAD = 1e-7
"""Radians added to each block's half angle (its arccos is good to ~2e-8)."""


def _morton(points, bits=10):
    """(N, D) float64 -> (N,) uint64 Morton keys of the points quantised to ``bits`` per axis."""
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    span = hi - lo
    span[~(span > 1e-9 * np.maximum(np.abs(lo), np.abs(hi)))] = np.inf    # one value (up to rounding): no bits
    q = np.clip(((points - lo) / span * ((1 << bits) - 1)).astype(np.int64), 0, (1 << bits) - 1).astype(np.uint64)
    dims = points.shape[1]
    key = np.zeros(len(points), dtype=np.uint64)
    for b in range(bits):
        for k in range(dims):
            key |= ((q[:, k] >> np.uint64(b)) & np.uint64(1)) << np.uint64(dims * b + k)
    return key


class SetIndex:
    """Clusters of a set's bounding spheres (``centers`` (N, 3), ``radii`` (N,)), built once per set."""

    def __init__(self, centers, radii):
        centers = np.asarray(centers, dtype=np.float64)
        radii = np.asarray(radii, dtype=np.float64)
        self.count = len(centers)
        order = np.argsort(_morton(centers), kind="stable")
        self.order = order
        self.centers = centers[order]
        self.columns = np.ascontiguousarray(self.centers.T)
        self.radii = radii[order]
        starts = np.arange(0, self.count, CLUSTER)
        self.starts = np.append(starts, self.count)
        lo = np.minimum.reduceat(self.centers, starts, axis=0)
        hi = np.maximum.reduceat(self.centers, starts, axis=0)
        mid = 0.5 * (lo + hi)
        reach = np.linalg.norm(self.centers - np.repeat(mid, np.diff(self.starts), axis=0), axis=1) + self.radii
        self.cluster_centers = mid
        self.cluster_radii = np.maximum.reduceat(reach, starts) * (1.0 + 1e-9)
        self.lo = (centers - radii[:, None]).min(axis=0)
        self.hi = (centers + radii[:, None]).max(axis=0)

    @staticmethod
    def usable(origins, dirs) -> bool:
        """Whether the rays can be bounded: finite float64 rows of 3 with contiguous components
        (the layout the brute force's einsum reads the same way on a subset)."""
        for a in (origins, dirs):
            if a.dtype != np.float64 or a.ndim != 2 or a.shape[1] != 3 or a.strides[1] != 8:
                return False
        return bool(np.isfinite(origins).all() and np.isfinite(dirs).all())

    def pairs(self, origins, dirs, t_min, line):
        """Candidate (ray, member) pairs, a block of :data:`RAY_BLOCK` rays at a time: per block
        ``(rays, members)`` (P,) int64, ordered by ray then member, a superset of the pairs
        whose exact test can hit.

        ``line``: for the whole line of each ray (the cylinders' and ellipsoids' row selection
        takes the line); else for the ray from ``t_min`` on (forward only where ``t_min >= 0``)."""
        order = _ray_order(origins, dirs)
        back = np.ones(len(origins), dtype=bool) if line else ~(t_min >= 0.0)
        for start in range(0, len(order), RAY_BLOCK):
            runs = [order[start:start + RAY_BLOCK]]
            while runs:
                rows = runs.pop()
                at, members = self._block(origins[rows], dirs[rows], back[rows])
                if at is None:                  # rays too far apart for one cone: halve the run first
                    half = (len(rows) + 1) // 2
                    runs += [rows[half:], rows[:half]]
                    continue
                rays = rows[at]
                keep = np.lexsort((members, rays))
                yield rays[keep], members[keep]

    def _block(self, o, d, back):
        """(positions in the block, members) of the candidate pairs of one block of rays."""
        starts = np.zeros(1, dtype=np.int64)
        ends = np.array([len(o)])
        cone = _cones(o, d, back, starts, ends)
        if cone[11, 0]:
            if len(o) > 1:
                return None, None
            members = np.arange(self.count)
        else:
            clusters = np.flatnonzero(_near(cone, self.cluster_centers.T, self.cluster_radii))
            lo, hi = self.starts[clusters], self.starts[clusters + 1]
            counts = hi - lo
            members = np.repeat(lo - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
            members = members[_near(cone, self.columns[:, members], self.radii[members])]
        node = np.zeros(len(members), dtype=np.int64)
        # halve every node of more than LEAF rays and keep, per half, the pairs its cone reaches
        while np.any(ends - starts > LEAF):
            split = ends - starts > LEAF
            mids = starts + (ends - starts + 1) // 2
            new_starts = np.sort(np.concatenate([starts, mids[split]]))
            new_ends = np.append(new_starts[1:], len(o))
            first = np.searchsorted(new_starts, starts)
            second = np.searchsorted(new_starts, mids)
            dup = split[node]
            node = np.concatenate([first[node], second[node[dup]]])
            members = np.concatenate([members, members[dup]])
            starts, ends = new_starts, new_ends
            keep = _near(_cones(o, d, back, starts, ends)[:, node], self.columns[:, members], self.radii[members])
            node, members = node[keep], members[keep]
        # then each ray of a leaf, by its own cone (its line, or its ray from the origin), at
        # most PAIRS pairs at a time
        n = len(o)
        single = _cones(o, d, back, np.arange(n), np.arange(1, n + 1))
        counts = (ends - starts)[node]
        total = np.cumsum(counts)
        out_at, out_members = [], []
        lo = 0
        while lo < len(node):
            hi = max(lo + 1, int(np.searchsorted(total, (total[lo - 1] if lo else 0) + PAIRS, side="right")))
            c = counts[lo:hi]
            at = np.repeat(starts[node[lo:hi]] - np.cumsum(c) + c, c) + np.arange(c.sum())
            m = np.repeat(members[lo:hi], c)
            keep = _near(single[:, at], self.columns[:, m], self.radii[m])
            out_at.append(at[keep])
            out_members.append(m[keep])
            lo = hi
        if not out_at:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return np.concatenate(out_at), self.order[np.concatenate(out_members)]


def _ray_order(origins, dirs):
    """The rays along a Morton curve of their origins across, and directions (gnomonic or
    octahedral), about their mean direction: runs of it are bundles (a tile of pixels)."""
    axis = dirs.sum(axis=0)
    length = np.linalg.norm(axis)
    axis = axis / length if length > 1e-9 * len(dirs) else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    frame = np.stack([e1, np.cross(axis, e1), axis])
    local = dirs @ frame.T
    with np.errstate(invalid="ignore", divide="ignore"):
        x, y = _direction_plane(local)
    across = origins @ frame[:2].T
    points = np.nan_to_num(np.stack([across[:, 0], across[:, 1], x, y], axis=1))
    return np.argsort(_morton(points, bits=15), kind="stable")


def _direction_plane(local):
    """Directions in a frame about their mean -> 2D: gnomonic where all lie within ~78 degrees
    of the mean (a camera's pixels: a grid), else octahedral."""
    if np.all(local[:, 2] > 0.2 * np.sqrt(np.einsum("rk,rk->r", local, local))):
        x, y = local[:, 0] / local[:, 2], local[:, 1] / local[:, 2]     # a camera's pixels: a grid
    else:
        local = local / np.abs(local).sum(axis=1, keepdims=True)
        x, y = local[:, 0], local[:, 1]
        under = local[:, 2] < 0.0
        x, y = (np.where(under, (1.0 - np.abs(y)) * np.sign(x), x),
                np.where(under, (1.0 - np.abs(x)) * np.sign(y), y))
    return x, y


def _cones(o, d, back, starts, ends):
    """(12, K) per node (the rays ``starts[k]:ends[k]``): its cone (apex 0:3, axis 3:6, apex
    radius 6, sine and cosine of the half angle 7, 8), whether it reaches back (9), its pad
    (10), and whether it bounds nothing (11: half angle past 90 degrees, every member a
    candidate). Rows, so that a gather per pair is contiguous."""
    counts = ends - starts
    out = np.empty((12, len(starts)))
    apex = np.add.reduceat(o, starts, axis=0) / counts[:, None]
    rel = o - np.repeat(apex, counts, axis=0)
    out[0:3] = apex.T
    out[6] = np.sqrt(np.maximum.reduceat(np.einsum("rk,rk->r", rel, rel), starts))
    dd = np.einsum("rk,rk->r", d, d)
    unit_error = np.maximum.reduceat(np.abs(dd - 1.0), starts)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = d / np.sqrt(dd)[:, None]
        axis = np.add.reduceat(u, starts, axis=0)
        length = np.linalg.norm(axis, axis=1)
        axis = axis / length[:, None]
        cos_min = np.minimum.reduceat(np.einsum("rk,rk->r", u, np.repeat(axis, counts, axis=0)), starts)
        angle = np.arccos(np.clip(cos_min, -1.0, 1.0)) + ANGLE_PAD
    out[3:6] = axis.T
    out[7] = np.sin(angle)
    out[8] = np.cos(angle)
    out[9] = np.logical_or.reduceat(back, starts)
    out[10] = PAD + 4.0 * np.sqrt(unit_error)
    out[11] = ~(unit_error <= 1e-3) | ~(length > 0.0) | ~(angle < 0.5 * np.pi)
    return out


def _near(cone, centers, radii):
    """(P,) whether each sphere (``centers`` (3, P), ``radii`` (P,)) comes within reach of its
    cone (``cone`` (12, P), a column of :func:`_cones` per pair): the distance from the centre
    to the cone (both ways along the axis where it reaches back), less the apex ball and the
    pads, at most the radius; or the cone bounds nothing."""
    wx, wy, wz = centers[0] - cone[0], centers[1] - cone[1], centers[2] - cone[2]
    a = wx * cone[3] + wy * cone[4] + wz * cone[5]
    ww = wx * wx + wy * wy + wz * wz
    lw = np.sqrt(ww)
    p = np.sqrt(np.maximum(ww - a * a, 0.0))
    a = np.where(cone[9] > 0.0, np.abs(a), a)
    sin, cos, ro = cone[7], cone[8], cone[6]
    dist = np.where(a * cos + p * sin >= 0.0, p * cos - a * sin, lw)
    return (dist <= radii * (1.0 + 1e-9) + ro + cone[10] * (lw + ro + radii)) | (cone[11] > 0.0)


def index_of(obj):
    """The set's :class:`SetIndex` (built on first use, kept on the object), or None for a set
    under :data:`MIN_MEMBERS`."""
    if len(obj) < MIN_MEMBERS.get(obj.TYPE, 0):
        return None
    index = obj.__dict__.get("_set_index")
    if index is None:
        index = SetIndex(*obj.instance_spheres())
        obj.__dict__["_set_index"] = index
    return index


def line_rows(index, origins, dirs, centers, limits):
    """The brute force's row selection, member by member: ``(i, rows)`` for every member ``i``
    (ascending) with rows, ``rows`` the ascending indices of the rays whose line passes within
    its bounding sphere, by the very test (``(centers[i] - o) . (centers[i] - o) - along^2 <=
    limits[i]``, float64, einsum), evaluated on the index's candidate pairs only."""
    rays, members = [], []
    for ray, member in index.pairs(origins, dirs, None, line=True):
        f = centers[member] - origins[ray]
        along = np.einsum("rk,rk->r", f, dirs[ray])
        miss2 = np.einsum("rk,rk->r", f, f) - along * along
        ok = miss2 <= limits[member]
        rays.append(ray[ok])
        members.append(member[ok])
    if not rays:
        return
    rays, members = np.concatenate(rays), np.concatenate(members)
    order = np.lexsort((rays, members))
    rays, members = rays[order], members[order]
    cut = np.flatnonzero(np.diff(members)) + 1
    for run in np.split(np.arange(len(members)), cut):
        if len(run):
            yield int(members[run[0]]), rays[run]


def line_limits(radii) -> np.ndarray:
    """Per member the brute force's bound, ``(radius * (1 + 1e-9)) ** 2``, as it computes it (a
    float64 scalar's power, one by one: an array's ``** 2`` squares, which may round otherwise)."""
    return np.array([(r * (1.0 + 1e-9)) ** 2 for r in radii], dtype=np.float64)


__all__ = ["MIN_MEMBERS", "SetIndex", "index_of", "line_limits", "line_rows"]


class IndexedLines:
    """The float64 twin's ray queries of a set of members (cylinder and ellipsoid sets), made
    from one routine per member, ``_member_hits(origins, dirs, i)``: the crossings (R, K) of
    each ray's line with member ``i``, sorted, and their outward normals (R, K, 3). A member is
    tested against the rays whose line passes within its bounding sphere
    (``instance_spheres()``), those found through the set's index when it has one."""

    def _member_hits(self, origins, dirs, i):
        raise NotImplementedError

    @functools.cached_property
    def _line_limits(self) -> np.ndarray:
        return line_limits(self.instance_spheres()[1])

    def _candidates(self, origins, dirs, i):
        """The rays whose line passes within member ``i``'s bounding sphere (all rays searched)."""
        centers, reach = self.instance_spheres()
        f = centers[i] - origins
        along = np.einsum("rk,rk->r", f, dirs)
        return np.flatnonzero(np.einsum("rk,rk->r", f, f) - along * along <= (reach[i] * (1.0 + 1e-9)) ** 2)

    def _member_rows(self, origins, dirs):
        """``(i, rows)`` per member: :meth:`_candidates`, through the set's index when it has one."""
        index = index_of(self)
        if index is None or not index.usable(origins, dirs):
            return ((i, self._candidates(origins, dirs, i)) for i in range(len(self)))
        return line_rows(index, origins, dirs, self.instance_spheres()[0], self._line_limits)

    def first_hit_index(self, origins, dirs, t_min, t_max):
        """``t`` (R,), outward normal (R, 3) and the member hit (-1 on a miss)."""
        return self._first_hit_over(origins, dirs, t_min, t_max, self._member_rows(origins, dirs))

    def first_hit_index_brute(self, origins, dirs, t_min, t_max):
        """:meth:`first_hit_index` selecting each member's rays over all rays (the index's oracle)."""
        return self._first_hit_over(origins, dirs, t_min, t_max,
                                    ((i, self._candidates(origins, dirs, i)) for i in range(len(self))))

    def _first_hit_over(self, origins, dirs, t_min, t_max, member_rows):
        n = len(origins)
        best_t = np.full(n, np.inf)
        best_n = np.full((n, 3), np.nan)
        best_i = np.full(n, -1, dtype=np.int64)
        for i, rows in member_rows:
            if len(rows) == 0:
                continue
            t, nn = self._member_hits(origins[rows], dirs[rows], i)
            t, nn = first_in_range(t, nn, t_min[rows], t_max[rows])
            better = t < best_t[rows]
            r = rows[better]
            best_t[r], best_n[r], best_i[r] = t[better], nn[better], i
        return best_t, best_n, best_i

    def first_hit(self, origins, dirs, t_min, t_max):
        t, normal, _ = self.first_hit_index(origins, dirs, t_min, t_max)
        return t, normal, normal

    def surface_index(self, origins, dirs, t_min, t_max) -> np.ndarray:
        return self.first_hit_index(origins, dirs, t_min, t_max)[2]

    def hits_of(self, index):
        """``hits(origins, dirs, rows)``: the first two crossings of each ray with member
        ``index[rows]`` (+inf where there are fewer)."""
        def hits(origins, dirs, rows):
            t = np.full((len(rows), 2), np.inf)
            n = np.zeros((len(rows), 2, 3))
            which = index[rows]
            for i in np.unique(which):
                at = np.flatnonzero(which == i)
                ti, ni = self._member_hits(origins[at], dirs[at], i)
                k = min(2, ti.shape[1])
                t[at, :k], n[at, :k] = ti[:, :k], ni[:, :k]
            return t, n
        return hits

    def first_surface(self, origins, dirs, t_min, t_max):
        return self.hits_of(self.first_hit_index(origins, dirs, t_min, t_max)[2])
