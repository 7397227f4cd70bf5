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
from .tetrahedron import Tetrahedron
from .torus import Torus
from .implicit import Implicit
from .triangle import Triangle

PRIMITIVES = (Sphere, Quadric, Cylinder, Cone, Box, Parallelepiped, Tetrahedron, Circle, Conic, Triangle,
              Parallelogram, Capsule, Torus, Implicit)
"""Every analytic kind, in CSG order."""

CSG_KINDS = tuple(kind for kind in PRIMITIVES if kind.CSG_LEAF)
"""The kinds a CSG object may hold as leaves (closed instances of them)."""

__all__ = ["CSG_KINDS", "PRIMITIVES"]
