"""Deferred compilation of the kernels: :func:`jit` registers a function, and the first call of any
kernel makes all of them ``numba.njit(nogil=True)`` dispatchers with an on-disk cache, each compiled
for the argument types of its first call, or loaded from the cache (machine code stored on disk: a
few seconds once, then a fraction of a second per process; a call compiles only what it reaches).  Without numba they run as
Python, correct but some 400 times slower (said once on stderr).  Hand-written because numba
compiles at decoration time otherwise, and ``import tendril`` must stay light.

Kernels call each other across the method modules; once compiled, every module's global that names
a registered kernel is replaced by its compiled version, so that numba resolves the compiled one.

When ``tendril compile`` has built the ahead-of-time module for this code (:mod:`._aot`), the first
kernel call installs its kernels instead, without importing numba; the first call of a kernel it
lacks, or with argument types it was not built for, makes every kernel numba's as above.

The cache (:class:`numba.core.caching.FunctionCache` with three more places to look and two guards):

* ``NUMBA_CACHE_DIR`` if set, else the ``__pycache__`` beside the kernels if it is writable (a
  source checkout or editable install), else tendril's folder in the user's cache directory
  (``$XDG_CACHE_HOME/tendril/numba``, by default ``~/.cache/tendril/numba``; the platform's
  equivalent elsewhere): a non-editable installation into a read-only site-packages caches there;
* else numba's own user-wide folder (``$XDG_CACHE_HOME/numba``), if writable;
* else a private folder ``<tempdir>/tendril-numba-<uid>`` (mode 0700, used only if it belongs to
  this user and nobody else may write it: it holds pickled machine code);
* else the ``__pycache__`` beside the kernels read-only: a cache built at installation is still
  used, and what it lacks is compiled in memory (one stderr line says so); with no cache at all
  everything is compiled in memory (one line).
* Wherever the cache is written, a read-only ``__pycache__`` beside the kernels is looked at too
  (a system installation's pre-built cache serves every user).
* Compiling takes seconds (a cache miss of one of the :data:`ANNOUNCED` kernels): if it is still
  going on after a second, one stderr line says so and for how long (:data:`COMPILE_ESTIMATE_S`);
  small kernels compiled on their own say nothing.
* A cache entry that cannot be read (a truncated or garbage ``.nbi``/``.nbc``: EOFError,
  UnpicklingError, ...) is dropped and recompiled, with one stderr line; a cache that cannot be
  written (disk full) is switched off for that kernel, with one line.

numba's internals used: ``FunctionCache`` and its ``_impl_class``/``_locator_classes``,
``IndexDataCacheFile`` and the dispatcher's ``_cache`` (what ``enable_caching()`` sets).  If they are
not as expected, the kernels fall back to ``numba.njit(cache=True)`` and then to no cache at all.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import inspect
import os
import stat
import sys
import tempfile
import threading
from collections.abc import Callable
from types import ModuleType
from typing import Any

__all__ = ["jit", "compile_all", "numba_dispatchers", "note", "user_cache_root", "COMPILE_ESTIMATE_S", "ANNOUNCED"]

#: What compiling the kernels of one solve into an empty cache takes (seconds, shooting then
#: collocation, on a 2-core machine: benchmarks/perversion.py); said in the compile message.
COMPILE_ESTIMATE_S = (8, 5)

#: seconds a compilation may run before the message is written
_COMPILE_NOTE_AFTER_S = 1.0

#: The kernels through which a solve first compiles (shooting, the dense output, collocation): a miss
#: of one of them arms the compile message; the small kernels compiled on their own (a second or less)
#: never do, nor a compilation that another line already announces (an unreadable cache entry, a
#: read-only cache).
ANNOUNCED = {"shoot", "shoot_labels", "dop853", "hermite_coefficients", "linearise_clamped", "gauss_newton_generic",
             "gauss_newton_kirchhoff"}

#: the registered kernels, as (module name, function name, Python function)
_KERNELS: list[tuple[str, str, Callable[..., Any]]] = []
_COMPILED: dict[str, Any] = {}
#: not empty once :func:`compile_all` has run (every kernel is then numba's, or Python without numba)
_NUMBA_STAGE: list[bool] = []
_LOCK = threading.RLock()
_NOTED: set[str] = set()


def note(key: str, message: str) -> None:
    """Write ``message`` as one line on stderr, once per process for each ``key``."""
    if key in _NOTED:
        return
    _NOTED.add(key)
    try:
        sys.stderr.write("tendril: " + " ".join(message.split()) + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # stderr closed: nothing to tell
        pass


def jit(f: Callable[..., Any]) -> Callable[..., Any]:
    """Register ``f`` as a kernel; the returned wrapper compiles all kernels on its first call."""
    _KERNELS.append((f.__module__, f.__name__, f))

    @functools.wraps(f)
    def first_call(*args: Any) -> Any:
        return (_COMPILED.get(f.__name__) or _first(f.__name__))(*args)

    first_call.py_func = f  # type: ignore[attr-defined]
    first_call.is_kernel = True  # type: ignore[attr-defined]
    return first_call


def _first(name: str) -> Any:
    """The kernel ``name`` at its first call: from the ahead-of-time module (:mod:`._aot`) when one
    is built for this code and has it, else from numba (:func:`compile_all`)."""
    with _LOCK:
        if not _COMPILED and _package().HAVE_NUMBA:
            from . import _aot

            _install(_aot.load(_numba_kernel))
        if name not in _COMPILED:
            compile_all()
        return _COMPILED[name]


def _numba_kernel(name: str) -> Any:
    """The numba dispatcher of kernel ``name`` (for a call the ahead-of-time module was not built for)."""
    compile_all()
    return _COMPILED[name]


def _package() -> ModuleType:
    return sys.modules[__name__.rpartition(".")[0]]


def _install(compiled: dict[str, Any]) -> None:
    """Make ``compiled`` the kernels of those names, in their modules and in the package."""
    python = {name: f for _, name, f in _KERNELS}
    for name, k in compiled.items():
        k.is_kernel = True  # replaced again by compile_all
        if not hasattr(k, "py_func"):  # an ahead-of-time kernel: its Python source, as numba's have
            k.py_func = python[name]
    package = _package()
    for mod in {m for m, _, _ in _KERNELS} | {package.__name__}:
        ns = vars(sys.modules[mod])
        for key, value in list(ns.items()):
            if getattr(value, "is_kernel", False) and key in compiled:
                ns[key] = compiled[key]
    _COMPILED.update(compiled)


def compile_all() -> None:
    """Replace every registered kernel, in its module and in every module that imported it, by
    ``numba.njit(nogil=True)`` of itself with the cache described in the module docstring (or by
    itself without numba), the ahead-of-time ones too."""
    if _NUMBA_STAGE:
        return
    with _LOCK:
        if _NUMBA_STAGE:
            return
        numba = _import_numba(_package())
        compiled: dict[str, Any] = {}
        if numba is None:
            compiled = {name: f for _, name, f in _KERNELS}
        else:
            make_cache = _cache_factory(numba)
            for _, name, f in _KERNELS:
                compiled[name] = _compile(numba, f, make_cache)
        _install(compiled)
        _NUMBA_STAGE.append(True)


def numba_dispatchers() -> dict[str, Any]:
    """The numba dispatchers of all kernels by name (compiling them first: :func:`compile_all`);
    empty without numba."""
    compile_all()
    return {name: k for name, k in _COMPILED.items() if hasattr(k, "nopython_signatures")}


def _import_numba(package: ModuleType) -> ModuleType | None:
    """numba, or None (with one stderr line unless the caller switched it off: HAVE_NUMBA = False
    with numba installed)."""
    if not package.HAVE_NUMBA:
        if importlib.util.find_spec("numba") is None:
            note("no-numba", "numba is not installed: the compiled kernels run as plain Python, some 400 times "
                             "slower (numba is a dependency of tendril-rods: pip install numba)")
        return None
    try:
        return importlib.import_module("numba")
    except Exception as e:  # a broken installation (e.g. built for another NumPy)
        note("no-numba", f"numba cannot be imported ({type(e).__name__}: {e}): the compiled kernels run as "
                         "plain Python, some 400 times slower (reinstall numba: pip install --force-reinstall numba)")
        return None


def _compile(numba: ModuleType, f: Callable[..., Any], make_cache: Callable[[Callable[..., Any]], Any] | None) -> Any:
    if make_cache is None:  # numba's own cache; without any cache folder, none
        try:
            return numba.njit(cache=True, nogil=True)(f)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            note("in-memory", f"compiling kernels in memory (again in every run): no writable cache folder "
                              f"({_tried()}); set NUMBA_CACHE_DIR to a writable folder")
            return numba.njit(nogil=True)(f)
    d = numba.njit(nogil=True)(f)
    cache = make_cache(f)
    if cache is not None:
        d._cache = cache  # what Dispatcher.enable_caching() does, with our cache class
    return d


def _in_tree_dir(f: Callable[..., Any]) -> str:
    return os.path.join(os.path.dirname(os.path.abspath(inspect.getfile(f))), "__pycache__")


def _private_temp_root() -> str | None:
    """``<tempdir>/tendril-numba-<uid>``, created 0700; None unless it is a real folder of this user
    that only this user can write (a folder another user made there could hand us machine code)."""
    try:
        root = os.path.join(tempfile.gettempdir(), f"tendril-numba-{os.getuid()}")
        os.makedirs(root, mode=0o700, exist_ok=True)
        st = os.lstat(root)
    except (OSError, AttributeError):  # no usable temporary folder (or no getuid)
        return None
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022:
        return None
    return root


def user_cache_root() -> str:
    """tendril's folder for compiled kernels in the user's cache directory: ``$XDG_CACHE_HOME/tendril/numba``
    (``~/.cache/tendril/numba`` without it; the platform's user cache folder on macOS and Windows)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if os.name == "posix" and sys.platform != "darwin":
        base = xdg if os.path.isabs(xdg) else os.path.join(os.path.expanduser("~"), ".cache")
        return os.path.join(base, "tendril", "numba")
    from numba.misc.appdirs import AppDirs  # macOS, Windows: numba's own rules for the platform

    return os.path.join(AppDirs(appname="tendril", appauthor=False).user_cache_dir, "numba")


class _CompileNote:
    """The one stderr line for a compilation that takes long: armed at a cache miss, written by a timer
    after :data:`_COMPILE_NOTE_AFTER_S` unless every compilation begun since has been saved (nested:
    a kernel's callees are compiled, and saved, inside its own compilation)."""

    def __init__(self) -> None:
        self.depth = 0
        self.timer: threading.Timer | None = None
        self.where = ""

    def begin(self, where: str, announce: bool = True) -> None:
        with _LOCK:
            self.depth += 1
            self.where = where
            if announce and self.timer is None and not _NOTED & {"compile", "corrupt", "in-memory"}:
                self.timer = threading.Timer(_COMPILE_NOTE_AFTER_S, self._say)
                self.timer.daemon = True
                self.timer.start()

    def end(self) -> None:
        with _LOCK:
            self.depth = max(0, self.depth - 1)
            if self.depth == 0 and self.timer is not None:
                self.timer.cancel()
                self.timer = None

    def _say(self) -> None:
        if _NOTED & {"corrupt", "in-memory"}:
            return
        shoot, colloc = COMPILE_ESTIMATE_S
        note("compile", f"compiling the solver kernels once, ~{shoot} s (~{colloc} s more for collocation); later "
                        f"runs load them from the cache in {self.where} ('tendril compile' also builds them ahead of time, "
                        "for a faster start)")


_COMPILING = _CompileNote()


def _cache_factory(numba: ModuleType) -> Callable[[Callable[..., Any]], Any] | None:
    """A function ``f -> cache`` for the dispatcher of ``f`` (None for no cache), or None when
    numba's caching internals are not as expected (then plain ``cache=True``)."""
    try:
        from numba.core import caching
        base_impl = caching.CompileResultCacheImpl
        locators = list(base_impl._locator_classes)
        for name in ("FunctionCache", "IndexDataCacheFile", "InTreeCacheLocator", "UserProvidedCacheLocator"):
            getattr(caching, name)
    except (ImportError, AttributeError):
        return None

    class RootLocator(caching.UserProvidedCacheLocator):
        """A cache under the folder :meth:`root` (None: not available), used if it can be created."""

        @staticmethod
        def root() -> str | None:
            raise NotImplementedError

        def __init__(self, py_func: Callable[..., Any], py_file: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.path.join(self.root() or "", self.get_suitable_cache_subpath(py_file))

        @classmethod
        def from_function(cls, py_func: Callable[..., Any], py_file: str) -> Any:
            if not os.path.exists(py_file) or cls.root() is None:
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    class PrivateTempLocator(RootLocator):
        """The private temporary folder (see :func:`_private_temp_root`)."""

        root = staticmethod(_private_temp_root)

    class UserCacheLocator(RootLocator):
        """tendril's folder in the user's cache directory (:func:`user_cache_root`), if writable."""

        root = staticmethod(user_cache_root)

    class ReadOnlyInTreeLocator(caching.InTreeCacheLocator):
        """The ``__pycache__`` beside the source, only read (it exists, but this user cannot write it)."""

        def ensure_cache_path(self) -> None:
            path = self.get_cache_path()
            if not (os.path.isdir(path) and os.access(path, os.R_OK | os.X_OK)):
                raise OSError(f"{path} is not a readable folder")

    class Impl(base_impl):  # type: ignore[misc,valid-type]
        # after NUMBA_CACHE_DIR and a writable __pycache__, before numba's user-wide folder
        _at = locators.index(caching.InTreeCacheLocator) + 1 if caching.InTreeCacheLocator in locators else 0
        _locator_classes = [*locators[:_at], UserCacheLocator, *locators[_at:], PrivateTempLocator,
                            ReadOnlyInTreeLocator]

    class Cache(caching.FunctionCache):
        """numba's per-function cache that also reads a read-only pre-built cache beside the source,
        recompiles what it cannot read and never fails a computation for want of a cache."""

        _impl_class = Impl

        def __init__(self, py_func: Callable[..., Any]) -> None:
            super().__init__(py_func)
            self._read_only = isinstance(self._impl.locator, ReadOnlyInTreeLocator)
            self._seed: Any = None
            in_tree = _in_tree_dir(py_func)
            if not self._read_only and os.path.isdir(in_tree) \
                    and os.path.realpath(in_tree) != os.path.realpath(self._cache_path):
                self._seed = caching.IndexDataCacheFile(in_tree, self._impl.filename_base,
                                                        self._impl.locator.get_source_stamp())

        def load_overload(self, sig: Any, target_context: Any) -> Any:
            try:
                data = super().load_overload(sig, target_context)
            except Exception as e:
                data = None
                _unreadable(self._cache_path, e)
                try:
                    self._cache_file.flush()  # an empty index: the recompiled code replaces the entry
                except OSError:
                    self.disable()
            if data is None and self._seed is not None and self._enabled:
                try:
                    target_context.refresh()
                    found = self._seed.load(self._index_key(sig, target_context.codegen()))
                    data = None if found is None else self._impl.rebuild(target_context, found)
                except Exception as e:
                    data, self._seed = None, None
                    _unreadable(_in_tree_dir(self._py_func), e, replaced=False)
            if data is None:  # numba compiles it now, then saves it (save_overload)
                _COMPILING.begin(self._cache_path, announce=not self._read_only
                                 and getattr(self._py_func, "__name__", "") in ANNOUNCED)
            return data

        def save_overload(self, sig: Any, data: Any) -> None:
            try:
                self._save(sig, data)
            finally:
                _COMPILING.end()

        def _save(self, sig: Any, data: Any) -> None:
            if self._read_only:
                note("in-memory", f"compiling kernels in memory (again in every run): the cache beside them "
                                  f"({self._cache_path}) is read-only and there is no writable folder for it "
                                  f"({_tried()}); set NUMBA_CACHE_DIR to a writable folder")
                return
            try:
                super().save_overload(sig, data)
            except Exception as e:
                self.disable()
                note("no-save", f"cannot write the compiled-kernel cache in {self._cache_path} "
                                f"({type(e).__name__}: {e}); compiling in memory instead")

    def make(f: Callable[..., Any]) -> Any:
        try:
            try:
                return Cache(f)
            except RuntimeError:
                raise
            except Exception:  # numba's internals changed: its own cache, as with cache=True
                return caching.FunctionCache(f)
        except RuntimeError:  # numba: "cannot cache function ...: no locator available"
            note("in-memory", f"compiling kernels in memory (again in every run): no readable or writable "
                              f"cache folder ({_tried()}); set NUMBA_CACHE_DIR to a writable folder")
            return None

    return make


def _unreadable(path: str, e: BaseException, replaced: bool = True) -> None:
    note("corrupt", f"the compiled-kernel cache in {path} could not be read ({type(e).__name__}: "
                    f"{' '.join(str(e).split())[:120]}); recompiling (a few seconds)"
                    + (" and replacing it" if replaced else ", cached in the writable folder instead"))


def _tried() -> str:
    """The places looked at, for the messages."""
    user, given, temp = "the user cache folder", "", "the temporary folder"
    try:
        from numba import config
        from numba.misc.appdirs import AppDirs

        user = AppDirs(appname="numba", appauthor=False).user_cache_dir
        given = getattr(config, "CACHE_DIR", "")
        temp = os.path.join(tempfile.gettempdir(), f"tendril-numba-{os.getuid()}")
    except Exception:  # only for the message
        pass
    places = ([f"NUMBA_CACHE_DIR={given}"] if given else []) + ["the kernels' __pycache__", user, temp]
    return "tried " + ", ".join(places)
