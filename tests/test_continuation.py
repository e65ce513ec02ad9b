"""tendril.continuation: natural and pseudo-arclength continuation, special points, follow().

Every reference number comes from a closed form: the fold of x^2 + lambda = 0 at the origin, the
exact Bratu branch u(x) = -2 ln(cosh((x - 1/2) theta/2) / cosh(theta/4)),
lambda = theta^2 / (2 cosh^2(theta/4)) with its fold where (theta/4) tanh(theta/4) = 1, the
leading h^2 error of the finite-difference Bratu fold from the perturbation of a fold, and the
pitchfork lambda x - x^3 with its branches x = 0 and x = +-sqrt(lambda).  Tolerances are in units of
the solver tolerances (tol for residuals, locate_tol for arclength locations).
"""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tendril._validate import ConvergenceError, ParameterError, Status
from tendril.continuation import (
    Branch,
    ContinuationProblem,
    Failure,
    FollowResult,
    NaturalSettings,
    PALCSettings,
    SpecialPoint,
    follow,
    natural,
    palc,
    switch_branch,
)

LAMBDA_STAR = 3.513830719125161  # the Bratu fold (Gelfand; Jacobsen & Schmitt 2002)


# --------------------------------------------------------------------------------------------
# problems
# --------------------------------------------------------------------------------------------

def fold_problem(jacobian: bool = True, fd: str = "central", member: bool = False) -> ContinuationProblem:
    """x^2 + lambda = 0: the branch x = +-sqrt(-lambda) with a fold at (0, 0)."""

    def jac(u, p):
        return np.array([[2.0 * u[0]]]), np.array([1.0])

    return ContinuationProblem(lambda u, p: u**2 + p, jac if jacobian else None, parameter="lam", fd=fd,
                               member=(lambda u, p: ("member", p, float(u[0]))) if member else None,
                               monitor=lambda u, p: {"x": float(u[0])})


def pitchfork(eps: float = 0.0) -> ContinuationProblem:
    """lambda x - x^3 + eps: a pitchfork at the origin (eps = 0), imperfect otherwise."""
    return ContinuationProblem(lambda u, p: p * u - u**3 + eps,
                               lambda u, p: (np.array([[p - 3.0 * u[0] ** 2]]), u.copy()), parameter="lam")


def cheb(N: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev differentiation matrix and points on [-1, 1] (Trefethen, Spectral Methods in MATLAB)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.hstack([2.0, np.ones(N - 1), 2.0]) * (-1.0) ** np.arange(N + 1)
    dX = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    return D - np.diag(D.sum(axis=1)), x


def bratu_chebyshev(N: int) -> tuple[ContinuationProblem, np.ndarray]:
    """u'' + lambda e^u = 0 on (0, 1), u(0) = u(1) = 0, by Chebyshev collocation (N even: x = 1/2
    is the node N/2)."""
    D, x = cheb(N)
    D2 = 4.0 * (D @ D)[1:-1, 1:-1]
    mid = N // 2 - 1
    prob = ContinuationProblem(lambda u, lam: D2 @ u + lam * np.exp(u),
                               lambda u, lam: (D2 + lam * np.diag(np.exp(u)), np.exp(u)),
                               monitor=lambda u, lam: {"u_mid": float(u[mid])}, parameter="lambda")
    return prob, (1.0 + x[1:-1]) / 2.0


def bratu_fd(N: int) -> tuple[ContinuationProblem, float]:
    """The same by second-order central differences on N interior points."""
    h = 1.0 / (N + 1)
    D2 = (np.diag(-2.0 * np.ones(N)) + np.diag(np.ones(N - 1), 1) + np.diag(np.ones(N - 1), -1)) / h**2
    prob = ContinuationProblem(lambda u, lam: D2 @ u + lam * np.exp(u),
                               lambda u, lam: (D2 + lam * np.diag(np.exp(u)), np.exp(u)), parameter="lambda")
    return prob, h


def bratu_lambda(theta):
    return theta**2 / (2.0 * np.cosh(theta / 4.0) ** 2)


def bratu_u(x, theta):
    return -2.0 * np.log(np.cosh((x - 0.5) * theta / 2.0) / np.cosh(theta / 4.0))


def bratu_theta_star() -> float:
    from scipy.optimize import brentq

    return 4.0 * brentq(lambda y: y * math.tanh(y) - 1.0, 0.5, 2.0)  # d lambda / d theta = 0


def bratu_theta(lam: float, upper: bool) -> float:
    from scipy.optimize import brentq

    ts = bratu_theta_star()
    return brentq(lambda t: bratu_lambda(t) - lam, ts, 40.0) if upper else brentq(
        lambda t: bratu_lambda(t) - lam, 1e-12, ts)


# --------------------------------------------------------------------------------------------
# the fold of x^2 + lambda = 0
# --------------------------------------------------------------------------------------------

def test_palc_passes_the_fold_and_locates_it():
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(fold_problem(), [1.0], -1.0, settings=s)
    assert b.ok and b.stop is Status.SUCCESS
    x, lam = b.states[:, 0], b.values
    assert np.all(lam <= 10 * s.tol)  # no solutions for lambda > 0
    assert x[0] == pytest.approx(1.0) and x[-1] < 0  # came back on the other side
    # every point on the exact branch x = +-sqrt(-lambda): |x^2 + lambda| is the residual
    assert np.max(np.abs(x**2 + lam)) < 10 * s.tol
    folds = b.points("fold")
    assert len(folds) == 1 and not b.points("branch_point")
    f = folds[0]
    assert f.located
    assert abs(f.parameter) < 10 * s.tol and abs(f.u[0]) < 1e-8
    assert abs(f.test_value) < 1e-8
    assert x[f.index] > 0 > x[f.index + 1]  # bracketed by the points around it
    # the fold test (the parameter component of the tangent) changes sign once
    assert np.count_nonzero(np.diff(np.sign(b.table["fold_test"]))) == 1
    end = b.points("end")[0]
    assert end.located and end.parameter == -1.0 and abs(end.u[0] + 1.0) < 10 * s.tol
    assert end.index == len(b) - 1


@pytest.mark.parametrize("fd", ["central", "forward"])
def test_palc_fold_with_finite_differences(fd):
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(fold_problem(jacobian=False, fd=fd), [1.0], -1.0, settings=s)
    f = b.points("fold")[0]
    assert b.ok and f.located
    # the fold of the differenced Jacobian: central differences are exact for x^2; forward ones give
    # F_u = 2x + h with h = sqrt(eps) max(1, |x|), which vanishes at x = -h/2
    shift = 0.0 if fd == "central" else -0.5 * math.sqrt(np.finfo(float).eps)
    assert abs(f.parameter) < 10 * s.tol and abs(f.u[0] - shift) < 1e-12
    assert np.max(np.abs(b.states[:, 0] ** 2 + b.values)) < 10 * s.tol


def test_palc_secant_predictor_and_direction():
    s = PALCSettings(p_min=-1.0, p_max=1.0, predictor="secant")
    b = palc(fold_problem(), [1.0], -1.0, settings=s)
    assert b.ok and len(b.points("fold")) == 1 and b.states[-1, 0] < 0
    assert abs(b.points("fold")[0].parameter) < 10 * s.tol
    # going down from lambda = -0.25 first: x grows to sqrt(1) at p_min, no fold
    b2 = palc(fold_problem(), [0.5], -0.25, settings=PALCSettings(p_min=-1.0, p_max=1.0), direction=-1)
    assert b2.ok and not b2.points("fold") and b2.values[-1] == -1.0
    assert abs(b2.states[-1, 0] - 1.0) < 10 * s.tol


@pytest.mark.parametrize(("predictor", "order"), [("tangent", 2), ("curvature", 3)])
def test_predictor_error_order_on_a_circle(predictor, order):
    """On the branch u^2 + p^2 = 1 (arclength phi, radius 1 in the Euclidean norm, theta = 1/2 with
    n = 1) the prediction from two points with their exact unit tangents misses the point ds ahead
    by (ds^2 / 2) kappa for the tangent predictor and by O(ds^3) for the curvature one: halving ds
    divides the error by 4 and by 8 (closed form of the circle)."""
    from tendril.continuation._record import Row
    from tendril.continuation.palc import _Norm, _predict

    norm = _Norm(1, 0.5)
    c = math.sqrt(2.0)  # the weighted norm is |.| / sqrt(2): arclength sigma = phi / sqrt(2)

    def row(phi: float, ds: float) -> Row:
        r = Row(np.array([math.cos(phi)]), math.sin(phi), ds, 0.0, 0)
        r.tangent = c * np.array([-math.sin(phi), math.cos(phi)])
        return r

    def miss(ds: float) -> float:
        phi = 0.3
        rows = [row(phi - c * ds, 0.0), row(phi, ds)]
        x, _ = _predict(rows, ds, predictor, norm)
        exact = np.array([math.cos(phi + c * ds), math.sin(phi + c * ds)])
        return float(np.linalg.norm(x - exact))

    errors = [miss(ds) for ds in (0.02, 0.01, 0.005)]
    rates = [math.log2(a / b) for a, b in zip(errors[:-1], errors[1:], strict=True)]
    assert rates == pytest.approx([order, order], abs=0.05)
    if predictor == "tangent":
        assert errors[-1] == pytest.approx(0.5 * (c * 0.005) ** 2, rel=1e-3)  # (ds^2/2) kappa, kappa = 1


def test_palc_starts_on_the_fold():
    # at the fold F_u = 0 and p is stationary: the given tangent (du, dp) = (-1, 0) goes to x < 0;
    # without one, direction +1 takes the state component up (x > 0)
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(fold_problem(), [0.0], 0.0, settings=s, tangent=[-1.0, 0.0])
    assert b.ok and b.values[-1] == -1.0 and abs(b.states[-1, 0] + 1.0) < 10 * s.tol
    assert np.all(b.states[1:, 0] < 0)
    up = palc(fold_problem(), [0.0], 0.0, settings=s)
    assert up.ok and up.values[-1] == -1.0 and abs(up.states[-1, 0] - 1.0) < 10 * s.tol
    assert not up.points("fold")  # it starts on it


def test_natural_cannot_pass_the_fold():
    prob = fold_problem()
    s = NaturalSettings()
    b = natural(prob, [1.0], -1.0, 1.0, settings=s, throw=False)
    assert not b.ok and b.stop in (Status.SINGULAR, Status.DIVERGED)
    assert b.status[-1] is b.stop and all(st is Status.SUCCESS for st in b.status[:-1])
    assert "lam" in b.reasons[-1] and all(r == "" for r in b.reasons[:-1])
    good = b.values[:-1]
    assert -1e-4 < good[-1] < 0  # the last good point is just before the fold
    assert np.max(np.abs(b.states[:-1, 0] - np.sqrt(-good))) < 10 * s.tol / np.sqrt(-good[-1])
    assert np.isnan(b.table["x"][-1])  # no monitor at the failed point
    end = b.points("end")[0]
    assert not end.located and end.index == len(b) - 2
    with pytest.raises(ConvergenceError) as err:
        natural(prob, [1.0], -1.0, 1.0, settings=s)
    assert err.value.status in (Status.SINGULAR, Status.DIVERGED)
    assert "lam" in str(err.value)


@pytest.mark.parametrize("order", [1, 2, 3, 5])
def test_natural_on_a_regular_branch(order):
    s = NaturalSettings(order=order)
    b = natural(fold_problem(), [1.0], -1.0, -4.0, settings=s)
    assert b.ok and b.stop is Status.SUCCESS and b.values[-1] == -4.0
    assert np.all(np.diff(b.values) < 0)
    assert np.max(np.abs(b.states[:, 0] - np.sqrt(-b.values))) < 10 * s.tol
    assert np.all(b.table["ds"] == 0.0)
    assert b.points("end")[0].located


# --------------------------------------------------------------------------------------------
# Bratu
# --------------------------------------------------------------------------------------------

def test_bratu_fold_closed_form():
    ts = bratu_theta_star()
    assert bratu_lambda(ts) == pytest.approx(LAMBDA_STAR, abs=1e-14)


def test_bratu_chebyshev_fold_and_branch():
    N = 40
    prob, x = bratu_chebyshev(N)
    s = PALCSettings(p_min=1.0, p_max=4.0, ds=0.05, ds_max=0.2)
    t_lo = bratu_theta(1.0, upper=False)
    b = palc(prob, bratu_u(x, t_lo), 1.0, settings=s)
    assert b.ok and b.stop is Status.SUCCESS and len(b) < 60
    folds = b.points("fold")
    assert len(folds) == 1 and folds[0].located and not b.points("branch_point")
    assert abs(folds[0].parameter - LAMBDA_STAR) < 1e-10
    ts = bratu_theta_star()
    assert np.max(np.abs(folds[0].u - bratu_u(x, ts))) < 1e-6  # u is O(sqrt) sensitive at a fold
    # every point on the exact branch: theta from u(1/2) = 2 ln cosh(theta/4), then lambda(theta)
    theta = 4.0 * np.arccosh(np.exp(b.table["u_mid"] / 2.0))
    assert np.max(np.abs(bratu_lambda(theta) - b.values)) < 1e-9
    # the end: back at lambda = 1 on the upper branch
    end = b.points("end")[0]
    assert end.located and end.parameter == 1.0
    assert np.max(np.abs(end.u - bratu_u(x, bratu_theta(1.0, upper=True)))) < 1e-9


@pytest.mark.parametrize("chord", [0.0, 0.1])
def test_corrector_with_kept_matrices_meets_the_closed_form(chord):
    """Natural Newton on the Chebyshev Bratu problem at lambda = 1 from a guess 0.02 off the lower
    solution: with kept matrices (chord 0.1) it meets the same tolerance on the exact solution
    (Gelfand's closed form u = 2 ln(cosh(theta/4) / cosh(theta (x - 1/2) / 2)) of the continuum; the
    N = 40 Chebyshev error is far below 1e-10) with fewer Jacobians, and its ``step`` is the
    distance from where the returned matrix was taken."""
    from tendril.continuation.newton import correct

    prob, x = bratu_chebyshev(40)
    calls = []

    def jac(u, p):
        calls.append(1)
        return prob.derivatives(u, p)

    counted = ContinuationProblem(prob.F, jac, parameter="lam")
    exact = bratu_u(x, bratu_theta(1.0, upper=False))
    res = correct(counted, exact + 0.02 * np.sin(np.pi * (x + 1) / 2), 1.0, tol=1e-12, max_iter=20, chord=chord)
    assert res.status is Status.SUCCESS and np.max(np.abs(res.u - exact)) < 1e-10
    if chord:
        assert len(calls) <= 2 < res.iterations
        assert res.step > 1e-8  # the matrix is from an iterate at least one update back
    else:
        assert len(calls) == res.iterations


def test_bratu_finite_differences_fold_error_is_c_h2():
    from scipy.integrate import quad

    # the fold of F + (h^2/12) u'''' moves by -(h^2/12) <phi, u''''> / <phi, e^u> (phi = du/dtheta,
    # the null vector of the self-adjoint linearisation), with u'''' = -lambda (e^u)''
    ts = bratu_theta_star()
    a, c2 = ts / 2.0, math.cosh(ts / 4.0) ** 2

    def phi(y):
        return -(y - 0.5) * math.tanh(a * (y - 0.5)) + 0.5 * math.tanh(ts / 4.0)

    def sech2(y):
        return 1.0 / math.cosh(a * (y - 0.5)) ** 2

    u4 = quad(lambda y: phi(y) * -LAMBDA_STAR * c2 * a * a * (4 * sech2(y) - 6 * sech2(y) ** 2), 0, 1)[0]
    C = -u4 / 12.0 / quad(lambda y: phi(y) * c2 * sech2(y), 0, 1)[0]
    prob, h = bratu_fd(39)
    s = PALCSettings(p_min=0.0, p_max=4.0, ds=0.1, ds_max=0.3, max_steps=30)
    b = palc(prob, np.zeros(39), 0.0, settings=s)
    assert b.stop is Status.MAX_STEPS and not b.points("end")[0].located
    fold = b.points("fold")[0]
    err = fold.parameter - LAMBDA_STAR
    assert abs(err / h**2 - C) < 2e-3 * abs(C)  # the O(h^4) rest
    # natural continuation stops just before the same discrete fold
    bn = natural(prob, np.zeros(39), 0.0, 4.0, throw=False)
    assert bn.stop is Status.SINGULAR
    assert 0 < fold.parameter - bn.values[-2] < 1e-6


# --------------------------------------------------------------------------------------------
# branch points
# --------------------------------------------------------------------------------------------

def test_pitchfork_branch_point_and_switch():
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(pitchfork(), [0.0], -1.0, settings=s)
    assert b.ok and np.all(b.states == 0.0) and not b.points("fold")
    bps = b.points("branch_point")
    assert len(bps) == 1 and bps[0].located
    bp = bps[0]
    # located in arclength to locate_tol; on x = 0 the arclength is sqrt(theta) lambda
    assert abs(bp.parameter) <= s.locate_tol / math.sqrt(s.theta) + 10 * s.tol
    assert bp.tangent is not None and abs(bp.tangent[0]) < 1e-12
    assert abs(bp.test_value) < 1e-8
    for direction in (+1, -1):
        nb = switch_branch(pitchfork(), bp, settings=s, direction=direction)
        assert nb.ok and nb.stop is Status.SUCCESS
        x, lam = nb.states[:, 0], nb.values
        assert x[0] == 0.0 and lam[0] == bp.parameter  # starts on the branch point
        assert np.all(np.sign(x[1:]) == direction)
        far = lam > 0.01  # |x - sqrt(lambda)| <= residual / |F_x| = residual / (2 lambda)
        assert np.max(np.abs(x[far] - direction * np.sqrt(lam[far]))) < 10 * s.tol / (2 * 0.01)
        assert np.max(np.abs(x[1:] ** 2 - lam[1:]) * np.abs(x[1:])) < 10 * s.tol
        assert nb.values[-1] == 1.0 and abs(x[-1] - direction) < 10 * s.tol
        assert not nb.points("branch_point")  # the branch point itself is not reported again


def test_two_dimensional_pitchfork_with_finite_differences():
    def F(u, p):
        return np.array([p * u[0] - u[0] ** 3, -u[1] + u[0] ** 2])

    prob = ContinuationProblem(F, parameter="lam")
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(prob, [0.0, 0.0], -1.0, settings=s)
    bp = b.points("branch_point")[0]
    assert bp.located and abs(bp.parameter) <= s.locate_tol / math.sqrt(s.theta) + 10 * s.tol
    nb = switch_branch(prob, bp, settings=s)
    x, lam = nb.states[1:], nb.values[1:]
    far = lam > 0.01
    assert np.max(np.abs(x[far, 0] - np.sqrt(lam[far]))) < 1e-7
    assert np.max(np.abs(x[:, 1] - x[:, 0] ** 2)) < 10 * s.tol


def test_transcritical_switch():
    prob = ContinuationProblem(lambda u, p: p * u - u**2, parameter="lam")
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(prob, [0.0], -1.0, settings=s)
    bp = b.points("branch_point")[0]
    nb = switch_branch(prob, bp, settings=s, direction=+1)
    assert nb.ok and nb.values[-1] == 1.0
    x, lam = nb.states[1:, 0], nb.values[1:]
    far = np.abs(lam) > 0.01
    assert np.max(np.abs(x[far] - lam[far])) < 10 * s.tol / 0.01  # the branch x = lambda


def test_no_branch_point_on_an_imperfect_pitchfork_or_a_fold():
    eps = 0.01
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(pitchfork(eps), [eps], -1.0, settings=s)
    assert b.ok and not b.points("branch_point") and not b.points("fold")
    assert np.all(np.sign(b.table["bp_test"]) == np.sign(b.table["bp_test"][0]))
    # ends on the largest root of x^3 - x - eps = 0 at lambda = 1
    root = max(r.real for r in np.roots([1.0, 0.0, -1.0, -eps]) if abs(r.imag) < 1e-12)
    assert b.values[-1] == 1.0 and abs(b.states[-1, 0] - root) < 10 * s.tol
    bf = palc(fold_problem(), [1.0], -1.0, settings=s)
    assert not bf.points("branch_point")


def test_switch_branch_needs_a_branch_point():
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    f = palc(fold_problem(), [1.0], -1.0, settings=s).points("fold")[0]
    with pytest.raises(ParameterError, match="branch_point"):
        switch_branch(fold_problem(), f, settings=s)
    bare = SpecialPoint("branch_point", 0, 0.0, [0.0], 0.0, True)
    with pytest.raises(ParameterError, match="tangent"):
        switch_branch(pitchfork(), bare, settings=s)


# --------------------------------------------------------------------------------------------
# failures: throw=True raises with the numbers, throw=False records
# --------------------------------------------------------------------------------------------

def wall_problem() -> ContinuationProblem:
    """x = lambda, with no solution (NaN residual) beyond lambda = 0.5."""
    return ContinuationProblem(lambda u, p: u - p if p <= 0.5 else np.full_like(u, np.nan),
                               lambda u, p: (np.eye(1), -np.ones(1)), parameter="mu")


def test_palc_step_too_small():
    s = PALCSettings(p_min=0.0, p_max=1.0, ds_min=1e-4)
    b = palc(wall_problem(), [0.0], 0.0, settings=s, throw=False)
    assert not b.ok and b.stop is Status.STEP_TOO_SMALL
    assert b.status[-1] is Status.STEP_TOO_SMALL and "mu" in b.reasons[-1] and "ds_min" in b.reasons[-1]
    last = b.values[-2]
    assert 0.5 - 4 * s.ds_min < last <= 0.5  # stopped at the wall, within a few ds_min (in arclength)
    end = b.points("end")[0]
    assert end.index == len(b) - 2 and not end.located
    with pytest.raises(ConvergenceError) as err:
        palc(wall_problem(), [0.0], 0.0, settings=s)
    assert err.value.status is Status.STEP_TOO_SMALL and "mu = " in str(err.value)


def test_palc_max_steps_and_bad_start():
    s = PALCSettings(p_min=-1.0, p_max=1.0, max_steps=5)
    b = palc(fold_problem(), [1.0], -1.0, settings=s)  # not an error: the run was bounded
    assert len(b) == 5 and b.ok and b.stop is Status.MAX_STEPS
    assert not b.points("end")[0].located
    # a start that does not converge: x^2 + 1 = 0 has no real root
    bad = palc(fold_problem(), [1.0], 1.0, settings=PALCSettings(), throw=False)
    assert len(bad) == 1 and not bad.ok and bad.status[0] is not Status.SUCCESS and bad[0] is None
    assert "starting point" in bad.reasons[0]
    with pytest.raises(ConvergenceError):
        palc(fold_problem(), [1.0], 1.0)


def test_settings_validation():
    with pytest.raises(ParameterError, match="ds"):
        PALCSettings(ds=-0.1)
    with pytest.raises(ParameterError, match="ds_max"):
        PALCSettings(ds_min=0.5, ds_max=0.1)
    with pytest.raises(ParameterError, match="theta"):
        PALCSettings(theta=1.0)
    with pytest.raises(ParameterError, match="p_min"):
        PALCSettings(p_min=1.0, p_max=0.0)
    with pytest.raises(ParameterError, match="max_steps"):
        PALCSettings(max_steps=0)
    with pytest.raises(ParameterError, match="predictor"):
        PALCSettings(predictor="cubic")
    with pytest.raises(ParameterError, match="order"):
        NaturalSettings(order=0)
    with pytest.raises(ParameterError, match="dp"):
        NaturalSettings(dp=1.0, dp_max=0.1)
    with pytest.raises(ParameterError, match="p0"):
        palc(fold_problem(), [1.0], -2.0, settings=PALCSettings(p_min=-1.0))
    with pytest.raises(ParameterError, match="direction"):
        palc(fold_problem(), [1.0], -1.0, direction=2)
    with pytest.raises(ParameterError, match="parameter"):
        ContinuationProblem(lambda u, p: u, parameter="ds")
    clash = ContinuationProblem(lambda u, p: u**2 + p, monitor=lambda u, p: {"residual": 0.0})
    with pytest.raises(ParameterError, match="residual"):
        natural(clash, [1.0], -1.0, -1.1)


# --------------------------------------------------------------------------------------------
# Branch
# --------------------------------------------------------------------------------------------

def test_branch_is_read_only_and_json_safe():
    s = NaturalSettings()
    b = natural(fold_problem(member=True), [1.0], -1.0, 1.0, settings=s, throw=False)
    for col in b.table.values():
        with pytest.raises(ValueError):
            col[0] = 1.0
    with pytest.raises(ValueError):
        b.states[0, 0] = 1.0
    with pytest.raises(TypeError):
        b.table["lam"] = np.zeros(len(b))  # type: ignore[index]
    with pytest.raises(AttributeError):
        b.status = ()  # type: ignore[misc]
    sp = b.special_points[0]
    with pytest.raises(ValueError):
        sp.u[0] = 1.0
    d = b.to_dict()
    text = json.dumps(d, allow_nan=False)  # the failed point has NaN monitors: None
    back = json.loads(text)
    assert back["table"]["x"][-1] is None and back["status"][-1] == b.stop.name
    assert back["status"][:-1] == ["SUCCESS"] * (len(b) - 1) and back["points"] == len(b)
    assert back["special_points"][0]["kind"] == "end" and "member" not in back["special_points"][0]
    rows = b.summary()
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in rows)
    labels = [k for k, _ in rows]
    assert labels[:2] == ["parameter", "points"] and "stop" in labels and "end" in labels
    assert f"point {len(b) - 1}" in labels
    assert "Branch(" in repr(b) and "lam" in repr(b)


def test_branch_members_on_demand():
    calls = []

    def member(k):
        calls.append(k)
        return ("m", k)

    table = {"p": [0.0, 1.0, 2.0], "ds": [0.0, 1.0, 1.0], "q": [1.0, math.inf, math.nan]}
    b = Branch("p", table, [Status.SUCCESS, Status.SUCCESS, Status.DIVERGED], ["", "", "it diverged"],
               members=member)
    assert len(b) == 3 and not b.ok and calls == []
    assert b[1] == ("m", 1) and b[-1] == ("m", 2) and b[1] == ("m", 1)
    assert calls == [1, 2]  # built once
    assert b.members == (("m", 0), ("m", 1), ("m", 2))
    with pytest.raises(IndexError):
        b[3]
    assert b.status == (Status.SUCCESS, Status.SUCCESS, Status.DIVERGED)
    assert b.to_dict()["table"]["q"] == [1.0, None, None]
    listed = Branch("p", table, [Status.SUCCESS] * 3, [""] * 3, members=["a", "b", "c"])
    assert listed.ok and listed[2] == "c" and listed.members == ("a", "b", "c")
    with pytest.raises(ParameterError):
        Branch("p", {"p": [0.0, 1.0], "ds": [0.0]}, [Status.SUCCESS] * 2, ["", ""])
    # members of a continuation: built from (u, p) by the problem, None at a failed point
    pb = palc(fold_problem(member=True), [1.0], -1.0, settings=PALCSettings(p_min=-1.0, p_max=1.0))
    assert pb[0] == ("member", -1.0, 1.0) and pb.points("fold")[0].member[0] == "member"
    plain = palc(fold_problem(), [1.0], -1.0, settings=PALCSettings(p_min=-1.0, p_max=1.0))
    assert plain[0].tolist() == [1.0]  # without a builder, the state


# --------------------------------------------------------------------------------------------
# follow()
# --------------------------------------------------------------------------------------------

def cube_root_solver(log: list | None = None, fail=None):
    """Newton on x^3 = value from the Lagrange extrapolation of the previous members."""

    def solve(value, previous):
        if log is not None:
            log.append((value, [v for v, _ in previous]))
        if fail is not None and fail(value, previous):
            raise ConvergenceError(f"no member at {value}", status=Status.DIVERGED)
        if previous:
            # (the chain may hold a value twice: the downward sweep starts from the members above the
            # start, repeats included)
            nodes = list(dict(previous).items())
            x = 0.0
            for i, (vi, mi) in enumerate(nodes):
                w = 1.0
                for j, (vj, _) in enumerate(nodes):
                    if j != i:
                        w *= (value - vj) / (vi - vj)
                x += w * mi
        else:
            x = 1.0
        for _ in range(60):
            x -= (x**3 - value) / (3 * x**2)
        return x

    return solve


def test_follow_visiting_order_and_repeats():
    values = np.array([3.0, 1.0, 2.0, 5.0, 4.0, 2.0])
    log: list = []
    progress: list = []
    out = follow(values, cube_root_solver(log), progress=lambda d, t: progress.append((d, t)))
    # sorted (stably) [1, 2, 2, 3, 4, 5], start at the middle index 3 (value 3): up 3, 4, 5 with a
    # chain that starts empty; down 2 (chain: the members above the start, nearest last), the repeated
    # 2 (no solve), 1
    assert log == [(3.0, []), (4.0, [3.0]), (5.0, [3.0, 4.0]), (2.0, [5.0, 4.0, 3.0]), (1.0, [5.0, 4.0, 3.0, 2.0])]
    assert progress == [(k, 6) for k in range(1, 7)]
    assert len(out) == 6
    assert np.max(np.abs(np.array(out) - np.cbrt(values))) < 1e-14  # in the order of values
    assert out[2] is out[5]  # the repeated value: the same member


def test_follow_chain_length_and_start():
    log: list = []
    follow(np.arange(1.0, 9.0), cube_root_solver(log), chain=2, start=1)
    assert log == [(2.0, []), (3.0, [2.0]), (4.0, [2.0, 3.0]), (5.0, [3.0, 4.0]), (6.0, [4.0, 5.0]),
                   (7.0, [5.0, 6.0]), (8.0, [6.0, 7.0]), (1.0, [3.0, 2.0])]
    with pytest.raises(ParameterError):
        follow([1.0, 2.0], cube_root_solver(), start=2)
    with pytest.raises(ParameterError):
        follow([], cube_root_solver())


def test_follow_halves_a_failed_step():
    def too_far(value, previous):
        return bool(previous) and abs(value - previous[-1][0]) > 1.0

    log: list = []
    out = follow([1.0, 2.0, 5.0], cube_root_solver(log, too_far))
    # 5 fails from 2; 3.5 (halfway) fails too, so 2.75 first, then 3.5, then 5 fails from 3.5:
    # 4.25, then 5; the downward sweep solves 1 from the chain [5, 2] (the halving members are not in it)
    assert log == [(2.0, []), (5.0, [2.0]), (3.5, [2.0]), (2.75, [2.0]), (3.5, [2.0, 2.75]),
                   (5.0, [2.0, 3.5]), (4.25, [2.0, 3.5]), (5.0, [2.0, 3.5, 4.25]), (1.0, [5.0, 2.0])]
    assert np.max(np.abs(np.array(out) - np.cbrt([1.0, 2.0, 5.0]))) < 1e-14


def _reference_loop(values, solve, start, chain_len=6):
    """The loop follow() must reproduce (the family continuation of tendril, transcribed)."""
    v_in = np.asarray(values, dtype=float)
    order = np.argsort(v_in, kind="stable")
    v = v_in[order]
    out = [None] * len(v)

    def halving(value, chain, depth=6):
        try:
            return solve(value, chain)
        except ConvergenceError:
            if not chain or depth == 0:
                raise
        mid_v = 0.5 * (chain[-1][0] + value)
        mid = halving(mid_v, chain, depth - 1)
        return halving(value, (chain + [(mid_v, mid)])[-chain_len:], depth - 1)

    for sweep in (range(start, len(v)), range(start - 1, -1, -1)):
        chain = [(v[j], out[j]) for j in range(min(start + chain_len - 1, len(v) - 1), start - 1, -1)] \
            if sweep.step < 0 else []
        for j in sweep:
            if chain and v[j] == chain[-1][0]:
                out[j] = chain[-1][1]
            else:
                out[j] = halving(float(v[j]), chain)
                chain = (chain + [(float(v[j]), out[j])])[-chain_len:]
    result = [None] * len(v)
    for k, i in enumerate(order):
        result[int(i)] = out[k]
    return result


def test_follow_reproduces_the_family_loop_bit_for_bit():
    rng = np.random.default_rng(7)

    def too_far(value, previous):
        return bool(previous) and abs(value - previous[-1][0]) > 0.3

    for _ in range(5):
        values = np.round(rng.uniform(0.2, 6.0, size=12), 0) + 0.5  # repeats, gaps above 0.3
        start = int(rng.integers(0, 12))
        log_ref: list = []
        log_new: list = []
        ref = _reference_loop(values, cube_root_solver(log_ref, too_far), start)
        new = follow(values, cube_root_solver(log_new, too_far), start=start)
        assert log_new == log_ref and len(log_ref) > len(set(values))  # the same calls, halvings too
        assert [float(a).hex() for a in new] == [float(b).hex() for b in ref]


def test_follow_failures():
    def never_5(value, previous):
        return value >= 4.5

    with pytest.raises(ConvergenceError) as err:
        follow([1.0, 2.0, 3.0, 5.0], cube_root_solver(fail=never_5), max_halvings=2)
    assert err.value.status is Status.DIVERGED
    log: list = []
    # sorted [1, 2, 3, 5, 5, 6] from index 2 (value 3): 5 fails (4 solves, 4.5 fails at depth 0), the
    # repeated 5 copies the failure, 6 fails; then 2 and 1 downwards
    out = follow([1.0, 5.0, 2.0, 3.0, 5.0, 6.0], cube_root_solver(log, never_5), start=2, max_halvings=2,
                 throw=False)
    assert isinstance(out[1], Failure) and out[1].value == 5.0 and out[1].status is Status.DIVERGED
    assert out[4] is out[1]  # the repeated failed value is not solved again
    assert isinstance(out[5], Failure) and not out[5].ok and "6" in out[5].reason
    assert abs(out[0] - 1.0) < 1e-14 and abs(out[2] - np.cbrt(2.0)) < 1e-14 and abs(out[3] - np.cbrt(3.0)) < 1e-14
    assert [v for v, _ in log].count(5.0) == 2  # one try of 5 and one after the halving to 4
    # the failure is not added to the chain: 6 is tried from the chain of 3
    assert (6.0, [3.0]) in log
    res = follow([1.0, 5.0, 2.0], cube_root_solver(fail=never_5), max_halvings=0, throw=False, with_status=True)
    assert isinstance(res, FollowResult) and not res.ok and len(res) == 3
    assert res.status == (Status.SUCCESS, Status.DIVERGED, Status.SUCCESS)
    assert res.reasons[0] == "" and "5" in res.reasons[1]


# --------------------------------------------------------------------------------------------
# the package
# --------------------------------------------------------------------------------------------

def test_imports_only_validate_and_scipy_lazily():
    pkg = Path(__file__).resolve().parents[1] / "src" / "tendril" / "continuation"
    for path in sorted(pkg.glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in tree.body:  # module level
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [("." * node.level) + (node.module or "")]
            else:
                continue
            for name in names:
                assert not name.startswith("scipy"), f"{path.name} imports {name} at module level"
                if name.startswith("tendril"):
                    assert name == "tendril._validate", f"{path.name} imports {name}"
