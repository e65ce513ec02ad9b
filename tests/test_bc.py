"""Boundary conditions passed in to Gauss collocation: each BC object solved by collocation and
compared with a second method (shooting), in units of the solver tolerance."""

import numpy as np
import pytest

from tendril import ConvergenceError, Rod, Status, asymptotic_helix, solve_perversion
from tendril.numerics.bc import ChainQuarter, HeteroclinicHalfOrbit
from tendril.numerics.collocation import collocate, solve_collocation
from tendril.numerics.manifold import fixed_point_subspaces
from tendril.numerics.system import KirchhoffSystem
from tendril.periodic import periodic_chain

ROD = Rod()
MU = -0.1
T = asymptotic_helix(ROD, mu=MU).tension
TOL = 1e-10


@pytest.fixture(scope="module")
def chains():
    """Shooting solutions (the second method): the chain of period P and a neighbour of period 1.04 P."""
    P = 30.0
    return periodic_chain(ROD, mu=MU, period=P), periodic_chain(ROD, mu=MU, period=1.04 * P)


def test_chain_quarter_by_collocation_matches_shooting(chains):
    target, neighbour = chains
    h = asymptotic_helix(ROD, T)
    q, q2 = target.quarter_period, neighbour.quarter_period
    system = KirchhoffSystem(ROD, h.state)

    def guess(s):  # the neighbouring chain stretched onto [0, q]: not the answer
        return neighbour.evaluate(np.asarray(s) * q2 / q) - h.state

    sol = collocate(system, ChainQuarter(h.state, T), guess, interval=(0.0, q), step=0.1, tol=TOL)
    assert sol.ok and sol.error_estimate <= TOL
    X0, Xq = h.state + sol.Y[0], h.state + sol.Y[-1]
    # the conditions hold, and the centre and midpoint agree with shooting to a few tolerances
    assert max(abs(X0[0]), abs(X0[1]), abs(X0[5]), abs(X0[2] - T), abs(Xq[1]), abs(Xq[4])) <= 10 * TOL
    np.testing.assert_allclose(X0, target.centre, rtol=0, atol=50 * TOL)
    np.testing.assert_allclose(Xq, target.midpoint, rtol=0, atol=50 * TOL)
    # along the whole quarter, against the shooting chain's own dense output
    np.testing.assert_allclose(h.state + sol.Y, target.evaluate(sol.s), rtol=0, atol=50 * TOL)


def test_half_orbit_bc_through_the_generic_solver_matches_shooting():
    pv = solve_perversion(ROD, T, method="shooting")
    h = pv.helix
    sub = fixed_point_subspaces(ROD, h)
    L = pv.s_core
    sol = collocate(KirchhoffSystem(ROD, h.state), HeteroclinicHalfOrbit(ROD, sub),
                    lambda s: pv.deviation(np.minimum(np.asarray(s) * 1.01, 0.0)),
                    interval=(-L, 0.0), step=0.2, tol=TOL)
    np.testing.assert_allclose(h.state + sol.Y[-1], pv.symmetry_point, rtol=0, atol=100 * TOL)


def test_throw_false_records_the_failure():
    h = asymptotic_helix(ROD, T)
    system = KirchhoffSystem(ROD, h.state)
    s = np.linspace(0.0, 5.0, 11)
    bad = lambda s: np.full((np.size(s), 6), 50.0)  # noqa: E731  (far from any solution)
    with pytest.raises(ConvergenceError) as err:
        solve_collocation(system, ChainQuarter(h.state, T), s, bad, tol=TOL, max_iter=3)
    assert err.value.status in (Status.MAX_ITERATIONS, Status.DIVERGED, Status.SINGULAR)
    sol = solve_collocation(system, ChainQuarter(h.state, T), s, bad, tol=TOL, max_iter=3, throw=False)
    assert not sol.ok and sol.status is err.value.status and "collocation Newton" in sol.message
    with pytest.raises(ValueError):
        sol.Y[0, 0] = 1.0  # results are read-only
