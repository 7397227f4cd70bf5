"""CSG evaluation along rays, the same rule in float64 and in any arithmetic.

Every crossing of every leaf along the ray, sorted; the inside state of each
leaf (one bit per leaf, the parity of its crossings so far) and of the tree
(a postfix program over those bits) follow the crossings; the first crossing
beyond ``near`` where the tree's state changes is the visible surface.
Crossings within the object's merge window of a group's first are one event,
whose surface is the lowest leaf whose crossing alone changes the state.
:func:`walk` is the twin (vectorised over rays, :class:`~gpuobjects.primitives.csg.Csg`
and ``shaders/csg/csg.glsl``); :func:`naive_first_hit` the textbook walk of
the stress matrix, one ray at a time in any arithmetic.
"""

from __future__ import annotations

import numpy as np

from .csg_tree import OPS, evaluate


def crossings(csg, origins, dirs):
    """Every leaf crossing along each line, sorted: t (R, K), leaf (R, K), normals (R, K, 3)."""
    ts, ns, ids = [], [], []
    for i, leaf in enumerate(csg.leaves):
        t, n = leaf.hits(origins, dirs)
        ts.append(t)
        ns.append(n)
        ids.append(np.full(t.shape, i))
    t = np.concatenate(ts, axis=1)
    n = np.concatenate(ns, axis=1)
    ids = np.concatenate(ids, axis=1)
    order = np.argsort(t, axis=1, kind="stable")
    rows = np.arange(len(t))[:, None]
    return t[rows, order], ids[rows, order], n[rows, order]


def walk(csg, origins, dirs, t_from=None):
    """The CSG solid's boundary crossings along each ray: t (R, M) sorted
    (+inf padded), the visible leaf (R, M; -1 padded) and the solid's
    outward normals (R, M, 3). From ``t_from`` (R,) on, with the state
    there from the crossings before it; the whole line when None."""
    t, ids, n = crossings(csg, origins, dirs)
    r, k = t.shape
    if t_from is None:
        t_from = np.full(r, -np.inf)
    state = np.zeros(r, dtype=np.uint64)
    before = t < t_from[:, None]
    for j in range(k):
        bit = np.left_shift(np.uint64(1), ids[:, j].astype(np.uint64))
        state = np.where(before[:, j] & np.isfinite(t[:, j]), state ^ bit, state)
    inside = evaluate(csg.codes, state)
    out_t = np.full((r, k), np.inf)
    out_leaf = np.full((r, k), -1)
    out_n = np.zeros((r, k, 3))
    count = np.zeros(r, dtype=np.int64)
    rows = np.arange(r)
    active = ~before & np.isfinite(t)
    j = before.sum(axis=1)        # t is sorted: the crossings before t_from are a prefix
    # Walk group by group; every ray advances one group per step.
    while True:
        live = j < k
        live[live] = active[rows[live], j[live]]
        if not live.any():
            break
        idx = rows[live]
        jj = j[live]
        t0 = t[idx, jj]
        window = t0 + csg.merge_window
        after = state[idx].copy()
        end = jj.copy()
        members = []
        while True:
            go = end < k
            go[go] = (t[idx[go], end[go]] <= window[go]) & active[idx[go], end[go]]
            if not go.any():
                break
            bit = np.left_shift(np.uint64(1), ids[idx[go], end[go]].astype(np.uint64))
            after[go] ^= bit
            members.append((go.copy(), end.copy()))
            end[go] += 1
        inside_after = evaluate(csg.codes, after)
        changed = inside_after != inside[idx]
        if changed.any():
            # Of the members whose leaf alone changes the state, the
            # lowest leaf (first in t among its own); else the lowest leaf.
            pick = jj.copy()
            best = np.full(len(idx), np.iinfo(np.int64).max)
            fallback = jj.copy()
            fallback_leaf = np.full(len(idx), np.iinfo(np.int64).max)
            for go, at in members:
                rows_go = np.flatnonzero(go)
                leaf_at = ids[idx[rows_go], at[rows_go]]
                lower = leaf_at < fallback_leaf[rows_go]
                fallback[rows_go[lower]] = at[rows_go[lower]]
                fallback_leaf[rows_go[lower]] = leaf_at[lower]
                cand = go & changed
                if not cand.any():
                    continue
                rows_c = np.flatnonzero(cand)
                leaf_c = ids[idx[rows_c], at[rows_c]]
                bit = np.left_shift(np.uint64(1), leaf_c.astype(np.uint64))
                flips = evaluate(csg.codes, state[idx[rows_c]] ^ bit) != inside[idx[rows_c]]
                better = flips & (leaf_c < best[rows_c])
                pick[rows_c[better]] = at[rows_c[better]]
                best[rows_c[better]] = leaf_c[better]
            none = best == np.iinfo(np.int64).max
            pick[none] = fallback[none]
            c = np.flatnonzero(changed)
            ri, pj = idx[c], pick[c]
            leaf_n = n[ri, pj]
            leaf_entering = np.einsum("rk,rk->r", leaf_n, dirs[ri]) < 0.0
            csg_entering = ~inside[ri]
            sign = np.where(leaf_entering == csg_entering, 1.0, -1.0)
            out_t[ri, count[ri]] = t[ri, pj]
            out_leaf[ri, count[ri]] = ids[ri, pj]
            out_n[ri, count[ri]] = sign[:, None] * leaf_n
            count[ri] += 1
        state[idx] = after
        inside[idx] = inside_after
        j[idx] = end
    m = max(1, int(count.max()))
    return out_t[:, :m], out_leaf[:, :m], out_n[:, :m]


def naive_first_hit(csg, o, d, t_min, t_max, A):
    """The first change of the tree's inside state in [t_min, t_max] by the leaves'
    textbook crossings in arithmetic ``A``: every leaf is bounded, so all bits are
    clear at t = -inf, and those before t_min give the state there. One ray at a
    time (the events are few)."""
    from .naive import inf_like

    events = []
    for i, leaf in enumerate(csg.leaves):
        events += [(t, i) for t in leaf.textbook_crossings(o, d, A)]
    t = np.stack([e[0] for e in events])
    leaf = np.array([e[1] for e in events])
    window = A.scalar(csg.merge_window)
    best = inf_like(t_min, A).copy()
    for r in range(t.shape[1]):
        finite = [k for k in range(len(t)) if np.isfinite(float(t[k, r]))]
        order = sorted(finite, key=lambda k: (t[k, r], leaf[k]))
        bits = [False] * len(csg.leaves)
        j = 0
        while j < len(order) and t[order[j], r] < t_min[r]:      # before t_min: the state there
            bits[leaf[order[j]]] = not bits[leaf[order[j]]]
            j += 1
        inside = scalar_tree(csg.codes, bits)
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
            now = scalar_tree(csg.codes, after)
            if now != inside and first <= t_max[r]:
                lone = []
                for k in group:
                    flipped = list(bits)
                    flipped[leaf[k]] = not flipped[leaf[k]]
                    if scalar_tree(csg.codes, flipped) != inside:
                        lone.append(k)
                pick = min(lone or group, key=lambda k: (leaf[k], t[k, r]))
                best[r] = t[pick, r]
                break
            bits, inside = after, now
    return best


def scalar_tree(codes, bits) -> bool:
    """The postfix program on a list of booleans (one ray)."""
    stack = []
    for c in codes:
        if c < 32:
            stack.append(bits[c])
        else:
            a = stack.pop()
            b = stack.pop()
            stack.append((b or a) if c == OPS["union"] else (b and a) if c == OPS["intersection"] else (b and not a))
    return stack[0]


__all__ = ["crossings", "naive_first_hit", "scalar_tree", "walk"]
