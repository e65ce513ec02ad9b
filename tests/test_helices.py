import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendril import ParameterError, Rod, T_star, asymptotic_helix, first_integrals, helix_state, jacobian, rhs
from tendril.helices import tension_of_kappa

mp.mp.dps = 40


def test_reference_values(statics_ref):
    rod = Rod(**statics_ref["parameters"])
    assert rod.critical_tension == pytest.approx(statics_ref["critical_tension"], rel=1e-12)
    for ref in statics_ref["asymptotic_helix"]:
        h = asymptotic_helix(rod, ref["tension"])
        assert h.curvature == pytest.approx(ref["curvature"], rel=1e-9)
        assert h.torsion == pytest.approx(ref["torsion"], rel=1e-9)
        assert h.invariants[0] == pytest.approx(ref["I1"], rel=1e-9)
        if "gamma" in ref:
            assert h.gamma == pytest.approx(ref["gamma"], rel=1e-9)
            assert h.force[0] == pytest.approx(ref["F1"], rel=1e-9)
            assert h.force[2] == pytest.approx(ref["F3"], rel=1e-9)
            tol = ref["eigen_tolerance_abs"]
            assert h.rates[0] == pytest.approx(ref["eigen_sigma"], abs=tol)
            assert h.rates[1] == pytest.approx(ref["eigen_nu"], abs=tol)
    assert T_star(rod) == pytest.approx(statics_ref["T_star_Lambda_1"]["value"], rel=1e-9)


def _mp_helix(K, G, T):
    """40-digit root of (52) in (0, K) and tau from the ellipse (50): an independent computation."""
    K, G, T = mp.mpf(K), mp.mpf(G), mp.mpf(T)
    f = lambda k: (K - k * (1 - G)) ** 3 * (K - k) - G**2 * T**2  # noqa: E731
    k = mp.findroot(f, (mp.mpf(0), K), solver="anderson")
    return k, mp.sqrt(k * (K - k) / G)


@pytest.mark.parametrize("frac", [1e-12, 1e-8, 1e-4, 0.3, 0.9, 1 - 1e-4, 1 - 1e-8])
@pytest.mark.parametrize("G", [0.5, 0.75, 1.2])
def test_accuracy_over_the_whole_range(frac, G):
    rod = Rod(K=1.7, Gamma=G)
    T = frac * rod.critical_tension
    h = asymptotic_helix(rod, T)
    k, t = _mp_helix(1.7, G, T)
    assert h.curvature == pytest.approx(float(k), rel=1e-12, abs=0)
    assert h.torsion == pytest.approx(float(t), rel=1e-12, abs=0)
    assert h.curvature_deficit == pytest.approx(float(1.7 - k), rel=1e-10, abs=0)


@pytest.mark.parametrize("frac", [1e-6, 0.5, 0.95, 1 - 1e-6])
def test_rates_against_40_digit_eigenvalues(frac):
    rod = Rod(K=1.0, Lambda=0.7, Gamma=0.8)
    h = asymptotic_helix(rod, frac * rod.critical_tension)
    k, t = _mp_helix(1.0, 0.8, frac * rod.critical_tension)
    # Jacobian at X+ in 40 digits
    K, L, G = mp.mpf(1), mp.mpf(0.7), mp.mpf(0.8)  # the floats the rod holds
    g = K / k - 1 + G
    F1, F3 = g * k * t, g * t * t
    J = mp.matrix([[0, t, 0, 0, -F3, 0], [-t, 0, k, F3, 0, -F1], [0, -k, 0, 0, F1, 0],
                   [0, 1, 0, 0, (L - G) * t, 0], [-1 / L, 0, 0, -(1 - G) * t / L, 0, -((1 - G) * k - K) / L],
                   [0, 0, 0, 0, ((1 - L) * k - K) / G, 0]])
    ev = mp.eig(J)[0]
    re = sorted(float(mp.re(z)) for z in ev if mp.re(z) > mp.mpf("1e-30"))
    im = max(float(abs(mp.im(z))) for z in ev)
    if h.spectrum == "complex":
        assert h.rates[0] == pytest.approx(re[0], rel=1e-11, abs=0)
        assert h.rates[1] == pytest.approx(im, rel=1e-9, abs=0)
    else:
        assert h.rates == pytest.approx(tuple(re), rel=1e-11, abs=0)


rods = st.builds(Rod, K=st.floats(0.1, 10.0), Lambda=st.floats(0.1, 10.0), Gamma=st.floats(0.2, 1.3))


@settings(max_examples=60, deadline=None)
@given(rods, st.floats(1e-6, 1 - 1e-6))
def test_properties_of_the_asymptotic_helix(rod, frac):
    T = frac * rod.critical_tension
    h = asymptotic_helix(rod, T)
    k, t, K, G = h.curvature, h.torsion, rod.K, rod.Gamma
    assert 0 < k < K and t > 0
    for X in (h.state, h.state_minus):  # X+- are fixed points (ERRATA 6)
        assert np.abs(rhs(X, rod)).max() < 1e-12 * (1 + np.abs(X).max()) ** 2
    assert (k - K / 2) ** 2 + G * t * t == pytest.approx(K * K / 4, rel=1e-12)  # ellipse (50)
    assert h.gamma * t * math.hypot(k, t) == pytest.approx(T, rel=1e-12)  # (51)
    np.testing.assert_allclose(first_integrals(h.state, rod), h.invariants, rtol=1e-11, atol=1e-12 * T)
    np.testing.assert_allclose(first_integrals(h.state_minus, rod), h.invariants, rtol=1e-11, atol=1e-12 * T)
    I1 = 2 * K * K / G + (3 - 4 / G) * K * k + 2 / G * (1 - G) * k * k  # (53)
    assert h.invariants[0] == pytest.approx(I1, rel=1e-11)
    assert h.radius == pytest.approx(k / (k * k + t * t), rel=1e-14)
    np.testing.assert_allclose(h.moment, [k - K, 0, G * t])  # (56)
    ev = np.linalg.eigvals(jacobian(h.state, rod))
    nonzero = ev[np.abs(ev) > 1e-6 * np.abs(ev).max()]
    ours = h.eigenvalues[np.abs(h.eigenvalues) > 0]
    if len(nonzero) == 4 and abs(h.rates[0] - h.rates[1]) > 1e-4 * max(h.rates):
        np.testing.assert_allclose(np.sort_complex(nonzero), np.sort_complex(ours), rtol=1e-6, atol=1e-8)


def test_helix_state_generic_and_round_trip():
    rod = Rod(K=1.0, Gamma=0.75)
    X = helix_state(rod, 0.3, -0.9)  # any (kappa, tau) is an equilibrium (ERRATA 6)
    assert np.abs(rhs(X, rod)).max() < 1e-15
    tw = Rod(K=1.0, Gamma=0.75, tau0=0.4)
    assert np.abs(rhs(helix_state(tw, 0.3, 0.7), tw)).max() < 1e-15
    h = asymptotic_helix(rod, kappa=0.4)
    assert tension_of_kappa(rod, 0.4) == pytest.approx(h.tension, rel=1e-15)
    assert asymptotic_helix(rod, h.tension).curvature == pytest.approx(0.4, rel=1e-13)
    assert asymptotic_helix(rod, mu=h.mu).curvature == pytest.approx(0.4, rel=1e-12)


def test_spectrum_switches_at_T_star():
    rod = Rod()
    Ts = T_star(rod)
    assert asymptotic_helix(rod, Ts * (1 - 1e-6)).spectrum == "complex"
    assert asymptotic_helix(rod, Ts * (1 + 1e-6)).spectrum == "real"


@pytest.mark.parametrize("T", [0.0, -0.1, 4 / 3, 2.0, math.nan, math.inf])
def test_tension_out_of_range(T):
    with pytest.raises(ParameterError, match=r"tension .*\(0, 1\.33333"):
        asymptotic_helix(Rod(), T)


def test_gamma_above_four_thirds_rejected():
    with pytest.raises(ParameterError, match="4/3"):
        asymptotic_helix(Rod(Gamma=1.5), 0.1)
    with pytest.raises(ParameterError, match="4/3"):
        T_star(Rod(Gamma=4 / 3))


def test_exactly_one_parametrisation():
    with pytest.raises(ParameterError, match="exactly one"):
        asymptotic_helix(Rod(), 0.5, kappa=0.3)


@pytest.mark.parametrize("T", [1e-100, 1e-160, 1e-250, 1e-300])
def test_tiny_tensions_keep_their_digits(T):
    # (52) near kappa = K: (G K + (1-G) u)^3 u = G^2 T^2, u = K - kappa; in 40 digits
    rod = Rod(K=1.0, Gamma=0.75)
    G, Tm = mp.mpf(0.75), mp.mpf(T)
    u = mp.findroot(lambda u: (G + (1 - G) * u) ** 3 * u - (G * Tm) ** 2, (G * Tm) ** 2 / G**3)
    tau = mp.sqrt((1 - u) * u / G)
    h = asymptotic_helix(rod, T)
    assert h.torsion == pytest.approx(float(tau), rel=1e-12, abs=0)
    if float(u) > 1e-300:
        assert h.curvature_deficit == pytest.approx(float(u), rel=1e-12, abs=0)
    assert h.rates[0] > 0 and h.spectrum == "complex"


@pytest.mark.parametrize("mu", [-1e-4, -1e-8, -1e-12, -1e-15])
def test_mu_input_near_the_critical_tension(mu):
    # kappa from (52) in 40 digits with T = (K/sqrt(G) + mu)^2 formed exactly
    rod = Rod(K=1.0, Gamma=0.75)
    K, G = mp.mpf(1), mp.mpf(0.75)
    T = (K / mp.sqrt(G) + mp.mpf(mu)) ** 2
    k = mp.findroot(lambda k: (K - k * (1 - G)) ** 3 * (K - k) - G**2 * T**2, (K**2 - G * T) / (K * (4 - 3 * G)) * K**2)
    h = asymptotic_helix(rod, mu=mu)
    assert h.curvature == pytest.approx(float(k), rel=1e-10, abs=0)
    assert h.mu == pytest.approx(mu, rel=1e-12, abs=0)


@pytest.mark.parametrize("kappa", [1e-4, 1e-8, 1e-12, 1e-300])
def test_mu_output_for_small_kappa(kappa):
    rod = Rod(K=1.0, Gamma=0.75)
    with mp.workdps(700):  # mu cancels to ~kappa: enough digits for kappa = 1e-300
        K, G, k = mp.mpf(1), mp.mpf(0.75), mp.mpf(kappa)
        T = (K - k * (1 - G)) ** mp.mpf(1.5) * mp.sqrt(K - k) / G
        mu = float(mp.sqrt(T) - K / mp.sqrt(G))
    assert asymptotic_helix(rod, kappa=kappa).mu == pytest.approx(mu, rel=1e-12, abs=0)
