"""Speed and accuracy of the clamped-rod solver (issue 9, "Numbers"); not a test.

Prints, from one run (K = 1, Lambda = 1, Gamma = 0.75; medians of CPU time after warm-up), with
the ratio of each to its baseline measured in the same run:

1. one equilibrium of a rod of ``--turns`` natural turns (default 10) from a neighbouring point
   (z/L = 0.6 from the solution at z/L = 0.61): ``solve_clamped(..., guess=neighbour)`` (with its
   second-mesh error estimate), and the cost per point of the continuation below (one palc step:
   predictor, Newton corrector, tangent);
2. the one-perversion branch from the bifurcation to z/L = 0.2 (``branch_from_straight``, at least
   200 points), and the same piece from ``force_extension`` with its table (once; ``--no-table``
   skips it);
3. the baseline: scipy ``solve_bvp`` with natural-parameter continuation on the same problem
   (tests/_finite_bvp.py: directors, secant predictor) over the same z values, per point;
4. PyElastica's damped relaxation of one clamped state (tests/_finite_elastica.py; 2 turns, z/L =
   0.8 from z/L = 0.857) against ``solve_clamped`` there: wall times and their ratio, and the
   differences in end force and maximum curvature for 40 and 80 elements and half the radius,
   extrapolated to zero element size and radius (``--quick``: 40 elements only).

Usage: ``.venv/bin/python benchmarks/finite.py [--turns N] [--quick] [--repeat R] [--no-table]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import _finite_bvp as ref  # noqa: E402
from tendril import Rod  # noqa: E402
from tendril.continuation import PALCSettings  # noqa: E402
from tendril.finite import ClampedRod, branch_from_straight, force_extension, solve_clamped  # noqa: E402

K, LAM, GAM = 1.0, 1.0, 0.75


def cpu(f, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t = time.process_time()
        f()
        out.append(time.process_time() - t)
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--turns", type=float, default=10.0)
    ap.add_argument("--quick", action="store_true", help="PyElastica with 40 elements only")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-table", action="store_true", help="skip the force_extension run (2b)")
    args = ap.parse_args()
    p = ClampedRod(Rod(K, LAM, GAM), turns=args.turns)
    L = p.L
    print(f"clamped rod: {args.turns:g} turns, L = {L:.6g}")

    # 1. one equilibrium from a neighbour
    near = solve_clamped(p, z=0.61 * L)
    one = cpu(lambda: solve_clamped(p, z=0.6 * L, guess=near), args.repeat)
    print(f"one equilibrium from a neighbour (solve_clamped, guess): {1e3 * one:.2f} ms (target 5 ms)")

    # 2. the one-perversion branch
    settings = PALCSettings(ds=0.02, ds_max=0.8 * L / 280, tol=1e-10, max_steps=5000, p_min=0.2 * L)

    def branch():
        return branch_from_straight(p, mode=1, control="z", target=0.2 * L, settings=settings)[0]

    b = branch()
    t_branch = cpu(branch, max(1, args.repeat // 2))
    n = len(b)
    print(f"one-perversion branch to z/L = 0.2: {n} points in {t_branch:.3f} s ({1e3 * t_branch / n:.2f} ms per "
          f"point; target 1.5 s for >= 200 points)")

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

    # 4. PyElastica
    import _finite_elastica as peer

    L2 = 2 * np.pi * 2
    zz = L2 * (1 - np.concatenate([np.linspace(0.001**0.5, 0.05**0.5, 12) ** 2, np.linspace(0.06, 0.2, 18)]))
    br2 = ref.natural_branch(K, LAM, GAM, L2, zz)
    a, e = br2[-8], br2[-1]
    p2 = ClampedRod(Rod(K, LAM, GAM), turns=2)
    t = time.perf_counter()
    ours = solve_clamped(p2, z=e.z)
    t_ours = time.perf_counter() - t
    runs = [(40, 0.008)] if args.quick else [(40, 0.008), (80, 0.008), (40, 0.004)]
    res = {}
    for elements, r in runs:
        got = peer.relax(K, LAM, GAM, L2, start=lambda s: (a.centerline(s), a.frames(s)), z0=a.z, z1=e.z,
                         elements=elements, radius=r * L2, ramp=10.0, hold=300.0, damping=0.5)
        res[(elements, r)] = got
        print(f"PyElastica {elements} elements, radius {r:g} L: {got.wall:.1f} s wall ({got.steps} steps); "
              f"T {got.tension:.6f} vs {ours.tension:.6f} ({got.tension / ours.tension - 1:+.2e}), max curvature "
              f"{got.max_curvature:.6f} vs {ours.max_curvature:.6f} ({got.max_curvature / ours.max_curvature - 1:+.2e})"
              f"; wall ratio PyElastica/solve_clamped from scratch = {got.wall / t_ours:.0f}")
    if not args.quick:
        for name in ("tension", "max_curvature"):
            v = {k: getattr(g, name) for k, g in res.items()}
            # first order in h^2 and r^2: v = v0 + a h^2 + b r^2
            ext = v[(80, 0.008)] - (v[(40, 0.008)] - v[(80, 0.008)]) / 3 + (v[(40, 0.004)] - v[(40, 0.008)]) * 4 / 3
            print(f"  extrapolated to h, r -> 0: {name} {ext:.6f} vs {getattr(ours, name):.6f} "
                  f"({ext / getattr(ours, name) - 1:+.2e})")
    print(f"solve_clamped from scratch at that state: {t_ours:.3f} s wall")


if __name__ == "__main__":
    main()
