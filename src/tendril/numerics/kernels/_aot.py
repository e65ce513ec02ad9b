"""Ahead-of-time compiled kernels: the kernels that the common solves reach, built once by
``tendril compile`` (:func:`build`) into one extension module in the kernel cache, so that a fresh
process neither imports numba (0.17 s) nor sets up numba's compiler to load cached machine code
(0.25 s): a first solve in the middle of the range then takes 0.09 s instead of 0.5 s
(benchmarks/perversion.py, "first solve").

* :func:`build` compiles the kernels with numba as always (:func:`._jit.compile_all`), runs a
  workload (``tendril compile``'s: one solve of each kind, the README's main job among them) to
  learn the argument types of each kernel's calls from Python, and exports every kernel so called,
  once for each signature, through :mod:`numba.pycc`, numba's ahead-of-time compiler (the only one
  numba has; it is pending deprecation since numba 0.57 with no replacement yet: if it is gone,
  :func:`build` says so and the disk cache of the JIT-compiled kernels still works).  The code is
  the same: numba compiles the same functions with the same options, for this CPU (:func:`host_cpu`).
* :func:`load` finds the module built for exactly this code (the name carries a hash of the kernel
  sources, of the numba, NumPy and Python versions and of the CPU: :func:`module_name`) and returns its
  functions, each behind a guard (:func:`guarded`): an exported function does not check its
  arguments (a float32 array or a list where it was built for a float64 array crashes the process),
  so the guard compares each argument with the signature and hands any other call to numba, which
  compiles or loads the kernels as before (:mod:`._jit`).
* Where: the folder of the numba cache (:func:`cache_dir`, the rules of :mod:`._jit`), and the
  ``__pycache__`` beside the kernels if only that one has it (a system installation's pre-built
  module serves every user).  Written under a temporary name and renamed; modules of older code in
  that folder are removed.

``TENDRIL_AOT=0`` in the environment switches the module off (the JIT cache alone, as without it).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.machinery
import importlib.metadata
import importlib.util
import io
import json
import os
import sys
import sysconfig
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["build", "load", "built_module", "module_name", "cache_dir", "guarded", "host_cpu", "AOTBuild"]

PREFIX = "tendril_kernels_"

#: the test of an argument of each scalar type, on the argument named {0} (:func:`_test`)
_SCALARS = {
    "float64": "(type({0}) is float or type({0}) is np.float64)",
    "int64": "(type({0}) is int or type({0}) is np.int64)",
    "bool": "(type({0}) is bool or type({0}) is np.bool_)",
}
_DTYPES = {"float64": np.dtype(np.float64), "int64": np.dtype(np.int64)}


def _sources() -> list[Path]:
    """The kernel modules' files (the compiled code is made from them; not from this loader and
    :mod:`._jit`)."""
    return sorted(p for p in Path(__file__).parent.glob("*.py") if p.name not in ("_aot.py", "_jit.py"))


def module_name() -> str:
    """``tendril_kernels_<hash>``: the hash of the kernel sources, numba's, NumPy's and Python's
    versions and the platform (a module built for other code or another numba is never loaded)."""
    h = hashlib.sha256()
    for p in _sources():
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    try:
        numba_version = importlib.metadata.version("numba")
    except importlib.metadata.PackageNotFoundError:
        numba_version = "none"
    h.update(f"{numba_version}|{np.__version__}|{sys.version}|{sysconfig.get_platform()}|{host_cpu()}".encode())
    return PREFIX + h.hexdigest()[:16]


def host_cpu() -> str:
    """The first CPU's model and flags from ``/proc/cpuinfo`` (Linux), or '' where there is none: a
    module is built for this CPU (its vector instructions, as numba's own compilation) when this is
    known, for the platform's generic CPU otherwise, and never loaded on another CPU."""
    keep = []
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if not line.strip():  # the end of the first CPU's block
                    break
                if line.split(":")[0].strip() in ("model name", "flags"):
                    keep.append(" ".join(line.split()))
    except OSError:
        return ""
    return "|".join(keep)


def _in_tree() -> Path:
    return Path(__file__).parent / "__pycache__"


def _writable(d: Path) -> bool:
    """Whether ``d`` is, or could be created as, a folder this user can write."""
    while not d.exists():
        if d.parent == d:
            return False
        d = d.parent
    return d.is_dir() and os.access(d, os.W_OK | os.X_OK)


def cache_dir() -> Path | None:
    """Where the module is written and first looked for: the first usable place of the numba cache's
    order in :mod:`._jit` (``NUMBA_CACHE_DIR``, the ``__pycache__`` beside the kernels, the user's
    cache folder, the private temporary folder); None if none can be written."""
    from ._jit import _private_temp_root, user_cache_root

    given = os.environ.get("NUMBA_CACHE_DIR", "")
    if given:
        return Path(given) / "tendril_aot"
    for d in (_in_tree(), Path(user_cache_root())):  # (on macOS and Windows that one loads numba's appdirs)
        if _writable(d):
            return d
    temp = _private_temp_root()
    return None if temp is None else Path(temp)


def _suffix() -> str:
    return importlib.machinery.EXTENSION_SUFFIXES[0]


def _find(name: str) -> Path | None:
    places = [d for d in (cache_dir(), _in_tree()) if d is not None]
    for d in places:
        so, meta = d / (name + _suffix()), d / (name + ".json")
        if so.is_file() and meta.is_file():
            return so
    return None


def built_module() -> Path | None:
    """The module :func:`load` would load (built for this code), or None."""
    return _find(module_name())


def load(fallback: Callable[[str], Callable[..., Any]]) -> dict[str, Callable[..., Any]]:
    """The guarded functions of the module built for this code (:func:`module_name`), by kernel
    name; empty when there is none, ``TENDRIL_AOT=0``, or it cannot be loaded (then numba serves
    every kernel, as without it).  ``fallback(name)`` gives the kernel that serves a call the
    module was not built for."""
    if os.environ.get("TENDRIL_AOT", "1") == "0":
        return {}
    so = built_module()
    if so is None:
        return {}
    name = so.name[:-len(_suffix())]
    try:
        exports = json.loads(so.with_name(name + ".json").read_text())["exports"]
        spec = importlib.util.spec_from_file_location(name, so)
        if spec is None or spec.loader is None:
            return {}
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return {k: guarded(k, [(getattr(module, e), args) for e, args in variants], fallback)
                for k, variants in exports.items()}
    except Exception as e:  # a damaged file: numba serves every kernel, as without it
        from ._jit import note

        note("aot", f"the ahead-of-time kernels in {so} could not be loaded ({type(e).__name__}: {e}); "
                    "using numba's cache instead (tendril compile rebuilds them)")
        return {}


def _test(i: int, arg: Sequence[Any]) -> str:
    """The Python expression that is true when argument ``a<i>`` has exactly the type ``arg``
    (:func:`_arg_spec`): the class, dtype, rank, alignment, layout, and writability where the
    kernel writes."""
    v = f"a{i}"
    if arg[0] != "array":
        return _SCALARS[arg[0]].format(v)
    _, dtype, ndim, layout, readonly = arg
    flags = ["aligned"] + {"C": ["c_contiguous"], "F": ["f_contiguous"]}.get(layout, []) + ([] if readonly else
                                                                                              ["writeable"])
    return (f"type({v}) is np.ndarray and {v}.ndim == {ndim} and {v}.dtype == DTYPES[{dtype!r}] and "
            f"(fl := {v}.flags).{flags[0]}" + "".join(f" and fl.{f}" for f in flags[1:]))


def guarded(name: str, variants: Sequence[tuple[Callable[..., Any], Sequence[Sequence[Any]]]],
            fallback: Callable[[str], Callable[..., Any]]) -> Callable[..., Any]:
    """The exported function of the first of ``variants`` = [(f, argument types), ...] whose types
    the arguments of a call have exactly, and ``fallback(name)`` (numba) for any other call.  The
    tests are written out as Python source for the signatures and compiled once (as
    :func:`collections.namedtuple` does): 1.9 us for the 17 arguments of ``shoot`` against 3.8 us
    for a loop over per-argument tests, next to a shot of about 40 us."""
    n = len(variants[0][1])
    unpack = f"        {''.join(f'a{i}, ' for i in range(n))}= a\n" if n else ""
    tests = "".join(f"        if {' and '.join(_test(i, a) for i, a in enumerate(args)) or 'True'}:\n"
                    f"            return f{k}(*a)\n" for k, (_, args) in enumerate(variants))
    source = (f"def {name}(*a):\n"
              f"    if len(a) == {n}:\n{unpack}{tests}"
              f"    return fallback(name)(*a)\n")
    namespace: dict[str, Any] = {"np": np, "DTYPES": _DTYPES, "fallback": fallback, "name": name}
    namespace.update({f"f{k}": f for k, (f, _) in enumerate(variants)})
    exec(compile(source, f"<guard of {name}>", "exec"), namespace)
    call: Callable[..., Any] = namespace[name]
    return call


def _arg_spec(t: Any) -> list[Any] | None:
    """A numba argument type as a JSON list, or None for a type a guard cannot check."""
    from numba.core import types

    if isinstance(t, types.Array) and str(t.dtype) in _DTYPES:
        return ["array", str(t.dtype), t.ndim, t.layout, not t.mutable]
    if isinstance(t, types.Boolean):
        return ["bool"]
    return [str(t)] if str(t) in _SCALARS else None


def _called_from_python(workload: Callable[[], None]) -> dict[str, tuple[Any, list[Any]]]:
    """The kernels that ``workload`` calls from Python, each with its numba dispatcher and the
    compiled signatures of those calls, in the order they first occur.  The workload runs twice:
    once to compile (or load) everything it needs, then with a recorder in place of every kernel in
    the Python namespaces (the compiled kernels call each other directly, so only calls from Python
    are recorded; a kernel called only from other kernels needs no export)."""
    import numba

    from . import _jit

    dispatchers = _jit.numba_dispatchers()
    workload()
    seen: dict[str, dict[tuple[Any, ...], None]] = {}

    def recorder(name: str, d: Any) -> Callable[..., Any]:
        def call(*a: Any) -> Any:
            seen.setdefault(name, {})[tuple(numba.typeof(x) for x in a)] = None
            return d(*a)

        return call

    try:
        _jit._install({name: recorder(name, d) for name, d in dispatchers.items()})
        workload()
    finally:
        _jit._install(dispatchers)
    return {name: (dispatchers[name], [dispatchers[name].overloads[t].signature for t in types
                                       if t in dispatchers[name].overloads])
            for name, types in seen.items()}


class AOTBuild:
    """What :func:`build` made: ``path`` of the module, the ``kernels`` in it, the number of
    ``signatures`` exported (a kernel called with several), ``seconds`` taken."""

    def __init__(self, path: Path, kernels: list[str], signatures: int, seconds: float) -> None:
        self.path, self.kernels, self.signatures, self.seconds = path, kernels, signatures, seconds

    def __repr__(self) -> str:
        return (f"AOTBuild({str(self.path)!r}, {len(self.kernels)} kernels, {self.signatures} signatures, "
                f"{self.seconds:.1f} s)")


def build(workload: Callable[[], None], where: Path | None = None) -> AOTBuild:
    """Compile the kernels that ``workload`` calls from Python into the module :func:`load` finds
    (in ``where``, default :func:`cache_dir`); raises RuntimeError when numba, its ahead-of-time
    compiler or a C compiler is missing, or no folder can be written."""
    t0 = time.perf_counter()

    try:
        with warnings.catch_warnings():  # "pending deprecation": the module docstring says why we use it
            warnings.simplefilter("ignore")
            from numba.pycc import CC
    except ImportError as e:
        raise RuntimeError(f"no ahead-of-time compiler: numba.pycc cannot be imported ({e}); the kernels "
                           "are still cached on disk after their first compilation") from e
    target = where or cache_dir()
    if target is None:
        raise RuntimeError("no writable folder for the compiled kernels: set NUMBA_CACHE_DIR to one")
    signatures = _called_from_python(workload)
    name = module_name()
    target.mkdir(parents=True, exist_ok=True)
    specs: dict[str, list[tuple[str, list[Any]]]] = {}
    with tempfile.TemporaryDirectory(dir=target, prefix=".build-") as tmp:
        cc = CC(name)
        cc.output_dir = tmp
        cc.verbose = False
        cc.target_cpu = "host" if host_cpu() else ""
        for kname, (d, sigs) in signatures.items():
            for sig in sigs:
                args = [_arg_spec(a) for a in sig.args]
                if any(a is None for a in args):
                    continue
                export = kname if kname not in specs else f"{kname}__{len(specs[kname])}"
                cc.export(export, sig)(d.py_func)
                specs.setdefault(kname, []).append((export, args))
        if not specs:
            raise RuntimeError("the workload called no kernel: nothing to compile")
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                cc.compile()
        except Exception as e:  # distutils: no C compiler, ...
            raise RuntimeError(f"the ahead-of-time compilation failed ({type(e).__name__}: {e}); "
                               "it needs a C compiler (gcc or clang)") from e
        built = next(Path(tmp).glob(name + "*" + _suffix()))
        meta = Path(tmp) / (name + ".json")
        meta.write_text(json.dumps({"exports": specs}, indent=0))
        os.replace(meta, target / meta.name)
        os.replace(built, target / (name + _suffix()))  # last: the module marks a complete build
    for old in target.glob(PREFIX + "*" + _suffix()):  # older code for this interpreter (not other Pythons')
        if not old.name.startswith(name):
            for stale in (old.with_name(old.name[:-len(_suffix())] + ".json"), old):
                with contextlib.suppress(OSError):
                    stale.unlink()
    return AOTBuild(target / (name + _suffix()), sorted(specs), sum(map(len, specs.values())),
                    time.perf_counter() - t0)
