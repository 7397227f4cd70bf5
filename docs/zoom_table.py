"""The zoom demo's table: an ellipse (a conic, scenes/zoom_ellipse.toml) zoomed
into a silhouette point, procedural beside mesh levels and a texture of it.

    python docs/zoom_table.py    # writes docs/zoom_ellipse/ and docs/tables/zoom.md

It runs what `gpuobjects zoom scenes/zoom_ellipse.toml -o docs/zoom_ellipse
--zooms 1,10,100,1000,1e4,1e5,1e6,1e7` runs (`gpuobjects.compare.zoom.run`,
default settings otherwise) and writes that
command's outputs (contact sheet, animation, plot, zoom.csv) into
docs/zoom_ellipse/, then the table below from the same rows.
"""

from __future__ import annotations

import io

import measured
from gpuobjects import Renderer, load_scene
from gpuobjects.compare.zoom import ZoomSettings, run
from gpuobjects.outputs import staged_folder
from gpuobjects.resources import scene_dir


ZOOMS = (1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7)
"""1x to 1e7x: past about 1e2x the conic is cast in double (gpuobjects/precision.py)."""


def cell(v: float) -> str:
    if v == 0.0:
        return "0"
    return f"{v:.0f}" if v >= 10.0 else f"{v:.2g}"


def main() -> None:
    scene = load_scene(scene_dir() / "zoom_ellipse.toml")
    renderer = Renderer()
    renderer.check_limits(scene, scene.camera)
    settings = ZoomSettings(zooms=ZOOMS)
    with staged_folder(measured.DOCS / "zoom_ellipse") as stage:
        rows = run(renderer, scene, stage, settings)
    zooms = list(settings.zooms)
    out = io.StringIO()
    out.write("Max silhouette error in pixels against the float64 twin (to 1e-4 px by bisection), per path "
              f"and zoom factor, {scene.camera.width} x {scene.camera.height}. The mesh levels are the nearest "
              f"to the triangle budgets {', '.join(f'{n:,}' for n in settings.levels)}; the texture is the 1x "
              "frame magnified with bilinear filtering. Errors of hundreds of pixels, the frame's own size, "
              "mean that nothing right is left in the view. The pictures, the animation and the CSV are in "
              "[`docs/zoom_ellipse/`](../zoom_ellipse/).\n\n")
    out.write("| path | triangles | " + " | ".join(f"{z:g}x" for z in zooms) + " |\n")
    out.write("|---|---|" + "---|" * len(zooms) + "\n")
    for key in dict.fromkeys((r["path"], r["level"]) for r in rows):
        here = {r["zoom"]: r for r in rows if (r["path"], r["level"]) == key}
        first = next(iter(here.values()))
        label = "procedural" if key[0] == "procedural" else f"{key[0]} {key[1]}"
        out.write(f"| {label} | {first['triangles']:,} | "
                  + " | ".join(cell(here[z]["silhouette_err_px_max"]) for z in zooms) + " |\n")
    measured.write("zoom", "Zoom into an ellipse's silhouette", renderer.gl_renderer, out.getvalue())


if __name__ == "__main__":
    main()
