"""Molecules and cylinder sets side by side with VTK, one run, one machine.

    python -m gpuobjects.compare.molecule_peers [--frames 10] [-o docs/peers]

Two rows each, the same atoms, bonds, radii, colours, camera, resolution and one
sample per pixel:

* the ball-and-stick protein of ``scenes/molecule_ball_and_stick.toml`` (3,345 atoms,
  3,346 bonds): gpuobjects (its atoms by each sphere path, its bonds by the
  instanced cylinders) against VTK's ``vtkOpenGLMoleculeMapper``, which draws the
  atoms with ``vtkOpenGLSphereMapper`` and the bonds with ``vtkOpenGLStickMapper``,
  coloured per atom (by element, VTK's own table) and each bond by its atoms' halves,
  as ours are (``BondColorModeToDiscreteByAtom``; the atoms' radii given as an array,
  so both draw the same spheres);
* 1e6 cylinders alone (random in a cube, as ``docs/sets_table.py`` makes them): the
  instanced cylinder set against the same mapper's stick mapper drawing them as
  bonds between 2e6 atoms it does not draw.

The median frame time of ``--frames`` frames after one warm-up, each the wall clock
of the draw and ``glFinish`` (VTK: ``Render()`` then ``WaitForCompletion()``); VTK
runs in its own process (``pip install -e '.[peers]'``). Writes ``molecules.md`` and
``molecules.json`` into ``-o``.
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

from ..outputs import atomic_write


def _cylinders(n=1_000_000, seed=1):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-1.0, 1.0, (n, 3))
    size = 0.6 * n ** (-1.0 / 3.0)
    d = rng.normal(size=(n, 3))
    d *= 0.5 * size / np.linalg.norm(d, axis=1, keepdims=True)
    return centers - d, centers + d, 0.15 * size


def cases():
    """(name, gpuobjects scene, the arrays VTK draws) of each row pair."""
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


def _camera_arrays(camera) -> dict:
    return {"eye": camera.eye, "target": camera.target, "up": camera.up, "fov_y": np.array(camera.fov_y),
            "size": np.array(camera.resolution), "near": np.array(camera.near), "far": np.array(camera.far)}


def run_vtk(data, frames: int) -> dict:
    """VTK's molecule mapper (sphere and stick mappers) on the saved arrays, one sample per pixel."""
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
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    renderer = vtk.vtkRenderer()
    renderer.AddActor(actor)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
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
    return {"median_ms": statistics.median(times), "renderer": gl, "version": vtk.vtkVersion.GetVTKVersion()}


def _vtk(npz: Path, frames: int) -> dict:
    env = {**os.environ, "VTK_DEFAULT_OPENGL_WINDOW": "vtkEGLRenderWindow"}
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([sys.executable, "-m", "gpuobjects.compare.molecule_peers", "--vtk", str(npz),
                              "--frames", str(frames)], capture_output=True, text=True, env=env, cwd=tmp,
                             timeout=3600)
    if out.returncode != 0:
        lines = out.stderr.strip().splitlines()
        return {"error": lines[-1] if lines else f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(frames: int, progress=None) -> list[dict]:
    from ..gl.renderer import Renderer

    base = Renderer()
    rows = []
    for name, sc, arrays in cases():
        members = len(arrays["bonds"]) + (len(arrays["points"]) if int(arrays["atoms"]) else 0)
        paths = ("quads", "points", "splat") if int(arrays["atoms"]) else ("auto",)
        for path in paths:
            r = Renderer(base.ctx, sphere_path=path) if path != "auto" else base
            gpu = r.prepare(sc)
            try:
                target = r.target(sc.camera.width, sc.camera.height)
                ms = statistics.median(r.time_frames(gpu, sc.camera, target, frames, 1))
            finally:
                gpu.release()
            label = "gpuobjects" + (f" (atoms: {path})" if path != "auto" else " (instanced cylinders)")
            rows.append({"case": name, "members": members, "peer": label, "median_ms": ms,
                         "renderer": base.gl_renderer, "size": list(sc.camera.resolution)})
            if progress:
                progress(rows[-1])
        with tempfile.TemporaryDirectory() as tmp:
            npz = Path(tmp) / "set.npz"
            np.savez(npz, **arrays, **_camera_arrays(sc.camera))
            result = _vtk(npz, frames)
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


def markdown(rows, frames, command) -> str:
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
    p = argparse.ArgumentParser(prog="python -m gpuobjects.compare.molecule_peers",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("-o", "--output", type=Path)
    p.add_argument("--vtk", type=Path, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.vtk:                             # the child process: VTK on one saved case
        print(json.dumps(run_vtk(dict(np.load(a.vtk)), a.frames)))
        return 0
    rows = measure(a.frames, progress=lambda r: print(
        f"{r['case']}: {r['peer']}: " + (f"{r['median_ms']:.1f} ms" if "median_ms" in r else r["error"]),
        file=sys.stderr))
    text = markdown(rows, a.frames, shlex.join(["python", "-m", "gpuobjects.compare.molecule_peers",
                                                *(sys.argv[1:] if argv is None else argv)]))
    print(text)
    if a.output:
        a.output.mkdir(parents=True, exist_ok=True)
        atomic_write(a.output / "molecules.md", text.encode())
        atomic_write(a.output / "molecules.json", json.dumps(rows, indent=1).encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
