"""``tendril family``: the family of perversions along the tension (or Gamma, Lambda), written to CSV or JSON."""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._validate import ParameterError, check_real
from ..model.rod import SI_UNITS
from ..orbits.family import PARAMETERS, Family, perversion_family
from ..orbits.perversion import METHODS
from ..orbits.vocabulary import DIMENSIONS
from .common import (
    Q,
    add_material_options,
    add_rod_options,
    check_out_path,
    display,
    emit,
    json_text,
    print_json,
    print_table,
    progress_bar,
    rod_from_args,
)
from .common import format_value as fmt

#: the columns of the members' table the command prints (all columns are in --out and --json)
SHOWN = ("T", "kappa", "width", "width_smooth", "length_excess", "max_kappa3", "self_intersecting", "method", "drift")
#: the kind of quantity of the rows of Family.summary() that have one
SUMMARY_KINDS = {"kappa range": "curvature", "width range": "length", "length excess range": "length",
                 "max kappa3": "curvature"}
#: the vocabulary key of the summary rows that are a column's worst value (for their rounding)
SUMMARY_KEYS = {"max first-integral drift": "drift", "max end distance": "end_distance",
                "max connection residual": "connection_residual"}
#: at most this many members are printed (evenly spaced; the whole table goes to --out / --json)
MAX_ROWS = 25


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("family", help="the family of perversions from 0.02 K to 0.98 K (continuation)",
                       description="Perversions at N tensions whose asymptotic curvatures are evenly spaced "
                       "in [0.02 K, 0.98 K] (or at given tensions), by continuation (section 7, Figs. 21-22); "
                       "the table flags the members whose centerline passes through itself.")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--n", type=int, help="number of members (default 200)")
    g.add_argument("--tensions", help="comma-separated tensions instead of --n (N with SI input)")
    g.add_argument("--values", help="with --parameter Gamma or Lambda: comma-separated values to continue through")
    p.add_argument("--parameter", choices=PARAMETERS, default="tension",
                   help="continued parameter (default tension; Gamma or Lambda at fixed --tension, scaled units)")
    p.add_argument("--tension", type=float, help="the fixed tension of a Gamma or Lambda family")
    p.add_argument("--out", metavar="FILE", help="write the table to FILE (.csv or .json; the JSON is what --json prints)")
    p.add_argument("--method", choices=METHODS, default="auto", help="solver (default auto)")
    p.add_argument("--tol", type=float, default=1e-10, help="target accuracy of each orbit (default 1e-10)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    tensions, values = _numbers("--tensions", args.tensions), _numbers("--values", args.values)
    if args.out is not None and not check_out_path("--out", args.out).lower().endswith((".csv", ".json")):
        raise ParameterError(f"--out = {args.out!r} must end in .csv or .json")
    check_real("--tol", args.tol, lo=1e-13, hi=1e-4, lo_closed=True, hi_closed=True)
    if rod.scales is not None:
        if args.parameter != "tension":
            raise ParameterError(f"--parameter {args.parameter} with SI material input: the material fixes Gamma "
                                 "and Lambda; continue in tension, or give --K --Lambda --Gamma (scaled units)")
        if tensions is not None:
            tensions = [rod.scales.from_si(t, "force") for t in tensions]
    t0 = time.perf_counter()
    with progress_bar("family", quiet=args.quiet) as update:
        fam = perversion_family(rod, tensions, n=args.n, parameter=args.parameter, values=values,
                                tension=args.tension, method=args.method, tol=args.tol,
                                progress=lambda done, total: update(done, total))
    elapsed = time.perf_counter() - t0
    doc = _document(fam, rod)
    rows: list[Q] = [Q(SUMMARY_KEYS.get(k, k), v, kind=SUMMARY_KINDS.get(k), label=k) for k, v in fam.summary()]
    rows.append(Q("time_s", elapsed, label="time (s)"))
    if args.out is not None:
        if args.out.lower().endswith(".json"):  # standard JSON: NaN never written (allow_nan=False)
            write_text_atomic(args.out, json_text(doc, indent=1))
            rows.append(Q("file", f"{args.out} (json)"))
        else:
            rows.append(Q("file", f"{args.out} ({fam.save(args.out)})"))
    if args.json:
        print_json(doc)
        return 0
    emit(args, f"Perversion family {_header(fam, rod)}", rows, rod=rod)
    _members_table(fam, rod)
    return 0


def _header(fam: Family, rod: Any) -> str:
    """What was continued, with the rod's fixed parameters (the swept one as its range)."""
    fixed = {"K": rod.K, "Lambda": rod.Lambda, "Gamma": rod.Gamma}
    if fam.parameter == "tension":
        return f"in tension (K={rod.K:g}, Lambda={rod.Lambda:.6g}, Gamma={rod.Gamma:.6g})"
    v = fam.values
    rest = ", ".join(f"{k}={x:.6g}" for k, x in fixed.items() if k != fam.parameter)
    T = float(fam.table["T"][0])
    return (f"in {fam.parameter} = {fmt(float(v.min()))} ... {fmt(float(v.max()))} ({v.size} values) at T = {T:.6g} "
            f"({rest})")


def _document(fam: Family, rod: Any) -> dict[str, Any]:
    """fam.to_dict() (the saved JSON), with SI input also "si" (the table's columns in SI) and "units"."""
    doc = fam.to_dict()
    if rod.scales is not None:
        si, units = {}, {}
        for c, col in fam.table.items():
            kind = DIMENSIONS.get(c)
            if kind is not None:
                si[c] = rod.scales.to_si(np.nan_to_num(col), kind)
                si[c] = np.where(np.isfinite(col), si[c], np.nan)
                units[c] = SI_UNITS[kind]
        doc |= {"si": si, "units": units}
    return doc


def _members_table(fam: Family, rod: Any) -> None:
    """Up to MAX_ROWS members (evenly spaced) with units under the column names."""
    n = len(fam)
    if n == 0:
        return
    idx = np.unique(np.linspace(0, n - 1, min(n, MAX_ROWS)).round().astype(int))
    cols = ([fam.parameter] if fam.parameter != "tension" else []) + list(SHOWN)
    units, body = [], []
    for c in cols:
        kind = DIMENSIONS.get(c)
        units.append(display(1.0, kind, rod)[1] if kind else "")
    for i in idx:
        row = []
        for c in cols:
            v = fam.table[c][i]
            if c == "self_intersecting":
                row.append("yes" if v == 1.0 else ("no" if v == 0.0 else "n/a"))
            elif c == "method":
                row.append(str(v))
            else:
                row.append(fmt(display(float(v), DIMENSIONS.get(c), rod)[0], rough=c == "drift"))
        body.append(tuple(row))
    note = "" if idx.size == n else f" ({idx.size} of {n}, evenly spaced; all of them in --out and --json)"
    print_table(f"Members{note}", tuple(c.replace("self_intersecting", "self-int.") for c in cols), body,
                units=tuple(units))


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
