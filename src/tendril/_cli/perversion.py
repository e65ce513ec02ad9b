"""``tendril perversion``: the perversion at one tension (section 7), with optional files."""

from __future__ import annotations

import argparse
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_text_atomic
from .._validate import ParameterError, check_real
from .._version import __version__
from ..geometry.frame import rod_shape
from ..orbits.perversion import METHODS, Perversion, solve_perversion
from .common import (
    add_rod_options,
    add_tension_options,
    check_out_path,
    emit,
    json_text,
    print_json,
    rod_from_args,
    tension_choice,
)

if TYPE_CHECKING:
    from ..geometry.thickness import SelfIntersection

#: Largest number of written orbit points.
MAX_POINTS = 2e6

ORBIT_COLUMNS = ("s", "F1", "F2", "F3", "kappa1", "kappa2", "kappa3", "curvature")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("perversion", help="the perversion (heteroclinic orbit X+ -> X-) at a tension",
                       description="The perversion joining the asymptotic helices at tension T (scaled "
                       "units, section 7): summary, diagnostics and, with --out, the orbit and centerline.")
    add_tension_options(p, default="the paper's mu = -0.1 (Fig. 20)")
    p.add_argument("--method", choices=METHODS, default="auto", help="solver (default auto)")
    p.add_argument("--tol", type=float, default=1e-10, help="target accuracy of the orbit (default 1e-10)")
    p.add_argument("--out", metavar="DIR", help="write perversion_orbit.csv, perversion.json, "
                   "perversion_centerline.csv and the picture perversion.png/.pdf into DIR")
    p.add_argument("--ds", type=float, default=0.05, help="arclength step of the written orbit (default 0.05)")
    p.add_argument("--no-picture", action="store_true",
                   help="with --out, do not draw perversion.png/.pdf (drawing needs matplotlib)")
    p.add_argument("--half-length", type=float, metavar="S",
                   help="write s in [-S, S] (default: half the width plus two helix turns)")
    add_rod_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    ds = check_real("--ds", args.ds, lo=0.0, hi=10.0, hi_closed=True)
    S_given = None if args.half_length is None else check_real("--half-length", args.half_length, lo=0.0,
                                                               hi=1e5, hi_closed=True)
    if args.out is not None:
        check_out_path("--out", args.out)
        if S_given is not None:  # the size is known before solving: say so at once
            _check_points(S_given, ds)
    pv = solve_perversion(rod, **tension_choice(args, rod, default_mu=-0.1), method=args.method, tol=args.tol)
    rows = dict(pv.summary()) | {"self-intersection": _where(pv.self_intersection)}
    doc = pv.to_dict() | {"self_intersection": _intersection(pv.self_intersection)}
    if args.out is not None:
        S = 0.5 * pv.width + 4 * math.pi / pv.helix.wavenumber if S_given is None else S_given
        _check_points(S, ds)
        files = write_files(pv, Path(args.out), S, ds, doc)
        if not args.no_picture:
            from ..figures import perversion_picture

            files += [str(p) for p in perversion_picture(pv, args.out)]
        rows["files"] = doc["written"] = files
    if args.json:  # the result's own to_dict(): the keys of tendril.orbits.vocabulary
        print_json(doc)
        return 0
    emit(args, f"Perversion at T = {pv.tension:.12g} (K={rod.K:g}, Lambda={rod.Lambda:g}, Gamma={rod.Gamma:g})",
         rows)
    return 0


def _check_points(S: float, ds: float) -> None:
    if not 2 * S / ds <= MAX_POINTS:
        raise ParameterError(f"--half-length / --ds = {S:.6g} / {ds:.6g} asks for {2 * S / ds:.3g} points; "
                             f"valid: at most {MAX_POINTS:g} (a larger --ds or a shorter --half-length)")


def _where(si: SelfIntersection | None) -> str:
    if si is None:
        return "none (the centerline does not pass through itself)"
    return f"at s = {si.s1:.6g} and s = {si.s2:.6g}, point {np.array2string(si.point, precision=4)}"


def _intersection(si: SelfIntersection | None) -> dict[str, Any] | None:
    return None if si is None else {"s1": si.s1, "s2": si.s2, "point": si.point.tolist()}


def write_files(pv: Perversion, out: Path, half_length: float, ds: float, result: dict[str, Any]) -> list[str]:
    """Orbit CSV, centerline CSV and JSON (version, the ``result`` document: parameters, helix,
    summary, diagnostics); every file written atomically.  Returns the paths."""
    m = max(1, math.ceil(half_length / ds))
    s = ds * np.arange(-m, m + 1)  # symmetric, with the symmetry point s = 0 on the grid
    X = pv.evaluate(s)
    orbit = np.column_stack([s, X, np.hypot(X[:, 3], X[:, 4])])
    paths = [write_text_atomic(out / "perversion_orbit.csv", _csv(ORBIT_COLUMNS, orbit))]
    x = rod_shape(pv, s).x
    paths.append(write_text_atomic(out / "perversion_centerline.csv", _csv(("s", "x", "y", "z"),
                                                                            np.column_stack([s, x]))))
    doc = {"tendril_version": __version__, **result,
           "files": {"orbit": "perversion_orbit.csv", "columns": list(ORBIT_COLUMNS),
                     "half_length": half_length, "ds": float(s[1] - s[0])}}
    paths.append(write_text_atomic(out / "perversion.json", json_text(doc, indent=1)))
    return [str(p) for p in paths]


def _csv(columns: tuple[str, ...], data: np.ndarray) -> str:
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    return buf.getvalue()
