"""Pseudo-arclength continuation (PALC) of F(u, p) = 0, with folds and branch points located on
the way, and branch switching at simple branch points.

Keller's method (H. B. Keller, "Numerical solution of bifurcation and nonlinear eigenvalue
problems", 1977; Allgower & Georg, *Introduction to Numerical Continuation Methods*, 2003, chapters
2 and 8): x = (u, p) is followed in the arclength s of the norm
||(u, p)||^2 = (1 - theta) |u|^2 / n + theta p^2.  From x_k with unit tangent tau_k the predictor
x_pred = x_k + ds tau_k + (ds^2 / 2) dtau/ds (the curvature of the branch from the last two
tangents, :func:`_predict`; or the Euler step x_k + ds tau_k, or the secant) is corrected by
Newton's method on the bordered system

    F(u, p) = 0,    <tau_k, x - x_pred> = 0,

whose Jacobian [[F_u, F_p], [tau_k^T]] is regular at a fold, so the branch passes folds.  The
tangent at x_{k+1} solves [[F_u, F_p], [tau_k^T]] t = (0, 1); its orientation follows the branch.
That is the corrector's matrix: the corrector keeps its factorisation while Newton's method
contracts by 10 or more per update (simplified Newton, :data:`_CHORD`), and when that matrix was
taken within 2e-5 (relative) of the new point the tangent is solved with it (to about 1e-3
relative: tests/test_finite_solve.py), and no Jacobian is taken at the new point, unless a test function changes sign there or the
fold test is small (:data:`_FOLD_GUARD`): then the tangent and the tests come from the Jacobian at
the point, so every special point is detected and located with exact test functions (points located
by bisection always take it).  The step grows by 1.5 after a step that converged in at most 4
updates and halves after a failed one, down to ds_min (``STEP_TOO_SMALL``).

Test functions (Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, 2000,
chapter 4; BifurcationKit.jl): a fold is where the parameter component of the tangent changes
sign; a branch point where the determinant of the bordered Jacobian changes sign (its sign comes
from the LU factorisation, so it does not depend on the scaling of the equations; at a fold it keeps
its sign).  Each sign change is located by solving the corrector at intermediate arclengths in the
step: regula falsi (Illinois) on the tangent component for folds, bisection on the sign for branch
points.  At a simple branch point the null space of [F_u, F_p] is two-dimensional;
:func:`switch_branch` steps off along the null vector orthogonal (in the arclength norm) to the
branch it came on, then continues with PALC (Keller 1977, section 6: the "perpendicular" switch).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tendril._validate import ConvergenceError, ParameterError, Status, check_real

from ._record import Row, as_state, assemble, check_direction, failure_text, member_at, raise_if
from .branch import Branch, SpecialPoint
from .newton import NewtonResult, bordered, correct, dense, factor
from .problem import DEFAULT_PALC, ContinuationProblem, PALCSettings

__all__ = ["palc", "switch_branch"]

Array = NDArray[np.float64]

_FAST = 4  # a step that converged in at most this many updates lets ds grow
_GROW = 1.5
#: the corrector keeps its factored matrix while Newton's method contracts by this factor or more
#: (:func:`~tendril.continuation.newton.correct`, ``chord``): a Jacobian costs several residuals here
_CHORD = 0.1
#: the tangent of a point comes from the corrector's last factored matrix (no new Jacobian) when that
#: matrix was taken within this distance of the point, relative to max(1, ||x||_inf): the tangent is
#: then that of the point to O(distance) (1e-3 relative on a 2-turn rod), enough for the predictor ...
_REUSE = 2e-5
#: ... and the test functions from it are kept unless either changes sign from the last point or
#: falls below half its value there (heading for a zero), or |fold test| is below this: then the
#: Jacobian at the point gives them, so that a zero of a test function near the point is seen by
#: the exact test functions, and detected and located with them
_FOLD_GUARD = 1e-2


class _Norm:
    """The arclength inner product <a, b> = sum_i w_i a_i b_i, w = ((1 - theta)/n, ..., theta)."""

    def __init__(self, n: int, theta: float) -> None:
        self.w = np.full(n + 1, (1.0 - theta) / n)
        self.w[n] = theta
        self.s = np.sqrt(self.w)

    def inner(self, a: Array, b: Array) -> float:
        return float(np.sum(self.w * a * b))

    def unit(self, a: Array) -> Array:
        return a / math.sqrt(self.inner(a, a))


def _x(r: Row) -> Array:
    return np.append(r.u, r.p)


def _null_pair(problem: ContinuationProblem, norm: _Norm, x: Array) -> tuple[Array, Array]:
    """The right singular vectors of [F_u, F_p] (in coordinates where the norm is Euclidean) for the
    two smallest singular values, as unit vectors of the arclength norm: the last one spans the null
    space at a regular point; both do at a simple branch point."""
    n = x.size - 1
    Fu, Fp = problem.derivatives(x[:n], x[n])
    A = np.column_stack([dense(Fu), Fp]) / norm.s
    vh = np.linalg.svd(A)[2]
    return vh[-2] / norm.s, vh[-1] / norm.s


def _tangent(problem: ContinuationProblem, norm: _Norm, x: Array, ref: Array) -> tuple[Array, float, float]:
    """The unit tangent at x oriented like ``ref`` (<ref, t> > 0), its parameter component (the fold
    test) and sign(det) * rcond of [[F_u, F_p], [ref^T W]] (the branch-point test).  Where that
    matrix is singular (on a branch point) the tangent is ``ref`` and the branch-point test 0."""
    n = x.size - 1
    Fu, Fp = problem.derivatives(x[:n], x[n])
    lu = factor(bordered(Fu, Fp, norm.w * ref))
    if lu is None:
        return ref.copy(), float(ref[n]), 0.0
    e = np.zeros(n + 1)
    e[n] = 1.0
    t = norm.unit(lu.solve(e))  # <ref, t> = 1 / ||t|| > 0
    return t, float(t[n]), lu.signed_rcond


def _tangent_from(lu: Any, norm: _Norm, n: int, ref: Array) -> tuple[Array, float, float]:
    """:func:`_tangent` from the corrector's factored bordered matrix [[F_u, F_p], [ref^T W]] (row
    equilibrated: the sign of its determinant is that of the unscaled one, the test its signed
    reciprocal condition number)."""
    e = np.zeros(n + 1)
    e[n] = 1.0
    t = norm.unit(lu.solve(e))
    return t, float(t[n]), lu.signed_rcond


def _predict(rows: list[Row], ds: float, predictor: str, norm: _Norm) -> tuple[Array, Array]:
    """The predicted point ds along the branch from the last of ``rows``, and the direction of the
    corrector's hyperplane: "tangent" x_k + ds t_k; "secant" x_k + ds s_k along the unit secant s_k
    of the last two points; "curvature" x_k + ds t_k + (ds^2 / 2) (t_k - t_(k-1)) / ds_k, the
    second-order Taylor step with the branch's curvature dt/ds from the last two unit tangents
    (a polynomial predictor of second order; Allgower & Georg 2003): error O(ds^3) where the tangent
    predictor leaves O(ds^2), so that Newton starts closer and converges in fewer iterations.
    The direction is t_k but for "secant" (s_k)."""
    last = rows[-1]
    assert last.tangent is not None
    x, direction = _x(last), last.tangent
    if len(rows) < 2:
        return x + ds * direction, direction
    prev = rows[-2]
    if predictor == "secant":
        direction = norm.unit(x - _x(prev))
    elif predictor == "curvature" and prev.tangent is not None and last.ds > 0:
        return x + ds * direction + (0.5 * ds * ds / last.ds) * (last.tangent - prev.tangent), direction
    return x + ds * direction, direction


class _Tracer:
    """One PALC run: the points, the special points found so far and the step control."""

    def __init__(self, problem: ContinuationProblem, settings: PALCSettings, norm: _Norm, throw: bool) -> None:
        self.problem, self.settings, self.norm, self.throw = problem, settings, norm, throw
        self.rows: list[Row] = []
        self.specials: list[SpecialPoint] = []
        self.tested_from = 0  # intervals (k, k + 1) with k below this are not tested
        self.last: NewtonResult | None = None  # the last corrector's result

    def corrector(self, x_pred: Array, direction: Array) -> tuple[Row, Status]:
        n = x_pred.size - 1
        s = self.settings
        res = correct(self.problem, x_pred[:n], x_pred[n], tol=s.tol, max_iter=s.max_iter,
                      border=(self.norm.w * direction, x_pred), chord=_CHORD)
        self.last = res
        return Row(res.u, res.p, 0.0, res.residual, res.iterations, res.status), res.status

    def step_tangent(self, row: Row, last: Row) -> tuple[Array, float, float]:
        """The tangent and test functions at the corrected point ``row`` reached from ``last`` (the
        corrector's border row was last's tangent): from the corrector's last factored matrix when
        it was taken within :data:`_REUSE` (relative) of the point and the tests keep their signs
        (:data:`_FOLD_GUARD`), else from the Jacobian at the point (:func:`_tangent`)."""
        res, x, ref = self.last, _x(row), last.tangent
        assert ref is not None
        if res is not None and res.factored is not None and res.step <= _REUSE * max(1.0, float(np.max(np.abs(x)))):
            t, fold, bp = _tangent_from(res.factored, self.norm, x.size - 1, ref)
            if fold * last.fold_test > 0 and bp * last.bp_test > 0 and abs(fold) >= max(_FOLD_GUARD, 0.5 * abs(
                    last.fold_test)) and abs(bp) >= 0.5 * abs(last.bp_test):
                return t, fold, bp
        return _tangent(self.problem, self.norm, x, ref)

    def point_at(self, base: Row, sigma: float) -> Row | None:
        """The point of the branch at arclength coordinate sigma along base's tangent (or None)."""
        assert base.tangent is not None
        row, status = self.corrector(_x(base) + sigma * base.tangent, base.tangent)
        if not status.ok:
            return None
        row.tangent, row.fold_test, row.bp_test = _tangent(self.problem, self.norm, _x(row), base.tangent)
        row.ds = sigma
        return row

    def run(self, ds: float) -> Branch:
        s, problem = self.settings, self.problem
        stop: Status | None = None
        while stop is None:
            last = self.rows[-1]
            assert last.tangent is not None
            if len(self.rows) >= s.max_steps:
                stop = Status.MAX_STEPS
                break
            x_pred, direction = _predict(self.rows, ds, s.predictor, self.norm)
            row, status = self.corrector(x_pred, direction)
            if not status.ok:
                if 0.5 * ds < s.ds_min:
                    row.ds, row.status = ds, Status.STEP_TOO_SMALL
                    row.reason = failure_text(
                        problem, status, row.p, row.residual, row.iterations, ds,
                        lead=f"the step fell below ds_min = {s.ds_min:.3g} after {problem.parameter} = "
                             f"{last.p:.12g}; {Status.STEP_TOO_SMALL.message}. Last attempt: ")
                    self.rows.append(row)
                    stop = Status.STEP_TOO_SMALL
                    break
                ds *= 0.5
                continue
            row.ds = ds
            if s.predictor != "secant":  # the corrector's border row was last.tangent's
                row.tangent, row.fold_test, row.bp_test = self.step_tangent(row, last)
            else:
                row.tangent, row.fold_test, row.bp_test = _tangent(problem, self.norm, _x(row), last.tangent)
            if row.p > s.p_max or row.p < s.p_min:
                self.finish_at_bound(last, row, s.p_max if row.p > s.p_max else s.p_min)
                stop = Status.SUCCESS
                break
            self.rows.append(row)
            self.detect(len(self.rows) - 2)
            if row.iterations <= _FAST:
                ds = min(_GROW * ds, s.ds_max)
        good = [k for k, r in enumerate(self.rows) if r.status.ok]
        if stop is not Status.SUCCESS and good:
            r = self.rows[good[-1]]
            self.specials.append(self.special("end", good[-1], r, math.nan, False))
        branch = assemble(problem, self.rows, self.specials, stop, tests=True)
        if stop not in (Status.SUCCESS, Status.MAX_STEPS):
            raise_if(self.throw, self.rows[-1])
        return branch

    def special(self, kind: str, index: int, r: Row, test: float, located: bool) -> SpecialPoint:
        return SpecialPoint(kind, index, r.p, r.u, test, located, member_at(self.problem, r.u, r.p), r.tangent)

    def finish_at_bound(self, last: Row, row: Row, bound: float) -> None:
        """End on the bound of the parameter range between ``last`` and ``row`` (natural Newton from
        the linear interpolation), or at ``last`` if that fails."""
        s, k = self.settings, len(self.rows) - 1
        if last.p == bound:
            self.specials.append(self.special("end", k, last, 0.0, True))
            return
        f = (bound - last.p) / (row.p - last.p)
        res = correct(self.problem, last.u + f * (row.u - last.u), bound, tol=s.tol, max_iter=s.max_iter)
        if not res.status.ok:
            self.specials.append(self.special("end", k, last, last.p - bound, False))
            return
        assert last.tangent is not None
        end = Row(res.u, res.p, 0.0, res.residual, res.iterations)
        end.ds = self.norm.inner(last.tangent, _x(end) - _x(last))
        end.tangent, end.fold_test, end.bp_test = _tangent(self.problem, self.norm, _x(end), last.tangent)
        self.rows.append(end)
        self.detect(k)
        self.specials.append(self.special("end", k + 1, end, 0.0, True))

    def detect(self, k: int) -> None:
        """Locate the folds and branch points between points k and k + 1."""
        if k < self.tested_from:
            return
        a, b = self.rows[k], self.rows[k + 1]
        found: list[tuple[float, SpecialPoint]] = []
        if self.settings.detect_folds and a.fold_test * b.fold_test < 0:
            found.append(self.locate("fold", k, a, b))
        if self.settings.detect_branch_points and a.bp_test * b.bp_test < 0:
            found.append(self.locate("branch_point", k, a, b))
        self.specials.extend(sp for _, sp in sorted(found, key=lambda item: item[0]))

    def locate(self, kind: str, k: int, a: Row, b: Row) -> tuple[float, SpecialPoint]:
        """Regula falsi (Illinois) for a fold, bisection for a branch point, in the arclength
        coordinate sigma along a's tangent; every trial point is a corrector solve."""
        s = self.settings
        assert a.tangent is not None

        def test(r: Row) -> float:
            return r.fold_test if kind == "fold" else r.bp_test

        lo, hi = 0.0, self.norm.inner(a.tangent, _x(b) - _x(a))
        flo, fhi = test(a), test(b)
        rlo, rhi = a, b
        best: Row | None = None
        located, side, previous = False, 0, math.nan
        for _ in range(s.bisection_steps):
            c = 0.5 * (lo + hi)
            if kind == "fold":
                rf = hi - fhi * (hi - lo) / (fhi - flo)
                if min(lo, hi) < rf < max(lo, hi):
                    c = rf
            r = self.point_at(a, c)
            if r is None:
                break
            fc = test(r)
            best = r
            if fc == 0.0:
                located = True
                break
            if fc * fhi > 0:
                hi, fhi, rhi = c, fc, r
                if side == 1:
                    flo *= 0.5
                side = 1
            else:
                lo, flo, rlo = c, fc, r
                if side == -1:
                    fhi *= 0.5
                side = -1
            if abs(hi - lo) <= s.locate_tol or (kind == "fold" and abs(c - previous) <= s.locate_tol):
                located = True
                break
            previous = c
        if best is None or not located:
            best = rlo if abs(test(rlo)) <= abs(test(rhi)) else rhi
        return best.ds if best is not a else 0.0, self.special(kind, k, best, test(best), located)


def _check_start(u0: Any, p0: Any, settings: PALCSettings) -> tuple[Array, float]:
    if not isinstance(settings, PALCSettings):
        raise ParameterError(f"settings = {settings!r} is not a PALCSettings")
    u = as_state(u0)
    p = check_real("p0", p0, lo=settings.p_min if math.isfinite(settings.p_min) else None,
                   hi=settings.p_max if math.isfinite(settings.p_max) else None, lo_closed=True, hi_closed=True,
                   why=" (settings.p_min, settings.p_max)")
    return u, p


def palc(
    problem: ContinuationProblem,
    u0: Any,
    p0: float,
    *,
    settings: PALCSettings = DEFAULT_PALC,
    direction: int = +1,
    tangent: Any = None,
    throw: bool = True,
) -> Branch:
    """Follow the branch of F(u, p) = 0 through (u0, p0) by pseudo-arclength continuation.

    The start is corrected at fixed p0 (or, with ``tangent`` given, on the bordered system), then the
    branch is followed with p increasing (``direction`` = +1) or decreasing (-1) at the start (on a
    fold, where p is stationary: with its largest state component increasing or decreasing), or
    along ``direction`` * ``tangent`` (a vector (du, dp) of n + 1 entries).  Folds and branch points are located and recorded as special points (module
    docstring); the run ends on a bound of [p_min, p_max] (an "end" point located there, stop
    ``SUCCESS``), after ``max_steps`` points (``MAX_STEPS``) or when the step falls below ds_min
    (``STEP_TOO_SMALL``).  With ``throw`` a failure (of the start, or of the step) raises
    :class:`~tendril._validate.ConvergenceError` with the numbers and the Status; without, the
    failed point is the last of the branch, with its Status and reason, after the good ones.
    """
    u, p = _check_start(u0, p0, settings)
    sign = check_direction(direction)
    n = u.size
    norm = _Norm(n, settings.theta)
    tracer = _Tracer(problem, settings, norm, throw)
    if tangent is None:
        res = correct(problem, u, p, tol=settings.tol, max_iter=settings.max_iter)
    else:
        t = np.array(tangent, dtype=float).reshape(-1)
        if t.size != n + 1 or not np.all(np.isfinite(t)) or not np.any(t):
            raise ParameterError(f"tangent must be a non-zero finite vector (du, dp) of {n + 1} entries; got "
                                 f"{t.size}")
        t = sign * norm.unit(t)
        x0 = np.append(u, p)
        res = correct(problem, u, p, tol=settings.tol, max_iter=settings.max_iter, border=(norm.w * t, x0))
    row = Row(res.u, res.p, 0.0, res.residual, res.iterations, res.status)
    if not res.status.ok:
        row.reason = failure_text(problem, res.status, res.p, res.residual, res.iterations, 0.0,
                                  lead="the starting point did not converge: ")
        raise_if(throw, row)
        return assemble(problem, [row], [], res.status, tests=True)
    if tangent is None:
        t = _null_pair(problem, norm, _x(row))[1]
        # p grows (direction +1) or falls; at a fold (dp = 0) the largest state component does
        lead = n if abs(t[n]) * norm.s[n] > 1e-8 else int(np.argmax(np.abs(t[:n])))
        t = t * (sign * (1.0 if t[lead] >= 0 else -1.0))
    row.tangent, row.fold_test, row.bp_test = _tangent(problem, norm, _x(row), t)
    tracer.rows.append(row)
    return tracer.run(settings.ds)


def switch_branch(
    problem: ContinuationProblem,
    point: SpecialPoint,
    *,
    settings: PALCSettings = DEFAULT_PALC,
    direction: int = +1,
    throw: bool = True,
) -> Branch:
    """Continue the other branch through a simple branch point found by :func:`palc`.

    The null space of [F_u, F_p] at the point is spanned by the two right singular vectors of the
    smallest singular values; the new direction is the one of them orthogonal, in the arclength
    norm, to the tangent of the branch the point was found on (``point.tangent``), signed so that its
    largest state component has the sign of ``direction``.  The first point is the corrector
    solution ds away along it (the step halves on failure, down to ds_min), and PALC continues from
    there.  The branch starts with the branch point itself.
    """
    if not isinstance(point, SpecialPoint) or point.kind != "branch_point":
        raise ParameterError(f"point must be a SpecialPoint of kind 'branch_point', got {point!r}")
    if point.tangent is None:
        raise ParameterError("point has no tangent of the branch it was found on; pass a branch point found by "
                             "palc() (or a SpecialPoint with tangent=(du, dp))")
    u, p = _check_start(point.u, point.parameter, settings)
    sign = check_direction(direction)
    n = u.size
    if point.tangent.size != n + 1:
        raise ParameterError(f"point.tangent has {point.tangent.size} entries; expected {n + 1}")
    norm = _Norm(n, settings.theta)
    x_bp = np.append(u, p)
    v1, v2 = _null_pair(problem, norm, x_bp)
    t0 = norm.unit(np.asarray(point.tangent, dtype=float))
    t = norm.inner(v2, t0) * v1 - norm.inner(v1, t0) * v2
    if not np.any(t):
        t = v1
    t = norm.unit(t)
    big = int(np.argmax(np.abs(t[:n])))
    t = t * (sign * (1.0 if t[big] >= 0 else -1.0))

    tracer = _Tracer(problem, settings, norm, throw)
    r_bp = float(np.max(np.abs(problem.F(u, p))))
    tracer.rows.append(Row(u.copy(), p, 0.0, r_bp, 0, tangent=t))
    tracer.tested_from = 1  # the test functions vanish on the branch point itself
    ds = settings.ds
    while True:
        row, status = tracer.corrector(x_bp + ds * t, t)
        if status.ok:
            break
        if 0.5 * ds < settings.ds_min:
            row.ds, row.status = ds, Status.STEP_TOO_SMALL
            row.reason = failure_text(problem, status, row.p, row.residual, row.iterations, ds,
                                      lead="could not step off the branch point onto the other branch: ")
            tracer.rows.append(row)
            if throw:
                raise ConvergenceError(row.reason, status=Status.STEP_TOO_SMALL)
            return assemble(problem, tracer.rows, [], Status.STEP_TOO_SMALL, tests=True)
        ds *= 0.5
    row.ds = ds
    row.tangent, row.fold_test, row.bp_test = _tangent(problem, norm, _x(row), t)
    if row.p > settings.p_max or row.p < settings.p_min:
        tracer.finish_at_bound(tracer.rows[0], row, settings.p_max if row.p > settings.p_max else settings.p_min)
        return assemble(problem, tracer.rows, tracer.specials, Status.SUCCESS, tests=True)
    tracer.rows.append(row)
    return tracer.run(ds)
