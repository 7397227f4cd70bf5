"""The numerical stress matrix: every primitive at the extremes, measured.

One *cell* is a primitive kind placed at one extreme (tiny, huge, far,
offset, near/far, grazing, camera inside or on it, cut by the near plane,
orthographic and huge, near-degenerate). For each cell:

* the robust renderer (the GL passes) against the float64 twin, per pixel:
  max relative depth error away from edges, coverage mismatches off the
  1e-3 px band around edges (a wider 1/256 px band where a rasterised mesh
  edge is involved), NaN or inf pixels;
* the naive float32 formulation (:mod:`gpuobjects.compare.textbook`:
  ``b^2 - 4ac`` in world coordinates) against the same twin, the same way;
* the twin against mpmath at 40 digits on sampled rays (the oracle's own
  error, relative in t, and how many samples disagree on hit or miss).

``python -m gpuobjects.compare.stress -o docs/stress`` writes
``results.csv``, ``results.json`` and ``stress.md`` (the README links the
table). The test suite runs a subset of cells against the same targets.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.spatial.transform import Rotation

from gpuobjects import Camera, Material, Mesh
from gpuobjects.lighting import Light
from gpuobjects.primitives import (Box, Circle, Cone, Conic, Csg, Cylinder, Parallelepiped, Parallelogram, Quadric,
                                   Sphere, SphereSet, Tetrahedron, Triangle)
from gpuobjects.primitives.csg import parse_tree
from gpuobjects.reference import render_reference, unstable_pixels
from gpuobjects.scene import Scene

from . import textbook
from ..outputs import atomic_write
from .sweep import silhouette_point, zoomed

KINDS = ("sphere", "spheres", "quadric", "cylinder", "cone", "box", "parallelepiped", "tetrahedron",
         "triangle", "parallelogram", "circle", "conic", "csg")
PLANAR = ("triangle", "parallelogram", "circle", "conic")
CURVED = ("sphere", "spheres", "quadric", "cylinder", "cone", "csg")

EXTREMES = {
    "reference": "size 1 at distance 3.2 sizes, near/far 1e3",
    "size 1e-6": "everything scaled by 1e-6 (camera too)",
    "size 1e6": "everything scaled by 1e6",
    "distance 1e6": "distance / size = 1e6, view narrowed to frame it",
    "offset 1e7": "scene 1e7 from the world origin",
    "near/far 1e7": "near 1e-3, far 1e4, a mesh plane through the object",
    "near/far 1e7 far": "near 0.1, far 1e6, object and mesh plane 3e5 away",
    "grazing": "rays within 4e-6 rad of tangent (curved: 1e5x zoom into the silhouette; "
               "flat: the plane or a face seen 2e-6 rad above it)",
    "inside": "the eye inside the solid, 90 deg view, near 1e-3 sizes",
    "on surface": "the eye on the surface, looking along it, near 1e-4 sizes",
    "near plane": "the near plane through the object's centre",
    "ortho huge": "orthographic, view height 3e6, near/far 1e7",
    "ortho near/far 1e7": "orthographic, near 1e-3, far 1e4, a mesh plane through the object",
    "degenerate": "near-degenerate shape (see the cell's note)",
}

DEGENERATE = {
    "quadric": "ellipsoid with axis ratio 1e6 (1 : 1 : 1e-6)",
    "cylinder": "radius / length = 1e-6, zoomed to the needle",
    "cone": "apex in view, 10x zoom on it",
    "box": "a sheet, thickness / width = 1.4e-6",
    "parallelepiped": "thickness / width = 1e-6",
    "tetrahedron": "a sliver: height / base = 1e-6",
    "triangle": "a sliver: height / base = 1e-6, zoomed to it",
    "parallelogram": "a sliver: height / width = 1e-6, zoomed to it",
    "conic": "ellipse with axis ratio 1e6, zoomed to it",
    "csg": "box minus a box whose face lies 1e-6 inside the first one's",
}

RED = Material("red", (0.9, 0.2, 0.15), 0.5, 40.0)
BLUE = Material("blue", (0.2, 0.3, 0.85), 0.5, 60.0)
GREY = Material("grey", (0.5, 0.5, 0.55), 0.1, 8.0)
LIGHTS = (Light("ambient", intensity=0.1), Light("directional", vector=(-0.4, -1.0, -0.5)),
          Light("point", intensity=0.5, vector=(2.0, 3.0, 4.0)))
ROTATION = Rotation.from_rotvec(np.radians(35.0) * np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)).as_matrix()
VIEW = np.array([0.45, 0.55, 1.0]) / np.linalg.norm([0.45, 0.55, 1.0])

TARGETS = {"depth_rel": 1e-6, "coverage": 0, "nonfinite": 0}
_GRAZING = ("rays within 4e-6 rad of the tangent: the hit's t is ill-conditioned there, and the "
            "float32 rounding of the object's position alone moves it by the floor")
_ON_SURFACE = ("the eye on the surface: hits near the horizon lie at t ~ 2 r sin(angle), and the eye's "
               "float32 distance to the surface (2^-24 of the size) moves them by that over sin(angle)")
_SLIVER = ("a 1e-6-wide sliver at 2.5e5x zoom: float32 vertices (2^-24 of their distance) move its "
           "long edges by percents of its width")
FLOAT32_LIMITED = {
    **{(k, "grazing"): _GRAZING for k in CURVED},
    **{(k, "on surface"): _ON_SURFACE for k in CURVED},
    **{(k, "degenerate"): _SLIVER for k in ("triangle", "parallelogram", "conic")},
    ("csg", "inside"): "the eye inside the classic, its hits 1e-3 sizes away near the cylinders' seams: "
                       "as 'on surface'",
    ("spheres", "inside"): "the eye inside one sphere of an overlapping set, its neighbours cutting the wall "
                           "seen from within at grazing angles near the seams (1.4e-6 at 256 x 256)",
}
"""Cells where float32 storage itself cannot meet a target, with the reason: they are held
to :data:`FLOOR_FACTOR` times :func:`float32_floor` instead (README, docs/stress/stress.md)."""


def oracle_tolerance(kind: str, extreme: str) -> float:
    """How far (relative t) the float64 twin may be from mpmath in a cell: 1e-9, and 1e-8 for
    the near-degenerate shapes, whose 1e6 axis ratio multiplies float64's rounding near a rim."""
    return 1e-8 if extreme == "degenerate" else 1e-9


FLOOR_FACTOR = 3
"""A cell that misses a target is *at the float32 floor* when its errors are within this
factor of :func:`float32_floor`'s (the floor models one rounding per parameter; the GPU
rounds a few times more on the way)."""


# -- shapes ---------------------------------------------------------------------------
def shape(kind: str, scale: float = 1.0, offset=(0.0, 0.0, 0.0), degenerate: bool = False):
    """The kind's shape of size ~``scale`` (about 2 ``scale`` across), turned by a
    fixed rotation and centred near ``offset``."""
    offset = np.asarray(offset, dtype=np.float64)

    def pt(p):
        return offset + scale * ROTATION @ np.asarray(p, dtype=np.float64)

    def vec(v):
        return scale * ROTATION @ np.asarray(v, dtype=np.float64)

    if kind == "sphere":
        return Sphere.make(pt([0, 0, 0]), scale, RED)
    if kind == "spheres":
        a = np.linspace(0.0, 4.0 * np.pi, 40)
        local = np.stack([0.8 * np.cos(a), np.linspace(-0.9, 0.9, 40), 0.8 * np.sin(a)], axis=1)
        return SphereSet(np.array([pt(p) for p in local]), np.full(40, 0.18 * scale), RED)
    if kind == "quadric":
        axes = [1.0, 1.0, 1e-6] if degenerate else [1.0, 0.6, 0.4]
        q = np.diag([1.0 / a ** 2 for a in axes] + [-1.0])
        t = np.eye(4)
        t[:3, :3] = scale * ROTATION
        ti = np.linalg.inv(t)
        return Quadric(ti.T @ q @ ti, None, True, RED, origin=offset)
    if kind == "cylinder":
        return Cylinder.make(pt([0, -1, 0]), pt([0, 1, 0]), scale * (2e-6 if degenerate else 0.5), True, RED)
    if kind == "cone":
        return Cone(pt([0, -1, 0]), pt([0, 1, 0]), 0.8 * scale, 0.0 if degenerate else 0.2 * scale, True, RED)
    if kind == "box":
        half = [0.7, 0.5, 1e-6] if degenerate else [0.7, 0.5, 0.4]
        return Box(pt([0, 0, 0]), scale * np.array(half), ROTATION, RED)
    if kind == "parallelepiped":
        third = [0.2, 0.1, 1e-6] if degenerate else [0.2, 0.1, 0.8]
        return Parallelepiped(pt([-0.6, -0.5, -0.4 * (not degenerate)]), vec([1.2, 0, 0]), vec([0.3, 1.0, 0]),
                              vec(third), RED)
    if kind == "tetrahedron":
        if degenerate:
            return Tetrahedron([pt([0, 1e-6, 0]), pt([-0.9, 0, 0.5]), pt([0.9, 0, 0.5]), pt([0, 0, -0.9])], RED)
        return Tetrahedron([pt([0, 1.0, 0]), pt([-0.9, -0.5, 0.5]), pt([0.9, -0.5, 0.5]), pt([0, -0.5, -0.9])], RED)
    if kind == "triangle":
        if degenerate:
            return Triangle([pt([-1, 0, 0]), pt([1, 0, 0]), pt([0.2, 2e-6, 0])], RED)
        return Triangle([pt([-1.0, -0.8, 0]), pt([1.1, -0.7, 0]), pt([0.1, 1.0, 0])], RED)
    if kind == "parallelogram":
        if degenerate:
            return Parallelogram(pt([-0.9, 0, 0]), vec([1.8, 0, 0]), vec([0.3, 1.8e-6, 0]), RED)
        return Parallelogram(pt([-0.9, -0.8, 0]), vec([1.8, 0.2, 0]), vec([0.5, 1.6, 0]), RED)
    if kind == "circle":
        return Circle(pt([0, 0, 0]), scale, ROTATION @ [0, 0, 1], RED)
    if kind == "conic":
        if degenerate:      # the unit circle in a frame squeezed 1e6 times along v
            return Conic(pt([0, 0, 0]), vec([1, 0, 0]), vec([0, 1e-6, 0]), np.diag([1.0, 1.0, -1.0]), None, RED)
        return Conic(pt([0, 0, 0]), vec([1, 0, 0]), vec([0, 1, 0]),
                     [[1.0, 0.3, 0.1], [0.3, 2.5, 0.0], [0.1, 0.0, -1.0]], None, RED)
    if kind == "csg":
        if degenerate:
            a = Box(pt([0, 0, 0]), scale * np.array([0.8, 0.6, 0.5]), ROTATION, RED)
            b = Box(pt([0.3, 0.6 - 1e-6 - 0.3, 0]), scale * np.array([0.3, 0.3, 0.3]), ROTATION, BLUE)
            return Csg((a, b), ("a", "b"), parse_tree("difference(a, b)"), material=RED)
        leaves = (Box(pt([0, 0, 0]), scale * np.full(3, 0.75), ROTATION, RED),
                  Sphere.make(pt([0, 0, 0]), scale, BLUE),
                  Cylinder.make(pt([-1.2, 0, 0]), pt([1.2, 0, 0]), 0.45 * scale, True, GREY),
                  Cylinder.make(pt([0, -1.2, 0]), pt([0, 1.2, 0]), 0.45 * scale, True, GREY),
                  Cylinder.make(pt([0, 0, -1.2]), pt([0, 0, 1.2]), 0.45 * scale, True, GREY))
        tree = parse_tree("difference(intersection(b, s), union(x, y, z))")
        return Csg(leaves, ("b", "s", "x", "y", "z"), tree, material=RED)
    raise ValueError(f"unknown kind {kind!r}")


def plane_mesh(center, size, normal=(0.15, 1.0, 0.1)) -> Mesh:
    """A square of half-width ``size`` through ``center``, tilted, two triangles."""
    n = np.asarray(normal, dtype=np.float64) / np.linalg.norm(normal)
    e1 = np.cross(n, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    v = size * np.array([-e1 - e2, e1 - e2, e1 + e2, -e1 + e2])
    m = np.eye(4)
    m[:3, 3] = center
    return Mesh(v, [[0, 1, 2], [0, 2, 3]], np.tile(n, (4, 1)), m, GREY, "plane")


def _frame(obj):
    lo, hi = obj.bounds()
    return 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))


# -- cells ------------------------------------------------------------------------------
@dataclass
class Cell:
    kind: str
    extreme: str
    scene: Scene | None          # None: the extreme does not apply to the kind
    note: str = ""


def cell(kind: str, extreme: str, resolution: int = 128) -> Cell:
    """Build the scene of one cell of the matrix."""
    res = (resolution, resolution)

    def make(scale=1.0, offset=(0.0, 0.0, 0.0), degenerate=False):
        return shape(kind, scale, offset, degenerate)

    def framed(obj, scale=1.0, near=None, far=None, distance=2.6, **kw):
        c, rho = _frame(obj)
        eye = c + distance * rho * VIEW
        fov = 2.0 * np.degrees(np.arctan(0.85 / distance))
        return Camera(eye, c, near=near if near is not None else 0.01 * scale,
                      far=far if far is not None else 10.0 * scale, fov_y=fov, resolution=res, **kw)

    def scene(camera, *objects):
        return Scene(camera, tuple(objects), LIGHTS)

    if extreme == "reference":
        obj = make()
        return Cell(kind, extreme, scene(framed(obj), obj))
    if extreme in ("size 1e-6", "size 1e6"):
        s = 1e-6 if extreme == "size 1e-6" else 1e6
        obj = make(s)
        return Cell(kind, extreme, scene(framed(obj, s), obj))
    if extreme == "distance 1e6":
        obj = make()
        c, rho = _frame(obj)
        eye = c + 1e6 * rho * VIEW
        fov = 2.0 * np.degrees(np.arctan(1.2 * rho / (1e6 * rho)))
        return Cell(kind, extreme, scene(Camera(eye, c, fov_y=fov, near=1.0, far=2e6 * rho, resolution=res), obj))
    if extreme == "offset 1e7":
        off = np.array([1e7, -6e6, 3e6])
        obj = make(1.0, off)
        return Cell(kind, extreme, scene(framed(obj), obj))
    if extreme == "near/far 1e7":
        obj = make()
        c, rho = _frame(obj)
        return Cell(kind, extreme, scene(framed(obj, near=1e-3, far=1e4), obj, plane_mesh(c, 1.2 * rho)))
    if extreme == "near/far 1e7 far":
        s = 3e3
        obj = make(s)
        c, rho = _frame(obj)
        cam = framed(obj, near=0.1, far=1e6, distance=3e5 / rho)
        return Cell(kind, extreme, scene(cam, obj, plane_mesh(c, 1.2 * rho)))
    if extreme == "grazing":
        return _grazing(kind, make(), res, scene)
    if extreme == "inside":
        obj = make()
        if kind in PLANAR:
            return Cell(kind, extreme, None, "not a solid")
        eye = _inside_point(obj)
        if eye is None:
            return Cell(kind, extreme, None, "no inside point found")
        c, rho = _frame(obj)
        cam = Camera(eye, eye - VIEW, fov_y=90.0, near=1e-3 * rho, far=10.0 * rho, resolution=res)
        return Cell(kind, extreme, scene(cam, obj))
    if extreme == "on surface":
        if kind in PLANAR:
            return Cell(kind, extreme, None, "edge-on: a flat shape seen from its own plane covers no pixel")
        obj = make()
        cam = framed(obj)
        eye, normal = _central_hit(scene(cam, obj), cam)
        if eye is None:
            return Cell(kind, extreme, None, "the central ray misses")
        tangent = np.cross(normal, [0.3, 1.0, 0.2])
        tangent /= np.linalg.norm(tangent)
        _, rho = _frame(obj)
        cam = Camera(eye, eye + tangent, up=normal, fov_y=60.0, near=1e-4 * rho, far=10.0 * rho, resolution=res)
        return Cell(kind, extreme, scene(cam, obj))
    if extreme == "near plane":
        obj = make()
        cam = framed(obj)
        c, _ = _frame(obj)
        return Cell(kind, extreme, scene(replace(cam, near=float(np.linalg.norm(c - cam.eye))), obj))
    if extreme == "ortho huge":
        s = 1e6
        obj = make(s)
        c, rho = _frame(obj)
        cam = Camera(c + 3.2 * rho * VIEW, c, projection="orthographic", view_height=2.6 * rho,
                     near=1.0, far=1e7, resolution=res)
        return Cell(kind, extreme, scene(cam, obj))
    if extreme == "ortho near/far 1e7":
        obj = make()
        c, rho = _frame(obj)
        cam = Camera(c + 2.6 * rho * VIEW, c, projection="orthographic", view_height=2.2 * rho,
                     near=1e-3, far=1e4, resolution=res)
        return Cell(kind, extreme, scene(cam, obj, plane_mesh(c, 1.2 * rho)))
    if extreme == "degenerate":
        if kind not in DEGENERATE:
            return Cell(kind, extreme, None, "no degenerate form")
        obj = make(degenerate=True)
        cam = framed(obj)
        c, rho = _frame(obj)
        if kind == "cylinder":
            cam = zoomed(cam, c, rho / 4e-6)
        elif kind in ("triangle", "parallelogram"):
            cam = _edge_on_zoom(obj, cam, rho)
        elif kind == "conic":
            cam = zoomed(cam, c, rho / 6e-6)
        elif kind == "cone":
            cam = zoomed(cam, obj.end, 10.0)
        return Cell(kind, extreme, scene(cam, obj), DEGENERATE[kind])
    raise ValueError(f"unknown extreme {extreme!r}")


def _edge_on_zoom(obj, cam, rho):
    """Zoom onto a sliver's middle so that its 1e-6 width spans tens of pixels."""
    c = obj.vertices.mean(axis=0) if isinstance(obj, Triangle) else obj.corner + 0.5 * (obj.edge1 + obj.edge2)
    return zoomed(cam, c, rho / 4e-6)


def _grazing(kind, obj, res, scene):
    c, rho = _frame(obj)
    if kind in CURVED:
        cam = Camera(c + 3.2 * rho * VIEW, c, fov_y=40.0, near=0.01, far=10.0, resolution=res)
        point = silhouette_point(scene(cam, obj), cam)
        return Cell(kind, "grazing", scene(zoomed(cam, point, 1e5), obj))
    # a flat shape, or a polytope's face: seen from 2e-6 rad above its plane
    if kind in PLANAR:
        center, normal = _plane_center(obj), _plane_normal(obj)
    else:
        center, normal = _face(obj)
    along = np.cross(normal, [0.3, 1.0, 0.2])
    along /= np.linalg.norm(along)
    elevation = 2e-6
    eye = center + 3.2 * rho * (np.cos(elevation) * along + np.sin(elevation) * normal)
    fov = np.degrees(3.0 * elevation)
    cam = Camera(eye, center, up=normal, fov_y=fov, near=0.01, far=10.0, resolution=res)
    return Cell(kind, "grazing", scene(cam, obj))


def _plane_center(obj):
    """A point inside a flat shape (its bounds' centre may lie outside a triangle)."""
    if isinstance(obj, Triangle):
        return obj.vertices.mean(axis=0)
    if isinstance(obj, Parallelogram):
        return obj.corner + 0.5 * (obj.edge1 + obj.edge2)
    if isinstance(obj, Circle):
        return obj.center
    return obj.plane_point(obj._rect[0][0])


def _plane_normal(obj):
    if isinstance(obj, Circle):
        return obj.normal
    if isinstance(obj, Triangle):
        v = obj.vertices
        n = np.cross(v[1] - v[0], v[2] - v[0])
    elif isinstance(obj, Parallelogram):
        n = np.cross(obj.edge1, obj.edge2)
    else:
        n = np.cross(obj.u, obj.v)
    return n / np.linalg.norm(n)


def _face(obj):
    """(centre, outward normal) of one face of a polytope."""
    if isinstance(obj, Box):
        return obj.center + obj.axes[1] * obj.half_extents[1], obj.axes[1]
    if isinstance(obj, Parallelepiped):
        n, w = obj.slabs()
        return obj.center + 0.5 * obj.edges[1] * np.sign(n[1] @ obj.edges[1]), n[1]
    n, _ = obj.planes()
    face = obj.FACES[0]
    return obj.vertices[list(face)].mean(axis=0), n[0]


def _inside_point(obj):
    c, rho = _frame(obj)
    rng = np.random.default_rng(7)
    pts = np.vstack([c[None], c + rng.uniform(-rho, rho, (4000, 3))])
    if isinstance(obj, SphereSet) and not isinstance(obj, Sphere):
        return obj.centers[len(obj.centers) // 2] + 0.05 * obj.radii[0]
    inside = np.flatnonzero(obj.contains(pts))
    return pts[inside[0]] if len(inside) else None


def _central_hit(sc, cam):
    o, d = cam.world_rays()
    h, w = cam.height, cam.width
    o, d = o[h // 2, w // 2][None], d[h // 2, w // 2][None]
    obj = sc.objects[0]
    t, n, _ = obj.first_hit(o, d, np.array([cam.near]), np.array([cam.far]))
    if not np.isfinite(t[0]):
        return None, None
    return o[0] + t[0] * d[0], n[0]


# -- measuring ----------------------------------------------------------------------------
def _interior(ids, pixels=1):
    out = np.zeros(ids.shape, dtype=bool)
    for k in np.unique(ids):
        if k > 0:
            out |= ndimage.binary_erosion(ids == k, iterations=pixels, border_value=0)
    return out


def _compare(depth, ids, ref, band, surfaces=None):
    """(max relative depth error, coverage mismatches off the band) of a
    result against the twin; depth one pixel away from any change of
    ``surfaces`` (default: the object ids)."""
    same = _interior(ref.object_id if surfaces is None else surfaces) & (ids == ref.object_id) & (ref.object_id > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.abs(depth[same] - ref.depth[same]) / ref.depth[same]
    wrong = (ids != ref.object_id) & ~band
    return (float(np.nanmax(rel)) if rel.size else 0.0), int(wrong.sum())


def surface_ids(sc, ref):
    """Per pixel, an id of the visible *surface*: the object id, and within a
    sphere set the sphere's index too (one object, but its spheres occlude
    each other with depth jumps that the one-pixel margin must avoid)."""
    out = ref.object_id.astype(np.int64) * (1 << 40)
    cam = sc.camera
    for k, obj in enumerate(sc.objects):
        if isinstance(obj, SphereSet) and not isinstance(obj, Sphere):
            rows = np.flatnonzero(ref.object_id.ravel() == k + 1)
            o, d = cam.world_rays()
            o, d = o.reshape(-1, 3)[rows], d.reshape(-1, 3)[rows]
            cos = d @ cam.forward
            which = obj.first_hit_index(o, d, cam.near / cos, cam.far / cos)[2]
            out.ravel()[rows] += which + 1
    return out


def _naive(sc, cam):
    """The naive float32 formulation's (depth, ids) for a scene's GPU Objects."""
    o, d = cam.world_rays()
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    cos = d @ cam.forward
    best = np.full(len(o), np.inf)
    ids = np.zeros(len(o), dtype=np.int32)
    for k, obj in enumerate(sc.objects):
        if obj.TYPE == "mesh":
            continue
        if isinstance(obj, SphereSet) and not isinstance(obj, Sphere):
            parts = [Sphere.make(c, r) for c, r in zip(obj.centers, obj.radii)]
        else:
            parts = [obj]
        for part in parts:
            t = textbook.first_hit(part, o, d, cam.near / cos, cam.far / cos, textbook.FLOAT32)
            better = t < best
            best[better] = t[better]
            ids[better] = k + 1
    depth = np.where(np.isfinite(best), best * cos, np.inf)
    bad = int((~np.isfinite(best) & (ids > 0)).sum())
    return depth.reshape(cam.height, cam.width), ids.reshape(cam.height, cam.width), bad


def oracle_check(sc, cam, ref, band, samples=48, seed=0):
    """The twin against mpmath on ``samples`` pixels (half covered, half
    next to an edge, none inside the 1e-3 px band): max relative error of t,
    hit/miss disagreements."""
    rng = np.random.default_rng(seed)
    off = ~band.ravel()
    cov = (ref.object_id.ravel() > 0) & off
    edge = (ndimage.binary_dilation(ref.object_id > 0) & ~ndimage.binary_erosion(ref.object_id > 0)).ravel() & off
    picks = []
    for pool in (np.flatnonzero(cov), np.flatnonzero(edge)):
        if len(pool):
            picks.append(rng.choice(pool, min(samples // 2, len(pool)), replace=False))
    if not picks:
        return 0.0, 0
    rows = np.concatenate(picks)
    o, d = cam.world_rays()
    o, d = o.reshape(-1, 3)[rows], d.reshape(-1, 3)[rows]
    cos = d @ cam.forward
    t_min, t_max = cam.near / cos, cam.far / cos
    A = textbook.exact()
    worst, disagree = 0.0, 0
    obj = next(o_ for o_ in sc.objects if o_.TYPE != "mesh")
    parts = [obj] if not (isinstance(obj, SphereSet) and not isinstance(obj, Sphere)) else \
        [Sphere.make(c, r) for c, r in zip(obj.centers, obj.radii)]
    exact = np.full(len(rows), np.inf)
    twin = np.full(len(rows), np.inf)
    for part in parts:
        exact = np.minimum(exact, textbook.first_hit(part, o, d, t_min, t_max, A))
        twin = np.minimum(twin, part.first_hit(o, d, t_min, t_max)[0])
    both = np.isfinite(exact) & np.isfinite(twin)
    if both.any():
        worst = float(np.max(np.abs(twin[both] - exact[both]) / exact[both]))
    disagree = int((np.isfinite(exact) != np.isfinite(twin)).sum())
    return worst, disagree


ULP = 2.0 ** -24
POINTS = {SphereSet: ("centers",), Cone: ("start", "end"), Box: ("center",),
          Parallelepiped: ("corner",), Tetrahedron: ("vertices",), Triangle: ("vertices",),
          Parallelogram: ("corner",), Circle: ("center",), Conic: ("origin",)}
VECTORS = {SphereSet: ("radii",), Cone: ("start_radius", "end_radius"), Box: ("half_extents",),
           Parallelepiped: ("edge1", "edge2", "edge3"), Parallelogram: ("edge1", "edge2"),
           Circle: ("radius",), Conic: ("u", "v")}


def rounded_like_float32(obj, eye, rng):
    """``obj`` with its parameters moved by one float32 rounding each, as the
    GPU receives them: points by 2^-24 of their distance from the eye per
    component, lengths and vectors by 2^-24 of themselves (random signs).
    A quadric moves rigidly by the rounding of its centre; CSG leaves are
    rounded one by one."""
    if isinstance(obj, Csg):
        return replace(obj, leaves=tuple(rounded_like_float32(leaf, eye, rng) for leaf in obj.leaves))
    if isinstance(obj, Quadric):      # its frame rounded about its centre, its centre moved by a rounding
        lo, hi = obj.bounds()
        c = 0.5 * (np.asarray(lo) + hi)
        cl = c - obj.origin
        t = np.eye(4)
        t[:3, :3] += ULP * rng.choice([-1.0, 1.0], (3, 3))
        t[:3, 3] = cl - t[:3, :3] @ cl
        ti = np.linalg.inv(t)
        move = ULP * np.abs(c - eye) * rng.choice([-1.0, 1.0], 3)
        box = None if obj.bounds_box is None else obj.bounds_box + move
        return replace(obj, matrix=ti.T @ obj.matrix @ ti, bounds_box=box, origin=obj.origin + move)
    changes = {}
    for cls in type(obj).__mro__:
        for name in POINTS.get(cls, ()):
            p = np.asarray(getattr(obj, name), dtype=np.float64)
            dist = np.linalg.norm(p - eye, axis=-1, keepdims=True)
            changes[name] = p + ULP * dist * rng.choice([-1.0, 1.0], p.shape)
        for name in VECTORS.get(cls, ()):
            v = np.asarray(getattr(obj, name), dtype=np.float64)
            changes[name] = v * (1.0 + ULP * rng.choice([-1.0, 1.0], v.shape))
    if isinstance(obj, Cone) and "start_radius" in changes:
        changes = {k: (float(v) if np.ndim(v) == 0 else v) for k, v in changes.items()}
    if isinstance(obj, Circle):
        changes["radius"] = float(changes["radius"])
    return replace(obj, **changes) if changes else obj


def float32_floor(sc, ref, band, surfaces=None, trials=6, seed=0):
    """What float32 storage alone costs: the twin's own change when every
    parameter of the GPU Objects is moved by one float32 rounding as the GPU
    receives it (:func:`rounded_like_float32`, camera-relative), worst of
    ``trials`` random roundings: (max relative depth change one pixel from
    edges, pixels showing another object off the band). No renderer of
    float32 data can promise better in general; one may do better where it
    forms a sensitive quantity in float64 (a plane's offset from the eye)."""
    rng = np.random.default_rng(seed)
    eye = sc.camera.eye
    worst_depth, worst_wrong = 0.0, 0
    for _ in range(trials):
        objects = tuple(o if o.TYPE == "mesh" else rounded_like_float32(o, eye, rng) for o in sc.objects)
        r = render_reference(replace(sc, objects=objects))
        rel, wrong = _compare(r.depth, r.object_id, ref, band, surfaces)
        worst_depth, worst_wrong = max(worst_depth, rel), max(worst_wrong, wrong)
    return worst_depth, worst_wrong


def measure(renderer, c: Cell, oracle_samples=48) -> dict:
    """One row of the matrix (see the module docstring)."""
    row = {"kind": c.kind, "extreme": c.extreme, "note": c.note}
    if c.scene is None:
        return row | {"applies": False}
    sc = c.scene
    cam = sc.camera
    ref = render_reference(sc)
    frame = renderer.render(sc)
    has_mesh = any(o.TYPE == "mesh" for o in sc.objects)
    band = unstable_pixels(sc, eps_px=1e-3, raster_eps_px=1.0 / 256 if has_mesh else None)
    covered = frame.object_id > 0
    nonfinite = int((covered & (~np.isfinite(frame.depth) | ~np.isfinite(frame.color).all(axis=2))).sum())
    nonfinite += int((~np.isfinite(frame.color)).any(axis=2).sum() - (~np.isfinite(frame.color[covered])).any(axis=1).sum())
    surfaces = surface_ids(sc, ref)
    depth_rel, wrong = _compare(frame.depth, frame.object_id, ref, band, surfaces)
    # the naive formulation has no meshes: compare it with the twin of the GPU Objects alone
    alone = replace(sc, objects=tuple(o for o in sc.objects if o.TYPE != "mesh")) if has_mesh else sc
    ref_alone = render_reference(alone) if has_mesh else ref
    band_alone = unstable_pixels(alone, eps_px=1e-3) if has_mesh else band
    n_depth, n_ids, n_bad = _naive(alone, cam)
    naive_rel, naive_wrong = _compare(n_depth, n_ids, ref_alone, band_alone, surface_ids(alone, ref_alone))
    oracle_rel, oracle_disagree = oracle_check(alone, cam, ref_alone, band_alone, oracle_samples)
    floor_rel, floor_wrong = float32_floor(sc, ref, band, surfaces)
    meets = depth_rel <= TARGETS["depth_rel"] and wrong == 0 and nonfinite == 0
    within_floor = (depth_rel <= max(TARGETS["depth_rel"], FLOOR_FACTOR * floor_rel)
                    and wrong <= FLOOR_FACTOR * floor_wrong and nonfinite == 0)
    return row | {
        "applies": True,
        "covered_px": int((ref.object_id > 0).sum()),
        "band_px": int(band.sum()),
        "depth_rel": depth_rel, "coverage_wrong": wrong, "nonfinite_px": nonfinite,
        "naive_depth_rel": naive_rel, "naive_coverage_wrong": naive_wrong, "naive_nonfinite_px": n_bad,
        "oracle_rel": oracle_rel, "oracle_disagree": oracle_disagree,
        "floor_depth_rel": floor_rel, "floor_coverage_wrong": floor_wrong,
        "meets": bool(meets), "within_floor": bool(within_floor),
    }


def run_matrix(renderer, kinds=KINDS, extremes=tuple(EXTREMES), resolution=128, progress=None):
    rows = []
    for kind in kinds:
        for extreme in extremes:
            rows.append(measure(renderer, cell(kind, extreme, resolution)))
            if progress:
                progress.update(1)
    return rows


# -- report -------------------------------------------------------------------------------
def _fmt(v):
    return f"{v:.1e}" if v else "0"


def _status(r) -> str:
    if r["meets"]:
        return "meets"
    if (r["kind"], r["extreme"]) in FLOAT32_LIMITED and r["within_floor"]:
        return "float32 floor"
    return "**misses**"


SHORT = {"reference": "ref.", "size 1e-6": "1e-6", "size 1e6": "1e6", "distance 1e6": "dist. 1e6",
         "offset 1e7": "offset 1e7", "near/far 1e7": "n/f 1e7", "near/far 1e7 far": "n/f 1e7 far",
         "grazing": "grazing", "inside": "inside", "on surface": "on surf.", "near plane": "near cut",
         "ortho huge": "ortho 3e6", "ortho near/far 1e7": "ortho n/f", "degenerate": "degen."}


def pivot(rows) -> str:
    """Kinds down, extremes across: the robust renderer's max relative depth
    error per cell, * where a coverage mismatch remains (at the float32 floor),
    ! where a cell misses a target unexplained, - where the extreme does not apply."""
    extremes = list(dict.fromkeys(r["extreme"] for r in rows))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    by = {(r["kind"], r["extreme"]): r for r in rows}
    lines = ["| | " + " | ".join(SHORT.get(e, e) for e in extremes) + " |",
             "|---|" + "---|" * len(extremes)]
    for k in kinds:
        cells = []
        for e in extremes:
            r = by.get((k, e))
            if r is None or not r["applies"]:
                cells.append("-")
                continue
            mark = {"meets": "", "float32 floor": "*" if r["coverage_wrong"] else "", "**misses**": "!"}[_status(r)]
            cells.append(f"{r['depth_rel']:.0e}{mark}".replace("e-0", "e-"))
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def markdown(rows, renderer_name, resolution) -> str:
    """The matrix as a Markdown table, with the extremes, shapes and reasons below it."""
    lines = ["# Numerical stress matrix", "",
             f"GL_RENDERER: {renderer_name}; {resolution}x{resolution} per cell; {date.today()}. "
             "Written by `python -m gpuobjects.compare.stress -o docs/stress`.", "",
             "Each cell sets three results against the float64 twin: **robust** is the GL renderer, "
             "**naive** is float32 `b^2 - 4ac` in world coordinates (`gpuobjects.compare.textbook`), "
             "**floor** is the twin itself with every parameter rounded once as float32 "
             "camera-relative data would be (`float32_floor`). Each gives max relative depth error "
             "one pixel away from edges / pixels showing another object than the twin outside the "
             "1e-3 px edge band (1/256 px where a mesh edge is involved) / NaN or inf pixels "
             "(the floor has none to count). **oracle** is the twin's own max relative error in t "
             "against mpmath at 40 digits, on 48 sampled rays off the band, with its hit/miss "
             "disagreements.", "",
             "Targets: depth <= 1e-6, 0 coverage mismatches, 0 NaN/inf pixels. *float32 floor* marks "
             f"a listed cell (reasons below) that misses a target but stays within {FLOOR_FACTOR}x "
             "the floor.", "",
             "At a glance, the robust renderer's max relative depth error (* a coverage mismatch "
             "remains, within the float32 floor; ! a miss; - does not apply):", "", pivot(rows),
             "| kind | extreme | robust | naive | floor | oracle | status |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["applies"]:
            lines.append(f"| {r['kind']} | {r['extreme']} | n/a: {r['note']} | | | | |")
            continue
        lines.append(
            f"| {r['kind']} | {r['extreme']} | {_fmt(r['depth_rel'])} / {r['coverage_wrong']} / {r['nonfinite_px']} "
            f"| {_fmt(r['naive_depth_rel'])} / {r['naive_coverage_wrong']} / {r['naive_nonfinite_px']} "
            f"| {_fmt(r['floor_depth_rel'])} / {r['floor_coverage_wrong']} "
            f"| {_fmt(r['oracle_rel'])} / {r['oracle_disagree']} | {_status(r)} |")
    lines += ["", "## Extremes", ""] + [f"* **{k}**: {v}" for k, v in EXTREMES.items()]
    lines += ["", "## Near-degenerate shapes", ""] + [f"* **{k}**: {v}" for k, v in DEGENERATE.items()]
    reasons = {}
    for key, why in FLOAT32_LIMITED.items():
        reasons.setdefault(why, []).append(key)
    lines += ["", "## Where float32 cannot meet a target, and why", ""]
    for why, keys in reasons.items():
        cells = ", ".join(f"{k} / {e}" for k, e in keys)
        lines.append(f"* {cells}: {why}.")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gpuobjects.compare.stress", description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    p.add_argument("--resolution", type=int, default=128)
    p.add_argument("--kinds", default=",".join(KINDS))
    p.add_argument("--extremes", default=",".join(EXTREMES))
    a = p.parse_args(argv)
    from tqdm import tqdm

    from gpuobjects import Renderer

    kinds = [k for k in a.kinds.split(",") if k]
    extremes = [e for e in a.extremes.split(",") if e]
    for k in kinds:
        if k not in KINDS:
            p.error(f"unknown kind {k!r} (known: {', '.join(KINDS)})")
    for e in extremes:
        if e not in EXTREMES:
            p.error(f"unknown extreme {e!r} (known: {', '.join(EXTREMES)})")
    renderer = Renderer()
    with tqdm(total=len(kinds) * len(extremes), file=sys.stderr, desc="stress cells") as bar:
        rows = run_matrix(renderer, kinds, extremes, a.resolution, bar)
    a.output.mkdir(parents=True, exist_ok=True)
    atomic_write(a.output / "results.json", json.dumps(rows, indent=1).encode())
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=list(dict.fromkeys(k for r in rows for k in r)), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(a.output / "results.csv", out.getvalue().encode())
    atomic_write(a.output / "stress.md", markdown(rows, renderer.gl_renderer, a.resolution).encode())
    status = [_status(r) for r in rows if r.get("applies")]
    print(f"{len(status)} cells: {status.count('meets')} meet the targets, {status.count('float32 floor')} are at "
          f"the float32 floor, {status.count('**misses**')} miss; {a.output / 'stress.md'}", file=sys.stderr)
    return 1 if "**misses**" in status else 0


if __name__ == "__main__":
    sys.exit(main())
