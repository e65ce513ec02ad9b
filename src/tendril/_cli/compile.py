"""``tendril compile``: compile the solver kernels into the cache once (issue 10, start-up)."""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time
from types import ModuleType


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compile", help="compile the solver kernels into the cache once (faster start-up)",
                       description="Compile the solver kernels into the disk cache (numba), then build the "
                                   "ahead-of-time module of the kernels the common solves reach, so that a "
                                   "fresh process solves without loading numba (a first solve in ~0.1 s "
                                   "instead of ~0.5 s). Takes about half a minute, once per installation "
                                   "and version; needs a C compiler for the ahead-of-time module.")
    p.add_argument("--no-aot", action="store_true", help="only fill numba's disk cache (no C compiler needed)")
    p.set_defaults(func=run)


def training() -> None:
    """What the kernels are compiled for: the README's main job (``tendril perversion`` on the
    paper's parameters), a shooting solve at mu = -0.1, a collocation solve near K^2/Gamma, a short
    family, a clamped rod and a chain of its neighbours, and ``tendril force-extension`` of a rod of 3
    turns."""
    import tendril as t
    from tendril.finite import ClampedRod, solve_clamped

    from . import force_extension, perversion

    with tempfile.TemporaryDirectory() as out:
        _command(perversion, ["perversion", "--out", out])
        _command(force_extension, ["force-extension", "--turns", "3", "--out", out])
    rod = t.Rod()
    t.solve_perversion(rod, mu=-0.1, method="shooting")
    t.solve_perversion(rod, 1.333)
    t.perversion_family(rod, n=4)
    p = ClampedRod(rod, turns=3)
    sol = solve_clamped(p, z=0.6 * p.L)
    for k in range(1, 4):  # neighbours: Newton's method, then the Taylor series (with the coarse mesh's)
        sol = solve_clamped(p, z=(0.6 - 0.01 * k) * p.L, guess=sol)


def _command(module: ModuleType, argv: list[str]) -> None:
    """Run the command of ``module`` (``tendril._cli.<name>``) on ``argv``, its output discarded."""
    parser = argparse.ArgumentParser()
    module.register(parser.add_subparsers())
    args = parser.parse_args(argv)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        args.func(args)


def run(args: argparse.Namespace) -> int:
    from ..numerics.compiled import build_ahead_of_time, fill_cache

    t0 = time.perf_counter()
    if args.no_aot:
        fill_cache(training)
        print(f"numba's disk cache holds the kernels of the common solves ({time.perf_counter() - t0:.1f} s)")
        return 0
    try:
        built = build_ahead_of_time(training)
    except RuntimeError as e:
        print(f"tendril compile: ahead-of-time module not built: {e} (numba's disk cache is filled: "
              "tendril compile --no-aot does only that)", file=sys.stderr)
        return 1
    print(f"compiled {len(built.kernels)} kernels ({built.signatures} signatures) ahead of time in "
          f"{built.seconds:.1f} s: {built.path}")
    return 0
