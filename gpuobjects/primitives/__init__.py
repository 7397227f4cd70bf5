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
"""

from __future__ import annotations

from .mesh import Mesh
from .sphere import Sphere, SphereSet

OBJECT_TYPES = {cls.TYPE: cls for cls in (Sphere, SphereSet, Mesh)}

__all__ = ["Mesh", "OBJECT_TYPES", "Sphere", "SphereSet"]
