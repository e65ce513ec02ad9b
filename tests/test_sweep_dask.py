"""tendril.sweep on real Dask processes: a `dask scheduler` and two `dask worker` processes started
here on 127.0.0.1 (free ports), the same sweep run through them and serially in this process (equal
to round-off, point by point); a worker SIGKILLed mid-sweep (the sweep completes, same results); a
LocalCluster (scheduler=None); an unreachable scheduler (a ParameterError within seconds, nothing
written).  Every process started here is stopped in the fixtures' teardown."""

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tendril import ParameterError
from tendril.sweep import sweep
from test_sweep import FAMILY_GRID, assert_same

pytestmark = pytest.mark.timeout(180)

DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs):
    """SIGTERM, then SIGKILL after 5 s; workers before the scheduler (a worker whose scheduler is gone
    keeps trying to reconnect)."""
    for p in procs:
        if p.poll() is None:
            p.terminate()
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@contextlib.contextmanager
def dask_cluster(tmp_path, workers=2):
    """`dask scheduler` + ``workers`` x `dask worker --no-nanny` (one thread each) on 127.0.0.1;
    yields (address, worker processes); stops them all on leaving."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []
    log = open(tmp_path / "dask.log", "w")  # noqa: SIM115 -- closed in the finally
    try:
        procs.append(subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                       "--dashboard-address", "127.0.0.1:0"], stdout=log, stderr=log))
        for _ in range(workers):
            procs.append(subprocess.Popen([str(DASK), "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                                           "--no-nanny", "--no-dashboard", "--memory-limit", "0"],
                                          stdout=log, stderr=log))
        deadline = time.monotonic() + 60
        while True:  # the scheduler is up when its port accepts connections
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert time.monotonic() < deadline and procs[0].poll() is None, (tmp_path / "dask.log").read_text()
            time.sleep(0.1)
        with Client(address, timeout=30) as c:
            c.wait_for_workers(workers, timeout=60)
        yield address, procs[1:]
    finally:
        _stop(procs[1:] + procs[:1])
        log.close()


@pytest.fixture(scope="module")
def family_serial():
    return sweep("family", FAMILY_GRID, n=20, scheduler="serial", chunks=1, progress=False)


def test_scheduler_and_two_workers_equal_the_serial_run(tmp_path, capsys, family_serial):
    grid = {"Gamma": "0.5,1.25", "Lambda": "0.5,2", "T": "0.2,0.9", "D": "0.05,3"}
    with dask_cluster(tmp_path) as (address, _):
        fam = sweep("family", FAMILY_GRID, n=20, scheduler=address, chunks=1, store=tmp_path / "d.zarr")
        hel = sweep("helix", grid, scheduler=address, chunks=1, progress=False)
    err = capsys.readouterr().err
    assert err.count("kernels ready") == 2 and "dashboard: http://127.0.0.1:" in err
    assert_same(fam.load(), family_serial)
    assert_same(hel, sweep("helix", grid, scheduler="serial", progress=False))


def test_a_worker_killed_mid_sweep(tmp_path, family_serial):
    """SIGKILL one of two workers while it has a family task, before the sweep is done: the scheduler
    reruns its tasks on the other (the tasks are pure) and the result is the serial one."""
    from distributed import Client

    store = tmp_path / "k.zarr"
    killed: dict[str, int] = {}
    with dask_cluster(tmp_path) as (address, workers), Client(address) as watcher:
        pids = watcher.run(os.getpid)
        victim = workers[1]
        victim_address = next(a for a, pid in pids.items() if pid == victim.pid)
        stop = threading.Event()

        def kill_when_busy() -> None:
            while not stop.is_set():
                busy = watcher.processing(workers=[victim_address]).get(victim_address, ())
                if any(str(k).startswith("family_task") for k in busy):
                    os.kill(victim.pid, signal.SIGKILL)
                    flags = store / ".tendril-done"
                    killed["done"] = len(set(os.listdir(flags)) - {"zarr.json"}) if flags.exists() else 0
                    return
                time.sleep(0.005)

        t = threading.Thread(target=kill_when_busy)
        t.start()
        try:
            ds = sweep("family", FAMILY_GRID, n=20, scheduler=address, chunks=1, store=store, progress=False)
        finally:
            stop.set()
            t.join()
        assert killed and killed["done"] < 6, f"the worker was not killed mid-sweep: {killed}"
        assert victim.wait(timeout=10) == -signal.SIGKILL
    assert_same(ds.load(), family_serial)


def test_local_cluster(capsys, family_serial):
    ds = sweep("family", FAMILY_GRID, n=20, chunks={"Gamma": 1, "Lambda": 3})
    err = capsys.readouterr().err
    assert "dask dashboard: http://127.0.0.1:" in err and err.count("kernels ready") == len(os.sched_getaffinity(0))
    assert_same(ds, family_serial)


def test_unreachable_scheduler_fails_fast_and_writes_nothing(tmp_path):
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match="cannot be reached") as e:
        sweep("family", {"Gamma": "0.5", "Lambda": "1"}, n=5, scheduler=address, store=tmp_path / "s.zarr")
    assert time.monotonic() - t0 < 15 and address in str(e.value) and "\n" not in str(e.value)
    assert list(tmp_path.iterdir()) == []
