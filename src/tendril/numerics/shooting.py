"""Reversible shooting for connections leaving the helix X+ (section 7, docs/errata.md #9, 31, 32).

The pieces are separate so that other connections (homoclinic orbits, orbits with several
crossings, periodic chains) can reuse them.  The subspaces at X+ and the chart of its unstable
manifold (:func:`fixed_point_subspaces`, :class:`Chart`, :func:`amplification`) live in
:mod:`tendril.numerics.manifold` and are re-exported here:

* :func:`integrate` -- the compiled DOP853 integration of the deviation Y = X - X+ (with tangent
  vectors) until the n-th crossing of a coordinate level.
* :func:`shoot` / :func:`solve_label` / :func:`find_brackets` / :func:`shoot_from_scratch` --
  the shooting residual F2 at the first downward crossing of F1 = 0 (Fix(R1) = {F1 = F2 = 0}
  on the level set, docs/errata.md #31), its Newton solution, and the search for brackets without a guess.

Why the deviation: X+ is O(1) while the start is 1e-9 away from it; integrating Y keeps full
relative precision along the tail (error control relative to |Y|), so the result does not depend
on epsilon (docs/numerics.md: with the state itself epsilon = 1e-8 already loses digits).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator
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
           "solve_label", "find_brackets", "shoot_from_scratch", "amplification", "scan_rtol", "SCAN_RTOL"]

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


class _NodeBuffers(threading.local):
    """Per thread: the node storage of the last shots, reused while small (a shot copies out its
    nodes), and for the last few fixed points the node count their shots needed, so that the shots
    of a long orbit (towards T = 0, 1e5 nodes and more) are not each first run into a buffer too
    short and repeated."""

    def __init__(self) -> None:
        self.S = np.empty(0)
        self.Y = np.empty((0, 6))
        self.needed: dict[int, int] = {}

    def get(self, n: int) -> tuple[NDArray, NDArray]:
        if self.S.size >= n:
            return self.S, self.Y
        S, Y = np.empty(n), np.empty((n, 6))
        if n <= _KEEP_NODES:
            self.S, self.Y = S, Y
        return S, Y


#: Node buffers up to this size (2.8 MB, the default storage of a shot) are kept per thread for the
#: next shot.
_KEEP_NODES = 50_000
_BUFFERS = _NodeBuffers()


def shoot(rod: Rod, sub: Subspaces, chart: Chart, label: float, *, rtol: float, crossing: int = 1,
          s_max: float | None = None, derivative: bool = True, max_nodes: int = 50_000) -> Shot:
    """Integrate from the start point of ``label`` (:meth:`Chart.start`) to the ``crossing``-th
    downward crossing of F1 = 0 and return F2 there (the reversibility condition, docs/errata.md #31) with
    its derivative: with F1(s*) = 0 fixing s*(label), dG/dlabel = Z2 - F2' Z1 / F1'.

    ``s_max`` defaults to 100 times the tail length ln(1/START_DISTANCE)/Re(lambda); the node storage
    starts at ``max_nodes`` (or at what this thread's shots from the same fixed point needed) and
    grows tenfold, up to 5e6 nodes, when a shot runs out of it."""
    if s_max is None:
        s_max = 100.0 * math.log(1.0 / START_DISTANCE) / (0.5 * (sub.Au[0, 0] + sub.Au[1, 1]))
    buffers = _BUFFERS
    cap = min(5_000_000, max(max_nodes, buffers.needed.get(id(sub), 0)))
    p = kernel_params(rod)
    while True:
        S, Yo = buffers.get(cap)
        try:
            st, n, G, dG, _, X = kn.shoot(chart.Qu, chart.Au, chart.LT, chart.LinvT, float(label), START_DISTANCE,
                                          sub.Xs, p, sub.Qc, float(rtol), initial_step(sub),
                                          float(s_max), int(crossing), 1 if derivative else 0, S, Yo)
        except NUMERICAL_ERRORS as e:
            return _failed_shot(label, f"{type(e).__name__} in the shot from label {float(label):.12g}: {e}")
        if st != kn.EVENT_MAX_STEPS or S.size >= 5_000_000:
            break
        cap = min(5_000_000, 10 * S.size)
        if len(buffers.needed) >= 8:
            buffers.needed.pop(next(iter(buffers.needed)))
        buffers.needed[id(sub)] = cap
    reason = "" if st == kn.EVENT_FOUND else _SHOT_FAILURES.get(int(st), f"kernel status {st}")
    if n == 0:
        reason = "no start point on the unstable manifold (the linear flow or the level-set correction failed)"
    return Shot(float(label), float(G), float(dG), X, int(st), S[:n].copy(), Yo[:n].copy(), reason)


def _scan_shots(rod: Rod, sub: Subspaces, chart: Chart, labels: NDArray, *, rtol: float, crossing: int) -> list[Shot]:
    """:func:`shoot` without the derivative from each of ``labels``, in one compiled call: the shots
    carry the label, F2 and F3 at the crossing and the status, not the nodes.  The first is shot on
    its own (which sizes the node storage for a long orbit); a shot that still runs out of storage,
    or a batch that raises, is repeated one by one by :func:`shoot`."""
    first = shoot(rod, sub, chart, float(labels[0]), rtol=rtol, crossing=crossing, derivative=False)
    if labels.size == 1:
        return [first]
    labels = labels[1:]
    s_max = 100.0 * math.log(1.0 / START_DISTANCE) / (0.5 * (sub.Au[0, 0] + sub.Au[1, 1]))
    cap = max(50_000, _BUFFERS.needed.get(id(sub), 0))
    S, Yo = _BUFFERS.get(cap)
    out = np.empty((labels.size, 3))
    try:
        kn.shoot_labels(chart.Qu, chart.Au, chart.LT, chart.LinvT, np.ascontiguousarray(labels, dtype=float),
                        START_DISTANCE, sub.Xs, kernel_params(rod), sub.Qc, float(rtol), initial_step(sub),
                        float(s_max), int(crossing), S, Yo, out)
    except NUMERICAL_ERRORS:
        return [first] + [shoot(rod, sub, chart, float(x), rtol=rtol, crossing=crossing, derivative=False)
                          for x in labels]
    shots = [first]
    empty_s, empty_Y = np.empty(0), np.empty((0, 6))
    for x, (st, G, F3) in zip(labels.tolist(), out.tolist(), strict=True):
        if int(st) == kn.EVENT_MAX_STEPS:
            shots.append(shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=False))
            continue
        X = np.array([math.nan, G, F3, math.nan, math.nan, math.nan])
        shots.append(Shot(x, G, math.nan, X, int(st), empty_s, empty_Y,
                          "" if int(st) == kn.EVENT_FOUND else _SHOT_FAILURES.get(int(st), f"kernel status {st}")))
    return shots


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
                max_iter: int = 30, max_step: float = 0.5, steer: bool = False) -> tuple[Shot, int]:
    """Newton's method on the label for F2 = 0 at a crossing with F3 > 0 (the physical perversion;
    the crossing with F3 = -T is another connection, docs/errata.md #31).

    Converged when |F2| <= 1e-2 tol (the orbit then differs from the connection by about as much,
    since dX/dlabel and dF2/dlabel are of the same size), or when |F2| <= 0.1 tol and the iteration
    has reached its noise floor (no tenfold decrease, or a step below the resolution of the label).  Near the solution the
    derivative is reused instead of integrated again.  ``bracket`` = (a, G(a), b, G(b)) with a sign
    change safeguards the iteration by bisection; without it steps are limited to ``max_step``.
    Returns the best shot (its nodes are the orbit) and the number of shots; raises
    :class:`ConvergenceError` with the history otherwise.

    With ``steer`` (for a guess far from the root, as from a scan), while |F2| > 1e-6 the shots
    integrate at the coarser tolerance ``min(1e-8, 1e4 rtol)`` (a third of the steps at rtol = 1e-12;
    finer on long orbits, :func:`_length_factor`): they only steer the label towards the root, whose
    last one or two shots, the ones judged and returned, are at ``rtol``.
    """
    if bracket is not None:
        (lo, g_lo), (hi, _) = sorted([bracket[:2], bracket[2:]])
    x = label
    history: list[tuple[float, float]] = []
    best: Shot | None = None
    dG = math.nan
    why = f"no convergence in {max_iter} shots"
    coarse_rtol = max(rtol, min(1e-8, 1e4 * rtol) * _length_factor(sub, 1e-2))
    coarse = steer and coarse_rtol > rtol
    for it in range(1, max_iter + 1):
        need_derivative = not (math.isfinite(dG) and history and abs(history[-1][1]) <= 1e-6)
        steering = coarse
        sh = shoot(rod, sub, chart, x, rtol=coarse_rtol if steering else rtol, crossing=crossing,
                   derivative=need_derivative)
        if not sh.ok:
            if steering:  # a steering shot is not judged: shoot again at rtol
                coarse = False
                continue
            why = f"the orbit lost its crossing of F1 = 0 ({sh.reason or 'F2 is not finite there'})"
            break
        if need_derivative:
            dG = sh.dG
        if steering:
            coarse = abs(sh.G) > 1e-6
        elif sh.X[2] > 0 and (best is None or abs(sh.G) < abs(best.G)):
            best = sh
        previous = history[-1][1] if history else math.inf
        history.append((x, sh.G))
        step = sh.G / dG if dG != 0 and math.isfinite(dG) else math.inf
        if not steering:
            if abs(sh.G) <= 1e-2 * tol and sh.X[2] > 0:
                return sh, it
            floor = abs(sh.G) > 0.1 * abs(previous) or abs(step) <= 8e-16 * max(1.0, abs(x))
            if best is not None and abs(best.G) <= 0.1 * tol and floor:
                return best, it
            if abs(sh.G) <= 1e-2 * tol:
                why = f"converged to the connection with F3 = {sh.X[2]:.6g} (= -T), not the perversion"
                break
        if bracket is not None:
            if steering and not coarse:  # F2 is within the steering shot's error: no side for the bracket
                pass
            elif (sh.G > 0) == (g_lo > 0):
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
        if xn == x and not steering:
            why = f"Newton stalled at F2 = {sh.G:.3g} (the shooting function is not resolved further)"
            break
        x = xn
    tail = ", ".join(f"({a:.12g}, {b:.3g})" for a, b in history[-3:])
    raise ConvergenceError(f"shooting failed after {len(history)} shots: {why}; last (label, F2) = {tail}")


#: Label counts of the successive scans of :func:`shoot_from_scratch`.
SCRATCH_SCANS = (12, 48, 192)

#: Integration tolerance of the scans (:func:`scan_rtol`) on orbits of moderate length.
SCAN_RTOL = 1e-7


def _length_factor(sub: Subspaces, rate: float) -> float:
    """min(1, (a/rate)^2) for the mean unstable rate a = tr(Au)/2: how much finer a tolerance must be
    to keep the error of F2 at the crossing where it is on orbits of tail rate ``rate``.  As T -> 0 the
    orbit grows like 1/a and the phase error of its oscillation (rate ~1) like the number of steps
    times the error per step, which the label then amplifies once more: at T = 1e-4 (a = 1e-4) a scan
    at rtol 1e-7 gets F2 at the crossing wrong by more than its size."""
    a = 0.5 * float(sub.Au[0, 0] + sub.Au[1, 1])
    return min(1.0, (a / rate) ** 2) if a > 0 else 1.0


def scan_rtol(sub: Subspaces) -> float:
    """The integration tolerance of the label scans: :data:`SCAN_RTOL`, down to 1e-9 as the orbit
    grows towards T = 0 (:func:`_length_factor` with rate 1e-3)."""
    return SCAN_RTOL * max(1e-2, _length_factor(sub, 1e-3))


def _scan_brackets(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, center: float, half_width: float,
                   n: int, depth: int, rtol: float, crossing: int, lazy: bool) -> Iterator[tuple[float, float, float, float]]:
    """The brackets of :func:`find_brackets`, one at a time.  Beside each jump of the crossing map the
    scan bisects towards the jump.  With ``lazy`` the sign changes between valid neighbours come first
    (they cost no more shots), then the jumps, most promising first (the smallest |F2| at their valid
    end), each refined only until F2 changes sign (the bracket is then safeguarded by
    :func:`solve_label`): a caller that stops at the first verified root does not pay for the other
    refinements (towards T = 0 a refinement is 12 shots along an orbit ~1e5 long)."""

    def valid(sh: Shot) -> bool:
        return sh.ok and sh.X[2] > 0.5 * tension

    def one(x: float) -> Shot:
        return shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=False)

    shots = _scan_shots(rod, sub, chart, np.linspace(center - half_width, center + half_width, n + 1), rtol=rtol,
                        crossing=crossing)
    jumps, plain = [], []
    for a, b in zip(shots[:-1], shots[1:], strict=True):
        if valid(a) != valid(b):
            jumps.append((a, b) if valid(a) else (b, a))
        elif valid(a) and (a.G > 0) != (b.G > 0):
            plain.append((a.label, a.G, b.label, b.G))
    if lazy:
        jumps.sort(key=lambda fb: abs(fb[0].G))
        yield from plain
    found = []
    for far, bad in jumps:
        # bisect to the jump; a sign change between the valid end and the point at the jump
        good = far
        for _ in range(depth):
            m = one(0.5 * (good.label + bad.label))
            good, bad = (m, bad) if valid(m) else (good, m)
            if lazy and (good.G > 0) != (far.G > 0):
                break
        if (good.G > 0) != (far.G > 0):
            if lazy:
                yield good.label, good.G, far.label, far.G
            else:
                found.append((good.label, good.G, far.label, far.G))
    if not lazy:
        yield from sorted(found + plain, key=lambda br: abs(br[2] - br[0]))


def find_brackets(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, center: float = math.pi,
                  half_width: float = math.pi, n: int = 12, depth: int = 12, rtol: float = 1e-7,
                  crossing: int = 1) -> list[tuple[float, float, float, float]]:
    """Brackets (a, G(a), b, G(b)) of sign changes of F2 at crossings with F3 near +T, scanning
    ``n`` labels over [center - half_width, center + half_width] and refining around jumps of the
    crossing map: the perversion typically sits beside a jump (docs/numerics.md: root finders hit such
    jumps often), in a window that a coarse scan misses.  Most promising (narrowest) first."""
    return list(_scan_brackets(rod, sub, chart, tension, center=center, half_width=half_width, n=n, depth=depth,
                               rtol=rtol, crossing=crossing, lazy=False))


def shoot_from_scratch(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, rtol: float, tol: float,
                       center: float = math.pi, half_width: float = math.pi,
                       scans: tuple[int, ...] = SCRATCH_SCANS) -> tuple[Shot, int]:
    """The perversion by shooting without a guess: a scan of the labels within ``half_width`` of
    ``center`` for brackets (:func:`find_brackets`, refined lazily: most promising jump first, each
    only until F2 changes sign), then :func:`solve_label` on each bracket until one converges
    (roots are verified, not trusted).  When a scan finds no root (the window beside a jump of the
    crossing map narrows, e.g. as Gamma -> 4/3), it is repeated with the next label count of
    ``scans`` (default 4 and 16 times more labels).  Returns (final shot, number of shots)."""
    errors: list[str] = []
    for n in scans:
        count = 0
        for br in _scan_brackets(rod, sub, chart, tension, center=center, half_width=half_width, n=n, depth=12,
                                 rtol=scan_rtol(sub), crossing=1, lazy=True):
            count += 1
            try:
                guess = br[0] - br[1] * (br[2] - br[0]) / (br[3] - br[1])
                return solve_label(rod, sub, chart, guess, rtol=rtol, tol=tol, bracket=br, steer=True)
            except ConvergenceError as e:
                errors.append(str(e))
        errors.append(f"{count} brackets from {n} labels")
    raise ConvergenceError(f"no perversion found by shooting at T = {tension:.12g} (scans of "
                           f"{', '.join(map(str, scans))} labels; no verified sign change of F2 at a "
                           f"crossing with F3 > 0: {'; '.join(errors)}); try method='collocation' from a "
                           "neighbouring member (perversion_family) or find_connections, which scans finer")
