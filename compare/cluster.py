"""The sweeps on Dask's distributed scheduler (``--workers N``, ``--scheduler ADDRESS``).

A :class:`Session` is a ``distributed.Client`` on a local cluster of N worker
processes (one thread each, on 127.0.0.1) or on an existing scheduler; the
sweeps' cells go to it as tasks (:mod:`.cluster_sweeps`, the tasks themselves:
:mod:`.cluster_worker`). This module alone imports Dask, and only once a flag
asks for it: the serial commands never load it.

Faults: a task whose worker dies runs again on another (Dask reschedules it;
an exception is retried :data:`RETRIES` times); a scheduler that cannot be
reached is bad input (exit 2, naming the address); Ctrl-C closes the client
and the local cluster on the way out. Docs: docs/cluster.md.
"""

from __future__ import annotations

import logging
import signal
import sys
import threading
import uuid
import warnings
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from ..errors import GpuObjectsError, InputError
from .cluster_worker import LOCAL_ENV, Failed

RETRIES = 2
"""Times a task that raised is run again before the sweep fails (a worker's death is not a
failure of its tasks: they are rescheduled, up to Dask's ``allowed-failures``)."""

EXTRA = "pip install 'gpuobjects[cluster]'"
QUIET = ("distributed", "distributed.client")
"""The loggers of this process's scheduler and client, silenced while a session is open."""


@dataclass(frozen=True)
class ClusterSpec:
    """Where a sweep runs: a local cluster of ``workers`` processes, or ``scheduler``."""

    workers: int | None = None
    scheduler: str | None = None

    @classmethod
    def from_options(cls, workers=None, scheduler=None) -> "ClusterSpec | None":
        """The spec of ``--workers`` / ``--scheduler``; None (the serial run) without either."""
        if workers is None and scheduler is None:
            return None
        if workers is not None and scheduler is not None:
            raise InputError("--workers and --scheduler exclude each other: --workers N starts a local cluster, "
                             "--scheduler ADDRESS uses a running one")
        if workers is not None and workers < 1:
            raise InputError(f"--workers must be >= 1, got {workers}")
        if scheduler is not None and not scheduler.strip():
            raise InputError("--scheduler must be an address, e.g. tcp://10.0.0.5:8786")
        return cls(workers, scheduler)


class Session:
    """A Dask client for one sweep (a context manager): ``with Session(spec) as s: ...``."""

    def __init__(self, spec: ClusterSpec):
        self.spec = spec
        self.cluster = None
        self.client = None
        self.interrupts = Interrupts()

    def __enter__(self) -> "Session":
        try:
            import dask
            import distributed
        except ImportError:
            raise InputError(f"--workers and --scheduler need Dask's distributed scheduler: {EXTRA}") from None
        self.interrupts.install()       # removed by __exit__, which every way out of here runs
        # this process's scheduler and client log nothing: what they say as a cluster closes (a
        # comm closed while the scheduler still writes to it, most under load and on Ctrl-C) is
        # noise with a traceback, and a task's failure reaches the command as its exception
        self._levels = {name: logging.getLogger(name).level for name in QUIET}
        for name in QUIET:
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
        try:
            if self.spec.workers is not None:
                # logs: only the critical; a local worker's errors as the cluster closes (its scheduler
                # gone first) are noise, and a task's failure reaches the command as its exception
                self.cluster = distributed.LocalCluster(
                    n_workers=self.spec.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                    dashboard_address=None, memory_limit=0, silence_logs=logging.CRITICAL,
                    # the scheduler serves its HTTP routes (health, metrics) even with no dashboard,
                    # by default on port 8787: beside a Dask dashboard already running it warned
                    # "Port 8787 is already in use" as the sweep's first line; any free port instead
                    scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                    preload=["gpuobjects.compare.cluster_worker"], env={LOCAL_ENV: "1"})
                self.client = distributed.Client(self.cluster)
            else:
                self._connect(dask, distributed)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _connect(self, dask, distributed) -> None:
        address = self.spec.scheduler
        timeout = dask.config.get("distributed.comm.timeouts.connect")
        try:
            self.client = distributed.Client(address, timeout=timeout)
        except (OSError, ValueError) as exc:
            raise InputError(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})") from None
        try:
            self.client.wait_for_workers(1, timeout=timeout)
        except (TimeoutError, OSError):
            raise InputError(f"--scheduler {address}: the scheduler has no worker (none joined within "
                             f"{timeout}); start one: dask worker {address} --nthreads 1") from None

    def __exit__(self, *exc) -> None:
        try:
            if self.client is not None:
                self.client.close()
                self.client = None
            if self.cluster is not None:
                self.cluster.close()
                self.cluster = None
        finally:
            for name, level in getattr(self, "_levels", {}).items():
                logging.getLogger(name).setLevel(level)
            self.interrupts.remove()
        if exc and exc[0] is None:
            self.interrupts.check()     # one that a finalizer swallowed after the last result

    # -- what runs where ------------------------------------------------------------------
    def workers(self) -> dict[str, str]:
        """{address: host name} of the workers now connected, by address (each is asked)."""
        from .cluster_worker import alive

        return {addr: host for addr, (host, _) in sorted(self.client.run(alive, on_error="ignore").items())}

    def describe(self) -> str:
        workers = self.workers()
        where = "a local cluster" if self.cluster is not None else f"the scheduler at {self.spec.scheduler}"
        return f"{len(workers)} Dask workers on {len(set(workers.values()))} host(s), {where}"

    def share(self, data):
        """``data`` for the tasks: a future they take, made by a task that holds it, so that the
        scheduler makes it again where every worker that held it has died. (A scattered value
        cannot be made again, and Dask's active memory manager keeps only as many copies of one
        as waiting tasks need, often one: a worker's death then cancelled every task after it.)
        Each worker fetches it once, from one that has it."""
        from .cluster_worker import given

        with warnings.catch_warnings():     # the scene's bytes are meant to be in the graph: its one spare copy
            warnings.filterwarnings("ignore", message="Sending large graph")
            return self.client.submit(given, data, key=f"scene-{uuid.uuid4().hex[:12]}", pure=False)

    def submit(self, fn, *args, key: str, worker: str | None = None):
        """A task; ``worker`` is where it should run (its locality), not where it must: if that
        worker is busy or gone, another takes it."""
        return self.client.submit(fn, *args, key=key, workers=None if worker is None else [worker],
                                  allow_other_workers=worker is not None, retries=RETRIES, pure=False)

    def gather(self) -> "Gather":
        return Gather(self.interrupts)

    def forget(self, token: str) -> None:
        """Workers drop what they kept for the sweep ``token`` (after a sweep that failed or was
        interrupted they keep it until :data:`~.cluster_worker.KEEP_SWEEPS` later sweeps)."""
        from .cluster_worker import forget

        self.client.run(forget, token, on_error="ignore")


class Gather:
    """Tasks' results as they complete, each with the tag it was added with; more tasks
    may be added while iterating. A :class:`~.cluster_worker.Failed` result raises its
    :class:`InputError`; a task that failed for good raises its exception; one the scheduler
    cancelled (a client that lost the scheduler, say) a :class:`GpuObjectsError` naming it."""

    def __init__(self, interrupts: "Interrupts | None" = None):
        from distributed import as_completed

        self._done = as_completed(with_results=True)
        self._tags = {}
        self._interrupts = interrupts or Interrupts()

    def add(self, future, tag) -> None:
        self._tags[future.key] = tag
        self._done.add(future)

    def __iter__(self):
        from concurrent.futures import CancelledError      # what distributed's derive from

        for future, result in self._done:
            self._interrupts.check()
            tag = self._tags.pop(future.key)
            if isinstance(result, Failed):
                raise InputError(result.message)
            if isinstance(result, CancelledError):       # as_completed gives a cancelled task's, not raises it
                raise GpuObjectsError(f"the Dask scheduler cancelled task {future.key} "
                                      f"({getattr(result, 'reason', 'no reason given')}): the sweep cannot finish")
            yield tag, result


class Interrupts:
    """Ctrl-C during a sweep, never lost. An exception raised in a finalizer is printed and
    dropped ("Exception ignored in", with a traceback), and a Dask future's ``__del__`` runs on the
    main thread as results come in: a Ctrl-C that landed there was lost and the sweep ran on (seen
    once in the suite). SIGINT is counted, and raises KeyboardInterrupt as Python's own handler
    does except inside a ``__del__``; :meth:`check`, after each result and as the session closes,
    raises the one held back."""

    def __init__(self):
        self.count = 0
        self._previous = None

    def install(self) -> None:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)

    def remove(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None

    def _handler(self, signum, frame):
        self.count += 1
        while frame is not None:
            if frame.f_code.co_name == "__del__":
                return                      # a finalizer would drop it: raised at the next result
            frame = frame.f_back
        raise KeyboardInterrupt

    def check(self) -> None:
        if self.count:
            raise KeyboardInterrupt


def value(result):
    """A task's value (raising a :class:`~.cluster_worker.Failed` one's InputError)."""
    if isinstance(result, Failed):
        raise InputError(result.message)
    return result.value


# -- contended timings --------------------------------------------------------------------
def contended(timed, records) -> list[bool]:
    """For each entry of ``timed`` (a row's timings: [(the TaskRecord of the task it ran in,
    its wall-clock (start, stop))]): whether a task of another worker on the same host ran
    during one of them. ``records``: every task of the sweep."""
    by_host = defaultdict(list)
    for r in records:
        by_host[r.host].append(r)
    arrays = {host: (np.array([r.start for r in rs]), np.array([r.stop for r in rs]), np.array([r.worker for r in rs]))
              for host, rs in by_host.items()}
    out = []
    for timings in timed:
        busy = False
        for record, (a, b) in timings:
            starts, stops, workers = arrays.get(record.host, (np.zeros(0), np.zeros(0), np.zeros(0, dtype=str)))
            if np.any((workers != record.worker) & (starts < b) & (stops > a)):
                busy = True
                break
        out.append(busy)
    return out


class Progress:
    """A tqdm bar over cells whose total grows as the sweep learns its cells."""

    def __init__(self, bar):
        self.bar = bar

    def add(self, cells: int) -> None:
        self.bar.total = (self.bar.total or 0) + cells
        self.bar.refresh()

    def update(self, n: int = 1) -> None:
        self.bar.update(n)


def note(message: str) -> None:
    print(f"gpuobjects: {message}", file=sys.stderr)


__all__ = ["ClusterSpec", "Gather", "Progress", "RETRIES", "Session", "contended", "note", "value"]
