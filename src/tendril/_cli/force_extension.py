"""``tendril force-extension``: the force-extension diagram of a rod clamped at both ends (issue 9).

The branches from the first bifurcations of the straight rod (``--perversions``, default 1 2 3),
followed down to ``--z-min`` (a fraction of L) or the first self-contact, with their stability
under displacement and force control; ``--loop`` adds the quasi-static loading and unloading path
(to ``--z-min`` and back), ``--rotation`` the Dilly experiment instead (end rotation n from 0 to the
value given, at ``--z`` = z/L).  Writes the branch table (CSV, JSON) and the figure into ``--out``."""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._validate import ParameterError, check_real
from .._version import __version__
from .clamped import add_clamped_options, problem_from_args
from .common import check_out_path, json_text, print_json, print_table


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("force-extension", help="force-extension branches of a clamped rod, with stability (issue 9)",
                       description="Force-extension diagram of a rod clamped at both ends: the branches with 1, 2, "
                       "3 ... perversions from the straight state, folds, stability; the loading/unloading loop; "
                       "the branch table (CSV/JSON) and the figure in --out.")
    add_clamped_options(p)
    p.add_argument("--perversions", type=int, nargs="+", default=[1, 2, 3], help="branches (default 1 2 3)")
    p.add_argument("--z-min", type=float, default=0.2, help="end of the branches, z/L in (0, 1) (default 0.2)")
    p.add_argument("--loop", action="store_true", help="add the quasi-static loading/unloading loop")
    p.add_argument("--rotation", type=float, metavar="N",
                   help="rotation control instead: end rotation from 0 to N turns at --z")
    p.add_argument("--z", type=float, help="with --rotation: the end distance z/L in (0, 1)")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="write force_extension.csv, force_extension.json and force_extension.png/.pdf into DIR")
    p.add_argument("--no-picture", action="store_true", help="do not draw the figure")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..finite import force_extension, quasistatic

    problem = problem_from_args(args)
    L = problem.L
    check_out_path("--out", args.out)
    zmin = check_real("--z-min", args.z_min, lo=0.0, hi=1.0, why=" (a fraction z/L)")
    loop = None
    if args.rotation is not None:
        if args.loop:
            raise ParameterError("--loop and --rotation are inconsistent: the loop is in z, --rotation at fixed z")
        if args.z is None:
            raise ParameterError("--rotation needs --z, the end distance z/L in (0, 1)")
        zf = check_real("--z", args.z, lo=0.0, hi=1.0, why=" (z/L in (0, 1))")
        branch = force_extension(problem, perversions=args.perversions, control="rotation", z=zf * L,
                                 rotation_max=args.rotation)
    else:
        if args.z is not None:
            raise ParameterError("--z is the end distance of --rotation; the branches end at --z-min")
        branch = force_extension(problem, perversions=args.perversions, z_min=zmin)
        if args.loop:
            down = np.linspace(0.999, zmin, 25) * L
            loop = quasistatic(problem, np.concatenate([down, down[::-1][1:]]), perversions=max(args.perversions))
    out = Path(args.out)
    doc: dict[str, Any] = {"tendril_version": __version__, "L": L, "turns": problem.turns,
                           "K": problem.rod.K, "Lambda": problem.rod.Lambda, "Gamma": problem.rod.Gamma,
                           "tau0": problem.rod.tau0, "branch": branch.to_dict()}
    if loop is not None:
        doc["loop"] = loop.to_dict()
    files = [str(write_text_atomic(out / "force_extension.csv", _csv(branch)))]
    files.append(str(write_text_atomic(out / "force_extension.json", json_text(doc, indent=1))))
    if not args.no_picture:
        from ..figures.finite import force_extension_picture

        files += [str(p) for p in force_extension_picture(branch, out, loop=loop)]
    doc["written"] = files
    if args.json:
        print_json(doc)
        return 0
    rows = [(label, value) for label, value in branch.summary()]
    if loop is not None:
        rows.append(("loop jumps", ", ".join(f"z/L = {loop.z[i] / L:.4g}" for i in loop.jumps) or "none"))
    rows.append(("files", ", ".join(files)))
    print_table(f"Force-extension, {problem.turns:.6g} turns (K={problem.rod.K:g}, Lambda={problem.rod.Lambda:g}, "
                f"Gamma={problem.rod.Gamma:g})", ("quantity", "value"), rows)
    return 0


def _csv(branch: Any) -> str:
    cols = list(branch.table)
    data = np.column_stack([branch.table[c] for c in cols])
    status = [s.name for s in branch.status]
    buf = io.StringIO()
    buf.write(",".join([*cols, "status"]) + "\n")
    for row, st in zip(data, status, strict=True):
        buf.write(",".join("" if not np.isfinite(v) else repr(float(v)) for v in row) + f",{st}\n")
    return buf.getvalue()
