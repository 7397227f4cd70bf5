"""``gpuobjects compare``'s outputs: results.csv, results.json, summary.md and
the plots, each written to a temporary name in the output folder and
renamed when complete."""

from __future__ import annotations

import csv
import io
import json
import math
import shlex
import sys
from pathlib import Path

from ..outputs import atomic_write, write_figure
from .sweep import COLUMNS


def csv_bytes(rows, columns=COLUMNS) -> bytes:
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r.get(k, "") for k in columns})
    return out.getvalue().encode()


def _fmt(v, spec):
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def invocation() -> str:
    """The command line running now as a reader would type it (``gpuobjects
    compare ...``), or "" when the sweep was not started from the command line."""
    args = sys.argv[1:]
    return shlex.join(["gpuobjects", *args]) if args[:1] == ["compare"] else ""


def summary(rows, header: str, target=None, command: str | None = None) -> str:
    """summary.md: headed by the command that wrote it (``command``, by default
    :func:`invocation`), then ``header`` (scene, size, GL_RENDERER, date)."""
    command = invocation() if command is None else command
    out = io.StringIO()
    out.write("# gpuobjects compare\n\n")
    if command:
        out.write(f"Written by `{command}`. ")
    out.write(f"{header}\n\n")
    out.write("At zoom 1, each object's procedural path and every mesh level: silhouette error (px, max / "
              "mean), coverage error (|alpha - true area coverage| on silhouette pixels, mean / max, at the "
              "camera's samples per pixel), max relative depth error, max normal error, colour RMSE, geometric error relative to the "
              "object's bounding radius, GPU memory, vertices and fragments per frame, frame time, the frame "
              "time relative to the procedural path, and the same mesh through pyrender's OffscreenRenderer "
              "(draw and read-back).\n\n")
    out.write("| object | path | level | triangles | silhouette px (max / mean) | coverage (mean / max) | depth rel. | "
              "normal deg | colour RMSE | geom. rel. | memory B | vertices | fragments | frame ms | × procedural | "
              "pyrender ms |\n")
    out.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for obj in dict.fromkeys(r["object"] for r in rows):
        here = [r for r in rows if r["object"] == obj and r["zoom"] == 1.0]
        proc = next(r for r in here if r["path"] == "procedural")
        for r in here:
            out.write(f"| {obj} | {r['path']} | {r['level']} | {r['triangles']} | "
                      f"{r['silhouette_err_px']:.2f} / {r['silhouette_err_px_mean']:.2f} | "
                      f"{r['coverage_err_mean']:.3f} / {r['coverage_err_max']:.2f} | "
                      f"{r['depth_err_rel_max']:.1e} | {r['normal_err_deg_max']:.2f} | {r['color_rmse']:.4f} | "
                      f"{r['geom_err_rel']:.1e} | {r['memory_bytes']} | {r['vertices']} | {r['fragments']} | "
                      f"{r['frame_ms']:.2f} | {r['frame_ms'] / proc['frame_ms']:.2f} | "
                      f"{_fmt(r.get('pyrender_ms'), '.2f')} |\n")
    zooms = sorted({r["zoom"] for r in rows})
    out.write("\nSilhouette error (px, max) against zoom into a silhouette point:\n\n")
    out.write("| object | path | level | triangles | " + " | ".join(f"{z:g}x" for z in zooms) + " |\n")
    out.write("|---|---|---|---|" + "---|" * len(zooms) + "\n")
    for obj in dict.fromkeys(r["object"] for r in rows):
        levels = dict.fromkeys((r["path"], r["level"], r["triangles"]) for r in rows if r["object"] == obj)
        for path, level, tris in levels:
            errs = {r["zoom"]: r["silhouette_err_px"] for r in rows
                    if r["object"] == obj and r["level"] == level and r["path"] == path}
            out.write(f"| {obj} | {path} | {level} | {tris} | "
                      + " | ".join(_fmt(errs.get(z), ".2f") for z in zooms) + " |\n")
    if target:
        out.write(f"\nCheapest mesh level meeting a silhouette error of {target[0]['target_px']:g} px "
                  "(`--target-error`), against the procedural path:\n\n")
        out.write("| object | zoom | level | triangles | memory B (mesh / procedural) | frame ms (mesh / procedural) |"
                  "\n|---|---|---|---|---|---|\n")
        for t in target:
            m, p = t["mesh"], t["procedural"]
            if m is None:
                out.write(f"| {t['object']} | {t['zoom']:g}x | none meets it | – | – / {p['memory_bytes']} | "
                          f"– / {p['frame_ms']:.2f} |\n")
            else:
                out.write(f"| {t['object']} | {t['zoom']:g}x | {m['level']} | {m['triangles']} | "
                          f"{m['memory_bytes']} / {p['memory_bytes']} | {m['frame_ms']:.2f} / {p['frame_ms']:.2f} |\n")
    return out.getvalue()


def log_axis_values(rows, key: str) -> list[float]:
    """The rows' ``key`` on a log axis: as measured, a value of 0 (the procedural path's
    memory) at 1. Frame times under a millisecond stay where they are (a floor of 1 for
    every key once put every procedural frame of the gallery at 1 ms)."""
    return [float(r[key]) if r[key] > 0 else 1.0 for r in rows]


def plots(rows, folder: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    objects = list(dict.fromkeys(r["object"] for r in rows))

    def save(fig, name):
        path = folder / name
        write_figure(path, fig, bbox_inches="tight")
        written.append(path)

    def floor(v):
        return max(v, 1e-3)

    for name, x_key, x_label in (("pareto_error_vs_time.png", "frame_ms", "frame time (ms)"),
                                 ("memory_vs_error.png", "memory_bytes",
                                  "GPU memory (bytes; the procedural path's 0 at 1)")):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for obj in objects:
            mesh = [r for r in rows if r["object"] == obj and r["zoom"] == 1.0 and r["path"] == "mesh"
                    and r["family"] == "subdivision"]
            proc = [r for r in rows if r["object"] == obj and r["zoom"] == 1.0 and r["path"] == "procedural"]
            line, = ax.plot(log_axis_values(mesh, x_key), [floor(r["silhouette_err_px"]) for r in mesh],
                            "o-", ms=3, label=f"{obj} (mesh levels)")
            ax.plot(log_axis_values(proc, x_key), [floor(r["silhouette_err_px"]) for r in proc], "*",
                    ms=12, color=line.get_color(), label=f"{obj} (procedural)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(x_label)
        ax.set_ylabel("silhouette error (px, max; 1e-3 = none)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        save(fig, name)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for obj in objects[:1] if len(objects) > 3 else objects:
        levels = dict.fromkeys((r["path"], r["level"]) for r in rows if r["object"] == obj
                               and r["family"] in ("", "subdivision"))
        for path, level in levels:
            here = sorted((r for r in rows if r["object"] == obj and r["level"] == level and r["path"] == path),
                          key=lambda r: r["zoom"])
            style = dict(marker="*", ms=10, lw=2) if path == "procedural" else dict(marker="o", ms=3)
            ax.plot([r["zoom"] for r in here], [floor(r["silhouette_err_px"]) for r in here],
                    label=f"{obj}: {level}", **style)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("zoom")
    ax.set_ylabel("silhouette error (px, max; 1e-3 = none)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    save(fig, "silhouette_error_vs_zoom.png")
    return written


def write_all(rows, folder, header: str, target=None, columns=COLUMNS) -> list[Path]:
    """Every output into ``folder``; ``columns``: the serial run's, or with a Dask run's after them."""
    folder = Path(folder)
    atomic_write(folder / "results.csv", csv_bytes(rows, columns))
    atomic_write(folder / "results.json", json.dumps(
        {"command": invocation(), "header": header, "rows": [{k: r.get(k) for k in columns} for r in rows],
         "target": [{"object": t["object"], "zoom": t["zoom"], "target_px": t["target_px"],
                     "level": None if t["mesh"] is None else t["mesh"]["level"],
                     "triangles": None if t["mesh"] is None else t["mesh"]["triangles"]} for t in target or []]},
        indent=1).encode())
    atomic_write(folder / "summary.md", summary(rows, header, target).encode())
    return [folder / "results.csv", folder / "results.json", folder / "summary.md", *plots(rows, folder)]
