"""CSG trees: the ``tree`` syntax, and the two programs that evaluate it per ray.

``union(a, b, ...)``, ``intersection(a, b, ...)`` and ``difference(a, b,
...)`` (``a`` minus all the others) over leaf names, nested freely
(:func:`parse_tree`). A tree runs as postfix codes over the leaves' inside
bits (:func:`compile_tree`, :func:`evaluate`), or as a mask program, a few
bit operations per operation (:func:`mask_program`,
:func:`evaluate_masks`); the shader has the same two (``csg_tree`` in
``shaders/csg/csg.glsl``, ``CSG_MASKS``). The object that holds the leaves is
:class:`gpuobjects.primitives.csg.Csg`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

OPS = {"union": 32, "intersection": 33, "difference": 34}
"""Postfix codes: below 32 push the state of that leaf, these combine the top two."""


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
                                or_bits(m[0] for m in pos), or_bits(m[1] for m in pos),
                                or_bits(m[0] for m in neg), or_bits(m[1] for m in neg)))
        return 0, 1 << (len(program) - 1)

    leaf_bit, _ = visit(node)
    if not node.args:
        program.append(MaskNode(False, leaf_bit, 0))
    return tuple(program)


def or_bits(bits) -> int:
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


def tree_box(node: Node, boxes: dict[str, tuple]):
    """World AABB of the tree's extent: unions join, intersections meet, a difference keeps its first operand."""
    if not node.args:
        return boxes[node.op]
    parts = [tree_box(a, boxes) for a in node.args]
    if node.op == "difference":
        return parts[0]
    lo = np.stack([p[0] for p in parts])
    hi = np.stack([p[1] for p in parts])
    if node.op == "union":
        return lo.min(axis=0), hi.max(axis=0)
    return lo.max(axis=0), hi.min(axis=0)


def tree_names(node: Node) -> set[str]:
    return {node.op} if not node.args else set().union(*map(tree_names, node.args))


def flat_negatives(tree: Node) -> set[str]:
    """Leaf names of the flat form's negative list."""
    if tree.op != "difference":
        return set()
    return {a.op for a in tree.args[1:]}
