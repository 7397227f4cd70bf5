"""Bytes per instance and frame times of the instanced sets: sphere, cylinder and ellipsoid
sets of 1e4 to 1e6 members, plain and with per-instance colours, all in one process, one
after another.

    python docs/sets_table.py           # writes docs/tables/sets.md

Each set fills the cube [-1, 1]^3 at random (seeded; the coloured set has the plain one's
members), their size shrinking as n^(-1/3) so every set covers about the same share of the
512 x 512 frame. "bytes / instance"
is what the set uploads per member (its rows and, coloured, its colour words); "GPU
buffers" all the pass allocated (the splat path's per-pixel and per-group buffers
included). "fragments / covered px" is the bounds' overdraw: the fragments the
instanced bounds rasterise (``Renderer.bound_fragments``) over the pixels the set covers
(cylinders and ellipsoids; spheres on the splat path cast no bounds). Cylinder and
ellipsoid sets are timed on both their paths ("path": ``set_path = "quads"``, the
instanced bounds, and ``"splat"``, the compute path of gpuobjects/gl/set_splat.py);
"quads / splat" is the quads' median over the splat path's for the same set. Frame
times are the median of the timed frames after one warm-up frame, each the wall clock
of draw + glFinish. Compare numbers within one run only: a shared machine's speed drifts.
"""

from __future__ import annotations

import io
import sys

import numpy as np

import measured
from gpuobjects import Camera, CylinderSet, EllipsoidSet, Renderer, SphereSet
from gpuobjects.scene import Scene

SIZES = ((10_000, 8), (100_000, 4), (1_000_000, 2))         # members, timed frames
KINDS = ("spheres", "cylinders", "ellipsoids")
CAMERA = Camera([0.4, 0.3, 3.2], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], "perspective", 40.0, 2.0, 0.1, 10.0, (512, 512))


def make(kind: str, n: int, colored: bool, scale: float = 1.0):
    """The set of ``kind`` with ``n`` members, ``scale`` times this table's size; coloured or
    not, the same members."""
    rng = np.random.default_rng(n)
    centers = rng.uniform(-1.0, 1.0, (n, 3))
    size = scale * 0.6 * n ** (-1.0 / 3.0)
    d = rng.normal(size=(n, 3))
    axes = size * rng.uniform([0.2, 0.12, 0.06], [0.4, 0.24, 0.12], (n, 3))
    turns = rng.normal(size=(n, 4))
    colors = rng.uniform(0.0, 1.0, (n, 3)) if colored else None
    if kind == "spheres":
        return SphereSet(centers, 0.3 * size, colors=colors)
    if kind == "cylinders":
        d *= 0.5 * size / np.linalg.norm(d, axis=1, keepdims=True)
        return CylinderSet(centers - d, centers + d, 0.15 * size, colors=colors)
    return EllipsoidSet(centers, axes, turns, colors=colors)


def measure(renderer: Renderer, obj, frames: int) -> dict:
    sc = Scene(CAMERA, (obj,))
    rows = obj.pack().nbytes + (0 if obj.pack_colors() is None else obj.pack_colors().nbytes)
    gpu = renderer.prepare(sc)
    try:
        target = renderer.target(CAMERA.width, CAMERA.height)
        ms = renderer.time_frames(gpu, CAMERA, target, frames, warmup=1)
        buffers = gpu.memory_bytes()
        covered = int(target.read(CAMERA).coverage.sum())
        drawn_by = gpu.passes[0].frame_path         # the path the last frame took
    finally:
        gpu.release()
    out = dict(bytes=rows / len(obj), buffers=buffers, median_ms=float(np.median(ms)), covered=covered, path=drawn_by)
    if obj.DRAWN_BY == "instances":
        out["overdraw"] = renderer.bound_fragments(sc)[1] / max(covered, 1)
    return out


def main() -> None:
    quads = Renderer(set_path="quads")
    splat = Renderer(quads.ctx, set_path="splat")
    results = []
    for n, frames in SIZES:
        for kind in KINDS:
            for colored in (False, True):
                obj = make(kind, n, colored)
                paths = ((None, quads),) if kind == "spheres" else (("quads", quads), ("splat", splat))
                for path, renderer in paths:
                    r = measure(renderer, obj, frames)
                    if kind == "spheres":
                        path = r["path"]            # the sphere sets' auto path
                    assert r["path"] == path, (kind, n, path, r["path"])
                    results.append((kind, n, colored, path, frames, r))
                    print(f"{kind} {n:,} {'coloured' if colored else 'plain'} {path}: {r['median_ms']:.1f} ms",
                          file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| set | members | colours | path | bytes / instance | GPU buffers | frames | median ms | quads / splat | "
              "covered px | fragments / covered px |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    quads_ms = {(kind, n, colored): r["median_ms"] for kind, n, colored, path, _, r in results if path == "quads"}
    for kind, n, colored, path, frames, r in results:
        overdraw = f"{r['overdraw']:.1f}" if "overdraw" in r else "–"
        ratio = quads_ms.get((kind, n, colored))
        ratio = f"{ratio / r['median_ms']:.1f}" if ratio is not None and path == "splat" else "–"
        out.write(f"| {kind} | {n:,} | {'yes' if colored else 'no'} | {path} | {r['bytes']:.0f} | "
                  f"{r['buffers'] / 2**20:.1f} MiB | {frames} | {r['median_ms']:.1f} | {ratio} | {r['covered']:,} | "
                  f"{overdraw} |\n")
    measured.write("sets", "Instanced sets: bytes per instance and frame times", quads.gl_renderer,
                   out.getvalue(), timed=True)


if __name__ == "__main__":
    main()
