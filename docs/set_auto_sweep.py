"""`auto`'s choice of path for cylinder and ellipsoid sets against the faster of the two, over
members per pixel and overdraw.

    python docs/set_auto_sweep.py       # writes docs/tables/set_auto_sweep.md

Each point is a set filling the cube [-1, 1]^3 at random (seeded) as in docs/sets_table.py,
seen by its camera at 512 x 512 or larger, with as many members as give the frame the named
members per pixel of the set's screen rectangle and the members' size scaled to vary the
estimated overdraw. The quads, the splat path and `auto` draw it in one process, in turn, two
rounds of two frames after a warm-up (the second round's order reversed); each time is the
median of its frames, the wall clock around draw + glFinish. "needed" is the members per pixel
`auto` asked for the splat path (m + k times the estimated overdraw, the kind's
`SPLAT_DENSITY`); sets below the kind's `SPLAT_MIN` stay on the quads unestimated. The last
column is auto's time over the faster path's. Compare numbers only within one run.
"""

from __future__ import annotations

import dataclasses
import io
import sys

import numpy as np

import measured
from sets_table import CAMERA, make
from gpuobjects import Renderer
from gpuobjects.scene import Scene

# (kind, resolution, members per pixel, size scales)
POINTS = (("ellipsoids", 512, (0.008, 0.016, 0.03, 0.06), (0.5, 2.0, 10.0)),
          ("ellipsoids", 2048, (0.001, 0.004, 0.008, 0.016, 0.03), (1.0, 3.0)),
          ("cylinders", 512, (0.03, 0.06, 0.12, 0.25), (1.0, 3.0)),
          ("cylinders", 1024, (0.03, 0.06, 0.12), (1.0, 3.0)))


def point(renderers, kind: str, res: int, mpp: float, scale: float) -> dict:
    cam = dataclasses.replace(CAMERA, resolution=(res, res))
    n = int(mpp * res * res)
    # the same members per pixel at every resolution: sizes in pixels shrink with the frame's
    # members, so scale them back to the 512 frame's
    sc = Scene(cam, (make(kind, n, False, scale * (512 / res) ** (2.0 / 3.0)),))
    gpus = [(r, r.prepare(sc)) for r in renderers]
    try:
        times = [[] for _ in gpus]
        for k in range(2):
            for i in (range(len(gpus)) if k == 0 else reversed(range(len(gpus)))):
                r, g = gpus[i]
                times[i] += list(r.time_frames(g, cam, r.target(res, res), 2, warmup=1))
        p = gpus[2][1].passes[0]
        quads, splat, auto = (float(np.median(t)) for t in times)
        return dict(kind=kind, res=res, n=n, quads=quads, splat=splat, auto=auto, path=p.frame_path,
                    overdraw=p.last_overdraw, mpp=p.last_members_per_pixel, needed=p.last_members_needed)
    finally:
        for _, g in gpus:
            g.release()


def main() -> None:
    quads = Renderer(set_path="quads")
    renderers = (quads, Renderer(quads.ctx, set_path="splat"), Renderer(quads.ctx))
    rows = []
    for kind, res, mpps, scales in POINTS:
        for mpp in mpps:
            for scale in scales:
                r = point(renderers, kind, res, mpp, scale)
                rows.append(r)
                print(f"{kind} {res} {r['n']:,}: quads {r['quads']:.1f} splat {r['splat']:.1f} auto ({r['path']}) "
                      f"{r['auto']:.1f} ms", file=sys.stderr)
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    worst = max(r["auto"] / min(r["quads"], r["splat"]) for r in rows)
    out.write(f"auto / faster: at most {worst:.2f} over {len(rows)} points.\n\n")
    out.write("| kind | frame | members | members / px | est. overdraw | needed | quads ms | splat ms | auto | "
              "auto ms | auto / faster |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        est = (f"{r['mpp']:.4f} | {r['overdraw']:.3g} | {r['needed']:.4f}" if r["needed"] is not None
               else f"{r['n'] / r['res'] ** 2:.4f} (frame) | – | below SPLAT_MIN")
        out.write(f"| {r['kind']} | {r['res']} | {r['n']:,} | {est} | {r['quads']:.1f} | {r['splat']:.1f} | "
                  f"{r['path']} | {r['auto']:.1f} | {r['auto'] / min(r['quads'], r['splat']):.2f} |\n")
    measured.write("set_auto_sweep", "auto's path for cylinder and ellipsoid sets against the faster path",
                   quads.gl_renderer, out.getvalue(), timed=True)


if __name__ == "__main__":
    main()
