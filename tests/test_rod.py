import math

import pytest

from tendril import CrossSection, ParameterError, Rod


def test_defaults_are_the_papers():
    r = Rod()
    assert (r.K, r.Lambda, r.Gamma, r.tau0) == (1.0, 1.0, 0.75, 0.0)
    assert r.critical_tension == pytest.approx(4 / 3, rel=1e-15)


@pytest.mark.parametrize("field", ["K", "Lambda", "Gamma"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x"])
def test_bad_parameters_name_themselves(field, bad):
    with pytest.raises(ParameterError, match=field):
        Rod(**{field: bad})


def test_nan_twist_rejected():
    with pytest.raises(ParameterError, match="tau0"):
        Rod(tau0=math.nan)


def test_frozen():
    with pytest.raises(AttributeError):
        Rod().K = 2.0


def test_from_material_hand_computed_steel_wire():
    # 1 mm steel wire, E = 200 GPa, nu = 0.3, curled to radius 10 cm.
    r = Rod.from_material(E=200e9, poisson=0.3, section=CrossSection.circle(1e-3), curvature=10.0)
    I1 = math.pi * 1e-12 / 64  # pi d^4 / 64
    assert r.K == 1.0 and r.Lambda == pytest.approx(1.0, rel=1e-15)
    assert r.Gamma == pytest.approx(1 / 1.3, rel=1e-14)  # ERRATA 3: 1/(1+nu)
    assert r.scales.length_m == pytest.approx(0.1)
    assert r.scales.EI1 == pytest.approx(200e9 * I1, rel=1e-14)
    # critical tension K~^2 EI1 / Gamma in newtons: 100 * 9.8174770e-3 * 1.3
    assert r.si(r.critical_tension, "force") == pytest.approx(100 * 200e9 * I1 * 1.3, rel=1e-13)
    assert r.si(1.0, "moment") == pytest.approx(200e9 * I1 / 0.1, rel=1e-14)


def test_si_round_trip():
    r = Rod.from_material(E=3e6, poisson=0.49, section=CrossSection.ellipse(2e-3, 1e-3), curvature=25.0)
    for kind in ("length", "force", "moment", "curvature", "stiffness"):
        assert r.scales.from_si(r.scales.to_si(0.123, kind), kind) == pytest.approx(0.123, rel=1e-15)


def test_ellipse_reduces_to_circle_and_rectangle_torsion_constant():
    c, e = CrossSection.circle(2.0), CrossSection.ellipse(2.0, 2.0)
    assert (e.I1, e.I2, e.J, e.area) == pytest.approx((c.I1, c.I2, c.J, c.area), rel=1e-14)
    # square: J = 0.1406 a^4 (Saint-Venant; Timoshenko & Goodier table, beta = 0.141)
    assert CrossSection.rectangle(1.0, 1.0).J == pytest.approx(0.140577, rel=2e-5)
    # very thin strip: J -> a b^3 / 3 (1 - 0.630 b/a)
    s = CrossSection.rectangle(100.0, 1.0)
    assert s.J == pytest.approx(100 / 3 * (1 - 0.630 / 100), rel=1e-4)
    r = Rod.from_material(E=1.0, poisson=0.0, section=CrossSection.rectangle(2.0, 1.0), curvature=1.0)
    assert r.Lambda == pytest.approx(4.0)  # I2/I1 = (w1/w2)^2


def test_perversion_regime_errors():
    with pytest.raises(ParameterError, match="Gamma .* 4/3"):
        Rod(Gamma=1.4).require_perversion_regime("x")


def test_si_needs_scales():
    with pytest.raises(ParameterError, match="from_material"):
        Rod().si(1.0, "force")
    with pytest.raises(ParameterError, match="kind"):
        Rod.from_material(E=1, poisson=0, section=CrossSection.circle(1), curvature=1).si(1, "volts")
