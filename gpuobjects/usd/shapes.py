"""USD's implicit prims as GPU Objects, exactly, under any affine world transform.

Plain float64 functions of a prim's attributes and its ``world_from_local``
(4, 4) (column vectors; USD's row-vector matrix transposed), with no ``pxr``
import: :mod:`gpuobjects.usd.read` calls them with what it read.

Each prim is first written in its *canonical* frame, its ``axis`` along z
(``axis_frame``), so one function per prim serves X, Y and Z. A world
transform that is a similarity (rotation, uniform scale, translation, a
mirror) keeps the kind: a sphere stays a sphere, a cylinder a cylinder. Any
other affine map (non-uniform scale, shear) stays exact in another form:

* sphere -> ellipsoid :class:`Quadric`;
* cube -> :class:`Box` where the map keeps its right angles (a rotation after a
  scale along its axes), else :class:`Parallelepiped`;
* cylinder, cone, truncated cone -> the elliptic cylinder or cone as a
  :class:`Quadric` clipped to the box around it, intersected (CSG) with the
  :class:`Parallelepiped` that is the image of its canonical bounding box:
  the images of its end planes cut it exactly;
* capsule -> the union (CSG) of the two end ellipsoids and the elliptic
  cylinder between them;
* the two-radius capsule (``Capsule_1``) is the convex hull of its end
  spheres: the union of both and of the truncated cone tangent to them
  (CSG; a similarity keeps spheres and a cone);
* plane -> :class:`Parallelogram` under any map.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..fields import MAX_MAGNITUDE
from ..primitives import Box, Capsule, Cone, Csg, Cylinder, Parallelepiped, Parallelogram, Quadric, Sphere
from ..primitives.csg_tree import Node

SIMILARITY_RTOL = 1e-9
"""A linear map whose columns are orthogonal and of equal length to this relative tolerance
is a similarity (rounding in a composed transform stays far below it)."""

AXIS_FRAMES = {
    "Z": np.eye(3),
    "X": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),    # canonical z -> local x
    "Y": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),    # canonical z -> local y
}
"""Rotations (columns: where canonical x, y, z go) taking the canonical frame, axis along z,
to a prim's local frame for its ``axis`` token (cyclic, so right-handed)."""


class Placement:
    """Canonical coordinates to world: ``point(c) = t + A c`` for ``A`` (3, 3), ``t`` (3,)."""

    def __init__(self, world_from_local, axis: str = "Z"):
        m = np.asarray(world_from_local, dtype=np.float64)
        self.linear = m[:3, :3] @ AXIS_FRAMES[axis]
        self.offset = m[:3, 3].copy()

    def point(self, c) -> np.ndarray:
        return self.offset + self.linear @ np.asarray(c, dtype=np.float64)

    def vector(self, v) -> np.ndarray:
        return self.linear @ np.asarray(v, dtype=np.float64)

    @property
    def scale(self) -> float | None:
        """The uniform scale of a similarity, None for any other map."""
        g = self.linear.T @ self.linear
        s2 = float(np.mean(np.diag(g)))
        if not s2 > 0.0 or np.abs(g - s2 * np.eye(3)).max() > SIMILARITY_RTOL * s2:
            return None
        return float(np.sqrt(s2))

    def check(self) -> None:
        if not np.all(np.isfinite(self.linear)) or not np.all(np.isfinite(self.offset)):
            raise InputError("the world transform is not finite", key="xformOp")
        scale = np.abs(self.linear).max()
        far = float(max(scale, np.abs(self.offset).max()))
        if far > MAX_MAGNITUDE:
            raise InputError(f"the world transform reaches {far:.3g}: its entries must be within "
                             f"+-{MAX_MAGNITUDE:g} (the GPU holds float32)", key="xformOp")
        flat = abs(float(np.linalg.det(self.linear / scale))) if scale > 0.0 else 0.0
        if flat <= 1e-12:
            raise InputError(f"the world transform is singular or nearly so (its determinant over its largest "
                             f"entry cubed is {flat:.2g}, at most 1e-12): a zero or tiny scale flattens the prim",
                             key="xformOp")


def _ellipsoid(at: Placement, center, radius, material, name) -> Quadric:
    """The image of the ball |c - center| <= radius (canonical) as an ellipsoid quadric."""
    m = at.linear * radius                              # world semi-axes (not orthogonal)
    b = np.linalg.inv(m)
    q = np.zeros((4, 4))
    q[:3, :3] = b.T @ b
    q[3, 3] = -1.0
    return Quadric(q, None, True, material, name, origin=at.point(center))


def _sphere_like(at: Placement, center, radius, material, name):
    s = at.scale
    if s is not None:
        return Sphere(at.point(center), s * radius, material, name)
    return _ellipsoid(at, center, radius, material, name)


def _affine_quadric(at: Placement, q_canonical, half_box, material, name):
    """The canonical quadric solid ``q_canonical`` (4, 4) inside the canonical box
    ``|c_i| <= half_box_i`` (about z's axis, centred at 0), mapped to world: the quadric
    clipped to the world box around the image, intersected with the image of the box
    (a parallelepiped)."""
    t = np.eye(4)
    t[:3, :3] = at.linear
    ti = np.linalg.inv(t)
    q = ti.T @ q_canonical @ ti                         # measured from origin = at.offset
    h = np.asarray(half_box, dtype=np.float64)
    edges = at.linear * (2.0 * h)                       # columns: the box's world edges
    corner = at.point(-h)
    slab = Parallelepiped(corner, edges[:, 0], edges[:, 1], edges[:, 2], material, f"{name} caps")
    lo, hi = slab.bounds()
    pad = 1e-9 * np.linalg.norm(hi - lo)
    surface = Quadric(q, np.stack([lo - pad, hi + pad]), True, material, f"{name} surface", origin=at.offset)
    return surface, slab


def _axial(at: Placement, r0, r1, height, material, name, key):
    """A truncated cone (cylinder when r0 == r1) from radius r0 at z = -height/2 to r1 at
    z = +height/2, canonical; exact under ``at``."""
    if not (np.isfinite(height) and height > 0.0):
        raise InputError(f"must be finite and > 0, got {height:g}", key="height")
    for value, k in zip((r0, r1), key):
        if not (np.isfinite(value) and value >= 0.0):
            raise InputError(f"must be finite and >= 0, got {value:g}", key=k)
    if r0 == 0.0 and r1 == 0.0:
        raise InputError("is 0: the prim is a line", key=key[0])
    s = at.scale
    start, end = at.point([0.0, 0.0, -0.5 * height]), at.point([0.0, 0.0, 0.5 * height])
    if s is not None:
        if r0 == r1:
            return Cylinder(start, end, s * r0, True, material, name)
        return Cone(start, end, s * r0, s * r1, True, material, name)
    # |c_xy|^2 <= rho(z)^2, rho linear: a cylinder, or a double cone whose other nappe lies beyond the slab
    k = (r1 - r0) / height
    rm = 0.5 * (r0 + r1)                            # rho(z) = rm + k z
    q = np.zeros((4, 4))
    q[0, 0] = q[1, 1] = 1.0
    q[2, 2] = -k * k
    q[2, 3] = q[3, 2] = -k * rm
    q[3, 3] = -rm * rm
    big = max(r0, r1)
    surface, slab = _affine_quadric(at, q, [big, big, 0.5 * height], material, name)
    return Csg((surface, slab), ("surface", "caps"), Node("intersection", (Node("surface"), Node("caps"))),
               False, material, name)


# -- one function per prim type (canonical attributes, already validated for type) --------------
def sphere(world_from_local, radius, material, name):
    _positive(radius, "radius")
    at = Placement(world_from_local)
    at.check()
    return _sphere_like(at, [0.0, 0.0, 0.0], radius, material, name)


def cube(world_from_local, size, material, name):
    """An oriented :class:`Box` where the map keeps right angles (a rotation after a scale along
    the cube's own axes), a :class:`Parallelepiped` under any other."""
    _positive(size, "size")
    at = Placement(world_from_local)
    at.check()
    h = 0.5 * size
    lengths = np.linalg.norm(at.linear, axis=0)
    g = at.linear.T @ at.linear
    if np.linalg.det(at.linear) > 0.0 and np.abs(g - np.diag(np.diag(g))).max() <= SIMILARITY_RTOL * lengths.max() ** 2:
        u, _, vt = np.linalg.svd(at.linear / lengths)
        return Box(at.offset, lengths * h, u @ vt, material, name)
    edges = at.linear * size
    return Parallelepiped(at.point([-h, -h, -h]), edges[:, 0], edges[:, 1], edges[:, 2], material, name)


def cylinder(world_from_local, axis, radius, height, material, name):
    _positive(radius, "radius")
    at = Placement(world_from_local, axis)
    at.check()
    return _axial(at, radius, radius, height, material, name, ("radius", "radius"))


def cylinder_1(world_from_local, axis, radius_bottom, radius_top, height, material, name):
    at = Placement(world_from_local, axis)
    at.check()
    return _axial(at, radius_bottom, radius_top, height, material, name, ("radiusBottom", "radiusTop"))


def cone(world_from_local, axis, radius, height, material, name):
    """USD's cone: its base of ``radius`` at -height/2, its apex at +height/2 along ``axis``."""
    _positive(radius, "radius")
    at = Placement(world_from_local, axis)
    at.check()
    return _axial(at, radius, 0.0, height, material, name, ("radius", "radius"))


def capsule(world_from_local, axis, radius, height, material, name):
    """USD's capsule: ``height`` is the spine's length, without the caps."""
    return capsule_1(world_from_local, axis, radius, radius, height, material, name, ("radius", "radius"))


def capsule_1(world_from_local, axis, radius_bottom, radius_top, height, material, name,
              keys=("radiusBottom", "radiusTop")):
    """The convex hull of the spheres of ``radius_bottom`` at -height/2 and ``radius_top`` at
    +height/2 (equal radii: a capsule)."""
    for value, key in zip((radius_bottom, radius_top), keys):
        _positive(value, key)
    if not (np.isfinite(height) and height >= 0.0):
        raise InputError(f"must be finite and >= 0, got {height:g}", key="height")
    at = Placement(world_from_local, axis)
    at.check()
    r0, r1, z = radius_bottom, radius_top, 0.5 * height
    if height <= abs(r0 - r1):                  # one sphere holds the other (or a zero spine): a sphere
        return _sphere_like(at, [0.0, 0.0, -z if r0 >= r1 else z], max(r0, r1), material, name)
    s = at.scale
    if r0 == r1 and s is not None:
        return Capsule(at.point([0.0, 0.0, -z]), at.point([0.0, 0.0, z]), s * r0, material, name)
    balls = (_sphere_like(at, [0.0, 0.0, -z], r0, material, f"{name} bottom"),
             _sphere_like(at, [0.0, 0.0, z], r1, material, f"{name} top"))
    # the cone tangent to both spheres: its tangent circles at z_i + r_i sin(phi), radii r_i cos(phi)
    sin_phi = (r0 - r1) / height
    cos_phi = np.sqrt(1.0 - sin_phi * sin_phi)
    z0, z1 = -z + r0 * sin_phi, z + r1 * sin_phi
    shifted = Placement(np.eye(4))
    shifted.linear, shifted.offset = at.linear, at.point([0.0, 0.0, 0.5 * (z0 + z1)])
    middle = _axial(shifted, r0 * cos_phi, r1 * cos_phi, z1 - z0, material, f"{name} side", ("radiusBottom",
                                                                                             "radiusTop"))
    leaves, names, parts = list(balls), ["bottom", "top"], [Node("bottom"), Node("top")]
    if isinstance(middle, Csg):                 # the elliptic one: its two leaves, intersected
        leaves += list(middle.leaves)
        names += list(middle.names)
        parts.append(middle.tree)
    else:
        leaves.append(middle)
        names.append("side")
        parts.append(Node("side"))
    return Csg(tuple(leaves), tuple(names), Node("union", tuple(parts)), False, material, name)


def plane(world_from_local, axis, width, length, material, name):
    """USD's plane: a ``width`` x ``length`` rectangle about the origin, normal along ``axis``
    (width along x for axis Z or Y, z for X; length along y for Z or X, z for Y)."""
    _positive(width, "width")
    _positive(length, "length")
    m = np.asarray(world_from_local, dtype=np.float64)
    w_dir, l_dir = {"Z": (0, 1), "Y": (0, 2), "X": (2, 1)}[axis]
    at = Placement(m)
    at.check()
    e1 = at.linear[:, w_dir] * width
    e2 = at.linear[:, l_dir] * length
    return Parallelogram(at.offset - 0.5 * (e1 + e2), e1, e2, material, name)


def _positive(value, key):
    if not (np.isfinite(value) and value > 0.0):
        raise InputError(f"must be finite and > 0, got {value:g}", key=key)


__all__ = ["AXIS_FRAMES", "Placement", "capsule", "capsule_1", "cone", "cube", "cylinder", "cylinder_1", "plane",
           "sphere"]
