"""The registry of analytic GPU Object kinds: one line per kind.

A kind is one module (``gpuobjects/primitives/<type>.py``, the protocol of
:class:`~gpuobjects.primitives.base.GpuObject`) and one chunk
(``shaders/primitives/<type>.glsl``); adding one is adding it here
(docs/adding-a-primitive.md). The order is CSG's: a CSG object's leaves are
sorted by it, one shader loop per kind present, and a leaf's type id in its
row is its place here plus one.
"""

from __future__ import annotations

from .box import Box
from .capsule import Capsule
from .circle import Circle
from .cone import Cone
from .conic import Conic
from .cylinder import Cylinder
from .parallelepiped import Parallelepiped
from .parallelogram import Parallelogram
from .quadric import Quadric
from .sphere import Sphere
from .spheres import SphereSet
from .cylinders import CylinderSet
from .ellipsoids import EllipsoidSet
from .molecule import Molecule
from .superquadric import Superquadric
from .tetrahedron import Tetrahedron
from .torus import Torus
from .implicit import Implicit
from .triangle import Triangle
from .layout import PRIM_VEC4S

PRIMITIVES = (Sphere, Quadric, Cylinder, Cone, Box, Parallelepiped, Tetrahedron, Circle, Conic, Triangle,
              Parallelogram, Capsule, Torus, Implicit, Superquadric)
"""Every analytic kind, in CSG order."""

CSG_KINDS = tuple(kind for kind in PRIMITIVES if kind.CSG_LEAF)
"""The kinds a CSG object may hold as leaves (closed instances of them)."""

MAX_EXACT_OCCLUDERS = 64
"""Analytic GPU Objects a light's exact shadow rays test (a uniform array of 64 x
``PRIM_VEC4S`` vec4 in the fragment stage: 768 of the 1024 vectors GL 4.x guarantees);
beyond it the light's shadows are cast by a map of every object, with a warning
(docs/shadows.md)."""
MAX_EXACT_OCCLUDER_ROWS = MAX_EXACT_OCCLUDERS * PRIM_VEC4S
"""The vec4 rows of fragment uniforms a light's exact occluders may take together: a primitive
``PRIM_VEC4S``, a CSG object its :meth:`~gpuobjects.primitives.csg.Csg.occluder_row_count`
(5 + 13 a leaf + its codes / 4)."""


def _is_csg(o) -> bool:
    return getattr(type(o), "TYPE", None) == "csg"


def _exact_csg(o) -> bool:
    """A CSG object without implicit leaves: an implicit leaf's caster, inlined into every
    program's shadow rays beside the implicit occluders' own, took llvmpipe over two minutes to
    compile a test's first frame (docs/shadows.md)."""
    return _is_csg(o) and all(leaf.TYPE != "implicit" for leaf in o.leaves)


SETS = (SphereSet, CylinderSet, EllipsoidSet, Molecule)
"""The kinds exact shadows test through the sets' grid (:func:`set_occluders`)."""


def exact_occluders(objects) -> list:
    """The objects exact shadow rays test themselves, each in rows of uniforms: instances of the
    analytic kinds (:data:`PRIMITIVES`, the single sphere and the implicit surface among them)
    and CSG objects without implicit leaves (gpuobjects/gl/shadows.py). Sets and molecules are
    tested through a grid of their members instead (:func:`set_occluders`); the others (meshes,
    CSG objects with an implicit leaf) cast through a map."""
    return [o for o in objects if type(o) in PRIMITIVES or _exact_csg(o)]


def set_occluders(objects) -> list:
    """The sets (of spheres, cylinders, ellipsoids) and molecules exact shadow rays test
    themselves, member by member, through one grid of their members in storage buffers
    (gpuobjects/gl/set_occluders.py): no rows of uniforms, no limit but the context's storage
    blocks."""
    return [o for o in objects if type(o) in SETS]


def occluder_rows(objects) -> int:
    """The rows ``objects``' exact occluders take (:data:`MAX_EXACT_OCCLUDER_ROWS`)."""
    return sum(o.occluder_row_count() if _is_csg(o) else PRIM_VEC4S for o in exact_occluders(objects))


def exact_fallback(objects) -> bool:
    """Whether an exact light falls back to a map of everything (its occluders' rows beyond
    :data:`MAX_EXACT_OCCLUDER_ROWS`)."""
    return occluder_rows(objects) > MAX_EXACT_OCCLUDER_ROWS

__all__ = ["CSG_KINDS", "MAX_EXACT_OCCLUDERS", "MAX_EXACT_OCCLUDER_ROWS", "PRIMITIVES", "exact_fallback",
           "exact_occluders", "occluder_rows", "SETS", "set_occluders"]
