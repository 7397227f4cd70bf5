"""The three sweeps on a Dask :class:`~.cluster.Session`: ``compare``, ``zoom`` and
the stress matrix, each as tasks of its cells, gathered as they complete and put
back in the serial run's order (the tasks: :mod:`.cluster_worker`).

Locality: a cell goes to the worker that holds what it needs (``compare``: the
worker that built its object's sweep; ``zoom``: one worker per zoom factor; the
stress matrix: one worker per kind, whose programs it has compiled), and may
run elsewhere when that worker is busy or gone. Docs: docs/cluster.md.
"""

from __future__ import annotations

import uuid
from collections import Counter, defaultdict

from .cluster import contended, note, value
from .cluster_worker import CompareJob, StressJob, ZoomJob, code_digest
from .sweep import TIMING as TIMED
from . import cluster_worker as tasks

CLUSTER_COLUMNS = ("host", "gl_renderer", "contended")
"""Columns a Dask run adds after the serial run's: where a row's timing columns were
measured, and whether another worker was busy on that host meanwhile."""
COSTS = ("memory_bytes", "upload_bytes", "vertices", "fragments")
RETIME_ROUNDS = 3


def _token() -> str:
    return uuid.uuid4().hex[:12]


# -- compare ----------------------------------------------------------------------------
def compare(session, bundle, scene, settings, sphere_path: str, progress, exclusive: bool = False):
    """The sweep's rows in the serial order, each with :data:`CLUSTER_COLUMNS`; and a
    sentence for the summary's header (where it ran, what was contended). ``scene`` is seen
    by the command line's camera; the workers are sent that camera with the bundle."""
    job = CompareJob(_token(), code_digest(), settings, sphere_path, scene.camera)
    objects = [i for i, o in enumerate(scene.objects) if o.MESH_LEVELS]
    pyrender = settings.pyrender and not scene.camera.orthographic
    scene_f = session.share(bundle)
    cells, records, plans = _compare_cells(session, job, scene_f, objects, pyrender, progress)
    if exclusive:
        _retime(session, job, scene_f, plans, cells, records, progress)
    session.forget(job.token)
    marks = contended([c["timings"] for c in cells.values()], records)
    rows = []                           # cells are in the serial order: (object, zoom, procedural then levels)
    for c, mark in zip(cells.values(), marks):
        record = c["timings"][0][0]     # where frame_ms and gl_ms were measured
        rows.append({**c["row"], "host": record.host, "gl_renderer": record.gl_renderer, "contended": mark})
    return rows, _about(rows, exclusive)


def _compare_cells(session, job, scene_f, objects, pyrender: bool, progress):
    """Every cell's row and timings, {(object position, zoom, level + 1): cell}, sorted; every
    task's record; each object's plan (a future: its point and levels, on the worker that built them).

    An object's plan builds its levels on some worker; its cells then go to that worker, and so
    do the tasks that make what they share (a zoom's reference frame, a level's geometric error)
    and the pyrender timing of its levels (one task, as in the serial sweep). A task that runs
    elsewhere (its worker busy or gone) is sent the plan's levels and what its cell shares,
    none of it made again."""
    gather = session.gather()
    plans = {}
    for pos, index in enumerate(objects):
        plans[index] = session.submit(tasks.compare_plan, job, scene_f, index, key=f"compare-plan-{job.token}-{index}")
        gather.add(session.submit(tasks.compare_levels, job, plans[index], key=f"compare-levels-{job.token}-{index}"),
                   ("levels", pos, index))
    cells, records, pyrender_ms, given_records = {}, [], {}, set()
    for tag, result in gather:
        records.append(result.record)
        kind, pos, index = tag[:3]
        if kind == "levels":
            levels, plan_record = result.value
            records.append(plan_record)
            worker, plan = result.record.worker, plans[index]
            todo = [(z, level) for z in range(len(job.settings.zooms)) for level in range(-1, len(levels))]
            progress.add(len(todo))
            if pyrender:
                gather.add(session.submit(tasks.compare_pyrender, job, scene_f, plan, index,
                                          key=f"compare-pyrender-{job.token}-{index}", worker=worker),
                           ("pyrender", pos, index))
            # what the cells share, each made once: a zoom's reference frame, a level's geometric error
            refs = {z: session.submit(tasks.compare_reference, job, scene_f, plan, index, z,
                                      key=f"compare-reference-{job.token}-{index}-{z}", worker=worker)
                    for z in range(len(job.settings.zooms))}
            geometry = {level: session.submit(tasks.compare_geometry, job, scene_f, plan, index, level,
                                              key=f"compare-geometry-{job.token}-{index}-{level}", worker=worker)
                        for level in range(len(levels))}
            for z, level in todo:
                gather.add(session.submit(tasks.compare_cell, job, scene_f, plan, refs[z], geometry.get(level), index,
                                          z, level, key=f"compare-cell-{job.token}-{index}-{z}-{level}",
                                          worker=worker), ("cell", pos, index, z, level))
        elif kind == "pyrender":
            ms, window = result.value
            pyrender_ms[pos] = (ms, [(result.record, window)] if window else [])
        else:
            z, level = tag[3:]
            row, windows, given = result.value
            given_records.update(given)
            cells[(pos, z, level + 1)] = dict(index=index, z=z, level=level, row=row,
                                              timings=[(result.record, w) for w in windows])
            progress.update()
    for (pos, z, slot), c in cells.items():
        if pyrender and z == 0 and slot > 0:          # a mesh row at the first zoom
            ms, timings = pyrender_ms[pos]
            c["row"] = {**c["row"], "pyrender_ms": ms.get(c["row"]["level"])}
            c["timings"] = c["timings"] + timings
    return dict(sorted(cells.items())), records + sorted(given_records, key=lambda r: r.start), plans


def _retime(session, job, scene_f, plans, cells, records, progress):
    """Time every cell again, one task at a time on each host; then, for up to
    :data:`RETIME_ROUNDS` - 1 more rounds, those still contended (a task moved onto a
    busy host when its worker died)."""
    todo = list(cells)
    for _ in range(RETIME_ROUNDS):
        progress.add(len(todo))
        _retime_round(session, job, scene_f, plans, cells, todo, records, progress)
        marks = contended([cells[k]["timings"] for k in cells], records)
        todo = [k for k, mark in zip(cells, marks) if mark]
        if not todo:
            return
    note(f"{len(todo)} rows' timings stayed contended after {RETIME_ROUNDS} rounds of re-timing "
         "(marked in the 'contended' column)")


def _retime_round(session, job, scene_f, plans, cells, todo, records, progress):
    live = session.workers()
    by_object = defaultdict(list)
    for key in todo:
        by_object[cells[key]["index"]].append(key)
    queues = defaultdict(list)
    for n, (index, keys) in enumerate(sorted(by_object.items())):
        # where its sweep was built: the worker that ran most of its cells, if still there
        owner = Counter(cells[k]["timings"][0][0].worker for k in keys).most_common(1)[0][0]
        if owner not in live:
            host = cells[keys[0]]["timings"][0][0].host
            same = [w for w, h in live.items() if h == host] or sorted(live) or [None]   # none: whoever joins
            owner = same[n % len(same)]
        queues[live.get(owner)].append((owner, index, keys))
    gather = session.gather()

    def start(host):
        owner, index, keys = queues[host].pop(0)
        which = [(cells[k]["z"], cells[k]["level"]) for k in keys]
        gather.add(session.submit(tasks.compare_retime, job, scene_f, plans[index], index, which,
                                  key=f"compare-retime-{job.token}-{index}-{_token()}", worker=owner), (host, keys))

    for host in list(queues):
        start(host)
    warned = False
    for (host, keys), result in gather:
        records.append(result.record)
        for key in keys:
            c = cells[key]
            cost, windows = result.value[(c["z"], c["level"])]
            if not warned and any(cost[k] != c["row"][k] for k in COSTS):
                note("a cell's cost columns differ between the sweep and its re-timing (the sweep's are kept)")
                warned = True
            c["row"] = {**c["row"], **{k: cost[k] for k in TIMED if k in cost}}
            c["timings"] = [(result.record, w) for w in windows]
        progress.update(len(keys))
        if queues[host]:
            start(host)


def _about(rows, exclusive: bool) -> str:
    hosts = sorted({r["host"] for r in rows})
    renderers = sorted({r["gl_renderer"] for r in rows})
    busy = sum(bool(r["contended"]) for r in rows)
    timing = "measured again one cell at a time per host (--exclusive-timing)" if exclusive else \
        "measured during the sweep"
    return (f"Run on Dask ({len(hosts)} host(s): {', '.join(hosts)}; GL_RENDERER: {' / '.join(renderers)}); "
            f"timings {timing}, {busy} of {len(rows)} rows contended (another worker busy on the host meanwhile).")


# -- zoom -----------------------------------------------------------------------------------
def zoom(session, bundle, camera, settings, sphere_path: str, progress):
    """(rows, contact-sheet images by zoom, animation frames) of the zoom demo seen by ``camera``
    (the command line's), in the serial order."""
    job = ZoomJob(_token(), code_digest(), settings, camera, sphere_path)
    scene_f = session.share(bundle)
    base_f = session.submit(tasks.zoom_base, job, scene_f, key=f"zoom-base-{job.token}")
    paths = value(base_f.result())[3]
    workers = list(session.workers())
    gather = session.gather()
    cells = [(z, k) for z in range(len(settings.zooms)) for k in range(len(paths))]
    progress.add(len(cells) + settings.animation_frames)
    for z, k in cells:                  # locality: a zoom's paths share the twin's coverage at that zoom
        gather.add(session.submit(tasks.zoom_cell, job, scene_f, base_f, z, k, key=f"zoom-cell-{job.token}-{z}-{k}",
                                  worker=workers[z % len(workers)]), ("cell", z, k))
    for a in range(settings.animation_frames):
        gather.add(session.submit(tasks.zoom_frame, job, scene_f, base_f, a, key=f"zoom-frame-{job.token}-{a}",
                                  worker=workers[a % len(workers)]), ("frame", a))
    done, frames = {}, {}
    for tag, result in gather:
        if tag[0] == "cell":
            done[tag[1:]] = result.value
        else:
            frames[tag[1]] = result.value
        progress.update()
    session.forget(job.token)
    rows, sheet = [], []
    for z, zoom_factor in enumerate(settings.zooms):
        images = []
        for k in range(len(paths)):
            row, image = done[(z, k)]
            rows.append(row)
            images.append(image)
        sheet.append((zoom_factor, images))
    return rows, sheet, [frames[a] for a in range(settings.animation_frames)]


# -- the stress matrix ----------------------------------------------------------------------
def stress(session, kinds, extremes, resolution: int, progress):
    """(rows in the serial order, the workers' GL_RENDERER strings)."""
    job = StressJob(_token(), code_digest(), resolution)
    workers = list(session.workers())
    gather = session.gather()
    for i, kind in enumerate(kinds):
        for j, extreme in enumerate(extremes):
            gather.add(session.submit(tasks.stress_cell, job, kind, extreme, key=f"stress-{job.token}-{i}-{j}",
                                      worker=workers[i % len(workers)]), (i, j))
    done, renderers = {}, set()
    for key, result in gather:
        done[key] = result.value
        renderers.add(result.record.gl_renderer)
        progress.update()
    return [done[k] for k in sorted(done)], sorted(renderers)


__all__ = ["CLUSTER_COLUMNS", "compare", "stress", "zoom"]
