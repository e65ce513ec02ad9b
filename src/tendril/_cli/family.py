"""``tendril family``: the family of perversions along the tension, written to CSV or JSON."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from .._io import write_text_atomic
from .._validate import ParameterError, check_real
from ..orbits.family import PARAMETERS, perversion_family
from ..orbits.perversion import METHODS
from .common import add_rod_options, check_out_path, emit, json_text, rod_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("family", help="the family of perversions from 0.02 K to 0.98 K (continuation)",
                       description="Perversions at N tensions whose asymptotic curvatures are evenly spaced "
                       "in [0.02 K, 0.98 K] (or at given tensions), by continuation (section 7, Figs. 21-22).")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--n", type=int, help="number of members (default 200)")
    g.add_argument("--tensions", help="comma-separated tensions instead of --n")
    g.add_argument("--values", help="with --parameter Gamma or Lambda: comma-separated values to continue through")
    p.add_argument("--parameter", choices=PARAMETERS, default="tension",
                   help="continued parameter (default tension; Gamma or Lambda at fixed --tension)")
    p.add_argument("--tension", type=float, help="the fixed tension of a Gamma or Lambda family")
    p.add_argument("--out", metavar="FILE", help="write the table to FILE (.csv or .json)")
    p.add_argument("--method", choices=METHODS, default="auto", help="solver (default auto)")
    p.add_argument("--tol", type=float, default=1e-10, help="target accuracy of each orbit (default 1e-10)")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    add_rod_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    tensions, values = _numbers("--tensions", args.tensions), _numbers("--values", args.values)
    if args.out is not None and not check_out_path("--out", args.out).lower().endswith((".csv", ".json")):
        raise ParameterError(f"--out = {args.out!r} must end in .csv or .json")
    check_real("--tol", args.tol, lo=1e-13, hi=1e-4, lo_closed=True, hi_closed=True)
    progress = None if args.quiet else _progress
    t0 = time.perf_counter()
    fam = perversion_family(rod, tensions, n=args.n, parameter=args.parameter, values=values, tension=args.tension,
                            method=args.method, tol=args.tol, progress=progress)
    elapsed = time.perf_counter() - t0
    if progress is not None:
        sys.stderr.write("\n")
    rows: dict[str, Any] = {**dict(fam.summary()), "time (s)": elapsed}
    if args.out is not None:
        if args.out.lower().endswith(".json"):  # standard JSON: NaN never written (allow_nan=False)
            write_text_atomic(args.out, json_text(fam.to_dict(), indent=1))
            rows["file"] = f"{args.out} (json)"
        else:
            rows["file"] = f"{args.out} ({fam.save(args.out)})"
    emit(args, f"Perversion family (K={rod.K:g}, Lambda={rod.Lambda:g}, Gamma={rod.Gamma:g})", rows)
    return 0


def _numbers(flag: str, text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        numbers = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ParameterError(f"{flag} = {text!r} is not a comma-separated list of numbers") from None
    if not numbers:
        raise ParameterError(f"{flag} = {text!r} is empty; valid: a comma-separated list of numbers")
    return [check_real(f"{flag}[{i}]", x) for i, x in enumerate(numbers)]


def _progress(done: int, total: int) -> None:
    width = 30
    filled = int(width * done / total)
    sys.stderr.write(f"\rfamily [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    sys.stderr.flush()
