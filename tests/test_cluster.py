"""The sweeps on Dask (docs/cluster.md): a local cluster and a scheduler with workers
started here on 127.0.0.1 give the serial run's rows, in its order, every column but
the timing ones equal; a worker killed mid-sweep loses nothing; an unreachable
scheduler is bad input (exit 2); SIGINT exits 130 leaving no output and no worker;
the serial path imports no Dask at all. (What the workers are sent: tests/test_bundle.py.)"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from gpuobjects.compare.cluster import contended
from gpuobjects.compare.cluster_worker import Failed, StressJob, TaskRecord, stress_cell
from gpuobjects.compare.sweep import COLUMNS
from gpuobjects.resources import scene_dir
from support.cli import run as cli
from support.cluster import COMPARE_ARGS, LoopbackCluster, free_port, rows, untimed, write_scene

pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    return write_scene(tmp_path_factory.mktemp("scene"))


@pytest.fixture(scope="module")
def serial(scene_file, tmp_path_factory):
    """The serial sweep of the scene: (header, rows)."""
    out = tmp_path_factory.mktemp("serial") / "out"
    r = cli("compare", scene_file, "-o", out, *COMPARE_ARGS, "--no-pyrender", cwd=out.parent)
    assert r.returncode == 0, r.stderr
    return rows(out / "results.csv")


def check_same_as_serial(serial, out, gl_renderer):
    header, table = rows(out / "results.csv")
    assert header == [*COLUMNS, "host", "gl_renderer", "contended"]
    assert serial[0] == list(COLUMNS)                      # the serial CSV is as it was
    assert len(table) == len(serial[1]) > 8
    assert untimed(table) == untimed(serial[1])            # every error and cost column, the same order
    assert {r["contended"] for r in table} <= {"True", "False"}
    assert {(r["host"], r["gl_renderer"]) for r in table} == {(socket.gethostname(), gl_renderer)}
    data = json.loads((out / "results.json").read_text())
    assert [r["level"] for r in data["rows"]] == [r["level"] for r in serial[1]]
    assert {p.name for p in out.iterdir()} == {"results.csv", "results.json", "summary.md", "pareto_error_vs_time.png",
                                               "memory_vs_error.png", "silhouette_error_vs_zoom.png"}
    return table


# -- pure parts ------------------------------------------------------------------------------
def test_contended_means_another_worker_busy_on_the_host_meanwhile():
    def rec(worker, host, start, stop):
        return TaskRecord(host, worker, "gl", start, stop)
    timed = rec("a", "h1", 10.0, 20.0)
    others = [timed, rec("a", "h1", 0.0, 30.0),        # the same worker: never contends with itself
              rec("b", "h2", 11.0, 19.0),              # another host
              rec("c", "h1", 0.0, 12.0)]               # another worker on the host, until 12
    assert contended([[(timed, (12.5, 15.0))], [(timed, (11.0, 15.0))], [(timed, (12.5, 13.0)), (timed, (5.0, 11.0))]],
                     others) == [False, True, True]
    assert contended([[(rec("b", "h2", 0, 1), (0.0, 1.0))]], [rec("d", "h3", 0.0, 1.0)]) == [False]


def test_a_worker_running_other_sources_is_refused():
    result = stress_cell(StressJob("t", "not-this-code", 16), "sphere", "reference")
    assert isinstance(result, Failed) and "other gpuobjects sources" in result.message


# -- bad input, the serial path --------------------------------------------------------------
@pytest.mark.parametrize("args, words", [
    (["--workers", "0"], "--workers must be >= 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude each other"),
])
def test_bad_cluster_options_exit_2(tmp_path, args, words):
    for command in (["compare"], ["zoom"]):
        r = cli(*command, "-o", tmp_path / "o", *args, cwd=tmp_path)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run([sys.executable, "-m", "gpuobjects.compare.stress", "-o", str(tmp_path / "o"), *args],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_a_usd_stage_is_refused_before_any_cluster_starts(tmp_path):
    r = cli("compare", scene_dir() / "stage.usda", "-o", tmp_path / "o", "--workers", "2", cwd=tmp_path)
    assert r.returncode == 2 and "USD stage is not sent to Dask workers" in r.stderr, r.stderr
    assert "Dask workers on" not in r.stderr and not (tmp_path / "o").exists()


def test_unreachable_scheduler_exits_2_naming_it(tmp_path, scene_file):
    address = f"tcp://127.0.0.1:{free_port()}"              # nothing listens there
    env = {"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"}
    for command in (["compare", scene_file], ["zoom", scene_file]):
        r = cli(*command, "-o", tmp_path / "o", "--scheduler", address, cwd=tmp_path, env=env)
        assert r.returncode == 2, r.stderr
        assert address in r.stderr and "cannot reach the Dask scheduler" in r.stderr and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run([sys.executable, "-m", "gpuobjects.compare.stress", "-o", str(tmp_path / "o"),
                        "--scheduler", address], capture_output=True, text=True, cwd=tmp_path,
                       env={**os.environ, **env})
    assert r.returncode == 2 and address in r.stderr, r.stderr
    assert not (tmp_path / "o").exists() and not list(tmp_path.glob(".o.*"))


@pytest.mark.gl
def test_serial_sweeps_load_no_dask(tmp_path, scene_file):
    code = f"""
import sys
import gpuobjects.compare.sweep, gpuobjects.compare.zoom, gpuobjects.compare.stress, gpuobjects.compare.report
from gpuobjects.cli import main
assert main(["compare", {str(scene_file)!r}, "-o", {str(tmp_path / 'out')!r}, "--zooms", "1", "--frames", "1",
             "--max-triangles", "100", "--no-decimation", "--no-pyrender"]) == 0
loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("dask", "distributed"))
print(loaded)
assert not loaded, loaded
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "out" / "results.csv").exists()


# -- local clusters ----------------------------------------------------------------------------
@pytest.mark.gl
def test_compare_on_two_local_workers_equals_serial(tmp_path, scene_file, serial, renderer):
    """With pyrender on (a timing column): its times reach the rows a serial run gives them,
    the mesh rows at the first zoom."""
    out = tmp_path / "out"
    r = cli("compare", scene_file, "-o", out, *COMPARE_ARGS, "--workers", "2", "--progress", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "compare on 2 Dask workers on 1 host(s), a local cluster" in r.stderr
    assert "cell" in r.stderr                                    # progress over cells
    table = check_same_as_serial(serial, out, renderer.gl_renderer)
    first = table[0]["zoom"]
    assert [bool(r["pyrender_ms"]) for r in table] == [r["path"] == "mesh" and r["zoom"] == first for r in table]
    assert "Run on Dask" in (out / "summary.md").read_text()


@pytest.mark.gl
def test_exclusive_timing_times_every_cell_with_the_host_otherwise_idle(tmp_path, scene_file, serial, renderer):
    """Every cell re-timed one task at a time on the one host: no row is contended."""
    out = tmp_path / "out"
    r = cli("compare", scene_file, "-o", out, *COMPARE_ARGS, "--no-pyrender", "--workers", "2", "--exclusive-timing",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    table = check_same_as_serial(serial, out, renderer.gl_renderer)
    assert {r["contended"] for r in table} == {"False"}
    assert all(float(r["frame_ms"]) > 0 for r in table)
    assert "measured again one cell at a time per host" in (out / "summary.md").read_text()


@pytest.mark.gl
def test_zoom_on_two_local_workers_writes_the_serial_outputs_byte_for_byte(tmp_path, scene_file):
    args = (scene_file, "--width", 40, "--samples", 4, "--zooms", "1,30,1000", "--levels", "16,256", "--frames", 3)
    assert cli("zoom", *args, "-o", tmp_path / "serial", cwd=tmp_path).returncode == 0
    r = cli("zoom", *args, "-o", tmp_path / "dask", "--workers", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "serial").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "dask").iterdir()) == \
        ["contact_sheet.png", "silhouette_error_vs_zoom.png", "zoom.csv", "zoom.gif"]
    for name in names:
        assert (tmp_path / "serial" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes(), name


@pytest.mark.gl
def test_stress_matrix_on_two_local_workers_equals_serial(tmp_path):
    args = ["--resolution", "24", "--kinds", "sphere,box,cone", "--extremes", "reference,offset 1e7,inside"]
    # the same -o in two folders: stress.md's header holds the command (less --workers)
    for name, extra in (("serial", []), ("dask", ["--workers", "2"])):
        (tmp_path / name).mkdir()
        r = subprocess.run([sys.executable, "-m", "gpuobjects.compare.stress", "-o", "out", *args,
                            *extra], capture_output=True, text=True, cwd=tmp_path / name)
        assert r.returncode == 0, r.stderr
    for name in ("results.json", "results.csv", "stress.md"):
        assert (tmp_path / "serial" / "out" / name).read_bytes() == (tmp_path / "dask" / "out" / name).read_bytes(), name
    assert [(r["kind"], r["extreme"]) for r in json.loads((tmp_path / "dask" / "out" / "results.json").read_text())][:2] == \
        [("sphere", "reference"), ("sphere", "offset 1e7")]


SWEEPS = {  # each long enough (seconds of work after the cluster is up) to be interrupted mid-sweep
    "compare": lambda scene, out: ["-m", "gpuobjects", "compare", str(scene), "-o", str(out), "--zooms",
                                   "1,10,100,1000,10000,100000", "--frames", "20", "--max-triangles", "20000",
                                   "--no-decimation", "--samples", "4", "--no-pyrender"],
    "stress": lambda scene, out: ["-m", "gpuobjects.compare.stress", "-o", str(out), "--resolution", "48"],
}


@pytest.mark.gl
@pytest.mark.parametrize("sweep", sorted(SWEEPS))
def test_sigint_exits_130_leaving_no_output_and_no_worker(tmp_path, scene_file, sweep):
    """Ctrl-C as a terminal sends it, to the whole process group: the command shuts its local
    cluster down and exits 130; no output folder, no temporary, no worker process is left."""
    import psutil

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, *SWEEPS[sweep](scene_file, out), "--workers", "2"], cwd=tmp_path,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            # as a terminal's command gets it (a shell's background job inherits it ignored)
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        line = proc.stderr.readline()                  # the cluster is up when it names it
        assert "Dask workers" in line, line
        children, deadline = [], time.monotonic() + 30.0
        while len(children) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
            children = psutil.Process(proc.pid).children(recursive=True)
        assert len(children) >= 2, (children, proc.poll())
        time.sleep(0.5)                                # the workers at work
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        os.killpg(proc.pid, signal.SIGINT)
        stderr = proc.stderr.read()
        assert proc.wait(60) == 130, stderr
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "interrupted" in stderr and "Traceback" not in stderr, stderr
    assert not out.exists() and not list(tmp_path.glob(".out*"))
    _, alive = psutil.wait_procs(children, timeout=20)
    assert not alive, alive


def test_a_session_silences_its_schedulers_and_clients_logs_until_it_closes(capfd):
    """On Ctrl-C under load the local scheduler logged a CRITICAL 'Closed comm ... while trying to
    write' with a traceback as the client closed (seen once in .ci/run): a session's own process
    logs nothing through distributed's loggers, and leaves them as it found them."""
    import logging

    from gpuobjects.compare.cluster import QUIET, ClusterSpec, Session

    before = {name: logging.getLogger(name).level for name in QUIET}
    with Session(ClusterSpec(workers=1)):
        capfd.readouterr()
        logging.getLogger("distributed.scheduler").critical("scheduler noise")
        logging.getLogger("distributed.client").critical("client noise")
        assert "noise" not in capfd.readouterr().err
    assert {name: logging.getLogger(name).level for name in QUIET} == before


def test_a_local_cluster_beside_a_dask_dashboard_on_its_default_port_warns_nothing(recwarn):
    """The scheduler serves HTTP routes even without a dashboard, by default on Dask's dashboard
    port: beside a dashboard already on 8787 it warned "Port 8787 is already in use" as the
    sweep's first stderr line (seen when two test runs shared the machine)."""
    from gpuobjects.compare.cluster import ClusterSpec, Session

    held = socket.socket()
    try:
        held.bind(("0.0.0.0", 8787))
        held.listen()
    except OSError:
        pass                                        # something holds it already, as it should
    try:
        with Session(ClusterSpec(workers=1)) as session:
            assert session.submit(len, "abc", key="len").result() == 3
    finally:
        held.close()
    assert not [w for w in recwarn if "already in use" in str(w.message)], [str(w.message) for w in recwarn]


# -- a scheduler and workers started here ----------------------------------------------------------
@pytest.mark.gl
def test_compare_on_a_scheduler_and_with_a_worker_killed_mid_sweep(tmp_path, scene_file, serial, renderer):
    with LoopbackCluster(tmp_path, workers=2) as cluster:
        out = tmp_path / "out"
        r = cli("compare", scene_file, "-o", out, *COMPARE_ARGS, "--no-pyrender", "--scheduler", cluster.address,
                cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        assert f"the scheduler at {cluster.address}" in r.stderr
        check_same_as_serial(serial, out, renderer.gl_renderer)

        killed = tmp_path / "killed"
        proc = subprocess.Popen([sys.executable, "-m", "gpuobjects", "compare", str(scene_file), "-o", str(killed),
                                 *COMPARE_ARGS, "--no-pyrender", "--scheduler", cluster.address], cwd=tmp_path,
                                stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 240
            victim = None
            while victim is None and proc.poll() is None and time.monotonic() < deadline:
                victim = cluster.running_cell()
                time.sleep(0.05)
            assert victim is not None, "no cell seen running"
            cluster.kill_worker(victim)
            stderr = proc.communicate(timeout=300)[1]
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == 0, stderr
        assert victim not in cluster.worker_pids()               # it is gone, and its cells ran on the other
        check_same_as_serial(serial, killed, renderer.gl_renderer)


def test_the_scene_outlives_every_worker_that_held_it():
    """Dask's active memory manager drops a broadcast's replicas down to what waiting tasks
    need, often one; when the worker holding the last one died, the scene sent to the workers
    was lost for good and every task after it was cancelled ("lost dependencies"), failing the
    sweep. The scene is a task the scheduler can run again instead."""
    from gpuobjects.compare.cluster import ClusterSpec, Session

    bundle = os.urandom(100_000)
    with Session(ClusterSpec(workers=2)) as session:
        scene_f = session.share(bundle)
        assert session.submit(len, scene_f, key="before").result(timeout=60) == len(bundle)
        holders = sorted(session.client.who_has([scene_f])[scene_f.key])
        assert holders
        session.client.restart_workers(holders, timeout=60)    # every copy of it gone
        session.client.wait_for_workers(2, timeout=60)
        assert session.submit(len, scene_f, key="after").result(timeout=60) == len(bundle)


def test_a_task_the_scheduler_cancels_fails_the_sweep_naming_it():
    from gpuobjects.compare.cluster import ClusterSpec, Session
    from gpuobjects.errors import GpuObjectsError

    with Session(ClusterSpec(workers=1)) as session:
        gather = session.gather()
        slow = session.submit(time.sleep, 60, key="slow-cell")
        gather.add(slow, ("cell", 0))
        session.client.cancel([slow])
        with pytest.raises(GpuObjectsError, match="cancelled task slow-cell"):
            list(gather)


def test_a_ctrl_c_a_finalizer_swallowed_still_ends_the_sweep(monkeypatch):
    """A SIGINT that lands while a finalizer runs (a Dask future's ``__del__``, on the main thread
    as results come in) raised its KeyboardInterrupt there, where Python prints it with a traceback
    and drops it, and the sweep ran on (seen once: test_sigint_exits_130..., "Exception ignored in:
    Future.__del__"). The session's handler holds it back there, and the gather raises it at the
    next result: nothing dropped, nothing printed."""
    from gpuobjects.compare.cluster import ClusterSpec, Session

    class Finalized:
        def __del__(self):
            signal.raise_signal(signal.SIGINT)      # the Ctrl-C arrives in here

    swallowed, before = [], signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(sys, "unraisablehook", lambda u: swallowed.append(u.exc_type))
    with pytest.raises(KeyboardInterrupt):
        with Session(ClusterSpec(workers=1)) as session:
            gather = session.gather()
            first, second = session.submit(len, "ab", key="first"), session.submit(len, "abc", key="second")
            gather.add(first, "first")
            gather.add(second, "second")
            seen = []
            for tag, result in gather:
                seen.append(tag)
                Finalized()                         # dropped at once: its interrupt is swallowed
            pytest.fail(f"the sweep ran on to the end: {seen}")
    assert swallowed == [] and len(seen) == 1
    assert signal.getsignal(signal.SIGINT) is before         # the session put the handler back
