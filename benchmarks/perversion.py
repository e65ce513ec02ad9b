"""Speed and memory of the perversion solver (issue 3, "Speed and memory"); not a test.

Prints, from one run (medians after warm-up, K = 1, Lambda = 1, Gamma = 0.75):

* one perversion from scratch at tol = 1e-10 (mu = -0.1, the paper's Fig. 20);
* the 200-member family, asymptotic curvature 0.02 K .. 0.98 K;
* the same two with a plain baseline: scipy ``solve_ivp`` (DOP853, rtol 1e-12) with a Python
  right-hand side, the start (146) X+ + eps (Re v cos theta + Im v sin theta) with eps = 1e-6, and
  ``brentq`` on theta for F2 = 0 at the first downward crossing of F1 = 0 (for the family a bracket
  around the previous member's theta; above T*, where v is real, theta rotates between the two real
  unstable eigenvectors);
* peak memory of the family with dense members (tracemalloc);
* the first-call cost of the compiled kernels, compiling into an empty numba cache and loading
  from the cache, each in a fresh process.

Usage: ``.venv/bin/python benchmarks/perversion.py [--baseline-every K]`` (the family baseline
solves every K-th member and scales the time by K; default 1, all members).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import tendril as t
from tendril import _kernels
from tendril.helices import tension_of_kappa

ROD = t.Rod()
K, LAM, GAM = ROD.K, ROD.Lambda, ROD.Gamma


def median_time(f, repeat: int) -> float:
    f()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


# --------------------------------------------------------------------------------------------
# the plain baseline


def rhs_py(_s, X):
    """(26)-(31) as a plain Python function."""
    F1, F2, F3, k1, k2, k3 = X
    return [F2 * k3 - F3 * k2, F3 * k1 - F1 * k3, F1 * k2 - F2 * k1, F2 + (LAM - GAM) * k3 * k2,
            -(F1 + (1 - GAM) * k3 * k1 - K * k3) / LAM, ((1 - LAM) * k1 * k2 - K * k2) / GAM]


def crossing(_s, X):
    return X[0]


crossing.terminal = True
crossing.direction = -1


class Baseline:
    """theta-shooting per (146) with solve_ivp and brentq."""

    def __init__(self, tension: float, eps: float = 1e-6):
        self.h = t.asymptotic_helix(ROD, tension)
        w, v = np.linalg.eig(t.jacobian(self.h.state, ROD))
        up = [i for i in np.argsort(-w.real) if w[i].real > 1e-8][:2]
        if self.h.spectrum == "complex":
            i = up[0] if w[up[0]].imag > 0 else up[1]
            self.a, self.b = v[:, i].real, v[:, i].imag
        else:
            self.a, self.b = v[:, up[1]].real, v[:, up[0]].real
        self.eps = eps

    def shot(self, theta: float):
        X0 = self.h.state + self.eps * (self.a * math.cos(theta) + self.b * math.sin(theta))
        sol = solve_ivp(rhs_py, (0.0, 2000.0), X0, method="DOP853", rtol=1e-12, atol=1e-14, events=crossing)
        if not sol.t_events[0].size:
            return math.nan, math.nan
        X = sol.y_events[0][0]
        return X[1], X[2]

    def G(self, theta: float) -> float:
        return self.shot(theta)[0]

    def solve(self, bracket: tuple[float, float] | None = None, n_scan: int = 64) -> float:
        if bracket is None:
            th = np.linspace(0, 2 * math.pi, n_scan + 1)
            vals = [self.shot(x) for x in th]
            for j in range(n_scan):
                (ga, fa), (gb, fb) = vals[j], vals[j + 1]
                if fa > 0.5 * self.h.tension and fb > 0.5 * self.h.tension and ga * gb < 0:
                    return brentq(self.G, th[j], th[j + 1], xtol=1e-14)
            raise RuntimeError("baseline: no bracket")
        return brentq(self.G, *bracket, xtol=1e-14)


def baseline_family(tensions, every: int) -> tuple[float, int, int]:
    """(seconds for the solved members, solved, failed): continuation in theta with a bracket of
    +-0.3 around the previous theta (a fresh scan when that fails)."""
    t0 = time.perf_counter()
    theta, solved, failed = None, 0, 0
    for T in tensions[::every]:
        b = Baseline(T)
        try:
            if theta is not None:
                try:
                    theta = b.solve((theta - 0.3, theta + 0.3))
                except ValueError:
                    theta = b.solve()
            else:
                theta = b.solve()
            solved += 1
        except (RuntimeError, ValueError):
            theta, failed = None, failed + 1
    return time.perf_counter() - t0, solved, failed


# --------------------------------------------------------------------------------------------


def compile_cost() -> tuple[float, float]:
    """Seconds of the first solve in a fresh process: into an empty numba cache, then from it;
    minus the steady-state time of that solve."""
    code = ("import time, tendril as t\nt0 = time.perf_counter()\n"
            "t.solve_perversion(t.Rod(), mu=-0.1, method='shooting')\n"
            "t.solve_perversion(t.Rod(), mu=-0.1, method='collocation')\n"
            "print(time.perf_counter() - t0)\n")
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout)
        warm = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout)
    return cold, warm


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-every", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    kappas = np.linspace(0.02, 0.98, 200)
    tensions = np.array([tension_of_kappa(ROD, k) for k in kappas])
    T_paper = (K / math.sqrt(GAM) - 0.1) ** 2

    one = median_time(lambda: t.solve_perversion(ROD, mu=-0.1), 5 * args.repeat)
    fam = median_time(lambda: t.perversion_family(ROD, n=200), args.repeat)
    f = t.perversion_family(ROD, n=200)
    methods = {m: int(np.sum(f.table["method"] == m)) for m in ("shooting", "collocation")}

    b = Baseline(T_paper)
    b_one = median_time(b.solve, 3)
    ours = t.solve_perversion(ROD, mu=-0.1)
    theta = b.solve()
    X0 = b.h.state + b.eps * (b.a * math.cos(theta) + b.b * math.sin(theta))
    sol = solve_ivp(rhs_py, (0, 2000), X0, method="DOP853", rtol=1e-12, atol=1e-14, events=crossing)
    b_err = float(np.max(np.abs(sol.y_events[0][0] - ours.symmetry_point)))
    b_fam, solved, failed = baseline_family(tensions, args.baseline_every)
    b_fam_scaled = b_fam * args.baseline_every

    tracemalloc.start()
    dense = t.perversion_family(ROD, n=200, dense=True)
    _ = [m.width for m in dense.members]
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    cold, warm = compile_cost()

    print(f"tendril {t.__version__}, numba {'on' if _kernels.HAVE_NUMBA else 'off'}, {os.cpu_count()} CPUs")
    print(f"{'task':<46}{'tendril':>12}{'baseline':>12}{'ratio':>9}")
    print(f"{'one perversion from scratch (mu=-0.1, 1e-10)':<46}{one * 1e3:>10.2f}ms{b_one * 1e3:>10.1f}ms"
          f"{b_one / one:>8.0f}x")
    note = "" if args.baseline_every == 1 else f" ({solved + failed} members x{args.baseline_every})"
    print(f"{'200-member family 0.02K..0.98K':<46}{fam:>11.3f}s{b_fam_scaled:>11.2f}s{b_fam_scaled / fam:>8.0f}x"
          + note)
    print(f"  family methods: {methods}; baseline solved {solved}, failed {failed} (ill-conditioned above T*)")
    print(f"  baseline symmetry point vs tendril: max |dX(0)| = {b_err:.2e}")
    print(f"  per member: {fam / 200 * 1e3:.2f} ms")
    print(f"{'peak memory, family with 200 dense members':<46}{peak:>10.1f}MB")
    print(f"{'first call (both methods), empty numba cache':<46}{cold:>11.2f}s")
    print(f"{'first call (both methods), from the disk cache':<46}{warm:>11.2f}s")


if __name__ == "__main__":
    main()
