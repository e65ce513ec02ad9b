"""``tendril explore``: the interactive explorer in the browser (issue 14)."""

from __future__ import annotations

import argparse
import importlib.util
import sys

from .._validate import ParameterError
from ..explore.app import DEFAULT_TIME_LIMIT
from ..explore.server import DEFAULT_PORT, LOCALHOST, serve

#: The packages of the 'explore' extra.
EXTRA = ("starlette", "uvicorn", "plotly")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("explore", help="the interactive explorer in the browser",
                       description="Serve the explorer on 127.0.0.1 and open it in the browser: sliders for "
                       "Gamma (or the Poisson ratio), Lambda, the tension (or mu, or the extension) and the rod "
                       "diameter; the 3-D rod, the curvature-torsion plane, the profiles and the spring law; "
                       "downloads. Works offline. Needs the 'explore' extra (starlette, uvicorn, plotly).")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; 0: a free one)")
    p.add_argument("--host", default=LOCALHOST,
                   help=f"address to listen on (default {LOCALHOST}, this machine only; another one warns)")
    p.add_argument("--no-browser", action="store_true", help="do not open the page in the browser")
    p.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT,
                   help=f"seconds one request may compute (default {DEFAULT_TIME_LIMIT:g})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    missing = [m for m in EXTRA if importlib.util.find_spec(m) is None]
    if missing:
        raise ParameterError(f"tendril explore needs the 'explore' extra ({', '.join(missing)} missing): "
                             "pip install 'tendril-rods[explore]'")
    try:
        serve(args.port, host=args.host, open_browser=not args.no_browser, time_limit=args.time_limit)
    except KeyboardInterrupt:  # Ctrl-C is how a server is stopped: not a failure
        print("tendril explore: stopped", file=sys.stderr)
    return 0
