"""Dask on loopback for the cluster tests: a scheduler and workers started as a user
starts them (``dask scheduler``, ``dask worker``) on 127.0.0.1, each process ended
by its own id; a small scene with a data file; the sweep's columns compared.

The scheduler is asked what it is doing through a ``distributed.Client`` of the
test's own (to kill a worker while it runs a cell)."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from gpuobjects.resources import scene_dir

TIMING = {"frame_ms", "gl_ms", "pyrender_ms"}
CLUSTER = {"host", "gl_renderer", "contended"}

SCENE = """
[camera]
eye = [0.0, 0.6, 5.0]
target = [0.0, 0.2, 0.0]
fov_y = 40.0
near = 0.1
far = 100.0
resolution = [32, 24]

[[material]]
name = "grey"
color = [0.7, 0.7, 0.72]
specular = 0.4
shininess = 40.0

[[object]]
type = "mesh"
name = "floor"
file = "meshes/box.obj"
material = "grey"
transform = [[3, 0, 0, 0], [0, 0.05, 0, -1.2], [0, 0, 3, 0], [0, 0, 0, 1]]

[[object]]
type = "circle"
name = "disc"
center = [-0.8, 0.2, 0.0]
radius = 0.6
normal = [0.2, 0.3, 1.0]
material = "grey"

[[object]]
type = "box"
name = "cube"
center = [0.9, 0.2, 0.0]
half_extents = [0.35, 0.4, 0.3]
rotation = [0.3, 1.0, 0.2, 35.0]
material = "grey"
"""
"""Two GPU Objects (so that two workers each get one; kinds whose levels are quick to build) and a
mesh read from a file beside the scene, which compare leaves out but every worker must parse:
the file travels in the bundle."""


def write_scene(folder: Path) -> Path:
    """The scene above in ``folder``, its mesh in ``folder/meshes/``."""
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    shutil.copy(scene_dir() / "meshes" / "box.obj", folder / "meshes" / "box.obj")
    path = folder / "two_objects.toml"
    path.write_text(SCENE)
    return path


COMPARE_ARGS = ("--zooms", "1,100", "--frames", "1", "--max-triangles", "300", "--no-decimation", "--samples", "4")
"""A sweep of the scene that takes seconds: 2 objects x (procedural + 3 or 4 levels) x 2 zooms; 4 samples
a pixel, which only the command line's camera has (the workers must be sent it, not the scene's)."""


def rows(path) -> tuple[list[str], list[dict]]:
    """(header, rows) of a results.csv."""
    with open(path) as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames), list(reader)


def untimed(table) -> list[dict]:
    """Every column but the timing ones and those a cluster run adds."""
    return [{k: v for k, v in r.items() if k not in TIMING | CLUSTER} for r in table]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask(*args) -> list[str]:
    """``dask ARGS`` through this interpreter (the ``dask`` command of its environment)."""
    return [sys.executable, "-m", "dask", *args]


class LoopbackCluster:
    """``dask scheduler`` and ``workers`` x ``dask worker --nthreads 1 --no-nanny`` on
    127.0.0.1, logs in ``folder``; ``with LoopbackCluster(folder) as c: c.address``."""

    def __init__(self, folder: Path, workers: int = 2):
        self.folder, self.n = Path(folder), workers
        self.address = f"tcp://127.0.0.1:{free_port()}"
        self.procs: list[subprocess.Popen] = []
        self.client = None

    def _start(self, name, args):
        log = open(self.folder / f"{name}.log", "w")
        proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, cwd=self.folder,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
        log.close()
        self.procs.append(proc)
        return proc

    def __enter__(self) -> "LoopbackCluster":
        from distributed import Client

        port = self.address.rsplit(":", 1)[1]
        self._start("scheduler", _dask("scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"))
        for i in range(self.n):
            self._start(f"worker{i}", _dask("worker", self.address, "--nthreads", "1", "--no-nanny", "--host",
                                            "127.0.0.1", "--no-dashboard", "--memory-limit", "0", "--name", f"w{i}"))
        try:
            self.client = Client(self.address, timeout="60s")
            self.client.wait_for_workers(self.n, timeout=120)
        except BaseException:
            self.__exit__()
            raise
        return self

    def worker_pids(self) -> dict[str, int]:
        """{address: pid} of the workers connected now."""
        return self.client.run(os.getpid)

    def running_cell(self) -> str | None:
        """The address of a worker running a compare cell now, if any."""
        for worker, keys in self.client.processing().items():
            if any(str(k).startswith("compare-cell") for k in keys):
                return worker
        return None

    def kill_worker(self, address: str) -> int:
        pid = self.worker_pids()[address]
        os.kill(pid, signal.SIGKILL)
        return pid

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.terminate()
        deadline = time.monotonic() + 20
        for proc in self.procs:
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


__all__ = ["COMPARE_ARGS", "LoopbackCluster", "free_port", "rows", "untimed", "write_scene"]
