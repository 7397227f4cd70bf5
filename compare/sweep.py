"""The tessellation sweep: each GPU Object of a scene, alone, drawn by the
procedural path and by every mesh level, at every zoom, measured against
the float64 twin, with what each path costs.

Rows (one per object, path, level, zoom) hold these columns (docs/compare.md):

* ``silhouette_err_px`` (max) and ``silhouette_err_px_mean``: over the pixels
  whose coverage differs from the twin's, the distance from the pixel's
  centre to the true silhouette, found by bisecting the twin's coverage to
  1e-4 px (``metrics.silhouette_error``); 0 where coverage agrees.
* ``coverage_err_mean``, ``coverage_err_max``: over the pixels next to the twin's
  silhouette, the frame's alpha (the covered share of the pixel's ``samples``, the
  camera's, ``--samples N``; 0 or 1 at one) against the true area coverage, 8 x 8
  twin rays a pixel (``metrics.coverage_error``): the mesh-vs-procedural trade at
  equal samples.
* ``depth_err_rel_max``, ``normal_err_deg_max``: where both show the object,
  a pixel away from the twin's silhouettes, depth jumps and creases.
* ``color_rmse``: over the pixels either covers, linear RGB.
* ``geom_err_max``, ``geom_err_mean`` (mesh levels, zoom 1 rows): two-sided
  distance between the mesh and the true surface, in world units, relative
  to the object's bounding radius in ``geom_err_rel``: mesh vertices and face
  centres to the surface by the kind's ``distance``, and twin hits of 4096
  random rays to the mesh (``primitives.meshing.geometric_error``).
* ``memory_bytes``, ``upload_bytes``: the GL buffers the pass allocated, read
  back from the moderngl objects (192 bytes of uniforms per frame for a
  primitive are not a buffer: ``upload_bytes`` counts them as per-frame).
* ``vertices``, ``fragments``: GL queries around one frame (primitives
  generated x 3, samples passed).
* ``frame_ms``: median wall clock of draw + glFinish over ``frames`` frames
  after warm-up; ``gl_ms``: the GL time query (on llvmpipe it ends before
  the deferred rasterisation runs, so it under-reports there).
* ``pyrender_ms`` (mesh rows at zoom 1, perspective cameras, when pyrender
  is installed): the same mesh and camera through pyrender's
  OffscreenRenderer (:mod:`gpuobjects.compare.pyrender_timing`).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage

from ..camera import Camera
from ..errors import InputError
from ..primitives import Mesh
from ..primitives.meshing import geometric_error
from ..reference import render_reference
from .levels import levels_of
from .metrics import covered, image_metrics, rays_at

COLUMNS = ("object", "type", "path", "family", "level", "triangles", "zoom", "silhouette_err_px",
           "silhouette_err_px_mean", "depth_err_rel_max", "normal_err_deg_max", "color_rmse", "geom_err_max",
           "geom_err_mean", "geom_err_rel", "memory_bytes", "upload_bytes", "vertices", "fragments", "frame_ms",
           "gl_ms", "pyrender_ms")
TIMING = ("frame_ms", "gl_ms", "pyrender_ms")
"""The columns measured by a clock; every other column is a function of the scene, the settings,
the code and (for the image columns) the GL_RENDERER."""
ZOOMS = (1.0, 10.0, 100.0, 1000.0, 10000.0)


@dataclass
class Settings:
    resolution: tuple[int, int] = (512, 512)
    zooms: tuple[float, ...] = ZOOMS
    frames: int = 10
    warmup: int = 2
    decimation: bool = True
    max_triangles: int = 1_400_000
    pyrender: bool = True


# -- cost ----------------------------------------------------------------------------
def measure_frame(renderer, scene, camera, settings) -> dict:
    gpu = renderer.prepare(scene)
    try:
        target = renderer.target(camera.width, camera.height, normals=True)
        for _ in range(settings.warmup):
            renderer.draw(gpu, camera, target)
        query = renderer.ctx.query(samples=True, primitives=True, time=True)
        with query:
            renderer.draw(gpu, camera, target)
        renderer.ctx.finish()
        times = renderer.time_frames(gpu, camera, target, settings.frames)
        frame = target.read(camera)
        per_frame = sum(p.per_frame_upload_bytes for p in gpu.passes)
        return dict(frame=frame, memory_bytes=gpu.memory_bytes(), upload_bytes=gpu.upload_bytes() + per_frame,
                    vertices=3 * query.primitives, fragments=query.samples,
                    frame_ms=statistics.median(times), gl_ms=query.elapsed * 1e-6)
    finally:
        gpu.release()


# -- zoom ------------------------------------------------------------------------
def silhouette_point(scene, camera, angle=None) -> np.ndarray:
    """A world point on the object's silhouette: between the covered pixel
    next to an uncovered one closest to the image centre (or, given
    ``angle`` in degrees, the one whose direction from the coverage's
    centroid is nearest that angle, counter-clockwise from +x) and that
    neighbour, the twin's coverage is bisected to 1e-12 px, and the last
    covered ray's hit is returned (zooming 1e4x into it keeps the
    silhouette in view)."""
    ref = render_reference(scene, camera)
    cov = ref.coverage
    edge = cov & ~ndimage.binary_erosion(cov, border_value=1)
    rows, cols = np.nonzero(edge)
    if len(rows) == 0:
        raise ValueError("the object shows no silhouette in the camera's view")
    h, w = cov.shape
    if angle is None:
        k = np.argmin((rows - h / 2) ** 2 + (cols - w / 2) ** 2)
    else:
        cy, cx = np.argwhere(cov).mean(axis=0)
        off = np.angle((cols - cx) - 1j * (rows - cy)) - np.radians(angle)
        k = np.argmin(np.abs(np.angle(np.exp(1j * off))))
    i, j = rows[k], cols[k]
    for di, dj in ((0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (-1, -1), (1, -1), (-1, 1)):
        if 0 <= i + di < h and 0 <= j + dj < w and not cov[i + di, j + dj]:
            break
    inside = np.array([j + 0.5, i + 0.5])
    outside = np.array([j + dj + 0.5, i + di + 0.5])
    for _ in range(45):
        mid = 0.5 * (inside + outside)
        if covered(scene, camera, mid[:1], mid[1:])[0]:
            inside = mid
        else:
            outside = mid
    o, d = rays_at(camera, inside[:1], inside[1:])
    cos = d @ camera.forward
    t = min(obj.first_hit(o, d, camera.near / cos, camera.far / cos)[0][0] for obj in scene.objects)
    return o[0] + t * d[0]


def zoomed(camera: Camera, point, zoom: float) -> Camera:
    """The camera aimed at ``point`` with its view narrowed ``zoom`` times: a perspective one
    turned to it from where it stands (the ray through a silhouette point stays tangent), an
    orthographic one moved across its view to it (its rays keep their direction, which decides
    its silhouette)."""
    if camera.orthographic:
        point = np.asarray(point, dtype=np.float64)
        return replace(camera, eye=camera.eye + (point - camera.target), target=point,
                       view_height=camera.view_height / zoom)
    fov = 2.0 * np.degrees(np.arctan(np.tan(np.radians(camera.fov_y) / 2.0) / zoom))
    return replace(camera, target=np.asarray(point), fov_y=fov)


# -- the sweep ---------------------------------------------------------------------
def object_point(scene, obj, camera, where: str | None = None) -> np.ndarray:
    """The silhouette point the sweep zooms into (:func:`silhouette_point` of ``obj`` alone), or
    an :class:`InputError` naming it where the camera does not show it."""
    try:
        return silhouette_point(replace(scene, objects=(obj,), camera=camera), camera)
    except ValueError:
        raise InputError(f"the camera ({camera.width} x {camera.height}) shows none of it (it is out of view, or "
                         "an empty solid): compare measures the objects in view", file=scene.path,
                         where=where or f"{obj.TYPE} '{obj.name or obj.TYPE}'") from None


def object_levels(obj, settings: Settings) -> list[tuple[str, str, object]]:
    """The mesh levels the sweep draws of ``obj`` (:func:`~gpuobjects.compare.levels.levels_of`)."""
    return levels_of(obj, settings.decimation, settings.max_triangles)


class ObjectSweep:
    """What the cells of one object share, each part made once when a cell first
    needs it and kept for the cells that follow: the object alone in the scene,
    its silhouette point, its mesh levels (as trimesh and as drawn), each level's
    geometric error, the twin's reference frame at a zoom (the last ``keep``
    zooms), the pyrender timings. A *cell* is one row: (zoom, level), level None
    for the procedural path. The serial sweep goes through an object's cells in
    :meth:`cells` order; on Dask, one worker builds the object's point and levels
    and every worker that runs its cells makes its own sweep from those
    (:meth:`parts`; :mod:`gpuobjects.compare.cluster_worker`), so the numbers are
    computed by the same code and no level is built twice."""

    def __init__(self, scene, obj, settings: Settings, levels=None, keep: int = 1, point=None, renderer=None):
        self.obj, self.settings, self.keep = obj, settings, keep
        self.camera = scene.camera.with_resolution(*settings.resolution)
        self.alone = replace(scene, objects=(obj,), camera=self.camera)
        self.point = object_point(scene, obj, self.camera) if point is None else point
        if renderer is not None:            # a zoom beyond float64: refused before work
            deepest = zoomed(self.camera, self.point, max(settings.zooms))
            renderer.check_limits(self.alone.with_camera(deepest), deepest)
        levels = object_levels(obj, settings) if levels is None else levels
        self.meshes = [(fam, name, mesh, Mesh.from_level(mesh, obj.surface_material, name))
                       for fam, name, mesh in levels]
        lo, hi = obj.bounds()
        self.radius = 0.5 * np.linalg.norm(hi - lo)
        self.base = dict(object=obj.name or obj.TYPE, type=obj.TYPE, samples=self.camera.samples)
        self._geometry: dict[int, tuple[float, float]] = {}
        self._references: dict[float, object] = {}
        self._pyrender: dict[str, float] | None = None
        self.pyrender_window: tuple[float, float] | None = None

    def parts(self):
        """(silhouette point, levels): what another process's sweep of the object can be
        made from without building a level again."""
        return self.point, [(fam, name, mesh) for fam, name, mesh, _ in self.meshes]

    def cells(self) -> list[tuple[float, int | None]]:
        """(zoom, level index or None) of every row, in the rows' order."""
        return [(zoom, level) for zoom in self.settings.zooms for level in (None, *range(len(self.meshes)))]

    def levels(self) -> list[tuple[str, str, int]]:
        """(family, name, triangles) of each level."""
        return [(fam, name, len(mesh.faces)) for fam, name, mesh, _ in self.meshes]

    def geometry(self, level: int) -> tuple[float, float]:
        if level not in self._geometry:
            self._geometry[level] = geometric_error(self.obj, self.meshes[level][2])
        return self._geometry[level]

    def view(self, zoom: float):
        """(the object alone seen zoomed, its camera)."""
        cam = zoomed(self.camera, self.point, zoom)
        return self.alone.with_camera(cam), cam

    def reference(self, zoom: float):
        if zoom not in self._references:
            self.given(zoom=zoom, reference=render_reference(*self.view(zoom)))
        return self._references[zoom]

    def given(self, zoom=None, reference=None, level=None, geometry=None) -> None:
        """Take what another process computed by this same code: the reference frame at
        ``zoom``, level ``level``'s geometric error."""
        if reference is not None:
            while zoom not in self._references and len(self._references) >= self.keep:
                self._references.pop(next(iter(self._references)))
            self._references[zoom] = reference
        if geometry is not None:
            self._geometry[level] = geometry

    def pyrender_ms(self) -> dict[str, float]:
        """{level name: ms} through pyrender, every level timed in one run when first asked
        (perspective cameras, ``settings.pyrender``; else {}); its wall-clock window is kept."""
        if self._pyrender is None:
            self._pyrender = {}
            if self.settings.pyrender and not self.camera.orthographic:
                from .pyrender_timing import time_levels

                start = time.time()
                self._pyrender = time_levels([(name, mesh) for _, name, mesh, _ in self.meshes], self.camera,
                                             frames=self.settings.frames)
                self.pyrender_window = (start, time.time())
        return self._pyrender

    def drawn(self, zoom: float, level: int | None):
        """(the scene a cell draws, its camera): the object, or its mesh level, seen zoomed."""
        view, cam = self.view(zoom)
        return (view if level is None else replace(view, objects=(self.meshes[level][3],))), cam

    def row(self, renderer, zoom: float, level: int | None, windows: list | None = None,
            pyrender: bool = True) -> dict:
        """The row of one cell. ``windows``, when given, gets the wall-clock (start, stop)
        of each timing the row's timing columns come from. ``pyrender`` False leaves a mesh
        row's ``pyrender_ms`` None, for the caller to fill from :meth:`pyrender_ms` run apart."""
        view, cam = self.view(zoom)
        ref = self.reference(zoom)
        start = time.time()
        cost = measure_frame(renderer, *self.drawn(zoom, level), self.settings)
        if windows is not None:
            windows.append((start, time.time()))
        metrics = image_metrics(cost.pop("frame"), ref, view, cam)
        if level is None:
            return {**self.base, "path": "procedural", "family": "", "level": "exact", "triangles": 0,
                    "zoom": zoom, **metrics, "geom_err_max": 0.0, "geom_err_mean": 0.0, "geom_err_rel": 0.0,
                    **cost}
        fam, name, mesh, _ = self.meshes[level]
        g_max, g_mean = self.geometry(level)
        pyrender_ms = None
        if zoom == self.settings.zooms[0] and pyrender:
            pyrender_ms = self.pyrender_ms().get(name)
            if windows is not None and self.pyrender_window is not None:
                windows.append(self.pyrender_window)
        return {**self.base, "path": "mesh", "family": fam, "level": name, "triangles": len(mesh.faces),
                "zoom": zoom, **metrics, "geom_err_max": g_max, "geom_err_mean": g_mean,
                "geom_err_rel": g_max / self.radius, **cost, "pyrender_ms": pyrender_ms}


def object_rows(renderer, scene, obj, settings: Settings, progress=None, levels=None, point=None) -> list[dict]:
    """The rows of one object: the procedural path and every level (``levels``, default
    :func:`object_levels`) at every zoom, zoomed into ``point`` (default :func:`object_point`)."""
    sweep = ObjectSweep(scene, obj, settings, levels, renderer=renderer, point=point)
    rows = []
    for zoom, level in sweep.cells():
        rows.append(sweep.row(renderer, zoom, level))
        if progress and level is not None:
            progress()
    return rows


def cheapest(rows, target_px: float) -> list[dict]:
    """Per object and zoom, the mesh level with the fewest triangles whose
    silhouette error meets ``target_px`` (None where none does), beside the
    procedural row: the answer to "how many triangles would I need"."""
    out = []
    keys = sorted({(r["object"], r["zoom"]) for r in rows}, key=lambda k: (k[0], k[1]))
    for obj, zoom in keys:
        here = [r for r in rows if r["object"] == obj and r["zoom"] == zoom]
        proc = next(r for r in here if r["path"] == "procedural")
        ok = [r for r in here if r["path"] == "mesh" and r["silhouette_err_px"] <= target_px]
        best = min(ok, key=lambda r: (r["triangles"], r["frame_ms"])) if ok else None
        out.append(dict(object=obj, zoom=zoom, target_px=target_px, procedural=proc, mesh=best))
    return out
