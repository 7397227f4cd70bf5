"""The measured precision table: GL frame against the float64 twin, 512 x 512.

    python docs/precision_table.py      # writes docs/tables/precision.md

Columns: max relative depth error and max normal error (degrees) at pixels
one pixel away from edges, max colour difference (8-bit codes), pixels
showing another object than the twin outside the 1e-3 px edge band, and the
number of pixels inside that band (excluded from the coverage check).
"""

import io
import sys

import numpy as np

import measured
from gpuobjects import Camera, Renderer, render_reference
from gpuobjects.reference import unstable_pixels

sys.path.insert(0, str(measured.ROOT / "tests"))

from support.frames import interior, normal_error_deg, relative_depth_error  # noqa: E402
from support.scenes import plane_mesh, scene, sphere  # noqa: E402


def cases():
    persp = Camera(eye=[0.7, 0.9, 4.5], target=[0.1, 0, 0], fov_y=40, near=0.5, far=20, resolution=(512, 512))
    yield "sphere + mesh plane, perspective", scene(persp, plane_mesh(3.0, -0.6), sphere([0.15, -0.1, 0.2], 1.1))
    ortho = Camera(eye=[0.7, 0.9, 4.5], target=[0.1, 0, 0], projection="orthographic", view_height=3.2,
                   near=0.5, far=20, resolution=(512, 512))
    yield "sphere + mesh plane, orthographic", scene(ortho, plane_mesh(3.0, -0.6), sphere([0.15, -0.1, 0.2], 1.1))
    d = 3e5
    far = Camera(eye=[0, 0.1 * d, d], target=[0, 150, 0], fov_y=0.2, near=1, far=1e6, resolution=(512, 512))
    yield "near/far 1e6, sphere on a plane 3e5 away", scene(far, plane_mesh(2e4, 0.0), sphere([0, 300, 0], 300))
    off = np.array([1e5, -0.7e5, 0.4e5])
    moved = Camera(eye=off + [0.5, 1.5, 4], target=off, resolution=(512, 512))
    yield "world offset 1e5", scene(moved, plane_mesh(3.0, -0.5, offset=off), sphere(off + [0.2, 0.2, 0], 0.8))
    inside = Camera(eye=[0.1, 0.2, 0.3], target=[0, 0, -1], fov_y=60, near=0.05, resolution=(512, 512))
    yield "camera inside a sphere", scene(inside, sphere([0, 0, 0], 2.0), plane_mesh(1.0, -0.3, offset=(0, 0, -1)))


def main():
    renderer = Renderer()
    out = io.StringIO()
    out.write(f"Depth mode {renderer.depth_mode}. " + " ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| case | depth rel. err. | normal err. (deg) | colour err. (/255) | wrong object | edge-band px |\n")
    out.write("|---|---|---|---|---|---|\n")
    for name, sc in cases():
        f = renderer.render(sc, normals=True)
        r = render_reference(sc)
        band = unstable_pixels(sc)
        m = interior(r.object_id, 1) & (r.object_id > 0)
        wrong = int(((f.object_id != r.object_id) & ~band).sum())
        out.write(f"| {name} | {relative_depth_error(f, r, m).max():.1e} | {normal_error_deg(f, r, m).max():.1e} | "
                  f"{np.abs(f.color[m, :3] - r.color[m, :3]).max() * 255:.2f} | {wrong} | {int(band.sum())} |\n")
    measured.write("precision", "Measured precision: the GL frame against the float64 twin", renderer.gl_renderer,
                   out.getvalue())


if __name__ == "__main__":
    main()
