"""The stress matrix's cells: every primitive kind at every extreme, as a scene.

:func:`shape` gives a kind's shape of a size and place, turned by a fixed
rotation; :func:`cell` puts it at one extreme (tiny, huge, far, offset,
near/far, grazing, camera inside or on it, cut by the near plane,
orthographic and huge, near-degenerate) with its camera and lights. What is
measured on a cell is :mod:`gpuobjects.compare.stress_checks`; the matrix
and its report, :mod:`gpuobjects.compare.stress`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from gpuobjects import Camera, Material, Mesh
from gpuobjects.lighting import Light
from gpuobjects.primitives import (Box, Circle, Cone, Conic, Csg, Cylinder, Parallelepiped, Parallelogram, Quadric,
                                   Sphere, SphereSet, Tetrahedron, Triangle)
from gpuobjects.primitives.csg_tree import parse_tree
from gpuobjects.scene import Scene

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
