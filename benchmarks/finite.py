"""Speed and accuracy of the clamped-rod solver (issue 9, "Numbers"); not a test.

Prints, from one run (K = 1, Lambda = 1, Gamma = 0.75; medians of CPU time after warm-up), with
the ratio of each to its baseline measured in the same run:

1. one equilibrium of a rod of ``--turns`` natural turns (default 10) from a neighbouring point
   (z/L = 0.6 from the solution at z/L = 0.61): ``solve_clamped(..., guess=neighbour)``, with its
   second-mesh error estimate (and without it, ``estimate=False``): from a neighbour whose Taylor
   series in z is built (:mod:`tendril.numerics.series`: what every solve after the first two from
   it, or from a solution corrected from it, finds), from a fresh neighbour (its first neighbour
   takes Newton's method and puts the series in demand), along a chain z/L = 0.61, 0.60, ..., 0.37
   each from the one before, and the baseline in the same run: Newton's method from the
   neighbour's first-order prediction (the method before the series: the neighbour's tangent
   without its series);
2. the one-perversion branch from the bifurcation to z/L = 0.2 (``branch_from_straight``, at least
   200 points), with the shoots it makes per point (with the step derivatives: a Jacobian; without:
   a residual), and the same piece from ``force_extension`` with its table (once; ``--no-table``
   skips it);
3. the baseline: scipy ``solve_bvp`` with natural-parameter continuation on the same problem
   (tests/_finite_bvp.py: directors, secant predictor) over the same z values, per point.

The comparison with PyElastica's relaxation of one state is benchmarks/finite_pyelastica.py.

Usage: ``.venv/bin/python benchmarks/finite.py [--turns N] [--quick] [--repeat R] [--no-table]
[--blas-threads T]`` (``--quick``: accepted, as before; it changes nothing here now).  BLAS runs on
``--blas-threads`` threads (default 1, set before numpy is imported, unless OPENBLAS_NUM_THREADS
is set already): the dense systems here have at most a few hundred unknowns, and the CPU time of
idle BLAS worker threads spinning on a shared machine is not work (measured before the speed-ups
of December 2026: 43 s of CPU time for the branch with the default threads on a loaded 2-core
machine, 8-9 s with one).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
from pathlib import Path

if __name__ == "__main__":  # before numpy is imported: see the module docstring
    _flag = "--blas-threads"
    _threads = sys.argv[sys.argv.index(_flag) + 1] if _flag in sys.argv[:-1] else "1"
    for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_name, _threads)

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import _finite_bvp as ref  # noqa: E402
from tendril import Rod  # noqa: E402
from tendril.continuation import PALCSettings  # noqa: E402
from tendril.finite import ClampedRod, ClampedSolution, branch_from_straight, force_extension, solve_clamped  # noqa: E402,E501

K, LAM, GAM = 1.0, 1.0, 0.75


def cpu(f, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t = time.process_time()
        f()
        out.append(time.process_time() - t)
    return statistics.median(out)


def _first_use(p: ClampedRod, L: float) -> float:
    """CPU seconds of one neighbour solve from a fresh solution (which builds its series)."""
    near = solve_clamped(p, z=0.61 * L)
    t = time.process_time()
    solve_clamped(p, z=0.6 * L, guess=near)
    return time.process_time() - t


def _chain(p: ClampedRod, L: float, points: int = 24) -> float:
    """CPU seconds per point of z/L = 0.60, 0.59, ... each solved from the one before."""
    prev = solve_clamped(p, z=0.61 * L)
    t = time.process_time()
    for k in range(1, points + 1):
        prev = solve_clamped(p, z=(0.61 - 0.01 * k) * L, guess=prev)
    return (time.process_time() - t) / points


def _first_order(sol: ClampedSolution) -> ClampedSolution:
    """The solution with its tangent but not its series: solve_clamped from it takes Newton's method
    from the first-order prediction."""
    assert sol.tangent is not None
    return dataclasses.replace(sol, tangent=dataclasses.replace(sol.tangent, series=None))


def _count_shoots(f) -> dict[bool, int]:
    """How many shoots ``f()`` makes, with and without the step derivatives."""
    from tendril.numerics.collocation import GaussShooting

    counts = {True: 0, False: 0}
    shoot = GaussShooting.shoot

    def counted(self, nodes, derivatives=True):  # type: ignore[no-untyped-def]
        counts[bool(derivatives)] += 1
        return shoot(self, nodes, derivatives)

    GaussShooting.shoot = counted  # type: ignore[method-assign]
    try:
        f()
    finally:
        GaussShooting.shoot = shoot  # type: ignore[method-assign]
    return counts


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--turns", type=float, default=10.0)
    ap.add_argument("--quick", action="store_true", help="no effect (kept for old command lines)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-table", action="store_true", help="skip the force_extension run (2b)")
    ap.add_argument("--blas-threads", type=int, default=1, help="BLAS threads (read before numpy is imported)")
    args = ap.parse_args()
    p = ClampedRod(Rod(K, LAM, GAM), turns=args.turns)
    L = p.L
    print(f"clamped rod: {args.turns:g} turns, L = {L:.6g}; BLAS threads: {os.environ.get('OPENBLAS_NUM_THREADS')}")

    # 1. one equilibrium from a neighbour
    near = solve_clamped(p, z=0.61 * L)
    first = statistics.median(_first_use(p, L) for _ in range(max(3, args.repeat // 2)))
    one = cpu(lambda: solve_clamped(p, z=0.6 * L, guess=near), args.repeat)
    bare = cpu(lambda: solve_clamped(p, z=0.6 * L, guess=near, estimate=False), args.repeat)
    plain = _first_order(near)
    old = cpu(lambda: solve_clamped(p, z=0.6 * L, guess=plain), args.repeat)
    old_bare = cpu(lambda: solve_clamped(p, z=0.6 * L, guess=plain, estimate=False), args.repeat)
    chain = statistics.median(_chain(p, L) for _ in range(max(1, args.repeat // 2)))
    print(f"one equilibrium from a neighbour with its series (solve_clamped, guess): {1e3 * one:.2f} ms "
          f"(target 5 ms); baseline, Newton from the first-order prediction: {1e3 * old:.2f} ms "
          f"(ratio {old / one:.2f})")
    print(f"  without the second-mesh error estimate (estimate=False): {1e3 * bare:.2f} ms; baseline "
          f"{1e3 * old_bare:.2f} ms (ratio {old_bare / bare:.2f})")
    print(f"  from a fresh neighbour (Newton's method; the series is built by the next): {1e3 * first:.2f} ms "
          f"(ratio to the baseline {old / first:.2f})")
    print(f"  along a chain z/L = 0.61 -> 0.37 in steps of 0.01, each from the one before: {1e3 * chain:.2f} ms "
          f"per point (ratio to the baseline {old / chain:.2f})")

    # 2. the one-perversion branch
    settings = PALCSettings(ds=0.02, ds_max=0.8 * L / 280, tol=1e-10, max_steps=5000, p_min=0.2 * L)

    def branch():
        return branch_from_straight(p, mode=1, control="z", target=0.2 * L, settings=settings)[0]

    b = branch()
    t_branch = cpu(branch, max(1, args.repeat // 2))
    n = len(b)
    print(f"one-perversion branch to z/L = 0.2: {n} points in {t_branch:.3f} s ({1e3 * t_branch / n:.2f} ms per "
          f"point; target 1.5 s for >= 200 points)")
    shoots = _count_shoots(branch)
    print(f"  per point: {shoots[True] / n:.2f} shoots with the step derivatives (Jacobians), "
          f"{shoots[False] / n:.2f} residual-only shoots")

    # 2b. the same piece as force_extension builds it: palc in runs of 16 points, and per point the
    # table (energy, perversion count, maximum curvature, stability indices, self-contact)
    if not args.no_table:
        t = time.process_time()
        fe = force_extension(p, perversions=1, straight_points=0, settings=settings)
        t_fe = time.process_time() - t
        print(f"force_extension, one-perversion piece with its table: {len(fe)} points in {t_fe:.2f} s "
              f"({1e3 * (t_fe - t_branch * len(fe) / n) / len(fe):.0f} ms per point for the table on top of "
              f"the continuation); stop {fe.stop.name}")

    # 3. solve_bvp natural continuation over the same z values
    zs = np.asarray(b.table["z"])[1:]
    t = time.process_time()
    base = ref.natural_branch(K, LAM, GAM, L, zs)
    t_base = time.process_time() - t
    dT = np.max(np.abs(np.array([s.tension for s in base]) - np.asarray(b.table["tension"])[1:]))
    print(f"baseline solve_bvp natural continuation: {len(base)} points in {t_base:.2f} s "
          f"({1e3 * t_base / len(base):.1f} ms per point); ratio baseline/ours = {t_base / t_branch:.1f} "
          f"(target >= 20); max |T difference| = {dT:.2e} (solve_bvp at tol 1e-6)")

    print("the comparison with PyElastica's relaxation of one state: benchmarks/finite_pyelastica.py")


if __name__ == "__main__":
    main()
