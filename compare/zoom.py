"""The zoom demo: resolution independence you can see (``gpuobjects zoom``).

The first GPU Object of the scene, alone, is zoomed into a point of its
silhouette (bisected on the float64 twin's coverage, or the hit under
``--at X,Y``) over the zoom factors, and drawn by:

* the procedural path (the GL ray cast);
* mesh levels of it (its subdivision family, chosen by ``--levels``:
  triangle budgets, the nearest level each), drawn by the GL mesh pass;
* a texture of it: the 1x frame (the scene's resolution, 512 x 512 for
  ``scenes/zoom_ellipse.toml``) magnified with bilinear filtering, as a
  textured quad facing the camera shows it (the paper's Figure 2).

At each factor every path's silhouette error against the twin is measured
(pixels, to 1e-4 px by bisection, ``metrics.silhouette_error``). Outputs, each
written to a temporary name and renamed: ``contact_sheet.png`` (rows: zoom
factors; columns: paths, each labelled with its error), ``zoom.gif`` (the
continuous zoom, the paths side by side), ``silhouette_error_vs_zoom.png``
(log-log) and ``zoom.csv``.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..images import to_srgb8
from ..outputs import atomic_write, write_figure
from ..primitives import Mesh
from ..primitives.meshing import pick_levels
from ..reference import render_reference
from .metrics import rays_at, silhouette_error
from .sweep import silhouette_point, zoomed


SILHOUETTE_ANGLE = 37.0
"""Degrees (counter-clockwise from the image's +x, about the object's projected centre) of the
silhouette point zoomed into by default: a generic one, as the ends of a symmetric shape's axes
are where its mesh levels put vertices, and their error there is second order."""


@dataclass
class ZoomSettings:
    zooms: tuple[float, ...] = (1.0, 10.0, 100.0, 1e3, 1e4)
    levels: tuple[int, ...] = (100, 500, 2000, 30_000)
    at: tuple[float, float] | None = None
    animation_frames: int = 36
    animation_size: int = 160


def subject(scene):
    """The first GPU Object (not a mesh) of the scene."""
    for obj in scene.objects:
        if obj.GPU_OBJECT:
            return obj
    raise InputError("the scene has no GPU Object to zoom into (only meshes)", file=scene.path)


def zoom_point(scene, camera, at=None) -> np.ndarray:
    """The world point zoomed into: the twin's silhouette point, or the hit under pixel ``at`` (x, y)."""
    if at is None:
        try:
            return silhouette_point(scene, camera, angle=SILHOUETTE_ANGLE)
        except ValueError as exc:
            raise InputError(str(exc), file=scene.path, key="--at") from None
    x, y = at
    if not (0.0 <= x < camera.width and 0.0 <= y < camera.height):
        raise InputError(f"pixel ({x:g}, {y:g}) lies outside the {camera.width} x {camera.height} frame", key="--at")
    o, d = rays_at(camera, np.array([x]), np.array([y]))
    cos = d @ camera.forward
    t = scene.objects[0].first_hit(o, d, camera.near / cos, camera.far / cos)[0][0]
    if not np.isfinite(t):
        raise InputError(f"pixel ({x:g}, {y:g}) does not show the object", key="--at")
    return o[0] + t * d[0]


def texture_view(texture, coverage, camera, zoomed_camera):
    """The 1x frame as a texture on a quad facing the camera, seen through the
    zoomed camera: bilinear samples of it (colour, and coverage > 0.5)."""
    h, w = coverage.shape
    zh, zw = zoomed_camera.height, zoomed_camera.width
    # where the zoomed pixel centres fall in the 1x image: through the same eye,
    # the rays of the zoomed view meet the 1x image plane at these pixels
    o, d = zoomed_camera.world_rays()
    d = d.reshape(-1, 3)
    v = d @ camera.view_from_world()[:3, :3].T
    he = camera.half_extent
    if camera.orthographic:
        ov = (o.reshape(-1, 3) - camera.eye) @ camera.view_from_world()[:3, :3].T
        ndc = ov[:, :2] / he
    else:
        ndc = (v[:, :2] / -v[:, 2:3]) / he
    col = (ndc[:, 0] + 1.0) * 0.5 * w - 0.5
    row = (1.0 - ndc[:, 1]) * 0.5 * h - 0.5
    c0 = np.clip(np.floor(col).astype(int), 0, w - 1)
    r0 = np.clip(np.floor(row).astype(int), 0, h - 1)
    c1, r1 = np.clip(c0 + 1, 0, w - 1), np.clip(r0 + 1, 0, h - 1)
    fc, fr = np.clip(col - c0, 0.0, 1.0)[:, None], np.clip(row - r0, 0.0, 1.0)[:, None]

    def sample(img):
        img = img.reshape(h, w, -1)
        top = img[r0, c0] * (1 - fc) + img[r0, c1] * fc
        bottom = img[r1, c0] * (1 - fc) + img[r1, c1] * fc
        return (top * (1 - fr) + bottom * fr).reshape(zh, zw, -1)

    color = sample(texture)
    cov = sample(coverage.astype(np.float64))[..., 0] > 0.5
    return color, cov


class ZoomDemo:
    """What the demo's cells share: the subject alone, the point zoomed into, the
    mesh levels as drawn, the twin's coverage at a zoom (the last ``keep`` zooms).
    A cell is one path at one zoom (:meth:`cell`) or one frame of the animation
    (:meth:`animation_frame`); both take the texture, the 1x frame (:meth:`texture`),
    made once for the whole demo. The serial run goes through the cells in order;
    on Dask one worker makes the point, the levels and the texture, and every
    worker that runs cells makes its demo from them (``point``, ``levels``;
    :mod:`gpuobjects.compare.cluster_worker`)."""

    def __init__(self, scene, settings: ZoomSettings, point=None, levels=None, keep: int = 1, renderer=None):
        self.obj = subject(scene)
        self.settings, self.keep = settings, keep
        self.camera = scene.camera
        self.alone = replace(scene, objects=(self.obj,))
        self.point = zoom_point(self.alone, self.camera, settings.at) if point is None else np.asarray(point)
        if renderer is not None:            # a zoom beyond float64: refused before work
            deepest = zoomed(self.camera, self.point, max(settings.zooms))
            renderer.check_limits(self.alone.with_camera(deepest), deepest)
        self.levels = levels if levels is not None else [
            (name, len(mesh.faces), Mesh.from_level(mesh, self.obj.surface_material, name))
            for name, mesh in pick_levels(self.obj, settings.levels)]
        self._truth: dict[float, np.ndarray] = {}

    def texture(self, renderer):
        """(colour, coverage) of the 1x frame: the texture path's image."""
        base = renderer.render(self.alone, self.camera)
        return base.color[..., :3], base.object_id > 0

    def paths(self) -> list[tuple[str, str, int]]:
        """(path, level, triangles) of each column: procedural, the mesh levels, the texture."""
        return [("procedural", "exact", 0), *(("mesh", name, triangles) for name, triangles, _ in self.levels),
                ("texture", f"{self.camera.width}x{self.camera.height}", 0)]

    def truth(self, zoom: float) -> np.ndarray:
        if zoom not in self._truth:
            while len(self._truth) >= self.keep:
                self._truth.pop(next(iter(self._truth)))
            cam = zoomed(self.camera, self.point, zoom)
            self._truth[zoom] = render_reference(self.alone.with_camera(cam), cam).object_id > 0
        return self._truth[zoom]

    def cell(self, renderer, zoom: float, k: int, texture):
        """Path ``k`` of :meth:`paths` at ``zoom``: (its CSV row, (label, image, max error))."""
        path, level, triangles = self.paths()[k]
        cam = zoomed(self.camera, self.point, zoom)
        view = self.alone.with_camera(cam)
        truth = self.truth(zoom)
        if path == "texture":
            img, coverage = texture_view(*texture, self.camera, cam)
        else:
            drawn = view if path == "procedural" else replace(view, objects=(self.levels[k - 1][2],))
            frame = renderer.render(drawn, cam)
            img, coverage = frame.color[..., :3], frame.object_id > 0
        err_max, err_mean = silhouette_error(coverage, truth, view, cam)
        row = {"path": path, "level": level, "triangles": triangles, "zoom": zoom,
               "silhouette_err_px_max": err_max, "silhouette_err_px_mean": err_mean}
        return row, (f"{path} {level}" if path != "procedural" else "procedural", img, err_max)

    def animation_zooms(self) -> list[float]:
        return list(np.geomspace(min(self.settings.zooms), max(self.settings.zooms), self.settings.animation_frames))

    def animation_frame(self, renderer, zoom: float, texture) -> np.ndarray:
        """One frame of the continuous zoom (sRGB 8-bit): procedural | finest mesh level | texture."""
        size = self.settings.animation_size
        cam = zoomed(self.camera.with_resolution(size, size), self.point, zoom)
        view = self.alone.with_camera(cam)
        tiles = [renderer.render(view, cam).color[..., :3]]
        if self.levels:
            tiles.append(renderer.render(replace(view, objects=(self.levels[-1][2],)), cam).color[..., :3])
        tiles.append(texture_view(*texture, self.camera, cam)[0])
        strip = np.concatenate([np.pad(t, ((2, 2), (2, 2), (0, 0)), constant_values=1.0) for t in tiles], axis=1)
        return to_srgb8(np.clip(strip, 0.0, 1.0))


def run(renderer, scene, out_dir: Path, settings: ZoomSettings, progress=None) -> list[dict]:
    """Measure and write everything (see the module docstring); returns the CSV rows."""
    demo = ZoomDemo(scene, settings, renderer=renderer)
    texture = demo.texture(renderer)
    rows, sheet = [], []
    for zoom in settings.zooms:
        images = []
        for k in range(len(demo.paths())):
            row, image = demo.cell(renderer, zoom, k, texture)
            rows.append(row)
            images.append(image)
        sheet.append((zoom, images))
        if progress:
            progress()
    frames = [demo.animation_frame(renderer, zoom, texture) for zoom in demo.animation_zooms()]
    write_outputs(out_dir, rows, sheet, demo.obj, frames)
    return rows


def write_outputs(out_dir: Path, rows, sheet, obj, frames) -> None:
    """zoom.csv, contact_sheet.png, silhouette_error_vs_zoom.png and zoom.gif (``frames``: the
    animation's sRGB 8-bit strips), each to a temporary name, renamed when complete."""
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_csv(out_dir / "zoom.csv", rows)
    contact_sheet(out_dir / "contact_sheet.png", sheet,
                  f"{obj.name or obj.TYPE}: zoom into a silhouette point (silhouette error, max)")
    _plot(out_dir / "silhouette_error_vs_zoom.png", rows)
    _animation(out_dir / "zoom.gif", frames)


def _write_csv(path, rows):
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write(path, out.getvalue().encode())


def contact_sheet(path, sheet, title: str):
    """The contact sheet: a row per zoom of ``sheet`` = [(zoom, [(label, linear RGB, error px)])],
    under ``title`` (the shadow zoom's too, gpuobjects/compare/zoom_shadow.py)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, cols = len(sheet), len(sheet[0][1])
    fig, axes = plt.subplots(rows, cols, figsize=(2.1 * cols, 2.25 * rows), squeeze=False)
    for i, (zoom, images) in enumerate(sheet):
        for j, (label, img, err) in enumerate(images):
            ax = axes[i, j]
            ax.imshow(to_srgb8(np.clip(img, 0.0, 1.0)), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{label}\n{err:.2g} px", fontsize=7)
            if j == 0:
                ax.set_ylabel(f"zoom {zoom:g}x", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    write_figure(path, fig)


def _plot(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    floor = 1e-4
    fig, ax = plt.subplots(figsize=(6, 4))
    keys = list(dict.fromkeys((r["path"], r["level"]) for r in rows))
    for kind, level in keys:
        rs = [r for r in rows if (r["path"], r["level"]) == (kind, level)]
        label = "procedural" if kind == "procedural" else f"{kind} {level}"
        ax.loglog([r["zoom"] for r in rs], [max(r["silhouette_err_px_max"], floor) for r in rs], "o-", label=label,
                  lw=2.5 if kind == "procedural" else 1.2)
    ax.axhline(0.5, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("zoom factor")
    ax.set_ylabel(f"silhouette error, max (px; {floor:g} = none)")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    write_figure(path, fig)


def _animation(path, frames):
    """The continuous zoom, procedural | finest mesh level | texture side by side, as a GIF."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=90, loop=0)
    atomic_write(path, buf.getvalue())
