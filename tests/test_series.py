"""Neighbouring clamped-rod solutions from one factorisation (tendril.numerics.series): the bilinear
form of the right-hand side against the right-hand side itself, the linear solve with the kept
factors against central differences of the residual (exact for these quadratic equations), the
lane stage solve against the interval-by-interval one, the Taylor coefficients in z against a
polynomial through nine solutions, and solve_clamped through the series against Newton's method
from a guess without one (its result, error estimate and tangent)."""

import math

import numpy as np
import pytest

from tendril import Rod
from tendril.finite import ClampedRod, solve_clamped
from tendril.finite.solution import make_solution
from tendril.numerics import kernels as kn
from tendril.numerics.bc import ClampedEnds
from tendril.numerics.collocation import ClampedSystem, StageFactors, linearise_at
from tendril.numerics.kernels import clamped as kcl
from tendril.numerics.series import CollocationSeries, chord_solve

ROD = Rod()
P10 = ClampedRod(ROD, turns=10)
P2 = ClampedRod(ROD, turns=2)


@pytest.fixture(scope="module")
def near():
    """The one-perversion state of a 10-turn rod at z = 0.61 L (continuation from the straight rod)."""
    return solve_clamped(P10, z=0.61 * P10.L)


def _without_series(sol):
    """The same mesh values as a guess that carries nothing (Newton's method from its Hermite interpolant)."""
    return make_solution(sol.problem, sol.s, sol.Y)


def test_bilinear_form_is_the_quadratic_part_of_the_right_hand_side():
    """g(v + u) - g(v) - g(u) = 2 B(v, u) and g(v) + g(-v) = 2 B(v, v): g is quadratic with g(0) = 0."""
    system = ClampedSystem(Rod(1.3, 0.7, 0.4, tau0=0.2))
    rng = np.random.default_rng(3)
    g = np.empty((4, 13))
    B = np.empty(13)
    for _ in range(20):
        v, u = rng.standard_normal(13), rng.standard_normal(13)
        for row, x in enumerate((v + u, v, u, -v)):
            kcl.clamped_rhs(x, system.reference, system.params, g[row])
        kcl.clamped_bilinear(v, u, system.params, B)
        np.testing.assert_allclose(g[0] - g[1] - g[2], 2 * B, atol=1e-13)
        kcl.clamped_bilinear(v, v, system.params, B)
        np.testing.assert_allclose(g[1] + g[3], 2 * B, atol=1e-13)


def _kept(N, m):
    return (np.empty((N, 6 * m, 6 * m)), np.empty((N, 4 * m, 4 * m)), np.empty((N, 6 * m), dtype=np.int64),
            np.empty((N, 4 * m), dtype=np.int64), np.empty((N, m, 4, 6)), np.empty((N, m, 3, 4)))


def _residuals(system, sol, Y, K, bc):
    hs = np.diff(sol.s)
    R, c = np.empty(K.shape), np.empty((K.shape[0], 13))
    kn.collocation_residual_clamped(Y, K, hs, system.reference, system.params, kn.GAUSS_A, kn.GAUSS_B, R, c)
    return R, c, bc.left(Y[0])[0], bc.right(Y[-1])[0]


def test_kept_factors_solve_the_linearised_equations():
    """J du = (stage b, mesh e, clamps rL, rR) from the kept factors, checked by central differences of
    the residual along du: the equations are quadratic, so (F(u + eps du) - F(u - eps du)) / 2 eps = J du
    exactly (to rounding)."""
    sol = solve_clamped(P2, z=0.6 * P2.L)
    bc = ClampedEnds("z", z=sol.z)
    system = ClampedSystem(ROD)
    Y, K = np.array(sol.Y), np.array(sol.tangent.stages)
    lin = linearise_at(system, bc, sol.s, Y, K)
    rng = np.random.default_rng(11)
    b, e = rng.standard_normal(K.shape), rng.standard_normal((K.shape[0], 13))
    rL, rR = rng.standard_normal(7), rng.standard_normal(6)
    dY, dK = lin.solve(b, e, rL, rR)
    eps = 1e-4 / max(1.0, float(np.max(np.abs(dY))))
    plus = _residuals(system, sol, Y + eps * dY, K + eps * dK, bc)
    minus = _residuals(system, sol, Y - eps * dY, K - eps * dK, bc)
    Jdu = [(p - q) / (2 * eps) for p, q in zip(plus, minus, strict=True)]
    # residuals are g - K (stages) and y_i + h b.K - y_(i+1) (mesh): J du = -(their derivative)
    for got, want in zip(Jdu, (-b, -e, rL, rR), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-8 * max(1.0, float(np.max(np.abs(want)))))


def test_lane_stage_solve_is_the_interval_by_interval_one():
    """The stage solve in lanes against the shooting's simplified Newton correction of each interval
    (kernels.collocation._frozen_correction) for the stage residual of perturbed stages: the same
    operations in the same order, so the same numbers."""
    from tendril.numerics.kernels import collocation as kc

    sol = solve_clamped(P2, z=0.6 * P2.L)
    Y = np.array(sol.Y)
    K = np.array(sol.tangent.stages)
    hs = np.diff(sol.s)
    N, m = K.shape[0], K.shape[1]
    system = ClampedSystem(ROD)
    G, c, S, t = np.empty((N, 13, 13)), np.empty((N, 13)), np.empty((N, 13 * m, 13)), np.empty((N, 13 * m))
    kept = _kept(N, m)
    kn.gauss_newton_system(kn.CLAMPED, Y, K, hs, system.reference, system.params, kn.GAUSS_A, kn.GAUSS_B, G, c, S, t,
                           kept)
    K += 1e-3 * np.random.default_rng(2).standard_normal(K.shape)  # a stage residual to correct
    R, mesh = np.empty(K.shape), np.empty((N, 13))
    kn.collocation_residual_clamped(Y, K, hs, system.reference, system.params, kn.GAUSS_A, kn.GAUSS_B, R, mesh)
    T, c2 = np.empty(K.shape), np.zeros((N, 13))
    StageFactors(hs, kept).solve(R, c2, T)
    dK = np.empty((m, 13))
    for i in range(N):
        kc._frozen_correction(Y[i], K[i], hs[i], system.reference, system.params, kn.GAUSS_A, i, *kept, np.empty(13),
                              np.empty(13), dK, np.empty(6 * m), np.empty(4 * m), np.empty(6), np.empty(4), 0.0)
        assert np.array_equal(dK, T[i]), i
    np.testing.assert_allclose(c2, hs[:, None] * np.einsum("j,ijq->iq", kn.GAUSS_B, T), rtol=1e-14, atol=1e-14)


def test_taylor_coefficients_are_those_of_the_solution_path(near):
    """The series' second and third coefficients in z against a polynomial of degree 8 through
    solutions at z = 0.61 L + j 0.002 L (j = -4..4, Newton's method from guesses without a series),
    and the series at z = 0.6 L against the solution there: the error falls by more than 10 per term
    (measured 1.8e-2, 1.2e-3, 5e-5, 2.4e-6, 1.1e-7, 3.4e-9, 1.5e-10, 4.2e-12, 1.9e-13)."""
    L = P10.L
    series = near.tangent.series
    assert isinstance(series, CollocationSeries) and series.p0 == pytest.approx(0.61 * L)
    h = 0.002 * L
    plain = _without_series(near)
    Ys = [np.asarray(solve_clamped(P10, z=0.61 * L + j * h, guess=plain, estimate=False).Y).ravel()
          for j in range(-4, 5)]
    C = np.linalg.solve(np.vander(h * np.arange(-4, 5), 9, increasing=True), np.array(Ys))
    for n in (1, 2, 3):
        Yn = series.term(n)[0].ravel()
        assert np.max(np.abs(Yn - C[n])) <= 1e-5 * np.max(np.abs(C[n])), n
    target = np.asarray(solve_clamped(P10, z=0.6 * L, guess=plain, estimate=False).Y)
    a = -0.01 * L
    errors = []
    partial = np.array(series.term(0)[0])
    for n in range(1, 10):
        partial = partial + a**n * series.term(n)[0]
        errors.append(float(np.max(np.abs(partial - target))))
    assert all(e1 < 0.1 * e0 for e0, e1 in zip(errors, errors[1:], strict=False))
    assert errors[-1] <= 1e-12


def test_a_neighbour_through_the_series_is_the_newton_solution(near):
    """solve_clamped from a neighbour with its series (prediction and simplified Newton steps, on both
    meshes) against Newton's method from the same mesh values without it: the same state, error
    estimate and tangent.  The neighbour's first neighbour takes Newton's method (and puts its
    series in demand), the second the series."""
    z = 0.6 * P10.L
    first = solve_clamped(P10, z=z, guess=near)
    assert first.tangent.series is not near.tangent.series and first.tangent.series.demand == 1
    via = solve_clamped(P10, z=z, guess=near)
    newton = solve_clamped(P10, z=z, guess=_without_series(near))
    assert via.tangent is not None and via.tangent.series is near.tangent.series  # no new factorisation
    assert np.array_equal(via.s, newton.s)
    assert np.max(np.abs(via.Y - newton.Y)) <= 1e-11
    assert via.tension == pytest.approx(newton.tension, abs=1e-11)
    d, e = via.diagnostics, newton.diagnostics
    assert d.collocation_residual <= 1e-10 and d.bc_residual <= 1e-12 and d.norm_drift <= 1e-12
    assert d.error_estimate == pytest.approx(e.error_estimate, rel=1e-2)
    assert newton.tangent is not None
    assert np.max(np.abs(via.tangent.dY - newton.tangent.dY)) <= 1e-7


def test_far_neighbour_falls_back_to_newton(near):
    """Beyond the series' reach (0.61 L -> 0.4 L) the prediction is not corrected by the simplified
    method but by Newton's, which factors anew: the result carries a new series."""
    z = 0.4 * P10.L
    sol = solve_clamped(P10, z=z, guess=near)
    ref = solve_clamped(P10, z=z, guess=_without_series(near))
    assert sol.tangent.series is not near.tangent.series
    assert np.max(np.abs(sol.Y - ref.Y)) <= 1e-10


def test_chord_gives_up_when_it_does_not_contract(near):
    """From the neighbour itself (0.63 away) the simplified Newton method with the neighbour's
    factors does not contract fast enough: None, for the caller's Newton method."""
    series = near.tangent.series
    bc = ClampedEnds("z", z=0.5 * P10.L)
    out = chord_solve(series.system, bc, near.s, near.Y, near.tangent.stages, series.lin, tol=1e-10)
    assert out is None


def test_series_only_for_displacement_control(near):
    series = near.tangent.series
    with pytest.raises(ValueError, match="control 'z'"):
        CollocationSeries(series.system, ClampedEnds("tension", tension=0.5), series.s, series.Y0, series.K0)
    sol = solve_clamped(P2, tension=0.6)
    assert sol.tangent is not None and sol.tangent.series is None
    assert math.isfinite(sol.diagnostics.error_estimate)


def test_a_chain_of_neighbours_with_an_end_rotation():
    """z/L = 0.6 -> 0.5 in steps of 0.02 L on a 2-turn rod with the end turned by a quarter turn, each
    from the one before: the series are renewed where the simplified Newton method gives up, and
    every state is Newton's from the same mesh values without a series."""
    prev = solve_clamped(P2, z=0.6 * P2.L, rotation=0.25)
    series = {id(prev.tangent.series)}
    for k in range(1, 6):
        z = (0.6 - 0.02 * k) * P2.L
        sol = solve_clamped(P2, z=z, rotation=0.25, guess=prev)
        ref = solve_clamped(P2, z=z, rotation=0.25, guess=_without_series(prev))
        assert np.max(np.abs(sol.Y - ref.Y)) <= 1e-10
        assert sol.diagnostics.error_estimate == pytest.approx(ref.diagnostics.error_estimate, rel=0.05)
        series.add(id(sol.tangent.series))
        prev = sol
    assert len(series) < 6  # the series served more than one point
