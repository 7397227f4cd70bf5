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
The rays are sorted along a Morton curve of their origins and of their points one set's
width along, and cut into blocks of :data:`RAY_BLOCK`. Each block is bounded by a cone:
an apex ball around its origins and the half angle around its mean direction that holds
every direction. A cluster, then a member, is a candidate of the block where its sphere,
grown by a relative pad (:data:`PAD`: sqrt(eps) scaled, the rounding of the exact
tests' differences of squares), comes within reach of that cone (both ways along a line
for the tests that take the line, or where a ray may start behind the eye; forward from
the apex otherwise). A block whose rays are not coherent (half angle past 90 degrees)
simply takes every member: slower, never wrong.

Rays the index cannot bound (not finite, not float64 rows, directions far from unit
length) take the brute force; so do sets of fewer than :data:`MIN_MEMBERS` members, where
the index does not pay (measured: docs/sphere-sets.md).
"""

from __future__ import annotations

import numpy as np

MIN_MEMBERS = 96
"""Sets smaller than this take the brute force (below it the index's fixed cost of a call
is more than the tests it saves; measured on the blob of tests/test_spheres.py)."""
RAY_BLOCK = 256
"""Rays per block (a Morton-ordered run: a 16 x 16 tile of pixels), halved down to single
rays, each half keeping the candidates its own cone reaches."""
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
    span = points.max(axis=0) - lo
    span[~(span > 0.0)] = 1.0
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
            rows = order[start:start + RAY_BLOCK]
            at, members = self._block(origins[rows], dirs[rows], back[rows])
            rays = rows[at]
            keep = np.lexsort((members, rays))
            yield rays[keep], members[keep]

    def _block(self, o, d, back):
        """(positions in the block, members) of the candidate pairs of one block of rays."""
        starts = np.zeros(1, dtype=np.int64)
        ends = np.array([len(o)])
        cone = _cones(o, d, back, starts, ends)
        if cone[-1][0]:
            members = np.arange(self.count)
        else:
            whole = tuple(c[np.zeros(len(self.cluster_radii), dtype=np.int64)] for c in cone[:-1])
            clusters = np.flatnonzero(_near(*whole, self.cluster_centers, self.cluster_radii))
            lo, hi = self.starts[clusters], self.starts[clusters + 1]
            counts = hi - lo
            members = np.repeat(lo - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
            whole = tuple(c[np.zeros(len(members), dtype=np.int64)] for c in cone[:-1])
            members = members[_near(*whole, self.centers[members], self.radii[members])]
        node = np.zeros(len(members), dtype=np.int64)
        # halve every node of more than one ray and keep, per half, the pairs its cone reaches
        while np.any(ends - starts > 1):
            split = ends - starts > 1
            mids = starts + (ends - starts + 1) // 2
            new_starts = np.sort(np.concatenate([starts, mids[split]]))
            new_ends = np.append(new_starts[1:], len(o))
            first = np.searchsorted(new_starts, starts)
            second = np.searchsorted(new_starts, mids)
            dup = split[node]
            node = np.concatenate([first[node], second[node[dup]]])
            members = np.concatenate([members, members[dup]])
            starts, ends = new_starts, new_ends
            cone = _cones(o, d, back, starts, ends)
            per_pair = tuple(c[node] for c in cone)
            keep = per_pair[-1] | _near(*per_pair[:-1], self.centers[members], self.radii[members])
            node, members = node[keep], members[keep]
        return starts[node], self.order[members]


def _ray_order(origins, dirs):
    """The rays along a Morton curve of their origins across, and directions (octahedral),
    about their mean direction: runs of it are bundles (a tile of pixels)."""
    axis = dirs.sum(axis=0)
    length = np.linalg.norm(axis)
    axis = axis / length if length > 1e-9 * len(dirs) else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    frame = np.stack([e1, np.cross(axis, e1), axis])
    local = dirs @ frame.T
    local = local / np.abs(local).sum(axis=1, keepdims=True)
    x, y = local[:, 0], local[:, 1]
    under = local[:, 2] < 0.0
    x, y = np.where(under, (1.0 - np.abs(y)) * np.sign(x), x), np.where(under, (1.0 - np.abs(x)) * np.sign(y), y)
    across = origins @ frame[:2].T
    return np.argsort(_morton(np.stack([across[:, 0], across[:, 1], x, y], axis=1), bits=15), kind="stable")


def _cones(o, d, back, starts, ends):
    """Per node (the rays ``starts[k]:ends[k]``): its cone (apex, apex radius, axis, sine and
    cosine of the half angle), whether it reaches back, its pad, and whether it bounds nothing
    (half angle past 90 degrees: every member is a candidate)."""
    counts = ends - starts
    apex = np.add.reduceat(o, starts, axis=0) / counts[:, None]
    rel = o - np.repeat(apex, counts, axis=0)
    ro = np.sqrt(np.maximum.reduceat(np.einsum("rk,rk->r", rel, rel), starts))
    dd = np.einsum("rk,rk->r", d, d)
    unit_error = np.maximum.reduceat(np.abs(dd - 1.0), starts)
    u = d / np.sqrt(dd)[:, None]
    axis = np.add.reduceat(u, starts, axis=0)
    length = np.linalg.norm(axis, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        axis = axis / length[:, None]
        cos_min = np.minimum.reduceat(np.einsum("rk,rk->r", u, np.repeat(axis, counts, axis=0)), starts)
        angle = np.arccos(np.clip(cos_min, -1.0, 1.0)) + ANGLE_PAD
    full = ~(unit_error <= 1e-3) | ~(length > 0.0) | ~(angle < 0.5 * np.pi)
    both = np.logical_or.reduceat(back, starts)
    return apex, ro, axis, np.sin(angle), np.cos(angle), both, PAD + 4.0 * np.sqrt(unit_error), full


def _near(apex, ro, axis, sin, cos, both, pad, centers, radii):
    """(P,) whether each sphere (``centers``, ``radii``) comes within reach of its cone (each
    argument per pair): the distance from the centre to the cone (both ways along the axis
    where ``both``), less the apex ball and the pads, at most the radius."""
    w = centers - apex
    a = np.einsum("rk,rk->r", w, axis)
    ww = np.einsum("rk,rk->r", w, w)
    lw = np.sqrt(ww)
    p = np.sqrt(np.maximum(ww - a * a, 0.0))
    a = np.where(both, np.abs(a), a)
    dist = np.where(a * cos + p * sin >= 0.0, p * cos - a * sin, lw)
    return dist <= radii * (1.0 + 1e-9) + ro + pad * (lw + ro + radii)


def index_of(obj):
    """The set's :class:`SetIndex` (built on first use, kept on the object), or None for a set
    under :data:`MIN_MEMBERS`."""
    if len(obj) < MIN_MEMBERS:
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
