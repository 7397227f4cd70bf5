"""The zoom demo into a shadow's edge (``gpuobjects zoom --at`` a pixel in a shadow;
docs/shadows.md): the scene's shadowed light whose shadow holds that pixel, its edge found
by bisection on the twin along the pixel's row (:func:`~gpuobjects.compare.shadow_edges.edge_point`),
zoomed into over the zoom factors, and drawn with that light's shadows ``exact`` and by maps
of two resolutions (the light's and a quarter of it). At each factor each path's edge error
against the twin (:func:`~gpuobjects.compare.shadow_edges.edge_error`: mean pixels between GL's
edge and the exact one) is measured. The map's error grows with the zoom, as its texels
grow on screen; the exact shadow's stays at zero. Outputs, each to a temporary name then
renamed: ``contact_sheet.png`` (rows: zooms; columns: paths, wrong pixels in magenta),
``shadow_edge_error_vs_zoom.png`` (log-log) and ``zoom.csv``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..outputs import write_figure
from ..reference import trace, visibility_frame
from .metrics import rays_at
from .shadow_edges import edge_length, edge_point, gl_visibility, with_light
from .sweep import zoomed
from .zoom import _write_csv, contact_sheet

CELL = 192
"""Pixels a side of each cell (the demo's frames, square)."""


def shadow_light_at(scene, camera, at) -> int | None:
    """The index of the first shadowed light whose shadow (the twin's) holds pixel ``at``, or None."""
    x, y = at
    if not (0.0 <= x < camera.width and 0.0 <= y < camera.height):
        return None
    o, d = rays_at(camera, np.array([x]), np.array([y]))
    t, k, *_ = trace(scene, camera, rays=(o.reshape(1, 1, 3), d.reshape(1, 1, 3)))
    if k[0] < 0:
        return None
    from ..reference import light_visibility

    p = (o[0] + t[0] * d[0])[None]
    for i, light in enumerate(scene.lights):
        if light.casts_shadows and light_visibility(scene, p, camera.eye, lights=[light], receivers=k[0])[0][0] < 0.5:
            return i
    return None


def paths(light) -> list[tuple[str, dict]]:
    low = max(16, light.shadow_resolution // 4)
    return [("exact", {"shadow": "exact"}),
            (f"map {light.shadow_resolution}", {"shadow": "map", "shadow_resolution": light.shadow_resolution}),
            (f"map {low}", {"shadow": "map", "shadow_resolution": low})]


def run(renderer, scene, out_dir: Path, zooms, at, light: int, progress=None, cell: int = CELL) -> list[dict]:
    """Measure and write everything (module docstring) in cells of ``cell`` pixels a side;
    returns the CSV rows."""
    camera = scene.camera
    try:
        point = edge_point(scene, light, at, camera)
    except ValueError as exc:
        raise InputError(str(exc), file=scene.path, key="--at") from None
    rows, sheet = [], []
    for zoom in zooms:
        cam = zoomed(camera, point, zoom).with_resolution(cell, cell)
        twin = visibility_frame(scene, cam, light)
        lit = renderer.render(with_light(scene, light, shadow="none"), cam)
        dark = renderer.render(with_light(scene, light, remove=True), cam)
        images = []
        for label, changes in paths(scene.lights[light]):
            variant = with_light(scene, light, **changes)
            frame = renderer.render(variant, cam)
            vis = gl_visibility(renderer, variant, light, cam, frames=(frame, lit, dark))
            seen = np.isfinite(vis) & np.isfinite(twin)
            wrong = seen & ((vis < 0.5) != (twin < 0.5))
            length = edge_length(np.where(seen, twin < 0.5, False))
            err = float(wrong.sum()) / max(length, 1)
            rows.append({"zoom": zoom, "path": label, "edge_error_px": err, "wrong_px": int(wrong.sum()),
                         "edge_px": length, "x": point[0], "y": point[1], "z": point[2]})
            image = np.clip(frame.color[..., :3], 0.0, 1.0).copy()
            image[wrong] = (1.0, 0.0, 1.0)
            images.append((label, image, err))
        sheet.append((zoom, images))
        if progress:
            progress()
    write_outputs(out_dir, rows, sheet, scene, light)
    return rows


def write_outputs(out_dir: Path, rows, sheet, scene, light) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_csv(out_dir / "zoom.csv", rows)
    contact_sheet(out_dir / "contact_sheet.png", sheet,
                  f"light[{light}]: zoom into a shadow edge (mean edge error; magenta: wrong side)")
    _plot(out_dir / "shadow_edge_error_vs_zoom.png", rows)


def _plot(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    floor = 1e-3
    fig, ax = plt.subplots(figsize=(6, 4))
    for label in dict.fromkeys(r["path"] for r in rows):
        rs = [r for r in rows if r["path"] == label]
        ax.loglog([r["zoom"] for r in rs], [max(r["edge_error_px"], floor) for r in rs], "o-", label=label,
                  lw=2.5 if label == "exact" else 1.2)
    ax.axhline(0.5, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("zoom factor")
    ax.set_ylabel(f"shadow edge error, mean (px; {floor:g} = none)")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    write_figure(path, fig)
