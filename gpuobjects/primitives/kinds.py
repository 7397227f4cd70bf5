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
from .superquadric import Superquadric
from .tetrahedron import Tetrahedron
from .torus import Torus
from .implicit import Implicit
from .triangle import Triangle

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


def exact_occluders(objects) -> list:
    """The objects exact shadow rays test themselves: instances of the analytic kinds
    (:data:`PRIMITIVES`, the single sphere and the implicit surface among them:
    gpuobjects/gl/shadows.py); the others (meshes, CSG, sets) cast through a map."""
    return [o for o in objects if type(o) in PRIMITIVES]


def exact_fallback(objects) -> bool:
    """Whether an exact light falls back to a map of everything (too many occluders)."""
    return len(exact_occluders(objects)) > MAX_EXACT_OCCLUDERS

__all__ = ["CSG_KINDS", "MAX_EXACT_OCCLUDERS", "PRIMITIVES", "exact_fallback", "exact_occluders"]
