"""Running the explorer: :func:`serve` binds 127.0.0.1 (another host only when asked, with a
warning), serves the application with uvicorn and opens the page in the browser."""

from __future__ import annotations

import socket
import threading
import warnings
import webbrowser

from .._validate import ParameterError, check_int, check_real
from .app import DEFAULT_TIME_LIMIT, make_app

__all__ = ["serve", "bind", "LOCALHOST", "DEFAULT_PORT"]

LOCALHOST = "127.0.0.1"
DEFAULT_PORT = 8765


def bind(host: str, port: int) -> socket.socket:
    """A listening socket on (host, port) (port 0: a free one); :class:`ParameterError` when the port
    is taken or the host is not an address of this machine."""
    port = check_int("port", port, lo=0, hi=65535)
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as e:
        sock.close()
        raise ParameterError(f"cannot listen on {host}:{port} ({e.strerror}); choose another --port "
                             "(0 picks a free one) or --host") from None
    sock.listen(128)
    return sock


def serve(port: int = DEFAULT_PORT, *, host: str = LOCALHOST, open_browser: bool = True,
          time_limit: float = DEFAULT_TIME_LIMIT, announce: bool = True) -> None:
    """Serve the explorer until interrupted (Ctrl-C).  ``host`` other than 127.0.0.1 warns: the page
    then answers anyone who can reach that address.  ``time_limit``: seconds per request (0.1 to 600)."""
    import uvicorn

    time_limit = check_real("time_limit", time_limit, lo=0.1, hi=600.0, lo_closed=True, hi_closed=True)
    if host != LOCALHOST:
        warnings.warn(f"serving on {host}, not only on this machine ({LOCALHOST}): anyone who can reach {host} "
                      "can use the explorer and its computing time", stacklevel=2)
    sock = bind(host, port)
    port = sock.getsockname()[1]
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{LOCALHOST if host in ('0.0.0.0', '::') else shown}:{port}/"
    allowed = ("127.0.0.1", "localhost") if host == LOCALHOST else ("*",)
    app = make_app(time_limit=time_limit, allowed_hosts=allowed)
    config = uvicorn.Config(app, log_level="warning", lifespan="on")
    server = uvicorn.Server(config)
    if announce:
        print(f"tendril explore: {url} (Ctrl-C to stop)", flush=True)
    if open_browser:
        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
