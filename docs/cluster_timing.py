"""Write docs/cluster_timing.md: the wall time of one ``gpuobjects compare`` sweep on a
local Dask cluster of 1 and of 2 workers (``--workers N``), run one after the other on
this machine, and whether every error and cost column (all but frame_ms, gl_ms,
pyrender_ms and the columns a cluster run adds) came out equal in every run.

    python docs/cluster_timing.py                    # the gallery sweep of the README
    python docs/cluster_timing.py scenes/compare_sphere.toml --max-triangles 20000 --zooms 1,100

Without a scene it runs the README's gallery sweep (``scenes/compare_gallery.toml
--width 256 --max-triangles 400000 --target-error 0.5``, about an hour of CPU a run);
with one, the options after it go to ``compare`` as they are. ``--serial`` adds the
serial run (no Dask) first; ``--workers`` picks the cluster sizes. Each run is its own
process, timed from its start to its exit (cluster start-up and shut-down included), in
a temporary folder; the table is headed by the command, the date and the GL_RENDERER,
and written to a temporary name, then renamed (docs/cluster.md explains it).
"""

from __future__ import annotations

import argparse
import csv
import datetime
import hashlib
import json
import os
import resource
import shlex
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gpuobjects.compare.sweep import COLUMNS, TIMING
from gpuobjects.outputs import atomic_write
from gpuobjects.resources import scene_dir

GALLERY = ["--width", "256", "--max-triangles", "400000", "--target-error", "0.5"]
UNTIMED = [c for c in COLUMNS if c not in TIMING]


def run(scene, compare_args, workers, folder: Path) -> dict:
    """One sweep (``workers`` None: serial), timed: wall and CPU seconds, its rows, their untimed digest."""
    out = folder / ("serial" if workers is None else f"workers-{workers}")
    command = [sys.executable, "-m", "gpuobjects", "compare", str(scene), "-o", str(out), *compare_args]
    if workers is not None:
        command += ["--workers", str(workers)]
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=folder, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    if done.returncode != 0:
        sys.exit(f"{shlex.join(command)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    h = hashlib.sha256()
    for r in rows:
        h.update("\x1f".join(r[c] for c in UNTIMED).encode() + b"\n")
    header = json.loads((out / "results.json").read_text())["header"]
    return dict(workers=workers, wall=wall, cpu=cpu, load=(load, os.getloadavg()[0]), rows=rows,
                digest=h.hexdigest()[:16], header=header, contended=sum(r.get("contended") == "True" for r in rows))


def table(runs, command: str, scene: Path) -> str:
    first = runs[0]
    renderers = sorted({r["gl_renderer"] for run_ in runs for r in run_["rows"] if r.get("gl_renderer")})
    if not renderers:                   # a serial run only: its header names the renderer
        renderers = [first["header"].split("GL_RENDERER: ")[1].split(";")[0]]
    lines = [
        f"# The compare sweep of `{scene.name}` on local Dask workers", "",
        f"`{command}`; {datetime.date.today()}; GL_RENDERER: {' / '.join(renderers)}; {socket.gethostname()}, "
        f"{os.cpu_count()} cores. Written by docs/cluster_timing.py, never by hand (docs/cluster.md).", "",
        "Each run is one process (`gpuobjects compare ... --workers N`; *serial*: no Dask), timed from its start "
        "to its exit, cluster start-up and shut-down included, the runs one after the other. *CPU* is the "
        "user and system time of the run and every process under it (workers, llvmpipe's threads, pyrender), "
        "the work it did whatever else ran; *load* is the machine's 1-minute load average as the run started "
        "and as it ended (this machine is shared: others' work slows a run's wall time). The untimed columns "
        f"are every column but {', '.join(TIMING)} and host, gl_renderer, contended: each run's are hashed "
        "in row order and set against the first run's.", "",
        "| run | wall time | × first run | CPU | load | rows | contended rows | untimed columns (sha256) "
        "| equal to the first run |",
        "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        name = "serial" if r["workers"] is None else f"--workers {r['workers']}"
        same = r["digest"] == first["digest"]
        lines.append(f"| {name} | {r['wall'] / 60:.1f} min ({r['wall']:.0f} s) | {r['wall'] / first['wall']:.2f} | "
                     f"{r['cpu']:.0f} s | {r['load'][0]:.1f} → {r['load'][1]:.1f} | {len(r['rows'])} | "
                     f"{r['contended'] if r['workers'] else '–'} | "
                     f"`{r['digest']}` | {'yes' if same else '**no**'} |")
    worst = {}
    for row in first["rows"]:
        if row["zoom"] == first["rows"][0]["zoom"] and row["path"] == "mesh":
            worst[row["object"]] = max(worst.get(row["object"], 0.0), float(row["silhouette_err_px"]))
    lines += ["", "The error columns themselves are the sweep's (results.csv of any run; its summary.md). "
              "For the eye, the largest silhouette error of any mesh level at the first zoom, per object, "
              "the same in every run: " + ", ".join(f"{k} {v:.3g} px" for k, v in worst.items()) + "."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scene", nargs="?", help="scene file (default: the README's gallery sweep)")
    p.add_argument("--workers", default="1,2", help="local cluster sizes, comma separated (default 1,2)")
    p.add_argument("--serial", action="store_true", help="run the serial sweep first too")
    p.add_argument("-o", "--output", type=Path, default=Path(__file__).resolve().parent / "cluster_timing.md")
    a, compare_args = p.parse_known_args(argv)
    scene = Path(a.scene).resolve() if a.scene else scene_dir() / "compare_gallery.toml"
    compare_args = compare_args if a.scene else GALLERY + compare_args
    sizes = [int(n) for n in a.workers.split(",") if n]
    runs = []
    with tempfile.TemporaryDirectory(prefix="cluster-timing-") as tmp:
        for workers in ([None] if a.serial else []) + sizes:
            runs.append(run(scene, compare_args, workers, Path(tmp)))
            print(f"{'serial' if workers is None else f'--workers {workers}'}: {runs[-1]['wall']:.0f} s",
                  file=sys.stderr)
    command = shlex.join(["python", "docs/cluster_timing.py", *(argv if argv is not None else sys.argv[1:])])
    atomic_write(a.output, table(runs, command, scene).encode())
    print(f"wrote {a.output}", file=sys.stderr)
    return 0 if len({r["digest"] for r in runs}) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
