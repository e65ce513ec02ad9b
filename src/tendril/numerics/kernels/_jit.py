"""Deferred compilation of the kernels: :func:`jit` registers a function, and the first call of any
kernel compiles them all with ``numba.njit(cache=True)`` (machine code stored on disk: a few seconds
once, then a fraction of a second per process).  Without numba they run as Python, correct but some
400 times slower.  Hand-written because numba compiles at decoration time otherwise, and
``import tendril`` must stay light.

Kernels call each other across the method modules; once compiled, every module's global that names
a registered kernel is replaced by its compiled version, so that numba resolves the compiled one.
"""

from __future__ import annotations

import functools
import importlib
import sys
from collections.abc import Callable
from typing import Any

__all__ = ["jit", "compile_all"]

#: the registered kernels, as (module name, function name, Python function)
_KERNELS: list[tuple[str, str, Callable[..., Any]]] = []
_COMPILED: dict[str, Any] = {}


def jit(f: Callable[..., Any]) -> Callable[..., Any]:
    """Register ``f`` as a kernel; the returned wrapper compiles all kernels on its first call."""
    _KERNELS.append((f.__module__, f.__name__, f))

    @functools.wraps(f)
    def first_call(*args: Any) -> Any:
        compile_all()
        return _COMPILED[f.__name__](*args)

    first_call.py_func = f  # type: ignore[attr-defined]
    first_call.is_kernel = True  # type: ignore[attr-defined]
    return first_call


def compile_all() -> None:
    """Replace every registered kernel, in its module and in every module that imported it, by
    ``numba.njit(cache=True, nogil=True)`` of itself (or by itself without numba)."""
    if _COMPILED:
        return
    package = sys.modules[__name__.rpartition(".")[0]]
    numba = importlib.import_module("numba") if package.HAVE_NUMBA else None
    for _, name, f in _KERNELS:
        _COMPILED[name] = numba.njit(cache=True, nogil=True)(f) if numba is not None else f
    modules = {m for m, _, _ in _KERNELS} | {package.__name__}
    for mod in modules:
        ns = vars(sys.modules[mod])
        for key, value in list(ns.items()):
            if getattr(value, "is_kernel", False) and key in _COMPILED:
                ns[key] = _COMPILED[key]
