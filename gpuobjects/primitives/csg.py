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
...)`` (``a`` minus all the others) nest freely. The paper's flat form is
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
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..fields import Fields
from ..lighting import Material
from .base import ViewTransform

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

OPS = {"union": 32, "intersection": 33, "difference": 34}
"""Postfix codes: below 32 push the state of that leaf, these combine the top two."""
LEAF_TYPES = {"sphere": 1, "quadric": 2, "cylinder": 3, "cone": 4, "box": 5, "parallelepiped": 6, "tetrahedron": 7}
"""Leaf type ids in the CSG uniform buffer (row header)."""

TEXELS = 16
"""vec4 per row of the CSG uniform buffer: header, two of material, PRIM_VEC4S of parameters."""
PARAMS_AT = 3
CODES_PER_ROW = 4 * TEXELS
MAX_MASK_NODES = 32
"""Operations in a mask program: one bit each in the shader's 32-bit results word."""


# -- the tree ---------------------------------------------------------------------
@dataclass(frozen=True)
class Node:
    """A parsed tree: ``op`` is a leaf name (``args`` empty) or an operator."""

    op: str
    args: tuple["Node", ...] = ()

    def __str__(self):
        return self.op if not self.args else f"{self.op}({', '.join(map(str, self.args))})"


_TOKEN = re.compile(r"\s*(?:([A-Za-z_][A-Za-z0-9_]*)|(\()|(\))|(,))")


def parse_tree(text: str) -> Node:
    """Parse ``union(a, difference(b, c))``; errors say where, as InputError(key='tree')."""
    tokens = []
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            raise InputError(f"unexpected {text[pos:pos + 10]!r} at column {pos + 1}", key="tree")
        tokens.append((m.group(m.lastindex), m.start(m.lastindex)))
        pos = m.end()
    tokens.append(("", len(text)))
    i = 0

    def expr() -> Node:
        nonlocal i
        word, at = tokens[i]
        if not re.match(r"[A-Za-z_]", word or " "):
            raise InputError(f"expected a shape name or an operation at column {at + 1}, got "
                             f"{word or 'the end'!r}", key="tree")
        i += 1
        if tokens[i][0] != "(":
            if word in OPS:
                raise InputError(f"'{word}' at column {at + 1} needs arguments: {word}(a, b)", key="tree")
            return Node(word)
        if word not in OPS:
            raise InputError(f"unknown operation '{word}' at column {at + 1} (use union, intersection, "
                             f"difference)", key="tree")
        i += 1
        args = [expr()]
        while tokens[i][0] == ",":
            i += 1
            args.append(expr())
        if tokens[i][0] != ")":
            raise InputError(f"expected ',' or ')' at column {tokens[i][1] + 1}", key="tree")
        i += 1
        if len(args) < 2:
            raise InputError(f"'{word}' at column {at + 1} needs at least two operands", key="tree")
        return Node(word, tuple(args))

    node = expr()
    if tokens[i][0] != "":
        raise InputError(f"unexpected {tokens[i][0]!r} at column {tokens[i][1] + 1} after the tree", key="tree")
    return node


def compile_tree(node: Node, index: dict[str, int]) -> tuple[int, ...]:
    """Postfix codes of ``node``; n-ary operations fold left."""
    if not node.args:
        return (index[node.op],)
    out = list(compile_tree(node.args[0], index))
    for arg in node.args[1:]:
        out += compile_tree(arg, index)
        out.append(OPS[node.op])
    return tuple(out)


def stack_depth(codes) -> int:
    depth = best = 0
    for c in codes:
        depth += 1 if c < 32 else -1
        best = max(best, depth)
    return best


def evaluate(codes, state) -> np.ndarray:
    """The tree's inside state for leaf-state words ``state`` (uint64 array): twin of ``csg_tree``."""
    stack = []
    for c in codes:
        if c < 32:
            stack.append(((state >> np.uint64(c)) & np.uint64(1)).astype(bool))
        else:
            a = stack.pop()
            b = stack.pop()
            stack.append(b | a if c == OPS["union"] else b & a if c == OPS["intersection"] else b & ~a)
    return stack[0]


@dataclass(frozen=True)
class MaskNode:
    """One operation of the tree as two tests on bit masks: its operands that
    are leaves are bits of the leaves' inside state, those that are
    operations bits of the results before it. Inside when the positive
    operands hold (any of them; every one for an intersection) and no
    negative one does (a difference: its first operand is the positive)."""

    every: bool
    leaves_pos: int
    nodes_pos: int
    leaves_neg: int = 0
    nodes_neg: int = 0


def mask_program(node: Node, index: dict[str, int]) -> tuple[MaskNode, ...]:
    """The tree's operations in postfix order, the root last (a lone leaf is a
    union of one); twin of the shader's CSG_MASKS evaluation. A few bit
    operations per operation, where the postfix codes take a step per leaf
    and per binary fold (41 steps for a union of 20 leaves minus one, against
    2 operations here)."""
    program: list[MaskNode] = []

    def visit(n: Node) -> tuple[int, int]:
        if not n.args:
            return 1 << index[n.op], 0
        operands = [visit(a) for a in n.args]
        pos, neg = (operands[:1], operands[1:]) if n.op == "difference" else (operands, [])
        program.append(MaskNode(n.op == "intersection",
                                _or(m[0] for m in pos), _or(m[1] for m in pos),
                                _or(m[0] for m in neg), _or(m[1] for m in neg)))
        return 0, 1 << (len(program) - 1)

    leaf_bit, _ = visit(node)
    if not node.args:
        program.append(MaskNode(False, leaf_bit, 0))
    return tuple(program)


def _or(bits) -> int:
    out = 0
    for b in bits:
        out |= b
    return out


def evaluate_masks(program, state) -> np.ndarray:
    """The tree's inside state for leaf-state words ``state`` (uint64 array) by
    the mask program; twin of ``csg_tree`` under CSG_MASKS, equal to
    :func:`evaluate` of the same tree."""
    state = np.asarray(state, dtype=np.uint64)
    results = np.zeros_like(state)
    u = np.uint64
    for j, m in enumerate(program):
        lp, np_, ln, nn = u(m.leaves_pos), u(m.nodes_pos), u(m.leaves_neg), u(m.nodes_neg)
        if m.every:
            pos = ((state & lp) == lp) & ((results & np_) == np_)
        else:
            pos = ((state & lp) | (results & np_)) != 0
        inside = pos & (((state & ln) | (results & nn)) == 0)
        results |= inside.astype(np.uint64) << u(j)
    return ((results >> u(len(program) - 1)) & u(1)).astype(bool)


def _box_of(node: Node, boxes: dict[str, tuple]):
    """World AABB of the tree's extent: unions join, intersections meet, a difference keeps its first operand."""
    if not node.args:
        return boxes[node.op]
    parts = [_box_of(a, boxes) for a in node.args]
    if node.op == "difference":
        return parts[0]
    lo = np.stack([p[0] for p in parts])
    hi = np.stack([p[1] for p in parts])
    if node.op == "union":
        return lo.min(axis=0), hi.max(axis=0)
    return lo.max(axis=0), hi.min(axis=0)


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
        used = _names(self.tree)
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
        return _box_of(self.tree, {n: leaf.bounds() for n, leaf in zip(self.names, self.leaves)})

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
        negative = _negatives(self.tree) if self.flat else set()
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
            words[0, 0] = _or(1 << j for j, m in enumerate(masks) if m.every)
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


def _names(node: Node) -> set[str]:
    return {node.op} if not node.args else set().union(*map(_names, node.args))


def _negatives(tree: Node) -> set[str]:
    """Leaf names of the flat form's negative list."""
    if tree.op != "difference":
        return set()
    return {a.op for a in tree.args[1:]}


class _DefaultMaterial:
    """A parse context whose default material is the CSG object's own."""

    def __init__(self, context, material):
        self.context = context
        self.default = material

    def material(self, f):
        return self.default if not f.has("material") else self.context.material(f)
