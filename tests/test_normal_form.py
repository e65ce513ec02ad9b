"""Normal-form numbers and approximate perversions (sections 4-5) against closed forms, the
reference files and independent exact solutions (the exact helices of tendril.helices and a
scipy solve_bvp collocation of the half orbit written here)."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.stats import linregress

from tendril import R1, ParameterError, Rod, asymptotic_helix, first_integrals, jacobian, rhs
from tendril.cli import main
from tendril.normal_form import approximate_perversion, convergence_study, normal_form_coefficients

RODS = [Rod(1.0, 1.0, 0.75), Rod(2.0, 0.5, 0.75), Rod(0.7, 1.8, 1.1), Rod(1.3, 0.3, 0.4)]


def test_reference_values(normal_form_ref):
    for case in normal_form_ref["cases"]:
        c = normal_form_coefficients(Rod(case["K"], case["Lambda"], case["Gamma"]))
        for name in ("i1", "i2", "alpha1", "beta1", "alpha2", "beta2"):
            assert getattr(c, name) == pytest.approx(case[name], rel=1e-10, abs=1e-12), name
        assert c.alpha == pytest.approx(case["alpha_sec6"], rel=1e-10)
        assert c.beta == pytest.approx(case["beta_sec6"], rel=1e-10)
        assert c.psi(-0.1) == pytest.approx(case["psi_sec4_at_mu_-0.1"], rel=1e-10)


@pytest.mark.parametrize("rod", RODS)
def test_closed_forms_with_errata(rod):
    K, L, G = rod.K, rod.Lambda, rod.Gamma
    c = normal_form_coefficients(rod)
    i1, i2 = 4 * K / math.sqrt(G), 2 * (4 - G) / (4 - 3 * G)  # ERRATA 18
    assert (c.i1, c.i2) == pytest.approx((i1, i2), rel=1e-13)
    assert c.alpha1 == pytest.approx(G / K**2 * (1 - L), abs=1e-13)  # (100)
    assert c.beta1 == pytest.approx(G**2 / K**4 * (1 - L) * (2 + L - G), abs=1e-13)  # (101)
    assert c.alpha2 == pytest.approx((4 - 3 * G) / (2 * L), rel=1e-13)  # (103)
    assert c.beta2 == pytest.approx(G / (2 * L * K**2) * (2 * G**2 - (8 + L) * G + 2 * (4 - L**2)), rel=1e-12)
    assert c.alpha == pytest.approx(1.5 / L * (4 - 3 * G), rel=1e-13)  # (130)
    assert c.beta == pytest.approx(G * (G**2 - 2 * G * (2 + 3 * L) + L**2 + 10 * L + 4) / (3 * L * K**2), rel=1e-12)
    for mu in (-0.3, -0.05):
        assert c.psi(mu) == pytest.approx(-(i1 * mu + i2 * mu**2) / (2 * L), rel=1e-13)  # ERRATA 20
        for c5 in (0.0, 0.02):
            psi6 = (2 * mu * K + mu**2 * math.sqrt(G) + c5 * math.sqrt(G)) / (math.sqrt(G) * L)  # ERRATA 27
            assert c.psi6(mu, c5) == pytest.approx(psi6, rel=1e-13)
            phi = math.sqrt(asymptotic_helix(rod, mu=mu).tension)
            assert c.psi6(mu, c5) == pytest.approx((phi**2 - K**2 / G + c5) / L, rel=1e-10)
            assert c.psi_tilde(mu, c5) == pytest.approx(c.beta / c.alpha * psi6, rel=1e-13)  # (134)
    assert isinstance(c.psi(np.array([-0.1, -0.2])), np.ndarray)


def test_errata_20_fixed_points_do_not_depend_on_lambda():
    """The exact helices do not depend on Lambda; with the 1/Lambda of ERRATA 20 in psi neither do the
    normal-form fixed points x* = sqrt(psi/alpha2)."""
    xs = [approximate_perversion(Rod(1.0, L, 0.75), mu=-0.05, method="normal-form").x_star for L in (0.4, 1.0, 2.5)]
    assert np.ptp(xs) < 1e-14
    c = normal_form_coefficients(Rod(1.0, 1.0, 0.75))
    assert xs[0] == pytest.approx(math.sqrt(c.psi(-0.05) / c.alpha2), rel=1e-14)


@pytest.mark.parametrize("rod", RODS[:3])
def test_orbit_structure(rod):
    a = approximate_perversion(rod, mu=-0.03 * rod.K)
    s = np.linspace(-40, 40, 161)
    X = a.evaluate(s)
    assert X.shape == (161, 6) and a.evaluate(0.3).shape == (6,)
    assert np.allclose(a.evaluate(-s), R1(X), atol=1e-14)  # reversibility (32)
    X0 = a.evaluate(0.0)
    assert abs(X0[0]) < 1e-15 and abs(X0[1]) < 1e-15 and X0[5] == 0.0  # Fix(R1) at s = 0 (ERRATA 31)
    assert X0[2] == pytest.approx(a.tension, rel=5e-3)  # F3 = +T there
    far = a.evaluate(np.array([-1e4, 1e4]))
    assert np.allclose(far, [a.fixed_point, a.fixed_point_minus], atol=1e-14)
    assert np.allclose(a.fixed_point_minus, R1(a.fixed_point), atol=1e-15)
    inv = first_integrals(X, rod)
    assert np.allclose(inv[:, 0], a.helix.invariants[0], atol=1e-13)  # I1 exact (step 4)
    assert np.allclose(inv[:, 2], 0.0, atol=1e-13)  # I3 = 0 exact
    assert np.all(np.diff(X[:, 5]) <= 1e-15)  # the twist runs from +tau to -tau
    assert a.curvature(s).shape == (161,) and np.allclose(a.twist_density(s), X[:, 5])
    assert a.initial_guess(s).shape == (6, 161)
    d = a.diagnostics
    assert d.residual < 0.05 and d.I2_error < 1e-3 and d.s_core > 10 * a.decay_length


def test_against_the_reference_perversion(perversion_ref):
    """At mu = -0.1 the approximation is within its O(|mu|^1.5) error of the exact orbit."""
    ref = perversion_ref
    a = approximate_perversion(Rod(1.0, 1.0, 0.75), mu=ref["mu"])
    X0 = a.evaluate(0.0)
    sp = ref["symmetry_point"]
    assert abs(X0[3] - sp["kappa1"]) < 0.005 and abs(abs(X0[4]) - sp["abs_kappa2"]) < 0.01
    assert abs(math.hypot(X0[3], X0[4]) - sp["curvature"]) < 0.01
    s = np.linspace(-30, 30, 3001)
    assert abs(np.max(np.abs(a.twist_density(s))) - ref["profile"]["max_abs_kappa3"]) < 0.05
    assert a.helix.curvature == pytest.approx(ref["helix"]["curvature"], rel=1e-10)


def test_centerline_through_the_base_class():
    a = approximate_perversion(Rod(1.0, 1.0, 0.75), mu=-0.05)
    x = a.centerline(np.linspace(-20, 20, 401))
    assert x.shape == (401, 3) and np.all(np.isfinite(x))


def _exact_half_orbit(rod, mu, seed):
    """The exact perversion by collocation of the half orbit [0, L]: F1 = F2 = kappa3 = 0 and
    I2 = T^2 at s = 0, no component along the unstable eigenvectors of X- at s = L."""
    h = asymptotic_helix(rod, mu=mu)
    Xm, T = h.state_minus, h.tension
    w, vl = np.linalg.eig(jacobian(Xm, rod).T)
    up = [i for i in range(6) if w[i].real > 1e-9]
    Lrows = (np.array([vl[:, up[0]].real, vl[:, up[0]].imag]) if abs(w[up[0]].imag) > 1e-12
             else np.array([vl[:, i].real for i in up]))
    Lend = 36.0 / min(w[i].real for i in up)
    s = np.linspace(0.0, Lend, 400)

    def bc(ya, yb):
        return np.array([ya[0], ya[1], ya[5], ya @ ya - ya[3:] @ ya[3:] - T * T, *(Lrows @ (yb - Xm))])

    sol = solve_bvp(lambda _s, X: rhs(X.T, rod).T, bc, s, seed.initial_guess(s),
                    fun_jac=lambda _s, X: np.moveaxis(jacobian(X.T, rod), 0, -1), tol=1e-10, max_nodes=100000)
    assert sol.success, sol.message

    class Exact:
        def evaluate(self, q):
            q = np.asarray(q, dtype=float)
            X = sol.sol(np.minimum(np.abs(q), Lend)).T
            X[np.abs(q) > Lend] = Xm
            neg = q < 0
            X[neg] = R1(X[neg])
            return X

    return Exact()


def test_seeds_an_exact_collocation_to_the_reference(perversion_ref):
    rod = Rod(1.0, 1.0, 0.75)
    exact = _exact_half_orbit(rod, perversion_ref["mu"], approximate_perversion(rod, mu=perversion_ref["mu"]))
    X0 = exact.evaluate(np.array([0.0]))[0]
    sp = perversion_ref["symmetry_point"]
    assert X0[3] == pytest.approx(sp["kappa1"], abs=1e-8)
    assert abs(X0[4]) == pytest.approx(sp["abs_kappa2"], abs=1e-8)
    assert X0[2] == pytest.approx(sp["F3"], abs=1e-8)


@pytest.mark.parametrize("rod", [Rod(1.0, 1.0, 0.75), Rod(2.0, 0.5, 0.75), Rod(0.7, 1.8, 1.1)])
def test_fixed_point_convergence_slopes_order3(rod):
    """NUMERICS.md: torsion error ~ |mu|^1.5, curvature error ~ |mu|^2."""
    st = convergence_study(rod, np.geomspace(0.01, 0.0003, 7), profile=False)
    assert st.torsion_slope == pytest.approx(1.5, abs=0.06)
    assert st.curvature_slope == pytest.approx(2.0, abs=0.08)
    # and independently of the study's own fit
    mu = st.mu
    e = [asymptotic_helix(rod, mu=m) for m in mu]
    a = [approximate_perversion(rod, mu=m) for m in mu]
    terr = [abs(x.fixed_point[5] - h.torsion) for x, h in zip(a, e, strict=True)]
    assert linregress(np.log(-mu), np.log(terr)).slope == pytest.approx(1.5, abs=0.06)


@pytest.mark.parametrize("rod", [Rod(1.0, 1.0, 0.75), Rod(2.0, 0.5, 0.75)])
def test_fixed_point_convergence_slopes_order5(rod):
    """One order more in the expansion raises both rates by one power of mu."""
    st = convergence_study(rod, np.geomspace(0.004, 0.0004, 6), order=5, profile=False)
    assert st.torsion_slope == pytest.approx(2.5, abs=0.15)
    assert st.curvature_slope == pytest.approx(3.0, abs=0.1)
    st3 = convergence_study(rod, st.mu, order=3, profile=False)
    assert np.all(st.torsion_error < st3.torsion_error) and np.all(st.curvature_error < st3.curvature_error)


def test_residual_and_I2_error_shrink_like_mu_squared_and_cubed():
    mus = -np.geomspace(0.03, 0.002, 5)
    d = [approximate_perversion(Rod(2.0, 0.5, 0.75), mu=m).diagnostics for m in mus]
    assert linregress(np.log(-mus), np.log([x.residual for x in d])).slope == pytest.approx(2.0, abs=0.15)
    assert linregress(np.log(-mus), np.log([x.I2_error for x in d])).slope == pytest.approx(3.0, abs=0.15)


@pytest.mark.parametrize("rod", [Rod(1.0, 1.0, 0.75), Rod(2.0, 0.5, 0.75)])
def test_profile_convergence_against_collocation(rod):
    """The whole orbit against the collocation above: twist ~ |mu|^1.5, curvature ~ |mu|^2."""
    st = convergence_study(rod, np.geomspace(0.04, 0.004, 5), profile=True,
                           solver=lambda r, m: _exact_half_orbit(r, m, approximate_perversion(r, mu=m)))
    assert st.profile_twist_slope == pytest.approx(1.5, abs=0.08)
    assert st.profile_curvature_slope == pytest.approx(2.0, abs=0.15)


def test_profile_convergence_against_tendril_perversion():
    st = convergence_study(Rod(1.0, 1.0, 0.75), np.geomspace(0.04, 0.004, 5), profile=True)
    assert st.profile_note == "against the exact perversion"
    assert st.profile_twist_slope == pytest.approx(1.5, abs=0.08)
    assert st.profile_curvature_slope == pytest.approx(2.0, abs=0.15)


def test_methods_agree_to_their_order_for_round_rods():
    rod = Rod(1.0, 1.0, 0.75)
    for m in (-0.02, -0.005):
        s = np.linspace(-60, 60, 241)
        d = np.max(np.abs(approximate_perversion(rod, mu=m, method="symmetric").evaluate(s)
                          - approximate_perversion(rod, mu=m, method="normal-form").evaluate(s)))
        assert d < 2.0 * abs(m) ** 1.5


@pytest.mark.parametrize("kwargs,name", [
    (dict(tension=0.0), "tension"), (dict(tension=2.0), "tension"), (dict(tension=float("nan")), "tension"),
    (dict(mu=0.01), "mu"), (dict(mu=-0.1, method="exact"), "method"), (dict(mu=-0.1, order=7), "order"),
])
def test_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        approximate_perversion(Rod(1.0, 1.0, 0.75), **kwargs)


def test_bad_regimes():
    with pytest.raises(ParameterError, match="Gamma"):
        normal_form_coefficients(Rod(1.0, 1.0, 1.4))
    with pytest.raises(ParameterError, match="Lambda"):
        approximate_perversion(Rod(1.0, 0.5, 0.75), mu=-0.1, method="symmetric")
    with pytest.raises(ParameterError, match="psi"):  # psi(mu) <= 0 far from the bifurcation (Gamma > 0.8)
        approximate_perversion(Rod(1.0, 1.0, 1.2), mu=-0.5)
    with pytest.raises(ParameterError):
        approximate_perversion(Rod(1.0, 1.0, 0.75))


def test_cli_normal_form(capsys, normal_form_ref):
    assert main(["normal-form", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    ref = normal_form_ref["cases"][0]
    assert d["i1 (91)"] == pytest.approx(ref["i1"], rel=1e-10)
    assert d["beta (131)"] == pytest.approx(ref["beta_sec6"], rel=1e-10)
    assert d["order-3 normal form y' (section 4)"]["x^3"] == pytest.approx(ref["alpha2"], rel=1e-12)
    assert main(["normal-form", "--mu", "-0.1", "--order", "5"]) == 0
    out = capsys.readouterr().out
    assert "heteroclinic x1 (144)" in out and "mu^2*x^3" in out
    assert main(["normal-form", "--order", "9"]) == 2
    assert "order" in capsys.readouterr().err


def test_cli_latex(capsys):
    pytest.importorskip("sympy")
    assert main(["normal-form", "--latex", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert "\\frac" in d["section 6 beta"] and "\\sqrt{\\Gamma}" in d["section 4 i1"]
