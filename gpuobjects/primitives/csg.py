"""CSG objects: boolean trees over closed primitives, evaluated exactly per ray.

Scene syntax (``type = "csg"``): the leaves are named sub-tables of
``shapes``, each an ordinary closed primitive table with its own optional
material; ``tree`` combines them by name::

    [[object]]
    type = "csg"
    tree = "difference(intersection(cube, ball), union(cx, cy, cz))"

    [object.shapes.cube]
    type = "box"
    center = [0, 0, 0]
    half_extents = [1, 1, 1]
    material = "red"
    ...

``union(a, b, ...)``, ``intersection(a, b, ...)`` and ``difference(a, b,
...)`` (``a`` minus all the others) nest freely (the tree, its parser and its
programs: :mod:`gpuobjects.primitives.csg_tree`). The paper's flat form is
``positive = ["a", ...]`` and ``negative = ["b", ...]`` instead of ``tree``:
inside where some positive leaf is and no negative one (Algorithm 4's
counters, ``CSG_FLAT`` in ``shaders/csg/csg.glsl``).

Evaluation, the same in GLSL and in this float64 twin: every crossing of
every leaf along the ray, sorted; the inside state of each leaf (one bit per
leaf, the parity of its crossings so far) and of the tree (a postfix program
over those bits) follow the crossings; the first crossing beyond ``near``
where the tree's state changes is the visible surface. Crossings closer
than ``MERGE_REL`` of the leaves' size are one event, so coplanar faces
(a box minus a box sharing a face) and tangent contacts change the state
once, with no speckle; the event's surface is the lowest leaf whose
crossing alone changes the state (a rule that rounding cannot reorder). The surface's outward normal is the leaf's, reversed
where the leaf is left while the solid is entered or the other way round
(subtracted surfaces).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..fields import Fields
from ..lighting import Material
from .base import ViewTransform
from .csg_tree import (MaskNode, Node, compile_tree, evaluate, flat_negatives, mask_program, or_bits, parse_tree,
                       stack_depth, tree_box, tree_names)

MAX_LEAVES = 32
"""Leaves per CSG object: the inside state is one bit per leaf in a 32-bit word."""
MAX_DEPTH = 32
"""Deepest stack of the postfix program (a 32-bit word of booleans)."""
MERGE_REL = 4e-7
"""Crossings within ``MERGE_REL`` times the leaves' size (:attr:`Csg.merge_window`) of a group's
first are one event (``u_csg_merge`` in csg.glsl). Relative to the object's size, not to ``t``:
the GPU casts from the ray's point nearest the object (``ray_near``), so its crossings carry
errors of a few float32 ulps of the size at any distance; a window relative to ``t`` merged
everything 1e6 sizes away, and features thinner than 1e-5 ``t`` anywhere."""

LEAF_TYPES = {"sphere": 1, "quadric": 2, "cylinder": 3, "cone": 4, "box": 5, "parallelepiped": 6, "tetrahedron": 7}
"""Leaf type ids in the CSG uniform buffer (row header)."""

TEXELS = 16
"""vec4 per row of the CSG uniform buffer: header, two of material, PRIM_VEC4S of parameters."""
PARAMS_AT = 3
CODES_PER_ROW = 4 * TEXELS
MAX_MASK_NODES = 32
"""Operations in a mask program: one bit each in the shader's 32-bit results word."""


# -- the object -------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Csg:
    """A CSG object: ``leaves`` (closed primitives, each with its material),
    their ``names``, and the tree over them (``tree``: a :class:`Node`), or
    the paper's flat form (``flat = True``: the tree is
    ``difference(union(positives), negatives...)``, evaluated on the GPU by
    counting as Algorithm 4 does)."""

    TYPE = "csg"
    closed = True

    leaves: tuple
    names: tuple
    tree: Node
    flat: bool = False
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        if len(self.leaves) > MAX_LEAVES:
            raise InputError(f"a CSG object holds at most {MAX_LEAVES} shapes, this one has {len(self.leaves)}",
                             key="shapes")
        for leaf, name in zip(self.leaves, self.names):
            if leaf.TYPE not in LEAF_TYPES or not getattr(leaf, "closed", False):
                what = f"an open {leaf.TYPE}" if leaf.TYPE in LEAF_TYPES else f"a {leaf.TYPE}"
                raise InputError(f"shape '{name}' is {what}; CSG takes closed solids: "
                                 f"{', '.join(LEAF_TYPES)} (quadrics bounded and capped, axial solids capped)",
                                 key="shapes")
        # Leaves in type order: the shader runs one loop per type (csg.glsl).
        order = sorted(range(len(self.leaves)), key=lambda i: LEAF_TYPES.get(self.leaves[i].TYPE, 0))
        object.__setattr__(self, "leaves", tuple(self.leaves[i] for i in order))
        object.__setattr__(self, "names", tuple(self.names[i] for i in order))
        used = tree_names(self.tree)
        index = {n: i for i, n in enumerate(self.names)}
        missing = sorted(used - set(index))
        if missing:
            raise InputError(f"the tree names shapes that are not defined: {', '.join(missing)} "
                             f"(defined: {', '.join(self.names) or 'none'})", key="tree")
        unused = [n for n in self.names if n not in used]
        if unused:
            raise InputError(f"shapes defined but not used in the tree: {', '.join(unused)}", key="shapes")
        codes = compile_tree(self.tree, index)
        if stack_depth(codes) > MAX_DEPTH:
            raise InputError(f"the tree nests too deep: its evaluation needs a stack of {stack_depth(codes)}, "
                             f"the limit is {MAX_DEPTH}", key="tree")
        object.__setattr__(self, "codes", codes)

    # -- scene files ------------------------------------------------------------
    @classmethod
    def from_fields(cls, f: Fields, context) -> "Csg":
        from . import OBJECT_TYPES

        material = context.material(f)
        name = f.string("name", "")
        shapes = f.table.get("shapes")
        f._used.add("shapes")
        if not isinstance(shapes, dict) or not shapes:
            raise f.error("shapes", "is required: a table of named closed shapes ([object.shapes.NAME])")
        if len(shapes) > MAX_LEAVES:
            raise f.error("shapes", f"a CSG object holds at most {MAX_LEAVES} shapes, this one has {len(shapes)}")
        leaves, names = [], []
        for key, table in shapes.items():
            where = f"{f.where} shape '{key}'"
            if not isinstance(table, dict):
                raise InputError("must be a table with a 'type'", file=f.file, where=where)
            sub = Fields(table, file=f.file, where=where)
            kind = sub.string("type", choices=tuple(LEAF_TYPES))
            sub.where = f"{where} ({kind})"
            leaf = OBJECT_TYPES[kind].from_fields(sub, _DefaultMaterial(context, material))
            leaves.append(leaf)
            names.append(key)
        flat = f.has("positive") or f.has("negative")
        try:
            if flat:
                if f.has("tree"):
                    raise InputError("give either 'tree' or 'positive'/'negative', not both", key="tree")
                positive = f.string_list("positive")
                negative = f.string_list("negative", [])
                if not positive:
                    raise InputError("needs at least one shape", key="positive")
                pos = Node(positive[0]) if len(positive) == 1 else Node("union", tuple(map(Node, positive)))
                tree = pos if not negative else Node("difference", (pos, *map(Node, negative)))
            else:
                tree = parse_tree(f.string("tree"))
            f.finish()
            return cls(tuple(leaves), tuple(names), tree, flat, material, name)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where) from None

    # -- geometry ---------------------------------------------------------------
    @functools.cached_property
    def box(self):
        """World AABB of the tree's extent (may be empty: lo > hi somewhere)."""
        return tree_box(self.tree, {n: leaf.bounds() for n, leaf in zip(self.names, self.leaves)})

    @property
    def empty(self) -> bool:
        lo, hi = self.box
        return bool(np.any(lo > hi))

    def bounds(self):
        return self.box

    @functools.cached_property
    def merge_window(self) -> float:
        """Crossings closer than this (world units along a unit ray) are one event."""
        lo = np.min([leaf.bounds()[0] for leaf in self.leaves], axis=0)
        hi = np.max([leaf.bounds()[1] for leaf in self.leaves], axis=0)
        return float(MERGE_REL * 0.5 * np.linalg.norm(hi - lo))

    @property
    def leaf_types(self) -> tuple[str, ...]:
        return tuple(sorted({leaf.TYPE for leaf in self.leaves}))

    # -- the twin ---------------------------------------------------------------
    def crossings(self, origins, dirs):
        """Every leaf crossing along each line, sorted: t (R, K), leaf (R, K), normals (R, K, 3)."""
        ts, ns, ids = [], [], []
        for i, leaf in enumerate(self.leaves):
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

    def walk(self, origins, dirs, t_from=None):
        """The CSG solid's boundary crossings along each ray: t (R, M) sorted
        (+inf padded), the visible leaf (R, M; -1 padded) and the solid's
        outward normals (R, M, 3). From ``t_from`` (R,) on, with the state
        there from the crossings before it; the whole line when None."""
        t, ids, n = self.crossings(origins, dirs)
        r, k = t.shape
        if t_from is None:
            t_from = np.full(r, -np.inf)
        state = np.zeros(r, dtype=np.uint64)
        before = t < t_from[:, None]
        for j in range(k):
            bit = np.left_shift(np.uint64(1), ids[:, j].astype(np.uint64))
            state = np.where(before[:, j] & np.isfinite(t[:, j]), state ^ bit, state)
        inside = evaluate(self.codes, state)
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
            window = t0 + self.merge_window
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
            inside_after = evaluate(self.codes, after)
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
                    flips = evaluate(self.codes, state[idx[rows_c]] ^ bit) != inside[idx[rows_c]]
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

    def hits(self, origins, dirs):
        t, _, n = self.walk(origins, dirs)
        return t, n

    def first_hit_leaf(self, origins, dirs, t_min, t_max):
        """The visible surface in [t_min, t_max]: t (+inf on a miss), outward normal, leaf index (-1)."""
        t, leaf, n = self.walk(origins, dirs, t_from=t_min)
        first = t[:, 0]
        ok = first <= t_max
        normal = np.where(ok[:, None], n[:, 0], np.nan)
        return np.where(ok, first, np.inf), normal, np.where(ok, leaf[:, 0], -1)

    def first_hit(self, origins, dirs, t_min, t_max):
        t, normal, _ = self.first_hit_leaf(origins, dirs, t_min, t_max)
        return t, normal, normal

    def contains(self, points):
        state = np.zeros(len(points), dtype=np.uint64)
        for i, leaf in enumerate(self.leaves):
            state |= np.where(leaf.contains(points), np.uint64(1) << np.uint64(i), np.uint64(0))
        return evaluate(self.codes, state)

    # -- GPU --------------------------------------------------------------------
    @functools.cached_property
    def masks(self) -> tuple[MaskNode, ...] | None:
        """The tree as its mask program (:func:`mask_program`); None beyond
        MAX_MASK_NODES operations (a leaf named more than once can make more),
        which the shader then runs as postfix codes."""
        program = mask_program(self.tree, {n: i for i, n in enumerate(self.names)})
        return program if len(program) <= MAX_MASK_NODES else None

    def gpu_rows(self, view: ViewTransform) -> np.ndarray:
        """(rows, TEXELS, 4) float32: per leaf a header (type id, sign for the
        flat form), its material and its view-space parameters; then the
        postfix program, four codes per vec4; then the mask program when
        there is one (raw uint32 bits: a word of which operations are
        intersections, then per operation its four masks)."""
        n = len(self.leaves)
        code_rows = -(-len(self.codes) // CODES_PER_ROW)
        masks = self.masks or ()
        mask_rows = -(-(1 + len(masks)) // TEXELS) if masks else 0
        out = np.zeros((n + code_rows + mask_rows, TEXELS, 4), dtype=np.float32)
        negative = flat_negatives(self.tree) if self.flat else set()
        for i, (leaf, name) in enumerate(zip(self.leaves, self.names)):
            m = leaf.material
            out[i, 0] = (LEAF_TYPES[leaf.TYPE], -1.0 if name in negative else 1.0, 0.0, 0.0)
            out[i, 1] = (*m.color, m.specular)
            out[i, 2] = (m.shininess, m.reflect, m.refract, m.ior)
            out[i, PARAMS_AT:PARAMS_AT + 12] = leaf.gpu_params(view)
        codes = np.zeros(code_rows * CODES_PER_ROW, dtype=np.float32)
        codes[:len(self.codes)] = self.codes
        out[n:n + code_rows] = codes.reshape(code_rows, TEXELS, 4)
        if masks:
            words = np.zeros((mask_rows * TEXELS, 4), dtype=np.uint32)
            words[0, 0] = or_bits(1 << j for j, m in enumerate(masks) if m.every)
            words[1:1 + len(masks)] = [(m.leaves_pos, m.nodes_pos, m.leaves_neg, m.nodes_neg) for m in masks]
            out[n + code_rows:] = words.view(np.float32).reshape(mask_rows, TEXELS, 4)
        return out

    def bound_box(self):
        """The tree's AABB as a :class:`Box` (its back faces are the bounding area)."""
        from .polytope import Box

        lo, hi = self.box
        return Box(0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 1e-30), np.eye(3))

    def shader_defines(self) -> dict:
        defines = {"CSG_LEAVES": len(self.leaves), "CSG_NODES": len(self.codes)}
        types = [leaf.TYPE for leaf in self.leaves]
        for kind in self.leaf_types:
            begin = types.index(kind)
            defines[f"CSG_HAS_{kind.upper()}"] = None
            defines[f"CSG_{kind.upper()}_BEGIN"] = begin
            defines[f"CSG_{kind.upper()}_END"] = begin + types.count(kind)
        if self.flat:
            defines["CSG_FLAT"] = None
        elif self.masks is not None:
            defines["CSG_MASKS"] = len(self.masks)
        return defines

    @property
    def shader_chunks(self) -> tuple[str, ...]:
        from . import OBJECT_TYPES

        return tuple(f"primitives/{OBJECT_TYPES[k].SHADER}.glsl" for k in self.leaf_types)


class _DefaultMaterial:
    """A parse context whose default material is the CSG object's own."""

    def __init__(self, context, material):
        self.context = context
        self.default = material

    def material(self, f):
        return self.default if not f.has("material") else self.context.material(f)
