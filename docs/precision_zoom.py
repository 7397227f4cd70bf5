"""Silhouette and depth error against zoom, float32 against double and two-float, every kind,
and what each costs: the measured side of gpuobjects/precision.py.

    python docs/precision_zoom.py [--size 512] [--frames 5] [-o docs/precision_zoom]

Each kind's catalogue example is seen whole from 3.2 of its sizes away (fov 40 degrees), then
zoomed 1x to 1e7x into a silhouette point (37 degrees about its projected centre). At every
zoom the frame is drawn with every object cast in float32, in double, and in two-float (the
double variant rewritten onto pairs of floats, as a context without doubles runs it:
gpuobjects/gl/two_float.py), and against the float64 twin: the silhouette error (over the pixels whose coverage differs from the twin's,
the distance from the pixel centre to the true silhouette, bisected on the twin to 1e-4 px,
at most 400 such pixels sampled), the largest relative depth error a pixel away from edges,
and the median frame time. ``auto`` is the precision the renderer chooses there. Writes
``precision_zoom.md`` (the table), ``precision_zoom.csv`` and ``precision_zoom.png`` (error
against zoom, float32 dashed, double solid, two-float dotted) into the output folder, each
atomically.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import io
import statistics
from pathlib import Path

import numpy as np

from gpuobjects import Camera, Renderer, render_reference
from gpuobjects.compare.metrics import silhouette_error
from gpuobjects.compare.sweep import silhouette_point, zoomed
from gpuobjects.lighting import default_lights
from gpuobjects.outputs import atomic_write, write_figure
from gpuobjects.primitives import KINDS
from gpuobjects.scene import Scene

ZOOMS = (1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7)
VIEW = np.array([0.45, 0.55, 1.0]) / np.linalg.norm([0.45, 0.55, 1.0])


def interior(ids):
    """Pixels whose 3 x 3 neighbourhood shows one object."""
    out = np.zeros(ids.shape, dtype=bool)
    pad = np.pad(ids, 1, mode="edge")
    out[:] = True
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            out &= pad[1 + di:1 + di + ids.shape[0], 1 + dj:1 + dj + ids.shape[1]] == ids
    return out


def measure(renderer, sc, frames):
    gpu = renderer.prepare(sc)
    try:
        target = renderer.target(sc.camera.width, sc.camera.height)
        times = renderer.time_frames(gpu, sc.camera, target, frames, warmup=1)
        frame = target.read(sc.camera)
        chosen = gpu.passes[0].precision
    finally:
        gpu.release()
    return frame, statistics.median(times), chosen


def rows_of(kind, renderers, size, frames):
    obj = kind.example(kind.EXAMPLES[0])
    lo, hi = obj.bounds()
    c, rho = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    cam = Camera(c + 3.2 * rho * VIEW, c, fov_y=40.0, near=0.01 * rho, far=10.0 * rho, resolution=(size, size))
    base = Scene(cam, (obj,), default_lights())
    point = silhouette_point(base, cam, angle=37.0)
    out = []
    for zoom in ZOOMS:
        cz = zoomed(cam, point, zoom)
        sc = base.with_camera(cz)
        ref = render_reference(sc, cz)
        row = {"kind": kind.TYPE, "zoom": zoom}
        for name in ("float32", "double", "two-float", "auto"):
            frame, ms, chosen = measure(renderers[name], sc, frames)
            if name == "auto":
                row["auto"] = chosen
                continue
            sil, _ = silhouette_error(frame.object_id > 0, ref.object_id > 0, sc, cz, cap=400)
            same = interior(ref.object_id) & (frame.object_id > 0) & (ref.object_id > 0)
            depth = float((np.abs(frame.depth[same] - ref.depth[same]) / ref.depth[same]).max()) if same.any() else 0.0
            row |= {f"{name}_silhouette_px": sil, f"{name}_depth_rel": depth, f"{name}_ms": ms}
        out.append(row)
        print(row, flush=True)
    return out


def _fmt(v, spec=".2g"):
    return "0" if v == 0 else format(v, spec)


def table(rows, header) -> str:
    names = ("float32", "double", "two-float")
    lines = [header, "", "| kind | zoom | silhouette px: float32 / double / two-float | "
                         "depth rel.: float32 / double / two-float | frame ms: float32 / double / two-float | auto |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        sil = " / ".join(_fmt(r[f"{n}_silhouette_px"]) for n in names)
        depth = " / ".join(_fmt(r[f"{n}_depth_rel"]) for n in names)
        ms = " / ".join(f"{r[f'{n}_ms']:.2f}" for n in names)
        lines.append(f"| {r['kind']} | {r['zoom']:g} | {sil} | {depth} | {ms} | {r['auto']} |")
    return "\n".join(lines) + "\n"


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    colors = plt.cm.tab20(np.linspace(0, 1, len(kinds)))
    for kind, color in zip(kinds, colors):
        here = [r for r in rows if r["kind"] == kind]
        z = [r["zoom"] for r in here]
        for ax, key, floor in ((axes[0], "silhouette_px", 1e-4), (axes[1], "depth_rel", 1e-9)):
            ax.plot(z, [max(r[f"float32_{key}"], floor) for r in here], "--", color=color, lw=1)
            ax.plot(z, [max(r[f"double_{key}"], floor) for r in here], "-", color=color, lw=1.5, label=kind)
            ax.plot(z, [max(r[f"two-float_{key}"], floor) for r in here], ":", color=color, lw=1.5)
    axes[0].axhline(0.01, color="k", lw=0.8, ls=":")
    axes[1].axhline(1e-6, color="k", lw=0.8, ls=":")
    for ax, label in ((axes[0], "silhouette error, px (0.0001 = none)"), (axes[1], "relative depth error")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("zoom")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.suptitle("float32 (dashed) against double (solid) and two-float (dotted), every kind zoomed into a "
                 "silhouette point", fontsize=10)
    fig.tight_layout()
    write_figure(path, fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--frames", type=int, default=5)
    p.add_argument("--kinds", default=",".join(k.TYPE for k in KINDS))
    p.add_argument("-o", "--output", default=str(Path(__file__).parent / "precision_zoom"))
    args = p.parse_args(argv)
    auto = Renderer()
    double = Renderer(auto.ctx, precision="double")
    renderers = {"auto": auto, "float32": Renderer(auto.ctx, precision="float32"), "double": double,
                 "two-float": double.with_limits(fp64=False)}
    wanted = args.kinds.split(",")
    rows = []
    for kind in (k for k in KINDS if k.TYPE in wanted):
        rows += rows_of(kind, renderers, args.size, args.frames)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    header = (f"`python docs/precision_zoom.py --size {args.size} --frames {args.frames}`; {datetime.date.today()}; "
              f"GL_RENDERER: {auto.gl_renderer}; {args.size} x {args.size}.")
    atomic_write(out / "precision_zoom.md", table(rows, header).encode())
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write(out / "precision_zoom.csv", buf.getvalue().encode())
    plot(rows, out / "precision_zoom.png")


if __name__ == "__main__":
    main()
