"""Every analytic primitive at a random pose and scale, for the twin and GL tests.

``make(kind, rng, scale, offset)`` builds the kind's unit-size shape, turns it
by a random rotation, scales it by ``scale`` and moves it to ``offset``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from builders import GREY, RED, Camera
from gpuobjects import Mesh
from gpuobjects.primitives import (Box, Circle, Cone, Conic, Cylinder, Parallelepiped, Parallelogram, Quadric,
                                   Tetrahedron, Triangle)


def _quadric_world(q_local, rotation, scale, offset):
    """Q for the quadric q_local(y) with x = offset + scale * rotation @ y."""
    t = np.eye(4)
    t[:3, :3] = scale * rotation
    t[:3, 3] = offset
    ti = np.linalg.inv(t)
    return ti.T @ q_local @ ti


def make(kind, rng, scale=1.0, offset=(0.0, 0.0, 0.0)):
    rot = Rotation.random(random_state=rng).as_matrix()
    offset = np.asarray(offset, dtype=np.float64)

    def pt(p):
        return offset + scale * rot @ np.asarray(p, dtype=np.float64)

    def vec(v):
        return scale * rot @ np.asarray(v, dtype=np.float64)

    jitter = rng.uniform(0.8, 1.2, 3)
    if kind == "circle":
        return Circle(pt([0, 0, 0]), scale * jitter[0], rot @ [0, 0, 1], RED)
    if kind == "triangle":
        return Triangle([pt([-1.0, -0.8, 0]), pt([1.1 * jitter[0], -0.7, 0]), pt([0.1, 1.0 * jitter[1], 0])], RED)
    if kind == "parallelogram":
        return Parallelogram(pt([-0.9, -0.8, 0]), vec([1.8 * jitter[0], 0.2, 0]), vec([0.5, 1.6 * jitter[1], 0]), RED)
    if kind == "ellipse":
        return Conic(pt([0, 0, 0]), vec([1, 0, 0]), vec([0, 1, 0]),
                     [[1.0, 0.3, 0.1], [0.3, 2.5 * jitter[0], 0.0], [0.1, 0.0, -1.0]], None, RED)
    if kind == "parabola":
        return Conic(pt([0, 0, 0]), vec([1, 0, 0]), vec([0, 1, 0]),
                     [[0.0, 0.0, -0.5], [0.0, 1.0, 0.0], [-0.5, 0.0, -0.8]], [1.2, 1.1 * jitter[0]], RED)
    if kind == "hyperbola":
        return Conic(pt([0, 0, 0]), vec([1, 0, 0]), vec([0, 1, 0]),
                     [[-1.0, 0.0, 0.0], [0.0, 1.5, 0.0], [0.0, 0.0, 0.05]], [1.3, 1.0 * jitter[0]], RED)
    if kind == "ellipsoid":
        q = np.diag([1.0 / jitter[0] ** 2, 1.0 / (0.6 * jitter[1]) ** 2, 1.0 / (0.4 * jitter[2]) ** 2, -1.0])
        return Quadric(_quadric_world(q, rot, scale, offset), None, True, RED)
    if kind in ("hyperboloid", "open hyperboloid"):
        q = np.diag([1.0, 1.0, -1.0 * jitter[0], -0.25])
        corners = np.array([pt(c) for c in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)])
        box = np.stack([corners.min(axis=0), corners.max(axis=0)])
        return Quadric(_quadric_world(q, rot, scale, offset), box, kind == "hyperboloid", RED)
    if kind in ("cylinder", "open cylinder"):
        return Cylinder.make(pt([0, -1, 0]), pt([0.2, 1.0 * jitter[0], 0]), 0.5 * scale * jitter[1],
                             kind == "cylinder", RED)
    if kind == "cone":
        return Cone(pt([0, -1, 0]), pt([0, 1.0 * jitter[0], 0]), 0.8 * scale * jitter[1], 0.15 * scale, True, RED)
    if kind == "apex cone":
        return Cone(pt([0, -1, 0]), pt([0, 1.0, 0]), 0.8 * scale, 0.0, True, RED)
    if kind == "box":
        return Box(pt([0, 0, 0]), scale * np.array([0.7, 0.5, 0.4]) * jitter, rot, RED)
    if kind == "parallelepiped":
        return Parallelepiped(pt([-0.6, -0.5, -0.4]), vec([1.2 * jitter[0], 0, 0]), vec([0.3, 1.0 * jitter[1], 0]),
                              vec([0.2, 0.1, 0.8 * jitter[2]]), RED)
    if kind == "tetrahedron":
        return Tetrahedron([pt([0, 1.0, 0]), pt([-0.9, -0.5, 0.5]), pt([0.9 * jitter[0], -0.5, 0.5]),
                            pt([0, -0.5, -0.9 * jitter[1]])], RED)
    raise ValueError(kind)


PLANAR = ("circle", "triangle", "parallelogram", "ellipse", "parabola", "hyperbola")
CLOSED = ("ellipsoid", "hyperboloid", "cylinder", "cone", "apex cone", "box", "parallelepiped", "tetrahedron")
CONVEX = ("ellipsoid", "cylinder", "cone", "apex cone", "box", "parallelepiped", "tetrahedron")
KINDS = PLANAR + CLOSED + ("open hyperboloid", "open cylinder")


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
