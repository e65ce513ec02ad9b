"""Periodic chains of perversions (issue 3): periods against NUMERICS.md, spacing against the
eigenvalue nu, convergence to the perversion against sigma, and the orbit against an independent
integration (scipy DOP853) and the closed-form first integrals (53)-(55)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tendril import (
    R1,
    R1R2,
    ConvergenceError,
    ParameterError,
    Rod,
    asymptotic_helix,
    first_integrals,
    rhs,
    solve_perversion,
)
from tendril.periodic import chain_branch, periodic_chain, periodic_chains

ROD = Rod()
MU = -0.1  # NUMERICS.md: "at the paper's parameters, probably mu = -0.1"


@pytest.fixture(scope="module")
def helix():
    return asymptotic_helix(ROD, mu=MU)


@pytest.fixture(scope="module")
def chains():
    return {fix: periodic_chains(ROD, mu=MU, n=4, fix=fix) for fix in ("I1", "kappa1")}


def test_periods_reproduce_numerics(chains):
    """NUMERICS.md's periods 19.78, 32.91, 46.13 are the chains whose kappa1(0) equals the
    perversion's (the reading fix='kappa1')."""
    P = [c.period for c in chains["kappa1"]]
    assert P[:3] == pytest.approx([19.78, 32.91, 46.13], abs=0.005)
    pv = solve_perversion(ROD, mu=MU)
    for c in chains["kappa1"]:
        assert c.evaluate(0.0)[3] == pytest.approx(pv.evaluate(0.0)[3], abs=1e-10)
    # the level-set reading gives other periods, shorter by about 1: both are documented
    PI = [c.period for c in chains["I1"]]
    assert all(0.8 < a - b < 1.2 for a, b in zip(P, PI, strict=True))


@pytest.mark.parametrize("fix", ["I1", "kappa1"])
def test_quarter_period_spacing_tends_to_pi_over_2nu(chains, helix, fix):
    q = np.array([c.quarter_period for c in chains[fix]])
    dq = np.diff(q)
    target = math.pi / (2.0 * helix.rates[1])
    assert abs(dq[-1] - target) < 2e-4
    assert abs(dq[-1] - target) < abs(dq[0] - target)  # approached from afar


@pytest.mark.parametrize("fix", ["I1", "kappa1"])
def test_convergence_to_the_perversion_at_rate_sigma_over_2(chains, helix, fix):
    """|X_chain(0) - X_perversion(0)| ~ exp(-sigma P/2): fitted slope against the eigenvalue."""
    pv = solve_perversion(ROD, mu=MU)
    P = np.array([c.period for c in chains[fix]])
    d = np.array([np.max(np.abs(c.evaluate(0.0) - pv.evaluate(0.0))) for c in chains[fix]])
    assert np.all(np.diff(d) < 0)
    slope = np.polyfit(P, np.log(d), 1)[0]
    assert slope == pytest.approx(-0.5 * helix.rates[0], rel=0.02)
    assert d == pytest.approx([c.perversion_distance for c in chains[fix]], rel=1e-6)


def test_level_set_chains_and_symmetries(chains, helix):
    """fix='I1': the first integrals along the orbit are those of the helices, (53)-(55); the orbit is
    R1-reversible about 0, periodic, and an independent integration over half a period ends at
    R1R2 X(0) (X(s + P/2) = R1R2 X(s)) and follows evaluate()."""
    I_ref = np.array([helix.invariants[0], helix.tension**2, 0.0])
    for c in chains["I1"][:2]:
        s = np.linspace(-c.period, c.period, 4001)
        X = c.evaluate(s)
        assert np.max(np.abs(first_integrals(X, ROD) - I_ref)) < 1e-10
        assert np.max(np.abs(c.evaluate(s + c.period) - X)) < 1e-12
        assert np.max(np.abs(c.evaluate(-s) - R1(X))) < 1e-9
        X0 = c.evaluate(0.0)
        v = np.linspace(0.0, 0.5 * c.period, 201)
        sol = solve_ivp(lambda t, x: rhs(x, ROD), (0.0, v[-1]), X0, method="DOP853", rtol=1e-12, atol=1e-14,
                        t_eval=v)
        assert np.max(np.abs(sol.y.T - c.evaluate(v))) < 1e-6
        assert np.max(np.abs(sol.y[:, -1] - R1R2(X0))) < 1e-6
        Xq = c.evaluate(0.25 * c.period)
        assert abs(Xq[1]) < 1e-10 and abs(Xq[4]) < 1e-10  # Fix(R2) at the quarter period
        assert c.diagnostics.first_integral_drift < 1e-10 and c.diagnostics.level_set_offset == pytest.approx(0, abs=1e-12)


def test_chain_of_given_period_and_the_branch(chains, helix):
    """With the period given: the member of the branch (I1 free).  At a level-set period it is the
    level-set chain; the branch starts at the straight rod at P = 2 pi/omega (ERRATA 10)."""
    c1 = chains["I1"][1]
    c = periodic_chain(ROD, mu=MU, period=c1.period)
    assert c.fix == "period" and c.period == pytest.approx(c1.period, abs=1e-12)
    assert np.max(np.abs(c.evaluate(0.0) - c1.evaluate(0.0))) < 1e-8
    c30 = periodic_chain(ROD, mu=MU, period=30.0)
    I = first_integrals(c30.evaluate(np.linspace(0, 30, 301)), ROD)
    assert np.max(np.abs(I[:, 1] - helix.tension**2)) < 1e-10 and np.max(np.abs(I[:, 2])) < 1e-10
    assert abs(I[0, 0] - helix.invariants[0]) > 1e-7  # off the level set between members
    br = chain_branch(ROD, mu=MU)
    omega = math.sqrt((ROD.K**2 / ROD.Gamma - helix.tension) / ROD.Lambda)
    assert 0 < br.q[-1] - 0.5 * math.pi / omega < 0.02 and np.hypot(*br.kappa[-1]) < 0.03
    assert np.all(np.diff(br.q) < 0)


def test_errors():
    with pytest.raises(ParameterError, match="fix"):
        periodic_chains(ROD, mu=MU, fix="I2")
    with pytest.raises(ParameterError, match="period"):
        periodic_chain(ROD, mu=MU, period=5.0)  # below the straight rod's 2 pi/omega = 13.4
    with pytest.raises(ParameterError, match="tension"):
        periodic_chains(ROD, 2.0)
    with pytest.raises(ConvergenceError, match="chains"):
        periodic_chains(ROD, mu=MU, n=12)  # the 12th would be within 1e-9 of the perversion


def test_chain_branch_followed_close_to_the_straight_rod_at_another_tension():
    """Natural continuation in q (tendril.continuation.natural, with the straight-rod and mirror
    branches rejected) reaches the pitchfork at the straight rod, q_end = (pi/2)/omega (ERRATA 10),
    where kappa(0) ~ sqrt(q - q_end); 0.1.0's private loop stopped at P = 58.6 here."""
    T = 1.1
    omega = math.sqrt((ROD.K**2 / ROD.Gamma - T) / ROD.Lambda)
    br = chain_branch(ROD, T)
    assert 0 < br.q[-1] - 0.5 * math.pi / omega < 0.02 and np.all(np.diff(br.q) < 0)
    c = periodic_chain(ROD, T, period=19.5, tol=1e-12)
    assert c.period == pytest.approx(19.5, abs=1e-12) and c.diagnostics.residual <= 1e-12
