"""Where the tasks of a sweep run: in this process ("serial"), on a Dask LocalCluster started here
(``None``: 127.0.0.1, one single-threaded worker process per CPU), or on an existing Dask cluster
(``"tcp://host:port"``).

Every worker first runs the kind's warm-up task (the compiled kernels are compiled, or loaded from
numba's cache, once per worker); its seconds are reported.  Tasks are submitted as pure (a task's
key is the hash of its function and arguments): when a worker dies, the scheduler reruns its tasks
on the others, with the same results.  An address that cannot be reached is a ParameterError after
:data:`CONNECT_TIMEOUT_S` seconds.
"""

from __future__ import annotations

import abc
import contextlib
import logging
import os
import re
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from distributed import Client, LocalCluster, as_completed

from .._validate import ParameterError
from .kinds import Task

__all__ = ["Executor", "SerialExecutor", "DaskExecutor", "executor", "CONNECT_TIMEOUT_S", "WORKER_TIMEOUT_S", "SERIAL"]

log = logging.getLogger("tendril.sweep")

#: seconds to reach a scheduler, and to wait for its first worker
CONNECT_TIMEOUT_S = 5.0
WORKER_TIMEOUT_S = 30.0
SERIAL = "serial"
_ADDRESS = re.compile(r"^(tcp|tls)://[^\s/:]+:\d+$")


class Executor(abc.ABC):
    """Runs tasks; :meth:`run` yields (task index, result) in the order they finish."""

    @abc.abstractmethod
    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks``; yield each (index, result) as it finishes."""


class SerialExecutor(Executor):
    """The tasks one after the other in this process (the baseline, and for tests)."""

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        for i, (fn, args) in enumerate(tasks):
            yield i, fn(*args)


class DaskExecutor(Executor):
    """The tasks on a Dask cluster through ``client``, all submitted at once (pure: their keys are the
    hashes of function and arguments), results collected as they finish and released at once."""

    def __init__(self, client: Client) -> None:
        self.client = client

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        futures = [self.client.submit(fn, *args, pure=True) for fn, args in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        done = as_completed(futures, with_results=True)
        del futures
        for future, result in done:
            yield index[future.key], result
            future.release()


def _check_address(scheduler: Any) -> str:
    if not isinstance(scheduler, str) or not _ADDRESS.match(scheduler):
        raise ParameterError(f"scheduler = {scheduler!r} is not a known option; valid: None (a local cluster on "
                             f"127.0.0.1; CLI: 'local'), {SERIAL!r} (in this process) or a scheduler address "
                             "'tcp://host:port'")
    return scheduler


@contextlib.contextmanager
def executor(scheduler: str | None, warm_up: Callable[[], float], report: Callable[[str], None]) -> Iterator[Executor]:
    """The executor for ``scheduler`` (see the module docstring), warmed up; a cluster started here is
    stopped on leaving.  ``report(line)`` receives the dashboard address and the warm-up times."""
    if scheduler == SERIAL:
        report(f"in-process: kernels ready in {warm_up():.2f} s")
        yield SerialExecutor()
        return
    cluster: LocalCluster | None = None
    if scheduler is None:
        n = len(os.sched_getaffinity(0))
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0",
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        address = _check_address(scheduler)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except OSError as e:
            first = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise ParameterError(f"scheduler = {address!r} cannot be reached in {CONNECT_TIMEOUT_S:g} s ({first}); "
                                 "start one with 'dask scheduler', or use scheduler=None (a local cluster; CLI: "
                                 f"--scheduler local) or {SERIAL!r}") from None
    try:
        report(f"dask dashboard: {client.dashboard_link}")
        try:
            client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
        except TimeoutError:
            raise ParameterError(f"scheduler = {scheduler!r} has no workers after {WORKER_TIMEOUT_S:g} s; start some "
                                 "with 'dask worker ADDRESS'") from None
        _warm_up(client, warm_up, report)
        yield DaskExecutor(client)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _warm_up(client: Client, warm_up: Callable[[], float], report: Callable[[str], None]) -> None:
    """One warm-up task pinned to each worker; report each worker's seconds."""
    workers = sorted(client.scheduler_info(n_workers=-1)["workers"])
    futures = [client.submit(warm_up, workers=[w], allow_other_workers=False, pure=False) for w in workers]
    for w, f in zip(workers, futures, strict=True):
        report(f"worker {w}: kernels ready in {f.result():.2f} s")
