"""Reversible shooting for connections leaving the helix X+ (section 7, ERRATA 9, 31, 32).

The pieces are separate so that other connections (homoclinic orbits, orbits with several
crossings, periodic chains) can reuse them.  The subspaces at X+ and the chart of its unstable
manifold (:func:`fixed_point_subspaces`, :class:`Chart`, :func:`amplification`) live in
:mod:`tendril.numerics.manifold` and are re-exported here:

* :func:`integrate` -- the compiled DOP853 integration of the deviation Y = X - X+ (with tangent
  vectors) until the n-th crossing of a coordinate level.
* :func:`shoot` / :func:`solve_label` / :func:`find_brackets` / :func:`shoot_from_scratch` --
  the shooting residual F2 at the first downward crossing of F1 = 0 (Fix(R1) = {F1 = F2 = 0}
  on the level set, ERRATA 31), its Newton solution, and the search for brackets without a guess.

Why the deviation: X+ is O(1) while the start is 1e-9 away from it; integrating Y keeps full
relative precision along the tail (error control relative to |Y|), so the result does not depend
on epsilon (NUMERICS.md: with the state itself epsilon = 1e-8 already loses digits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError
from ..model.rod import Rod
from . import kernels as kn
from .manifold import (
    START_DISTANCE,
    Chart,
    Subspaces,
    amplification,
    fixed_point_subspaces,
    initial_step,
    level_set_deviation,
    level_set_gradient,
    make_chart,
)
from .system import NUMERICAL_ERRORS, kernel_params

__all__ = ["NUMERICAL_ERRORS", "START_DISTANCE", "Subspaces", "fixed_point_subspaces", "level_set_deviation",
           "level_set_gradient", "Chart", "make_chart", "Trajectory", "integrate", "Shot", "shoot",
           "solve_label", "find_brackets", "shoot_from_scratch", "amplification"]

# --------------------------------------------------------------------------------------------
# integration


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`integrate`: kernel ``status``, nodes ``s`` (n,) and ``Y`` (n, 6) of the
    deviation, the full end state ``W`` (with tangent vectors) and its derivative ``dW``."""

    status: int
    s: NDArray
    Y: NDArray
    W: NDArray
    dW: NDArray

    @property
    def found(self) -> bool:
        """Stopped at the requested crossing."""
        return self.status == kn.EVENT_FOUND

    @property
    def spanned(self) -> bool:
        """Reached ``s_max`` (without the event, if one was asked for)."""
        return self.status == kn.EVENT_SPAN_END


def integrate(rod: Rod, Xs: NDArray, W0: NDArray, *, s_max: float, rtol: float, n_tangent: int = 0,
              event: tuple[int, float, int, int] | None = (0, 0.0, -1, 1), h0: float = 0.05,
              h_max: float = 1.0, y_bound: float = 1e3, max_nodes: int = 50_000) -> Trajectory:
    """Integrate Y' = g(X* + Y), Y = X - X*, with ``n_tangent`` variational copies stacked in ``W0``,
    from s = 0 (compiled DOP853 with error control relative to |Y|).

    ``event`` = (index, level, direction, count): stop at the ``count``-th crossing of
    X[index] = level in ``direction`` (-1 down, +1 up, 0 both); the default is the first downward
    crossing of F1 = 0; None integrates to ``s_max``.
    """
    idx, lev, direction, count = event if event is not None else (0, 0.0, 0, 0)
    while True:
        S = np.empty(max_nodes)
        Yo = np.empty((max_nodes, 6))
        try:
            st, n, _, W, dW = kn.dop853(np.ascontiguousarray(W0, dtype=float), Xs, kernel_params(rod), n_tangent,
                                        float(s_max), float(rtol), 1e-300, float(h0), float(h_max), int(idx),
                                        float(lev), int(direction), int(count), float(y_bound), S, Yo)
        except NUMERICAL_ERRORS:  # a failed integration, as for non-finite values
            W = np.full(len(W0), math.nan)
            return Trajectory(kn.EVENT_FAILED, np.empty(0), np.empty((0, 6)), W, W.copy())
        if st != kn.EVENT_MAX_STEPS or max_nodes >= 5_000_000:
            break
        max_nodes *= 10
    return Trajectory(int(st), S[:n].copy(), Yo[:n].copy(), W, dW)


# --------------------------------------------------------------------------------------------
# the shooting residual and its solution


@dataclass(frozen=True)
class Shot:
    """One shot from the orbit ``label``: residual ``G`` = F2 at the crossing of F1 = 0, dG/dlabel
    ``dG``, the crossing state ``X``, kernel ``status`` and the nodes ``s``, ``Y`` (deviation);
    ``reason`` says why a shot that is not :attr:`ok` failed."""

    label: float
    G: float
    dG: float
    X: NDArray
    status: int
    s: NDArray
    Y: NDArray
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status == kn.EVENT_FOUND and math.isfinite(self.G)


def shoot(rod: Rod, sub: Subspaces, chart: Chart, label: float, *, rtol: float, crossing: int = 1,
          s_max: float | None = None, derivative: bool = True, max_nodes: int = 50_000) -> Shot:
    """Integrate from the start point of ``label`` (:meth:`Chart.start`) to the ``crossing``-th
    downward crossing of F1 = 0 and return F2 there (the reversibility condition, ERRATA 31) with
    its derivative: with F1(s*) = 0 fixing s*(label), dG/dlabel = Z2 - F2' Z1 / F1'.

    ``s_max`` defaults to 100 times the tail length ln(1/START_DISTANCE)/Re(lambda)."""
    if s_max is None:
        s_max = 100.0 * math.log(1.0 / START_DISTANCE) / (0.5 * float(np.trace(sub.Au)))
    while True:
        S = np.empty(max_nodes)
        Yo = np.empty((max_nodes, 6))
        try:
            st, n, G, dG, _, X = kn.shoot(chart.Qu, chart.Au, chart.LT, chart.LinvT, float(label), START_DISTANCE,
                                          sub.Xs, kernel_params(rod), sub.Qc, float(rtol), initial_step(sub),
                                          float(s_max), int(crossing), 1 if derivative else 0, S, Yo)
        except NUMERICAL_ERRORS as e:
            return _failed_shot(label, f"{type(e).__name__} in the shot from label {float(label):.12g}: {e}")
        if st != kn.EVENT_MAX_STEPS or max_nodes >= 5_000_000:
            break
        max_nodes *= 10
    reason = "" if st == kn.EVENT_FOUND else _SHOT_FAILURES.get(int(st), f"kernel status {st}")
    if n == 0:
        reason = "no start point on the unstable manifold (the linear flow or the level-set correction failed)"
    return Shot(float(label), float(G), float(dG), X, int(st), S[:n].copy(), Yo[:n].copy(), reason)


_SHOT_FAILURES = {
    kn.EVENT_SPAN_END: "no crossing of F1 = 0 before s_max",
    kn.EVENT_MAX_STEPS: "the integration ran out of steps (5e6 nodes)",
    kn.EVENT_FAILED: "the integration failed (non-finite values, step-size underflow or |Y| > 1e3)",
}


def _failed_shot(label: float, reason: str) -> Shot:
    nan = math.nan
    return Shot(float(label), nan, nan, np.full(6, nan), kn.EVENT_FAILED, np.empty(0), np.empty((0, 6)), reason)


def solve_label(rod: Rod, sub: Subspaces, chart: Chart, label: float, *, rtol: float, tol: float,
                bracket: tuple[float, float, float, float] | None = None, crossing: int = 1,
                max_iter: int = 30, max_step: float = 0.5) -> tuple[Shot, int]:
    """Newton's method on the label for F2 = 0 at a crossing with F3 > 0 (the physical perversion;
    the crossing with F3 = -T is another connection, ERRATA 31).

    Converged when |F2| <= 1e-2 tol (the orbit then differs from the connection by about as much,
    since dX/dlabel and dF2/dlabel are of the same size), or when |F2| <= 0.1 tol and the iteration
    has reached its noise floor (no tenfold decrease, or a step below the resolution of the label).  Near the solution the
    derivative is reused instead of integrated again.  ``bracket`` = (a, G(a), b, G(b)) with a sign
    change safeguards the iteration by bisection; without it steps are limited to ``max_step``.
    Returns the best shot (its nodes are the orbit) and the number of shots; raises
    :class:`ConvergenceError` with the history otherwise.
    """
    if bracket is not None:
        (lo, g_lo), (hi, _) = sorted([bracket[:2], bracket[2:]])
    x = label
    history: list[tuple[float, float]] = []
    best: Shot | None = None
    dG = math.nan
    why = f"no convergence in {max_iter} shots"
    for it in range(1, max_iter + 1):
        need_derivative = not (math.isfinite(dG) and history and abs(history[-1][1]) <= 1e-6)
        sh = shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=need_derivative)
        if not sh.ok:
            why = f"the orbit lost its crossing of F1 = 0 ({sh.reason or 'F2 is not finite there'})"
            break
        if need_derivative:
            dG = sh.dG
        if sh.X[2] > 0 and (best is None or abs(sh.G) < abs(best.G)):
            best = sh
        previous = history[-1][1] if history else math.inf
        history.append((x, sh.G))
        step = sh.G / dG if dG != 0 and math.isfinite(dG) else math.inf
        if abs(sh.G) <= 1e-2 * tol and sh.X[2] > 0:
            return sh, it
        floor = abs(sh.G) > 0.1 * abs(previous) or abs(step) <= 8e-16 * max(1.0, abs(x))
        if best is not None and abs(best.G) <= 0.1 * tol and floor:
            return best, it
        if abs(sh.G) <= 1e-2 * tol:
            why = f"converged to the connection with F3 = {sh.X[2]:.6g} (= -T), not the perversion"
            break
        if bracket is not None:
            if (sh.G > 0) == (g_lo > 0):
                lo, g_lo = x, sh.G
            else:
                hi = x
            xn = x - step
            if not (lo < xn < hi):
                xn = 0.5 * (lo + hi)
            if hi - lo <= 4e-16 * max(1.0, abs(x)):
                why = (f"the bracket shrank to a point with F2 = {sh.G:.3g}: a jump of the crossing map, "
                       "or a shooting function not resolved to the tolerance")
                break
        else:
            xn = x - max(-max_step, min(max_step, step))
        if xn == x:
            why = f"Newton stalled at F2 = {sh.G:.3g} (the shooting function is not resolved further)"
            break
        x = xn
    tail = ", ".join(f"({a:.12g}, {b:.3g})" for a, b in history[-3:])
    raise ConvergenceError(f"shooting failed after {len(history)} shots: {why}; last (label, F2) = {tail}")


#: Label counts of the successive scans of :func:`shoot_from_scratch`.
SCRATCH_SCANS = (12, 48, 192)


def find_brackets(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, center: float = math.pi,
                  half_width: float = math.pi, n: int = 12, depth: int = 12, rtol: float = 1e-7,
                  crossing: int = 1) -> list[tuple[float, float, float, float]]:
    """Brackets (a, G(a), b, G(b)) of sign changes of F2 at crossings with F3 near +T, scanning
    ``n`` labels over [center - half_width, center + half_width] and refining around jumps of the
    crossing map: the perversion typically sits beside a jump (NUMERICS.md: root finders hit such
    jumps often), in a window that a coarse scan misses.  Most promising (narrowest) first."""

    def valid(sh: Shot) -> bool:
        return sh.ok and sh.X[2] > 0.5 * tension

    def one(x: float) -> Shot:
        return shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=False)

    shots = [one(float(x)) for x in np.linspace(center - half_width, center + half_width, n + 1)]
    found = []
    for a, b in zip(shots[:-1], shots[1:], strict=True):
        if valid(a) != valid(b):
            # bisect to the jump; a sign change between the valid end and the point at the jump
            far, bad = (a, b) if valid(a) else (b, a)
            good = far
            for _ in range(depth):
                m = one(0.5 * (good.label + bad.label))
                good, bad = (m, bad) if valid(m) else (good, m)
            if (good.G > 0) != (far.G > 0):
                found.append((good.label, good.G, far.label, far.G))
        elif valid(a) and (a.G > 0) != (b.G > 0):
            found.append((a.label, a.G, b.label, b.G))
    return sorted(found, key=lambda br: abs(br[2] - br[0]))


def shoot_from_scratch(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, rtol: float, tol: float,
                       center: float = math.pi, half_width: float = math.pi,
                       scans: tuple[int, ...] = SCRATCH_SCANS) -> tuple[Shot, int]:
    """The perversion by shooting without a guess: :func:`find_brackets` (over the labels within
    ``half_width`` of ``center``), then :func:`solve_label` on each bracket until one converges
    (roots are verified, not trusted).  When a scan finds no root (the window beside a jump of the
    crossing map narrows, e.g. as Gamma -> 4/3), it is repeated with the next label count of
    ``scans`` (default 4 and 16 times more labels).  Returns (final shot, number of shots)."""
    errors: list[str] = []
    for n in scans:
        brackets = find_brackets(rod, sub, chart, tension, center=center, half_width=half_width, n=n)
        for br in brackets:
            try:
                guess = br[0] - br[1] * (br[2] - br[0]) / (br[3] - br[1])
                return solve_label(rod, sub, chart, guess, rtol=rtol, tol=tol, bracket=br)
            except ConvergenceError as e:
                errors.append(str(e))
        errors.append(f"{len(brackets)} brackets from {n} labels")
    raise ConvergenceError(f"no perversion found by shooting at T = {tension:.12g} (scans of "
                           f"{', '.join(map(str, scans))} labels; no verified sign change of F2 at a "
                           f"crossing with F3 > 0: {'; '.join(errors)}); try method='collocation' from a "
                           "neighbouring member (perversion_family) or find_connections, which scans finer")
