"""What the convex polytopes share (box, parallelepiped, tetrahedron: closed solids).

A line crosses a convex polytope in one span: the latest entry through a
face plane and the earliest exit (slabs for box and parallelepiped, after
Majercik et al. 2018 and pbrt; four half-spaces for a tetrahedron). Their
bounding area is their own back faces, rasterised with the near plane as a
clip distance: the back faces cover exactly the pixels whose ray leaves the
solid beyond the near plane, one fragment per covered pixel, and still cover
the screen when the camera is inside.
"""

from __future__ import annotations

import numpy as np

from .base import ViewTransform
from .geometry import sort_hits

CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
"""The unit cube's corners, (8, 3)."""


def span_hits(lo, hi, n_lo, n_hi):
    """The one span's entry and exit as sorted ``hits`` (t (R, 2), normals (R, 2, 3))."""
    return sort_hits(np.stack([lo, hi], axis=1), np.stack([n_lo, n_hi], axis=1))


def slab_offsets(view: ViewTransform, center, normals, widths) -> dict:
    """The slots ``ref``, ``lo``, ``hi``: slab i holds ``lo_i <= n_i . (x - ref) <= hi_i``
    in view space, offsets formed in float64 relative to the view's reference point."""
    c = view.point(center) - view.reference()
    lo, hi = [], []
    for n, w in zip(normals, widths):
        m = view.vector(n) @ c
        lo.append(m - w)
        hi.append(m + w)
    return dict(ref=view.reference(), lo=lo, hi=hi)


def slab_planes(center, normals, widths):
    """The six planes ``(n, point, offset)`` of three slabs about ``center`` (the textbook form)."""
    return [(s * n, center, w) for s in (1.0, -1.0) for n, w in zip(normals, widths)]


__all__ = ["CORNERS", "slab_offsets", "slab_planes", "span_hits"]
