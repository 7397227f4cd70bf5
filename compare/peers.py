"""Large sphere sets side by side with their peers, one run, one machine.

    python -m gpuobjects.compare.peers [SCENE ...] [--frames 20] [-o docs/peers]
    python -m gpuobjects.compare.peers --molecules [--frames 10] [-o docs/peers]

For each sphere-set scene (default: the bunny, the volume-filled blob, the
ribosome-size set, the molecule and the million spheres) and the same
points, radii, camera and resolution, the median frame time of

* gpuobjects, its three paths (instanced quads; points; the compute splat path),
  at one sample per pixel and at four (``--samples 4``: a ray per sample);
* VTK's ray-cast ``vtkOpenGLSphereMapper`` (PyPI ``vtk``; offscreen through
  EGL, ``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``), ``Render()`` then
  ``glFinish``: with one sample per pixel, as gpuobjects draws, and with the
  multisampling a ``vtkRenderWindow`` asks for unless told otherwise (8
  samples asked, 4 given by llvmpipe), which costs VTK about twice the time;
* pyrender drawing instanced subdivision-1 icospheres (80 triangles per
  sphere; ``OffscreenRenderer.render``, which also reads colour and depth
  back, so an upper bound of its drawing time), with one sample per pixel:
  pyrender's main framebuffer has 4 samples, fixed in its code, so its
  multisampled renderbuffers are made single-sampled here.

Each row is counted against gpuobjects' best at the same samples per pixel
(``x our best``): the same points, radii, camera, resolution and samples;
and against the floor of a frame of its size and samples, measured in this
process just before the row (``x floor``, gpuobjects/gl/floor.py). A row of
several samples says how much of the spheres' silhouette they antialias
(``edge reached``, :func:`silhouette_reach`, against the same renderer's
frame of one sample): equal samples are not always equal pictures.

The peers run in their own processes (each makes its own EGL context
current). A peer that is not installed is reported as such: ``pip install
-e '.[peers]'`` adds VTK. Writes ``peers.md`` and ``peers.json``.

``--molecules``: two cases, the same atoms, bonds, radii, colours, camera,
resolution and one sample per pixel, written to ``molecules.md`` and
``molecules.json``:

* the ball-and-stick protein of ``scenes/molecule_ball_and_stick.toml``:
  gpuobjects (its atoms by each sphere path, its bonds by the cylinders)
  against VTK's ``vtkOpenGLMoleculeMapper``, which draws the atoms with
  ``vtkOpenGLSphereMapper`` and the bonds with ``vtkOpenGLStickMapper``,
  coloured per atom (by element, VTK's own table) and each bond by its atoms'
  halves, as ours are (``BondColorModeToDiscreteByAtom``; the atoms' radii
  given as an array, so both draw the same spheres);
* 1e6 cylinders alone (random in a cube, as ``docs/sets_table.py`` makes
  them): the cylinder set by its instanced quads and by its compute (splat)
  path, against the same mapper's stick mapper drawing them as bonds between
  2e6 atoms it does not draw.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import numpy as np
from scipy.ndimage import binary_dilation, generate_binary_structure

from ..outputs import atomic_write

DEFAULT_SCENES = ("bunny_spheres", "blob_spheres", "ribosome_size", "molecule", "million_spheres")
PYRENDER_LIMIT = 150_000
"""Above this many spheres pyrender's icospheres (12 M triangles) take minutes a frame: not run."""


SAMPLES = (1, 4)
"""gpuobjects' rows: one sample per pixel, and the four the peers multisample with by default
(where this context draws four)."""

PEERS = ("vtk", "vtk-default", "pyrender", "pyrender-default")
CHILDREN = (*PEERS, "vtk-molecule")
"""What one child process runs: a peer of the sphere sets, or VTK's molecule mapper."""
"""Each peer with one sample per pixel, and with the multisampling it draws with unless told otherwise."""
LABELS = {"vtk": "VTK vtkOpenGLSphereMapper", "vtk-default": "VTK vtkOpenGLSphereMapper, its default multisampling",
          "pyrender": "pyrender, instanced icospheres",
          "pyrender-default": "pyrender, instanced icospheres, its default multisampling"}


def _peer(kind: str, npz: Path, frames: int, extra=()) -> dict:
    """One peer's run in its own process (``kind``: one of ``CHILDREN``)."""
    env = {**os.environ, "PYOPENGL_PLATFORM": "egl", "VTK_DEFAULT_OPENGL_WINDOW": "vtkEGLRenderWindow"}
    with tempfile.TemporaryDirectory() as tmp:      # a source checkout must not shadow the package
        out = subprocess.run([sys.executable, "-m", "gpuobjects.compare.peers", "--peer", kind, str(npz),
                              "--frames", str(frames), *extra], capture_output=True, text=True, env=env, cwd=tmp,
                             timeout=3600)
    if out.returncode != 0:
        lines = out.stderr.strip().splitlines()
        return {"error": lines[-1] if lines else f"exit {out.returncode}"}
    return json.loads(out.stdout)


def _camera_arrays(camera) -> dict:
    return {"eye": camera.eye, "target": camera.target, "up": camera.up, "fov_y": np.array(camera.fov_y),
            "size": np.array(camera.resolution), "near": np.array(camera.near), "far": np.array(camera.far)}


def run_vtk(data, frames: int, samples: int = 1, coverage: Path | None = None, frame: Path | None = None) -> dict:
    """VTK's median frame with ``samples`` per pixel (0 or 1: one; None: the window's default);
    ``coverage``: where to save the frame's covered pixels (.npy, bool, rows top down as
    ``Frame.coverage``); ``frame``: where to save its pixels (.npy, (H, W, 3) uint8, rows top down)."""
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(data["centers"], dtype=np.float64), deep=True))
    poly = vtk.vtkPolyData()
    poly.SetPoints(points)
    radii = data["radii"]
    verts = vtk.vtkVertexGlyphFilter()
    verts.SetInputData(poly)
    verts.Update()
    mapper = vtk.vtkOpenGLSphereMapper()
    mapper.SetInputConnection(verts.GetOutputPort())
    mapper.SetScalarVisibility(0)
    if np.ptp(radii) > 0:                   # per-sphere radii as the scale array
        out = verts.GetOutput()
        arr = numpy_to_vtk(np.ascontiguousarray(radii, dtype=np.float32), deep=True)
        arr.SetName("radius")
        out.GetPointData().AddArray(arr)
        mapper.SetInputData(out)
        mapper.SetScaleArray("radius")
    else:
        mapper.SetRadius(float(radii[0]))
    window, result = _vtk_frames(mapper, data, frames, samples)
    if coverage is not None or frame is not None:
        w, h = (int(v) for v in data["size"])
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.Update()
        image = grab.GetOutput()
        rgb = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(h, w, -1)[::-1, :, :3]
        if coverage is not None:           # the background is black: covered where any channel is not
            np.save(coverage, rgb.max(axis=2) > 0)
        if frame is not None:
            np.save(frame, np.ascontiguousarray(rgb, dtype=np.uint8))
    return result


def _vtk_frames(mapper, data, frames: int, samples: int | None = 1):
    """(the window, its median frame and renderer): ``mapper`` drawn offscreen at the saved
    camera and size with ``samples`` per pixel (0 or 1: one; None: the window's default),
    one warm-up frame, then ``frames`` timed, each ``Render()`` and ``WaitForCompletion()``."""
    import vtk

    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    renderer = vtk.vtkRenderer()
    renderer.AddActor(actor)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    if samples is not None:
        window.SetMultiSamples(0 if samples <= 1 else samples)
    window.AddRenderer(renderer)
    w, h = (int(v) for v in data["size"])
    window.SetSize(w, h)
    cam = renderer.GetActiveCamera()
    cam.SetPosition(*data["eye"])
    cam.SetFocalPoint(*data["target"])
    cam.SetViewUp(*data["up"])
    cam.SetViewAngle(float(data["fov_y"]))
    cam.SetClippingRange(float(data["near"]), float(data["far"]))
    window.Render()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        window.Render()
        window.WaitForCompletion()
        times.append((time.perf_counter() - start) * 1e3)
    capabilities = window.ReportCapabilities()
    gl = next((ln.split(":", 1)[1].strip() for ln in capabilities.splitlines() if "renderer string" in ln), "?")
    return window, {"median_ms": statistics.median(times), "renderer": gl, "version": vtk.vtkVersion.GetVTKVersion(),
                    "samples": max(1, window.GetMultiSamples())}


def run_vtk_molecule(data, frames: int) -> dict:
    """VTK's molecule mapper (sphere and stick mappers) on the saved atoms and bonds, one
    sample per pixel."""
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk

    molecule = vtk.vtkMolecule()
    table = vtk.vtkPeriodicTable()
    numbers = {e: max(1, table.GetAtomicNumber(e.capitalize())) for e in set(data["elements"].tolist())}
    for p, e in zip(data["points"], data["elements"].tolist()):
        molecule.AppendAtom(numbers[e], float(p[0]), float(p[1]), float(p[2]))
    for a, b in data["bonds"]:
        molecule.AppendBond(int(a), int(b), 1)
    radii = numpy_to_vtk(np.ascontiguousarray(data["radii"], dtype=np.float32), deep=True)
    radii.SetName("radius")
    molecule.GetVertexData().AddArray(radii)
    mapper = vtk.vtkMoleculeMapper()
    mapper.SetInputData(molecule)
    mapper.UseBallAndStickSettings()
    mapper.SetAtomicRadiusTypeToCustomArrayRadius()
    mapper.SetAtomicRadiusArrayName("radius")
    mapper.SetAtomicRadiusScaleFactor(1.0)
    mapper.SetBondRadius(float(data["bond_radius"]))
    mapper.SetBondColorModeToDiscreteByAtom()
    mapper.SetUseMultiCylindersForBonds(False)
    mapper.SetRenderAtoms(bool(data["atoms"]))
    return _vtk_frames(mapper, data, frames)[1]


def run_pyrender(data, frames: int, samples: int | None = 1, coverage: Path | None = None,
                 frame: Path | None = None) -> dict:
    """pyrender's median frame: one sample per pixel (see the module's docstring), or with
    ``samples=None`` its own 4; ``coverage`` and ``frame`` as for :func:`run_vtk`."""
    import pyrender
    import pyrender.renderer
    import trimesh
    from OpenGL import GL

    def single_sampled(target, samples, fmt, width, height):
        GL.glRenderbufferStorageMultisample(target, 0, fmt, width, height)

    if samples is not None:
        if samples > 1:
            raise ValueError("pyrender draws with 4 samples or, made so here, with 1")
        pyrender.renderer.glRenderbufferStorageMultisample = single_sampled

    centers, radii = data["centers"], data["radii"]
    ico = trimesh.creation.icosphere(subdivisions=1)
    poses = np.tile(np.eye(4), (len(centers), 1, 1))
    poses[:, :3, :3] *= radii[:, None, None]
    poses[:, :3, 3] = centers
    scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1])
    scene.add(pyrender.Mesh.from_trimesh(ico, poses=poses, smooth=True))
    w, h = (int(v) for v in data["size"])
    camera = pyrender.PerspectiveCamera(yfov=np.radians(float(data["fov_y"])), aspectRatio=w / h,
                                        znear=float(data["near"]), zfar=float(data["far"]))
    forward = data["target"] - data["eye"]
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, data["up"])
    right /= np.linalg.norm(right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, np.cross(right, forward), -forward, data["eye"]
    scene.add(camera, pose=pose)
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
    r = pyrender.OffscreenRenderer(w, h)
    try:
        r.render(scene)
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            color, depth = r.render(scene)
            times.append((time.perf_counter() - start) * 1e3)
        # the samples of the renderbuffer pyrender draws into, as GL made it
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, r._renderer._main_cb_ms)
        samples = int(GL.glGetRenderbufferParameteriv(GL.GL_RENDERBUFFER, GL.GL_RENDERBUFFER_SAMPLES))
        if coverage is not None:
            np.save(coverage, depth > 0)
        if frame is not None:
            np.save(frame, np.ascontiguousarray(color[..., :3], dtype=np.uint8))
    finally:
        r.delete()
    return {"median_ms": statistics.median(times), "triangles": int(len(ico.faces) * len(centers)),
            "samples": max(1, samples)}


def _floor(renderer, camera, atomics: bool, frames: int) -> float:
    """The floor of a frame at ``camera``'s size and samples (gpuobjects/gl/floor.py), measured
    now, in this process."""
    from ..gl.floor import FloorProbe

    probe = FloorProbe(renderer)
    try:
        return probe.measure(renderer.target(camera.width, camera.height), camera, atomics, frames, 2)
    finally:
        probe.release()


def silhouette_reach(pixels: np.ndarray, single: np.ndarray, covered: np.ndarray) -> float:
    """The share of the background pixels beside a covered one (4-neighbours) in a frame of one
    sample (``single``, (H, W, 3) uint8; ``covered``, (H, W) bool) whose colour a frame of more
    samples (``pixels``) moves off the background's by more than one level: the pixels whose
    centre misses the silhouette that its samples reach. Antialiasing that samples the
    silhouette reaches a share of them; multisampling that decides a whole pixel from its
    centre (a fragment shader that discards beside the outline) reaches none. NaN where the
    frame has no such pixel."""
    outside = ~covered & binary_dilation(covered, structure=generate_binary_structure(2, 1))
    if not outside.any():
        return float("nan")
    moved = np.abs(pixels[outside].astype(np.int16) - single[outside].astype(np.int16)).max(axis=-1) > 1
    return float(moved.mean())


def _reaches(rows: list[dict], pictures: dict) -> None:
    """Each row of more samples than one gets ``silhouette_aa``: :func:`silhouette_reach` of its
    frame against the frame of one sample of the same renderer (``pictures``: (family,
    samples) -> (pixels, covered))."""
    for r in rows:
        family = r.pop("_family", None)
        n = r.get("samples", 1)
        if family is None or n <= 1 or (family, n) not in pictures or (family, 1) not in pictures:
            continue
        single, covered = pictures[(family, 1)]
        r["silhouette_aa"] = silhouette_reach(pictures[(family, n)][0], single, covered)


def measure(scene_path: Path, frames: int, peers=PEERS, progress=None) -> list[dict]:
    """The rows of one scene: gpuobjects' paths, then each peer; every row with the floor of a
    frame of its size and samples measured just before it (``floor_ms``; with the splat path's
    atomics for the splat rows and the peers', the path ``auto`` draws these sets by), and each
    row of several samples with how much of its silhouette they antialias (``silhouette_aa``)."""
    from ..gl.renderer import Renderer
    from ..images import to_srgb8
    from ..scene import load_scene

    sc = load_scene(scene_path)
    (obj,) = [o for o in sc.objects if o.TYPE in ("spheres", "sphere")]
    rows = []
    pictures = {}
    base = Renderer()
    counts = [n for n in SAMPLES if n == 1 or n in base.limits.sample_counts]
    for samples in counts:
        camera = sc.camera.with_samples(samples)
        for path in ("quads", "points", "splat"):
            r = Renderer(base.ctx, sphere_path=path)
            gpu = r.prepare(sc)
            try:
                target = r.target(camera.width, camera.height)
                floor_ms = _floor(r, camera, path == "splat", frames)
                ms = statistics.median(r.time_frames(gpu, camera, target, frames, 2))
                r.draw(gpu, camera, target)
                frame = target.read(camera)
                pictures[(path, samples)] = (to_srgb8(frame.color), frame.coverage)
            finally:
                gpu.release()
            rows.append({"scene": scene_path.stem, "spheres": len(obj), "peer": f"gpuobjects ({path})",
                         "median_ms": ms, "renderer": base.gl_renderer, "size": list(sc.camera.resolution),
                         "samples": samples, "floor_ms": floor_ms, "_family": path})
            if progress:
                progress(rows[-1])
    with tempfile.TemporaryDirectory() as tmp:
        npz = Path(tmp) / "set.npz"
        np.savez(npz, centers=obj.centers, radii=obj.radii, **_camera_arrays(sc.camera))
        for peer in peers:
            family = peer.removesuffix("-default")
            if peer.startswith("pyrender") and len(obj) > PYRENDER_LIMIT:
                result = {"error": f"not run above {PYRENDER_LIMIT:,} spheres (minutes per frame)"}
            else:
                # the floor at the samples the peer draws with (its default multisampling: four here)
                floor_samples = max(counts) if peer.endswith("-default") else 1
                floor_ms = _floor(base, sc.camera.with_samples(floor_samples), True, frames)
                shot, covered = Path(tmp) / f"{peer}.npy", Path(tmp) / f"{peer}-covered.npy"
                result = _peer(peer, npz, max(3, frames // 4) if peer.startswith("pyrender") else frames,
                               ["--frame", str(shot), "--coverage", str(covered)])
                if "median_ms" in result:
                    result = {**result, "floor_ms": floor_ms, "floor_samples": floor_samples}
                    pictures[(family, result["samples"])] = (np.load(shot), np.load(covered))
            rows.append({"scene": scene_path.stem, "spheres": len(obj), "peer": LABELS[peer], **result,
                         "_family": family})
            if progress:
                progress(rows[-1])
    _reaches(rows, pictures)
    return count_against_ours(rows)


def count_against_ours(rows: list[dict]) -> list[dict]:
    """Each measured row's fps, its time over gpuobjects' best at the same samples per
    pixel (``times_ours``; absent where gpuobjects has no row at those samples) and over the
    floor measured before it (``x_floor``, where it has ``floor_ms``)."""
    best = {}
    for r in rows:
        if r["peer"].startswith("gpuobjects") and "median_ms" in r:
            best[r["samples"]] = min(best.get(r["samples"], np.inf), r["median_ms"])
    for r in rows:
        if "median_ms" in r:
            r["fps"] = 1e3 / r["median_ms"]
            if r.get("samples", 1) in best:
                r["times_ours"] = r["median_ms"] / best[r.get("samples", 1)]
            if r.get("floor_ms"):
                r["x_floor"] = r["median_ms"] / r["floor_ms"]
    return rows


def markdown(rows, frames, command="python -m gpuobjects.compare.peers") -> str:
    """peers.md: headed by the command that wrote it, GL_RENDERER, size, frames and date."""
    renderer = next(r["renderer"] for r in rows if r.get("renderer"))
    sizes = sorted({tuple(r["size"]) for r in rows if "size" in r})
    lines = [f"GL_RENDERER: {renderer}; {', '.join(f'{w} x {h}' for w, h in sizes)}, median of {frames} frames "
             f"(pyrender: of {max(3, frames // 4)}); "
             f"{date.today()}; `{command}`. Every row is counted against "
             "gpuobjects' best at the same samples per pixel (`x our best`), and against the floor of a "
             "frame of its size and samples measured just before it in this process (`floor ms`, "
             "`x floor`: a clear, one full-screen pass writing every attachment and depth, and for "
             "the splat rows and the peers one atomic per pixel; gpuobjects/gl/floor.py). A row of several "
             "samples says how much of the silhouette they antialias (`edge reached`): the share of the "
             "background pixels beside a sphere in the same renderer's frame of one sample that its "
             "samples colour (the pixels whose centre misses a sphere that a sample hits; "
             "`silhouette_reach`).", "",
             "| scene | spheres | renderer | samples | median ms | fps | x our best | floor ms | x floor "
             "| edge reached |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        samples = r.get("samples", 1)
        if "median_ms" in r:
            ratio = f"{r['times_ours']:.1f}" if "times_ours" in r else "no gpuobjects row at these samples"
            floor = f"{r['floor_ms']:.1f} | {r['x_floor']:.1f}" if "x_floor" in r else "– | –"
            aa = r.get("silhouette_aa")
            reach = f"{100 * aa:.0f} %" if aa is not None and np.isfinite(aa) else "–"
            lines.append(f"| {r['scene']} | {r['spheres']:,} | {r['peer']} | {samples} | {r['median_ms']:.1f} | "
                         f"{r['fps']:.1f} | {ratio} | {floor} | {reach} |")
        else:
            lines.append(f"| {r['scene']} | {r['spheres']:,} | {r['peer']} | | – | – | {r['error']} | – | – | – |")
    return "\n".join(lines) + "\n"


# -- molecules and cylinders (--molecules) -------------------------------------------------


def _cylinders(n=1_000_000, seed=1):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-1.0, 1.0, (n, 3))
    size = 0.6 * n ** (-1.0 / 3.0)
    d = rng.normal(size=(n, 3))
    d *= 0.5 * size / np.linalg.norm(d, axis=1, keepdims=True)
    return centers - d, centers + d, 0.15 * size


def molecule_cases():
    """(name, gpuobjects scene, the arrays VTK's molecule mapper draws) of each case."""
    from ..camera import Camera
    from ..primitives import CylinderSet
    from ..resources import scene_dir
    from ..scene import Scene, load_scene

    sc = load_scene(scene_dir() / "molecule_ball_and_stick.toml")
    (mol,) = sc.objects
    yield ("ball-and-stick protein", sc,
           dict(points=mol.positions, radii=mol.atoms.radii, elements=np.array(mol.elements), bonds=mol.bonds,
                bond_radius=np.array(mol.bond_radius * mol.angstrom), atoms=np.array(1)))
    starts, ends, radius = _cylinders()
    camera = Camera([0.4, 0.3, 3.2], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], "perspective", 40.0, 2.0, 0.1, 10.0,
                    (512, 512))
    cylinders = CylinderSet(starts, ends, radius, False)
    n = len(starts)
    yield ("1e6 cylinders", Scene(camera, (cylinders,)),
           dict(points=np.concatenate([starts, ends]), radii=np.full(2 * n, radius),
                elements=np.full(2 * n, "C"), bonds=np.stack([np.arange(n), n + np.arange(n)], axis=1),
                bond_radius=np.array(radius), atoms=np.array(0)))


def measure_molecules(frames: int, progress=None) -> list[dict]:
    """The rows of both cases: gpuobjects (the protein's atoms by each sphere path), then VTK."""
    from ..gl.renderer import Renderer

    base = Renderer()
    rows = []
    for name, sc, arrays in molecule_cases():
        members = len(arrays["bonds"]) + (len(arrays["points"]) if int(arrays["atoms"]) else 0)
        atoms = bool(int(arrays["atoms"]))
        for path in ("quads", "points", "splat") if atoms else ("quads", "splat"):
            r = Renderer(base.ctx, sphere_path=path) if atoms else Renderer(base.ctx, set_path=path)
            gpu = r.prepare(sc)
            try:
                target = r.target(sc.camera.width, sc.camera.height)
                ms = statistics.median(r.time_frames(gpu, sc.camera, target, frames, 1))
            finally:
                gpu.release()
            label = f"gpuobjects (atoms: {path})" if atoms else f"gpuobjects (cylinders: {path})"
            rows.append({"case": name, "members": members, "peer": label, "median_ms": ms,
                         "renderer": base.gl_renderer, "size": list(sc.camera.resolution)})
            if progress:
                progress(rows[-1])
        with tempfile.TemporaryDirectory() as tmp:
            npz = Path(tmp) / "set.npz"
            np.savez(npz, **arrays, **_camera_arrays(sc.camera))
            result = _peer("vtk-molecule", npz, frames)
        rows.append({"case": name, "members": members, "peer": "VTK vtkOpenGLMoleculeMapper (sphere + stick mappers)",
                     **result})
        if progress:
            progress(rows[-1])
    best = {}
    for r in rows:
        if r["peer"].startswith("gpuobjects"):
            best[r["case"]] = min(best.get(r["case"], np.inf), r["median_ms"])
    for r in rows:
        if "median_ms" in r:
            r["times_ours"] = r["median_ms"] / best[r["case"]]
    return rows


def molecules_markdown(rows, frames, command) -> str:
    """molecules.md: headed by the command that wrote it, GL_RENDERER, size, frames and date."""
    renderer = next(r["renderer"] for r in rows if r.get("renderer"))
    lines = [f"GL_RENDERER: {renderer}; 512 x 512, one sample per pixel, median of {frames} frames; "
             f"{date.today()}; `{command}`. Each row counted against gpuobjects' best of its case (`x our best`).",
             "", "| case | members | renderer | median ms | x our best |", "|---|---|---|---|---|"]
    for r in rows:
        if "median_ms" in r:
            lines.append(f"| {r['case']} | {r['members']:,} | {r['peer']} | {r['median_ms']:.1f} | "
                         f"{r['times_ours']:.1f} |")
        else:
            lines.append(f"| {r['case']} | {r['members']:,} | {r['peer']} | – | {r['error']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gpuobjects.compare.peers", description=__doc__.split("\n\n")[0])
    p.add_argument("scenes", nargs="*", type=Path)
    p.add_argument("--frames", type=int, default=None, help="timed frames per row (20; with --molecules 10)")
    p.add_argument("-o", "--output", type=Path)
    p.add_argument("--molecules", action="store_true",
                   help="the ball-and-stick protein and 1e6 cylinders against VTK's molecule mapper "
                        "(molecules.md, molecules.json)")
    p.add_argument("--peer", choices=CHILDREN, help=argparse.SUPPRESS)
    p.add_argument("--coverage", type=Path, help=argparse.SUPPRESS)
    p.add_argument("--frame", type=Path, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.frames is None:
        a.frames = 10 if a.molecules else 20
    if a.peer:                           # the child process: one peer on one saved set
        data = dict(np.load(a.scenes[0]))
        samples = None if a.peer.endswith("-default") else 1
        if a.peer == "vtk-molecule":
            result = run_vtk_molecule(data, a.frames)
        elif a.peer.startswith("pyrender"):
            result = run_pyrender(data, a.frames, samples=samples, coverage=a.coverage, frame=a.frame)
        else:
            result = run_vtk(data, a.frames, samples=samples, coverage=a.coverage, frame=a.frame)
        print(json.dumps(result))
        return 0
    command = shlex.join(["python", "-m", "gpuobjects.compare.peers", *(sys.argv[1:] if argv is None else argv)])
    if a.molecules:
        if a.scenes:
            print("gpuobjects.compare.peers: error: --molecules takes no scenes", file=sys.stderr)
            return 2
        rows = measure_molecules(a.frames, progress=lambda r: print(
            f"{r['case']}: {r['peer']}: " + (f"{r['median_ms']:.1f} ms" if "median_ms" in r else r["error"]),
            file=sys.stderr))
        text = molecules_markdown(rows, a.frames, command)
        _write(a.output, "molecules", text, rows)
        return 0
    from ..errors import InputError
    from ..resources import scene_dir

    # a bare name is an example scene: `peers molecule` as the defaults are named
    scenes = [s if s.suffix or s.exists() else scene_dir() / f"{s}.toml" for s in a.scenes] or \
        [scene_dir() / f"{name}.toml" for name in DEFAULT_SCENES]
    for path in scenes:
        if not path.is_file():
            print(InputError("scene file not found", file=path), file=sys.stderr)
            return 2
    rows = []
    for path in scenes:
        rows += measure(path, a.frames, progress=lambda r: print(
            f"{r['scene']}: {r['peer']}: " + (f"{r['median_ms']:.1f} ms" if "median_ms" in r else r["error"]),
            file=sys.stderr))
    _write(a.output, "peers", markdown(rows, a.frames, command), rows)
    return 0


def _write(output, stem, text, rows) -> None:
    print(text)
    if output:
        output.mkdir(parents=True, exist_ok=True)
        atomic_write(output / f"{stem}.md", text.encode())
        atomic_write(output / f"{stem}.json", json.dumps(rows, indent=1).encode())


if __name__ == "__main__":
    sys.exit(main())
