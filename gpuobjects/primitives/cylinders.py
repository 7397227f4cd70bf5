"""Cylinder sets (``type = "cylinders"``): many cylinders drawn in one instanced pass.

GPU layout: two ``vec4`` per cylinder, 32 bytes: the axis midpoint relative
to the set's float64 anchor and the radius, the half axis (midpoint to end)
and a spare float. A set given colours adds 4 bytes per cylinder, or 8 with a
colour per half (bonds coloured by their two atoms; :mod:`gpuobjects.colors`).
Each instance is ray cast per fragment of the single cylinder's own bound
(``cylinder_bound_vertex``, the quadrilateral around both caps' outlines on
screen), with exact depth; the crossings are the single cylinder's
(``shaders/primitives/cylinder.glsl``), drawn by the instanced sets' pass,
:class:`~gpuobjects.gl.instance_pass.InstancePass`. The twin is the single
cylinder's (:func:`~gpuobjects.primitives.axial.axial_hits`) per instance.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from .. import colors as set_colors
from ..errors import InputError
from ..fields import MAX_MAGNITUDE, Fields
from ..lighting import Material
from .axial import axial_distance, axial_hits, axial_textbook
from .base import GpuObject, MeshLevels, Placement, perturb
from .set_index import IndexedLines


@dataclass(frozen=True, eq=False)
class CylinderSet(IndexedLines, GpuObject):
    """A set of cylinders drawn in one instanced call.

    Parameters
    ----------
    starts, ends : (N, 3) float64
        Each cylinder's axis from start to end.
    radii : (N,) float64, all > 0
    capped : bool
        Whether every cylinder has its end discs (default true).
    material : Material
    colors : (N, 3) or (N, 2, 3) float64 linear RGB in [0, 1], or None
        Per-cylinder albedo, or one per half (the start's half first).
    """

    TYPE = "cylinders"
    DRAWN_BY = "instances"
    PROGRAM = ("passes/cylinders.vert", "passes/cylinders.frag")
    ATTRIBUTES = ("4f 4f", "a_mid", "a_half_axis")
    BOUND_VERTICES = 6
    ROWS = 2
    """vec4 rows a member (:meth:`pack`)."""
    SPLAT_CHUNK = "primitives/cylinders_splat.glsl"
    """The member, its box of pixels, cast and colour for the splat path (gpuobjects/gl/set_splat.py)."""
    SPLAT_MIN = 16384
    """``auto`` keeps a set of fewer members on the quads (``PassOptions.set_splat_min``): on
    llvmpipe at 512 x 512 (2026-12-24, docs/performance.md) the quads were faster up to 16,000
    cylinders (0.82 to 0.93 of the splat path's time there), the splat path from 32,000."""
    SPLAT_DENSITY = (0.056, 0.006)
    """``auto``'s splat path from (m, k): a frame whose members per pixel of the set's rectangle
    reach m + k times its estimated overdraw (``PassOptions.set_splat_density``). A thick
    cylinder's box of pixels costs the splat path more than its quad's fragments: at overdraw 7
    to 17 the quads won at 0.03 to 0.12 members a pixel. Measured on llvmpipe at 512 and 1024
    pixels, members per pixel 0.03 to 0.25, overdraw 0.5 to 22 (2026-12-24, docs/performance.md)."""
    MESH_LEVELS = False
    EXAMPLES = ("", "open")
    FLOAT32_LIMITED = {"grazing": None, "on surface": None}

    starts: np.ndarray
    ends: np.ndarray
    radii: np.ndarray
    capped: bool = True
    material: Material = field(default_factory=Material)
    name: str = ""
    colors: np.ndarray | None = None

    def __post_init__(self):
        starts = np.ascontiguousarray(self.starts, dtype=np.float64).reshape(-1, 3)
        ends = np.ascontiguousarray(self.ends, dtype=np.float64).reshape(-1, 3)
        if len(starts) == 0:
            raise InputError("a cylinder set needs at least one cylinder", key="starts")
        if ends.shape != starts.shape:
            raise InputError(f"must hold as many points as 'starts' ({len(starts)}), got {len(ends)}", key="ends")
        for key, points in (("starts", starts), ("ends", ends)):
            if not np.all(np.isfinite(points)):
                raise InputError(f"{int((~np.isfinite(points)).any(axis=1).sum())} point(s) are not finite", key=key)
        radii = np.broadcast_to(np.asarray(self.radii, dtype=np.float64), (len(starts),)).copy()
        if not np.all(np.isfinite(radii)) or np.any(radii <= 0.0):
            bad = int(np.argmax(~(np.isfinite(radii) & (radii > 0.0))))
            raise InputError(f"radius must be finite and > 0 (cylinder {bad} has {radii[bad]:g})", key="radius")
        length = np.linalg.norm(ends - starts, axis=1)
        scale = np.maximum(np.abs(starts).max(axis=1), np.abs(ends).max(axis=1))
        if np.any(~(length > 1e-14 * scale)):
            bad = int(np.argmax(~(length > 1e-14 * scale)))
            raise InputError(f"cylinder {bad}'s start and end are the same point: its axis has zero length",
                             key="ends")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "ends", ends)
        object.__setattr__(self, "radii", radii)
        object.__setattr__(self, "capped", bool(self.capped))
        if self.colors is not None:
            object.__setattr__(self, "colors", set_colors.check_colors(self.colors, len(starts), per_half=True))

    def __len__(self):
        return len(self.starts)

    @property
    def closed(self) -> bool:
        return self.capped

    @property
    def per_half(self) -> bool:
        """Whether each cylinder has two colours, one per half (start's, end's)."""
        return self.colors is not None and self.colors.ndim == 3

    # -- the GPU ------------------------------------------------------------------------
    @functools.cached_property
    def anchor(self) -> np.ndarray:
        lo, hi = self.bounds()
        return 0.5 * (lo + hi)

    @property
    def mids(self) -> np.ndarray:
        return 0.5 * (self.starts + self.ends)

    def pack(self) -> np.ndarray:
        """(N, 8) float32: midpoint - anchor, radius, half axis (mid to end), 0. 32 bytes a cylinder."""
        return self.pack_rows(slice(None), np.float32)

    def pack_rows(self, keep, dtype=np.float64) -> np.ndarray:
        """The rows of :meth:`pack` that ``keep`` selects, formed in float64, cast to ``dtype``."""
        out = np.zeros((len(self.radii[keep]), 8), dtype=dtype)
        out[:, :3] = self.mids[keep] - self.anchor
        out[:, 3] = self.radii[keep]
        out[:, 4:7] = 0.5 * (self.ends[keep] - self.starts[keep])
        return out

    def occluder_rows(self, origin) -> np.ndarray:
        """(N, 8) float64, a cylinder's rows in the exact shadows' grid (gpuobjects/gl/set_occluders.py,
        shaders/lighting/set_occluders.glsl): those of :meth:`pack` from ``origin``, the spare float
        1 where capped."""
        out = self.pack_rows(slice(None))
        out[:, :3] += self.anchor - origin
        out[:, 7] = float(self.capped)
        return out

    def bytes_per_instance(self) -> int:
        return 32 + (0 if self.colors is None else 8 if self.per_half else 4)

    def instance_defines(self) -> dict:
        return {} if self.capped else {"CYLINDERS_OPEN": None}

    def instance_uniforms(self) -> dict:
        return {"u_capped": int(self.capped)}

    def pack_colors(self) -> np.ndarray | None:
        """(N,) or (N, 2) uint32 sRGB8 words (:func:`gpuobjects.colors.pack`), or None."""
        return None if self.colors is None else set_colors.pack(self.colors)

    @functools.cached_property
    def albedo(self) -> np.ndarray | None:
        """(N, 2, 3): the albedo the GPU shades each half with (packed and decoded), or None."""
        if self.colors is None:
            return None
        decoded = set_colors.decode(self.pack_colors())
        return decoded if decoded.ndim == 3 else np.repeat(decoded[:, None, :], 2, axis=1)

    def instance_spheres(self) -> tuple[np.ndarray, np.ndarray]:
        """A bounding sphere per cylinder: centres (N, 3), radii (N,) (culling)."""
        half = 0.5 * np.linalg.norm(self.ends - self.starts, axis=1)
        return self.mids, np.hypot(half, self.radii)

    def subset(self, keep) -> "CylinderSet":
        return replace(self, starts=self.starts[keep], ends=self.ends[keep], radii=self.radii[keep],
                       colors=None if self.colors is None else self.colors[keep])

    # -- the twin ---------------------------------------------------------------------
    @functools.cached_property
    def _bounds(self):
        a = self.ends - self.starts
        a /= np.linalg.norm(a, axis=1, keepdims=True)
        spread = np.sqrt(np.maximum(0.0, 1.0 - a * a)) * self.radii[:, None]
        return (np.minimum(self.starts, self.ends) - spread).min(axis=0), \
            (np.maximum(self.starts, self.ends) + spread).max(axis=0)

    def bounds(self):
        lo, hi = self._bounds
        return lo.copy(), hi.copy()

    def _member_hits(self, origins, dirs, i):
        """The crossings (R, K), sorted, and outward normals of the rays with cylinder ``i``."""
        return axial_hits(origins, dirs, self.starts[i], self.ends[i], self.radii[i], self.radii[i], self.capped)

    def half_at(self, points, index) -> np.ndarray:
        """(R,) 0 where a point lies on its cylinder's start half, 1 on its end half."""
        rel = points - self.mids[index]
        return ((np.einsum("rk,rk->r", rel, self.ends[index] - self.starts[index])) >= 0.0).astype(np.int64)

    def instance_albedo(self, origins, dirs, t_min, t_max):
        if self.colors is None:
            return None
        t, _, index = self.first_hit_index(origins, dirs, t_min, t_max)
        hit = index >= 0
        out = np.zeros((len(origins), 3))
        p = origins[hit] + t[hit, None] * dirs[hit]
        out[hit] = self.albedo[index[hit], self.half_at(p, index[hit])]
        return out

    def contains(self, points):
        p = np.asarray(points, dtype=np.float64)
        out = np.zeros(len(p), dtype=bool)
        for s, e, r in zip(self.starts, self.ends, self.radii):
            a = e - s
            length = np.linalg.norm(a)
            rel = p - 0.5 * (s + e)
            along = rel @ (a / length)
            out |= (np.abs(along) <= 0.5 * length) & \
                (np.linalg.norm(rel - along[:, None] * (a / length), axis=1) <= r)
        return out

    def curvature_radius(self) -> float:
        return float(self.radii.min())

    def interior_point(self):
        i = len(self) // 2
        return self.mids[i]

    def mesh_levels(self) -> MeshLevels:
        return MeshLevels()

    def distance(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64)
        return np.min([axial_distance(p, s, e, r, r, self.capped) for s, e, r in zip(self.starts, self.ends, self.radii)],
                      axis=0)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        """24 sticks between the points of a helix, each to the next (a chain of bonds)."""
        at = Placement(scale, offset, rotation)
        a = np.linspace(0.0, 3.0 * np.pi, 25)
        local = np.stack([0.8 * jitter[0] * np.cos(a), np.linspace(-0.9, 0.9, 25), 0.8 * np.sin(a)], axis=1)
        points = np.array([at.point(p) for p in local])
        return cls(points[:-1], points[1:], np.full(24, 0.08 * scale * jitter[1]), variant != "open",
                   material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("starts", "ends"), lengths=("radii",))

    def textbook_crossings(self, o, d, A) -> list:
        out = []
        for s, e, r in zip(self.starts, self.ends, self.radii):
            out += axial_textbook(o, d, A, s, e, r, r, self.capped)
        return out

    # -- the scene ------------------------------------------------------------------------
    @classmethod
    def from_fields(cls, f: Fields, context) -> "CylinderSet":
        material = context.material(f)
        if f.has("file") and (f.has("starts") or f.has("ends")):
            raise f.error("file", "give 'file' or 'starts' and 'ends', not both")
        file_radii = None
        if f.has("file"):
            starts, ends, file_radii = read_cylinder_file(f)
        else:
            starts = f.points("starts")
            ends = f.points("ends")
            if len(ends) != len(starts):
                raise f.error("ends", f"must hold as many points as 'starts' ({len(starts)}), got {len(ends)}")
        n = len(starts)
        if f.has("radius"):
            if isinstance(f.table["radius"], list):
                radii = f.vector("radius", n)
            else:
                radii = np.full(n, f.positive("radius"))
        elif file_radii is not None:
            radii = file_radii
        else:
            raise f.error("radius", "is required (the file has no per-cylinder radii)")
        capped = f.boolean("capped", True)
        name = f.string("name", "")
        colors = set_colors.read_colors(f, n, per_half=True)
        f.finish()
        try:
            return cls(starts, ends, radii, capped, material, name, colors)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where) from None


def read_cylinder_file(f: Fields):
    """``file``: a ``.npy`` of (N, 6) start and end, or (N, 7) with a radius each."""
    path, data = f.npy("file", "a cylinder file must be .npy (N, 6) or (N, 7)")
    if not np.issubdtype(data.dtype, np.number) or data.ndim != 2 or data.shape[1] not in (6, 7) or not len(data):
        raise f.error("file", f"{path}: must be numeric of shape (N, 6) or (N, 7), got {data.dtype} {data.shape}")
    data = data.astype(np.float64)
    if not np.all(np.isfinite(data)) or np.abs(data).max() > MAX_MAGNITUDE:
        row = int(np.argmax(~np.isfinite(data).all(axis=1) | (np.abs(data).max(axis=1) > MAX_MAGNITUDE)))
        raise f.error("file", f"{path}: row {row} is not finite or beyond +-{MAX_MAGNITUDE:g}")
    return data[:, :3], data[:, 3:6], (data[:, 6] if data.shape[1] == 7 else None)


__all__ = ["CylinderSet"]
