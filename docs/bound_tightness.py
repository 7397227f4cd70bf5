"""Bounding-area tightness: the fragments each primitive's bound invokes per
pixel the primitive covers (1 = exact), on a standard view.

    python docs/bound_tightness.py      # writes docs/tables/bound_tightness.md

Standard view: each GPU Object of scenes/gallery.toml alone, seen from the
direction (0.35, 0.45, 1) at four times the half diagonal of its bounds,
fov_y 40 degrees, 512 x 512. Fragments come from `Renderer.bound_fragments`,
covered pixels from the float64 twin.
"""

from __future__ import annotations

import io
from dataclasses import replace

import numpy as np

import measured
from gpuobjects import Camera, Renderer, load_scene, render_reference
from gpuobjects.resources import scene_dir

BOUNDS = {
    "sphere": "tangent-circle square (Algorithm 3)",
    "circle": "octagon in the disk's plane",
    "triangle": "the triangle, one pixel wider",
    "parallelogram": "the parallelogram, one pixel wider",
    "cylinder": "screen quad along the axis",
    "cone": "screen quad along the axis",
    "box": "back faces",
    "parallelepiped": "back faces",
    "tetrahedron": "back faces",
}


def bound_name(obj) -> str:
    if obj.TYPE == "quadric":
        return "silhouette octagon" if obj.is_ellipsoid else "box back faces"
    if obj.TYPE == "conic":
        return "one rectangle per branch" if obj.kind == "hyperbola" else "rectangle around the region"
    return BOUNDS[obj.TYPE]


def main() -> None:
    scene = load_scene(scene_dir() / "gallery.toml")
    renderer = Renderer()
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| object | type | bounding area | fragments per covered pixel |\n|---|---|---|---|\n")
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
        out.write(f"| {obj.name} | {obj.TYPE} | {bound_name(obj)} | {fragments / covered:.3f} |\n")
    measured.write("bound_tightness", "Bounding-area tightness", renderer.gl_renderer, out.getvalue())


if __name__ == "__main__":
    main()
