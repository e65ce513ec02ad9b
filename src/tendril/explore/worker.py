"""The explorer's computing process: one child process (``spawn``) holding an
:class:`tendril.explore.compute.Explorer` (and so its warm-start orbits), fed one request at a time
through a pipe.  A request that runs past the time limit is stopped by ending the process; the next
request starts a fresh one.  The server never computes in its own process, so a slow or failing
solve cannot block or break it.
"""

from __future__ import annotations

import json
import multiprocessing
import threading
from multiprocessing.connection import Connection
from typing import Any

from .._validate import ConvergenceError, ParameterError

__all__ = ["Worker", "TimeLimitExceeded", "WorkerFailed", "STARTUP_LIMIT"]

#: Seconds a fresh process may take to import tendril and load its compiled kernels.
STARTUP_LIMIT = 120.0


class TimeLimitExceeded(RuntimeError):
    """A request ran past the time limit (its process was ended)."""


class WorkerFailed(RuntimeError):
    """The computing process ended without an answer (it was restarted)."""


def _serve(conn: Connection) -> None:
    """The child's loop: ("view" | download format, query) in; ("ok", bytes) or (error kind, message) out."""
    from .compute import Explorer
    from .params import parse_view

    explorer = Explorer()
    explorer.view(parse_view({}))  # load the compiled kernels and start the warm-start list
    conn.send(("ready", b""))
    while True:
        try:
            kind, query = conn.recv()
        except (EOFError, OSError):
            return
        try:
            view = parse_view(query)
            data = json.dumps(explorer.view(view), allow_nan=False).encode() if kind == "view" \
                else explorer.download(view, kind)
            conn.send(("ok", data))
        except ParameterError as e:
            conn.send(("parameter", str(e)))
        except ConvergenceError as e:
            conn.send(("convergence", f"{e} [{e.status.name}]"))
        except MemoryError:
            conn.send(("internal", "out of memory"))
        except Exception as e:  # a bug: the page shows it, the server goes on
            conn.send(("internal", f"{type(e).__name__}: {e}"))


class Worker:
    """The computing process seen from the server: :meth:`call` sends one request and waits at most
    ``time_limit`` seconds for its answer (thread-safe: one request at a time)."""

    def __init__(self, time_limit: float) -> None:
        self.time_limit = time_limit
        self._lock = threading.Lock()
        self._proc: Any = None
        self._conn: Connection | None = None
        self._ready = False
        self.starts = 0

    def start(self) -> None:
        """Start the process (if none runs) without waiting for it to be ready."""
        if self._proc is not None and self._proc.is_alive():
            return
        ctx = multiprocessing.get_context("spawn")
        parent, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child,), name="tendril-explore-worker", daemon=True)
        self._proc.start()
        child.close()
        self._conn, self._ready = parent, False
        self.starts += 1

    def close(self) -> None:
        """End the process."""
        if self._conn is not None:
            self._conn.close()
        if self._proc is not None:
            self._proc.kill()
            self._proc.join(5)
        self._proc = self._conn = None
        self._ready = False

    def _receive(self, limit: float, what: str) -> tuple[str, Any]:
        assert self._conn is not None
        try:
            if self._conn.poll(limit):
                msg: tuple[str, Any] = self._conn.recv()
                return msg
        except (EOFError, OSError):
            self.close()
            raise WorkerFailed(f"the computing process ended during {what} (restarted for the next request)") from None
        self.close()
        raise TimeLimitExceeded(what)

    def call(self, kind: str, query: dict[str, str]) -> bytes:
        """The answer to ``(kind, query)``; :class:`ParameterError`, :class:`ConvergenceError`,
        :class:`TimeLimitExceeded` or :class:`WorkerFailed` otherwise."""
        with self._lock:
            self.start()
            if not self._ready:
                status, _ = self._receive(STARTUP_LIMIT, "start-up")
                self._ready = status == "ready"
            assert self._conn is not None
            try:
                self._conn.send((kind, query))
            except (BrokenPipeError, OSError):
                self.close()
                raise WorkerFailed("the computing process had ended (restarted for the next request)") from None
            try:
                status, payload = self._receive(self.time_limit, "the request")
            except TimeLimitExceeded:
                raise TimeLimitExceeded(
                    f"the computation took longer than the time limit of {self.time_limit:g} s and was stopped; "
                    "try a tension farther from K^2/Gamma or from 0, or start with a larger --time-limit") from None
        if status == "ok":
            data: bytes = payload
            return data
        if status == "parameter":
            raise ParameterError(payload)
        if status == "convergence":
            raise ConvergenceError(payload)
        raise WorkerFailed(f"internal error in the computation: {payload} (a bug in tendril, please report it)")
