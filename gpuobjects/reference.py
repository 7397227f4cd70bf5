"""The float64 reference caster: the oracle of the tests and of ``compare``.

:func:`render_reference` casts the same primary rays as the GPU (pixel
centres, DESIGN.md) in float64 world space through every object's twin,
keeps per pixel the nearest hit whose view depth lies in [near, far] (the
rule the GPU passes follow: a surface cut by the near plane shows what lies
behind the cut, as a rasterised mesh does), and shades it with the twin of
the Blinn-Phong model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .camera import Camera
from .shading import blinn_phong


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


def trace(scene, camera: Camera | None = None, offset=(0.0, 0.0)):
    """Nearest hit per pixel: (t, object index or -1, normal, geometric normal, origins, dirs).

    Arrays are flattened over pixels (R = H * W), float64.
    """
    camera = camera or scene.camera
    origins, dirs = camera.world_rays(offset)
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


def render_reference(scene, camera: Camera | None = None, offset=(0.0, 0.0)) -> ReferenceFrame:
    """Render ``scene`` in float64 (depth, ids, normals and colour)."""
    camera = camera or scene.camera
    w, h = camera.resolution
    t, k, normal, geometric, origins, dirs, cos = trace(scene, camera, offset)
    hit = k >= 0
    depth = np.where(hit, t * cos, np.inf)

    color = np.zeros((len(t), 4))
    color[:, :3] = scene.background
    if hit.any():
        p = origins[hit] + t[hit, None] * dirs[hit]
        n = normal[hit]
        facing = np.einsum("rk,rk->r", geometric[hit], dirs[hit]) > 0.0
        n = np.where(facing[:, None], -n, n)
        materials = [scene.objects[i].material for i in k[hit]]
        albedo = np.array([m.color for m in materials])
        specular = np.array([m.specular for m in materials])
        shininess = np.array([m.shininess for m in materials])
        color[hit, :3] = blinn_phong(p, n, -dirs[hit], albedo, specular, shininess, scene.lights)
        color[hit, 3] = 1.0
    return ReferenceFrame(
        color=color.reshape(h, w, 4),
        depth=depth.reshape(h, w),
        object_id=(k + 1).astype(np.int32).reshape(h, w),
        normal=normal.reshape(h, w, 3),
    )


def unstable_pixels(scene, camera: Camera | None = None, eps_px: float = 1e-3,
                    raster_eps_px: float | None = None) -> np.ndarray:
    """(H, W) bool: pixels whose visible object changes within ``eps_px`` of the centre.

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
    base = trace(scene, camera)[1]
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
            k = trace(scene, camera, (radius * np.cos(a), radius * np.sin(a)))[1]
            changed = k != base
            if only is not None:
                changed &= only[k] | only[base]
            unstable |= changed
    return unstable.reshape(camera.height, camera.width)
