"""The compiled kernels as a whole (issue 10, start-up): fill numba's disk cache with what a
workload reaches, and build the ahead-of-time module that lets a fresh process solve without
loading numba (:mod:`.kernels._aot`).  Used by ``tendril compile``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from .kernels import _aot, _jit
from .kernels._aot import AOTBuild

__all__ = ["fill_cache", "build_ahead_of_time", "AOTBuild"]


def fill_cache(workload: Callable[[], None]) -> None:
    """Compile (or load) with numba every kernel that ``workload`` reaches, into the disk cache."""
    _jit.numba_dispatchers()
    workload()


def build_ahead_of_time(workload: Callable[[], None], where: Path | None = None) -> AOTBuild:
    """The ahead-of-time module of the kernels that ``workload`` calls from Python
    (:func:`.kernels._aot.build`: where, what it checks, what it raises)."""
    return _aot.build(workload, where)
