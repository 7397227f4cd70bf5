"""Polygon meshes: any file trimesh loads, with an optional ``transform``.

GPU layout: interleaved float32 position (relative to the mesh's float64
anchor, the centre of its object-space bounds) and normal, 24 bytes per
vertex, plus uint32 indices. ``world_from_object`` and the anchor are folded
into ``view_from_object`` on the CPU in float64.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..fields import Fields
from ..lighting import Material


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh.

    Parameters
    ----------
    vertices : (V, 3) float64, object space
    faces : (F, 3) int64, counter-clockwise seen from outside
    normals : (V, 3) float64, object space, unit
    world_from_object : (4, 4) float64
    double_sided : bool
        Both sides drawn (the default); False draws only the faces seen from the side their
        counter-clockwise winding faces (back faces culled, USD's ``doubleSided = false``).
        Either way the mesh casts shadows from both sides (docs/shadows.md).
    """

    TYPE = "mesh"
    GPU_OBJECT = False
    DRAWN_BY = "mesh"
    MESH_LEVELS = False

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    world_from_object: np.ndarray = field(default_factory=lambda: np.eye(4))
    material: Material = field(default_factory=Material)
    name: str = ""
    double_sided: bool = True

    def __post_init__(self):
        v = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        f = np.ascontiguousarray(self.faces, dtype=np.int64).reshape(-1, 3)
        n = np.ascontiguousarray(self.normals, dtype=np.float64).reshape(-1, 3)
        m = np.asarray(self.world_from_object, dtype=np.float64).reshape(4, 4)
        if len(f) == 0:
            raise InputError("mesh has no triangles", key="file")
        if not np.all(np.isfinite(v)):
            raise InputError("mesh has non-finite vertices", key="file")
        if f.min() < 0 or f.max() >= len(v):
            raise InputError("mesh faces index missing vertices", key="file")
        if not np.allclose(m[3], [0, 0, 0, 1]) or abs(np.linalg.det(m[:3, :3])) < 1e-300:
            raise InputError("must be an invertible affine 4x4 matrix with last row [0, 0, 0, 1]",
                             key="transform")
        for name, value in (("vertices", v), ("faces", f), ("normals", n), ("world_from_object", m)):
            object.__setattr__(self, name, value)

    @classmethod
    def from_trimesh(cls, mesh, world_from_object=None, material=None, name=""):
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), vertex_normals(mesh),
                   np.eye(4) if world_from_object is None else world_from_object,
                   material or Material(), name)

    @classmethod
    def from_level(cls, mesh, material=None, name="") -> "Mesh":
        """A mesh level as the mesh path draws it: smooth vertex normals, split where faces
        meet at :data:`CREASE` or more, so a cylinder's rim or a box's edges are not rounded by
        averaged normals, and none at a cone's apex or a polytope's corner (:func:`smooth_shaded`)."""
        import trimesh

        # shaded at about unit size, scaled by a power of two (exact both ways): trimesh tells a
        # face's normal, and so the angles between faces, in absolute tolerances, and a level of
        # 1e-9 had none. The face normals a level was made with (unit vectors) are kept.
        k = unit_exponent(mesh.vertices)
        given = mesh.face_normals if "face_normals" in mesh._cache else None
        unit = trimesh.Trimesh(np.ldexp(np.asarray(mesh.vertices, dtype=np.float64), k), mesh.faces,
                               face_normals=given, process=False)
        vertices, faces, normals = smooth_shaded(unit)
        return cls(np.ldexp(vertices, -k), faces, normals, np.eye(4), material or Material(), name)

    # -- GPU ------------------------------------------------------------------
    @functools.cached_property
    def anchor(self) -> np.ndarray:
        return 0.5 * (self.vertices.min(axis=0) + self.vertices.max(axis=0))

    def pack(self) -> tuple[np.ndarray, np.ndarray]:
        """Interleaved (V, 6) float32 position-anchor + normal, and (F, 3) uint32 indices."""
        data = np.empty((len(self.vertices), 6), dtype=np.float32)
        data[:, :3] = self.vertices - self.anchor
        data[:, 3:] = self.normals
        return data, self.faces.astype(np.uint32)

    @functools.cached_property
    def longest_edge(self) -> float:
        """The longest edge of its faces in world space (0 without faces): how wide a triangle
        can be on screen (``MeshPass.clips``)."""
        if len(self.faces) == 0:
            return 0.0
        tri = self.world_triangles()
        return float(np.sqrt((np.diff(tri[:, [0, 1, 2, 0]], axis=1) ** 2).sum(-1).max()))

    def face_planes(self) -> np.ndarray:
        """(F, 4) float64: each face's plane (n, -n . v0) in the object's space less the
        :attr:`anchor`, as :meth:`pack` places the vertices (n unit, zero for a degenerate
        face): where a frame zoomed past float32 finds its shaded points in double
        (``SHADOW_PRECISE`` in passes/mesh.frag)."""
        v = self.vertices - self.anchor
        p0, p1, p2 = (v[self.faces[:, k]] for k in range(3))
        n = np.cross(p1 - p0, p2 - p0)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.divide(n, length, out=np.zeros_like(n), where=length > 0.0)
        return np.ascontiguousarray(np.concatenate([n, -np.einsum("fk,fk->f", n, p0)[:, None]], axis=1))

    @property
    def normal_world_from_object(self) -> np.ndarray:
        return np.linalg.inv(self.world_from_object[:3, :3]).T

    @property
    def mirrored(self) -> bool:
        """The transform turns handedness: counter-clockwise faces appear clockwise in world space."""
        return bool(np.linalg.det(self.world_from_object[:3, :3]) < 0.0)

    # -- twin -----------------------------------------------------------------
    def world_triangles(self) -> np.ndarray:
        """(F, 3, 3) float64 triangle corners in world space."""
        m = self.world_from_object
        world = self.vertices @ m[:3, :3].T + m[:3, 3]
        return world[self.faces]

    def bounds(self):
        tri = self.world_triangles().reshape(-1, 3)
        return tri.min(axis=0), tri.max(axis=0)

    def instance_albedo(self, origins, dirs, t_min, t_max):
        """None: a mesh has its material's one colour (GpuObject.instance_albedo)."""
        return None

    def first_hit(self, origins, dirs, t_min, t_max, chunk_pairs=4_000_000):
        """Möller-Trumbore in float64 over all triangles.

        Returns ``t`` (R,), the interpolated unit shading normal (R, 3) and
        the unit geometric normal (R, 3), which decides the facing as
        ``gl_FrontFacing`` does on the GPU.
        """
        tri = self.world_triangles()
        wn = self.normals @ self.normal_world_from_object.T
        vn = wn[self.faces]                                            # (F, 3, 3)
        n_rays = len(origins)
        best_t = np.full(n_rays, np.inf)
        best_f = np.full(n_rays, -1, dtype=np.int64)
        best_uv = np.zeros((n_rays, 2))
        step = max(1, chunk_pairs // max(1, n_rays))
        for start in range(0, len(tri), step):
            p0, p1, p2 = (tri[start:start + step, k][None] for k in range(3))   # (1, T, 3)
            e1, e2 = p1 - p0, p2 - p0
            d = dirs[:, None, :]
            pvec = np.cross(d, e2)
            det = np.einsum("rtk,rtk->rt", np.broadcast_to(e1, pvec.shape), pvec)
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / det
                s = origins[:, None, :] - p0
                u = np.einsum("rtk,rtk->rt", s, pvec) * inv
                qvec = np.cross(s, e1)
                v = np.einsum("rtk,rtk->rt", np.broadcast_to(d, qvec.shape), qvec) * inv
                t = np.einsum("rtk,rtk->rt", np.broadcast_to(e2, qvec.shape), qvec) * inv
                ok = (det != 0.0) & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0)
                if not self.double_sided:   # the front side only: det > 0 is a counter-clockwise face
                    ok &= (det < 0.0) if self.mirrored else (det > 0.0)
                ok &= (t >= t_min[:, None]) & (t <= t_max[:, None])
            t = np.where(ok, t, np.inf)
            k = np.argmin(t, axis=1)
            tk = t[np.arange(n_rays), k]
            better = tk < best_t
            best_t[better] = tk[better]
            best_f[better] = start + k[better]
            best_uv[better, 0] = u[better, k[better]]
            best_uv[better, 1] = v[better, k[better]]
        normal = np.full((n_rays, 3), np.nan)
        geometric = np.full((n_rays, 3), np.nan)
        hit = best_f >= 0
        fi = best_f[hit]
        u, v = best_uv[hit, 0], best_uv[hit, 1]
        n = (1.0 - u - v)[:, None] * vn[fi, 0] + u[:, None] * vn[fi, 1] + v[:, None] * vn[fi, 2]
        normal[hit] = n / np.linalg.norm(n, axis=-1, keepdims=True)
        g = np.cross(tri[fi, 1] - tri[fi, 0], tri[fi, 2] - tri[fi, 0])
        geometric[hit] = g / np.linalg.norm(g, axis=-1, keepdims=True)
        return best_t, normal, geometric

    # -- scene ----------------------------------------------------------------
    @classmethod
    def from_fields(cls, f: Fields, context) -> "Mesh":
        import trimesh

        material = context.material(f)
        path = f.path("file")
        transform = f.matrix("transform", (4, 4), default=None)
        name = f.string("name", "")
        f.finish()
        try:
            loaded = load_mesh_file(path)
        except Exception as exc:  # trimesh raises many types for unreadable files
            raise f.error("file", f"trimesh cannot load {path}: {exc}") from None
        if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
            raise f.error("file", f"{path} holds no triangles")
        try:
            return cls.from_trimesh(loaded, transform, material, name)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where) from None


def vertex_normals(mesh) -> np.ndarray:
    """``mesh.vertex_normals``, trimesh's own where the mesh carries them, else computed on the
    mesh scaled by a power of two to about unit size: trimesh gives no normal to a face whose
    cross product is under an absolute 1e-13, so every face of a mesh of 1e-9 had none. The
    normals are weighted by the faces' angles, which a power-of-two scale leaves bit for bit."""
    import trimesh

    if "vertex_normals" in mesh._cache:     # given with the mesh (trimesh keeps no other record)
        return np.asarray(mesh.vertex_normals)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    given = mesh.face_normals if "face_normals" in mesh._cache else None
    unit = trimesh.Trimesh(np.ldexp(v, unit_exponent(v)), mesh.faces, face_normals=given, process=False)
    return np.asarray(unit.vertex_normals)


CREASE = np.radians(20.0)
"""Faces meeting at this angle or more are shaded apart (trimesh's smooth shading's default)."""
CONE_POINT = np.radians(45.0)
"""A vertex where a face's normal lies this far or more from the vertex's smoothed normal has
none (a cone's apex, a polytope's corner): each face meeting there keeps its own normal at it."""


def smooth_shaded(mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices, faces, vertex normals) of ``mesh`` (a trimesh) smooth shaded: trimesh's
    ``smooth_shade`` (faces that meet at less than :data:`CREASE` share their vertices and an
    averaged normal; faces meeting at more are parted), then one mending.

    At a point no normal belongs to, the normal trimesh averages there is far from every face's
    that meets at it, and it tilts their shading whatever the mesh's resolution: at a cone's apex
    the side faces meet smoothly each with the next and turn about it, so the average is the
    axis; at a polytope's corner, where trimesh keeps a mesh whole when no two of its faces meet
    smoothly (a tetrahedron), the average is the corner's diagonal. Where a face's normal lies
    :data:`CONE_POINT` or more from its vertex's, that vertex is given one copy per face meeting
    there, with the face's normal. An icosphere of 20 faces, which trimesh keeps whole too, is
    left smooth: its vertices' normals are the sphere's, 37 degrees from its faces'.

    A mesh with no such vertex comes back as trimesh shades it."""
    import trimesh

    shaded = trimesh.graph.smooth_shade(mesh, angle=CREASE) if len(mesh.faces) > 1 else mesh
    vertices, faces = np.asarray(shaded.vertices, dtype=np.float64), np.asarray(shaded.faces, dtype=np.int64)
    normals = np.asarray(shaded.vertex_normals, dtype=np.float64)
    face_normals = np.asarray(shaded.face_normals, dtype=np.float64)
    real = np.linalg.norm(face_normals, axis=1) > 0.5          # a degenerate face's normal is zero
    cosines = np.einsum("fk,fck->fc", face_normals, normals[faces])
    apart = np.zeros(len(vertices), dtype=bool)
    apart[faces[real][cosines[real] <= np.cos(CONE_POINT)]] = True
    if not apart.any():
        return vertices, faces, normals
    corners = apart[faces]                                      # (F, 3): the corners to copy
    copied = faces[corners]
    faces = faces.copy()
    faces[corners] = len(vertices) + np.arange(len(copied))
    vertices = np.concatenate([vertices, vertices[copied]])
    normals = np.concatenate([normals, face_normals[np.nonzero(corners)[0]]])
    used = np.zeros(len(vertices), dtype=bool)                 # the parted vertices' originals go
    used[faces] = True
    index = np.cumsum(used) - 1
    return vertices[used], index[faces], normals[used]


def unit_exponent(vertices) -> int:
    """The power of two that brings the vertices' extent nearest 1 (0 for none, or none finite)."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    v = v[np.isfinite(v).all(axis=1)]
    extent = float(np.ptp(v, axis=0).max()) if len(v) else 0.0
    return -int(np.round(np.log2(extent))) if extent > 0.0 else 0


def load_mesh_file(path):
    """``trimesh.load(path, force="mesh", process=True)``, its coincident vertices merged at the
    file's own scale (:func:`~gpuobjects.primitives.meshing.merge_digits`, as the kinds' mesh
    levels are): trimesh's own merge rounds to ``tol.merge`` (1e-8) whatever the size, which
    collapses a mesh modelled at 1e-9. A file of unit size and larger loads exactly as trimesh
    loads it; a smaller one is read again with ``tol.merge`` at its scale, so that its vertex
    normals and texture coordinates still split vertices as trimesh's loader has them."""
    import trimesh

    from .meshing import merge_digits

    loaded = trimesh.load(path, force="mesh", process=True)
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.vertices) and np.ptp(loaded.vertices, axis=0).max() >= 1.0:
        return loaded
    # smaller than unit size: its scale from the merged vertices where the merge kept it (an
    # extent a thousand times the merge's step), else as the file has it
    unit = trimesh.util.decimal_to_digits(trimesh.tol.merge)
    kept = len(loaded.vertices) > 1 and np.ptp(loaded.vertices, axis=0).max() >= 1e3 * trimesh.tol.merge
    digits = merge_digits((loaded if kept else trimesh.load(path, force="mesh", process=False)).vertices)
    if digits == unit:
        return loaded
    saved = trimesh.tol.merge
    trimesh.tol.merge = 10.0 ** -digits
    try:
        return trimesh.load(path, force="mesh", process=True)
    finally:
        trimesh.tol.merge = saved
