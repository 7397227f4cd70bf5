"""Frames against the floor: issue 32's targets, each a ratio measured in one
process by `gpuobjects bench --json` (`x_floor`: the median frame over the
floor measured just before the frames, gpuobjects/gl/floor.py).

    python docs/floor_targets.py        # writes docs/tables/floor_targets.md

Each scene runs in its own process, still and then turning one degree a
frame (`--orbit 1`), three times in turn; each column is the median over
those processes, the still x floor's lowest and highest beside it (the floor
itself, a millisecond or two, moves most from process to process). The
turning frame's median over the still one's is the last column (target:
within 1.2). The 64-sphere set is the ribosome-size
scene's blob with 64 spheres of radius 0.05 (about 11 pixels in radius).
Compare numbers only within one run.
"""

from __future__ import annotations

import io
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import measured
from gpuobjects.resources import default_scene_path, scene_dir

TARGETS = (  # label, scene (None: the 64-sphere set), x_floor target, frames
    ("64 spheres", None, 1.5, 20),
    ("the default scene", default_scene_path(), 2.0, 20),
    ("bunny_spheres.toml (37,706)", scene_dir() / "bunny_spheres.toml", 2.5, 20),
    ("blob_spheres.toml (37,706, volume)", scene_dir() / "blob_spheres.toml", 2.5, 20),
    ("ribosome_size.toml (99,130)", scene_dir() / "ribosome_size.toml", 3.0, 20),
    ("million_spheres.toml", scene_dir() / "million_spheres.toml", 8.0, 10),
)
ORBIT_TARGET = 1.2
REPEATS = 3


def bench(scene: Path, frames: int, orbit: float) -> dict:
    cmd = [sys.executable, "-m", "gpuobjects", "bench", str(scene), "--frames", str(frames), "--json",
           "--orbit", str(orbit)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if out.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed ({out.returncode}): {out.stderr}")
    return json.loads(out.stdout)


def median_of(results: list[dict]) -> dict:
    """The median of each timing over ``results`` (one per process), and x floor's range."""
    x = [r["x_floor"] for r in results]
    return {**results[0], **{k: statistics.median(r[k] for r in results) for k in ("median_ms", "floor_ms", "x_floor")},
            "x_low": min(x), "x_high": max(x)}


def main() -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        small = Path(tmp) / "spheres_64.toml"
        small.write_text((scene_dir() / "ribosome_size.toml").read_text()
                         .replace("count = 99130", "count = 64").replace("radius = 0.02", "radius = 0.05"))
        for label, scene, target, frames in TARGETS:
            runs = [(bench(scene or small, frames, 0.0), bench(scene or small, frames, 1.0)) for _ in range(REPEATS)]
            still, turning = (median_of([run[i] for run in runs]) for i in (0, 1))
            rows.append((label, target, still, turning))
            print(f"{label}: {still['median_ms']:.1f} ms, floor {still['floor_ms']:.1f}, "
                  f"x {still['x_floor']:.2f} ({still['x_low']:.2f} to {still['x_high']:.2f}); "
                  f"turning {turning['median_ms']:.1f}", file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| scene | path | median ms | floor ms | x floor | x floor, lowest to highest | target | met | "
              "turning ms | turning x floor | turning / still | met (1.2) |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for label, target, s, t in rows:
        paths = ", ".join(s["sphere_paths"]) or "–"
        ratio = t["median_ms"] / s["median_ms"]
        out.write(f"| {label} | {paths} | {s['median_ms']:.1f} | {s['floor_ms']:.1f} | {s['x_floor']:.2f} | "
                  f"{s['x_low']:.2f} to {s['x_high']:.2f} | {target:g} | {'yes' if s['x_floor'] <= target else 'no'} | {t['median_ms']:.1f} | "
                  f"{t['x_floor']:.2f} | {ratio:.2f} | {'yes' if ratio <= ORBIT_TARGET else 'no'} |\n")
    measured.write("floor_targets", "Frames against the floor", rows[0][2]["renderer"], out.getvalue(), timed=True)


if __name__ == "__main__":
    main()
