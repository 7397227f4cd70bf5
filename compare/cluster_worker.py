"""The worker side of the sweeps on Dask: the tasks, and what a worker keeps
between them (:mod:`gpuobjects.compare.cluster` submits them).

Every worker process keeps, for the sweep it is working on (keyed by the sweep's
token, the scene by its bundle's digest):

* one GL context and its renderer, made on the worker's own GL thread on first
  use (an EGL context is current on one thread: every task's GL work runs on
  that thread, whatever thread Dask runs the task on);
* the scene, rebuilt once from the bundle it was sent (:mod:`.bundle`);
* per object: its :class:`~gpuobjects.compare.sweep.ObjectSweep` (silhouette
  point, mesh levels as trimesh and as drawn, geometric errors, reference
  frames, pyrender timings), so no level is built twice on one worker; per zoom
  demo: its :class:`~gpuobjects.compare.zoom.ZoomDemo`.

A task returns :class:`Done` (its value and a :class:`TaskRecord`: host, worker,
GL_RENDERER and its wall-clock window, from which the client marks contended
timings) or :class:`Failed` for bad input, which is the user's to fix and is not
retried. Any other exception is a fault: Dask retries the task.
"""

from __future__ import annotations

import functools
import hashlib
import os
import signal
import socket
import threading
import time
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

LOCAL_ENV = "GPUOBJECTS_LOCAL_WORKER"
"""Set in the environment of the workers of a local cluster (``--workers N``)."""

KEEP_SWEEPS = 2
"""Sweeps whose state a worker keeps (a client that died cannot say it is done)."""


@dataclass(frozen=True)
class TaskRecord:
    host: str
    worker: str           # the worker's address: one process
    gl_renderer: str
    start: float          # time.time() around the task's work
    stop: float


@dataclass(frozen=True)
class Done:
    value: object
    record: TaskRecord


@dataclass(frozen=True)
class Failed:
    message: str          # an InputError's text


def dask_setup(worker):
    """Dask preload: a local cluster's workers ignore SIGINT, so that Ctrl-C in the
    terminal reaches the command alone, which shuts the cluster down itself."""
    if os.environ.get(LOCAL_ENV) and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


# -- the GL thread, the renderer --------------------------------------------------------------
_gl_thread: ThreadPoolExecutor | None = None
_renderers: dict[str, object] = {}
_state: OrderedDict[str, dict] = OrderedDict()
_scenes: OrderedDict[str, object] = OrderedDict()
_lock = threading.Lock()


def _on_gl_thread(fn, *args):
    global _gl_thread
    with _lock:
        if _gl_thread is None:
            _gl_thread = ThreadPoolExecutor(1, thread_name_prefix="gpuobjects-gl")
    return _gl_thread.submit(fn, *args).result()


def renderer(sphere_path: str = "auto"):
    """This process's renderer (call on the GL thread)."""
    if sphere_path not in _renderers:
        from ..gl.renderer import Renderer

        try:
            _renderers[sphere_path] = Renderer(sphere_path=sphere_path)
        except RuntimeError as exc:         # --sphere-path splat without GL 4.3
            raise InputError(f"{_worker_address()}: {exc}", key="--sphere-path") from None
    return _renderers[sphere_path]


_address: str | None = None


def _worker_address() -> str:
    """This worker's address (known once a task has run here; Dask tells it the task's thread)."""
    global _address
    if _address is None:
        try:
            from distributed import get_worker

            _address = get_worker().address
        except (ImportError, ValueError):
            return f"pid {os.getpid()}"
    return _address


SOURCES = ("gpuobjects", "gpuobjects.gl", "gpuobjects.primitives", "gpuobjects.compare")
"""The packages whose modules compute a sweep's numbers (with the shaders)."""


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """sha256 of the installed gpuobjects' sources: the modules of :data:`SOURCES` and the
    GLSL, by module and chunk name (the same from a wheel or a checkout). Workers whose
    digest differs from the submitter's are refused."""
    from importlib import import_module

    from ..resources import shader_dir

    files = []
    for name in SOURCES:
        root = Path(import_module(name).__file__).parent
        files += [(f"{name}.{path.stem}", path) for path in sorted(root.glob("*.py"))]
    root = shader_dir()
    files += [(f"shaders/{path.relative_to(root).as_posix()}", path) for path in sorted(root.rglob("*"))
              if path.suffix in (".glsl", ".vert", ".frag", ".comp")]
    h = hashlib.sha256()
    for name, path in files:
        h.update(name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def task(fn):
    """A task: ``fn(*args)`` on the GL thread, timed, after checking the job's code
    digest; bad input comes back as :class:`Failed` (not retried)."""
    @functools.wraps(fn)
    def run(job, *args):
        start = time.time()
        _worker_address()               # learnt here, in the task's own thread, for the GL thread
        try:
            if job.code != code_digest():
                raise InputError(f"worker {_worker_address()} on {socket.gethostname()} runs other gpuobjects "
                                 f"sources (digest {code_digest()}) than the submitting machine ({job.code}): "
                                 "install the same version on every worker")
            value, name = _on_gl_thread(fn, job, *args)
        except InputError as exc:
            return Failed(str(exc))
        return Done(value, TaskRecord(socket.gethostname(), _worker_address(), name, start, time.time()))
    return run


def _sweep_state(job) -> dict:
    with _lock:
        if job.token not in _state:
            _state[job.token] = {}
            while len(_state) > KEEP_SWEEPS:
                _state.popitem(last=False)
        _state.move_to_end(job.token)
        return _state[job.token]


def _scene(bundle):
    if bundle.digest not in _scenes:
        _scenes[bundle.digest] = bundle.load()
        while len(_scenes) > KEEP_SWEEPS:
            _scenes.popitem(last=False)
    return _scenes[bundle.digest]


def given(value):
    """``value`` itself: the task that makes the scene for the others (``Session.share``)."""
    return value


def forget(token: str) -> None:
    """Drop what this worker keeps for a sweep (the client calls it when done)."""
    with _lock:
        _state.pop(token, None)


def alive(dask_worker=None) -> tuple[str, str]:
    """(host, address) of this worker (``client.run`` passes ``dask_worker``)."""
    return socket.gethostname(), dask_worker.address if dask_worker is not None else _worker_address()


# -- compare ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class CompareJob:
    token: str
    code: str
    settings: object      # compare.sweep.Settings
    sphere_path: str
    camera: object        # the camera as the command line made it (resolution, samples)


def _object_sweep(bundle, job: CompareJob, index: int, plan=None):
    """Object ``index``'s sweep on this worker: built here (the plan), or made from the
    plan's parts (its point and levels, built once by whichever worker ran the plan)."""
    from .sweep import ObjectSweep

    state = _sweep_state(job)
    if "scene" not in state:
        scene = _scene(bundle).with_camera(job.camera)
        renderer(job.sphere_path).check_limits(scene, job.camera)
        state["scene"], state["objects"] = scene, {}
    objects = state["objects"]
    if index not in objects:
        scene = state["scene"]
        point, levels = (None, None) if plan is None else plan.value
        objects[index] = ObjectSweep(scene, scene.objects[index], job.settings, levels=levels, keep=2, point=point,
                                     renderer=renderer(job.sphere_path))
    return objects[index]


def _gl_name(job) -> str:
    return renderer(job.sphere_path).gl_renderer


@task
def compare_plan(job: CompareJob, bundle, index: int):
    """Object ``index``'s silhouette point and mesh levels, built here once for every worker
    (kept, with the object's sweep, on this one)."""
    return _object_sweep(bundle, job, index).parts(), renderer(job.sphere_path).gl_renderer


@task
def compare_levels(job: CompareJob, plan):
    """([(family, name, triangles)] of a plan's levels, the plan's record): small, for the
    client; it runs where the plan is."""
    levels = [(fam, name, len(mesh.faces)) for fam, name, mesh in plan.value[1]]
    return (levels, plan.record), renderer(job.sphere_path).gl_renderer


@task
def compare_pyrender(job: CompareJob, bundle, plan, index: int):
    """Object ``index``'s levels through pyrender, all in one run as the serial sweep times
    them: ({level name: ms}, the run's wall-clock window)."""
    sweep = _object_sweep(bundle, job, index, plan)
    return (sweep.pyrender_ms(), sweep.pyrender_window), renderer(job.sphere_path).gl_renderer


@task
def compare_reference(job: CompareJob, bundle, plan, index: int, zoom: int):
    """The twin's frame of object ``index`` at zoom ``zoom``, for every cell at that zoom."""
    return _object_sweep(bundle, job, index, plan).reference(job.settings.zooms[zoom]), _gl_name(job)


@task
def compare_geometry(job: CompareJob, bundle, plan, index: int, level: int):
    """Level ``level``'s geometric error (max, mean), for its cells at every zoom."""
    return _object_sweep(bundle, job, index, plan).geometry(level), _gl_name(job)


@task
def compare_cell(job: CompareJob, bundle, plan, reference, geometry, index: int, zoom: int, level: int):
    """The row of one cell (``level`` -1: procedural, ``geometry`` None), given its zoom's
    reference frame and its level's geometric error (``pyrender_ms`` left to
    :func:`compare_pyrender`): (row, the wall-clock window of its timing, the records of
    the tasks it was given)."""
    sweep = _object_sweep(bundle, job, index, plan)
    z = job.settings.zooms[zoom]
    sweep.given(zoom=z, reference=reference.value, level=level,
                geometry=None if geometry is None else geometry.value)
    r = renderer(job.sphere_path)
    windows = []
    row = sweep.row(r, z, None if level < 0 else level, windows, pyrender=False)
    given = [reference.record] + ([] if geometry is None else [geometry.record])
    return (row, windows, given), r.gl_renderer


@task
def compare_retime(job: CompareJob, bundle, plan, index: int, cells):
    """The timing columns of ``cells`` [(zoom, level)] of one object measured again (the
    client runs one such task at a time on a host): {cell: (timing and cost columns, windows)}."""
    from .pyrender_timing import time_levels
    from .sweep import measure_frame

    sweep = _object_sweep(bundle, job, index, plan)
    r = renderer(job.sphere_path)
    settings = job.settings
    out = {}
    for zoom, level in cells:
        start = time.time()
        cost = measure_frame(r, *sweep.drawn(settings.zooms[zoom], None if level < 0 else level), settings)
        cost.pop("frame")
        out[(zoom, level)] = (cost, [(start, time.time())])
    timed = [level for zoom, level in cells if zoom == 0 and level >= 0]
    if timed and settings.pyrender and not sweep.camera.orthographic:
        start = time.time()
        ms = time_levels([(sweep.meshes[level][1], sweep.meshes[level][2]) for level in timed], sweep.camera,
                         frames=settings.frames)
        window = (start, time.time())
        for level in timed:
            cost, windows = out[(0, level)]
            out[(0, level)] = ({**cost, "pyrender_ms": ms.get(sweep.meshes[level][1])}, windows + [window])
    return out, r.gl_renderer


# -- zoom --------------------------------------------------------------------------------
@dataclass(frozen=True)
class ZoomJob:
    token: str
    code: str
    settings: object      # compare.zoom.ZoomSettings
    camera: object        # the camera as the command line made it (resolution, samples)
    sphere_path: str


def _zoom_demo(bundle, job: ZoomJob, base=None):
    from .zoom import ZoomDemo

    state = _sweep_state(job)
    if "demo" not in state:
        scene = _scene(bundle).with_camera(job.camera)
        r = renderer(job.sphere_path)
        r.check_limits(scene)
        point, _, levels, _ = (None, None, None, None) if base is None else base.value
        state["demo"] = ZoomDemo(scene, job.settings, point=point, levels=levels, keep=2, renderer=r)
    return state["demo"]


@task
def zoom_base(job: ZoomJob, bundle):
    """What every cell of the demo shares, made once: (the point zoomed into, the 1x texture,
    the mesh levels as drawn, the paths)."""
    demo = _zoom_demo(bundle, job)
    r = renderer(job.sphere_path)
    return (demo.point, demo.texture(r), demo.levels, demo.paths()), r.gl_renderer


@task
def zoom_cell(job: ZoomJob, bundle, base, zoom: int, k: int):
    demo = _zoom_demo(bundle, job, base)
    r = renderer(job.sphere_path)
    return demo.cell(r, job.settings.zooms[zoom], k, base.value[1]), r.gl_renderer


@task
def zoom_frame(job: ZoomJob, bundle, base, index: int):
    """Frame ``index`` of the animation."""
    demo = _zoom_demo(bundle, job, base)
    r = renderer(job.sphere_path)
    return demo.animation_frame(r, demo.animation_zooms()[index], base.value[1]), r.gl_renderer


# -- the stress matrix -------------------------------------------------------------------------
@dataclass(frozen=True)
class StressJob:
    token: str
    code: str
    resolution: int


@task
def stress_cell(job: StressJob, kind: str, extreme: str):
    from .stress_cells import cell
    from .stress_checks import measure

    r = renderer()
    return measure(r, cell(kind, extreme, job.resolution)), r.gl_renderer


__all__ = ["CompareJob", "Done", "Failed", "StressJob", "TaskRecord", "ZoomJob", "alive", "code_digest",
           "compare_cell", "compare_geometry", "compare_levels", "compare_plan", "compare_pyrender", "compare_reference",
           "compare_retime", "dask_setup",
           "forget", "given", "renderer", "stress_cell", "zoom_base", "zoom_cell", "zoom_frame"]
