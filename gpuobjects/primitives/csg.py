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
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..fields import Fields
from ..lighting import Material
from .base import GpuObject, MeshLevels, Placement, ViewTransform
from .box import Box
from .csg_tree import (MaskNode, Node, compile_tree, evaluate, flat_negatives, mask_program, or_bits, parse_tree,
                       stack_depth, tree_box, tree_names)
from .csg_walk import crossings, naive_first_hit, walk
from .cylinder import Cylinder
from .kinds import CSG_KINDS
from .layout import CSG_PARAMS_AT, CSG_ROW, PRIM_VEC4S
from .sphere import Sphere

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

LEAF_TYPES = {kind.TYPE: i + 1 for i, kind in enumerate(CSG_KINDS)}
"""Leaf type ids in the CSG uniform buffer (row header), in the registry's order
(:data:`gpuobjects.primitives.kinds.CSG_KINDS`)."""
_LEAF_KINDS = {kind.TYPE: kind for kind in CSG_KINDS}

CODES_PER_ROW = 4 * CSG_ROW
OCCLUDER_HEAD_ROWS = 5
"""The header's rows in an exact shadow's occluder block (:meth:`Csg.occluder_rows`)."""
OCCLUDER_LEAF_ROWS = 1 + PRIM_VEC4S
"""A leaf's rows in an exact shadow's occluder block (:meth:`Csg.occluder_rows`): its type id,
its parameters."""
MAX_MASK_NODES = 32
"""Operations in a mask program: one bit each in the shader's 32-bit results word."""


# -- the object -------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Csg(GpuObject):
    """A CSG object: ``leaves`` (closed primitives, each with its material),
    their ``names``, and the tree over them (``tree``: a :class:`Node`), or
    the paper's flat form (``flat = True``: the tree is
    ``difference(union(positives), negatives...)``, evaluated on the GPU by
    counting as Algorithm 4 does)."""

    TYPE = "csg"
    DRAWN_BY = "csg"
    DECIMATION = False
    closed = True
    EXAMPLES = ("classic",)
    DEGENERATE = "box minus a box whose face lies 1e-6 inside the first one's"
    FLOAT32_LIMITED = {"grazing": None, "on surface": None,
                       "inside": "the eye inside the classic, its hits 1e-3 sizes away near the cylinders' seams: "
                                 "as 'on surface'"}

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
            if not type(leaf).CSG_LEAF or not leaf.closed:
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
            leaf = _LEAF_KINDS[kind].from_fields(sub, _DefaultMaterial(context, material))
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

    def curvature_radius(self) -> float | None:
        """Its curved leaves' smallest (None when every leaf is flat)."""
        radii = [r for r in (leaf.curvature_radius() for leaf in self.leaves) if r is not None]
        return min(radii) if radii else None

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
        """Every leaf crossing along each line, sorted (:func:`~gpuobjects.primitives.csg_walk.crossings`)."""
        return crossings(self, origins, dirs)

    def walk(self, origins, dirs, t_from=None):
        """The solid's boundary crossings along each ray (:func:`~gpuobjects.primitives.csg_walk.walk`)."""
        return walk(self, origins, dirs, t_from)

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
        """(rows, CSG_ROW, 4) float32: per leaf a header (type id, sign for the
        flat form), its material and its view-space parameters; then the
        postfix program, four codes per vec4; then the mask program when
        there is one (raw uint32 bits: a word of which operations are
        intersections, then per operation its four masks)."""
        n = len(self.leaves)
        code_rows = -(-len(self.codes) // CODES_PER_ROW)
        masks = self.masks or ()
        mask_rows = -(-(1 + len(masks)) // CSG_ROW) if masks else 0
        out = np.zeros((n + code_rows + mask_rows, CSG_ROW, 4), dtype=np.float32)
        negative = flat_negatives(self.tree) if self.flat else set()
        for i, (leaf, name) in enumerate(zip(self.leaves, self.names)):
            m = leaf.material
            out[i, 0] = (LEAF_TYPES[leaf.TYPE], -1.0 if name in negative else 1.0, 0.0, 0.0)
            out[i, 1] = (*m.color, m.specular)
            out[i, 2] = (m.shininess, m.reflect, m.refract, m.ior)
            out[i, CSG_PARAMS_AT:CSG_PARAMS_AT + PRIM_VEC4S] = leaf.gpu_params(view)
        codes = np.zeros(code_rows * CODES_PER_ROW, dtype=np.float32)
        codes[:len(self.codes)] = self.codes
        out[n:n + code_rows] = codes.reshape(code_rows, CSG_ROW, 4)
        if masks:
            words = np.zeros((mask_rows * CSG_ROW, 4), dtype=np.uint32)
            words[0, 0] = or_bits(1 << j for j, m in enumerate(masks) if m.every)
            words[1:1 + len(masks)] = [(m.leaves_pos, m.nodes_pos, m.leaves_neg, m.nodes_neg) for m in masks]
            out[n + code_rows:] = words.view(np.float32).reshape(mask_rows, CSG_ROW, 4)
        return out

    def leaf_rows(self, view: ViewTransform) -> np.ndarray:
        """(leaves, CSG_ROW, 4) float64: the leaves' rows (``gpu_rows``'s first ones) with their
        parameters kept float64, for the double variant's second buffer (csg.glsl, CsgDataD)."""
        out = np.zeros((len(self.leaves), CSG_ROW, 4), dtype=np.float64)
        for i, leaf in enumerate(self.leaves):
            out[i, CSG_PARAMS_AT:CSG_PARAMS_AT + PRIM_VEC4S] = leaf.gpu_params(view)
        return out

    def occluder_rows(self, view: ViewTransform) -> np.ndarray:
        """(:meth:`occluder_row_count`, 4) float64: the object as an exact shadow's occluder
        (shaders/csg/occluder.glsl): a header (leaves, codes, :attr:`merge_window`; its box's
        centre and axes in view space, each with its half extent, -1 for an empty box), per
        leaf its type id and its view-space parameters (1 + PRIM_VEC4S rows), then the postfix
        program, four codes a row."""
        n = len(self.leaves)
        out = np.zeros((self.occluder_row_count(), 4), dtype=np.float64)
        out[0] = (n, len(self.codes), self.merge_window, 0.0)
        lo, hi = self.box
        out[1, :3] = view.point(0.5 * (lo + hi))
        for i in range(3):                      # the box's axes in view space, each with its half extent
            out[2 + i, :3] = view.vector(np.eye(3)[i])
            out[2 + i, 3] = 0.5 * (hi[i] - lo[i]) if np.all(lo <= hi) else -1.0
        for i, leaf in enumerate(self.leaves):
            at = OCCLUDER_HEAD_ROWS + i * OCCLUDER_LEAF_ROWS
            out[at, 0] = LEAF_TYPES[leaf.TYPE]
            out[at + 1:at + OCCLUDER_LEAF_ROWS] = leaf.gpu_params(view)
        codes = np.zeros(4 * -(-len(self.codes) // 4))
        codes[:len(self.codes)] = self.codes
        out[OCCLUDER_HEAD_ROWS + n * OCCLUDER_LEAF_ROWS:] = codes.reshape(-1, 4)
        return out

    def occluder_row_count(self) -> int:
        """The vec4 rows :meth:`occluder_rows` takes of an exact light's occluder budget
        (:data:`gpuobjects.primitives.kinds.MAX_EXACT_OCCLUDER_ROWS`)."""
        return OCCLUDER_HEAD_ROWS + len(self.leaves) * OCCLUDER_LEAF_ROWS + -(-len(self.codes) // 4)

    def bound_box(self):
        """The tree's AABB as a :class:`Box` (its back faces are the bounding area)."""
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
        return tuple(_LEAF_KINDS[k].csg_chunk([leaf for leaf in self.leaves if leaf.TYPE == k])
                     for k in self.leaf_types)

    # -- the mesh path -------------------------------------------------------------------
    @property
    def surface_material(self):
        return self.leaves[0].material

    def mesh_levels(self):
        return MeshLevels((f"{n} segments", functools.partial(self.tessellate, n)) for n in (8, 16, 32, 64, 128, 256))

    def tessellate(self, segments=64):
        """The tree evaluated on the leaves' meshes (trimesh's booleans on manifold3d)."""
        import trimesh

        meshes = {name: leaf.tessellate(segments) for name, leaf in zip(self.names, self.leaves)}
        for (name, mesh), leaf in zip(meshes.items(), self.leaves):
            with np.errstate(all="ignore"):         # a collapsed mesh's mass properties divide by 0
                closed = mesh.is_volume
            if not closed:              # manifold3d's booleans take closed volumes only
                lo, hi = leaf.bounds()
                far, size = float(np.max(np.abs(np.concatenate([lo, hi])))), float(np.max(hi - lo))
                why = (f" (it lies {far:.3g} from the origin, {size:.3g} across: float64 holds too few digits for it "
                       "there)") if size < 1e-9 * far else ""
                raise InputError(f"shape '{name}' ({leaf.TYPE}): its mesh of {segments} segments is not a closed "
                                 f"volume{why}, so the mesh path (compare, export) cannot build this CSG object's "
                                 "booleans", key="shapes")
        ops = {"union": trimesh.boolean.union, "intersection": trimesh.boolean.intersection,
               "difference": trimesh.boolean.difference}

        def build(node):
            if not node.args:
                return meshes[node.op]
            parts = [build(a) for a in node.args]
            # manifold3d takes volumes only, and an empty part (shapes that do not meet) is not one
            if node.op == "intersection" and any(p.is_empty for p in parts):
                return trimesh.Trimesh()
            if node.op == "difference" and parts[0].is_empty:
                return trimesh.Trimesh()
            keep = [p for i, p in enumerate(parts) if not p.is_empty or (i == 0 and node.op != "union")]
            if not keep:
                return trimesh.Trimesh()
            return keep[0] if len(keep) == 1 else ops[node.op](keep, engine="manifold")

        return build(self.tree)

    def distance(self, points):
        """The nearest leaf surface's distance: exact on the solid's surface, which lies on its leaves'."""
        return np.min([leaf.distance(points) for leaf in self.leaves], axis=0)

    def openscad_tree(self, segments) -> str:
        """The tree as nested OpenSCAD operations over its leaves' statements."""
        leaves = {name: leaf.openscad(segments) for name, leaf in zip(self.names, self.leaves)}

        def node(n, indent):
            pad = "    " * indent
            if not n.args:
                return pad + leaves[n.op]
            inner = "\n".join(node(a, indent + 1) for a in n.args)
            return f"{pad}{n.op}() {{\n{inner}\n{pad}}}"

        return node(self.tree, 1)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        """The classic (cube and sphere) minus three bores; degenerate: a box minus a box
        whose face lies 1e-6 inside the first one's."""
        at = Placement(scale, offset, rotation)
        red = material or Material("red", (0.9, 0.2, 0.15), 0.5, 40.0)
        blue = Material("blue", (0.2, 0.3, 0.85), 0.5, 60.0)
        grey = Material("grey", (0.5, 0.5, 0.55), 0.1, 8.0)
        if degenerate:
            a = Box(at.point([0, 0, 0]), scale * np.array([0.8, 0.6, 0.5]), at.rotation, red)
            b = Box(at.point([0.3, 0.6 - 1e-6 - 0.3, 0]), scale * np.array([0.3, 0.3, 0.3]), at.rotation, blue)
            return cls((a, b), ("a", "b"), parse_tree("difference(a, b)"), material=red)
        leaves = (Box(at.point([0, 0, 0]), scale * np.full(3, 0.75), at.rotation, red),
                  Sphere(at.point([0, 0, 0]), scale * jitter[0], blue),
                  *(Cylinder(at.point(-1.2 * e), at.point(1.2 * e), 0.45 * scale, True, grey) for e in np.eye(3)))
        return cls(leaves, ("b", "s", "x", "y", "z"), parse_tree("difference(intersection(b, s), union(x, y, z))"),
                   material=red)

    def perturbed(self, eye, rng, ulp):
        """Each leaf rounded by itself."""
        return replace(self, leaves=tuple(leaf.perturbed(eye, rng, ulp) for leaf in self.leaves))

    def textbook_crossings(self, o, d, A):
        return [t for leaf in self.leaves for t in leaf.textbook_crossings(o, d, A)]

    def textbook_first_hit(self, o, d, t_min, t_max, A):
        return naive_first_hit(self, o, d, t_min, t_max, A)


class _DefaultMaterial:
    """A parse context whose default material is the CSG object's own."""

    def __init__(self, context, material):
        self.context = context
        self.default = material

    def material(self, f):
        return self.default if not f.has("material") else self.context.material(f)
