"""GPU Objects and meshes: frozen dataclasses with validation, GPU packing
and a float64 twin of every intersection routine.

Every GPU Object kind implements the protocol of
:class:`~gpuobjects.primitives.base.GpuObject` (scene reading, GPU layout,
twin, mesh levels, distance, the stress catalogue's example, the textbook
formulation); the analytic kinds are registered in
:mod:`gpuobjects.primitives.kinds`, and :data:`KINDS` adds the sphere, cylinder and
ellipsoid sets, molecules and CSG. Meshes (:class:`Mesh`) are the other objects a scene holds.
"""

from __future__ import annotations

from .base import GpuObject, Primitive
from .box import Box
from .capsule import Capsule
from .circle import Circle
from .cone import Cone
from .conic import Conic
from .csg import Csg
from .cylinder import Cylinder
from .cylinders import CylinderSet
from .ellipsoids import EllipsoidSet
from .implicit import Implicit
from .kinds import CSG_KINDS, PRIMITIVES
from .layout import PRIM_VEC4S
from .mesh import Mesh
from .molecule import Molecule
from .parallelepiped import Parallelepiped
from .parallelogram import Parallelogram
from .quadric import Quadric
from .sphere import Sphere
from .spheres import SphereSet
from .superquadric import Superquadric
from .tetrahedron import Tetrahedron
from .torus import Torus
from .triangle import Triangle

KINDS = (*PRIMITIVES, SphereSet, CylinderSet, EllipsoidSet, Molecule, Csg)
"""Every GPU Object kind: the analytic ones, sphere sets and CSG."""
OBJECT_TYPES = {cls.TYPE: cls for cls in (*KINDS, Mesh)}
"""Scene ``type`` -> the class that reads its ``[[object]]`` table."""


def catalogue() -> list[tuple[str, type, str]]:
    """(label, kind, variant) of every shape of the shared catalogue: each kind's
    examples (the tests' shapes and the stress matrix's)."""
    out = []
    for kind in KINDS:
        for variant in kind.EXAMPLES:
            out.append((f"{kind.TYPE} {variant}".strip(), kind, variant))
    return out


__all__ = ["Box", "CSG_KINDS", "Capsule", "Circle", "Cone", "Conic", "Csg", "Cylinder", "CylinderSet", "EllipsoidSet", "GpuObject", "Implicit",
           "KINDS", "Mesh", "Molecule", "OBJECT_TYPES", "PRIMITIVES", "PRIM_VEC4S", "Parallelepiped", "Parallelogram", "Primitive", "Quadric",
           "Sphere", "SphereSet", "Superquadric", "Tetrahedron", "Torus", "Triangle", "catalogue"]
