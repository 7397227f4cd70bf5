"""The torus, superquadric and implicit surfaces measured (docs/implicit.md): frame time of each new kind
against the built-in quadric, side by side in one process; the GL frame's agreement with the
float64 twin; and the mesh levels of the torus, the superquadric and the genus-2 surface.

    python docs/kinds_table.py          # writes docs/tables/kinds.md

Frame time: each shape alone, framed, 256 x 256, the median of 15 draws + glFinish after 3
warm-up draws (`Renderer.time_frames`), the kinds interleaved in three rounds, the best round
kept; the ratio is to the built-in quadric (an ellipsoid) measured in the same rounds.
Agreement: max relative depth error and pixels showing another object than the twin, off the
1e-3 px band (`gpuobjects.reference.unstable_pixels`). Mesh levels: triangles and the
two-sided geometric error (`gpuobjects.primitives.meshing.geometric_error`) relative to the
shape's size, for the levels up to 300,000 triangles.
"""

from __future__ import annotations

import io
import sys

import numpy as np

import measured
from gpuobjects import Camera, Scene, render_reference
from gpuobjects.gl.renderer import Renderer
from gpuobjects.lighting import Light, Material
from gpuobjects.primitives import Implicit, Quadric, Superquadric, Torus
from gpuobjects.primitives.meshing import geometric_error
from gpuobjects.reference import unstable_pixels

RED = Material("red", (0.8, 0.2, 0.15), 0.5, 40.0)
METABALLS = ("0.35 - exp(-9 * ((x - 0.42)^2 + y^2 + z^2)) - exp(-9 * ((x + 0.42)^2 + y^2 + z^2)) "
             "- exp(-9 * (x^2 + (y - 0.55)^2 + z^2)) - exp(-9 * (x^2 + (y + 0.1)^2 + (z - 0.5)^2))")


def shapes():
    return [("quadric (ellipsoid, built in)", Quadric.example("ellipsoid", material=RED)),
            ("torus", Torus.example(material=RED)),
            ("superquadric (e1 0.5, e2 1.3)", Superquadric.example(material=RED)),
            ("superquadric (near a box, e 0.1)", Superquadric.make([0, 0, 0], [0.8, 0.6, 0.5], None, 0.1, 0.1, RED)),
            ("implicit: sphere", Implicit.example("sphere", material=RED)),
            ("implicit: genus 2", Implicit.example("genus 2", material=RED)),
            ("implicit: four metaballs (exp)", Implicit.make(METABALLS, [[-1.2, -1.0, -1.0], [1.2, 1.3, 1.3]],
                                                             material=RED))]


def framed(obj, size=256):
    lo, hi = obj.bounds()
    c, r = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    eye = c + 2.6 * r * np.array([0.35, 0.55, 0.76]) / np.linalg.norm([0.35, 0.55, 0.76])
    return Camera(eye, c, fov_y=50.0, near=0.05 * r, far=20.0 * r, resolution=(size, size))


def main() -> None:
    r = Renderer()
    items = shapes()
    lights = (Light("ambient", intensity=0.1), Light("directional", vector=(-0.4, -1.0, -0.6)))
    scenes = [Scene(framed(obj), (obj,), lights) for _, obj in items]
    best = [np.inf] * len(items)
    for _ in range(3):
        for i, sc in enumerate(scenes):
            gpu = r.prepare(sc)
            try:
                target = r.target(sc.camera.width, sc.camera.height, False)
                best[i] = min(best[i], float(np.median(r.time_frames(gpu, sc.camera, target, 15, 3))))
            finally:
                gpu.release()
        print("round:", [f"{b:.1f}" for b in best], file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| shape | median ms (256 x 256) | vs the built-in quadric | covered px | max depth error "
              "vs twin | px off the twin |\n|---|---|---|---|---|---|\n")
    for (name, obj), sc, ms in zip(items, scenes, best):
        frame, ref = r.render(sc), render_reference(sc)
        unstable = unstable_pixels(sc, eps_px=1e-3)
        both = (frame.object_id > 0) & (ref.object_id > 0) & ~unstable
        rel = np.abs(frame.depth[both] - ref.depth[both]) / ref.depth[both]
        wrong = int(((frame.object_id > 0) != (ref.object_id > 0))[~unstable].sum())
        out.write(f"| {name} | {ms:.2f} | {ms / best[0]:.1f}x | {int((ref.object_id > 0).sum())} | "
                  f"{rel.max():.1e} | {wrong} |\n")
    out.write("\nMesh levels (the kinds' `mesh_levels()`, what `compare` sweeps):\n\n"
              "| shape | level | triangles | max error / size | mean error / size |\n|---|---|---|---|---|\n")
    for name, obj in (("torus", Torus.example()), ("superquadric", Superquadric.example()),
                      ("genus 2", Implicit.example("genus 2"))):
        lo, hi = obj.bounds()
        size = float(np.linalg.norm(hi - lo))
        for label, mesh in obj.mesh_levels().up_to(300_000):       # the finer ones are not built
            mx, mean = geometric_error(obj, mesh)
            out.write(f"| {name} | {label} | {len(mesh.faces):,} | {mx / size:.1e} | {mean / size:.1e} |\n")
            print(name, label, len(mesh.faces), file=sys.stderr)
    measured.write("kinds", "The torus, superquadric and implicit surfaces: frame time, agreement, mesh levels",
                   r.gl_renderer, out.getvalue(), timed=True)


if __name__ == "__main__":
    main()
