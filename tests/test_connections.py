"""Further connections at fixed tension (issue 3): heteroclinic X+ -> X- (R1) and homoclinic X+ -> X+
(R2) orbits, checked against the perversion solver, perversion.json, NUMERICS.md, closed-form first
integrals (53)-(55) and an independent integration (scipy DOP853 of the deviation equation)."""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tendril import (
    R1,
    R2,
    ConvergenceError,
    ParameterError,
    Rod,
    asymptotic_helix,
    first_integrals,
    jacobian,
    rhs,
    solve_perversion,
)
from tendril.cli import main
from tendril.connections import find_connections, scan_connections

ROD = Rod()
KAPPA_PAPER = 0.19277620746508373  # mu = -0.1 (perversion.json)


@pytest.fixture(scope="module")
def paper3():
    """Heteroclinic connections within 3 crossings at the paper's mu = -0.1."""
    return scan_connections(ROD, mu=-0.1, max_crossings=3)


@pytest.fixture(scope="module")
def k0709():
    return find_connections(ROD, kappa=0.709, max_crossings=3)


@pytest.fixture(scope="module")
def homoclinic():
    return {k: find_connections(ROD, kappa=k, kind="homoclinic", max_crossings=3) for k in (0.15, KAPPA_PAPER)}


def _deviation_rhs(Xs):
    """Y' = g(X+ + Y) without cancellation: g is quadratic, g(X+) = 0, so g = J(X+) Y + g2(Y) with
    g2(Y) = rhs(Y) - J(0) Y its quadratic part."""
    J0, Jz = jacobian(Xs, ROD), jacobian(np.zeros(6), ROD)
    return lambda s, Y: J0 @ Y + rhs(Y, ROD) - Jz @ Y


def _sign_changes(v):
    s = np.sign(v[v != 0])
    return int(np.count_nonzero(s[1:] != s[:-1]))


# -- the simplest perversion is the crossing-1 connection with F3 = +T -------------------------------

def test_simplest_perversion_is_the_crossing_1_connection(paper3, perversion_ref):
    plus1 = [c for c in paper3.connections if c.crossing == 1 and c.f3_sign > 0]
    assert len(plus1) == 1  # NUMERICS.md: exactly one root on the F3 = +T branch
    c = plus1[0]
    ref = perversion_ref["symmetry_point"]
    X0 = c.evaluate(0.0)
    assert X0[3] == pytest.approx(ref["kappa1"], abs=1e-8)
    assert abs(X0[4]) == pytest.approx(ref["abs_kappa2"], abs=1e-8)
    assert np.hypot(X0[3], X0[4]) == pytest.approx(ref["curvature"], abs=1e-8)
    assert X0[2] == pytest.approx(perversion_ref["tension"], abs=1e-10)
    pv = solve_perversion(ROD, mu=-0.1)
    s = np.linspace(-60.0, 60.0, 1201)
    assert np.max(np.abs(c.evaluate(s) - pv.evaluate(s))) < 1e-8
    assert (c.reversals, c.loops, c.symmetry) == (1, 0, "R1")
    prof = perversion_ref["profile"]
    u = np.linspace(-10, 10, 20001)
    assert np.max(np.abs(c.twist_density(u))) == pytest.approx(prof["max_abs_kappa3"], abs=1e-6)
    assert c.max_curvature == pytest.approx(c.helix.curvature, abs=2e-3)  # no loop: the helices are the most curved


@pytest.mark.parametrize("kappa", [KAPPA_PAPER, 0.41, 0.709])
def test_crossing_1_has_the_perversion_and_one_tight_loop(kappa):
    """At crossing 1: the perversion (+T) and one looped connection (-T) with curvature in NUMERICS's
    1.5-2.1 range (their 'tight loops' at kappa = 0.19, 0.41, 0.71)."""
    found = find_connections(ROD, kappa=kappa, max_crossings=1)
    assert sorted(c.f3_sign for c in found) == [-1, 1]
    loop = next(c for c in found if c.f3_sign < 0)
    assert loop.loops >= 1 and 1.5 <= loop.max_curvature <= 2.15
    s = np.linspace(-loop.s_core, loop.s_core, 8001)
    assert np.min(loop.evaluate(s)[:, 2]) < 0  # the tangent runs backwards: d3 . e3 = F3/T < 0


def test_count_stable_under_refining_the_scan():
    """Same connections (F3 = +T, within 3 crossings) from 360, 720 and 1440 coarse labels."""
    runs = [find_connections(ROD, kappa=0.41, max_crossings=3, n_labels=m) for m in (360, 720, 1440)]
    sets = [sorted((c.crossing, round(c.label, 7)) for c in r if c.f3_sign > 0) for r in runs]
    assert len(sets[0]) >= 3
    assert sets[0] == sets[1] == sets[2]


def test_every_connection_is_a_verified_symmetric_orbit(paper3):
    """Reversibility, first integrals against (53)-(55), ends on the helices, and an independent
    integration of the computed start point up to the centre and on through it."""
    h = asymptotic_helix(ROD, mu=-0.1)
    I_ref = np.array([h.invariants[0], h.tension**2, 0.0])
    f = _deviation_rhs(h.state)
    assert len(paper3.connections) >= 4
    centres = np.array([c.centre for c in paper3.connections])
    gaps = np.max(np.abs(centres[:, None] - centres[None]), axis=2) + np.eye(len(centres))
    assert np.min(gaps) > 1e-6  # no orbit twice
    for c in paper3.connections:
        X0 = c.evaluate(0.0)
        assert max(abs(X0[0]), abs(X0[1]), abs(X0[5])) < 1e-9 and abs(abs(X0[2]) - h.tension) < 1e-8  # Fix(R1)
        s = np.linspace(-c.s_core - 20.0, c.s_core + 20.0, 6001)
        X = c.evaluate(s)
        assert np.max(np.abs(c.evaluate(-s) - R1(X))) < 1e-9  # exact but at s = 0 (the centre residual)
        assert np.max(np.abs(first_integrals(X, ROD) - I_ref)) <= 1e-9
        assert np.linalg.norm(X[0] - h.state) < 1e-8 and np.linalg.norm(X[-1] - h.state_minus) < 1e-8
        assert c.diagnostics.first_integral_drift <= 1e-9
        # independent integrator from the stored start point: the same orbit up to the centre
        u = np.linspace(-c.s_core, 0.0, 401)
        Y0 = c.deviation(u[0])[0]  # X - X+ at full relative precision
        sol = solve_ivp(f, (u[0], 0.0), Y0, method="DOP853", rtol=1e-12, atol=1e-22, t_eval=u)
        assert np.max(np.abs(sol.y.T + h.state - c.evaluate(u))) < 1e-7
        # ... and the mirrored half is the continuation of the ODE solution through the centre
        v = np.linspace(0.0, 4.0, 41)
        fw = solve_ivp(lambda t, x: rhs(x, ROD), (0.0, 4.0), X0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=v)
        assert np.max(np.abs(fw.y.T - c.evaluate(v))) < 1e-7


def test_roots_are_not_jumps(paper3):
    """Every verified root changes sign continuously: F2 at the same crossing just left and right of
    the label has opposite signs and nearby crossing states (independent event location)."""
    from tendril.shooting import fixed_point_subspaces, integrate, make_chart

    h = asymptotic_helix(ROD, mu=-0.1)
    sub = fixed_point_subspaces(ROD, h)
    chart = make_chart(sub)

    def crossing_state(label, n):
        Y0, _ = chart.start(sub, ROD, label)
        tr = integrate(ROD, sub.Xs, Y0, s_max=500.0, rtol=1e-12, event=(0, 0.0, 0, n), h0=0.01)
        assert tr.found
        return sub.Xs + tr.W[:6], tr.s[-1]

    for c in paper3.connections:
        jumps = []
        for d in (1e-7, 1e-8):
            (Xa, sa), (Xb, sb) = crossing_state(c.label - d, c.crossing), crossing_state(c.label + d, c.crossing)
            assert Xa[1] * Xb[1] < 0
            jumps.append(max(abs(sa - sb), np.max(np.abs(Xa - Xb))))
        assert jumps[1] < 1e-2 and jumps[1] < 0.2 * jumps[0]  # shrinks with the offset: no jump
    # the scan met jumps of the crossing map (NUMERICS.md: often) and rejected what was no root
    assert any(r.outcome == "jump of the crossing map" for r in paper3.rejected)


def test_loop_free_connection_with_five_reversals_near_0709(k0709):
    """NUMERICS.md: at kappa = 0.709 a connection with no loops reverses handedness 5 times."""
    hits = [c for c in k0709 if c.loops == 0 and c.reversals == 5]
    assert hits
    c = hits[0]
    s = np.linspace(-c.s_core - 10.0, c.s_core + 10.0, 40001)
    X = c.evaluate(s)
    assert np.min(X[:, 2]) > 0.0  # d3 . e3 = F3/T > 0 everywhere: no loop
    assert _sign_changes(X[:, 5]) == 5  # twist density kappa3 changes sign 5 times
    assert X[0, 5] > 0 > X[-1, 5]  # from the right-handed helix to the left-handed one


def test_self_intersection_matches_mirror_symmetry(paper3):
    """An R1-symmetric centerline is mirror-symmetric about the plane z = z(0) normal to the axis,
    z(s) - z(0) = int_0^s F3/T (d3 . e3 = F3/T): it passes through itself iff that returns to 0."""
    for c in paper3.connections:
        S = c.s_core + 2.0 * 2.0 * np.pi / c.helix.wavenumber
        s = np.linspace(0.0, S, 20001)
        F3 = c.evaluate(s)[:, 2] / c.tension
        z = np.concatenate([[0.0], np.cumsum(0.5 * (F3[1:] + F3[:-1]) * np.diff(s))])
        assert c.self_intersecting == (_sign_changes(z[1:]) > 0), c
    pv = next(c for c in paper3.connections if c.crossing == 1 and c.f3_sign > 0)
    assert not pv.self_intersecting  # the perversion passes through itself only for kappa > 0.955


def test_homoclinic_counts_and_symmetry(homoclinic):
    """NUMERICS.md: 8-14 homoclinic orbits per helix within 3 crossings (here at kappa = 0.15 and at
    mu = -0.1); each is R2-reversible, returns to X+ and is no perversion (twist does not cancel)."""
    for kappa, found in homoclinic.items():
        assert 8 <= len(found) <= 14, (kappa, len(found))
        h = asymptotic_helix(ROD, kappa=kappa)
        I_ref = np.array([h.invariants[0], h.tension**2, 0.0])
        for c in found:
            X0 = c.evaluate(0.0)
            assert abs(X0[1]) < 1e-9 and abs(X0[4]) < 1e-7  # Fix(R2)
            s = np.linspace(-c.s_core - 10.0, c.s_core + 10.0, 4001)
            X = c.evaluate(s)
            assert np.max(np.abs(c.evaluate(-s) - R2(X))) < 1e-7
            assert np.max(np.abs(first_integrals(X, ROD) - I_ref)) <= 1e-9
            assert np.linalg.norm(X[0] - h.state) < 1e-8 and np.linalg.norm(X[-1] - h.state) < 1e-8
            assert c.reversals % 2 == 0 and c.kind == "homoclinic"
        assert sum(c.loops > 0 for c in found) >= len(found) - 1  # NUMERICS: (almost) all with loops
        assert all(abs(c.twist_excess) > 1e-3 for c in found)


def test_bad_parameters():
    with pytest.raises(ParameterError, match="kind"):
        find_connections(ROD, mu=-0.1, kind="periodic")
    with pytest.raises(ParameterError, match="max_crossings"):
        find_connections(ROD, mu=-0.1, max_crossings=0)
    with pytest.raises(ParameterError, match="tension"):
        find_connections(ROD, 2.0)
    with pytest.raises(ParameterError, match="Gamma"):
        find_connections(Rod(Gamma=1.5), 0.1)
    # far above T* the real unstable rates make shooting unresolvable: an error, not an empty list
    with pytest.raises(ConvergenceError, match="real"):
        find_connections(ROD, kappa=0.06)


def test_cli(capsys):
    rc = main(["connections", "--mu", "-0.1", "--max-crossings", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["parameters"]["T"] == pytest.approx(1.112393225657483, rel=1e-12)
    plus = [c for c in out["connections"] if c["f3_sign"] == 1]
    assert len(plus) == 1 and plus[0]["reversals"] == 1 and plus[0]["self_intersection"] is None
    rc = main(["connections", "--mu", "-0.1", "--max-crossings", "1"])
    text = capsys.readouterr().out
    assert rc == 0 and "2 heteroclinic connections" in text
    rc = main(["connections", "--tension", "5"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "tension" in err
