"""The protocol every GPU Object kind implements, and the base of the analytic ones.

A kind is one class in one module (``gpuobjects/primitives/<type>.py``)
with one GLSL chunk (``shaders/primitives/<type>.glsl``), registered in
:mod:`gpuobjects.primitives.kinds`. :class:`GpuObject` lists what it declares;
every caller (the renderer, the twin, ``compare``, the stress matrix, ``zoom``,
``view``) goes through it, never through a test of the class
(docs/architecture.md, docs/adding-a-primitive.md).

* **Scene**: ``TYPE`` and ``from_fields(fields, context)``.
* **GPU**: ``DRAWN_BY`` (the pass that draws it: ``"primitive"``,
  ``"spheres"``, ``"csg"``); for the primitive pass also ``LAYOUT`` (its
  parameters, :mod:`gpuobjects.primitives.layout`), ``gpu_params(view)`` and
  ``bound_vertices``.
* **Twin** (float64, vectorised over rays): ``first_hit``, ``bounds``; the
  analytic kinds ``hits`` and, when ``closed``, ``contains`` and ``spans``.
* **Mesh path** (``compare``, ``zoom``, ``view``): ``mesh_levels()`` and
  ``mesh_families()`` (:class:`MeshLevels`, each level built when first
  asked for), ``distance(points)`` and, for CSG leaves,
  ``tessellate(segments)`` and ``openscad(segments)`` (the CSG peers).
* **Stress matrix**: ``example(...)``, the kind's shape of the shared catalogue
  (also the tests' shapes); ``perturbed(eye, rng, ulp)``, its float32 rounding;
  ``textbook_crossings(o, d, A)``, the naive formulation in any arithmetic
  (:mod:`gpuobjects.primitives.naive`); ``flat_face()``.

Twin convention: ``hits(origins, dirs)`` returns every crossing of the
surface along the whole line ``origins + t dirs`` (``t`` of any sign),
sorted, padded with +inf, and the outward unit normal at each. For a closed
solid the crossings alternate entry, exit, so consecutive pairs are the
spans CSG combines (:meth:`Primitive.spans`).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..errors import InputError
from .geometry import first_in_range, rotation_matrix

DEFAULT_ROTATION = rotation_matrix([1.0, 2.0, 3.0, 35.0])
"""The catalogue's fixed turn (35 degrees about (1, 2, 3)): no face or axis of an example lies
along a world axis (the stress matrix's shapes)."""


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


def located(exc: InputError, f) -> InputError:
    """``exc`` with the file and object of the Fields ``f`` it arose from."""
    return exc.located(file=f.file, where=f.where)


class Placement:
    """Where a catalogue example stands: ``point(p)`` and ``vector(v)`` map the kind's
    unit-size local coordinates by ``offset + scale * rotation``."""

    def __init__(self, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None):
        self.scale = float(scale)
        self.offset = np.asarray(offset, dtype=np.float64).reshape(3)
        self.rotation = DEFAULT_ROTATION if rotation is None else np.asarray(rotation, dtype=np.float64)

    def point(self, p) -> np.ndarray:
        return self.offset + self.scale * self.rotation @ np.asarray(p, dtype=np.float64)

    def vector(self, v) -> np.ndarray:
        return self.scale * self.rotation @ np.asarray(v, dtype=np.float64)

    def direction(self, v) -> np.ndarray:
        return self.rotation @ np.asarray(v, dtype=np.float64)


def perturb(obj, eye, rng, ulp, points=(), lengths=()):
    """``obj`` with its parameters moved by one float32 rounding each, as the GPU
    receives them: each named point by ``ulp`` of its distance from the eye per
    component, each named length or vector by ``ulp`` of itself (random signs)."""
    changes = {}
    for name in points:
        p = np.asarray(getattr(obj, name), dtype=np.float64)
        dist = np.linalg.norm(p - eye, axis=-1, keepdims=True)
        changes[name] = p + ulp * dist * rng.choice([-1.0, 1.0], p.shape)
    for name in lengths:
        value = getattr(obj, name)
        v = np.asarray(value, dtype=np.float64)
        moved = v * (1.0 + ulp * rng.choice([-1.0, 1.0], v.shape))
        changes[name] = float(moved) if np.ndim(value) == 0 else moved
    return replace(obj, **changes)


def scad_matrix(m3, t) -> str:
    """An OpenSCAD ``multmatrix`` argument: the 3 x 3 ``m3`` and translation ``t``."""
    rows = [[*m3[i], t[i]] for i in range(3)] + [[0, 0, 0, 1]]
    return "[" + ", ".join("[" + ", ".join(f"{v:.9g}" for v in r) + "]" for r in rows) + "]"


def distance_to_triangles(points, triangles) -> np.ndarray:
    """Exact distance from points (N, 3) to the nearest of ``triangles`` (T, 3, 3): a flat-faced
    surface's distance (trimesh's closest point on each triangle)."""
    import trimesh

    p = np.asarray(points, dtype=np.float64)
    tri = np.broadcast_to(triangles, (len(p), *np.shape(triangles))).reshape(-1, 3, 3)
    rep = np.repeat(p, len(triangles), axis=0)
    closest = trimesh.triangles.closest_point(tri, rep)
    return np.linalg.norm(closest - rep, axis=1).reshape(len(p), -1).min(axis=1)


def distance_by_hits(obj, points) -> np.ndarray:
    """Distance to the surface from points near it: the nearest crossing of six
    axis lines through each point (an upper bound, tight near the surface)."""
    p = np.asarray(points, dtype=np.float64)
    best = np.full(len(p), np.inf)
    for axis in np.vstack([np.eye(3), -np.eye(3)]):
        d = np.broadcast_to(axis, p.shape).copy()
        t, _ = obj.hits(p, d)
        t = np.where(t >= 0.0, t, np.inf)
        best = np.minimum(best, t.min(axis=1))
    return best


class MeshLevel:
    """One mesh level: its ``name`` and its trimesh, ``build()`` called the first time
    :attr:`mesh` is read and kept by this level (so by the :class:`MeshLevels` holding it, not by
    the object). ``faces``, where given, says its triangle count without building it (a
    callable, which may build a cheaper level); the built mesh is checked against it."""

    def __init__(self, name: str, build, faces=None):
        self.name, self._build, self._faces = name, build, faces

    @functools.cached_property
    def mesh(self):
        mesh = self._build()
        if self._faces is not None and len(mesh.faces) != self._faces():
            raise RuntimeError(f"mesh level {self.name!r} has {len(mesh.faces)} triangles, "
                               f"not the {self._faces()} it declared")
        return mesh

    @property
    def faces(self) -> int:
        """Its triangle count: declared, or counted on the mesh (building it)."""
        if self._faces is not None and "mesh" not in self.__dict__:
            return self._faces()
        return len(self.mesh.faces)

    def __repr__(self):
        return f"MeshLevel({self.name!r}, built={'mesh' in self.__dict__})"


class MeshLevels(Sequence):
    """A kind's mesh levels: a sequence of ``(name, trimesh.Trimesh)`` pairs, coarse to fine
    (triangle counts non-decreasing), whose length is known at once and whose levels are each
    built when first indexed (:class:`MeshLevel`), then kept as long as the sequence is:
    ``mesh_levels()`` makes a new one a call, so a caller that asks for coarse levels builds no
    fine one, and no mesh outlives the caller's hold on the sequence.

    ``MeshLevels(levels)`` is one family, in the order given (``(name, build)`` pairs or
    :class:`MeshLevel`); :meth:`merged` interleaves several by triangle count. A slice is a list
    of pairs. :meth:`until` and :meth:`up_to` take the coarse-to-fine order's leave to stop
    early (``pick_levels``)."""

    def __init__(self, levels=()):
        self._families = [[lv if isinstance(lv, MeshLevel) else MeshLevel(*lv) for lv in levels]]
        self._order: list[MeshLevel] = []

    @classmethod
    def merged(cls, *families) -> "MeshLevels":
        """Several families, each coarse to fine, interleaved by triangle count, a tie going to
        the family given first: what a stable sort of their concatenation by triangle count
        gives, knowing each level's count only when the merge reaches it (declare ``faces``
        where that is cheaper than building)."""
        out = cls()
        out._families = [[lv if isinstance(lv, MeshLevel) else MeshLevel(*lv) for lv in fam] for fam in families]
        return out

    def __len__(self) -> int:
        return len(self._order) + sum(len(f) for f in self._families)

    def _level(self, i: int) -> MeshLevel:
        while len(self._order) <= i:
            heads = [k for k, fam in enumerate(self._families) if fam]
            k = heads[0] if len(heads) == 1 else min(heads, key=lambda k: (self._families[k][0].faces, k))
            self._order.append(self._families[k].pop(0))
        return self._order[i]

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        n = len(self)
        i = index + n if index < 0 else index
        if not 0 <= i < n:
            raise IndexError(f"mesh level {index} of {n}")
        level = self._level(i)
        return level.name, level.mesh

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def until(self, triangles: int) -> list:
        """The levels, coarse to fine, through the first with at least ``triangles`` triangles (all
        of them if none has): every level after it has as many or more, so this holds the level
        nearest any count up to ``triangles``. The ones after it are not built. (A level that
        comes out empty, as a needle's finest do, is never the nearest to a count.)"""
        out = []
        for i in range(len(self)):
            out.append(self[i])
            if self._level(i).faces >= triangles:
                break
        return out

    def up_to(self, max_triangles: int | None) -> list:
        """The levels of at most ``max_triangles`` triangles (all where None), building one more
        at most: those past the first over it are taken to be over it too, unbuilt."""
        if max_triangles is None:
            return list(self)
        return [(name, mesh) for name, mesh in self.until(max_triangles + 1) if len(mesh.faces) <= max_triangles]

    def __repr__(self):
        built = sum("mesh" in lv.__dict__ for lv in self._order + [lv for fam in self._families for lv in fam])
        return f"MeshLevels({len(self)} levels, {built} built)"


class GpuObject:
    """The protocol of a GPU Object kind (see the module). The defaults here are
    what a kind may leave out; a method that raises ``NotImplementedError``
    here must be given by every kind (``tests/test_protocol.py`` checks)."""

    TYPE = ""
    GPU_OBJECT = True
    DRAWN_BY = ""
    CSG_LEAF = False
    """A closed instance may be a CSG leaf (its chunk gives ``hits_<name>``, every crossing;
    the generated ``<generated/casts/<name>.glsl>`` casts ``intersect_<name>`` and
    ``spans_<name>`` over it, gpuobjects/primitives/generated.py)."""
    OWN_INTERSECT = False
    """A CSG leaf kind's chunk writes its own ``intersect_<name>``, a first hit that costs less
    than sorting every crossing (the sphere's), instead of the generated one over ``hits_<name>``.
    A kind that is no CSG leaf (the flat ones) always writes it."""
    OWN_SHADOW_TEST = False
    """Exact shadow rays test it by its chunk's ``occludes_<name>`` (same signature as
    ``intersect_<name>``, any crossing in range will do), not by ``intersect_<name>``
    (generated/occluders.glsl)."""
    EXAMPLES: tuple[str, ...] = ("",)
    """The variants :meth:`example` builds, the first the default."""
    DEGENERATE: str | None = None
    """What the near-degenerate example is (the stress matrix's 'degenerate' cell), or None."""
    MESH_LEVELS = True
    """Whether ``compare`` tessellates it (sets are left out)."""
    DECIMATION = True
    """Whether ``compare`` derives a decimated family from its densest level."""
    FLOAT32_LIMITED: dict[str, str | None] = {}
    """Stress-matrix extremes where float32 storage itself cannot meet the targets, with the
    reason (None: the extreme's usual one, compare/stress_checks.py)."""
    closed = False

    # -- scene ----------------------------------------------------------------------
    @classmethod
    def from_fields(cls, f, context):
        raise NotImplementedError(f"{cls.__name__} does not read scene tables")

    @property
    def surface_material(self):
        """The material its mesh levels are drawn with."""
        return self.material

    # -- the twin ---------------------------------------------------------------------
    def bounds(self):
        raise NotImplementedError(f"{type(self).__name__} has no bounds")

    def first_hit(self, origins, dirs, t_min, t_max):
        raise NotImplementedError(f"{type(self).__name__} has no twin")

    def surface_index(self, origins, dirs, t_min, t_max) -> np.ndarray:
        """Which of its surfaces each ray sees first (a set: the sphere), 0 for a single surface."""
        return np.zeros(len(origins), dtype=np.int64)

    def contains(self, points):
        raise TypeError(f"{self.TYPE} is not a solid")

    def instance_spheres(self):
        """For a set: a bounding sphere per instance, (centres (N, 3), radii (N,)) float64, and
        ``subset(keep)`` gives the set of those ``keep`` selects (culling on the CPU); None, the
        default: one object."""
        return None

    def instance_albedo(self, origins, dirs, t_min, t_max):
        """(R, 3) the albedo of what each ray (each a hit) meets first, for sets with per-instance
        colours (:mod:`gpuobjects.colors`); None, the default: the material's colour everywhere."""
        return None

    def first_surface(self, origins, dirs, t_min, t_max):
        """``hits(o, d, rows)``: the crossings of the surface each ray meets first (refraction's
        way out, :func:`gpuobjects.shading.interior_exit`): the one surface here, for a set the
        sphere each ray hits (``rows`` index the rays given here)."""
        def hits(o, d, _rows):
            return self.hits(o, d)
        return hits

    # -- the mesh path -------------------------------------------------------------------
    def mesh_levels(self) -> MeshLevels:
        """(name, trimesh.Trimesh) coarse to fine, outward normals: the subdivision family, a new
        :class:`MeshLevels` each call, each level built when first indexed."""
        raise NotImplementedError(f"no mesh levels for {self.TYPE}")

    def mesh_families(self) -> dict:
        """Further families of levels beside the subdivision one, by name, each a
        :class:`MeshLevels` (default none)."""
        return {}

    def distance(self, points) -> np.ndarray:
        """(N,) unsigned distance from points to the surface (mesh levels' geometric error)."""
        raise NotImplementedError(f"no distance to {self.TYPE}")

    def tessellate(self, segments: int = 64):
        """One closed, outward-oriented trimesh of ``segments`` facets around a circle
        (CSG leaves: the mesh path's booleans)."""
        raise NotImplementedError(f"no tessellation of {self.TYPE}")

    def openscad(self, segments: int) -> str:
        """The OpenSCAD statement drawing it (the CSG peers benchmark)."""
        raise NotImplementedError(f"OpenSCAD has no {self.TYPE} like this one")

    # -- the stress matrix ------------------------------------------------------------------
    @classmethod
    def example(cls, variant: str = "", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate: bool = False, material=None):
        """The kind's shape in the catalogue: about 2 ``scale`` across, turned by
        ``rotation`` (default :data:`DEFAULT_ROTATION`) about ``offset``, its
        proportions scaled by ``jitter`` (3,) (the tests draw it at random), or its
        near-degenerate form (:attr:`DEGENERATE`)."""
        raise NotImplementedError(f"{cls.__name__} has no example")

    def perturbed(self, eye, rng, ulp):
        """This object with each parameter moved by one float32 rounding (:func:`perturb`)."""
        raise NotImplementedError(f"{self.TYPE} has no float32 rounding model")

    def textbook_crossings(self, o, d, A) -> list:
        """Every crossing along the lines by the naive formulas, in arithmetic ``A``
        (list of (R,) arrays, +inf where none)."""
        raise NotImplementedError(f"no textbook formulation of {self.TYPE}")

    def textbook_first_hit(self, o, d, t_min, t_max, A):
        """The nearest textbook crossing in [t_min, t_max] (in ``A``, +inf on a miss)."""
        from .naive import first_in_range as naive_first

        return naive_first(self.textbook_crossings(o, d, A), t_min, t_max, A)

    def flat_face(self):
        """(a point inside a flat face, its outward unit normal) for flat kinds and
        polytopes (the stress matrix grazes it), None for curved ones."""
        return None

    def interior_point(self):
        """A point inside the solid to stand the eye in (the stress matrix's 'inside' cell), or
        None to have one found by sampling ``contains``."""
        return None

    def curvature_radius(self) -> float | None:
        """About the smallest radius of curvature of the surface, None where it is flat (a
        polytope, a planar kind): how grazing the rays a pixel from its silhouette meet it,
        which scales float32's depth error there (:func:`gpuobjects.precision.rounding_depth`).
        By default half the bounds' smallest side."""
        if self.flat_face() is not None:
            return None
        lo, hi = self.bounds()
        return 0.5 * float(np.min(np.asarray(hi) - lo))

    def degenerate_focus(self):
        """(point, zoom) the stress matrix's degenerate cell zooms into, or None (the framed view)."""
        return None


class Primitive(GpuObject):
    """An analytic GPU Object drawn by the generic primitive pass.

    Subclasses are frozen dataclasses with ``material`` and ``name`` fields and
    give ``LAYOUT``, ``hits``, ``gpu_params``, ``bounds`` and ``bound_vertices``
    (vertices of its bounding area, drawn as triangles)."""

    DRAWN_BY = "primitive"
    LAYOUT = None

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
        name = self.LAYOUT.name
        defines = {"PRIM_TYPE": self.LAYOUT.struct, "PRIM_UNPACK": f"unpack_{name}",
                   "PRIM_INTERSECT": f"intersect_{name}", "PRIM_BOUND": f"{name}_bound_vertex"}
        if self.closed:
            defines["PRIM_SPANS"] = f"spans_{name}"
            defines["PRIM_HITS"] = f"hits_{name}"
        return defines

    @property
    def shader_chunk(self) -> str:
        return f"primitives/{self.LAYOUT.name}.glsl"

    @classmethod
    def csg_chunk(cls, leaves) -> str:
        """The chunk a CSG program includes for its ``leaves`` of this kind (the kind's own; a
        kind whose chunk is generated per object, the implicit surface, names its leaves')."""
        return f"primitives/{cls.LAYOUT.name}.glsl"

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

    def distance(self, points) -> np.ndarray:
        return distance_by_hits(self, points)


__all__ = ["DEFAULT_ROTATION", "GpuObject", "MeshLevel", "MeshLevels", "Placement", "Primitive", "ViewTransform",
           "distance_by_hits", "distance_to_triangles", "located", "perturb", "scad_matrix"]
