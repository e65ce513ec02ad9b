import math

import pytest

from tendril import ParameterError, Rod, asymptotic_helix
from tendril import springs as sp


def test_reference_spring_values(statics_ref):
    rod = Rod(**statics_ref["parameters"])
    h = statics_ref["asymptotic_helix"][0]
    assert sp.perversion_spring_extension(rod, h["tension"]) == pytest.approx(h["spring_d_absolute_eq59"], rel=1e-9)
    for row in statics_ref["perversion_spring_eq63"]:
        assert sp.perversion_spring_fraction(row["d"], rod.Gamma) == pytest.approx(row["T_over_h"], rel=1e-9)
    for row in statics_ref["perversion_spring_eq60_K1"]:
        assert sp.perversion_spring_tension(rod, row["d"]) == pytest.approx(row["T"], rel=1e-9)


@pytest.mark.parametrize("K,G", [(1.0, 0.75), (2.5, 0.5), (0.4, 1.2)])
@pytest.mark.parametrize("frac", [1e-6, 0.2, 0.7, 0.999])
def test_closed_form_60_agrees_with_52_and_59(K, G, frac):
    # second route: tension -> kappa by (52) -> d by (59) -> tension by (60)
    rod = Rod(K=K, Gamma=G)
    T = frac * rod.critical_tension
    d = sp.perversion_spring_extension(rod, T)
    h = asymptotic_helix(rod, T)
    lam = math.hypot(h.curvature, h.torsion)
    assert d == pytest.approx(2 * math.pi * h.torsion / (lam * K), rel=1e-12)  # d = 2 pi tau/(lambda K)
    assert sp.perversion_spring_tension(rod, d) == pytest.approx(T, rel=1e-10)
    # fractional form (63) with h = K^2 Gamma in scaled units (ERRATA 12)
    assert K * K * G * sp.perversion_spring_fraction(d * K / (2 * math.pi), G) == pytest.approx(T, rel=1e-10)


def test_ends_of_the_perversion_spring():
    rod = Rod()
    assert sp.perversion_spring_tension(rod, 0.0) == 0.0
    # T -> K^2/Gamma as d -> 2 pi/K; in fraction T/h -> 1/Gamma^2 (section 3.3)
    assert sp.perversion_spring_fraction(1.0, 0.75) == pytest.approx(1 / 0.75**2, rel=1e-15)
    assert sp.perversion_spring_tension(rod, 2 * math.pi) == pytest.approx(rod.critical_tension, rel=1e-15)
    assert sp.perversion_hooke_constant(rod) == pytest.approx(0.75 / (2 * math.pi))
    with pytest.raises(ParameterError, match="d = .* out of range"):
        sp.perversion_spring_tension(rod, 2 * math.pi * 1.001)


def test_series_64_is_third_order():
    G = 0.7
    for d in (1e-2, 2e-2):
        err = abs(sp.perversion_spring_fraction(d, G) - sp.perversion_spring_fraction_series(d, G))
        assert err == pytest.approx(3 * (1 - G) ** 2 * d**5, rel=0.05)  # next term of (63)


def test_helical_spring_66_69_and_hooke_constant():
    K, t0 = 1.0, 0.6
    rod = Rod(K=K, tau0=t0)
    for kappa in (0.9, 0.5, 0.1):
        lam = math.hypot(kappa, t0)
        T66 = (K / kappa - 1) * t0 * lam  # (66) with lambda, ERRATA 13
        assert sp.helical_spring_tension(rod, t0 / lam) == pytest.approx(T66, rel=1e-12)
        assert sp.helical_spring_extension(rod, T66) == pytest.approx(t0 / lam, rel=1e-12)
    d0 = sp.helical_rest_fraction(rod)
    assert sp.helical_spring_tension(rod, d0) == pytest.approx(0.0, abs=1e-15)
    h = 1e-6  # ERRATA 14: dT/d delta at delta0 = (K^2 + tau0^2)^2 / K^2
    slope = (sp.helical_spring_tension(rod, d0 + h) - sp.helical_spring_tension(rod, d0)) / h
    assert slope == pytest.approx((K**2 + t0**2) ** 2 / K**2, rel=1e-5)
    assert sp.helical_hooke_constant(rod) == pytest.approx((K**2 + t0**2) ** 2 / K**2, rel=1e-15)
    with pytest.raises(ParameterError, match="tau0"):
        sp.helical_spring_tension(Rod(), 0.5)
    with pytest.raises(ParameterError, match="delta"):
        sp.helical_spring_tension(rod, 0.1)


def test_si_hooke_constants():
    from tendril import CrossSection

    rod = Rod.from_material(E=2e11, poisson=0.3, section=CrossSection.circle(1e-3), curvature=10.0)
    EI1 = 2e11 * math.pi * 1e-12 / 64
    assert sp.perversion_hooke_constant_si(rod) == pytest.approx(EI1 * 100 / 1.3, rel=1e-13)  # Gamma EI1 K~^2
