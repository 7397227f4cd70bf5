"""Ellipsoid sets (``type = "ellipsoids"``): glyphs of tensor fields, Gaussian splats drawn
as their ellipsoids, in one instanced pass (:class:`~gpuobjects.gl.instance_pass.InstancePass`).

Each ellipsoid is ``center + M u``, ``|u| <= 1``, with ``M = R diag(axes)`` (``R`` from a unit
quaternion ``[x, y, z, w]``, scalar last as scipy writes it). GPU layout: three ``vec4`` per
ellipsoid, 48 bytes: the columns of ``M`` with the centre (relative to the set's float64
anchor) in their ``w``; a set given colours adds 4 bytes each. Each instance is the
single ellipsoid of ``shaders/primitives/quadric.glsl`` (cast in the unit sphere's frame with
the sphere's stable forms, its bound the octagon around the silhouette ellipse); the twin
casts the same way per instance, in float64.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from .. import colors as set_colors
from ..errors import InputError
from ..fields import MAX_MAGNITUDE, Fields
from ..lighting import Material
from .base import GpuObject, MeshLevels, Placement, perturb
from .set_index import IndexedLines
from .spheres import paired_sphere_hits
from . import naive


def quaternion_matrices(q) -> np.ndarray:
    """(N, 4) unit quaternions [x, y, z, w] -> (N, 3, 3) rotation matrices."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


@dataclass(frozen=True, eq=False)
class EllipsoidSet(IndexedLines, GpuObject):
    """A set of ellipsoids drawn in one instanced call.

    Parameters
    ----------
    centers : (N, 3) float64
    axes : (N, 3) float64 semi-axes, all > 0
    rotations : (N, 4) unit quaternions [x, y, z, w] (normalised here), or None: unturned
    material : Material
    colors : (N, 3) linear RGB in [0, 1], or None
    """

    TYPE = "ellipsoids"
    DRAWN_BY = "instances"
    PROGRAM = ("passes/ellipsoids.vert", "passes/ellipsoids.frag")
    ATTRIBUTES = ("4f 4f 4f", "a_m0", "a_m1", "a_m2")
    BOUND_VERTICES = 18
    ROWS = 3
    """vec4 rows a member (:meth:`pack`)."""
    SPLAT_CHUNK = "primitives/ellipsoids_splat.glsl"
    """The member, its box of pixels, cast and colour for the splat path (gpuobjects/gl/set_splat.py)."""
    SPLAT_MIN = 4096
    """``auto`` keeps a set of fewer members on the quads (``PassOptions.set_splat_min``). On
    llvmpipe at 512 x 512 (2026-12-24, docs/performance.md) the two paths tied at 4,000 members,
    the splat path 1.5 to 1.8 times faster at 8,000 and 2.2 to 3.5 times at 16,000: an ellipsoid's
    18 bound vertices make its quads dearer than a cylinder's."""
    SPLAT_DENSITY = (0.012, 0.0008)
    """``auto``'s splat path from (m, k): a frame whose members per pixel of the set's rectangle
    reach m + k times its estimated overdraw (``PassOptions.set_splat_density``). The quads cost
    per member, the splat path per pixel of the rectangle, and per pixel of overdraw a little
    more than the quads: measured on llvmpipe at 512 to 2048 pixels, members per pixel 0.004 to
    0.06, overdraw 0.02 to 53 (2026-12-24, docs/performance.md)."""
    MESH_LEVELS = False
    closed = True
    FLOAT32_LIMITED = {"inside": "the eye inside one ellipsoid of an overlapping set, its neighbours cutting the "
                                 "wall seen from within", "grazing": None, "on surface": None}
    per_half = False

    centers: np.ndarray
    axes: np.ndarray
    rotations: np.ndarray | None = None
    material: Material = field(default_factory=Material)
    name: str = ""
    colors: np.ndarray | None = None

    def __post_init__(self):
        centers = np.ascontiguousarray(self.centers, dtype=np.float64).reshape(-1, 3)
        n = len(centers)
        if n == 0:
            raise InputError("an ellipsoid set needs at least one ellipsoid", key="centers")
        if not np.all(np.isfinite(centers)):
            raise InputError(f"{int((~np.isfinite(centers)).any(axis=1).sum())} centre(s) are not finite",
                             key="centers")
        axes = np.asarray(self.axes, dtype=np.float64)
        if axes.shape == (3,):
            axes = np.broadcast_to(axes, (n, 3))
        if axes.shape != (n, 3):
            raise InputError(f"must be one [a, b, c] or {n} of them, got shape {axes.shape}", key="axes")
        if not np.all(np.isfinite(axes)) or np.any(axes <= 0.0):
            bad = int(np.argmax(~(np.isfinite(axes) & (axes > 0.0)).all(axis=1)))
            raise InputError(f"semi-axes must be finite and > 0 (ellipsoid {bad} has {axes[bad].tolist()})",
                             key="axes")
        q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)) if self.rotations is None else \
            np.asarray(self.rotations, dtype=np.float64)
        if q.shape != (n, 4):
            raise InputError(f"must hold {n} quaternions [x, y, z, w], got shape {q.shape}", key="rotations")
        norm = np.linalg.norm(q, axis=1)
        if not np.all(np.isfinite(q)) or np.any(norm < 1e-12):
            bad = int(np.argmax(~(np.isfinite(norm) & (norm >= 1e-12))))
            raise InputError(f"quaternion {bad} is zero or not finite: {q[bad].tolist()}", key="rotations")
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "axes", np.ascontiguousarray(axes))
        object.__setattr__(self, "rotations", q / norm[:, None])
        if self.colors is not None:
            object.__setattr__(self, "colors", set_colors.check_colors(self.colors, n))

    def __len__(self):
        return len(self.centers)

    @functools.cached_property
    def frames(self) -> np.ndarray:
        """(N, 3, 3) M = R diag(axes): its columns the semi-axes as vectors."""
        return quaternion_matrices(self.rotations) * self.axes[:, None, :]

    # -- the GPU ------------------------------------------------------------------------
    @functools.cached_property
    def anchor(self) -> np.ndarray:
        lo, hi = self.bounds()
        return 0.5 * (lo + hi)

    def pack_rows(self, keep, dtype=np.float64) -> np.ndarray:
        """(K, 12): per ellipsoid the columns of M, each followed by one coordinate of its
        centre - anchor (formed in float64, cast to ``dtype``)."""
        m = self.frames[keep]
        c = self.centers[keep] - self.anchor
        out = np.empty((len(m), 3, 4), dtype=dtype)
        out[:, :, :3] = np.swapaxes(m, 1, 2)          # row i: column i of M
        out[:, :, 3] = c
        return out.reshape(len(m), 12)

    def occluder_rows(self, origin) -> np.ndarray:
        """(N, 12) float64, an ellipsoid's rows in the exact shadows' grid (gpuobjects/gl/set_occluders.py,
        shaders/lighting/set_occluders.glsl): those of :meth:`pack_rows`, its centre from ``origin``."""
        out = self.pack_rows(slice(None)).reshape(len(self), 3, 4)
        out[:, :, 3] = self.centers - origin
        return out.reshape(len(self), 12)

    def pack(self) -> np.ndarray:
        """(N, 12) float32, 48 bytes an ellipsoid (:meth:`pack_rows`)."""
        return self.pack_rows(slice(None), np.float32)

    def bytes_per_instance(self) -> int:
        return 48 + (0 if self.colors is None else 4)

    def instance_defines(self) -> dict:
        return {}

    def instance_uniforms(self) -> dict:
        return {}

    def pack_colors(self) -> np.ndarray | None:
        return None if self.colors is None else set_colors.pack(self.colors)

    @functools.cached_property
    def albedo(self) -> np.ndarray | None:
        return None if self.colors is None else set_colors.decode(self.pack_colors())

    def instance_spheres(self):
        return self.centers, self.axes.max(axis=1)

    def subset(self, keep) -> "EllipsoidSet":
        return replace(self, centers=self.centers[keep], axes=self.axes[keep], rotations=self.rotations[keep],
                       colors=None if self.colors is None else self.colors[keep])

    # -- the twin ---------------------------------------------------------------------
    @functools.cached_property
    def _bounds(self):
        half = np.linalg.norm(self.frames, axis=2)        # |row k of M|: the half extent along axis k
        return (self.centers - half).min(axis=0), (self.centers + half).max(axis=0)

    def bounds(self):
        lo, hi = self._bounds
        return lo.copy(), hi.copy()

    def _member_hits(self, origins, dirs, i):
        """Both crossings (R, 2) and outward normals (R, 2, 3) of the rays with ellipsoid ``i``,
        cast in its unit sphere's frame (the GLSL's form)."""
        m = self.frames[i]
        inv = (quaternion_matrices(self.rotations[i]).T / self.axes[i][:, None])      # M^-1 = diag(1/a) R^T
        ou = (origins - self.centers[i]) @ inv.T
        du = dirs @ inv.T
        scale = np.linalg.norm(du, axis=1)
        t, _ = paired_sphere_hits(ou, du / scale[:, None], np.zeros((len(ou), 3)), np.ones(len(ou)))
        with np.errstate(invalid="ignore"):
            u = ou[:, None, :] + t[..., None] * (du / scale[:, None])[:, None, :]
            n = u @ np.linalg.inv(m)                     # M^-T u
            n /= np.linalg.norm(n, axis=-1, keepdims=True)
        n[~np.isfinite(t)] = 0.0
        return t / scale[:, None], n

    def instance_albedo(self, origins, dirs, t_min, t_max):
        if self.colors is None:
            return None
        return self.albedo[np.maximum(self.first_hit_index(origins, dirs, t_min, t_max)[2], 0)]

    def contains(self, points):
        p = np.asarray(points, dtype=np.float64)
        out = np.zeros(len(p), dtype=bool)
        for c, m in zip(self.centers, self.frames):
            out |= np.linalg.norm((p - c) @ np.linalg.inv(m).T, axis=1) <= 1.0
        return out

    def curvature_radius(self) -> float:
        a = np.sort(self.axes, axis=1)
        return float((a[:, 0] ** 2 / a[:, 2]).min())          # the smallest radius of curvature

    def interior_point(self):
        return self.centers[len(self) // 2].copy()

    def mesh_levels(self) -> MeshLevels:
        return MeshLevels()

    def distance(self, points) -> np.ndarray:
        """First order: |f| / |grad f| of f = |M^-1 (p - c)|^2 - 1, the nearest ellipsoid's."""
        p = np.asarray(points, dtype=np.float64)
        out = []
        for c, m in zip(self.centers, self.frames):
            inv = np.linalg.inv(m)
            u = (p - c) @ inv.T
            f = np.einsum("rk,rk->r", u, u) - 1.0
            g = 2.0 * u @ inv
            out.append(np.abs(f) / np.maximum(np.linalg.norm(g, axis=1), 1e-300))
        return np.min(out, axis=0)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        """27 turned ellipsoids on a 3 x 3 x 3 grid (a tensor field's glyphs)."""
        at = Placement(scale, offset, rotation)
        g = np.linspace(-0.7, 0.7, 3)
        local = np.array([[x * jitter[0], y, z] for x in g for y in g for z in g])
        k = np.arange(27)
        axes = scale * np.stack([0.28 + 0.02 * (k % 3), 0.16 * jitter[1] + 0.01 * (k % 5), 0.09 + 0.01 * (k % 2)], 1)
        angle = 0.4 * k
        half = np.stack([np.sin(angle / 2) * 0.6, np.sin(angle / 2) * 0.64, np.sin(angle / 2) * 0.48,
                         np.cos(angle / 2)], 1)
        turn = quaternion_matrices(half)
        frames = np.einsum("ij,njk->nik", at.rotation, turn)
        quats = _matrix_quaternions(frames)
        return cls(np.array([at.point(p) for p in local]), axes, quats, material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("centers",), lengths=("axes",))

    def textbook_crossings(self, o, d, A) -> list:
        """The naive quadratic in the unit frame: u = M^-1 (o - c) + t M^-1 d, |u|^2 = 1."""
        out = []
        for c, m in zip(self.centers, self.frames):
            inv = [[A.scalar(v) for v in row] for row in np.linalg.inv(m)]
            f = naive.sub(o, naive.vec(c, A))
            ou = tuple(inv[k][0] * f[0] + inv[k][1] * f[1] + inv[k][2] * f[2] for k in range(3))
            du = tuple(inv[k][0] * d[0] + inv[k][1] * d[1] + inv[k][2] * d[2] for k in range(3))
            out += naive.quadratic(naive.dot(du, du), 2 * naive.dot(du, ou), naive.dot(ou, ou) - A.scalar(1.0), A)
        return out

    # -- the scene ------------------------------------------------------------------------
    @classmethod
    def from_fields(cls, f: Fields, context) -> "EllipsoidSet":
        material = context.material(f)
        if f.has("file") and (f.has("centers") or f.has("axes") or f.has("rotations")):
            raise f.error("file", "give 'file' or 'centers', 'axes' and 'rotations', not both")
        if f.has("file"):
            centers, axes, rotations = read_ellipsoid_file(f)
        else:
            centers = f.points("centers")
            n = len(centers)
            value = f.table.get("axes")
            axes = f.vector("axes", 3) if isinstance(value, list) and value and not isinstance(value[0], list) \
                else f.matrix("axes", (n, 3))
            rotations = f.matrix("rotations", (n, 4)) if f.has("rotations") else None
        colors = set_colors.read_colors(f, len(centers))
        name = f.string("name", "")
        f.finish()
        try:
            return cls(centers, axes, rotations, material, name, colors)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where) from None


def _matrix_quaternions(r) -> np.ndarray:
    """(N, 3, 3) rotations -> (N, 4) quaternions [x, y, z, w] (scipy's, scalar last)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r).as_quat()


def read_ellipsoid_file(f: Fields):
    """``file``: a ``.npy`` (N, 10): centre, semi-axes, quaternion [x, y, z, w]."""
    path, data = f.npy("file", "an ellipsoid file must be .npy (N, 10)")
    if not np.issubdtype(data.dtype, np.number) or data.ndim != 2 or data.shape[1] != 10 or not len(data):
        raise f.error("file", f"{path}: must be numeric of shape (N, 10) (centre, semi-axes, quaternion "
                              f"[x, y, z, w]), got {data.dtype} {data.shape}")
    data = data.astype(np.float64)
    if not np.all(np.isfinite(data)) or np.abs(data).max() > MAX_MAGNITUDE:
        raise f.error("file", f"{path}: values must be finite and within +-{MAX_MAGNITUDE:g}")
    return data[:, :3], data[:, 3:6], data[:, 6:10]


__all__ = ["EllipsoidSet", "quaternion_matrices"]
