"""GPU Objects and meshes: frozen dataclasses with validation, GPU packing
and a float64 twin of every intersection routine.

Each object type registers the class that parses its ``[[object]]`` table.
A class provides:

* ``TYPE`` (the scene ``type`` string) and ``from_fields(fields, context)``;
* ``first_hit(origins, dirs, t_min, t_max) -> (t, normal, geometric)``:
  the float64 twin, vectorised over rays (R, 3); ``t`` is (R,) with +inf for
  a miss, ``normal`` (R, 3) the outward unit shading normal at the hit and
  ``geometric`` (R, 3) the normal that decides which side is seen;
* ``bounds() -> (lo, hi)``: world-space axis-aligned bounds, float64.

The analytic primitives (:class:`~gpuobjects.primitives.base.Primitive`)
also give ``hits`` (every crossing along the line) and, when closed,
``spans`` (entry/exit pairs for CSG).
"""

from __future__ import annotations

from .axial import Cone, Cylinder
from .base import PRIM_VEC4S, Primitive
from .conic import Conic
from .csg import Csg
from .mesh import Mesh
from .planar import Circle, Parallelogram, Triangle
from .polytope import Box, Parallelepiped, Tetrahedron
from .quadric import Quadric
from .sphere import Sphere, SphereSet

PRIMITIVES = (Circle, Conic, Triangle, Parallelogram, Quadric, Cylinder, Cone, Box, Parallelepiped, Tetrahedron)
OBJECT_TYPES = {cls.TYPE: cls for cls in (Sphere, SphereSet, Mesh, *PRIMITIVES, Csg)}

__all__ = ["Box", "Circle", "Cone", "Conic", "Csg", "Cylinder", "Mesh", "OBJECT_TYPES", "PRIMITIVES", "PRIM_VEC4S",
           "Parallelepiped", "Parallelogram", "Primitive", "Quadric", "Sphere", "SphereSet", "Tetrahedron",
           "Triangle"]
