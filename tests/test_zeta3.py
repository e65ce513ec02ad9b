"""The zeta^3 normal form of section 6.3 against the reference level, the paper's classification,
closed-form identities and independent numerical integration (scipy solve_ivp here)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import linregress

from tendril import ParameterError, Rod, rhs
from tendril import zeta3 as z
from tendril.normal_form import normal_form_coefficients

P = -0.17  # psi~ at mu ~ -0.1 for K = 1, Lambda = 1, Gamma = 0.75


def flow(psi):
    return lambda _t, X: [X[1], X[2], X[1] * (psi + X[0] ** 2 - X[1] ** 2)]  # (135)-(137)


def test_reference_heteroclinic_level(normal_form_ref):
    for ref in normal_form_ref["sec6_heteroclinic_level"]:
        x1, Ct = z.heteroclinic_level(ref["psi_tilde"])
        assert x1 == pytest.approx(ref["x1"], rel=1e-10)
        assert Ct == pytest.approx(ref["C_tilde"], rel=1e-10)


@pytest.mark.parametrize("psi", [-0.01, -0.1, -0.2, -0.23])
@pytest.mark.parametrize("branch", ["small", "large"])
def test_heteroclinic_level_144_and_errata_29(psi, branch):
    x1, Ct = z.heteroclinic_level(psi, branch)
    t = math.sqrt(2) * x1
    assert abs(x1**2 + psi - 1 + t / math.tan(t)) < 1e-13  # (144)
    assert Ct == pytest.approx(2 * x1**2 / math.sin(t) ** 2 - (1 - psi) ** 2, rel=1e-11, abs=1e-14)  # ERRATA 29
    assert (x1 < math.pi / (2 * math.sqrt(2))) == (branch == "small")
    # the connection condition: both ends of the orbit have the same (m1, m2) (139), level C~ (142)
    m_left, m_right = (z.m_integrals(np.array([s * x1, 0.0, 0.0]), psi) for s in (-1, 1))
    assert np.allclose(m_left, m_right, atol=1e-12)
    assert z.level(np.array([x1, 0.0, 0.0]), psi) == pytest.approx(Ct, abs=1e-14)


def test_printed_143_without_the_square_is_wrong():
    x1, Ct = z.heteroclinic_level(-0.1)
    assert abs(2 * x1**2 / math.sin(math.sqrt(2) * x1) - (1.1) ** 2 - Ct) > 0.1


def test_branches_merge_at_errata_30_end_point():
    eps = 1e-8
    a, _ = z.heteroclinic_level(z.PSI_TILDE_MIN + eps, "small")
    b, _ = z.heteroclinic_level(z.PSI_TILDE_MIN + eps, "large")
    mid = math.pi / (2 * math.sqrt(2))
    assert a < mid < b and b - a < 1e-3
    for bad in (z.PSI_TILDE_MIN - 1e-3, 0.0, 0.1):
        with pytest.raises(ParameterError, match="psi_tilde"):
            z.heteroclinic_level(bad)
    with pytest.raises(ParameterError, match="branch"):
        z.heteroclinic_level(-0.1, "middle")


def test_first_integrals_along_an_independent_integration():
    rng = np.random.default_rng(3)
    for _ in range(3):
        X0 = rng.normal(scale=0.4, size=3)
        sol = solve_ivp(flow(P), (0, 6), X0, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
        X = sol.sol(np.linspace(0, 6, 50)).T
        scale = 1.0 + np.max(X**2)  # orbits off the bounded sets grow fast
        assert np.max(np.abs(z.m_integrals(X, P) - z.m_integrals(X0, P))) < 1e-10 * scale
        assert np.max(np.abs(z.level(X, P) - z.level(X0, P))) < 1e-10 * scale**2
        m = z.m_integrals(X0, P)
        assert z.level(X0, P) == pytest.approx(m @ m - (1 - P) ** 2, abs=1e-13)  # (142), first line
        tr = z.integrate(P, X0, np.linspace(0, 6, 50))
        assert np.allclose(tr.xyz, X, rtol=1e-8, atol=1e-8) and tr.m_drift < 1e-10 * scale


def test_explicit_integration_140_141():
    m1, m2 = 0.7, -0.4
    xs = np.linspace(-1.5, 1.5, 3001)
    pts = z.explicit_orbit(xs, P, m1, m2)
    ok = np.isfinite(pts[:, 1]) & (pts[:, 1] > 0.3)
    assert ok.sum() > 100
    assert np.allclose(z.m_integrals(pts[ok], P), [m1, m2], atol=1e-12)
    # along the curve dy/dx = y'/x' = z/y
    dydx = np.gradient(pts[:, 1], xs)
    good = ok & np.roll(ok, 1) & np.roll(ok, -1)
    good[[0, -1]] = False
    assert np.allclose(dydx[good], pts[good, 2] / pts[good, 1], rtol=1e-4, atol=1e-5)


def test_classification_of_section_6_3():
    x1, Ct = z.heteroclinic_level(P)
    expect = [(-1.5 * P * P, "no fixed points", 0), (-0.5 * P * P, "four fixed points", 4), (0.0, "C = 0", 3),
              (0.5 * Ct, "two fixed points", 2), (Ct, "heteroclinic", 2), (2 * Ct, "above heteroclinic", 2)]
    for C, case, n in expect:
        lev = z.classify_level(P, C)
        assert lev.case == case and lev.fixed_points.size == n
        assert np.allclose(lev.fixed_points**4 + 2 * P * lev.fixed_points**2, C, atol=1e-14)
    low = z.classify_level(z.PSI_TILDE_MIN - 0.1, 0.05)  # no heteroclinic level there (ERRATA 30)
    assert math.isnan(low.C_tilde) and low.case == "two fixed points"
    four = z.classify_level(P, -0.5 * P * P)
    assert four.saddles.size == 2 and four.centres.size == 2
    assert np.allclose(z.classify_level(P, Ct).saddles, [-x1, x1], atol=1e-12)


@pytest.mark.parametrize("frac", [-0.5, 0.0, 0.5, 0.95])
def test_homoclinic_pairs_below_the_heteroclinic_level(frac):
    x1, Ct = z.heteroclinic_level(P)
    C = frac * (P * P if frac < 0 else Ct)
    lev = z.classify_level(P, C)
    homo = [o for xf in lev.saddles for o in z.orbits_from(P, float(xf)) if o.kind == "homoclinic"]
    assert len(homo) == 2  # a pair, one per saddle
    a, b = homo
    assert np.allclose(a.xyz[::-1] * [-1, 1, -1], b.xyz * [1, 1, 1], atol=1e-6) or \
        np.allclose(-a.xyz, b.xyz, atol=1e-6)  # images under (x, y, z) -> -(x, y, z)
    for o in homo:
        xf = o.xyz[0, 0]
        assert np.allclose(o.xyz[0], [xf, 0, 0], atol=1e-6) and np.allclose(o.xyz[-1], o.xyz[0], atol=1e-6)
        assert z.level(o.xyz, P) == pytest.approx(np.full(len(o.t), C), abs=1e-9)
        # an independent integration from a point of the orbit follows it
        i, j = len(o.t) // 4, len(o.t) // 2
        sol = solve_ivp(flow(P), (o.t[i], o.t[j]), o.xyz[i], method="DOP853", rtol=1e-12, atol=1e-14)
        assert np.allclose(sol.y[:, -1], o.xyz[j], atol=1e-7)


def test_no_homoclinic_orbit_above_the_heteroclinic_level():
    _, Ct = z.heteroclinic_level(P)
    lev = z.classify_level(P, 1.5 * Ct)
    kinds = {o.kind for xf in lev.saddles for o in z.orbits_from(P, float(xf))}
    assert kinds == {"unbounded"}


def test_heteroclinic_orbit_connects_the_fixed_points():
    x1, Ct = z.heteroclinic_level(P)
    h = z.heteroclinic_orbit(P)
    assert np.allclose(h.xyz[0], [-x1, 0, 0], atol=1e-6) and np.allclose(h.xyz[-1], [x1, 0, 0], atol=1e-6)
    assert np.all(h.xyz[1:-1, 1] > 0) and h.level_drift < 1e-10
    sol = solve_ivp(flow(P), (h.t[300], h.t[900]), h.xyz[300], method="DOP853", rtol=1e-12, atol=1e-14)
    assert np.allclose(sol.y[:, -1], h.xyz[900], atol=1e-7)


@pytest.mark.parametrize("frac", [-0.5, 0.0, 0.5])
def test_periodic_families_and_their_periods(frac):
    _, Ct = z.heteroclinic_level(P)
    C = frac * (P * P if frac < 0 else Ct)
    pp = z.phase_portrait(P, C, n_periodic=4)
    assert len(pp.periodic) >= 2 and len(pp.homoclinic) == 2
    for o in pp.periodic:
        assert o.C == pytest.approx(C, abs=1e-10)
        sol = solve_ivp(flow(P), (0, o.period), o.xyz[0], method="DOP853", rtol=1e-12, atol=1e-14)
        assert np.allclose(sol.y[:, -1], o.xyz[0], atol=1e-7)  # back after one period
    surf = pp.surface[np.isfinite(pp.surface[..., 1])]
    assert np.allclose(z.level(surf, P), C, atol=1e-10)


def test_no_periodic_orbit_on_the_heteroclinic_level():
    _, Ct = z.heteroclinic_level(P)
    pp = z.phase_portrait(P, Ct)
    assert pp.level.case == "heteroclinic" and pp.periodic == [] and len(pp.heteroclinic) == 1


def test_fixed_points_map_to_kirchhoff_equilibria_to_fourth_order():
    """The line of fixed points maps to helices up to the neglected degree 4: residual ~ mu^2."""
    rod = Rod(2.0, 0.5, 0.75)
    c = normal_form_coefficients(rod)
    mus = -np.geomspace(0.04, 0.005, 4)
    res = []
    for m in mus:
        xf = 1.2 * math.sqrt(-c.psi_tilde(m))
        _, X = z.to_physical(rod, m, np.array([0.0]), np.array([[xf, 0.0, 0.0]]))
        res.append(np.max(np.abs(rhs(X, rod))))
    assert linregress(np.log(-mus), np.log(res)).slope == pytest.approx(2.0, abs=0.1)


def test_homoclinic_pair_of_fig_19_connects_helices_of_the_same_handedness():
    rod = Rod(1.0, 1.0, 0.75)
    pair = z.homoclinic_pair(rod, -0.1)
    assert len(pair) == 2
    signs = []
    for o in pair:
        tw = o.twist_density(o.s)
        assert np.sign(tw[0]) == np.sign(tw[-1]) != 0  # same handedness at both ends: not a perversion
        assert abs(tw[0] - tw[-1]) < 1e-6
        assert o.evaluate(0.0).shape == (6,) and o.residual < 0.2
        signs.append(np.sign(tw[0]))
    assert signs[0] == -signs[1]
    with pytest.raises(ParameterError, match="C"):
        z.homoclinic_pair(rod, -0.1, C=-1.0)


def test_orbits_leave_a_weak_saddle_without_nan():
    """Found by the fuzz test: at x_f = 0.328125, psi~ = -0.1 (x_f^2 + psi~ = 0.0077, a weak saddle)
    Q rounds below 0 one delta from the double zero and the start point was NaN.  The points must be
    finite, and next to x_f |y| must be sqrt(Q) of (140)-(141) in 40-digit arithmetic, with (m1, m2)
    solved there from the double zero Q(x_f) = Q'(x_f) = 0."""
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    x_f, p = 0.328125, -0.1
    r2, X_f = mpmath.sqrt(2), mpmath.mpf(x_f)
    c, s = mpmath.cos(r2 * X_f), mpmath.sin(r2 * X_f)
    m1, m2 = mpmath.lu_solve(mpmath.matrix([[c, s], [-r2 * s, r2 * c]]), mpmath.matrix([1 - p - X_f**2, -2 * X_f]))
    for o in z.orbits_from(p, x_f):
        assert np.isfinite(o.xyz).all()
        if o.kind != "unbounded":  # the homoclinic one is integrated from its start point
            continue
        dx = np.abs(o.xyz[:, 0] - x_f)
        for x, y, _ in o.xyz[(dx > 1e-5) & (dx < 1e-3)]:  # nearer, float (m1, m2) shift the double zero
            X = mpmath.mpf(x)
            Q = X * X + p - 1 + m1 * mpmath.cos(r2 * X) + m2 * mpmath.sin(r2 * X)
            assert abs(abs(y) - float(mpmath.sqrt(Q))) <= 1e-3 * abs(y)
