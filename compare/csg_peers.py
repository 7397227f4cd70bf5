"""A CSG object three ways, side by side in one run: gpuobjects' ray cast,
OpenSCAD's preview (OpenCSG) and the mesh path (manifold3d booleans on
tessellated leaves, drawn by gpuobjects' mesh pass).

    python -m gpuobjects.compare.csg_peers SCENE ... [--size 512] [--segments 64] [--repeats 9] [-o FILE.md]

Each CSG object of SCENE is measured alone, seen by the scene's camera at
``size`` x ``size``. Frame time is the median wall clock of draw + glFinish
over 30 frames after warm-up (gpuobjects and the mesh path). OpenSCAD has no
frame loop to time from outside, so for all three the *image* cost is also
measured the same way: the time to produce a PNG at ``size`` minus the
time at 16 x 16, the median over ``repeats`` such pairs, which leaves out
start-up, parsing and tree building and keeps rasterisation, read-back and
encoding (OpenSCAD: ``openscad --preview -o x.png`` on one Xvfb server, on
the same Mesa llvmpipe through GLX). Accuracy is against the float64 twin: the largest relative depth
error where both show the same surface (off the twin's depth edges), and
the pixels covered by one and not the other (off a 1e-3 px band around the
twin's edges). OpenSCAD draws the same
facets as the mesh path (``$fn = segments``, icospheres there and polygons
here aside), so its error is of the mesh path's order; its pixels are not
read back (its camera's field of view is fixed at 22.5 degrees and the eye is
moved back to frame the same view).

Needs the optional peers: Debian's ``openscad`` and ``xvfb`` (skipped with a
note when missing) and PyPI's ``manifold3d`` (``pip install
'gpuobjects[peers]'``).
"""

from __future__ import annotations

import argparse
import datetime
import io
import os
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..gl.renderer import Renderer
from ..images import write_frame
from ..outputs import atomic_write
from ..primitives import Csg, Mesh
from ..primitives.base import scad_matrix
from ..reference import render_reference, unstable_pixels
from ..scene import load_scene
from .metrics import edges

OPENSCAD_FOV = 22.5
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


# -- OpenSCAD --------------------------------------------------------------------
def scad_source(csg, segments: int) -> str:
    """The CSG object as an OpenSCAD program (each leaf's ``openscad``, the tree as nested operations)."""
    return f"// {csg.name}: y-up scene coordinates turned to OpenSCAD's z-up\n" \
           f"multmatrix({scad_matrix(Y_UP_TO_Z_UP, np.zeros(3))})\n{csg.openscad_tree(segments)}\n"


def openscad_camera(camera) -> str:
    """``--camera`` eye and centre in z-up coordinates, the eye moved back so
    that OpenSCAD's fixed 22.5 degree field of view frames the same view."""
    target = camera.eye + camera.forward * np.linalg.norm(camera.target - camera.eye)
    scale = np.tan(np.radians(camera.fov_y) / 2.0) / np.tan(np.radians(OPENSCAD_FOV) / 2.0)
    eye = target + (camera.eye - target) * scale
    e, c = Y_UP_TO_Z_UP @ eye, Y_UP_TO_Z_UP @ target
    return ",".join(f"{v:.6g}" for v in (*e, *c))


def _timed_run(cmd, env=None) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


class _Xvfb:
    """One Xvfb server for all of OpenSCAD's runs (``xvfb-run`` would start one
    per run, whose noisy start-up then swamped the difference measured)."""

    def __enter__(self):
        read, write = os.pipe()
        self.proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x1024x24",
                                      "-nolisten", "tcp"], pass_fds=(write,), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(write)
        with os.fdopen(read) as f:
            display = f.readline().strip()
        if not display:
            self.proc.kill()
            raise RuntimeError("Xvfb did not start")
        self.env = {**os.environ, "DISPLAY": f":{display}"}
        return self

    def __exit__(self, *exc):
        self.proc.terminate()
        self.proc.wait()


def openscad_image_ms(csg, camera, size, segments, repeats) -> float | None:
    """The median over ``repeats`` pairs of runs, ``size`` then 16 x 16, of
    their difference in wall time (in pairs, so that the machine's drift
    cancels)."""
    if not (shutil.which("openscad") and shutil.which("Xvfb")):
        return None
    with tempfile.TemporaryDirectory() as tmp, _Xvfb() as x:
        scad = Path(tmp) / "object.scad"
        scad.write_text(scad_source(csg, segments))
        cam = openscad_camera(camera)

        def cmd(px):
            return ["openscad", "--preview", "-o", str(Path(tmp) / f"x{px}.png"), f"--imgsize={px},{px}",
                    f"--camera={cam}", str(scad)]

        _timed_run(cmd(16), x.env)                                          # warm the caches
        _timed_run(cmd(size), x.env)
        diffs = [_timed_run(cmd(size), x.env) - _timed_run(cmd(16), x.env) for _ in range(repeats)]
        return 1e3 * statistics.median(diffs)


# -- gpuobjects ------------------------------------------------------------------
def frame_ms(renderer, scene, camera, frames=30, warmup=5) -> float:
    gpu = renderer.prepare(scene)
    try:
        target = renderer.target(camera.width, camera.height)
        return statistics.median(renderer.time_frames(gpu, camera, target, frames, warmup))
    finally:
        gpu.release()


def image_ms(renderer, scene, camera, size, repeats) -> float:
    """Time to draw, read back the colour and write it as PNG at ``size``
    minus the same at 16 x 16 (what OpenSCAD's export does): the median over
    ``repeats`` pairs, as for OpenSCAD."""
    gpu = renderer.prepare(scene)
    targets = {px: renderer.target(px, px) for px in (16, size)}

    def one(px, tmp):
        cam = camera.with_resolution(px, px)
        start = time.perf_counter()
        renderer.draw(gpu, cam, targets[px])
        color = np.frombuffer(targets[px].color.read(), dtype=np.float32).reshape(px, px, 4)[::-1]
        write_frame(Path(tmp) / "x.png", color, np.zeros((px, px)))
        return time.perf_counter() - start

    try:
        with tempfile.TemporaryDirectory() as tmp:
            one(16, tmp)
            one(size, tmp)
            diffs = [one(size, tmp) - one(16, tmp) for _ in range(repeats)]
    finally:
        gpu.release()                   # the targets are the renderer's, kept for reuse
    return 1e3 * statistics.median(diffs)


def accuracy(renderer, scene, twin_scene, camera):
    """(max relative depth error where both cover the same surface, i.e. off
    the twin's depth edges; coverage mismatches off the 1e-3 px band)."""
    frame = renderer.render(scene, camera)
    ref = render_reference(twin_scene, camera)
    both = frame.coverage & ref.coverage & ~edges(ref.object_id, ref.depth)
    rel = np.abs(frame.depth[both] - ref.depth[both]) / ref.depth[both]
    band = unstable_pixels(twin_scene, camera)
    mismatch = (frame.coverage != ref.coverage) & ~band
    return float(rel.max()) if rel.size else float("nan"), int(mismatch.sum())


def _detail(csg) -> str:
    if csg.flat:
        return f"{len(csg.leaves)} leaves, flat form"
    if csg.masks is not None:
        return f"{len(csg.leaves)} leaves, {len(csg.masks)} operations"
    return f"{len(csg.leaves)} leaves, {len(csg.codes)} postfix codes"


def measure(scene, csg, size, segments, repeats, renderer) -> list[dict]:
    camera = scene.camera.with_resolution(size, size)
    alone = replace(scene, objects=(csg,), camera=camera)
    rows = []
    depth, miss = accuracy(renderer, alone, alone, camera)
    rows.append(dict(path="gpuobjects (ray cast)", detail=_detail(csg),
                     triangles=0, setup_ms=0.0, frame_ms=frame_ms(renderer, alone, camera),
                     image_ms=image_ms(renderer, alone, camera, size, repeats), depth=depth, miss=miss))
    start = time.perf_counter()
    try:
        mesh = csg.tessellate(segments)
    except NotImplementedError as exc:
        rows.append(dict(path="mesh path (manifold3d + mesh pass)", detail=str(exc), triangles=None, setup_ms=None,
                         frame_ms=None, image_ms=None, depth=None, miss=None))
    else:
        setup = 1e3 * (time.perf_counter() - start)
        obj = Mesh.from_trimesh(mesh, material=csg.leaves[0].material, name=f"{csg.name} mesh")
        as_mesh = replace(alone, objects=(obj,))
        depth, miss = accuracy(renderer, as_mesh, alone, camera)
        rows.append(dict(path="mesh path (manifold3d + mesh pass)", detail=f"{segments} segments",
                         triangles=len(mesh.faces), setup_ms=setup, frame_ms=frame_ms(renderer, as_mesh, camera),
                         image_ms=image_ms(renderer, as_mesh, camera, size, repeats), depth=depth, miss=miss))
    try:
        scad = openscad_image_ms(csg, camera, size, segments, repeats)
    except NotImplementedError as exc:
        scad, note = None, str(exc)
    else:
        note = "not installed" if scad is None else f"$fn = {segments}"
    rows.append(dict(path="OpenSCAD preview (OpenCSG)", detail=note, triangles=None, setup_ms=None,
                     frame_ms=None, image_ms=scad, depth=None, miss=None))
    return rows


def openscad_version() -> str:
    """``openscad --version`` (it prints to stderr), or "not installed"."""
    if not shutil.which("openscad"):
        return "not installed"
    r = subprocess.run(["openscad", "--version"], capture_output=True, text=True)
    return (r.stderr or r.stdout).strip() or "unknown version"


COLUMNS = ("| scene | object | path | detail | triangles | booleans (ms) | frame (ms) | fps | image (ms) | "
           "max rel. depth err. | coverage off twin (px) |\n|---|---|---|---|---|---|---|---|---|---|---|\n")


def table_rows(scene_path, size=512, segments=64, repeats=9, renderer=None) -> str:
    """One row per CSG object of the scene and path, for :data:`COLUMNS`."""
    scene = load_scene(scene_path)
    own = renderer is None
    renderer = Renderer() if own else renderer
    out = io.StringIO()

    def f(v, fmt):
        return "–" if v is None else format(v, fmt)

    for csg in (o for o in scene.objects if o.TYPE == Csg.TYPE):
        for r in measure(scene, csg, size, segments, repeats, renderer):
            fps = None if r["frame_ms"] is None else 1e3 / r["frame_ms"]
            out.write(f"| {Path(scene_path).name} | {csg.name} | {r['path']} | {r['detail']} | "
                      f"{f(r['triangles'], 'd')} | {f(r['setup_ms'], '.0f')} | {f(r['frame_ms'], '.1f')} | "
                      f"{f(fps, '.1f')} | {f(r['image_ms'], '.0f')} | {f(r['depth'], '.1e')} | "
                      f"{f(r['miss'], 'd')} |\n")
    if own:
        renderer.release()
    return out.getvalue()


def table(scene_paths, size=512, segments=64, repeats=9, command=None) -> str:
    """The side-by-side table of the scenes' CSG objects, headed by the command,
    the date, GL_RENDERER and OpenSCAD's version."""
    load = os.getloadavg()[0]
    renderer = Renderer()
    try:
        rows = "".join(table_rows(path, size, segments, repeats, renderer) for path in scene_paths)
        gl_renderer = renderer.gl_renderer
    finally:
        renderer.release()
    command = command or shlex.join(["python", "-m", "gpuobjects.compare.csg_peers", *map(str, scene_paths)])
    return (f"# CSG objects side by side\n\nWritten by `{command}` on {datetime.date.today()}; "
            f"GL_RENDERER: {gl_renderer}; {os.cpu_count()} cores; OpenSCAD: {openscad_version()}. "
            f"The machine had a 1-minute load average of {load:.1f} when the run started and "
            f"{os.getloadavg()[0]:.1f} when it ended. Not edited by hand: rerun the command to refresh it.\n\n"
            f"Each CSG object alone, seen by its scene's camera at {size} x {size}. *frame*: the median of 30 "
            "frames of draw + glFinish. *image*: the time to produce a PNG at the size minus the same at "
            f"16 x 16, the median of {repeats} such pairs, for all three paths alike (OpenSCAD has no frame "
            "loop to time from outside). *booleans*: manifold3d's time to build the mesh. Accuracy against "
            "the float64 twin: the largest relative depth error where both show the same surface, and the "
            f"pixels covered by one and not the other off the 1e-3 px band. OpenSCAD and the mesh path "
            f"draw `$fn = {segments}` facets.\n\n" + COLUMNS + rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m gpuobjects.compare.csg_peers",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+", metavar="SCENE")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--segments", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("-o", "--output", type=Path, help="also write the table to this Markdown file")
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else list(argv)
    text = table(args.scenes, args.size, args.segments, args.repeats,
                 command=shlex.join(["python", "-m", "gpuobjects.compare.csg_peers", *argv]))
    print(text)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(args.output, text.encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
