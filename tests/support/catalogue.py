"""The catalogue of shapes at random poses: every kind's own ``example``
(:func:`gpuobjects.primitives.catalogue`, the stress matrix's shapes too),
turned by a random rotation, its proportions jittered, scaled and moved.

``make(label, rng, scale, offset)`` builds the shape a label names; the
labels of the analytic kinds drawn by the generic primitive pass are
:data:`LABELS`, split into :data:`PLANAR` (open, flat), :data:`CLOSED`
(solids) and :data:`CONVEX`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from gpuobjects import Camera, Mesh
from gpuobjects.primitives import catalogue

from .scenes import GREY, RED

ENTRIES = {label: (kind, variant) for label, kind, variant in catalogue()}
"""Every catalogue label -> (kind, variant)."""


def make(label, rng, scale=1.0, offset=(0.0, 0.0, 0.0)):
    """The shape ``label`` names, turned by a random rotation, its proportions jittered by
    0.8 to 1.2, scaled by ``scale`` and moved to ``offset`` (the draws in that order)."""
    kind, variant = ENTRIES[label]
    rotation = Rotation.random(random_state=rng).as_matrix()
    jitter = rng.uniform(0.8, 1.2, 3)
    return kind.example(variant, scale=scale, offset=offset, rotation=rotation, jitter=jitter, material=RED)


def _example(label):
    kind, variant = ENTRIES[label]
    return kind.example(variant)


_SEEDED = ("circle", "triangle", "parallelogram", "conic ellipse", "conic parabola", "conic hyperbola",
           "quadric ellipsoid", "quadric hyperboloid", "cylinder", "cone", "cone apex", "box", "parallelepiped",
           "tetrahedron", "quadric open hyperboloid", "cylinder open")
"""The labels in the order the tests' seeds were drawn for (a test seeds its random poses by a
label's place here); labels of new kinds follow, in the registry's order."""
LABELS = tuple(label for label in _SEEDED if label in ENTRIES) + tuple(
    label for label in ENTRIES if ENTRIES[label][0].DRAWN_BY == "primitive" and label not in _SEEDED)
"""The analytic kinds the generic primitive pass draws, each variant."""
PLANAR = tuple(label for label in LABELS if _example(label).flat_face() is not None and not _example(label).closed)
CLOSED = tuple(label for label in LABELS if _example(label).closed)
CONVEX = tuple(label for label in CLOSED if label not in ("quadric hyperboloid", "torus"))
"""The closed ones whose solid is convex, a line crossing it in one span (all but the hyperboloid
of one sheet, whose waist a line can cross twice, and the torus, whose hole a line crosses)."""


def facing(obj):
    """A flat, open shape's unit normal (its cameras look at its face), else None."""
    face = obj.flat_face()
    return None if face is None or obj.closed else face[1]


def tilted_plane(rng, scale, offset, size=2.0) -> Mesh:
    """A square mesh of half side ``size * scale`` through ``offset``, randomly tilted."""
    rot = Rotation.random(random_state=rng).as_matrix()
    corners = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64) * size
    v = np.asarray(offset) + scale * corners @ rot.T
    n = np.tile(rot @ [0.0, 1.0, 0.0], (4, 1))
    return Mesh(v, [[0, 2, 1], [0, 3, 2]], n, np.eye(4), GREY, "plane")


def camera_for(rng, scale, offset, projection, resolution=(64, 48), facing=None) -> Camera:
    """A camera about four sizes away looking at ``offset`` from a random side
    (within about 50 degrees of the unit vector ``facing`` when given: planar shapes)."""
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    if facing is not None:
        d = np.sign(rng.uniform(-1, 1)) * np.asarray(facing) + 0.8 * d
        d /= np.linalg.norm(d)
    up = np.cross(d, rng.normal(size=3))
    return Camera(eye=np.asarray(offset) + 4.0 * scale * d, target=np.asarray(offset) + 0.1 * scale * rng.normal(size=3),
                  up=up, projection=projection, fov_y=42.0, view_height=3.6 * scale, near=0.05 * scale,
                  far=50.0 * scale, resolution=resolution)


__all__ = ["CLOSED", "CONVEX", "ENTRIES", "LABELS", "PLANAR", "camera_for", "facing", "make", "tilted_plane"]
