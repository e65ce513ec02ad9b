"""``tendril force-extension``: the force-extension diagram of a rod clamped at both ends (issue 9).

The branches from the first bifurcations of the straight rod (``--perversions``, default 1 2 3),
followed down to ``--z-min`` (a fraction of L) or the first self-contact, with their stability
under displacement and force control; ``--loop`` adds the quasi-static loading and unloading path
(to ``--z-min`` and back; ``--loop-range A B`` from z/L = A up to B and back instead), ``--rotation``
the Dilly experiment instead (end rotation n from 0 to the value given, at ``--z`` = z/L).
``--loop --end-rotation n --loop-range A B``: the loop with the end clamp turned by n turns and held
(a twisted rod snaps between branches: with ``--turns 3 --end-rotation -1.5 --loop-range 0.6 0.9``
it loses its perversion at a fold near z/L = 0.80 and takes it back near 0.73), drawn on the
branches through its start and landing states.  Writes the branch table (CSV, JSON) and the figure
into ``--out``."""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._validate import ParameterError, check_int, check_real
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
    p.add_argument("--loop-range", type=float, nargs=2, metavar=("A", "B"),
                   help="with --loop: from z/L = A up to B and back (0 < A < B < 1; default from 0.999 down to "
                   "--z-min and back)")
    p.add_argument("--loop-steps", type=int, default=25, metavar="M",
                   help="with --loop: end distances each way (default 25)")
    p.add_argument("--end-rotation", type=float, metavar="N",
                   help="with --loop and --loop-range: the end clamp turned by N turns, held while z varies")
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
        if args.end_rotation is not None:
            raise ParameterError("--end-rotation and --rotation are inconsistent: --rotation varies n at fixed z, "
                                 "--end-rotation holds n during the loop")
        if args.z is None:
            raise ParameterError("--rotation needs --z, the end distance z/L in (0, 1)")
        zf = check_real("--z", args.z, lo=0.0, hi=1.0, why=" (z/L in (0, 1))")
        branch = force_extension(problem, perversions=args.perversions, control="rotation", z=zf * L,
                                 rotation_max=args.rotation)
    else:
        if args.z is not None:
            raise ParameterError("--z is the end distance of --rotation; the branches end at --z-min")
        window = _loop_window(args, zmin)
        steps = check_int("--loop-steps", args.loop_steps, lo=2, hi=10_000)
        if args.end_rotation:
            assert window is not None
            branch, loop = _twisted_loop(problem, window, float(args.end_rotation), steps)
        else:
            branch = force_extension(problem, perversions=args.perversions, z_min=zmin)
            if args.loop:
                down = np.linspace(0.999, zmin, steps) if window is None else np.linspace(window[1], window[0], steps)
                path = np.concatenate([down, down[::-1][1:]]) if window is None else np.concatenate([down[::-1],
                                                                                                   down[1:]])
                loop = quasistatic(problem, path * L, perversions=max(args.perversions))
    out = Path(args.out)
    doc: dict[str, Any] = {"tendril_version": __version__, "L": L, "turns": problem.turns,
                           "end_rotation": float(args.end_rotation or 0.0),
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
        rows.append(("loop jumps", ", ".join(f"z/L = {j.z / L:.5g} ({j.kind}, {j.from_perversions} -> "
                                             f"{j.to_perversions} perversions, dE = {j.energy_drop:.3g}, "
                                             f"dT = {j.force_jump:+.3g})" for j in loop.transitions) or "none"))
    rows.append(("files", ", ".join(files)))
    print_table(f"Force-extension, {problem.turns:.6g} turns (K={problem.rod.K:g}, Lambda={problem.rod.Lambda:g}, "
                f"Gamma={problem.rod.Gamma:g})", ("quantity", "value"), rows)
    return 0


def _loop_window(args: argparse.Namespace, zmin: float) -> tuple[float, float] | None:
    """(A, B) of --loop-range, checked with --end-rotation and --loop; None without it."""
    if args.end_rotation is not None:
        rot = check_real("--end-rotation", args.end_rotation, lo=-1e3, hi=1e3, lo_closed=True, hi_closed=True,
                         why=" (turns, |n| <= 1000)")
        if not args.loop or args.loop_range is None:
            raise ParameterError(f"--end-rotation {rot:g} needs --loop and --loop-range A B: it holds the end "
                                 "rotation during the loading/unloading loop")
    if args.loop_range is None:
        return None
    if not args.loop:
        raise ParameterError("--loop-range needs --loop")
    a = check_real("--loop-range A", args.loop_range[0], lo=0.0, hi=1.0, why=" (z/L, 0 < A < B < 1)")
    b = check_real("--loop-range B", args.loop_range[1], lo=a, hi=1.0, why=f" (z/L, A = {a:g} < B < 1)")
    return a, b


def _twisted_loop(problem: Any, window: tuple[float, float], rotation: float, steps: int) -> tuple[Any, Any]:
    """The loop at the end rotation held (z/L from A up to B and back, ``steps`` each way) and the
    branches through its start and landing states, a little wider than the window."""
    from ..finite import quasistatic
    from ..finite.branches import branches_through

    a, b = window
    up = np.linspace(a, b, steps)
    loop = quasistatic(problem, np.concatenate([up, up[::-1][1:]]) * problem.L, rotation=rotation)
    seeds = [loop.solutions[0]] + [loop.solutions[k] for k in loop.jumps]
    pad = 0.05 * (b - a)
    branch = branches_through(problem, seeds, z_min=max(0.5 * a, a - pad), z_max=min(1.0 - 1e-3, b + pad))
    return branch, loop


def _csv(branch: Any) -> str:
    cols = list(branch.table)
    data = np.column_stack([branch.table[c] for c in cols])
    status = [s.name for s in branch.status]
    buf = io.StringIO()
    buf.write(",".join([*cols, "status"]) + "\n")
    for row, st in zip(data, status, strict=True):
        buf.write(",".join("" if not np.isfinite(v) else repr(float(v)) for v in row) + f",{st}\n")
    return buf.getvalue()
