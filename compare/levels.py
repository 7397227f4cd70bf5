"""Mesh levels of every primitive: the tessellations the mesh path draws.

``subdivision_levels(obj)`` gives at least six meshes spanning about 1e1 to
1e6 triangles, made the way a user would make them: trimesh's own creators
where they exist (icosphere and UV sphere for spheres and ellipsoids,
cylinder, cone by revolution, box), the faces of the planar polytopes
subdivided (parallelepiped, tetrahedron, triangle, parallelogram: exact at
their first level), a polygon fan for the circle, marching cubes of the
implicit form with every vertex moved onto the surface for clipped quadrics
and marching squares for conics (``skimage``), refined beyond the grids by
subdivision with the new points moved onto the surface or curve, and
manifold3d booleans for CSG objects.
``decimation_levels(obj)`` derives a second family from the densest mesh
with fast-simplification, so subdivision and decimation can be compared.

Every level is a (name, trimesh.Trimesh) pair with outward normals.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..primitives import (Box, Circle, Cone, Conic, Csg, Cylinder, Parallelepiped, Parallelogram, Quadric, Sphere,
                          Tetrahedron, Triangle)
from .tessellate import csg_mesh, leaf_mesh

ICO_LEVELS = range(0, 9)                            # 20 ... 1,310,720 triangles
SECTIONS = (4, 16, 64, 256, 1024, 4096, 16384, 65536, 262144)


def _subdivided(mesh: trimesh.Trimesh, steps: int) -> list[tuple[str, trimesh.Trimesh]]:
    out = [("subdiv 0", mesh)]
    v, f = mesh.vertices, mesh.faces
    for s in range(1, steps + 1):
        v, f = trimesh.remesh.subdivide(v, f)
        out.append((f"subdiv {s}", trimesh.Trimesh(v, f, process=False)))
    return out


def _steps_to(triangles: int, target: float = 1.2e6) -> int:
    return int(max(5, np.floor(np.log(target / max(triangles, 1)) / np.log(4.0))))


def _project_to_quadric(q: Quadric, v: np.ndarray, iterations: int = 3) -> np.ndarray:
    """Newton steps along the gradient onto f = 0 (the implicit form)."""
    a, b = q.matrix[:3, :3], q.matrix[:3, 3]
    for _ in range(iterations):
        f = q.f(v)
        g = 2.0 * (v @ a + b)
        gg = np.einsum("ij,ij->i", g, g)
        v = v - (f / np.where(gg > 0, gg, 1.0))[:, None] * g
    return v


def _marching_quadric(q: Quadric, n: int) -> trimesh.Trimesh:
    """Marching cubes of max(f / |grad f|, box distance) on an n^3 grid, lateral vertices projected."""
    from skimage.measure import marching_cubes

    lo, hi = q.bounds_box
    pad = 0.02 * (hi - lo)
    lo, hi = lo - pad, hi + pad
    axes = [np.linspace(lo[i], hi[i], n) for i in range(3)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    a, b = q.matrix[:3, :3], q.matrix[:3, 3]
    f = q.f(x) / np.maximum(np.linalg.norm(2.0 * (x @ a + b), axis=1), 1e-12)
    blo, bhi = q.bounds_box
    box = np.max(np.maximum(blo - x, x - bhi), axis=1)
    field = np.maximum(f, box) if q.capped else f
    spacing = tuple((hi - lo) / (n - 1))
    verts, faces, _, _ = marching_cubes(field.reshape(n, n, n), 0.0, spacing=spacing)
    verts = verts + lo
    on_box = np.max(np.maximum(blo - verts, verts - bhi), axis=1) > -1e-9 * np.abs(hi - lo).max()
    moved = verts.copy()
    projected = _project_to_quadric(q, verts[~on_box])
    # Newton from a vertex near an edge of the box may run to another part
    # of the quadric: keep only steps within a grid cell.
    cell = float(np.max(spacing))
    near = np.linalg.norm(projected - verts[~on_box], axis=1) <= cell
    moved[np.flatnonzero(~on_box)[near]] = projected[near]
    mesh = trimesh.Trimesh(moved, faces[:, ::-1], process=True)
    mesh.fix_normals()
    return mesh


def _conic_mesh(c: Conic, n: int, refine: int = 1) -> trimesh.Trimesh:
    """The conic's region on an n x n grid of its rectangles by marching squares, triangulated
    as a fan of each contour around its centroid (regions are star-shaped from it here).
    ``refine`` > 1 splits every contour edge that many times and moves the new
    points onto the conic (Newton along the gradient of f), so levels beyond
    what a grid can hold stay on the curve."""
    from skimage.measure import find_contours

    tris = []
    for mid, a, b in c._bounding_rect():
        half = np.abs(a) + np.abs(b)
        lo, hi = mid - 1.02 * half, mid + 1.02 * half
        xs = np.linspace(lo[0], hi[0], n)
        ys = np.linspace(lo[1], hi[1], n)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        field = np.maximum(c.f(gx.ravel(), gy.ravel()).reshape(n, n), -1.0)
        if c.extent is not None:
            ex, ey = c.extent
            field = np.maximum(field, np.maximum(np.abs(gx) - ex, np.abs(gy) - ey))
        for contour in find_contours(field, 0.0):
            px = lo[0] + contour[:, 0] * (hi[0] - lo[0]) / (n - 1)
            py = lo[1] + contour[:, 1] * (hi[1] - lo[1]) / (n - 1)
            if refine > 1:
                s = np.arange(refine) / refine
                px = np.concatenate([(1 - s) * a + s * b for a, b in zip(px[:-1], px[1:])] + [px[-1:]])
                py = np.concatenate([(1 - s) * a + s * b for a, b in zip(py[:-1], py[1:])] + [py[-1:]])
                px, py = _onto_conic(c, px, py)
            cx, cy = px.mean(), py.mean()
            for i in range(len(px) - 1):
                tris.append([(cx, cy), (px[i], py[i]), (px[i + 1], py[i + 1])])
    tris = np.asarray(tris)
    world = c.origin + tris[..., :1] * c.u + tris[..., 1:] * c.v
    mesh = trimesh.Trimesh(world.reshape(-1, 3), np.arange(3 * len(tris)).reshape(-1, 3), process=True)
    normal = np.cross(c.u, c.v)
    flip = mesh.face_normals @ normal < 0
    mesh.faces[flip] = mesh.faces[flip][:, ::-1]
    return mesh


def _onto_conic(c: Conic, x, y, iterations=3):
    """Points moved onto f(x, y) = 0 along the gradient, except where the
    extent's box edge is nearer (those stay: they are the region's border)."""
    m = c.matrix
    for _ in range(iterations):
        f = c.f(x, y)
        gx = 2.0 * (m[0, 0] * x + m[0, 1] * y + m[0, 2])
        gy = 2.0 * (m[0, 1] * x + m[1, 1] * y + m[1, 2])
        gg = np.where(gx * gx + gy * gy > 0, gx * gx + gy * gy, 1.0)
        nx, ny = x - f * gx / gg, y - f * gy / gg
        if c.extent is not None:
            ex, ey = c.extent
            border = (np.abs(x) >= ex * (1 - 1e-9)) | (np.abs(y) >= ey * (1 - 1e-9))
            nx, ny = np.where(border, x, nx), np.where(border, y, ny)
        x, y = nx, ny
    return x, y


def _refined_quadric(q: Quadric, n: int, steps: int) -> trimesh.Trimesh:
    """The grid-n marching-cubes mesh subdivided ``steps`` times, new lateral vertices projected."""
    mesh = _marching_quadric(q, n)
    v, f = mesh.vertices, mesh.faces
    lo, hi = q.bounds_box
    for _ in range(steps):
        v, f = trimesh.remesh.subdivide(v, f)
        on_box = np.max(np.maximum(lo - v, v - hi), axis=1) > -1e-9 * np.abs(hi - lo).max()
        projected = _project_to_quadric(q, v[~on_box])
        near = np.linalg.norm(projected - v[~on_box], axis=1) <= np.max(hi - lo) / n
        idx = np.flatnonzero(~on_box)[near]
        v[idx] = projected[near]
    return trimesh.Trimesh(v, f, process=False)


def _disk(center, radius, normal, n) -> trimesh.Trimesh:
    from ..primitives.base import basis

    e1, e2 = basis(normal / np.linalg.norm(normal))
    ang = np.arange(n) * 2.0 * np.pi / n
    ring = center + radius * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    verts = np.vstack([center, ring])
    faces = np.stack([np.zeros(n, dtype=int), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n], axis=1)
    return trimesh.Trimesh(verts, faces, process=False)


def subdivision_levels(obj) -> list[tuple[str, trimesh.Trimesh]]:
    """At least six meshes of ``obj``, coarse to fine, about 1e1 to 1e6 triangles."""
    if isinstance(obj, Sphere) or (isinstance(obj, Quadric) and obj.is_ellipsoid):
        if isinstance(obj, Sphere):
            center, axes = obj.center, obj.radius * np.eye(3)
        else:
            center, axes = obj.ellipsoid
        m = np.eye(4)
        m[:3, :3] = axes
        m[:3, 3] = center
        return [(f"icosphere {s}", trimesh.creation.icosphere(s, 1.0).apply_transform(m)) for s in ICO_LEVELS]
    if isinstance(obj, (Cylinder, Cone)):
        return [(f"{n} sections", leaf_mesh(obj, n)) for n in SECTIONS]
    if isinstance(obj, (Box, Parallelepiped, Tetrahedron)):
        base = leaf_mesh(obj, 0)
        return _subdivided(base, _steps_to(len(base.faces)))
    if isinstance(obj, (Triangle, Parallelogram)):
        v = _planar_vertices(obj)
        faces = [[0, 1, 2]] if len(v) == 3 else [[0, 1, 2], [0, 2, 3]]
        base = trimesh.Trimesh(v, faces, process=False)
        return _subdivided(base, _steps_to(len(base.faces)))
    if isinstance(obj, Circle):
        return [(f"{n}-gon", _disk(obj.center, obj.radius, obj.normal, n)) for n in SECTIONS]
    if isinstance(obj, Quadric):
        return [(f"grid {n}", _marching_quadric(obj, n)) for n in (8, 16, 32, 64, 128, 256)] + \
            [("grid 256 subdivided", _refined_quadric(obj, 256, 1))]
    if isinstance(obj, Conic):
        return [(f"grid {n}", _conic_mesh(obj, n)) for n in (8, 32, 128, 512, 2048, 8192)] + \
            [(f"grid 512 x {k} on the curve", _conic_mesh(obj, 512, k)) for k in (16, 64, 256)]
    if isinstance(obj, Csg):
        return [(f"{n} segments", csg_mesh(obj, n)) for n in (8, 16, 32, 64, 128, 256)]
    raise NotImplementedError(f"no mesh levels for {obj.TYPE}")


def _planar_vertices(obj):
    if isinstance(obj, Triangle):
        return np.asarray(obj.vertices)
    c, e1, e2 = obj.corner, obj.edge1, obj.edge2
    return np.stack([c, c + e1, c + e1 + e2, c + e2])


def uv_sphere_levels(obj) -> list[tuple[str, trimesh.Trimesh]]:
    """trimesh's UV spheres (latitude x longitude rings) for spheres and ellipsoids."""
    if isinstance(obj, Sphere):
        center, axes = obj.center, obj.radius * np.eye(3)
    elif isinstance(obj, Quadric) and obj.is_ellipsoid:
        center, axes = obj.ellipsoid
    else:
        return []
    m = np.eye(4)
    m[:3, :3] = axes
    m[:3, 3] = center
    return [(f"uv {n}x{2 * n}", trimesh.creation.uv_sphere(1.0, count=[n, 2 * n]).apply_transform(m))
            for n in (4, 8, 16, 32, 64, 128, 256, 512)]


def decimation_levels(obj, levels=None) -> list[tuple[str, trimesh.Trimesh]]:
    """The densest subdivision level decimated by fast-simplification to the
    other levels' triangle counts."""
    import fast_simplification

    levels = levels or subdivision_levels(obj)
    densest = levels[-1][1]
    out = []
    for name, mesh in levels[:-1]:
        ratio = 1.0 - len(mesh.faces) / len(densest.faces)
        if ratio <= 0.0:
            continue
        v, f = fast_simplification.simplify(densest.vertices.astype(np.float32), densest.faces.astype(np.int64),
                                            target_reduction=float(ratio))
        out.append((f"decimated to {len(f)}", trimesh.Trimesh(v.astype(np.float64), f, process=False)))
    out.append((f"{levels[-1][0]} (source)", densest))
    return out
