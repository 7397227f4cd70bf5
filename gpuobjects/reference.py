"""The float64 reference caster: the oracle of the tests and of ``compare``.

:func:`render_reference` casts the same primary rays as the GPU (pixel
centres, docs/architecture.md) in float64 world space through every object's twin,
keeps per pixel the nearest hit whose view depth lies in [near, far] (the
rule the GPU passes follow: a surface cut by the near plane shows what lies
behind the cut, as a rasterised mesh does), and shades it with the twin of
the shading model (:func:`gpuobjects.shading.shade`: Blinn-Phong, mirror
reflection and refraction into the environment). Pixels without a hit show
the environment image, or the background colour.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .camera import Camera
from .shading import interior_exit, refract, shade


@dataclass
class ReferenceFrame:
    """Float64 counterpart of :class:`gpuobjects.gl.frame.Frame`.

    color : (H, W, 4) float64 linear RGBA; depth : (H, W) camera-space depth,
    +inf where nothing; object_id : (H, W) int32, 0 = nothing, k = objects[k-1];
    normal : (H, W, 3) world-space outward unit normal (NaN where nothing).
    """

    color: np.ndarray
    depth: np.ndarray
    object_id: np.ndarray
    normal: np.ndarray

    @property
    def coverage(self) -> np.ndarray:
        return self.object_id > 0


def trace(scene, camera: Camera | None = None, offset=(0.0, 0.0), rays=None):
    """Nearest hit per pixel: (t, object index or -1, normal, geometric normal, origins, dirs).

    Arrays are flattened over pixels (R = H * W), float64. ``rays``: (origins, dirs) to cast
    instead of the camera's (each (..., 3); ``camera`` still gives near, far and the axis).
    """
    camera = camera or scene.camera
    origins, dirs = rays if rays is not None else camera.world_rays(offset)
    origins = origins.reshape(-1, 3)
    dirs = dirs.reshape(-1, 3)
    cos = dirs @ camera.forward              # view depth of origin + t dir is t * cos
    t_min = camera.near / cos
    t_max = camera.far / cos
    best_t = np.full(len(dirs), np.inf)
    best_k = np.full(len(dirs), -1, dtype=np.int32)
    normal = np.full((len(dirs), 3), np.nan)
    geometric = np.full((len(dirs), 3), np.nan)
    for k, obj in enumerate(scene.objects):
        t, n, g = obj.first_hit(origins, dirs, t_min, t_max)
        better = t < best_t
        best_t[better] = t[better]
        best_k[better] = k
        normal[better] = n[better]
        geometric[better] = g[better]
    return best_t, best_k, normal, geometric, origins, dirs, cos


def render_reference(scene, camera: Camera | None = None, offset=(0.0, 0.0), rays=None) -> ReferenceFrame:
    """Render ``scene`` in float64 (depth, ids, normals and colour); ``rays`` as for
    :func:`trace` (the frame then has their (h, w) shape)."""
    camera = camera or scene.camera
    w, h = camera.resolution
    if rays is not None:
        h, w = rays[1].shape[:2]
    t, k, normal, geometric, origins, dirs, cos = trace(scene, camera, offset, rays)
    hit = k >= 0
    depth = np.where(hit, t * cos, np.inf)

    color = np.zeros((len(t), 4))
    if scene.shows_environment:
        color[~hit, :3] = scene.environment.radiance(dirs[~hit])
    else:
        color[:, :3] = scene.background
    for rows, obj, material in _shading_groups(scene, camera, k, hit, origins, dirs):
        d = dirs[rows]
        p = origins[rows] + t[rows, None] * d
        entering = np.einsum("rk,rk->r", geometric[rows], d) <= 0.0
        n = np.where(entering[:, None], normal[rows], -normal[rows])
        transmitted = None
        if material.uses_refraction:
            transmitted = _transmitted(obj, origins[rows], p, d, n, entering, material.ior, camera)
        visibility = light_visibility(scene, p, camera.eye, receivers=k[rows])
        color[rows, :3] = shade(p, n, d, material, scene.lights, scene.environment_radiance, transmitted, entering,
                                visibility)
        color[rows, 3] = 1.0
    return ReferenceFrame(
        color=color.reshape(h, w, 4),
        depth=depth.reshape(h, w),
        object_id=(k + 1).astype(np.int32).reshape(h, w),
        normal=normal.reshape(h, w, 3),
    )


SHADOW_RAY_START = 1e-4
"""A shadow ray starts this far along, times the point's distance from the eye, against the
object it leaves (the GPU's lighting/shadows.glsl alike): past the rounding of the point, so
that a surface does not shadow itself where it does not."""

SHADOW_RAY_START_OTHER = 2.0 ** -40
"""The same against every other object: a few hundred of float64's steps, so that an open
occluder (a disc, a wall) lying closer to its receiver than :data:`SHADOW_RAY_START` still
shadows it (the GPU: 2^-18 in float32, 2^-40 where its shadow rays are cast in double)."""


def shadow_ray_start(points, eye) -> np.ndarray:
    """(R,) where each point's shadow ray starts against the object it leaves
    (:data:`SHADOW_RAY_START`)."""
    return SHADOW_RAY_START * np.linalg.norm(points - np.asarray(eye, dtype=np.float64), axis=-1)


def shadow_caster(obj):
    """``obj`` as it casts shadows: a one-sided mesh (``double_sided = false``) from both sides,
    since one-sidedness is what the camera sees (every surface blocks light, as in pbrt and
    Cycles; the maps draw it so too, ``gpuobjects/gl/passes.py``)."""
    return replace(obj, double_sided=True) if getattr(obj, "double_sided", True) is False else obj


def light_visibility(scene, points, eye, lights=None, receivers=None) -> list:
    """Per light of ``scene`` (or ``lights``): None where it casts no shadow, else (R,) 1.0 where
    the segment from each world point towards it meets no object and 0.0 where it does
    (the exact shadow; every object casts, meshes and sets too). ``eye``: the camera's, which
    sets where each ray starts: :func:`shadow_ray_start` against the point's own object
    (``receivers``: (R,) or one index into ``scene.objects``), :data:`SHADOW_RAY_START_OTHER`
    of that against the others (every object at the first where ``receivers`` is None)."""
    lights = scene.lights if lights is None else lights
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    own = None if receivers is None else np.broadcast_to(np.asarray(receivers), (len(points),))
    out = []
    start = None
    casters = [shadow_caster(obj) for obj in scene.objects]
    for light in lights:
        if not light.casts_shadows or light.type == "ambient" or len(points) == 0:
            out.append(None)
            continue
        if start is None:
            start = shadow_ray_start(points, eye)
            other = start if own is None else start * (SHADOW_RAY_START_OTHER / SHADOW_RAY_START)
        if light.type == "directional":
            dirs = np.broadcast_to(-np.asarray(light.vector, dtype=np.float64), points.shape).copy()
            t_max = np.full(len(points), np.inf)
        else:
            to = np.asarray(light.vector, dtype=np.float64) - points
            t_max = np.linalg.norm(to, axis=-1)
            dirs = to / t_max[:, None]
        blocked = np.zeros(len(points), dtype=bool)
        for index, obj in enumerate(casters):
            rows = np.flatnonzero(~blocked)
            if len(rows) == 0:
                break
            t_min = start[rows] if own is None else np.where(own[rows] == index, start[rows], other[rows])
            t, _, _ = obj.first_hit(points[rows], dirs[rows], t_min, t_max[rows])
            blocked[rows[np.isfinite(t)]] = True
        out.append(np.where(blocked, 0.0, 1.0))
    return out


def visibility_frame(scene, camera: Camera | None = None, light: int = 0, offset=(0.0, 0.0)) -> np.ndarray:
    """(H, W): the share of light ``light`` (an index into ``scene.lights``, which must cast
    shadows) each pixel's visible point receives, NaN where nothing is hit (tests and the
    shadow-edge measurements: docs/shadows_table.py)."""
    camera = camera or scene.camera
    if not scene.lights[light].casts_shadows:
        raise ValueError(f"light {light} casts no shadow")
    t, k, _, _, origins, dirs, _ = trace(scene, camera, offset)
    out = np.full(len(t), np.nan)
    hit = k >= 0
    points = origins[hit] + t[hit, None] * dirs[hit]
    out[hit] = light_visibility(scene, points, camera.eye, lights=[scene.lights[light]], receivers=k[hit])[0]
    return out.reshape(camera.height, camera.width)


def ambient_occlusion(scene, ao, camera: Camera | None = None, rays: int = 256, seed: int = 0) -> np.ndarray:
    """(H, W) the ray-traced occlusion of each pixel's visible point, NaN where nothing: the
    share of ``rays`` cosine-distributed directions about its normal (turned to the eye) that
    meet an object within ``ao.radius`` (:class:`~gpuobjects.lighting.AmbientOcclusion`). The
    reference the screen-space estimate is measured against (docs/shadows.md); slow, for
    small frames."""
    camera = camera or scene.camera
    t, k, _, geometric, origins, dirs, _ = trace(scene, camera)
    out = np.full(len(t), np.nan)
    hit = np.flatnonzero(k >= 0)
    p = origins[hit] + t[hit, None] * dirs[hit]
    n = geometric[hit]
    n = np.where((np.einsum("rk,rk->r", n, dirs[hit]) > 0.0)[:, None], -n, n)
    a = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    tx = np.cross(n, a)
    tx /= np.linalg.norm(tx, axis=1, keepdims=True)
    ty = np.cross(n, tx)
    rng = np.random.default_rng(seed)
    start = shadow_ray_start(p, camera.eye)
    occluded = np.zeros(len(hit))
    for _ in range(rays):
        u, phi = rng.random(len(hit)), 2.0 * np.pi * rng.random(len(hit))
        r = np.sqrt(u)
        d = (r * np.cos(phi))[:, None] * tx + (r * np.sin(phi))[:, None] * ty + np.sqrt(1.0 - u)[:, None] * n
        blocked = np.zeros(len(hit), dtype=bool)
        for obj in scene.objects:
            th, _, _ = obj.first_hit(p, d, start, np.full(len(hit), ao.radius))
            blocked |= np.isfinite(th)
        occluded += blocked
    out[hit] = occluded / rays
    return out.reshape(camera.height, camera.width)


def _shading_groups(scene, camera, k, hit, origins, dirs):
    """(rows, object, material) per object, and per visible leaf of a CSG object."""
    for index in np.unique(k[hit]):
        rows = np.flatnonzero(k == index)
        obj = scene.objects[index]
        if obj.TYPE != "csg":
            cos = dirs[rows] @ camera.forward
            albedo = obj.instance_albedo(origins[rows], dirs[rows], camera.near / cos, camera.far / cos)
            yield rows, obj, obj.material if albedo is None else replace(obj.material, color=albedo)
            continue
        cos = dirs[rows] @ camera.forward
        _, _, leaf = obj.first_hit_leaf(origins[rows], dirs[rows], camera.near / cos, camera.far / cos)
        for i in np.unique(leaf):
            if i >= 0:
                yield rows[leaf == i], obj, obj.leaves[i].material


def _transmitted(obj, origins, points, dirs, facing, entering, ior, camera):
    """Where refracted light leaves ``obj`` (see :mod:`gpuobjects.shading`)."""
    out = np.zeros_like(dirs)
    exiting = ~entering
    if exiting.any():                                   # the eye inside: one interface out
        out[exiting] = refract(dirs[exiting], facing[exiting], ior)[0]
    if not entering.any():
        return out
    inward, total = refract(dirs[entering], facing[entering], 1.0 / ior)
    rows = np.flatnonzero(entering)
    if not obj.GPU_OBJECT:                              # a mesh: refracted at its surface, no way out
        out[rows] = inward
        return out
    if not obj.closed:
        out[rows] = dirs[rows]                          # a thin sheet: straight through
        return out
    rows, inward = rows[~total], inward[~total]
    cos = dirs[rows] @ camera.forward
    hits = obj.first_surface(origins[rows], dirs[rows], camera.near / cos, camera.far / cos)
    out[rows] = interior_exit(hits, points[rows], inward, ior)[0]
    return out


def unstable_pixels(scene, camera: Camera | None = None, eps_px: float = 1e-3,
                    raster_eps_px: float | None = None, offset=(0.0, 0.0)) -> np.ndarray:
    """(H, W) bool: pixels whose visible object changes within ``eps_px`` of the centre
    (moved by ``offset`` pixels: a sample's position, ``Sampling.offsets``).

    The visible object id is re-cast at 8 offsets on a circle of radius
    ``eps_px / cos(22.5 deg)`` around each pixel centre; a silhouette or an
    occlusion edge (a straight line at this scale) closer than ``eps_px`` to
    the centre is crossed by at least one of them. These pixels are where
    GPU and twin may disagree on coverage by rounding alone.

    ``raster_eps_px``: a wider band for edges of *rasterised* meshes, whose
    vertices GL snaps to ``2**-GL_SUBPIXEL_BITS`` of a pixel (1/256 on
    llvmpipe); only changes that involve a mesh count there. Ray-cast
    objects are held to ``eps_px``.
    """
    camera = camera or scene.camera
    base = trace(scene, camera, offset)[1]
    unstable = np.zeros(base.shape, dtype=bool)
    bands = [(eps_px, None)]
    if raster_eps_px:
        is_mesh = np.array([obj.TYPE == "mesh" for obj in scene.objects] + [False])   # index -1: nothing
        bands.append((raster_eps_px, is_mesh))
    for eps, only in bands:
        if only is not None and not only.any():
            continue
        radius = eps / np.cos(np.pi / 8)
        for a in np.arange(8) * (np.pi / 4):
            k = trace(scene, camera, (offset[0] + radius * np.cos(a), offset[1] + radius * np.sin(a)))[1]
            changed = k != base
            if only is not None:
                changed &= only[k] | only[base]
            unstable |= changed
    return unstable.reshape(camera.height, camera.width)
