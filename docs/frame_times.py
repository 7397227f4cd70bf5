"""Frame times of the example scenes: `gpuobjects bench --json` of each, one
process per scene, one after another in one run.

    python docs/frame_times.py          # writes docs/tables/frame_times.md

Each row is the wall clock of draw + glFinish: the median, min and max over
the frames after the warm-up frames (fewer frames for the largest sphere
sets), the first frame including shader compilation, the GL buffers'
bytes, and the process's peak resident memory (from `wait4`). Compare
numbers only within one run: a shared machine's speed drifts through a day.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import tempfile

import measured
from gpuobjects.resources import scene_dir

RUNS = (  # scene, extra options, frames, warm-up frames
    ("mixed_occlusion", (), 50, 5),
    ("mixed_occlusion", ("--width", "512", "--height", "512"), 50, 5),
    ("gallery", (), 50, 5),
    ("paper_fig5", (), 20, 3),
    ("csg_classic", (), 20, 3),
    ("paper_fig6a", (), 20, 3),
    ("paper_fig6b", (), 20, 3),
    ("sphere_set", (), 50, 5),
    ("bunny_spheres", (), 20, 3),
    ("molecule", (), 20, 3),
    ("ribosome_size", (), 20, 3),
    ("million_spheres", (), 10, 2),
    ("ten_million_spheres", (), 5, 2),
)


def bench(scene: str, extra, frames: int, warmup: int) -> tuple[dict, float]:
    """One `gpuobjects bench --json` run: its JSON and the process's peak resident MB."""
    cmd = [sys.executable, "-m", "gpuobjects", "bench", str(scene_dir() / f"{scene}.toml"), *extra,
           "--frames", str(frames), "--warmup", str(warmup), "--json"]
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(cmd, stdout=out, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)          # reaped: tell Popen
        if proc.returncode:
            err.seek(0)
            raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {err.read().decode()}")
        out.seek(0)
        return json.loads(out.read()), usage.ru_maxrss / 1024.0


def main() -> None:
    rows = []
    for scene, extra, frames, warmup in RUNS:
        r, rss = bench(scene, extra, frames, warmup)
        rows.append((scene, frames, warmup, r, rss))
        print(f"{scene} {r['width']}x{r['height']}: {r['median_ms']:.2f} ms", file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| scene | size | sphere path | frames (warm-up) | median ms | fps | min ms | max ms | "
              "first frame ms | GPU buffers | peak resident |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    for scene, frames, warmup, r, rss in rows:
        paths = ", ".join(dict.fromkeys(r.get("sphere_paths") or [])) or "–"
        out.write(f"| `{scene}.toml` | {r['width']} x {r['height']} | {paths} | {frames} ({warmup}) | "
                  f"{r['median_ms']:.1f} | {r['fps']:.1f} | {r['min_ms']:.1f} | {r['max_ms']:.1f} | "
                  f"{r['first_frame_ms']:.0f} | {r['memory_bytes'] / 2**20:.1f} MiB | {rss:.0f} MiB |\n")
    measured.write("frame_times", "Frame times of the example scenes", rows[0][3]["renderer"], out.getvalue(),
                   timed=True)


if __name__ == "__main__":
    main()
