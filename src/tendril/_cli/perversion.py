"""``tendril perversion``: the perversion at one tension (section 7), with optional files."""

from __future__ import annotations

import argparse
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_text_atomic
from .._validate import ConvergenceError, ParameterError, check_real
from .._version import __version__
from ..geometry.frame import rod_shape
from ..orbits.perversion import METHODS, Perversion, solve_perversion
from .common import (
    Q,
    add_material_options,
    add_rod_options,
    add_tension_options,
    check_out_path,
    default_text,
    emit,
    json_text,
    keyed_json,
    print_json,
    quantities,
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
                       description="The perversion joining the asymptotic helices at tension T (section 7; "
                       "scaled or SI units): summary, diagnostics and, with --out, the orbit and centerline "
                       "(files in scaled units, with the SI scales in the JSON).")
    add_tension_options(p)
    p.add_argument("--method", choices=METHODS, default="auto", help="solver (default auto)")
    p.add_argument("--tol", type=float, default=1e-10, help="target accuracy of the orbit (default 1e-10)")
    p.add_argument("--out", metavar="DIR", help="write perversion_orbit.csv, perversion.json, "
                   "perversion_centerline.csv and the picture perversion.png/.pdf into DIR")
    p.add_argument("--ds", type=float, default=0.05,
                   help="arclength step of the written orbit, scaled units L also with SI input (default 0.05)")
    p.add_argument("--no-picture", action="store_true",
                   help="with --out, do not draw perversion.png/.pdf (drawing needs matplotlib)")
    p.add_argument("--half-length", type=float, metavar="S",
                   help="write s in [-S, S], scaled units L also with SI input (default: half the width plus two "
                        "helix turns)")
    add_rod_options(p)
    add_material_options(p)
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
    pv = solve_perversion(rod, **tension_choice(args, rod), method=args.method, tol=args.tol)
    sections = pv.to_dict()
    rows = quantities(sections, skip=("symmetry_point",))
    si, si_reason = _self_intersection(pv)
    doc: dict[str, Any] = {"tendril_version": __version__, **sections, "self_intersection": _intersection(si)}
    if si_reason is not None:  # null with its reason, as to_dict does for its NaNs
        doc["null_reasons"] = {**doc.get("null_reasons", {}), "self_intersection": f"not computed ({si_reason})"}
    if rod.scales is not None:  # the SI values of the scalar rows, under the same keys
        doc |= {k: v for k, v in keyed_json(rows, rod).items() if k in ("si", "units")}
    if args.out is not None:
        S = 0.5 * pv.width + 4 * math.pi / pv.helix.wavenumber if S_given is None else S_given
        _check_points(S, ds)
        files = write_files(pv, Path(args.out), S, ds, doc)
        if not args.no_picture:
            from ..figures import perversion_picture

            sc = rod.scales  # an SI rod is drawn with its own wire's thickness
            drawn = {} if sc is None else {"diameter": sc.from_si(sc.section.diameter, "length")}
            files += [str(p) for p in perversion_picture(pv, args.out, **drawn)]
        doc["written"] = files
    if args.json:  # the document perversion.json holds (plus "written", "files" with --out)
        print_json(doc)
        return 0
    where = _where(si) if si_reason is None else f"not computed ({si_reason})"
    rows.append(Q("self_intersection", where, label="self-intersection"))
    if args.out is not None:
        rows.append(Q("written", ", ".join(doc["written"]), label="files"))
    T = f"{pv.tension:.12g}" if rod.scales is None else f"{rod.si(pv.tension, 'force'):.6g} N"
    emit(args, f"Perversion at T = {T}{default_text(args)} (K={rod.K:g}, Lambda={rod.Lambda:g}, Gamma={rod.Gamma:g})",
         rows, rod=rod)
    return 0


def _check_points(S: float, ds: float) -> None:
    if not 2 * S / ds <= MAX_POINTS:
        raise ParameterError(f"--half-length / --ds = {S:.6g} / {ds:.6g} asks for {2 * S / ds:.3g} points; "
                             f"valid: at most {MAX_POINTS:g} (a larger --ds or a shorter --half-length)")


def _self_intersection(pv: Perversion) -> tuple[SelfIntersection | None, str | None]:
    """(the self-intersection, None), or (None, why not) when it cannot be computed (a core too long
    for the frame integration of the search window): the rest of the summary stands without it."""
    try:
        return pv.self_intersection, None
    except ConvergenceError as e:
        return None, str(e)


def _where(si: SelfIntersection | None) -> str:
    if si is None:
        return "none (the centerline does not pass through itself)"
    return f"at s = {si.s1:.6g} and s = {si.s2:.6g}, point {np.array2string(si.point, precision=4)}"


def _intersection(si: SelfIntersection | None) -> dict[str, Any] | None:
    return None if si is None else {"s1": si.s1, "s2": si.s2, "point": si.point.tolist()}


def write_files(pv: Perversion, out: Path, half_length: float, ds: float, result: dict[str, Any]) -> list[str]:
    """Orbit CSV, centerline CSV and JSON (version, the ``result`` document: parameters, helix,
    summary, diagnostics; ``result`` gets the "files" entry it describes them with, so that --json
    prints the same keys); every file written atomically.  Returns the paths."""
    m = max(1, math.ceil(half_length / ds))
    s = ds * np.arange(-m, m + 1)  # symmetric, with the symmetry point s = 0 on the grid
    X = pv.evaluate(s)
    orbit = np.column_stack([s, X, np.hypot(X[:, 3], X[:, 4])])
    paths = [write_text_atomic(out / "perversion_orbit.csv", _csv(ORBIT_COLUMNS, orbit))]
    x = rod_shape(pv, s).x
    paths.append(write_text_atomic(out / "perversion_centerline.csv", _csv(("s", "x", "y", "z"),
                                                                            np.column_stack([s, x]))))
    result["files"] = {"orbit": "perversion_orbit.csv", "columns": list(ORBIT_COLUMNS),
                       "half_length": half_length, "ds": float(s[1] - s[0])}
    doc = {"tendril_version": __version__, **result}
    paths.append(write_text_atomic(out / "perversion.json", json_text(doc, indent=1)))
    return [str(p) for p in paths]


def _csv(columns: tuple[str, ...], data: np.ndarray) -> str:
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    return buf.getvalue()
