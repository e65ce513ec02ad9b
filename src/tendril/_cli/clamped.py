"""``tendril clamped``: one equilibrium of a rod clamped at both ends (issue 9), with optional files.

``--z`` is the end distance as a fraction of the length, z/L in (0, 1] (with SI input too); an
absolute end distance is ``--z-abs`` (scaled units L, or m with SI input).  The rod is given by
``--turns`` (natural turns N, L = 2 pi N / K) or ``--length`` (scaled L, or m with SI input)."""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._validate import check_real
from .._version import __version__
from .common import (
    Q,
    add_material_options,
    add_rod_options,
    check_out_path,
    emit,
    json_text,
    keyed_json,
    print_json,
    rod_from_args,
)

STATE_COLUMNS = ("s", "x", "y", "z", "F1", "F2", "F3", "kappa1", "kappa2", "kappa3", "curvature")


def add_clamped_options(p: argparse.ArgumentParser) -> None:
    """--turns/--length, --tau0 and the rod and material options (shared with force-extension)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--turns", type=float, help="natural turns N (L = 2 pi N / K); default 10")
    g.add_argument("--length", type=float, help="natural length L (scaled units, m with SI input)")
    p.add_argument("--tau0", type=float, default=0.0, help="intrinsic twist (scaled units; default 0)")
    add_rod_options(p)
    add_material_options(p)


def problem_from_args(args: argparse.Namespace) -> Any:
    from ..finite import ClampedRod

    rod = rod_from_args(args)
    if args.length is not None:
        L = check_real("--length", args.length, lo=0.0)
        if rod.scales is not None:
            L = rod.scales.from_si(L, "length")
        return ClampedRod(rod, length=L)
    return ClampedRod(rod, turns=10.0 if args.turns is None else check_real("--turns", args.turns, lo=0.0))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("clamped", help="a rod clamped at both ends at one end distance (issue 9)",
                       description="One equilibrium of a rod clamped at both ends, on the branch with "
                       "--perversions perversions: summary, diagnostics, stability and, with --out, the "
                       "state along the rod (CSV), the summary (JSON) and a picture.")
    add_clamped_options(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--z", type=float, help="end distance as a fraction z/L in (0, 1] (default 0.6)")
    g.add_argument("--z-abs", type=float, help="end distance z in (0, L] (scaled units, m with SI input)")
    p.add_argument("--perversions", type=int, default=1, help="the branch: perversions (default 1)")
    p.add_argument("--out", metavar="DIR", help="write clamped_state.csv, clamped.json and clamped.png/.pdf into DIR")
    p.add_argument("--no-picture", action="store_true", help="with --out, do not draw clamped.png/.pdf")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..finite import solve_clamped, stability

    problem = problem_from_args(args)
    rod, L = problem.rod, problem.L
    if args.z_abs is not None:
        z = check_real("--z-abs", args.z_abs, lo=0.0, hi=L if rod.scales is None else rod.scales.to_si(L, "length"),
                       hi_closed=True, why=" (0 < z <= L)")
        z = z if rod.scales is None else rod.scales.from_si(z, "length")
    else:
        frac = check_real("--z", 0.6 if args.z is None else args.z, lo=0.0, hi=1.0, hi_closed=True,
                          why=" (z/L in (0, 1])")
        z = frac * L
    if args.out is not None:
        check_out_path("--out", args.out)
    sol = solve_clamped(problem, z=z, perversions=args.perversions)
    st = stability(sol)
    doc: dict[str, Any] = {"tendril_version": __version__, **sol.to_dict(), **st.to_dict()}
    rows = [Q("L", L, kind="length"), Q("turns", problem.turns), Q("z", sol.z, kind="length"),
            Q("z_over_L", sol.z / L, label="z/L"), Q("T", sol.tension, kind="force"),
            Q("torque", sol.torque, kind="moment"), Q("perversions", sol.perversions),
            Q("helix_turns", list(sol.helix_turns), label="turns of each helix"),
            Q("max_curvature", sol.max_curvature, kind="curvature"), Q("energy", sol.energy, kind="energy"),
            Q("Tw", sol.twist), Q("Wr", sol.writhe), Q("Lk", sol.link),
            Q("index_displacement", st.index_displacement, label="stability index, displacement control"),
            Q("index_force", st.index_force, label="stability index, force control"),
            Q("bc_residual", sol.diagnostics.bc_residual), Q("norm_drift", sol.diagnostics.norm_drift),
            Q("error_estimate", sol.diagnostics.error_estimate)]
    if rod.scales is not None:  # the SI values of the scalar rows, under the same keys
        doc |= {k: v for k, v in keyed_json(rows, rod).items() if k in ("si", "units")}
    if args.out is not None:
        out = Path(args.out)
        files = [str(write_text_atomic(out / "clamped_state.csv", _state_csv(sol)))]
        doc["files"] = {"state": "clamped_state.csv", "columns": list(STATE_COLUMNS)}
        files.append(str(write_text_atomic(out / "clamped.json", json_text(doc, indent=1))))
        if not args.no_picture:
            from ..figures.finite import clamped_picture

            files += [str(p) for p in clamped_picture(sol, out)]
        doc["written"] = files
        rows.append(Q("written", ", ".join(files), label="files"))
    if args.json:
        print_json(doc)
        return 0
    emit(args, f"Clamped rod, {problem.turns:.6g} turns, z/L = {sol.z / L:.6g} (K={rod.K:g}, Lambda={rod.Lambda:g}, "
         f"Gamma={rod.Gamma:g})", rows, rod=rod)
    return 0


def _state_csv(sol: Any) -> str:
    n = max(401, 16 * (sol.s.size - 1) + 1)
    s = np.linspace(0.0, sol.problem.L, n)
    X = sol.state(s)
    data = np.column_stack([s, X[:, 0:3], X[:, 7:13], np.hypot(X[:, 10], X[:, 11])])
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(STATE_COLUMNS), comments="", fmt="%.17g")
    return buf.getvalue()

