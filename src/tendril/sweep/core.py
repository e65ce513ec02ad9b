""":func:`sweep`: check the grid, open or create the store, start or reach the workers, compute the
missing blocks and write each as it completes."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import xarray as xr
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from .cluster import Executor, executor
from .grid import Block, SweepSpec, blocks
from .kinds import Kind, Task, get_kind
from .store import MemoryTarget, ZarrTarget, inspect_store

__all__ = ["sweep"]

log = logging.getLogger("tendril.sweep")


def sweep(kind: str, grid: Mapping[str, Any], *, scheduler: str | None = None,
          chunks: int | Mapping[str, int] | None = None, store: str | os.PathLike | None = None,
          resume: bool = True, progress: bool = True, **options: Any) -> xr.Dataset:
    """A parameter sweep of ``kind`` over ``grid`` as an xarray Dataset.

    ``kind``: "family" (perversion families over (Gamma, Lambda), continued in tension; options
    ``n`` (default 200) or a ``T`` axis of tensions, ``method``, ``tol``, ``K``) or "helix"
    (asymptotic helices, T*, self-contact limits over (Gamma, Lambda, T, D); option ``K``); see
    :mod:`tendril.sweep.kinds`.  ``grid``: axis -> ``"start:stop:count"``, ``"a,b,c"``, a number or
    a sequence.  ``chunks``: block size along the chunked axes (an int, or axis -> int): a block is
    computed, written and marked done as a whole.

    ``store``: a Zarr folder to write (the result is then opened lazily from it); an existing store
    of the same sweep is resumed (only the blocks not marked done are computed) unless
    ``resume=False``, which replaces it; a store of another sweep is a ParameterError, raised before
    anything is written.  ``None``: in memory.  ``scheduler``: None (a LocalCluster on 127.0.0.1,
    one single-threaded worker process per CPU), "serial" (this process) or "tcp://host:port".
    ``progress``: a progress bar with ETA, the dashboard address and the workers' warm-up times on
    stderr (always logged to the "tendril.sweep" logger).

    Points where a solver fails are recorded (NaN, their Status code and reason) and do not stop
    the sweep.
    """
    k = get_kind(kind)
    spec = k.spec(grid, options, chunks)
    layout = k.layout(spec)
    state = inspect_store(store, spec.manifest(), resume=resume) if store is not None else "new"
    report = _reporter(progress)
    with executor(scheduler, k.warm_up(), report) as ex:
        target: ZarrTarget | MemoryTarget
        if store is None:
            target = MemoryTarget(spec, layout)
        elif state == "resume":
            target = ZarrTarget(store, spec, layout)
        else:
            target = ZarrTarget.create(store, spec, layout, replace=state == "replace")
        every = blocks(spec)
        done = target.done()
        todo = [b for b in every if b.key not in done]
        if done:
            report(f"resuming {os.fspath(store or '')}: {len(done)} of {len(every)} chunks done, {len(todo)} to compute")
        _compute(k, spec, todo, ex, target, progress)
    return target.dataset()


def _compute(kind: Kind, spec: SweepSpec, todo: list[Block], ex: Executor, target: ZarrTarget | MemoryTarget,
             progress: bool) -> None:
    """Run the tasks of the ``todo`` blocks; write each block as soon as its last task is in."""
    tasks: list[Task] = []
    owner: list[tuple[int, int]] = []  # task -> (block, position among the block's tasks)
    results: dict[int, list[Any]] = {}
    for b, block in enumerate(todo):
        own = kind.tasks(spec, block)
        tasks += own
        owner += [(b, i) for i in range(len(own))]
        results[b] = [None] * len(own)
    missing = {b: len(r) for b, r in results.items()}
    with _bar(len(tasks), f"sweep {spec.kind}", progress) as advance:
        for t, result in ex.run(tasks):
            b, i = owner[t]
            results[b][i] = result
            missing[b] -= 1
            if missing[b] == 0:
                target.write(todo[b], kind.combine(spec, todo[b], results.pop(b)))
            advance()


def _reporter(progress: bool) -> Callable[[str], None]:
    def report(line: str) -> None:
        log.info(line)
        if progress:
            print(f"tendril sweep: {line}", file=sys.stderr, flush=True)

    return report


@contextlib.contextmanager
def _bar(total: int, label: str, enabled: bool) -> Iterator[Callable[[], None]]:
    """A progress bar on stderr (tasks done / total, elapsed, ETA); yields the step function."""
    if not enabled:
        yield lambda: None
        return
    columns = (TextColumn(label), BarColumn(), MofNCompleteColumn(), TextColumn("tasks"), TimeElapsedColumn(),
               TextColumn("ETA"), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True)) as bar:
        task = bar.add_task(label, total=total)
        yield lambda: bar.advance(task)
