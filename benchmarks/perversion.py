"""Speed and memory of the perversion solver (issues 3 and 10); not a test.

Prints, from one run, every row of issue 10's table (K = 1, Lambda = 1, Gamma = 0.75, tol = 1e-10;
CPU-time medians after warm-up for the in-process rows, wall time of fresh processes for start-up),
each with its ratio to the in-process baseline where that can run and to the cost floor measured in
the same run:

* the floor of a solve from scratch is one compiled pass over its half orbit (``kernels.shoot`` at
  the orbit's label, timed here) times the passes the orbit needs: a 12-label scan (13 passes at the
  scan tolerance, no tangent, as the scan shoots them; 12 where label 2 pi is not shot again) and 3
  Newton passes at the final tolerance with the tangent;
* the floor of the family is 2 such Newton passes per member (a predicted label is shot once and
  confirmed once), with the pass of the mu = -0.1 orbit; the family row also says how much of its
  time the compiled kernels take (every kernel called from Python timed while it runs) and gives
  the family's own floor (:func:`family_floor`: each member's two passes along its own orbit, which
  has up to 6.7 times the nodes of the mu = -0.1 orbit, the collocation members from themselves, and the
  kernels that make the table);
* the floor of a collocation solve is one collocation of the converged orbit from itself (its Newton
  passes on the final mesh and the error estimate);
* the baseline is a plain SciPy shooter: ``solve_ivp`` (DOP853, rtol 1e-12) with a Python right-hand
  side, the start (146) X+ + eps (Re v cos theta + Im v sin theta) with eps = 1e-6, and ``brentq``
  on theta for F2 = 0 at the first downward crossing of F1 = 0 (for the family a bracket around the
  previous member's theta); it cannot reach the long orbits towards T = 0 or the collocation range;
* start-up: a copy of the installed package without its ``__pycache__`` and an empty
  ``NUMBA_CACHE_DIR``, one fresh process compiling (first shooting, then collocation solve), then
  three loading from the installed package's cache: with the ahead-of-time module if
  ``tendril compile`` built one, and three with ``TENDRIL_AOT=0`` (numba's cache alone);
* memory: what a ``dense=False`` family keeps per member after it is built (tracemalloc), and the
  peak of a family with 200 dense members.

Usage: ``.venv/bin/python benchmarks/perversion.py [--baseline-every K] [--repeat R] [--skip-slow]``
(the family baseline solves every K-th member and scales the time by K; ``--skip-slow`` leaves out
T = 1e-4 and the empty-cache compile).  It runs against whatever ``tendril`` imports, so the same
script times an older tree with ``PYTHONPATH=<old>/src``.
"""

from __future__ import annotations

import argparse
import functools
import gc
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import tendril as t
from tendril import _kernels
from tendril.helices import tension_of_kappa
from tendril.numerics import shooting as sh

ROD = t.Rod()
K, LAM, GAM = ROD.K, ROD.Lambda, ROD.Gamma


def median_time(f, repeat: int, warm: bool = True) -> float:
    """Median CPU seconds of ``f()`` over ``repeat`` calls (after one warm-up call)."""
    if warm:
        f()
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        f()
        times.append(time.process_time() - t0)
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
# floors


def one_pass(T: float | None = None, *, mu: float | None = None, rtol: float, tangent: bool,
             repeat: int = 5, scan: bool = False) -> float:
    """CPU seconds of one compiled shot along the perversion's half orbit at T (or mu); with
    ``scan``, as the scan shoots it (``kernels.shoot_labels`` with its longest step
    ``shooting.SCAN_STEP``, in trees that have one)."""
    pv = _solved(T, mu)
    helix = t.asymptotic_helix(ROD, T, mu=mu)
    sub = sh.fixed_point_subspaces(ROD, helix)
    chart = sh.make_chart(sub)
    label = pv._label
    n = 10 * pv.nodes[0].size + 1000
    S, Y = np.empty(n), np.empty((n, 6))
    p = np.array([ROD.K, ROD.Lambda, ROD.Gamma, ROD.tau0])
    step = getattr(sh, "SCAN_STEP", None)
    if scan and step is not None:
        labels, out = np.array([float(label)]), np.empty((1, 3))
        batch = (chart.Qu, chart.Au, chart.LT, chart.LinvT, labels, sh.START_DISTANCE, sub.Xs, p, sub.Qc,
                 float(rtol), sh.initial_step(sub), step, 1e9, 1, S, Y, out)
        return median_time(lambda: _kernels.shoot_labels(*batch), repeat)
    # trees with shooting.NEWTON_STEP pass the longest step to the kernel (one specialisation for
    # the Newton shots and the scan)
    newton = getattr(sh, "NEWTON_STEP", None)
    steps = (sh.initial_step(sub),) if newton is None else (sh.initial_step(sub), newton)
    args = (chart.Qu, chart.Au, chart.LT, chart.LinvT, float(label), sh.START_DISTANCE, sub.Xs, p, sub.Qc,
            float(rtol), *steps, 1e9, 1, 1 if tangent else 0, S, Y)
    return median_time(lambda: _kernels.shoot(*args), repeat)


@functools.lru_cache(maxsize=8)
def _solved(T: float | None, mu: float | None) -> t.Perversion:
    return t.solve_perversion(ROD, T, mu=mu)


def scan_tolerance(T: float | None = None, *, mu: float | None = None) -> float:
    helix = t.asymptotic_helix(ROD, T, mu=mu)
    f = getattr(sh, "scan_rtol", None)  # older trees scan at 1e-7 everywhere
    return f(sh.fixed_point_subspaces(ROD, helix)) if f is not None else 1e-7


def family_floor(members: list, kernels: dict[str, float], repeat: int) -> tuple[float, float, float, float]:
    """(total, shots, collocations, table) CPU seconds of the family's own floor: for each shooting
    member one compiled pass with the tangent and one without along its own half orbit (a Newton
    step from a predicted label and the shot that confirms it), for each collocation member one
    collocation of its converged orbit from itself (:func:`collocation_floor`), and the kernels
    that make the table from the nodes (Hermite coefficients, summary, axial returns, level set:
    their time inside the family run, ``kernels`` of :func:`compiled_share`)."""
    from tendril.numerics.collocation import collocate_half_orbit

    p = np.array([ROD.K, ROD.Lambda, ROD.Gamma, ROD.tau0])
    shots = colloc = 0.0
    for pv in members:
        sub = pv._sub
        if pv.diagnostics.method == "shooting":
            chart = sh.make_chart(sub)
            n = 10 * pv.nodes[0].size + 1000
            S, Y = np.empty(n), np.empty((n, 6))
            for tangent in (1, 0):
                args = (chart.Qu, chart.Au, chart.LT, chart.LinvT, float(pv._label), sh.START_DISTANCE, sub.Xs, p,
                        sub.Qc, float(pv._shot_rtol), sh.initial_step(sub), sh.NEWTON_STEP, 1e9, 1, tangent, S, Y)
                shots += median_time(lambda a=args: _kernels.shoot(*a), repeat)
        else:
            s = pv.nodes[0]
            colloc += median_time(lambda pv=pv, s=s: collocate_half_orbit(
                ROD, pv._sub, pv._half, length=-float(s[0]), step=float(s[-1] - s[-2]), tol=1e-10), repeat)
    table = sum(kernels.get(k, 0.0) for k in ("hermite_coefficients", "hermite_summary", "axial_core_returns",
                                               "level_set_deviation"))
    return shots + colloc + table, shots, colloc, table


def scratch_floor(T: float | None = None, *, mu: float | None = None, repeat: int = 5) -> float:
    """The scan passes (13 labels over the circle; 12 in trees that shoot label 2 pi once, those
    with ``shooting.SCAN_STEP``) + 3 Newton passes with the tangent (module docstring)."""
    scans = 12 if hasattr(sh, "SCAN_STEP") else 13
    return (scans * one_pass(T, mu=mu, rtol=scan_tolerance(T, mu=mu), tangent=False, repeat=repeat, scan=True)
            + 3 * one_pass(T, mu=mu, rtol=1e-12, tangent=True, repeat=repeat))


def compiled_share(f, repeat: int) -> tuple[float, dict[str, float]]:
    """CPU seconds of ``f()`` (median of ``repeat``) spent in the compiled kernels, by kernel: every
    kernel the package namespace holds is wrapped by a timer while ``f`` runs (the kernels call
    each other inside compiled code, so only the calls from Python are counted, once)."""
    names = [k for k, v in vars(_kernels).items() if hasattr(v, "py_func")]
    spent: dict[str, list[float]] = {k: [] for k in names}
    f()  # compiles / loads what f needs
    saved = {k: getattr(_kernels, k) for k in names}

    def timed(k, g):
        def w(*a):
            t0 = time.process_time()
            try:
                return g(*a)
            finally:
                acc[k] += time.process_time() - t0
        return w

    totals = []
    try:
        for k, g in saved.items():
            setattr(_kernels, k, timed(k, g))
        for _ in range(repeat):
            acc = dict.fromkeys(names, 0.0)
            f()
            totals.append(sum(acc.values()))
            for k in names:
                spent[k].append(acc[k])
    finally:
        for k, g in saved.items():
            setattr(_kernels, k, g)
    by = {k: statistics.median(v) for k, v in spent.items() if statistics.median(v) > 0}
    return statistics.median(totals), by


def collocation_floor(T: float, repeat: int) -> float:
    """One collocation of the converged orbit from itself (module docstring)."""
    from tendril.numerics.collocation import collocate_half_orbit

    pv = t.solve_perversion(ROD, T)
    s = pv.nodes[0]
    return median_time(lambda: collocate_half_orbit(ROD, pv._sub, pv._half, length=-float(s[0]),
                                                    step=float(s[-1] - s[-2]), tol=1e-10), repeat)


# --------------------------------------------------------------------------------------------
# start-up, in fresh processes

FIRST = """
import sys, time
t0 = time.perf_counter()
import tendril as t
t1 = time.perf_counter()
t.solve_perversion(t.Rod(), mu=-0.1, method="shooting")
t2 = time.perf_counter()
if sys.argv[1] == "both":
    t.solve_perversion(t.Rod(), mu=-0.1, method="collocation")
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def start_up(skip_cold: bool) -> dict[str, list[float]]:
    """(import, first shooting solve, first collocation solve) seconds: compiling into an empty cache
    (one process, unless ``skip_cold``), then three processes loading from the in-tree cache."""
    out: dict[str, list[float]] = {}
    src = Path(t.__file__).resolve().parent
    with tempfile.TemporaryDirectory() as d:
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        if not skip_cold:
            shutil.copytree(src, Path(d) / "site" / "tendril", ignore=shutil.ignore_patterns("__pycache__"))
            cold = dict(env, PYTHONPATH=str(Path(d) / "site"), NUMBA_CACHE_DIR=str(Path(d) / "cache"))
            r = subprocess.run([sys.executable, "-c", FIRST, "both"], env=cold, capture_output=True, text=True,
                               check=True)
            out["cold"] = [float(x) for x in r.stdout.split()]
            out["cold_stderr"] = r.stderr.strip()  # type: ignore[assignment]
        for key, extra in (("warm", {}), ("warm_jit", {"TENDRIL_AOT": "0"})):
            warm = []
            for _ in range(3):
                r = subprocess.run([sys.executable, "-c", FIRST, "one"], env=env | extra, capture_output=True,
                                   text=True, check=True)
                warm.append([float(x) for x in r.stdout.split()])
            out[key] = [statistics.median(col) for col in zip(*warm, strict=True)]
    return out


def ahead_of_time_module() -> str | None:
    """The ahead-of-time kernel module a fresh process loads (``tendril compile``), or None (older
    trees have none)."""
    try:
        from tendril.numerics.kernels import _aot
    except ImportError:
        return None
    found = _aot.built_module()
    return None if found is None else str(found)


def family_memory(n: int) -> float:
    """Bytes per member kept by a ``dense=False`` family after it is built."""
    gc.collect()
    tracemalloc.start()
    fam = t.perversion_family(ROD, n=n)
    gc.collect()
    kept = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    del fam
    return kept / n


# --------------------------------------------------------------------------------------------


def family_columns(members: list, repeat: int) -> tuple[float, float]:
    """CPU seconds of the two derived columns of a family table (``width_smooth`` and the
    self-intersection flag, :func:`tendril.geometry.thickness.core_self_intersects`) recomputed for
    ``members``, medians of ``repeat``."""
    from tendril.geometry.thickness import core_self_intersects

    ws = type(members[0]).width_smooth.func
    return (median_time(lambda: [ws(pv) for pv in members], repeat),
            median_time(lambda: [core_self_intersects(pv) for pv in members], repeat))


def row(task: str, value: str, baseline: float | None, ours: float, floor: float | None) -> None:
    b = f"{baseline / ours:>8.0f}x" if baseline is not None else f"{'n/a':>9}"
    f = f"{ours / floor:>8.2f}x" if floor is not None else f"{'n/a':>9}"
    print(f"{task:<52}{value:>12}{b}{f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-every", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-slow", action="store_true")
    args = ap.parse_args()
    kappas = np.linspace(0.02, 0.98, 200)
    tensions = np.array([tension_of_kappa(ROD, k) for k in kappas])
    T_paper = (K / math.sqrt(GAM) - 0.1) ** 2
    R = args.repeat

    one = median_time(lambda: t.solve_perversion(ROD, mu=-0.1), 20 * R)
    fam = median_time(lambda: t.perversion_family(ROD, n=200), R)
    fam_compiled, fam_kernels = compiled_share(lambda: t.perversion_family(ROD, n=200), R)
    f = t.perversion_family(ROD, n=200)
    methods = {m: int(np.sum(f.table["method"] == m)) for m in ("shooting", "collocation")}
    t3 = median_time(lambda: t.solve_perversion(ROD, 1e-3), 3)
    t4 = None if args.skip_slow else median_time(lambda: t.solve_perversion(ROD, 1e-4), 1, warm=False)
    end = median_time(lambda: t.solve_perversion(ROD, 1.333), R)

    floor_one = scratch_floor(mu=-0.1, repeat=20)
    floor_t3 = scratch_floor(1e-3, repeat=3)
    floor_t4 = None if args.skip_slow else scratch_floor(1e-4, repeat=1)
    floor_fam = 200 * 2 * one_pass(mu=-0.1, rtol=1e-12, tangent=True, repeat=20)
    floor_end = collocation_floor(1.333, R)

    b = Baseline(T_paper)
    b_one = median_time(b.solve, 3)
    ours = t.solve_perversion(ROD, mu=-0.1)
    theta = b.solve()
    X0 = b.h.state + b.eps * (b.a * math.cos(theta) + b.b * math.sin(theta))
    sol = solve_ivp(rhs_py, (0, 2000), X0, method="DOP853", rtol=1e-12, atol=1e-14, events=crossing)
    b_err = float(np.max(np.abs(sol.y_events[0][0] - ours.symmetry_point)))
    b_fam, solved, failed = baseline_family(tensions, args.baseline_every)
    b_fam_scaled = b_fam * args.baseline_every

    kept = family_memory(200)
    tracemalloc.start()
    dense = t.perversion_family(ROD, n=200, dense=True)
    _ = [m.width for m in dense.members]
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    cols = family_columns(dense.members, R)
    own = family_floor(dense.members, fam_kernels, R)
    del dense
    su = start_up(args.skip_slow)

    print(f"tendril {t.__version__}, numba {'on' if _kernels.HAVE_NUMBA else 'off'}, {os.cpu_count()} CPUs; "
          "CPU-time medians (start-up: wall time of fresh processes)")
    print(f"{'task':<52}{'tendril':>12}{'baseline':>9}{'/floor':>9}")
    if t4 is not None:
        row("T = 1e-4 from scratch (orbit ~2e5 long)", f"{t4:.2f}s", None, t4, floor_t4)
    row("T = 1e-3 from scratch", f"{t3:.3f}s", None, t3, floor_t3)
    row("one orbit from scratch, mu = -0.1", f"{one * 1e3:.3f}ms", b_one, one, floor_one)
    note = "" if args.baseline_every == 1 else f" (baseline: {solved + failed} members x{args.baseline_every})"
    row("200-member family 0.02K..0.98K", f"{fam:.3f}s", b_fam_scaled, fam, floor_fam)
    print(f"  of which the derived columns: width_smooth {cols[0] * 1e3:.1f} ms, self-intersection flag "
          f"{cols[1] * 1e3:.1f} ms (per 200 members)")
    print(f"  its own floor {own[0]:.3f} s ({fam / own[0]:.2f}x): one pass with the tangent and one without per "
          f"shooting member on its own orbit {own[1]:.3f} s, the collocation members from themselves "
          f"{own[2]:.3f} s, the table's kernels {own[3]:.3f} s")
    top = sorted(fam_kernels.items(), key=lambda kv: -kv[1])[:4]
    print(f"  of which compiled kernels {fam_compiled:.3f} s: "
          + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in top) + f"; {methods['collocation']} collocation members")
    w, wj, aot = su["warm"], su["warm_jit"], ahead_of_time_module()
    row("first solve, fresh process, disk cache (+import)", f"{w[1]:.2f}s", None, w[1], None)
    print(f"  import tendril {w[0]:.2f} s; import + first solve {w[0] + w[1]:.2f} s; ahead-of-time module: "
          + (aot or "none (tendril compile builds it)"))
    row("  the same from numba's cache alone (TENDRIL_AOT=0)", f"{wj[1]:.2f}s", None, wj[1], None)
    if "cold" in su:
        c = su["cold"]
        row("first solve, empty numba cache (shoot, +colloc)", f"{c[1]:.1f}s", None, c[1], None)
        print(f"  then the first collocation solve {c[2]:.1f} s: compiling for both {c[1] + c[2]:.1f} s; "
              f"stderr: {su['cold_stderr'] or '(nothing)'}")
    row("T = 1.333 (collocation, 99.98 % of K^2/Gamma)", f"{end:.3f}s", None, end, floor_end)
    row("family memory with dense=False, per member", f"{kept / 1e3:.2f}kB", None, kept, None)
    print(f"  family methods: {methods}; baseline solved {solved}, failed {failed}{note}")
    print(f"  baseline symmetry point vs tendril: max |dX(0)| = {b_err:.2e}")
    print(f"  floors: mu = -0.1 {floor_one * 1e3:.3f} ms, T = 1e-3 {floor_t3:.3f} s"
          + (f", T = 1e-4 {floor_t4:.2f} s" if floor_t4 is not None else "")
          + f", family {floor_fam:.3f} s, T = 1.333 {floor_end:.3f} s")
    print(f"{'peak memory, family with 200 dense members':<52}{peak:>10.1f}MB")


if __name__ == "__main__":
    main()
