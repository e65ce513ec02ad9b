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
from typing import Any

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
           "solve_label", "find_brackets", "shoot_from_scratch", "amplification", "scan_rtol", "SCAN_RTOL",
           "SHORT_RATE", "SCAN_STEP"]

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
    nodes), and for the last few fixed points the node count their shots needed and the (rtol,
    nodes) of their last shot, so that the shots of a long orbit (towards T = 0, 1e5 nodes and
    more) are not each first run into a buffer too short and repeated, nor the first shot at a
    finer tolerance (:meth:`estimate`)."""

    def __init__(self) -> None:
        self.S = np.empty(0)
        self.Y = np.empty((0, 6))
        self.needed: dict[int, int] = {}
        self.last: dict[int, tuple[float, int]] = {}

    def estimate(self, key: int, rtol: float) -> int:
        """Nodes a shot at ``rtol`` from the fixed point ``key`` will need, from its last shot at the
        same or a coarser tolerance: DOP853's steps scale like rtol^(1/8) (25 % margin); 0 if unknown."""
        rtol_last, n = self.last.get(key, (0.0, 0))
        return int(1.25 * n * (rtol_last / rtol) ** 0.125) + 100 if rtol <= rtol_last else 0

    def remember(self, table: dict[int, Any], key: int, value: Any) -> None:
        """``table[key] = value``, keeping the last 8 fixed points."""
        if key not in table and len(table) >= 8:
            table.pop(next(iter(table)))
        table[key] = value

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
    key = id(sub)
    cap = min(5_000_000, max(max_nodes, buffers.needed.get(key, 0), buffers.estimate(key, float(rtol))))
    p = kernel_params(rod)
    while True:
        S, Yo = buffers.get(cap)
        try:
            st, n, G, dG, _, X = kn.shoot(chart.Qu, chart.Au, chart.LT, chart.LinvT, float(label), START_DISTANCE,
                                          sub.Xs, p, sub.Qc, float(rtol), initial_step(sub), NEWTON_STEP,
                                          float(s_max), int(crossing), 1 if derivative else 0, S, Yo)
        except NUMERICAL_ERRORS as e:
            return _failed_shot(label, f"{type(e).__name__} in the shot from label {float(label):.12g}: {e}")
        if st != kn.EVENT_MAX_STEPS or S.size >= 5_000_000:
            break
        cap = min(5_000_000, 10 * S.size)
        buffers.remember(buffers.needed, key, cap)
    buffers.remember(buffers.last, key, (float(rtol), int(n)))
    reason = "" if st == kn.EVENT_FOUND else _SHOT_FAILURES.get(int(st), f"kernel status {st}")
    if n == 0:
        reason = "no start point on the unstable manifold (the linear flow or the level-set correction failed)"
    return Shot(float(label), float(G), float(dG), X, int(st), S[:n].copy(), Yo[:n].copy(), reason)


def _scan_shots(rod: Rod, sub: Subspaces, chart: Chart, labels: NDArray, *, rtol: float,
                crossing: int) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`shoot` without the derivative from each of ``labels``, in one compiled call: (status,
    F2, F3) at the crossing for each label, no nodes.  A scan over the whole circle (the last label
    2 pi after the first: the same orbit) shoots the first once.  If the first shot of the batch runs
    out of node storage (a long orbit towards T = 0), the batch stops there and every label is shot
    on its own by :func:`shoot`, the first sizing the storage for the others (on such orbits a shot
    takes milliseconds and more: the calls cost nothing); so is a shot that runs out of storage
    later, and every label of a batch that raises."""
    labels = np.ascontiguousarray(labels, dtype=float)
    periodic = labels.size > 1 and abs(labels[-1] - labels[0] - 2 * math.pi) <= 1e-12 * max(1.0, abs(labels[0]))
    full = np.empty((labels.size, 3))
    todo, out = (labels[:-1], full[:-1]) if periodic else (labels, full)
    if not _shoot_batch(rod, sub, chart, todo, rtol, crossing, out):
        out[:] = [_scan_row(shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=False))
                  for x in todo.tolist()]
    # shots that ran out of storage, and those a batch left out after its first one did (status -1)
    for k in np.flatnonzero((out[:, 0] == kn.EVENT_MAX_STEPS) | (out[:, 0] < 0)).tolist():
        out[k] = _scan_row(shoot(rod, sub, chart, float(todo[k]), rtol=rtol, crossing=crossing, derivative=False))
    if periodic:
        full[-1] = full[0]
    return full[:, 0].astype(int), full[:, 1], full[:, 2]


def _shoot_batch(rod: Rod, sub: Subspaces, chart: Chart, labels: NDArray, rtol: float, crossing: int,
                 out: NDArray) -> bool:
    """``kernels.shoot_labels`` into ``out`` (C-contiguous rows: status, F2, F3); False if it raised."""
    s_max = 100.0 * math.log(1.0 / START_DISTANCE) / (0.5 * (sub.Au[0, 0] + sub.Au[1, 1]))
    S, Yo = _BUFFERS.get(max(50_000, _BUFFERS.needed.get(id(sub), 0)))
    try:
        kn.shoot_labels(chart.Qu, chart.Au, chart.LT, chart.LinvT, np.ascontiguousarray(labels), START_DISTANCE,
                        sub.Xs, kernel_params(rod), sub.Qc, float(rtol), initial_step(sub), SCAN_STEP, float(s_max),
                        int(crossing), S, Yo, out)
    except NUMERICAL_ERRORS:
        return False
    return True


def _scan_row(sh: Shot) -> tuple[float, float, float]:
    return float(sh.status), sh.G, float(sh.X[2])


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
    last one or two shots, the ones judged and returned, are at ``rtol``.  Steering stops earlier
    when its quadratic convergence says that the next step lands within the steering shots' own
    error (:func:`_steered_enough`); that step's derivative is then extrapolated from the last two
    steering tangents (:func:`_extrapolated_slope`), so the shot at ``rtol`` integrates none.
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
    steered: tuple[float, float, float] | None = None  # (label, F2, dF2/dlabel) of the last steering shot
    extrapolated = False  # dG carried over from the steering shots to the first shot at rtol
    for it in range(1, max_iter + 1):
        need_derivative = not (math.isfinite(dG) and history and (abs(history[-1][1]) <= 1e-6 or extrapolated))
        extrapolated = False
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
        last_steer = steered
        if steering:
            coarse = abs(sh.G) > 1e-6 and not _steered_enough(last_steer, sh.G)
            steered = (x, sh.G, dG)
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
        if steering and not coarse and abs(sh.G) > 1e-6 and last_steer is not None:
            dG, extrapolated = _extrapolated_slope(last_steer, (x, sh.G, dG), xn)
        x = xn
    tail = ", ".join(f"({a:.12g}, {b:.3g})" for a, b in history[-3:])
    raise ConvergenceError(f"shooting failed after {len(history)} shots: {why}; last (label, F2) = {tail}")


def _steered_enough(previous: tuple[float, float, float] | None, G: float) -> bool:
    """Whether the steering shots have converged so far that the next Newton step lands below the
    error of a steering shot (~1e-8): with quadratic convergence from the previous shot's F2 = g0 to
    this one's G, the next F2 is about |G|^3/g0^2; it is enough when that is <= 1e-8 (then the first
    shot at the final tolerance measures the steering shots' bias, the second removes it)."""
    if previous is None:
        return False
    g0 = abs(previous[1])
    return abs(G) <= 0.1 * g0 and abs(G) ** 3 <= 1e-8 * g0 * g0


def _extrapolated_slope(previous: tuple[float, float, float], last: tuple[float, float, float],
                        x_next: float) -> tuple[float, bool]:
    """dF2/dlabel at ``x_next`` extrapolated linearly from the tangents of the last two steering
    shots (label, F2, dF2/dlabel), and whether that worked (else the last tangent, and the next shot
    integrates its own): the first shot at the final tolerance then needs no tangent."""
    (x0, _, d0), (x1, _, d1) = previous, last
    if not (math.isfinite(d0) and math.isfinite(d1)) or x1 == x0:
        return d1, False
    d = d1 + (d1 - d0) * (x_next - x1) / (x1 - x0)
    return (d, True) if math.isfinite(d) and d != 0.0 else (d1, False)


#: Label counts of the successive scans of :func:`shoot_from_scratch`.
SCRATCH_SCANS = (12, 48, 192)

#: Integration tolerance of the scans (:func:`scan_rtol`) on short orbits (mean unstable rate above
#: :data:`SHORT_RATE`): a scan needs only the sign of F2 and whether the crossing has F3 near +T,
#: which this resolves: F2 within ~1e-4 of its value at rtol 1e-10 (at most 7e-5 over the complex
#: range of the default rod, 2e-4 at Lambda = 0.5, Gamma = 1.2), a sign wrong only that near a root.
SCAN_RTOL = 1e-6

#: Mean unstable rate tr(Au)/2 above which an orbit is short (its half orbit ln(1/START_DISTANCE)/a
#: below ~400) and scanned at :data:`SCAN_RTOL`; longer orbits scan at 1e-7 and finer
#: (:func:`scan_rtol`).
SHORT_RATE = 0.05

#: Longest step of the batched scan shots (``kernels.shoot_labels``); the shots of the Newton
#: iteration take steps up to 1.  At the scan tolerance the step control alone keeps the steps
#: below ~1 where the tail oscillates at a rate near 1 (half period pi); only slower oscillations
#: (towards T*) reach this bound.
SCAN_STEP = 2.0
#: Longest step of the shots of :func:`shoot` (the Newton iteration).
NEWTON_STEP = 1.0


def _length_factor(sub: Subspaces, rate: float) -> float:
    """min(1, (a/rate)^2) for the mean unstable rate a = tr(Au)/2: how much finer a tolerance must be
    to keep the error of F2 at the crossing where it is on orbits of tail rate ``rate``.  As T -> 0 the
    orbit grows like 1/a and the phase error of its oscillation (rate ~1) like the number of steps
    times the error per step, which the label then amplifies once more: at T = 1e-4 (a = 1e-4) a scan
    at rtol 1e-7 gets F2 at the crossing wrong by more than its size."""
    a = 0.5 * float(sub.Au[0, 0] + sub.Au[1, 1])
    return min(1.0, (a / rate) ** 2) if a > 0 else 1.0


def scan_rtol(sub: Subspaces) -> float:
    """The integration tolerance of the label scans: :data:`SCAN_RTOL` on short orbits (mean unstable
    rate above :data:`SHORT_RATE`), else 1e-7, down to 1e-9 as the orbit grows towards T = 0
    (:func:`_length_factor` with rate 1e-3)."""
    if 0.5 * float(sub.Au[0, 0] + sub.Au[1, 1]) > SHORT_RATE:
        return SCAN_RTOL
    return 1e-7 * max(1e-2, _length_factor(sub, 1e-3))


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

    labels = np.linspace(center - half_width, center + half_width, n + 1)
    st, G, F3 = _scan_shots(rod, sub, chart, labels, rtol=rtol, crossing=crossing)
    ok = ((st == kn.EVENT_FOUND) & np.isfinite(G) & (F3 > 0.5 * tension)).tolist()
    xs, gs = labels.tolist(), G.tolist()
    jumps: list[tuple[float, float, float]] = []  # (label, F2) at the valid end, the label at the other
    plain = []
    for i in range(n):
        if ok[i] != ok[i + 1]:
            jumps.append((xs[i], gs[i], xs[i + 1]) if ok[i] else (xs[i + 1], gs[i + 1], xs[i]))
        elif ok[i] and (gs[i] > 0) != (gs[i + 1] > 0):
            plain.append((xs[i], gs[i], xs[i + 1], gs[i + 1]))
    if lazy:
        jumps.sort(key=lambda j: abs(j[1]))
        yield from plain
    found = []
    for far_x, far_g, bad_x in jumps:
        # bisect to the jump; a sign change between the valid end and the point at the jump
        good_x, good_g = far_x, far_g
        for _ in range(depth):
            m = shoot(rod, sub, chart, 0.5 * (good_x + bad_x), rtol=rtol, crossing=crossing, derivative=False)
            if valid(m):
                good_x, good_g = m.label, m.G
            else:
                bad_x = m.label
            if lazy and (good_g > 0) != (far_g > 0):
                break
        if (good_g > 0) != (far_g > 0):
            if lazy:
                yield good_x, good_g, far_x, far_g
            else:
                found.append((good_x, good_g, far_x, far_g))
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
