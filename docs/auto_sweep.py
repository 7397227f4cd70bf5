"""`auto`'s choice of sphere path against the fastest path, over set sizes and
sphere sizes on screen.

    python docs/auto_sweep.py           # writes docs/tables/auto_sweep.md and docs/auto_sweep.png

Each point is a blob (the generator `blob`, seed 1) of N spheres, all of one
radius chosen so that a sphere at the blob's centre is R pixels in radius,
seen by the camera of `scenes/ribosome_size.toml` at 512 x 512. Each of the
three paths (quads, points, splat) draws it in one process, in turn, round
after round (each round's order reversed from the last's); its time is the
median of its frames, the wall clock around draw + glFinish. `auto`'s path
is the one its frame is drawn by (`SpherePass.frame_path`: the set's path,
`SpherePass.path_for`, or for a splat set points where the frame's
spheres are tiny and few or mostly wide, `PassOptions.splat_small_spheres`);
its draw is that path's, so its time is that path's, and each point gives
auto's time over the fastest path's. A path whose frame would cast more than `BUDGET`
fragments (N times its square of (2R + 1)^2 pixels: quads and points, and
the splat path where its spheres are wider than it casts, which it sends to
quads) is not run, and named so; "fastest" is the fastest of those run. A
path whose warm-up frame took over a second is timed over one round of one
frame. Compare numbers only within one run.
"""

from __future__ import annotations

import io
import statistics
import sys

import numpy as np

import measured
from gpuobjects import Renderer, parse_scene
from gpuobjects.outputs import write_figure
from gpuobjects.resources import scene_dir

SIZES = (64, 256, 512, 4096, 32768, 262144, 1000000)
RADII_PX = (0.5, 2.0, 8.0, 30.0)
PATHS = ("quads", "points", "splat")
BUDGET = 3e7
"""Fragments a frame may cast (quads, points) before its path is left out as too slow to time."""
ROUNDS = 3
FRAMES = 2
RIBOSOME = (scene_dir() / "ribosome_size.toml").read_text()


def scene_of(count: int, radius_px: float):
    sc = parse_scene(RIBOSOME.replace("count = 99130", f"count = {count}"))
    cam = sc.camera
    distance = float(np.linalg.norm(cam.eye - cam.target))
    focal = 0.5 * cam.height / np.tan(np.radians(cam.fov_y) / 2.0)
    radius = radius_px * distance / focal
    return parse_scene(RIBOSOME.replace("count = 99130", f"count = {count}")
                       .replace("radius = 0.02", f"radius = {radius:.6g}"))


def timed(renderer, gpu, camera, frames: int) -> list[float]:
    """Milliseconds of ``frames`` draws, each draw + glFinish (Renderer.time_frames)."""
    return renderer.time_frames(gpu, camera, renderer.target(camera.width, camera.height), frames)


def point(base, count, radius_px):
    sc = scene_of(count, radius_px)
    camera = sc.camera
    auto_renderer = Renderer(base.ctx)
    gpu = auto_renderer.prepare(sc)
    try:                                # the path auto's frame takes (SpherePass.frame_path_for)
        view = gpu.view(camera, normals=False, mesh_writes_depth=False)
        auto = next(p.frame_path_for(view) for p in gpu.passes if hasattr(p, "frame_path_for"))
    finally:
        gpu.release()
    cast = count * (2 * radius_px + 1) ** 2
    wide = 2 * radius_px > base.device.options.splat.max_side
    run = [p for p in PATHS if cast <= BUDGET or (p == "splat" and not wide)]
    if not run:
        return {"spheres": count, "radius_px": radius_px, "auto": auto, "ms": {}, "fastest": "–", "ratio": None}
    renderers = {p: Renderer(base.ctx, sphere_path=p) for p in run}
    gpus = {p: renderers[p].prepare(sc) for p in run}
    times = {p: [] for p in run}
    try:
        slow = max(timed(renderers[p], gpus[p], camera, 1)[0] for p in run) > 1000.0   # warm-up (compiles)
        for k in range(1 if slow else ROUNDS):
            for p in (run if k % 2 == 0 else run[::-1]):
                times[p] += timed(renderers[p], gpus[p], camera, 1 if slow else FRAMES)
    finally:
        for g in gpus.values():
            g.release()
    medians = {p: statistics.median(t) for p, t in times.items()}
    fastest = min(medians, key=medians.get)
    return {"spheres": count, "radius_px": radius_px, "auto": auto, "ms": medians, "fastest": fastest,
            "ratio": medians[auto] / medians[fastest] if auto in medians else None}


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = np.full((len(RADII_PX), len(SIZES)), np.nan)
    for r in rows:
        if r["ratio"] is not None:
            grid[RADII_PX.index(r["radius_px"]), SIZES.index(r["spheres"])] = r["ratio"]
    fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=100)
    im = ax.imshow(grid, origin="lower", cmap="RdYlGn_r", vmin=1.0, vmax=2.0, aspect="auto")
    for r in rows:
        i, j = RADII_PX.index(r["radius_px"]), SIZES.index(r["spheres"])
        text = f"{r['ratio']:.2f}\n{r['auto']}" if r["ratio"] is not None else f"{r['auto']}\nnot timed"
        ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(SIZES)), [f"{n:,}" for n in SIZES])
    ax.set_yticks(range(len(RADII_PX)), [f"{r:g}" for r in RADII_PX])
    ax.set_xlabel("spheres")
    ax.set_ylabel("sphere radius, pixels")
    ax.set_title("auto's frame over the fastest path's (1.15: the target)", fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    write_figure(path, fig, dpi=100)


def main() -> None:
    base = Renderer()
    rows = []
    for count in SIZES:
        for radius_px in RADII_PX:
            rows.append(point(base, count, radius_px))
            r = rows[-1]
            print(f"{count} spheres, {radius_px} px: " + ", ".join(f"{p} {ms:.1f}" for p, ms in r["ms"].items())
                  + f"; auto {r['auto']}", file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + f" {ROUNDS} rounds of {FRAMES} frames; "
              f"`BUDGET` {BUDGET:.3g}. The plot: [auto_sweep.png](../auto_sweep.png).\n\n")
    out.write("| spheres | radius px | quads ms | points ms | splat ms | fastest | auto | auto / fastest |\n"
              "|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        cells = [f"{r['ms'][p]:.1f}" if p in r["ms"] else "not run" for p in PATHS]
        ratio = f"{r['ratio']:.2f}" if r["ratio"] is not None else "auto's path not run"
        out.write(f"| {r['spheres']:,} | {r['radius_px']:g} | {' | '.join(cells)} | {r['fastest']} | {r['auto']} | "
                  f"{ratio} |\n")
    fastest_of = {p: sum(1 for r in rows if r["fastest"] == p) for p in PATHS}
    out.write("\nfastest: " + ", ".join(f"{p} at {n}" for p, n in fastest_of.items()) + " points.")
    worst = max((r["ratio"] for r in rows if r["ratio"] is not None), default=float("nan"))
    met = sum(1 for r in rows if r["ratio"] is not None and r["ratio"] <= 1.15)
    out.write(f"\nauto within 1.15x of the fastest at {met} of {len(rows)} points; the worst {worst:.2f}.\n")
    plot(rows, measured.DOCS / "auto_sweep.png")
    measured.write("auto_sweep", "auto against the fastest sphere path", base.gl_renderer, out.getvalue(),
                   timed=True)


if __name__ == "__main__":
    main()
