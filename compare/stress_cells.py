"""The stress matrix's cells: every primitive kind at every extreme, as a scene.

:func:`shape` gives a kind's shape of a size and place (its ``example``, the
catalogue the tests share), turned by a fixed rotation; :func:`cell` puts it at one extreme (tiny, huge, far, offset,
near/far, grazing, camera inside or on it, cut by the near plane,
orthographic and huge, near-degenerate) with its camera and lights. What is
measured on a cell is :mod:`gpuobjects.compare.stress_checks`; the matrix
and its report, :mod:`gpuobjects.compare.stress`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..camera import Camera
from ..lighting import Light, Material
from ..primitives import KINDS as KIND_CLASSES, Mesh
from ..scene import Scene
from .sweep import silhouette_point, zoomed

BY_TYPE = {kind.TYPE: kind for kind in KIND_CLASSES}
KINDS = tuple(BY_TYPE)
"""Every GPU Object kind of the registry (gpuobjects/primitives/kinds.py), by scene type."""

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
    "zoom 1e5": "1e5x zoom into a silhouette point (fov 40 / 1e5 degrees)",
    "zoom 1e6": "1e6x zoom into a silhouette point",
    "zoom 1e7": "1e7x zoom into a silhouette point",
    "ortho zoom 1e7": "orthographic, 1e7x zoom (height / 1e7) into a silhouette point",
}
ZOOM_ANGLE = 37.0
"""Degrees, about the object's projected centre, of the silhouette point the zoom cells zoom
into: a generic one (not a symmetry axis' end, where mesh levels put vertices)."""

DEGENERATE = {kind.TYPE: kind.DEGENERATE for kind in KIND_CLASSES if kind.DEGENERATE}
"""What each kind's near-degenerate example is (its ``DEGENERATE``)."""

RED = Material("red", (0.9, 0.2, 0.15), 0.5, 40.0)
GREY = Material("grey", (0.5, 0.5, 0.55), 0.1, 8.0)
LIGHTS = (Light("ambient", intensity=0.1), Light("directional", vector=(-0.4, -1.0, -0.5)),
          Light("point", intensity=0.5, vector=(2.0, 3.0, 4.0)))
VIEW = np.array([0.45, 0.55, 1.0]) / np.linalg.norm([0.45, 0.55, 1.0])


# -- shapes ---------------------------------------------------------------------------
def shape(kind: str, scale: float = 1.0, offset=(0.0, 0.0, 0.0), degenerate: bool = False):
    """The kind's catalogue shape (its ``example``) of size ~``scale`` (about 2 ``scale``
    across), turned by the catalogue's fixed rotation and centred near ``offset``."""
    if kind not in BY_TYPE:
        raise ValueError(f"unknown kind {kind!r}")
    return BY_TYPE[kind].example(scale=scale, offset=offset, degenerate=degenerate, material=RED)


def is_planar(kind: str) -> bool:
    """Not a solid: no inside to stand in, no surface to stand on."""
    return not shape(kind).closed


def is_curved(kind: str) -> bool:
    """Grazed by zooming into its silhouette (a flat kind or a polytope grazes a face)."""
    return shape(kind).flat_face() is None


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
        if is_planar(kind):
            return Cell(kind, extreme, None, "not a solid")
        eye = _inside_point(obj)
        if eye is None:
            return Cell(kind, extreme, None, "no inside point found")
        c, rho = _frame(obj)
        cam = Camera(eye, eye - VIEW, fov_y=90.0, near=1e-3 * rho, far=10.0 * rho, resolution=res)
        return Cell(kind, extreme, scene(cam, obj))
    if extreme == "on surface":
        if is_planar(kind):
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
    if extreme.startswith(("zoom ", "ortho zoom ")):
        obj = make()
        c, rho = _frame(obj)
        if extreme.startswith("ortho"):
            cam = Camera(c + 3.2 * rho * VIEW, c, projection="orthographic", view_height=2.6 * rho, near=0.01 * rho,
                         far=10.0 * rho, resolution=res)
        else:
            cam = Camera(c + 3.2 * rho * VIEW, c, fov_y=40.0, near=0.01 * rho, far=10.0 * rho, resolution=res)
        point = silhouette_point(scene(cam, obj), cam, angle=ZOOM_ANGLE)
        return Cell(kind, extreme, scene(zoomed(cam, point, float(extreme.split()[-1])), obj))
    if extreme == "degenerate":
        if kind not in DEGENERATE:
            return Cell(kind, extreme, None, "no degenerate form")
        obj = make(degenerate=True)
        cam = framed(obj)
        focus = obj.degenerate_focus()
        if focus is not None:
            cam = zoomed(cam, *focus)
        return Cell(kind, extreme, scene(cam, obj), DEGENERATE[kind])
    raise ValueError(f"unknown extreme {extreme!r}")


def _grazing(kind, obj, res, scene):
    c, rho = _frame(obj)
    face = obj.flat_face()
    if face is None:
        cam = Camera(c + 3.2 * rho * VIEW, c, fov_y=40.0, near=0.01, far=10.0, resolution=res)
        point = silhouette_point(scene(cam, obj), cam)
        return Cell(kind, "grazing", scene(zoomed(cam, point, 1e5), obj))
    # a flat shape, or a polytope's face: seen from 2e-6 rad above its plane
    center, normal = face
    along = np.cross(normal, [0.3, 1.0, 0.2])
    along /= np.linalg.norm(along)
    elevation = 2e-6
    eye = center + 3.2 * rho * (np.cos(elevation) * along + np.sin(elevation) * normal)
    fov = np.degrees(3.0 * elevation)
    cam = Camera(eye, center, up=normal, fov_y=fov, near=0.01, far=10.0, resolution=res)
    return Cell(kind, "grazing", scene(cam, obj))


def _inside_point(obj):
    c, rho = _frame(obj)
    rng = np.random.default_rng(7)
    pts = np.vstack([c[None], c + rng.uniform(-rho, rho, (4000, 3))])
    point = obj.interior_point()
    if point is not None:
        return point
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
