"""What the kinds' mesh levels are made with, and how far a mesh is from its surface.

The levels are made the way a user would make them: trimesh's own creators
where they exist (icosphere and UV sphere, cylinder, revolution, box),
subdivision of a coarse mesh where the shape is exact at its first level,
marching cubes or squares of an implicit form (``skimage``) for clipped
quadrics and conics (in their own modules), and fast-simplification for the
decimated family. Every level is a ``(name, trimesh.Trimesh)`` pair with
outward normals, in a :class:`~gpuobjects.primitives.base.MeshLevels` that
builds each when it is first indexed (the helpers here give each level's
builder, a picklable ``functools.partial``). The heavy libraries are imported
where they are used, so that rendering never loads them.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from .base import MeshLevel, MeshLevels
from .geometry import basis

if TYPE_CHECKING:
    import trimesh

ICO_LEVELS = range(0, 9)
"""Icosphere subdivisions of the sphere and ellipsoid levels: 20 ... 1,310,720 triangles."""
SECTIONS = (4, 16, 64, 256, 1024, 4096, 16384, 65536, 262144)
"""Facets around the circle of the axial and circle levels."""
UV_RINGS = (4, 8, 16, 32, 64, 128, 256, 512)
"""Latitude rings of the UV-sphere family (twice as many longitudes)."""
SUBDIVISION_TARGET = 1.2e6
"""Subdivide a coarse mesh until about this many triangles (at least five steps)."""


def affine(axes, center) -> np.ndarray:
    """The 4 x 4 ``world_from_unit`` of columns ``axes`` (3, 3) at ``center``."""
    m = np.eye(4)
    m[:3, :3] = axes
    m[:3, 3] = center
    return m


def at_size(size: float, center, axes=None) -> np.ndarray:
    """The 4 x 4 that puts a mesh built at unit size about the origin (``axes``' frame, by default
    the world's) at ``size`` about ``center``. trimesh's creators merge vertices closer than
    ``tol.merge`` (1e-8) and drop faces thinner than it, absolute lengths, so a shape built at
    its own size of 1e-4 comes out empty (a cylinder, a torus): the kinds build theirs at unit
    size and move it with this (``tests/test_mesh_levels.py`` holds every kind's levels to one
    shape from 1e-9 to 1e9)."""
    return affine(size * (np.eye(3) if axes is None else np.asarray(axes, dtype=np.float64)), center)


def merge_digits(vertices) -> int:
    """The decimal digits a mesh's vertex merge rounds to: trimesh's own (``tol.merge``, 8) for a
    shape of unit size and larger, one more each time its extent is ten times smaller, so that a
    shape of 1e-6 keeps apart what one of 1 does."""
    import trimesh

    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    v = v[np.isfinite(v).all(axis=1)]
    digits = trimesh.util.decimal_to_digits(trimesh.tol.merge)
    extent = float(np.ptp(v, axis=0).max()) if len(v) else 0.0
    if 0.0 < extent < 1.0:
        digits += int(np.ceil(-np.log10(extent)))
    return digits


def merged(vertices, faces) -> trimesh.Trimesh:
    """``trimesh.Trimesh(vertices, faces, process=True)`` with the merge at the shape's own scale
    (:func:`merge_digits`): non-finite vertices dropped, coincident ones merged."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.remove_infinite_values()
    mesh.merge_vertices(digits_vertex=merge_digits(mesh.vertices))
    return mesh


def icosphere_subdivisions(segments: int) -> int:
    """Subdivisions giving about ``segments`` edges around a great circle (5 * 2**s)."""
    return int(np.clip(np.round(np.log2(max(segments, 5) / 5.0)), 0, 7))


def _subdivide(level: MeshLevel) -> trimesh.Trimesh:
    import trimesh

    v, f = trimesh.remesh.subdivide(level.mesh.vertices, level.mesh.faces)
    return trimesh.Trimesh(v, f, process=False)


def subdivided(mesh: trimesh.Trimesh, steps: int) -> MeshLevels:
    """``mesh`` and its ``steps`` successive midpoint subdivisions (exact for flat faces), each
    made from the one before when first indexed."""
    levels = [MeshLevel("subdiv 0", partial(_same, mesh))]
    for s in range(1, steps + 1):
        levels.append(MeshLevel(f"subdiv {s}", partial(_subdivide, levels[-1])))
    return MeshLevels(levels)


def _same(mesh):
    return mesh


def subdivision_steps(triangles: int, target: float = SUBDIVISION_TARGET) -> int:
    """Subdivisions (each x4 triangles) from ``triangles`` to about ``target``, at least five."""
    return int(max(5, np.floor(np.log(target / max(triangles, 1)) / np.log(4.0))))


def flat_levels(base: trimesh.Trimesh) -> MeshLevels:
    """A flat-faced shape's levels: its exact mesh, subdivided to about a million triangles."""
    return subdivided(base, subdivision_steps(len(base.faces)))


def _icosphere(subdivisions: int, world_from_unit) -> trimesh.Trimesh:
    import trimesh

    return trimesh.creation.icosphere(subdivisions, 1.0).apply_transform(world_from_unit)


def ellipsoid_levels(center, axes) -> MeshLevels:
    """Icospheres through ``center + axes @ u``, ``|u| = 1``."""
    m = affine(axes, center)
    return MeshLevels((f"icosphere {s}", partial(_icosphere, s, m)) for s in ICO_LEVELS)


def _uv_sphere(rings: int, world_from_unit) -> trimesh.Trimesh:
    import trimesh

    return trimesh.creation.uv_sphere(1.0, count=[rings, 2 * rings]).apply_transform(world_from_unit)


def uv_levels(center, axes) -> MeshLevels:
    """trimesh's UV spheres (latitude x longitude rings) through ``center + axes @ u``."""
    m = affine(axes, center)
    return MeshLevels((f"uv {n}x{2 * n}", partial(_uv_sphere, n, m)) for n in UV_RINGS)


def disk(center, radius, normal, n) -> trimesh.Trimesh:
    """A regular ``n``-gon fan inscribed in the circle."""
    import trimesh

    e1, e2 = basis(normal / np.linalg.norm(normal))
    ang = np.arange(n) * 2.0 * np.pi / n
    ring = center + radius * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    verts = np.vstack([center, ring])
    faces = np.stack([np.zeros(n, dtype=int), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n], axis=1)
    return trimesh.Trimesh(verts, faces, process=False)


def decimation_levels(levels) -> list[tuple[str, trimesh.Trimesh]]:
    """The densest of ``levels`` decimated by fast-simplification to the other
    levels' triangle counts, each count it reaches once, then the densest itself
    (named "(source)"). Asked for fewer triangles than it can reach, it stops at
    the same mesh for several targets (the superquadric's 327,680: 1,462 for 20,
    80, 320 and 1,280): that mesh is one level, not one per target."""
    import trimesh

    import fast_simplification

    densest = levels[-1][1]
    out = []
    reached = set()
    for _, mesh in levels[:-1]:
        ratio = 1.0 - len(mesh.faces) / len(densest.faces)
        if ratio <= 0.0:
            continue
        v, f = fast_simplification.simplify(densest.vertices.astype(np.float32), densest.faces.astype(np.int64),
                                            target_reduction=float(ratio))
        if len(f) in reached:
            continue
        reached.add(len(f))
        out.append((f"decimated to {len(f)}", trimesh.Trimesh(v.astype(np.float64), f, process=False)))
    out.append((f"{levels[-1][0]} (source)", densest))
    return out


def pick_levels(obj, budgets) -> list[tuple[str, trimesh.Trimesh]]:
    """Per triangle budget, the subdivision level of ``obj`` nearest it (on a log
    scale, the coarser on a tie), each level once, in the budgets' order (``zoom --levels``,
    ``view``). Levels run coarse to fine, so none past the first of at least the budget's
    triangles is nearer: those are neither looked at nor built (:meth:`MeshLevels.until`)."""
    levels = obj.mesh_levels()
    chosen = {}
    for budget in budgets:
        name, mesh = min(levels.until(budget), key=lambda lv: abs(np.log(len(lv[1].faces) / budget)))
        chosen.setdefault(name, mesh)
    return list(chosen.items())


# -- how far a mesh is from the surface ------------------------------------------------
def geometric_error(obj, mesh, samples=20000, seed=0) -> tuple[float, float]:
    """(max, mean) two-sided distance between ``mesh`` and ``obj``'s surface, world
    units: mesh vertices and face centres to the surface (``obj.distance``), and
    points of the surface to the mesh (:func:`distance_to_mesh`): twin hits of
    16,384 random rays (not grazing ones), and the surface's edge beside each open
    edge of the mesh (:func:`edge_samples`), where a flat level's largest gap lies
    (a circle's segments beyond its n-gon). The edge samples count in the max
    alone: the mean is over the vertices, centres and ray hits, which spread over
    the surface, not its edge."""
    rng = np.random.default_rng(seed)
    pts = np.vstack([mesh.vertices, mesh.triangles_center])
    if len(pts) > samples:
        pts = pts[rng.choice(len(pts), samples, replace=False)]
    d_mesh = obj.distance(pts)
    lo, hi = obj.bounds()
    center, radius = 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo)
    d = rng.normal(size=(RAYS, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = center - 3.0 * radius * d + 0.6 * radius * rng.uniform(-1, 1, (RAYS, 3))
    t, normal, _ = obj.first_hit(o, d, np.zeros(len(o)), np.full(len(o), 10.0 * radius))
    if len(mesh.faces) == 0:        # an empty mesh: exact for an empty solid (a CSG whose shapes miss)
        return (np.inf, np.inf) if np.isfinite(t).any() else (0.0, 0.0)
    # a grazing hit is off the surface by its rounding over the cosine: 1e-16 |t| / cos
    hit = np.isfinite(t) & (np.abs(np.einsum("ij,ij->i", d, np.nan_to_num(normal))) >= GRAZING)
    # one distance query (one tree) for the ray hits and the edge samples
    d_true = distance_to_mesh(mesh, np.vstack([o[hit] + t[hit, None] * d[hit], edge_samples(obj, mesh, rng)]))
    d_true, d_edge = d_true[:hit.sum()], d_true[hit.sum():]
    both = np.concatenate([d_mesh[np.isfinite(d_mesh)], d_true])
    return float(max(both.max(), d_edge.max(initial=0.0))), float(both.mean())


RAYS = 16384
"""Random rays whose twin hits sample the surface in :func:`geometric_error`."""
GRAZING = 0.05
"""The least |cos| between such a ray and the surface's normal for its hit to count."""


def edge_samples(obj, mesh, rng, edges=1024, steps=48) -> np.ndarray:
    """Points of ``obj``'s surface on its edge beside the mesh's open edges.

    From a quarter, half and three quarters along each open edge (at most
    ``edges`` of them, chosen at random), the twin is probed along the face's
    normal at points stepped outward in the face's plane, and the step where
    its hits end is bisected (``steps`` times, from one edge length out): the
    last hit is a point of the surface within 2^-steps edge lengths of where it
    ends. An edge whose start misses (the mesh overshoots there) or whose far end
    still hits gives its probes' hits alone. A closed mesh has none."""
    import trimesh

    open_ = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    if len(open_) == 0:
        return np.zeros((0, 3))
    if len(open_) > edges:
        open_ = rng.choice(open_, edges, replace=False)
    a, b = mesh.vertices[mesh.edges[open_, 0]], mesh.vertices[mesh.edges[open_, 1]]
    face = mesh.edges_face[open_]
    n = mesh.face_normals[face]
    length = np.linalg.norm(b - a, axis=1)
    out = np.cross(b - a, n)
    out /= np.maximum(np.linalg.norm(out, axis=1), 1e-300)[:, None]
    out *= np.where(np.einsum("ij,ij->i", out, a - mesh.triangles_center[face]) < 0, -1.0, 1.0)[:, None]
    frac = np.array([0.25, 0.5, 0.75])
    q = (a[:, None] + frac[None, :, None] * (b - a)[:, None]).reshape(-1, 3)
    n, out, length = (np.repeat(x, len(frac), axis=0) for x in (n, out, length))
    ok = length > 0

    def probe(s):
        """The twin's hit along -n through q + s out, within an edge length of the plane."""
        o = q + s[:, None] * out + length[:, None] * n
        t, _, _ = obj.first_hit(o, -n, np.zeros(len(o)), 2.0 * length)
        hit = np.isfinite(t) & ok
        return hit, o - np.where(hit, t, 0.0)[:, None] * n

    near, p_near = probe(np.zeros(len(q)))
    far, p_far = probe(length)
    found = [p_near[near & far], p_far[near & far]]
    inside, lo, hi, last = near & ~far, np.zeros(len(q)), length.copy(), p_near
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        hit, p = probe(mid)
        step = inside & hit
        lo, last = np.where(step, mid, lo), np.where(step[:, None], p, last)
        hi = np.where(inside & ~hit, mid, hi)
    found.append(last[inside])
    return np.vstack(found)


def distance_to_mesh(mesh, points) -> np.ndarray:
    """Distance from points to a triangle mesh: the nearest triangle by libigl's
    AABB tree (``igl.point_mesh_squared_distance``), then the distance to it and
    to the triangles sharing its edges by :func:`point_triangle_distance`.
    libigl's own distance (and trimesh's closest point) solve for barycentric
    coordinates, which loses accuracy as 1/sin^2 of a sliver's angle: a point
    inside a 65,536-gon's fan triangle reads 3e-9 off it. So the distance is
    exact to the triangles looked at, and libigl's pick among triangles within
    its own rounding of each other is the one thing taken on trust."""
    import igl

    points = np.ascontiguousarray(points, dtype=np.float64)
    if len(points) == 0:
        return np.zeros(0)
    _, nearest, _ = igl.point_mesh_squared_distance(points, np.ascontiguousarray(mesh.vertices, dtype=np.float64),
                                                    np.ascontiguousarray(mesh.faces, dtype=np.int64))
    cand = np.hstack([nearest[:, None], _edge_neighbours(mesh)[nearest]])
    tri = mesh.triangles[cand].reshape(-1, 3, 3)
    return point_triangle_distance(tri, np.repeat(points, cand.shape[1], axis=0)).reshape(len(points), -1).min(axis=1)


def _edge_neighbours(mesh) -> np.ndarray:
    """(F, 3) the faces sharing an edge with each face (the face itself where fewer)."""
    neighbours = np.tile(np.arange(len(mesh.faces))[:, None], (1, 3))
    pairs = np.asarray(mesh.face_adjacency)
    if len(pairs):
        both = np.vstack([pairs, pairs[:, ::-1]])
        both = both[np.argsort(both[:, 0], kind="stable")]
        slot = np.arange(len(both)) - np.searchsorted(both[:, 0], both[:, 0])
        keep = slot < 3
        neighbours[both[keep, 0], slot[keep]] = both[keep, 1]
    return neighbours


def point_triangle_distance(tri, points) -> np.ndarray:
    """(N,) distance from each point to its triangle (N, 3, 3), from orientation
    tests and segment distances alone, so a sliver loses nothing: inside the
    triangle's prism, the distance to its plane; else to the nearest edge."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    inside = nn > 0
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, points - u), n) >= 0
    plane = np.abs(np.einsum("ij,ij->i", points - a, n)) / np.where(nn > 0, nn, 1.0)
    edge = np.full(len(points), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        ee = np.einsum("ij,ij->i", e, e)
        s = np.clip(np.einsum("ij,ij->i", points - u, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        edge = np.minimum(edge, np.linalg.norm(points - (u + s[:, None] * e), axis=1))
    return np.where(inside, plane, edge)


__all__ = ["GRAZING", "ICO_LEVELS", "RAYS", "SECTIONS", "UV_RINGS", "affine", "decimation_levels", "disk",
           "distance_to_mesh", "edge_samples", "ellipsoid_levels", "flat_levels", "geometric_error",
           "icosphere_subdivisions", "pick_levels", "point_triangle_distance", "subdivided", "subdivision_steps",
           "uv_levels"]
