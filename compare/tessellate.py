"""Triangle meshes of the closed primitives and of CSG trees (the mesh path).

``leaf_mesh(primitive, segments)`` tessellates one closed primitive with
trimesh's own creators (icosphere, box, cylinder, revolve), ``segments``
being the facets around a circle (icosphere subdivisions follow from it).
``csg_mesh(csg, segments)`` combines the leaves' meshes by the CSG tree with
trimesh's booleans on the manifold3d engine. Quadrics clipped to boxes are
marching cubes of their implicit form on a grid of ``segments`` cells.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..primitives import Box, Cone, Cylinder, Parallelepiped, Quadric, Sphere, Tetrahedron


def icosphere_subdivisions(segments: int) -> int:
    """Subdivisions giving about ``segments`` edges around a great circle (5 * 2**s)."""
    return int(np.clip(np.round(np.log2(max(segments, 5) / 5.0)), 0, 7))


def leaf_mesh(leaf, segments: int = 64) -> trimesh.Trimesh:
    """A closed, outward-oriented triangle mesh of one closed primitive."""
    if isinstance(leaf, Sphere):
        return trimesh.creation.icosphere(icosphere_subdivisions(segments), leaf.radius).apply_translation(leaf.center)
    if isinstance(leaf, Box):
        m = np.eye(4)
        m[:3, :3] = leaf.rotation
        m[:3, 3] = leaf.center
        return trimesh.creation.box(extents=2.0 * leaf.half_extents, transform=m)
    if isinstance(leaf, Parallelepiped):
        m = np.eye(4)
        m[:3, :3] = leaf.edges.T
        m[:3, 3] = leaf.center
        mesh = trimesh.creation.box(extents=[1.0, 1.0, 1.0], transform=m)
        mesh.fix_normals()
        return mesh
    if isinstance(leaf, Tetrahedron):
        return trimesh.convex.convex_hull(np.asarray(leaf.vertices))
    if isinstance(leaf, Cylinder):
        return trimesh.creation.cylinder(leaf.radius, segment=np.stack([leaf.start, leaf.end]), sections=segments)
    if isinstance(leaf, Cone):
        length = float(np.linalg.norm(leaf.end - leaf.start))
        profile = np.array([[0.0, 0.0], [leaf.start_radius, 0.0], [leaf.end_radius, length], [0.0, length]])
        mesh = trimesh.creation.revolve(profile, sections=segments)
        z = (leaf.end - leaf.start) / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        m = np.eye(4)
        m[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
        m[:3, 3] = leaf.start
        return mesh.apply_transform(m)
    if isinstance(leaf, Quadric) and leaf.is_ellipsoid:
        center, axes = leaf.ellipsoid
        mesh = trimesh.creation.icosphere(icosphere_subdivisions(segments), 1.0)
        m = np.eye(4)
        m[:3, :3] = axes
        m[:3, 3] = center
        return mesh.apply_transform(m)
    if isinstance(leaf, Quadric):
        from .levels import _marching_quadric

        return _marching_quadric(leaf, max(16, min(256, segments)))       # a grid of ``segments`` cells
    raise NotImplementedError(f"no tessellation of {leaf.TYPE} {getattr(leaf, 'name', '')!r} yet")


def csg_mesh(csg, segments: int = 64) -> trimesh.Trimesh:
    """The CSG tree evaluated on the leaves' meshes (manifold3d booleans)."""
    meshes = {name: leaf_mesh(leaf, segments) for name, leaf in zip(csg.names, csg.leaves)}

    def build(node):
        if not node.args:
            return meshes[node.op]
        parts = [build(a) for a in node.args]
        op = {"union": trimesh.boolean.union, "intersection": trimesh.boolean.intersection,
              "difference": trimesh.boolean.difference}[node.op]
        return op(parts, engine="manifold")

    return build(csg.tree)
