"""What N samples per pixel buy and cost: the measured side of gpuobjects/gl/samples.py.

    python docs/samples_table.py [--size 128] [--frames 10] [--rounds 3] [-o docs/samples]

Accuracy: every kind's catalogue example, seen whole from 3.2 of its sizes away at
``--size`` x ``--size``, drawn at N = 1, 2 and 4 samples (those this GL context draws);
each pixel's true area coverage is the float64 twin's share of 16 x 16 sub-pixel rays that
hit, and the table gives the mean and largest |alpha - coverage| over the edge pixels (0 <
coverage < 1). Cost: the example scenes at 512 x 512, the median frame time at each N (the
counts interleaved in one process, their order reversed every round, so the machine's load
falls on both) and the frame's memory. Writes ``accuracy.md``, ``cost.md`` and
``antialiasing.png`` (the gallery at 1 and at 4 samples, magnified) into the output folder,
each atomically.
"""

from __future__ import annotations

import argparse
import datetime
import statistics
from pathlib import Path

import numpy as np

from gpuobjects import Camera, Renderer
from gpuobjects.lighting import default_lights
from gpuobjects.outputs import atomic_write
from gpuobjects.primitives import KINDS
from gpuobjects.reference import trace
from gpuobjects.scene import Scene, load_scene

COUNTS = (1, 2, 4)
SUB = 16
"""Sub-pixel rays per side for the true coverage."""
VIEW = np.array([0.45, 0.55, 1.0]) / np.linalg.norm([0.45, 0.55, 1.0])
ROOT = Path(__file__).resolve().parent.parent
COST_SCENES = ("mixed_occlusion", "bunny_spheres", "csg_classic", "gallery")


def true_coverage(sc, cam) -> np.ndarray:
    covered = np.zeros((cam.height, cam.width))
    for i in range(SUB):
        for j in range(SUB):
            offset = ((j + 0.5) / SUB - 0.5, (i + 0.5) / SUB - 0.5)
            covered += trace(sc, cam, offset)[1].reshape(cam.height, cam.width) >= 0
    return covered / SUB ** 2


def accuracy_rows(renderer, size, counts):
    rows = []
    for kind in KINDS:
        obj = kind.example(kind.EXAMPLES[0])
        lo, hi = obj.bounds()
        c, rho = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
        cam = Camera(c + 3.2 * rho * VIEW, c, fov_y=40.0, near=0.01 * rho, far=10.0 * rho, resolution=(size, size))
        sc = Scene(cam, (obj,), default_lights())
        area = true_coverage(sc, cam)
        edge = (area > 0) & (area < 1)
        row = {"kind": kind.TYPE, "edge_pixels": int(edge.sum())}
        for n in counts:
            alpha = renderer.render(sc, cam.with_samples(n)).color[..., 3]
            err = np.abs(alpha - area)[edge]
            row[n] = (float(err.mean()), float(err.max()))
        rows.append(row)
        print(row, flush=True)
    return rows


def cost_rows(renderer, counts, frames, rounds):
    rows = []
    for name in COST_SCENES:
        sc = load_scene(ROOT / "scenes" / f"{name}.toml")
        cam = sc.camera
        gpu = renderer.prepare(sc)
        target = renderer.target(cam.width, cam.height)
        times = {n: [] for n in counts}
        try:
            for n in counts:        # warm: programs built, targets made
                renderer.time_frames(gpu, cam.with_samples(n), target, 1, warmup=1)
            for r in range(rounds):
                for n in (counts if r % 2 == 0 else counts[::-1]):
                    times[n] += renderer.time_frames(gpu, cam.with_samples(n), target, frames)
            memory = gpu.memory_bytes()
        finally:
            gpu.release()
        row = {"scene": name, "size": f"{cam.width} x {cam.height}"}
        for n in counts:
            row[n] = (statistics.median(times[n]), renderer.frame_bytes(cam.with_samples(n)) + memory)
        rows.append(row)
        print(row, flush=True)
    return rows


def accuracy_table(rows, counts, header, missing) -> str:
    cols = " | ".join(f"N = {n}: mean / max" for n in COUNTS)
    lines = [header, "", f"| kind | edge pixels | {cols} |", "|---|---|" + "---|" * len(COUNTS)]
    for r in rows:
        cells = [f"{r[n][0]:.3f} / {r[n][1]:.3f}" if n in r else "not on this GL" for n in COUNTS]
        lines.append(f"| {r['kind']} | {r['edge_pixels']} | " + " | ".join(cells) + " |")
    if missing:
        lines += ["", f"This GL context draws no {', '.join(map(str, missing))}-sample frames "
                      f"(`gpuobjects render --samples N` refuses them, naming the counts it has)."]
    return "\n".join(lines) + "\n"


def cost_table(rows, counts, header) -> str:
    cols = " | ".join(f"N = {n}: ms / MiB" for n in counts)
    ratio = " | ".join(f"N = {n} / N = 1" for n in counts[1:])
    lines = [header, "", f"| scene | size | {cols} | {ratio} |", "|---|---|" + "---|" * (2 * len(counts) - 1)]
    for r in rows:
        cells = [f"{r[n][0]:.1f} / {r[n][1] / 2 ** 20:.1f}" for n in counts]
        ratios = [f"{r[n][0] / r[1][0]:.2f}x" for n in counts[1:]]
        lines.append(f"| {r['scene']} | {r['size']} | " + " | ".join(cells + ratios) + " |")
    return "\n".join(lines) + "\n"


def picture(renderer, path, counts):
    """The gallery at 1 and at the most samples, a crop magnified 4 times, side by side."""
    from gpuobjects.images import to_srgb8, write_srgb8

    sc = load_scene(ROOT / "scenes" / "gallery.toml")
    n = max(counts)
    crops = []
    for samples in (1, n):
        frame = renderer.render(sc, sc.camera.with_samples(samples))
        h, w = frame.color.shape[:2]
        crop = frame.color[int(0.40 * h):int(0.40 * h) + 96, int(0.30 * w):int(0.30 * w) + 128, :3]
        crops.append(np.repeat(np.repeat(crop, 4, axis=0), 4, axis=1))
    gap = np.ones((crops[0].shape[0], 8, 3), dtype=np.float32)
    write_srgb8(path, to_srgb8(np.concatenate([crops[0], gap, crops[1]], axis=1)))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("-o", "--output", default=str(Path(__file__).parent / "samples"))
    args = p.parse_args(argv)
    renderer = Renderer()
    have = (1, *renderer.limits.sample_counts)
    counts = tuple(n for n in COUNTS if n in have)
    missing = [n for n in COUNTS if n not in have]
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    stamp = f"{datetime.date.today()}; GL_RENDERER: {renderer.gl_renderer}"
    acc = accuracy_rows(renderer, args.size, counts)
    atomic_write(out / "accuracy.md", accuracy_table(
        acc, counts, f"`python docs/samples_table.py --size {args.size}`; {stamp}; {args.size} x {args.size}, "
                     f"|alpha - area coverage| over edge pixels, coverage from {SUB} x {SUB} twin rays per pixel.",
        missing).encode())
    cost = cost_rows(renderer, counts, args.frames, args.rounds)
    atomic_write(out / "cost.md", cost_table(
        cost, counts, f"`python docs/samples_table.py --frames {args.frames} --rounds {args.rounds}`; {stamp}; "
                      f"median of {args.frames * args.rounds} frames per count, counts interleaved in one process; "
                      "memory: the frame's attachments and the scene's buffers.").encode())
    picture(renderer, out / "antialiasing.png", counts)


if __name__ == "__main__":
    main()
