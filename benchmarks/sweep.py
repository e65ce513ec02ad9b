"""Speed and memory of the family sweep on Dask (issue 13); not a test.

One run measures, on the same (Gamma, Lambda) grid with n members per family (default 8 x 8 x 200,
Gamma in [0.3, 1.3], Lambda in [0.25, 4]), all after warm-up (compiled kernels loaded), medians of
``--repeat`` runs:

* ``plain``: a loop of ``perversion_family(Rod(1, Lambda, Gamma), n=n, throw=False)`` in this process;
* ``serial``: ``sweep("family", ..., scheduler="serial")`` into a fresh Zarr store (the in-process
  baseline: the same tasks, dataset assembly and writes, no Dask);
* ``dask``: the same sweep on a LocalCluster of ``--workers`` single-threaded processes on 127.0.0.1
  started once (its workers stay warm between repeats), into a fresh Zarr store.

Printed: the times; parallel efficiency serial / (workers x dask) and plain / (workers x dask); the
overhead per task (workers x dask - plain)/tasks in worker-seconds and the serial one
(serial - plain)/tasks; the cost per member in the sweep against the plain loop; each worker's
peak resident memory (``ru_maxrss``) after the sweeps; the warm-up (compile or cache load) per worker;
the CPU seconds of each (the workers' through ``client.run``), from which the share of the cores the
shared machine gave the workers and the work efficiency serial CPU / workers' CPU, which load from
other jobs does not change.

Usage: ``.venv/bin/python benchmarks/sweep.py [--quick] [--repeat R] [--workers W]``; ``--quick``
runs 4 x 4 families of 50 members.
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from distributed import Client, LocalCluster

from tendril import Rod, perversion_family
from tendril.sweep import sweep


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cpu_s() -> float:
    """CPU seconds of this process (user + system), also of a worker through ``client.run``."""
    return time.process_time()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4 x 4 families of 50 members")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    side, n = (4, 50) if a.quick else (8, 200)
    Gammas, Lambdas = np.linspace(0.3, 1.3, side), np.linspace(0.25, 4.0, side)
    grid = {"Gamma": Gammas, "Lambda": Lambdas}
    tasks = side * side
    print(f"grid {side} x {side} families x {n} members, {a.workers} workers, {a.repeat} repeats", flush=True)

    perversion_family(Rod(), n=8, throw=False)  # compiled kernels in this process
    cpu: dict[str, list[float]] = {"plain": [], "serial": [], "dask": []}
    longest: list[float] = []

    def plain() -> float:
        c0 = _cpu_s()
        t0 = time.perf_counter()
        for g in Gammas:
            for lam in Lambdas:
                perversion_family(Rod(K=1.0, Lambda=float(lam), Gamma=float(g)), n=n, throw=False)
        wall = time.perf_counter() - t0
        cpu["plain"].append(_cpu_s() - c0)
        return wall

    with tempfile.TemporaryDirectory() as tmp:
        def timed_sweep(scheduler: str, i: int) -> float:
            label = "serial" if scheduler == "serial" else "dask"
            c0 = sum(client.run(_cpu_s).values()) if label == "dask" else _cpu_s()
            t0 = time.perf_counter()
            ds = sweep("family", grid, n=n, scheduler=scheduler, store=Path(tmp) / f"{label}{i}.zarr", chunks=2,
                       progress=False)
            wall = time.perf_counter() - t0
            cpu[label].append((sum(client.run(_cpu_s).values()) if label == "dask" else _cpu_s()) - c0)
            longest.append(float(ds.time_s.sum("member").max()))
            return wall

        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0",
                          silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
            address = cluster.scheduler_address
            logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout)
            timed_sweep(address, -1)  # warm-up: compiles (or loads) the kernels on every worker
            logging.getLogger("tendril.sweep").setLevel(logging.WARNING)
            runs: dict[str, list[float]] = {"plain": [], "serial": [], "dask": []}
            load0 = os.getloadavg()[0]
            for i in range(a.repeat):  # interleaved, so that load on the shared machine hits all three
                runs["plain"].append(plain())
                runs["serial"].append(timed_sweep("serial", i))
                runs["dask"].append(timed_sweep(address, i))
                print(f"repeat {i}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in runs.items()), flush=True)
            rss = client.run(_peak_rss_mb)
            load1 = os.getloadavg()[0]
    med = {k: statistics.median(v) for k, v in runs.items()}
    mcpu = {k: statistics.median(v) for k, v in cpu.items()}
    W = a.workers
    members = tasks * n
    print(f"\nmedians: plain {med['plain']:.2f} s, serial sweep {med['serial']:.2f} s, dask sweep {med['dask']:.2f} s")
    print(f"parallel efficiency: serial/(W dask) = {med['serial'] / (W * med['dask']):.2f}, "
          f"plain/(W dask) = {med['plain'] / (W * med['dask']):.2f}")
    print(f"overhead per task: dask {(W * med['dask'] - med['plain']) / tasks * 1e3:.1f} ms (worker time), "
          f"serial {(med['serial'] - med['plain']) / tasks * 1e3:.1f} ms")
    print(f"cost per member: plain {med['plain'] / members * 1e3:.3f} ms, serial sweep "
          f"{med['serial'] / members * 1e3:.3f} ms (ratio {med['serial'] / med['plain']:.2f}), dask sweep "
          f"{W * med['dask'] / members * 1e3:.3f} worker-ms (ratio {W * med['dask'] / med['plain']:.2f})")
    print(f"CPU seconds: plain {mcpu['plain']:.2f}, serial {mcpu['serial']:.2f}, dask (all workers) {mcpu['dask']:.2f}; "
          f"work efficiency serial CPU / dask CPU = {mcpu['serial'] / mcpu['dask']:.2f}; the workers got "
          f"{mcpu['dask'] / (W * med['dask']):.2f} of {W} cores, the serial run {mcpu['serial'] / med['serial']:.2f} "
          f"of 1 (load average {load0:.1f} before, {load1:.1f} after, on {os.cpu_count()} CPUs)")
    print(f"in CPU time: overhead per task dask {(mcpu['dask'] - mcpu['plain']) / tasks * 1e3:.1f} ms, serial "
          f"{(mcpu['serial'] - mcpu['plain']) / tasks * 1e3:.1f} ms; cost per member against plain: serial "
          f"{mcpu['serial'] / mcpu['plain']:.2f}, dask {mcpu['dask'] / mcpu['plain']:.2f}")
    print(f"longest family: {statistics.median(longest):.2f} s of solver time (the sweep's wall time is at least that)")
    print("peak memory per worker: " + ", ".join(f"{v:.0f} MB" for v in rss.values())
          + f"; this process {_peak_rss_mb():.0f} MB")


if __name__ == "__main__":
    main()
