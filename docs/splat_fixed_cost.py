"""The splat path's fixed cost: variants of its options side by side in one
process, against the floor of the frame measured in the same process.

    python docs/splat_fixed_cost.py     # writes docs/tables/splat_fixed_cost.md

For each sphere set, every variant (a `SplatOptions`, gpuobjects/gl/device.py)
draws its frames in turn with the others, round after round (A, B, A, B, ...;
each round's order reversed from the last's), and each variant's median over
its frames is given beside the baseline's and the floor
(gpuobjects/gl/floor.py, with the atomics) of the frame's size; then the
same with the camera turning one degree a frame about its target (as
`gpuobjects bench --orbit 1`), whose spheres the last frame showed are not
quite this frame's (the two-phase culling's worst case). Every
variant's frame is checked against the baseline's bit for bit (colour,
depth, ids) before it is timed; a variant that changes a frame is reported
so and not timed. Compare numbers only within one run.
"""

from __future__ import annotations

import io
import math
import statistics
import sys

import numpy as np

import measured
from gpuobjects import Renderer, load_scene, parse_scene
from gpuobjects.gl.device import SplatOptions
from gpuobjects.gl.floor import FloorProbe
from gpuobjects.resources import scene_dir
from gpuobjects.viewer import orbit

RIBOSOME = (scene_dir() / "ribosome_size.toml").read_text()


def generated(count: int, radius: float):
    """The ribosome-size scene's camera and blob, with ``count`` spheres of ``radius``."""
    text = RIBOSOME.replace("count = 99130", f"count = {count}").replace("radius = 0.02", f"radius = {radius}")
    return parse_scene(text)


SETS = (  # label, scene maker, frames per round
    ("64 spheres (blob, radius 0.05)", lambda: generated(64, 0.05), 4),
    ("400 spheres (sphere_set.toml)", lambda: load_scene(scene_dir() / "sphere_set.toml"), 4),
    ("4,096 spheres (blob, radius 0.02)", lambda: generated(4096, 0.02), 4),
    ("bunny_spheres.toml (37,706)", lambda: load_scene(scene_dir() / "bunny_spheres.toml"), 4),
    ("blob_spheres.toml (37,706, volume)", lambda: load_scene(scene_dir() / "blob_spheres.toml"), 4),
    ("ribosome_size.toml (99,130)", lambda: load_scene(scene_dir() / "ribosome_size.toml"), 3),
    ("million_spheres.toml", lambda: load_scene(scene_dir() / "million_spheres.toml"), 2),
)

BASELINE = SplatOptions()                   # the defaults
VARIANTS = (  # label, options: each one choice of the defaults changed
    ("resolve by one triangle over the rectangle, every set", SplatOptions(tile_resolve_overdraw=0.0)),
    ("resolve over the tiles that hold a splat, every set", SplatOptions(tile_resolve_overdraw=1e9)),
    ("one phase: no tile culling (but one pass after the last frame's spheres)",
     SplatOptions(phases=(0.0, 1.0), phases_thin=(0.0, 1.0), phases_listed=(0.0, 1.0))),
    ("three phases for dense sets too", SplatOptions(phases=(0.0, 0.25, 1.0))),
    ("after the last frame's spheres, the rest in the dense sets' phases",
     SplatOptions(phases_listed=SplatOptions().phases)),
    ("after the last frame's spheres, the rest in one culled pass", SplatOptions(phases_listed=(0.0, 1.0))),
    ("no group cull", SplatOptions(group_cull=False)),
    ("no compaction of the culled phases", SplatOptions(compact=False)),
    ("no two-phase (last frame's spheres first)", SplatOptions(two_phase=False)),
)
ROUNDS = 6


def frame_of(renderer, gpu, camera):
    target = renderer.target(camera.width, camera.height)
    renderer.draw(gpu, camera, target)
    f = target.read(camera)
    return f.color, f.window_depth, f.object_id


def timed(renderer, gpu, camera, frames: int, cameras=None) -> list[float]:
    """Milliseconds of ``frames`` draws, each draw + glFinish (Renderer.time_frames); ``cameras``:
    one per frame (a turning view) in place of ``camera``."""
    return renderer.time_frames(gpu, camera, renderer.target(camera.width, camera.height), frames, cameras=cameras)


def turning(camera, frames: int) -> list:
    """``frames`` cameras turning one degree a frame about the target from ``camera`` on."""
    return [orbit(camera, math.radians(k), 0.0) for k in range(1, frames + 1)]


def measure(label, make, frames, base_renderer):
    sc = make()
    camera = sc.camera
    runs = [("baseline", BASELINE)] + list(VARIANTS)
    renderers = [Renderer(base_renderer.ctx, sphere_path="splat", splat=opt) for _, opt in runs]
    gpus = [r.prepare(sc) for r in renderers]
    try:
        reference = frame_of(renderers[0], gpus[0], camera)
        overdraw = next(p.splat.last_overdraw for p in gpus[0].passes if getattr(p, "splat", None))
        same = [all(np.array_equal(a, b) for a, b in zip(reference, frame_of(r, g, camera)))
                for r, g in zip(renderers, gpus)]
        for r, g, ok in zip(renderers, gpus, same):        # warm-up
            if ok:
                timed(r, g, camera, 2)
        probe = FloorProbe(base_renderer)
        floor = probe.measure(base_renderer.target(camera.width, camera.height), camera, True, 10, 3)
        probe.release()
        times = [[] for _ in runs]
        turned = [[] for _ in runs]
        order = list(range(len(runs)))
        cameras = turning(camera, frames)
        for k in range(ROUNDS):
            for i in (order if k % 2 == 0 else order[::-1]):
                if same[i]:
                    times[i] += timed(renderers[i], gpus[i], camera, frames)
                    turned[i] += timed(renderers[i], gpus[i], camera, frames, cameras)
        medians = [statistics.median(t) if t else None for t in times]
        turns = [statistics.median(t) if t else None for t in turned]
    finally:
        for g in gpus:
            g.release()
    return [(label, overdraw, name, m, medians[0], floor, ok, t, turns[0])
            for (name, _), m, ok, t in zip(runs, medians, same, turns)]


def main() -> None:
    base = Renderer()
    rows = []
    for label, make, frames in SETS:
        rows += measure(label, make, frames, base)
        for r in rows[-len(VARIANTS) - 1:]:
            print(r, file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + f" {ROUNDS} rounds.\n\n")
    out.write("| set | overdraw | variant | median ms | baseline ms | variant / baseline | floor ms | x floor | "
              "turning ms | turning / baseline's | turning / still |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|\n")
    for label, overdraw, name, ms, baseline, floor, same, turn, turn_baseline in rows:
        if not same:
            out.write(f"| {label} | {overdraw:.2f} | {name} | changes the frame: not timed | {baseline:.1f} | – | "
                      f"{floor:.1f} | – | – | – | – |\n")
            continue
        out.write(f"| {label} | {overdraw:.2f} | {name} | {ms:.1f} | {baseline:.1f} | {ms / baseline:.2f} | {floor:.1f} | "
                  f"{ms / floor:.1f} | {turn:.1f} | {turn / turn_baseline:.2f} | {turn / ms:.2f} |\n")
    measured.write("splat_fixed_cost", "The splat path's fixed cost, variant by variant", base.gl_renderer,
                   out.getvalue(), timed=True)


if __name__ == "__main__":
    main()
