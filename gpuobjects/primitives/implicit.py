"""Implicit surfaces (``type = "implicit"``): ``f = "..."``, an expression in object-space
``x``, ``y``, ``z`` (:mod:`gpuobjects.primitives.implicit_expr`), ``bounds`` (required,
object space ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]``) and ``transform`` (4 x 4
``world_from_object``, as meshes have; default the identity). The solid is ``f <= 0``
inside the box: its surface is ``f = 0`` in the box and the box's faces where ``f < 0``.

From the one expression tree come the GLSL (a generated chunk,
``generated/implicit/<key>.glsl``, before the shipped ray caster
``shaders/primitives/implicit.glsl``), the float64 twin here, the gradient (forward-mode
dual numbers) and the interval form. The chunk's name is the expressions' hash, so two
objects with one ``f`` share one program.

The ray caster (GLSL and twin alike): the ray is clipped to the box, and its chord cut in
halves depth first, nearer half first; a piece whose box of points has 0 outside f's
interval bounds holds no root and is dropped (Mitchell 1990, Knoll et al. 2009), so a
feature thinner than any fixed step is not stepped over; a piece where the interval of
f's derivative along the ray (the same arithmetic over forward-mode duals) excludes 0, or
of 2^-22 of the chord, holds a crossing where its ends differ in sign, refined by
bisection. A piece of that size
holding two crossings (a shell thinner than 2^-22 of the chord) shows neither.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..lighting import Material
from . import implicit_expr as ix
from .base import MeshLevels, Placement, Primitive, ViewTransform
from .layout import Layout, Slot

DEPTH = 22
"""Halvings of the chord (``IMPLICIT_DEPTH`` in implicit.glsl)."""
STEPS = 768
"""The most pieces a ray visits (``IMPLICIT_STEPS``)."""
MARCH_STEPS = 64
"""Steps of the textbook march (the naive formulation)."""
GRIDS = (8, 16, 32, 64, 128, 256)
"""Marching-cubes grids of the mesh levels."""

EXAMPLE_F = {
    "sphere": ("x^2 + y^2 + z^2 - 1", [[-1.05, -1.05, -1.05], [1.05, 1.05, 1.05]]),
    "genus 2": ("((x^2 + y^2)^2 - x^2 + y^2)^2 + z^2 - 0.04", [[-1.15, -0.55, -0.21], [1.15, 0.55, 0.21]]),
}
"""The catalogue's expressions: the unit sphere, and the lemniscate of Bernoulli thickened to a
genus-2 tube (its two loops meet at the origin)."""


@dataclass(frozen=True, eq=False)
class Implicit(Primitive):
    """``f`` (text), ``bounds_box`` (2, 3) object space, ``transform`` (4, 4) world_from_object."""

    TYPE = "implicit"
    CSG_LEAF = True
    OWN_SHADOW_TEST = True
    """A shadow ray's search starts where the ray does, not where it enters the box, and ends at
    its first crossing (shaders/primitives/implicit.glsl)."""
    closed = True
    EXAMPLES = ("sphere",)
    DEGENERATE = None
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}
    LAYOUT = Layout("implicit", "Implicit",
                    Slot("anchor", "vec3", doc="view space: the box centre"), Slot("which", "int"),
                    Slot("m", "vec3", 3, doc="rows of object_from_view's linear part"),
                    Slot("anchor_local", "vec3", doc="object space: the box centre"),
                    Slot("lo", "vec3", doc="object space"), Slot("hi", "vec3", doc="object space"),
                    Slot("center", "vec3", doc="view space, for the bound"),
                    Slot("half_axis", "vec3", 3, doc="view space: the box's half axes"))
    bound_vertices = 36

    f: str
    bounds_box: np.ndarray
    transform: np.ndarray | None = None
    material: Material = field(default_factory=Material)
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "tree", ix.parse(self.f, "f"))
        b = np.asarray(self.bounds_box, dtype=np.float64)
        if b.shape != (2, 3) or not (np.all(np.isfinite(b)) and np.all(b[0] < b[1])):
            raise InputError("must be [[xmin, ymin, zmin], [xmax, ymax, zmax]] with min < max", key="bounds")
        object.__setattr__(self, "bounds_box", b)
        m = np.eye(4) if self.transform is None else np.asarray(self.transform, dtype=np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)) or not np.allclose(m[3], [0, 0, 0, 1]) \
                or not abs(np.linalg.det(m[:3, :3])) > 1e-300:
            raise InputError("must be an invertible affine 4x4 matrix with last row [0, 0, 0, 1]", key="transform")
        object.__setattr__(self, "transform", m)
        g = np.linspace(0.0, 1.0, 17)
        pts = b[0] + (b[1] - b[0]) * np.stack(np.meshgrid(g, g, g), axis=-1).reshape(-1, 3)
        if not np.any(ix.value(self.tree, pts) <= 0.0):
            # no sample inside: refused only where the interval form proves it empty on 32^3 cells
            # (a shell thinner than the samples' spacing is kept)
            k = np.arange(32)
            cell = (b[1] - b[0]) / 32
            lo = b[0] + cell * np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)
            if not np.any(ix.interval(self.tree, lo, lo + cell)[0] <= 0.0):
                raise InputError("the solid f <= 0 is empty inside bounds (its interval bounds are > 0 "
                                 "throughout)", key="f")

    @classmethod
    def make(cls, f, bounds, transform=None, material=None, name=""):
        return cls(f, bounds, transform, material or Material(), name)

    @classmethod
    def _read(cls, f):
        return dict(f=f.string("f"), bounds_box=f.matrix("bounds", (2, 3)),
                    transform=f.matrix("transform", (4, 4), default=None))

    # -- frames ----------------------------------------------------------------------------
    @functools.cached_property
    def object_from_world(self) -> np.ndarray:
        return np.linalg.inv(self.transform)

    def local(self, points):
        # A (p - T), not A p + b: p - T is exact for points near the object however far it lies
        # from the world origin, where b = -A T rounds at the coordinates' size (2e-9 at 1e7, a
        # 1e-9 error in t there).
        t = self.transform[:3, 3]
        return (np.asarray(points, dtype=np.float64) - t) @ self.object_from_world[:3, :3].T

    def local_dirs(self, dirs):
        return np.asarray(dirs, dtype=np.float64) @ self.object_from_world[:3, :3].T

    def world_normals(self, grads):
        """Outward unit normals in world space from object-space gradients: A^T g."""
        n = grads @ self.object_from_world[:3, :3]
        with np.errstate(invalid="ignore", divide="ignore"):
            return n / np.linalg.norm(n, axis=-1, keepdims=True)

    # -- the GPU -----------------------------------------------------------------------
    @property
    def shader_chunk(self) -> str:
        return ix.register([self.tree], [self.f])

    @classmethod
    def csg_chunk(cls, leaves) -> str:
        """The chunk of a CSG object's implicit leaves: their distinct expressions, each leaf's
        ``which`` its place (:meth:`gpuobjects.primitives.csg.Csg`)."""
        trees, texts = distinct(leaves)
        return ix.register(trees, texts)

    @property
    def which(self) -> int:
        """Its expression's number (:func:`~gpuobjects.primitives.implicit_expr.tree_id`), which the
        dispatch of every generated chunk holding it answers to: its own, a CSG object's, a frame's
        of all the scene's expressions (exact shadows: docs/shadows.md)."""
        return ix.tree_id(self.tree)

    def gpu_params(self, view: ViewTransform):
        lo, hi = self.bounds_box
        c_local = 0.5 * (lo + hi)
        c_world = self.transform[:3, :3] @ c_local + self.transform[:3, 3]
        # object_from_view = object_from_world @ world_from_view (rigid view): A = O R^T
        a = self.object_from_world[:3, :3] @ view.rotation.T
        lin = self.transform[:3, :3]
        half = 0.5 * (hi - lo)
        return self.LAYOUT.pack(anchor=view.point(c_world), which=float(self.which), m=[a[i] for i in range(3)],
                                anchor_local=c_local, lo=lo, hi=hi, center=view.point(c_world),
                                half_axis=[view.vector(lin[:, i] * half[i]) for i in range(3)])

    # -- the twin ---------------------------------------------------------------------
    def hits(self, origins, dirs):
        o = self.local(origins)
        d = self.local_dirs(dirs)
        t, g = implicit_hits(self.tree, o, d, *self.bounds_box)
        return t, np.where(np.isfinite(t)[..., None], self.world_normals(g), 0.0)

    def contains(self, points):
        p = self.local(points)
        lo, hi = self.bounds_box
        return (ix.value(self.tree, p) <= 0.0) & np.all((p >= lo) & (p <= hi), axis=1)

    def bounds(self):
        lo, hi = self.bounds_box
        corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T
        w = corners @ self.transform[:3, :3].T + self.transform[:3, 3]
        return w.min(axis=0), w.max(axis=0)

    def curvature_radius(self):
        lo, hi = self.bounds()
        return 0.25 * float(np.min(hi - lo))

    # -- the mesh path -------------------------------------------------------------------
    def field(self, points):
        """max(f / |grad f|, box distance): a first-order signed distance of the solid, object space."""
        v, g = ix.dual(self.tree, points)
        d = v / np.maximum(np.linalg.norm(g, axis=1), 1e-12)
        lo, hi = self.bounds_box
        box = np.max(np.maximum(lo - points, points - hi), axis=1)
        return np.maximum(np.nan_to_num(d, nan=1.0, posinf=1.0, neginf=-1.0), box)

    def marching(self, n: int):
        """Marching cubes of :meth:`field` on an n^3 grid over the padded box, in world space."""
        from skimage.measure import marching_cubes

        from .meshing import merged

        lo, hi = self.bounds_box
        pad = 0.02 * (hi - lo)
        lo, hi = lo - pad, hi + pad
        axes = [np.linspace(lo[i], hi[i], n) for i in range(3)]
        x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        spacing = tuple((hi - lo) / (n - 1))
        field = np.concatenate([self.field(x[i:i + (1 << 20)]) for i in range(0, len(x), 1 << 20)])  # bounded memory
        verts, faces, _, _ = marching_cubes(field.reshape(n, n, n), 0.0, spacing=spacing)
        verts = verts + lo
        # skimage winds each face (its default gradient_direction) with its normal up the
        # field's gradient: outwards, as the field rises outwards; reversed where the transform
        # mirrors. Not trimesh's fix_normals: it orients all of a mesh's bodies by the sign of
        # one volume, and turned the gallery's metaballs at 256^3 (then five bodies, below)
        # inside out.
        faces = faces if np.linalg.det(self.transform[:3, :3]) > 0.0 else faces[:, ::-1]
        # Merged and cleaned in object space, where the box is the expression's whatever the
        # object's size (trimesh's tolerances are absolute: in world space a sphere of 1e-6 lost
        # faces, one of 1e-9 all of them), then moved to world space.
        mesh = merged(verts, faces)
        # Where the field is all but zero at a grid node, the vertices on its edges merge into one
        # and their faces keep a corner twice: zero-area faces, joined to nothing, each pair a
        # body of its own (the gallery's metaballs at 256^3: four, and not watertight). Dropped.
        mesh.update_faces(mesh.nondegenerate_faces(height=None))
        mesh.remove_unreferenced_vertices()
        mesh.vertices = mesh.vertices @ self.transform[:3, :3].T + self.transform[:3, 3]
        return mesh

    def mesh_levels(self):
        """Marching cubes on 8^3 to 256^3 grids."""
        return MeshLevels((f"grid {n}", functools.partial(self.marching, n)) for n in GRIDS)

    def distance(self, points):
        """First order: |f| / |grad f| (exact on the tangent plane), or the box's where nearer."""
        p = self.local(points)
        v, g = ix.dual(self.tree, p)
        # |grad| in world units: the gradient's world form A^T g has the object's scale
        gw = np.linalg.norm(g @ self.object_from_world[:3, :3], axis=1)
        d = np.abs(v) / np.maximum(gw, 1e-300)
        lo, hi = self.bounds_box
        box = np.max(np.maximum(lo - p, p - hi), axis=1)
        scale = np.abs(np.linalg.det(self.transform[:3, :3])) ** (1.0 / 3.0)
        return np.where(np.abs(box) * scale < d, np.abs(box) * scale, d)

    def tessellate(self, segments=64):
        return self.marching(int(np.clip(segments, 16, 192)))

    def openscad(self, segments):
        raise NotImplementedError("OpenSCAD has no implicit surfaces")

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        at = Placement(scale, offset, rotation)
        text, box = EXAMPLE_F[variant or "sphere"]
        m = np.eye(4)
        m[:3, :3] = at.scale * at.rotation @ np.diag(jitter)
        m[:3, 3] = at.offset
        return cls(text, box, m, material or Material())

    def perturbed(self, eye, rng, ulp):
        """Its transform rounded: each linear entry by ``ulp`` of itself, the offset by ``ulp`` of its
        distance from the eye."""
        m = self.transform.copy()
        m[:3, :3] *= 1.0 + ulp * rng.choice([-1.0, 1.0], (3, 3))
        m[:3, 3] += ulp * np.abs(m[:3, 3] - eye) * rng.choice([-1.0, 1.0], 3)
        return Implicit(self.f, self.bounds_box, m, self.material, self.name)

    def textbook_crossings(self, o, d, A):
        """The march a first implementation writes: world rays moved to object space, ``MARCH_STEPS``
        even steps over the box's chord, a crossing where f changes sign between steps, bisected;
        the box's faces where f <= 0. In exact arithmetic (the oracle, ``A`` not float32) the
        twin's crossings are also verified and polished: each is kept where f changes sign within
        1e-11 of it (a march misses the close pairs of grazing rays, the oracle's edge pixels)."""
        from . import naive

        m = self.object_from_world
        if A.name == "float32":                 # the inverse matrix applied, as a first implementation does
            ol = tuple(naive.dot(naive.vec(m[i, :3], A), o) + A.scalar(m[i, 3]) for i in range(3))
        else:                                   # the object its transform places, as the twin's local()
            ot = naive.sub(o, naive.vec(self.transform[:3, 3], A))
            ol = tuple(naive.dot(naive.vec(m[i, :3], A), ot) for i in range(3))
        dl = tuple(naive.dot(naive.vec(m[i, :3], A), d) for i in range(3))
        lo_b, hi_b = self.bounds_box
        planes = []
        for i in range(3):
            e = np.zeros(3)
            e[i] = 1.0
            planes += [(-e, lo_b, 0.0), (e, hi_b, 0.0)]
        t0, t1 = naive.halfspaces(planes, ol, dl, A)
        hit = t0 < A.scalar(np.inf)
        t0 = np.where(hit, t0, 0)
        t1 = np.where(hit, t1, 0)

        def f_at(t):
            return eval_in(self.tree, naive.add(ol, naive.mul(dl, t)), A)

        def bisect(lo, hi, lo_out, steps=56):         # 2^-56 of a march step: past float64's last bit
            for _ in range(steps):
                mid = (lo + hi) / 2
                same = (f_at(mid) > 0) == lo_out
                lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
            return (lo + hi) / 2

        out = [naive.keep(t0, hit & (f_at(t0) <= 0), A), naive.keep(t1, hit & (f_at(t1) <= 0), A)]
        step = (t1 - t0) / MARCH_STEPS
        prev_t, prev_f = t0, f_at(t0)
        found = []
        for k in range(1, MARCH_STEPS + 1):
            t = t0 + step * k
            fk = f_at(t)
            change = hit & ((prev_f > 0) != (fk > 0))
            if np.any(change):
                found.append((prev_t, t, change, prev_f > 0))
            prev_t, prev_f = t, fk
        march = []
        if found:                               # bisected together: (steps with a crossing, rays)
            roots = bisect(np.stack([x[0] for x in found]), np.stack([x[1] for x in found]),
                           np.stack([x[3] for x in found]))
            march = [(lo, hi, change, roots[i]) for i, (lo, hi, change, _) in enumerate(found)]
        if A.name == "float32":
            return out + [naive.keep(r, change, A) for _, _, change, r in march]
        o64 = np.stack([A.to_float(c) for c in o], axis=1)
        d64 = np.stack([A.to_float(c) for c in d], axis=1)
        twin_t, _ = self.hits(o64, d64)
        ok = np.isfinite(twin_t).T                      # (crossing, ray)
        tk0 = np.where(ok, twin_t.T, 0.0)
        delta = 1e-11 * (np.abs(tk0) + np.abs(A.to_float(t1) - A.to_float(t0)) + 1e-300)
        lo, hi = A.array(tk0 - delta), A.array(tk0 + delta)
        f_lo, f_hi = f_at(lo), f_at(hi)
        change = hit & ok & ((f_lo > 0) != (f_hi > 0))
        roots = bisect(lo, hi, f_lo > 0, steps=24)    # from 2e-11 of t to 1e-18 of it
        seeds = [(lo[k], hi[k], change[k], roots[k]) for k in range(len(lo))]
        for lo, hi, change, r in march:         # a march crossing the seeds already hold is one crossing
            for s_lo, s_hi, s_change, _ in seeds:
                change = change & ~(s_change & (s_lo < hi) & (s_hi > lo))
            out.append(naive.keep(r, change, A))
        return out + [naive.keep(r, change, A) for _, _, change, r in seeds]


def eval_in(t, p, A):
    """The tree at points p (a 3-tuple of arrays) in arithmetic ``A`` (sqrt by ``A.sqrt``; exp, log,
    sin, cos through float64)."""
    k = t[0]
    if k == "num":
        return A.scalar(t[1])
    if k == "var":
        return p[t[1]]
    if k == "neg":
        return -eval_in(t[1], p, A)
    if k == "pow":
        a = eval_in(t[1], p, A)
        r = A.scalar(1.0)
        for _ in range(abs(t[2])):
            r = r * a
        return 1 / r if t[2] < 0 else r
    if k == "call":
        args = [eval_in(a, p, A) for a in t[2:]]
        name = t[1]
        if name == "sqrt":
            return A.sqrt(args[0])
        if name == "abs":
            return np.where(args[0] < 0, -args[0], args[0])
        if name in ("min", "max"):
            a, b = args
            return np.where((a <= b) if name == "min" else (a >= b), a, b)
        fn = getattr(np, name)
        return A.array(fn(A.to_float(args[0])))
    a, b = eval_in(t[1], p, A), eval_in(t[2], p, A)
    if k == "+":
        return a + b
    if k == "-":
        return a - b
    return a * b if k == "*" else a / b


def scene_implicit_chunk(objects) -> str:
    """The chunk of every implicit expression among ``objects``, standalone or CSG leaves: a frame
    whose exact shadows test implicit surfaces gives its exact occluders' to all its programs
    (:data:`~gpuobjects.primitives.implicit_expr.SET_DEFINE`, gpuobjects/gl/shadows.py)."""
    found = [o for o in objects if isinstance(o, Implicit)]
    found += [leaf for o in objects for leaf in getattr(o, "leaves", ()) if isinstance(leaf, Implicit)]
    return ix.register([o.tree for o in found], [o.f for o in found])


def distinct(leaves):
    """The distinct expression trees of implicit leaves, in order, and their texts."""
    trees, texts = [], []
    for leaf in leaves:
        c = ix.canonical(leaf.tree)
        if c not in [ix.canonical(t) for t in trees]:
            trees.append(leaf.tree)
            texts.append(leaf.f)
    return trees, texts


def implicit_hits(tree, o, d, lo, hi):
    """Every crossing of the object-space lines o + t d with the solid f <= 0 in the box [lo, hi]:
    t (R, 4) sorted, +inf padded, and object-space gradients (R, 4, 3). The GLSL's steps,
    vectorised in lockstep over the rays."""
    n = len(o)
    out_t = np.full((n, 4), np.inf)
    out_g = np.zeros((n, 4, 3))
    count = np.zeros(n, dtype=np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - o) / d
        tb = (hi - o) / d
    parallel = d == 0.0
    inside_slab = (o >= lo) & (o <= hi)
    near = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(ta, tb))
    far = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(ta, tb))
    i0 = np.argmax(near, axis=1)
    i1 = np.argmin(far, axis=1)
    rows = np.arange(n)
    t0, t1 = near[rows, i0], far[rows, i1]
    live = t0 < t1
    e = np.eye(3)
    n0 = np.where((d[rows, i0] > 0.0)[:, None], -e[i0], e[i0])
    n1 = np.where((d[rows, i1] > 0.0)[:, None], e[i1], -e[i1])

    def add(mask, t, g):
        for k in range(4):
            put = mask & (count == k)
            out_t[put, k] = t[put]
            out_g[put, k] = g[put]
        count[mask] = np.minimum(count[mask] + 1, 4)

    def f_at(rows_, t):
        return ix.value(tree, o[rows_] + t[:, None] * d[rows_])

    t0s, t1s = np.where(live, t0, 0.0), np.where(live, t1, 0.0)
    add(live & (f_at(rows, t0s) <= 0.0), t0s, n0)
    eps = (t1s - t0s) * 2.0 ** -DEPTH
    stack = np.zeros((n, DEPTH + 2))
    stack[:, 0] = t1s
    top = np.zeros(n, dtype=np.int64)
    a, c = t0s.copy(), t1s.copy()
    active = live.copy()
    brackets = []                       # (rows, a, c, a is outside) of pieces that cross, in t order per ray
    pending = np.zeros(n, dtype=np.int64)
    for _ in range(STEPS):
        act = np.nonzero(active & (count + pending < 4))[0]
        if len(act) == 0:
            break
        pa = o[act] + a[act, None] * d[act]
        pc = o[act] + c[act, None] * d[act]
        r_lo, r_hi, s_lo, s_hi = ix.interval(tree, np.minimum(pa, pc), np.maximum(pa, pc), d[act])
        may = (r_lo <= 0.0) & (r_hi >= 0.0)
        monotone = (s_lo > 0.0) | (s_hi < 0.0)          # one crossing at most: the ends decide
        deeper = may & ~monotone & (c[act] - a[act] > eps[act]) & (top[act] < DEPTH)
        dr = act[deeper]
        top[dr] += 1
        c[dr] = 0.5 * (a[dr] + c[dr])
        stack[dr, top[dr]] = c[dr]
        leaf = act[may & ~deeper]
        if len(leaf):
            fa = ix.value(tree, o[leaf] + a[leaf, None] * d[leaf])
            fc = ix.value(tree, o[leaf] + c[leaf, None] * d[leaf])
            cross = (fa > 0.0) != (fc > 0.0)
            if cross.any():
                brackets.append((leaf[cross], a[leaf[cross]].copy(), c[leaf[cross]].copy(), fa[cross] > 0.0))
                pending[leaf[cross]] += 1
        done = act[~deeper]
        finished = done[top[done] == 0]
        active[finished] = False
        go = done[top[done] > 0]
        a[go] = c[go]
        top[go] -= 1
        c[go] = stack[go, top[go]]
    # the crossings' brackets, bisected together (to the last bit), then added in the order found
    if brackets:
        rows_all = np.concatenate([br[0] for br in brackets])
        lo_t = np.concatenate([br[1] for br in brackets])
        hi_t = np.concatenate([br[2] for br in brackets])
        lo_out = np.concatenate([br[3] for br in brackets])
        for _ in range(64):
            mid = 0.5 * (lo_t + hi_t)
            if not np.any((mid > lo_t) & (mid < hi_t)):
                break
            same = (f_at(rows_all, mid) > 0.0) == lo_out
            lo_t, hi_t = np.where(same, mid, lo_t), np.where(same, hi_t, mid)
        t_all = 0.5 * (lo_t + hi_t)
        _, g_all = ix.dual(tree, o[rows_all] + t_all[:, None] * d[rows_all])
        at = 0
        for rows_, *_ in brackets:
            k = len(rows_)
            mask = np.zeros(n, dtype=bool)
            mask[rows_] = True
            tt = np.zeros(n)
            gg = np.zeros((n, 3))
            tt[rows_] = t_all[at:at + k]
            gg[rows_] = g_all[at:at + k]
            add(mask, tt, gg)
            at += k
    add(live & (f_at(rows, t1s) <= 0.0), t1s, n1)
    return out_t, out_g


__all__ = ["EXAMPLE_F", "Implicit", "distinct", "eval_in", "implicit_hits"]
