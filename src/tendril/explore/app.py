"""The explorer's web application (Starlette): one static page, its script and Plotly (served from the
installed ``plotly`` package, never a CDN), and a small JSON API over the computing process
(:mod:`tendril.explore.worker`).

Routes: ``/`` the page; ``/static/...`` its files; ``/api/presets``; ``/api/view?<state>`` everything
one view draws; ``/api/download/{csv,json,stl,obj}?<state>`` the files.  ``<state>`` is the page's
query string (:mod:`tendril.explore.params`), checked here before it is queued.

Requests are coalesced per client: the page sends ``X-Tendril-Client`` (a random id) and
``X-Tendril-Seq`` (increasing); a view request still waiting for the computing process when a newer
one of the same client arrives is answered 409 (superseded) without being computed.  Answers: 200,
400 (bad parameter: the validator's message), 409 (superseded), 422 (the solver did not converge),
504 (past the time limit), 500 (the computing process failed).  A view's answer carries a
``Server-Timing`` header (``app``: milliseconds from the request to its answer in the server).
"""

from __future__ import annotations

import asyncio
import importlib.util
import time
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from .._validate import ConvergenceError, ParameterError
from .compute import DOWNLOADS
from .params import PRESETS, parse_view
from .worker import TimeLimitExceeded, Worker, WorkerFailed

__all__ = ["make_app", "STATIC", "DEFAULT_TIME_LIMIT", "plotly_js"]

STATIC = Path(__file__).parent / "static"
#: Seconds one request may compute (a finite rod solved from the straight state takes ~1 s, more under load).
DEFAULT_TIME_LIMIT = 30.0
#: Pages whose latest request number is remembered (for coalescing).
MAX_CLIENTS = 1000
#: Longest query string accepted (a view needs about 100 characters).
MAX_QUERY = 2000
#: The page may load only its own files and talk only to its own server (so nothing comes from the
#: network); Plotly's WebGL code needs 'unsafe-eval', its styles 'unsafe-inline'.
CSP = ("default-src 'self'; script-src 'self' 'unsafe-eval'; style-src 'self' 'unsafe-inline'; "
       "img-src 'self' data: blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'")


def plotly_js() -> Path:
    """plotly.min.js of the installed plotly package (the ``explore`` extra), found without importing it."""
    spec = importlib.util.find_spec("plotly")
    if spec is None or spec.origin is None:
        raise FileNotFoundError("the plotly package is not installed: pip install 'tendril-rods[explore]'")
    path = Path(spec.origin).parent / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise FileNotFoundError(f"plotly.min.js is missing from the plotly package at {path}; reinstall plotly")
    return path


def _query(request: Any) -> dict[str, str]:
    if len(request.url.query) > MAX_QUERY:
        raise ParameterError(f"the query string has {len(request.url.query)} characters; valid: at most {MAX_QUERY}")
    q: dict[str, str] = {}
    for k, v in request.query_params.multi_items():
        if k in q:
            raise ParameterError(f"parameter {k!r} is given twice")
        q[k] = v
    return q


def make_app(*, time_limit: float = DEFAULT_TIME_LIMIT, allowed_hosts: tuple[str, ...] = ("127.0.0.1", "localhost")) -> Any:
    """The Starlette application; ``time_limit`` seconds per request, ``allowed_hosts`` the Host headers
    it answers (a page of another site that resolves its name to 127.0.0.1 is refused: DNS rebinding)."""
    from starlette.applications import Starlette
    from starlette.middleware import Middleware
    from starlette.middleware.trustedhost import TrustedHostMiddleware
    from starlette.requests import Request
    from starlette.responses import FileResponse, JSONResponse, Response
    from starlette.routing import Mount, Route
    from starlette.staticfiles import StaticFiles

    worker = Worker(time_limit)
    lock = asyncio.Lock()
    latest: dict[str, int] = {}
    stats = {"computed": 0, "superseded": 0}

    def error(status: int, kind: str, message: str) -> JSONResponse:
        return JSONResponse({"error": kind, "message": message}, status_code=status)

    async def compute(kind: str, q: dict[str, str], client: str | None, seq: int) -> bytes | JSONResponse:
        from anyio import to_thread

        async with lock:
            if client is not None and latest.get(client, seq) > seq:
                stats["superseded"] += 1
                return error(409, "superseded", "a newer request of this page replaced this one")
            stats["computed"] += 1
            try:
                return await to_thread.run_sync(worker.call, kind, q)
            except ParameterError as e:
                return error(400, "parameter", str(e))
            except ConvergenceError as e:
                return error(422, "convergence", str(e))
            except TimeLimitExceeded as e:
                return error(504, "time limit", str(e))
            except WorkerFailed as e:
                return error(500, "internal", str(e))

    def checked(request: Request) -> dict[str, str]:
        q = _query(request)
        view = parse_view(q)  # the API's validators, before anything is queued
        return {k: repr(v) if isinstance(v, float) else str(v) for k, v in view.query.items()}

    async def page(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", headers={"Content-Security-Policy": CSP})

    async def plotly(request: Request) -> Response:
        return FileResponse(plotly_js(), media_type="text/javascript", headers={"Cache-Control": "max-age=86400"})

    async def presets(request: Request) -> Response:
        return JSONResponse({k: {"label": label, "query": q} for k, (label, q) in PRESETS.items()})

    async def view(request: Request) -> Response:
        t0 = time.perf_counter()
        try:
            q = checked(request)
            client = request.headers.get("x-tendril-client")
            seq = int(request.headers.get("x-tendril-seq", "0"))
        except ParameterError as e:
            return error(400, "parameter", str(e))
        except ValueError:
            return error(400, "parameter", "X-Tendril-Seq must be an integer")
        if client is not None:
            if len(latest) > MAX_CLIENTS:  # forget the oldest pages
                for old in list(latest)[: MAX_CLIENTS // 2]:
                    del latest[old]
            latest[client] = max(latest.pop(client, seq), seq)
        out = await compute("view", q, client, seq)
        if isinstance(out, JSONResponse):
            return out
        # the time from the request to its answer in this process (the browser's Resource Timing shows it)
        timing = f"app;dur={1e3 * (time.perf_counter() - t0):.2f}"
        return Response(out, media_type="application/json", headers={"Server-Timing": timing})

    async def download(request: Request) -> Response:
        fmt = request.path_params["fmt"]
        if fmt not in DOWNLOADS:
            return error(404, "parameter", f"no download {fmt!r}; valid: {', '.join(DOWNLOADS)}")
        try:
            q = checked(request)
        except ParameterError as e:
            return error(400, "parameter", str(e))
        out = await compute(fmt, q, None, 0)
        if isinstance(out, JSONResponse):
            return out
        media, name = DOWNLOADS[fmt]
        return Response(out, media_type=media, headers={"Content-Disposition": f'attachment; filename="{name}"'})

    async def no_icon(request: Request) -> Response:
        return Response(status_code=204)

    @asynccontextmanager
    async def lifespan(app: Any) -> Any:
        worker.start()  # loads tendril's kernels while the browser opens the page
        try:
            yield
        finally:
            worker.close()

    routes = [
        Route("/", page), Route("/static/plotly.min.js", plotly),
        Route("/api/presets", presets), Route("/api/view", view), Route("/api/download/{fmt}", download),
        Route("/favicon.ico", no_icon),
        Mount("/static", app=StaticFiles(directory=STATIC), name="static"),
    ]
    middleware = [] if "*" in allowed_hosts else [Middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts))]
    app = Starlette(routes=routes, middleware=middleware, lifespan=lifespan)
    app.state.worker, app.state.stats = worker, stats
    return app

