"""Sphere sets (``type = "spheres"``): many spheres drawn in one pass.

GPU layout: one ``vec4`` per sphere, 16 bytes: centre relative to the
object's float64 anchor (xyz, float32) and radius (w); a set given colours
(``colors``, :mod:`gpuobjects.colors`) adds four bytes per sphere (sRGB8, in
a buffer of its own), a set without has none. The anchor is folded
into the camera-relative ``view_from_object`` matrix on the CPU in float64,
so world offsets far from the origin cost no float32 precision. The twin of
one sphere's crossings is here too (:func:`intersect_spheres`), shared with
:mod:`gpuobjects.primitives.sphere` and the ellipsoid.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from .. import colors as set_colors
from .. import loaders
from ..errors import InputError
from ..fields import Fields
from ..lighting import Material
from . import naive
from .base import GpuObject, MeshLevels, Placement, perturb
from .set_index import index_of


def intersect_spheres(origins, dirs, centers, radii):
    """Both hits of rays with spheres, float64, in the stable forms.

    Parameters
    ----------
    origins, dirs : (R, 3) float64
        Rays; ``dirs`` must be unit length.
    centers : (S, 3) float64
    radii : (S,) float64

    Returns
    -------
    t0, t1 : (R, S) float64
        Entry and exit ``t`` (t0 <= t1); NaN where the ray misses.

    Notes
    -----
    The discriminant comes from the closest-approach vector
    ``v = f - (f.d) d`` (Ray Tracing Gems ch. 7, pbrt-v4) as
    ``(r - |v|)(r + |v|)``, and the roots from the stable quadratic
    ``q = -(b + sign(b) sqrt(D)); t0 = c / q, t1 = q`` (half-b form, a = 1).
    """
    return _roots(origins[:, None, :] - centers[None, :, :], dirs[:, None, :], radii[None, :])   # (R, S)


def _roots(f, d, r):
    """Both roots of |f + t d| = r (nan on a miss), broadcast over f's and d's leading axes:
    every ray times every sphere, or pair by pair (:func:`_pair_t`), by the same operations."""
    b = np.einsum("...k,...k->...", f, d)                        # f . d
    v = f - b[..., None] * d
    vlen = np.linalg.norm(v, axis=-1)
    disc = (r - vlen) * (r + vlen)
    flen = np.linalg.norm(f, axis=-1)
    c = (flen - r) * (flen + r)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.sqrt(disc)
        q = -(b + np.copysign(s, b))
        ta = c / q
        tb = q
        # q == 0 only when b == 0 and the ray grazes: both roots are 0 there.
        ta = np.where(q == 0.0, 0.0, ta)
    t0 = np.minimum(ta, tb)
    t1 = np.maximum(ta, tb)
    miss = ~(disc >= 0.0)
    t0[miss] = np.nan
    t1[miss] = np.nan
    return t0, t1


def _in_range(t0, t1, lo, hi):
    """The root a ray takes of its sorted crossings ``t0 <= t1`` in [lo, hi]: the nearer one
    from ``lo`` on; +inf where neither lies in the range, and on a miss (NaN roots)."""
    with np.errstate(invalid="ignore"):
        t = np.where(t0 >= lo, t0, np.where(t1 >= lo, t1, np.inf))
        return np.where(t <= hi, t, np.inf)


def _normals(origins, dirs, best_t, best_s, centers, radii):
    """The unit outward normal (R, 3) at each ray's hit of sphere ``best_s`` (NaN where -1)."""
    normal = np.full((len(origins), 3), np.nan)
    hit = best_s >= 0
    p = origins[hit] + best_t[hit, None] * dirs[hit]
    normal[hit] = (p - centers[best_s[hit]]) / radii[best_s[hit], None]
    normal[hit] /= np.linalg.norm(normal[hit], axis=-1, keepdims=True)
    return normal


def _first_hit_spheres(origins, dirs, t_min, t_max, centers, radii, chunk=64):
    n = origins.shape[0]
    best_t = np.full(n, np.inf)
    best_s = np.full(n, -1, dtype=np.int64)
    for start in range(0, len(centers), chunk):
        c = centers[start:start + chunk]
        t0, t1 = intersect_spheres(origins, dirs, c, radii[start:start + chunk])
        t = _in_range(t0, t1, t_min[:, None], t_max[:, None])
        k = np.argmin(t, axis=1)
        tk = t[np.arange(n), k]
        better = tk < best_t
        best_t[better] = tk[better]
        best_s[better] = start + k[better]
    return best_t, _normals(origins, dirs, best_t, best_s, centers, radii), best_s


def _pair_t(origins, dirs, t_min, t_max, centers, radii, ray, member):
    """The ``t`` :func:`_first_hit_spheres` takes for ray ``ray[p]`` and sphere ``member[p]``
    (+inf outside [t_min, t_max] or on a miss), per pair (P,): :func:`intersect_spheres` and the
    choice of root line by line, on the pairs instead of every ray times every sphere (the same
    float64 operations on the same numbers, so the same bits)."""
    t0, t1 = _roots(origins[ray] - centers[member], dirs[ray], radii[member])
    return _in_range(t0, t1, t_min[ray], t_max[ray])


def first_hit_spheres(origins, dirs, t_min, t_max, centers, radii, index=None):
    """The nearest sphere hit per ray in [t_min, t_max]: ``t`` (R,), unit normal (R, 3) and
    the sphere's index (-1 on a miss); ties go to the lowest index.

    With ``index`` (:class:`~gpuobjects.primitives.set_index.SetIndex` of these spheres) each
    ray is tested only against its candidates (:func:`_pair_t`), and of its nearest ``t`` the
    lowest sphere index wins, as in the brute force (:func:`_first_hit_spheres`): the same
    numbers for every ray."""
    if index is None or not index.usable(origins, dirs):
        return _first_hit_spheres(origins, dirs, t_min, t_max, centers, radii)
    n = len(origins)
    best_t = np.full(n, np.inf)
    best_s = np.full(n, -1, dtype=np.int64)
    for ray, member in index.pairs(origins, dirs, t_min, line=False):
        t = _pair_t(origins, dirs, t_min, t_max, centers, radii, ray, member)
        finite = np.isfinite(t)
        ray, member, t = ray[finite], member[finite], t[finite]
        if len(ray) == 0:
            continue
        first = np.flatnonzero(np.diff(ray, prepend=-1))          # pairs run by ray, members ascending
        nearest = np.minimum.reduceat(t, first)
        win = t == np.repeat(nearest, np.diff(np.append(first, len(ray))))
        ray, member, t = ray[win], member[win], t[win]
        first = np.flatnonzero(np.diff(ray, prepend=-1))          # the lowest member of the nearest
        best_t[ray[first]] = t[first]
        best_s[ray[first]] = member[first]
    return best_t, _normals(origins, dirs, best_t, best_s, centers, radii), best_s


def paired_sphere_hits(origins, dirs, centers, radii):
    """Both crossings of ray ``i`` with sphere ``i``: ``t`` (R, 2), +inf on a
    miss, and outward unit normals (R, 2, 3) (the ``Primitive.hits`` layout)."""
    f = origins - centers
    b = np.einsum("rk,rk->r", f, dirs)
    v = f - b[:, None] * dirs
    vlen = np.linalg.norm(v, axis=-1)
    disc = (radii - vlen) * (radii + vlen)
    flen = np.linalg.norm(f, axis=-1)
    c = (flen - radii) * (flen + radii)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = -(b + np.copysign(np.sqrt(disc), b))
        ta = np.where(q == 0.0, 0.0, c / q)
    t = np.sort(np.stack([ta, q], axis=1), axis=1)
    t[~(disc >= 0.0)] = np.inf
    with np.errstate(invalid="ignore"):
        n = origins[:, None, :] + t[..., None] * dirs[:, None, :] - centers[:, None, :]
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
    n[~np.isfinite(t)] = 0.0
    return t, n


@dataclass(frozen=True, eq=False)
class SphereSet(GpuObject):
    """A set of spheres drawn in one instanced call.

    Parameters
    ----------
    centers : (N, 3) float64
    radii : (N,) float64, all > 0
    material : Material
    colors : (N, 3) float64 linear RGB in [0, 1], or None
        Per-sphere albedo (the material gives the rest); None: the material's colour.
    """

    TYPE = "spheres"
    DRAWN_BY = "spheres"
    MESH_LEVELS = False
    closed = True
    FLOAT32_LIMITED = {"inside": "the eye inside one sphere of an overlapping set, its neighbours cutting the wall "
                                 "seen from within at grazing angles near the seams (1.4e-6 at 256 x 256)",
                       "grazing": None, "on surface": None}

    centers: np.ndarray
    radii: np.ndarray
    material: Material = field(default_factory=Material)
    name: str = ""
    colors: np.ndarray | None = None

    def __post_init__(self):
        centers = np.ascontiguousarray(self.centers, dtype=np.float64).reshape(-1, 3)
        radii = np.broadcast_to(np.asarray(self.radii, dtype=np.float64), (len(centers),)).copy()
        if len(centers) == 0:
            raise InputError("a sphere set needs at least one sphere", key="centers")
        if not np.all(np.isfinite(centers)):
            raise InputError(f"{int((~np.isfinite(centers)).any(axis=1).sum())} centre(s) are not finite",
                             key="centers")
        if not np.all(np.isfinite(radii)) or np.any(radii <= 0.0):
            bad = int(np.argmax(~(np.isfinite(radii) & (radii > 0.0))))
            raise InputError(f"radius must be finite and > 0 (sphere {bad} has {radii[bad]:g})", key="radius")
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "radii", radii)
        if self.colors is not None:
            object.__setattr__(self, "colors", set_colors.check_colors(self.colors, len(centers)))

    def __len__(self):
        return len(self.centers)

    @functools.cached_property
    def anchor(self) -> np.ndarray:
        """float64 origin of the float32 offsets uploaded to the GPU."""
        lo, hi = self.bounds()
        return 0.5 * (lo + hi)

    def pack(self) -> np.ndarray:
        """(N, 4) float32: centre - anchor, radius. 16 bytes per sphere."""
        out = np.empty((len(self), 4), dtype=np.float32)
        out[:, :3] = self.centers - self.anchor
        out[:, 3] = self.radii
        return out

    def occluder_rows(self, origin) -> np.ndarray:
        """(N, 4) float64, a sphere's row in the exact shadows' grid (gpuobjects/gl/set_occluders.py,
        shaders/lighting/set_occluders.glsl): centre - ``origin``, radius."""
        out = np.empty((len(self), 4))
        out[:, :3] = self.centers - origin
        out[:, 3] = self.radii
        return out

    def pack_colors(self) -> np.ndarray | None:
        """(N,) uint32: each sphere's albedo as sRGB8 (:func:`gpuobjects.colors.pack`), 4 bytes
        per sphere; None for a set without colours."""
        return None if self.colors is None else set_colors.pack(self.colors)

    @functools.cached_property
    def albedo(self) -> np.ndarray | None:
        """(N, 3) the albedo the GPU shades each sphere with (its packed colour decoded), or None."""
        return None if self.colors is None else set_colors.decode(self.pack_colors())

    def instance_albedo(self, origins, dirs, t_min, t_max):
        """(R, 3) the albedo of the sphere each ray meets first, or None: one colour for all."""
        if self.colors is None:
            return None
        index = self.first_hit_index(origins, dirs, t_min, t_max)[2]
        return self.albedo[np.maximum(index, 0)]

    def instance_spheres(self):
        return self.centers, self.radii

    def subset(self, keep) -> "SphereSet":
        """The spheres ``keep`` (a mask or indices) selects, with their colours."""
        return replace(self, centers=self.centers[keep], radii=self.radii[keep],
                       colors=None if self.colors is None else self.colors[keep])

    @functools.cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return ((self.centers - self.radii[:, None]).min(axis=0),
                (self.centers + self.radii[:, None]).max(axis=0))

    def bounds(self):
        """The box around every sphere, (lo, hi) float64; computed once (a pass asks
        every frame, and for 1e6 spheres the reduction took 68 ms)."""
        lo, hi = self._bounds
        return lo.copy(), hi.copy()

    def first_hit(self, origins, dirs, t_min, t_max):
        t, normal, _ = self.first_hit_index(origins, dirs, t_min, t_max)
        return t, normal, normal

    def first_hit_index(self, origins, dirs, t_min, t_max):
        """``first_hit``'s ``t`` and normal, and the index of the sphere hit (-1 on a miss);
        a set of :data:`~gpuobjects.primitives.set_index.MIN_MEMBERS` or more through its index."""
        return first_hit_spheres(origins, dirs, t_min, t_max, self.centers, self.radii, index_of(self))

    def first_hit_index_brute(self, origins, dirs, t_min, t_max):
        """:meth:`first_hit_index` testing every ray against every sphere (the index's oracle)."""
        return _first_hit_spheres(origins, dirs, t_min, t_max, self.centers, self.radii)

    def hits_of(self, index):
        """A ``hits(origins, dirs, rows)`` callable: the crossings of each ray
        with sphere ``index[rows]`` (see :func:`gpuobjects.shading.interior_exit`)."""
        centers, radii = self.centers[index], self.radii[index]

        def hits(origins, dirs, rows):
            return paired_sphere_hits(origins, dirs, centers[rows], radii[rows])
        return hits

    def as_sphere_set(self) -> "SphereSet":
        """What the sphere-set pass draws: the set itself."""
        return self

    def surface_index(self, origins, dirs, t_min, t_max) -> np.ndarray:
        return self.first_hit_index(origins, dirs, t_min, t_max)[2]

    def first_surface(self, origins, dirs, t_min, t_max):
        """The crossings of the sphere each ray meets first (refraction's way out)."""
        return self.hits_of(self.first_hit_index(origins, dirs, t_min, t_max)[2])

    def curvature_radius(self) -> float:
        return float(self.radii.min())

    def interior_point(self):
        """Just off the centre of the set's middle sphere."""
        return self.centers[len(self.centers) // 2] + 0.05 * self.radii[0]

    def mesh_levels(self) -> MeshLevels:
        return MeshLevels()

    def distance(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64)
        return np.min([np.abs(np.linalg.norm(p - c, axis=1) - r) for c, r in zip(self.centers, self.radii)], axis=0)

    # -- the catalogue ------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        """40 overlapping spheres on a helix."""
        at = Placement(scale, offset, rotation)
        a = np.linspace(0.0, 4.0 * np.pi, 40)
        local = np.stack([0.8 * jitter[0] * np.cos(a), np.linspace(-0.9, 0.9, 40), 0.8 * np.sin(a)], axis=1)
        return cls(np.array([at.point(p) for p in local]), np.full(40, 0.18 * scale * jitter[1]),
                   material or Material())

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("centers",), lengths=("radii",))

    def textbook_crossings(self, o, d, A) -> list:
        out = []
        for c, r in zip(self.centers, self.radii):
            out += sphere_textbook(c, r, o, d, A)
        return out


    @classmethod
    def from_fields(cls, f: Fields, context) -> "SphereSet":
        material = context.material(f)
        sources = [k for k in ("file", "centers", "generate") if f.has(k)]
        if len(sources) > 1:
            raise f.error(sources[1], f"give one of 'file', 'centers' or 'generate', not {' and '.join(sources)}")
        if f.has("file"):
            centers, file_radii = loaders.load_points(f.path("file"))
        elif f.has("generate"):
            kind = f.string("generate", choices=loaders.GENERATORS)
            count = f.integer("count", minimum=1)
            if count > loaders.MAX_GENERATED:
                raise f.error("count", f"at most {loaders.MAX_GENERATED:,} spheres are generated, asked {count:,}")
            centers = loaders.generate_points(kind, count, f.integer("seed", 0, minimum=0),
                                              f.positive("extent", 1.0))
            file_radii = None
        else:
            centers, file_radii = f.points("centers"), None
        if f.has("radius"):
            value = f.table["radius"]
            if isinstance(value, list):
                radii = f.vector("radius", len(centers))
            else:
                radii = np.full(len(centers), f.positive("radius"))
        elif file_radii is not None:
            radii = file_radii
        else:
            raise f.error("radius", "is required (the point file has no per-sphere radii)")
        name = f.string("name", "")
        colors = set_colors.read_colors(f, len(centers))
        pdb = f.has("file") and loaders.is_pdb(f.path("file"))
        if f.has("color_by"):
            if not pdb:
                raise f.error("color_by", "applies to a .pdb file's atoms ('file')")
            if colors is not None:
                raise f.error("color_by", "give one of 'color_by', 'colors' or 'values'")
        if pdb and colors is None:          # a structure's atoms by element unless told otherwise
            by = f.string("color_by", "element", choices=(*loaders.COLOR_BY, "none"))
            if by != "none":
                colors = loaders.atom_colors(loaders.read_pdb_atoms(f.path("file")), by)
        f.finish()
        try:
            return cls(centers, radii, material, name, colors)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where) from None


def sphere_textbook(center, radius, o, d, A) -> list:
    """The textbook quadratic of |o + t d - c| = r in arithmetic ``A``."""
    c = naive.vec(center, A)
    r = A.scalar(radius)
    oc = naive.sub(o, c)
    return naive.quadratic(naive.dot(d, d), 2 * naive.dot(d, oc), naive.dot(oc, oc) - r * r, A)


__all__ = ["SphereSet", "first_hit_spheres", "intersect_spheres", "paired_sphere_hits", "sphere_textbook"]
