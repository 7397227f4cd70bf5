"""Print the README's bounding-area tightness table: fragments each
primitive's bound invokes per pixel it covers, on a standard view.

Standard view: each GPU Object of scenes/gallery.toml alone, seen from the
direction (0.35, 0.45, 1) at four times the half diagonal of its bounds,
fov_y 40 degrees, 512 x 512. Run: python docs/bound_tightness.py
"""

from __future__ import annotations

import datetime
from dataclasses import replace

import numpy as np

from gpuobjects import Camera, Renderer, load_scene, render_reference
from gpuobjects.resources import scene_dir


def main() -> None:
    scene = load_scene(scene_dir() / "gallery.toml")
    renderer = Renderer()
    print(f"GL_RENDERER: {renderer.gl_renderer}; {datetime.date.today()}\n")
    print("| object | type | bounding area | fragments per covered pixel |")
    print("|---|---|---|---|")
    direction = np.array([0.35, 0.45, 1.0]) / np.linalg.norm([0.35, 0.45, 1.0])
    for obj in scene.objects:
        if obj.TYPE == "mesh":
            continue
        lo, hi = obj.bounds()
        center, size = 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo)
        cam = Camera(eye=center + 4.0 * size * direction, target=center, fov_y=40.0, near=0.01 * size,
                     far=100.0 * size, resolution=(512, 512))
        alone = replace(scene, objects=(obj,), camera=cam)
        fragments = renderer.bound_fragments(alone)[1]
        covered = int(render_reference(alone).coverage.sum())
        print(f"| {obj.name} | {obj.TYPE} | {BOUNDS[obj.TYPE]} | {fragments / covered:.3f} |")


BOUNDS = {
    "sphere": "tangent-circle square (Algorithm 3)",
    "circle": "octagon in the disk's plane",
    "triangle": "the triangle, one pixel wider",
    "parallelogram": "the parallelogram, one pixel wider",
    "conic": "rectangle(s) around the region",
    "quadric": "silhouette octagon (ellipsoid) / box back faces",
    "cylinder": "screen quad along the axis",
    "cone": "screen quad along the axis",
    "box": "back faces",
    "parallelepiped": "back faces",
    "tetrahedron": "back faces",
}

if __name__ == "__main__":
    main()
