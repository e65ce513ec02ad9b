"""PyElastica's damped relaxation against ``solve_clamped`` (issue 9, item 7 and "Numbers"); not a test.

PyElastica (tests/_finite_elastica.py: a Cosserat rod with our bending and twist stiffnesses, shear
and stretch stiffness S far above them, clamped on its end elements) relaxes from a given state at
one end distance to the rest state at another, which ``solve_clamped`` computes directly.  For
K = 1, Lambda = 1, Gamma = 0.75 it prints, per PyElastica run, CPU and wall time, steps, the end
force T and the maximum curvature with their relative differences from ours, and the ratio of its
time to ours (solve_clamped from scratch, and from the start shape as the guess: the same start as
PyElastica's):

1. the CI case (2 turns, z/L = 0.8 from z/L = 0.857): element lengths h = L/40, L/80, L/160 at
   S = 1e4 and h = L/40 at S = 4e4.  PyElastica's values are v(h, S) = v0 + a h^2 + b/S + ...
   (its scheme is second order in h; the strains are T/S): b from the two stiffnesses, then
   Richardson in h^2 on the three meshes, with the observed order and, as the error estimate, the
   difference of the two-mesh extrapolations (L/40 with L/80, L/80 with L/160).  ``--quick``: the
   CI set (L/40 and L/80 at 1e4, L/40 at 4e4, extrapolated with p = 2; about 30 s of CPU).
2. a larger case, run once (5 turns, z/L = 0.6 from z/L = 0.65, h = L/200 and L/400 at S = 1e4 and
   h = L/200 at S = 4e4, extrapolated as in part 1 with p = 2; or the ``--large-elements`` given,
   one mesh: no extrapolation): minutes of PyElastica.  Its start is solve_clamped's state at
   z/L = 0.65 (natural continuation with solve_bvp fails on the way there for 5 turns); the end state
   is PyElastica's own.  ``--quick`` skips it.

Usage: ``.venv/bin/python benchmarks/finite_pyelastica.py [--quick] [--large-elements 201 [401]]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import _finite_bvp as ref  # noqa: E402
import _finite_elastica as peer  # noqa: E402
from tendril import Rod  # noqa: E402
from tendril.finite import ClampedRod, solve_clamped  # noqa: E402

K, LAM, GAM = 1.0, 1.0, 0.75
NAMES = ("tension", "max_curvature")


def bvp_start(turns: float, z0: float, z1: float) -> tuple[float, peer.Shape, float, float, Any]:
    """(L, start shape, z0, z1, the start as a guess for ours): solve_bvp's state at z0 L."""
    L, a, e = peer.bvp_states(K, LAM, GAM, turns, z0, z1)
    return L, peer.shape(a), a.z, e.z, ref.as_state(a)


def own_start(turns: float, z0: float, z1: float) -> tuple[float, peer.Shape, float, float, Any]:
    """The same from solve_clamped's state at z0 L (where natural continuation with solve_bvp fails)."""
    p = ClampedRod(Rod(K, LAM, GAM), turns=turns)
    a = solve_clamped(p, z=z0 * p.L)
    return p.L, (lambda s: (a.centerline(s), a.frame(s))), a.z, z1 * p.L, a


def ours_timed(turns: float, z: float, start_guess: Any) -> list[tuple[Any, float, float]]:
    """solve_clamped at z: from scratch and from the start shape; (solution, cpu, wall) each."""
    p = ClampedRod(Rod(K, LAM, GAM), turns=turns)
    out = []
    for guess in (None, start_guess):
        solve_clamped(p, z=z, guess=guess)  # warm-up
        c, w = time.process_time(), time.perf_counter()
        sol = solve_clamped(p, z=z, guess=guess)
        out.append((sol, time.process_time() - c, time.perf_counter() - w))
    return out


def run(L: float, start: peer.Shape, z0: float, z1: float, ours: Any, cpu_ours: tuple[float, float],
        elements: int, stiffness: float) -> peer.Relaxed:
    c = time.process_time()
    got = peer.relax(K, LAM, GAM, L, start=start, z0=z0, z1=z1, elements=elements, stiffness=stiffness)
    cpu = time.process_time() - c
    print(f"  PyElastica h = L/{elements - 1}, S = {stiffness:.0e}: {cpu:.1f} s CPU, {got.wall:.1f} s wall, "
          f"{got.steps} steps to t = {got.time:.0f} (residual {got.residual:.1e}, drift {got.drift:.0e}); "
          f"T {got.tension:.7f} ({got.tension / ours.tension - 1:+.2e}), "
          f"max curvature {got.max_curvature:.7f} ({got.max_curvature / ours.max_curvature - 1:+.2e}); "
          f"CPU ratio PyElastica/ours {cpu / cpu_ours[0]:.0f} (from scratch), {cpu / cpu_ours[1]:.0f} "
          "(from the start)", flush=True)
    return got


def extrapolate(res: dict[tuple[int, float], peer.Relaxed], ours: Any) -> None:
    """v0 from v = v0 + a h^2 + b/S (module docstring, part 1), printed with its error estimate."""
    s1, s2 = 1e4, 4e4
    meshes = sorted(e for e, s in res if s == s1)  # h halving from one to the next
    for name in NAMES:
        v = {k: getattr(g, name) for k, g in res.items()}
        b = (v[(meshes[0], s1)] - v[(meshes[0], s2)]) / (1 / s1 - 1 / s2)
        w = [v[(e, s1)] - b / s1 for e in meshes]  # at S = oo
        two = [w[i + 1] + (w[i + 1] - w[i]) / 3 for i in range(len(w) - 1)]
        ref_v = getattr(ours, name)
        line = (f"  {name}: stiffness offset at S = 1e4 {b / s1 / ref_v:+.2e}; extrapolated "
                f"(L/{meshes[0] - 1}, L/{meshes[1] - 1}) {two[0]:.8f} vs ours {ref_v:.8f} "
                f"({two[0] / ref_v - 1:+.2e})")
        if len(w) >= 3:
            order = np.log2((w[-3] - w[-2]) / (w[-2] - w[-1]))
            line += (f"; (L/{meshes[1] - 1}, L/{meshes[2] - 1}) {two[1]:.8f} ({two[1] / ref_v - 1:+.2e}), "
                     f"error estimate {abs(two[1] - two[0]) / abs(ref_v):.1e}, observed order {order:.2f}")
        print(line)


def case(turns: float, z0: float, z1: float, runs: list[tuple[int, float]], *, bvp: bool,
         extrap: bool) -> None:
    L, start, za, zb, guess = (bvp_start if bvp else own_start)(turns, z0, z1)
    (ours, c0, w0), (_, c1, w1) = ours_timed(turns, zb, guess)
    print(f"{turns:g} turns, z/L = {z1} from {z0} ({'solve_bvp' if bvp else 'solve_clamped'}'s state): "
          f"solve_clamped T = {ours.tension:.8f}, max curvature {ours.max_curvature:.8f}; from scratch "
          f"{1e3 * c0:.1f} ms CPU ({1e3 * w0:.1f} ms wall), from the start shape {1e3 * c1:.1f} ms CPU "
          f"({1e3 * w1:.1f} ms wall)")
    res = {(e, s): run(L, start, za, zb, ours, (c0, c1), e, s) for e, s in runs}
    if extrap:
        extrapolate(res, ours)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the CI set of part 1 only (about 30 s of CPU)")
    ap.add_argument("--large-elements", type=int, nargs="*", default=[201, 401],
                    help="meshes of part 2 (elements, h halving; the first also at S = 4e4 if there are two)")
    args = ap.parse_args()
    ci = [(41, 1e4), (81, 1e4), (41, 4e4)]
    case(2, 0.857, 0.8, ci if args.quick else ci + [(161, 1e4)], bvp=True, extrap=True)
    if not args.quick:
        big = [(e, 1e4) for e in args.large_elements]
        extrap = len(big) >= 2
        case(5, 0.65, 0.6, big + [(big[0][0], 4e4)] if extrap else big, bvp=False, extrap=extrap)


if __name__ == "__main__":
    main()
