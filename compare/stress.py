"""The numerical stress matrix: every primitive at the extremes, measured.

One *cell* is a primitive kind placed at one extreme (tiny, huge, far,
offset, near/far, grazing, camera inside or on it, cut by the near plane,
orthographic and huge, near-degenerate). For each cell:

* the robust renderer (the GL passes) against the float64 twin, per pixel:
  max relative depth error away from edges, coverage mismatches off the
  1e-3 px band around edges (a wider 1/256 px band where a rasterised mesh
  edge is involved), NaN or inf pixels;
* the naive float32 formulation (:mod:`gpuobjects.compare.textbook`:
  ``b^2 - 4ac`` in world coordinates) against the same twin, the same way;
* the twin against mpmath at 40 digits on sampled rays (the oracle's own
  error, relative in t, and how many samples disagree on hit or miss).

``python -m gpuobjects.compare.stress -o docs/stress`` writes
``results.csv``, ``results.json`` and ``stress.md`` (the README links the
table), all at once through a temporary folder; ``--workers N`` or
``--scheduler ADDRESS`` runs the cells on Dask (docs/cluster.md). The test
suite runs a subset of cells against the same targets.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import shlex
import sys
from datetime import date
from pathlib import Path

from ..errors import InputError
from ..outputs import atomic_write, staged_folder
from .stress_cells import DEGENERATE, EXTREMES, KINDS, cell
from .stress_checks import FLOAT32_LIMITED, FLOOR_FACTOR, measure, oracle_tolerance


def run_matrix(renderer, kinds=KINDS, extremes=tuple(EXTREMES), resolution=128, progress=None):
    rows = []
    for kind in kinds:
        for extreme in extremes:
            rows.append(measure(renderer, cell(kind, extreme, resolution)))
            if progress:
                progress.update(1)
    return rows


# -- report -------------------------------------------------------------------------------
def _fmt(v):
    return f"{v:.1e}" if v else "0"


TWIN_OFF = "**twin off mpmath**"


def _status(r) -> str:
    # the twin is every other column's reference: a cell whose twin strays from mpmath proves nothing
    if r["oracle_disagree"] or r["oracle_rel"] > oracle_tolerance(r["kind"], r["extreme"]):
        return TWIN_OFF
    if r["meets"]:
        return "meets"
    if (r["kind"], r["extreme"]) in FLOAT32_LIMITED and r["within_floor"]:
        return "float32 floor"
    return "**misses**"


SHORT = {"reference": "ref.", "size 1e-6": "1e-6", "size 1e6": "1e6", "distance 1e6": "dist. 1e6",
         "offset 1e7": "offset 1e7", "near/far 1e7": "n/f 1e7", "near/far 1e7 far": "n/f 1e7 far",
         "grazing": "grazing", "inside": "inside", "on surface": "on surf.", "near plane": "near cut",
         "ortho huge": "ortho 3e6", "ortho near/far 1e7": "ortho n/f", "degenerate": "degen.",
         "zoom 1e5": "zoom 1e5", "zoom 1e6": "zoom 1e6", "zoom 1e7": "zoom 1e7", "ortho zoom 1e7": "ortho z 1e7"}


def pivot(rows) -> str:
    """Kinds down, extremes across: the robust renderer's max relative depth
    error per cell, * where a coverage mismatch remains (at the float32 floor),
    ! where a cell misses a target unexplained, - where the extreme does not apply."""
    extremes = list(dict.fromkeys(r["extreme"] for r in rows))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    by = {(r["kind"], r["extreme"]): r for r in rows}
    lines = ["| | " + " | ".join(SHORT.get(e, e) for e in extremes) + " |",
             "|---|" + "---|" * len(extremes)]
    for k in kinds:
        cells = []
        for e in extremes:
            r = by.get((k, e))
            if r is None or not r["applies"]:
                cells.append("-")
                continue
            mark = {"meets": "", "float32 floor": "*" if r["coverage_wrong"] else "", "**misses**": "!",
                    TWIN_OFF: "!"}[_status(r)]
            cells.append(f"{r['depth_rel']:.0e}{mark}".replace("e-0", "e-"))
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def markdown(rows, renderer_name, resolution, command="python -m gpuobjects.compare.stress -o docs/stress") -> str:
    """The matrix as a Markdown table, with the extremes, shapes and reasons below it,
    headed by GL_RENDERER, the date and the command that wrote it."""
    lines = ["# Numerical stress matrix", "",
             f"GL_RENDERER: {renderer_name}; {resolution}x{resolution} per cell; {date.today()}. "
             f"Written by `{command}`.", "",
             "Each cell sets three results against the float64 twin: **robust** is the GL renderer, "
             "**naive** is float32 `b^2 - 4ac` in world coordinates (`gpuobjects.compare.textbook`), "
             "**floor** is the twin itself with every parameter rounded once as float32 "
             "camera-relative data would be (`float32_floor`). Each gives max relative depth error "
             "one pixel away from edges / pixels showing another object than the twin outside the "
             "1e-3 px edge band (1/256 px where a mesh edge is involved) / NaN or inf pixels "
             "(the floor has none to count). **oracle** is the twin's own max relative error in t "
             "against mpmath at 40 digits, on 48 sampled rays off the band, with its hit/miss "
             "disagreements.", "",
             "Targets: depth <= 1e-6, 0 coverage mismatches, 0 NaN/inf pixels. *float32 floor* marks "
             f"a listed cell (reasons below) that misses a target but stays within {FLOOR_FACTOR}x "
             "the floor. A cell whose twin is further than 1e-9 from mpmath in t (1e-8 for the "
             f"near-degenerate shapes) or disagrees on a hit is marked {TWIN_OFF}, whatever the rest.", "",
             "At a glance, the robust renderer's max relative depth error (* a coverage mismatch "
             "remains, within the float32 floor; ! a miss; - does not apply):", "", pivot(rows),
             "| kind | extreme | robust | naive | floor | oracle | status |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["applies"]:
            lines.append(f"| {r['kind']} | {r['extreme']} | n/a: {r['note']} | | | | |")
            continue
        lines.append(
            f"| {r['kind']} | {r['extreme']} | {_fmt(r['depth_rel'])} / {r['coverage_wrong']} / {r['nonfinite_px']} "
            f"| {_fmt(r['naive_depth_rel'])} / {r['naive_coverage_wrong']} / {r['naive_nonfinite_px']} "
            f"| {_fmt(r['floor_depth_rel'])} / {r['floor_coverage_wrong']} "
            f"| {_fmt(r['oracle_rel'])} / {r['oracle_disagree']} | {_status(r)} |")
    lines += ["", "## Extremes", ""] + [f"* **{k}**: {v}" for k, v in EXTREMES.items()]
    lines += ["", "## Near-degenerate shapes", ""] + [f"* **{k}**: {v}" for k, v in DEGENERATE.items()]
    reasons = {}
    for key, why in FLOAT32_LIMITED.items():
        reasons.setdefault(why, []).append(key)
    lines += ["", "## Where float32 cannot meet a target, and why", ""]
    for why, keys in reasons.items():
        cells = ", ".join(f"{k} / {e}" for k, e in keys)
        lines.append(f"* {cells}: {why}.")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gpuobjects.compare.stress", description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    p.add_argument("--resolution", type=int, default=128)
    p.add_argument("--kinds", default=",".join(KINDS))
    p.add_argument("--extremes", default=",".join(EXTREMES))
    p.add_argument("--workers", type=int, metavar="N",
                   help="run the cells on a local Dask cluster of N processes, each with its own GL context "
                        "(docs/cluster.md)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the cells on a running Dask cluster, e.g. tcp://10.0.0.5:8786 (docs/cluster.md)")
    a = p.parse_args(argv)
    kinds = [k for k in a.kinds.split(",") if k]
    extremes = [e for e in a.extremes.split(",") if e]
    for k in kinds:
        if k not in KINDS:
            p.error(f"unknown kind {k!r} (known: {', '.join(KINDS)})")
    for e in extremes:
        if e not in EXTREMES:
            p.error(f"unknown extreme {e!r} (known: {', '.join(EXTREMES)})")
    try:
        return _run(a, kinds, extremes, argv)
    except InputError as exc:
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{p.prog}: interrupted", file=sys.stderr)
        return 130


def _run(a, kinds, extremes, argv) -> int:
    from tqdm import tqdm

    from .cluster import ClusterSpec

    spec = ClusterSpec.from_options(a.workers, a.scheduler)
    if spec is None:
        from ..gl.renderer import Renderer

        renderer = Renderer()
        with tqdm(total=len(kinds) * len(extremes), file=sys.stderr, desc="stress cells") as bar:
            rows = run_matrix(renderer, kinds, extremes, a.resolution, bar)
        renderer_name = renderer.gl_renderer
    else:
        from . import cluster_sweeps
        from .cluster import Progress, Session, note

        with Session(spec) as session:
            note(f"stress matrix on {session.describe()}")
            with tqdm(total=len(kinds) * len(extremes), file=sys.stderr, desc="stress cells") as bar:
                rows, renderers = cluster_sweeps.stress(session, kinds, extremes, a.resolution, Progress(bar))
        renderer_name = " / ".join(renderers)
    a.output.resolve().parent.mkdir(parents=True, exist_ok=True)
    with staged_folder(a.output) as stage:
        command = shlex.join(["python", "-m", "gpuobjects.compare.stress",
                              *_without_cluster(sys.argv[1:] if argv is None else argv)])
        write_outputs(stage, rows, renderer_name, a.resolution, command)
    status = [_status(r) for r in rows if r.get("applies")]
    print(f"{len(status)} cells: {status.count('meets')} meet the targets, {status.count('float32 floor')} are at "
          f"the float32 floor, {status.count('**misses**')} miss, {status.count(TWIN_OFF)} have the twin off "
          f"mpmath; {a.output / 'stress.md'}", file=sys.stderr)
    return 1 if "**misses**" in status or TWIN_OFF in status else 0


def _without_cluster(args) -> list[str]:
    """The command line less where it ran (``--workers``, ``--scheduler``): the outputs are the
    same wherever the cells ran, byte for byte, their header included."""
    out, skip = [], False
    for a in map(str, args):
        if skip:
            skip = False
        elif a in ("--workers", "--scheduler"):
            skip = True
        elif not a.startswith(("--workers=", "--scheduler=")):
            out.append(a)
    return out


def write_outputs(folder: Path, rows, renderer_name: str, resolution: int, command: str) -> None:
    """results.json, results.csv and stress.md into ``folder``."""
    atomic_write(folder / "results.json", json.dumps(rows, indent=1).encode())
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=list(dict.fromkeys(k for r in rows for k in r)), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(folder / "results.csv", out.getvalue().encode())
    atomic_write(folder / "stress.md", markdown(rows, renderer_name, resolution, command).encode())


if __name__ == "__main__":
    sys.exit(main())
