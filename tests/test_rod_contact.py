"""Self-contact along the rod (tendril.rod_contact): helices against (80)-(81) solved here with
scipy, statics.json's limits, tendril.contact; the perversion family checks of NUMERICS.md when
tendril.perversion exists."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tendril import ParameterError, Rod
from tendril.frame import HelixOrbit
from tendril.rod_contact import double_critical_pairs, first_self_intersection, max_diameter

ROD = Rod()
XI_C = brentq(lambda x: math.tan(x) - x, 4.4, 4.6, xtol=1e-15)  # tan xi'_c = xi'_c (ERRATA 16)


def turn_distance(kappa: float, tau: float) -> float:
    """Closed form: the root xi' of (81) on (xi'_c, 2 pi), then the distance from (80)
    (D lambda^2 = sqrt(2 kappa^2 (1 - cos xi') + tau^2 xi'^2)); inf without a root."""
    g = lambda x: kappa**2 * math.sin(x) + tau**2 * x  # noqa: E731
    if g(XI_C) >= 0:
        return math.inf
    x = brentq(g, XI_C, 2 * math.pi, xtol=1e-15, rtol=1e-15)
    return math.sqrt(2 * kappa**2 * (1 - math.cos(x)) + tau**2 * x * x) / (kappa**2 + tau**2)


@pytest.mark.parametrize("kappa", [0.87, 0.9, 0.95, 0.99])
def test_helix_turn_contact_matches_80_81(kappa):
    orbit = HelixOrbit(ROD, kappa=kappa)
    tau = math.sqrt(kappa * (1 - kappa) / ROD.Gamma)  # the ellipse (50)
    ref = turn_distance(kappa, tau)
    th = max_diameter(orbit)
    assert th.contact_diameter == pytest.approx(ref, rel=1e-10)
    assert th.curvature_diameter == pytest.approx(2 / kappa, rel=1e-13)
    assert th.diameter == pytest.approx(min(ref, 2 / kappa), rel=1e-10)
    assert th.active == ("contact" if ref < 2 / kappa else "curvature")
    c = th.contact
    # the pair is one helix turn apart in the closed form's xi' = lambda (s2 - s1)
    lam = math.hypot(kappa, tau)
    xi = lam * (c.s2 - c.s1)
    assert XI_C < xi < 2 * math.pi
    assert kappa**2 * math.sin(xi) + tau**2 * xi == pytest.approx(0.0, abs=1e-9)
    assert c.residual <= 1e-9


def test_helix_against_lead_contact_module():
    from tendril import contact

    for kappa in (0.88, 0.93, 0.97):
        tau = math.sqrt(kappa * (1 - kappa) / ROD.Gamma)
        assert max_diameter(HelixOrbit(ROD, kappa=kappa)).contact_diameter == pytest.approx(
            contact.turn_contact_distance(kappa, tau), rel=1e-10)


def test_statics_reference_limits(statics_ref):
    for row in statics_ref["self_contact"]["limits"]:
        th = max_diameter(HelixOrbit(ROD, kappa=row["kappa_max"]))
        assert th.diameter == pytest.approx(row["D"], rel=1e-9)
        assert th.active == {"turn contact": "contact", "kappa <= 2/D": "curvature"}[row["active"]]


def test_loose_helix_has_no_turn_contact():
    # tau^2/kappa^2 >= -sin(xi'_c)/xi'_c: the distance to the next turn grows monotonically
    kappa = 0.5
    assert (1 - kappa) / (ROD.Gamma * kappa) >= -math.sin(XI_C) / XI_C
    th = max_diameter(HelixOrbit(ROD, kappa=kappa))
    assert th.contact is None and th.contact_diameter == math.inf
    assert th.diameter == pytest.approx(4.0, rel=1e-13) and th.active == "curvature"
    assert first_self_intersection(HelixOrbit(ROD, kappa=0.99)) is None


def test_windows_and_bad_input():
    orbit = HelixOrbit(ROD, kappa=0.95, handedness="left")
    th = max_diameter(orbit, (0.0, 40.0), ds=0.04)
    assert th.s_range == (0.0, 40.0)
    assert th.contact_diameter == pytest.approx(turn_distance(0.95, math.sqrt(0.95 * 0.05 / 0.75)), rel=1e-10)
    assert 0.0 < th.contact.s1 < th.contact.s2 < 40.0
    for bad in ((1.0, 1.0), (0.0, math.inf), "ab"):
        with pytest.raises(ParameterError, match="s_range"):
            max_diameter(orbit, bad)
    with pytest.raises(ParameterError, match="ds"):
        max_diameter(orbit, ds=-1.0)
    with pytest.raises(ParameterError, match="radius"):
        double_critical_pairs(th_shape(orbit), -1.0)


def th_shape(orbit):
    from tendril.frame import rod_shape

    return rod_shape(orbit, np.linspace(-10, 10, 201))


# --- the perversion (tendril.perversion, written by another helper) ---------------------------

def _perversion(kappa):
    from tendril.perversion import solve_perversion

    return solve_perversion(ROD, kappa=kappa)


@pytest.mark.parametrize("kappa", [0.5, 0.8, 0.85])
def test_perversion_limited_by_curvature_below_086(kappa):
    p = _perversion(kappa)
    th = max_diameter(p)
    helix = max_diameter(HelixOrbit(ROD, kappa=kappa))
    assert th.active == "curvature"
    # the curvature maximum is a local maximum of the orbit's own curvature profile
    s = th.s_kappa_max + np.linspace(-0.01, 0.01, 21)
    assert np.all(p.curvature(s) <= th.kappa_max + 1e-12)
    assert th.kappa_max > kappa  # the core bends more than the helices
    assert th.diameter < helix.diameter  # always tighter than the helix-only criterion
    assert first_self_intersection(p) is None


@pytest.mark.parametrize("kappa", [0.87, 0.9, 0.95])
def test_perversion_core_to_first_turn_contact_above_086(kappa):
    p = _perversion(kappa)
    th = max_diameter(p)
    helix = max_diameter(HelixOrbit(ROD, kappa=kappa))
    assert th.active == "contact"
    assert th.diameter < helix.diameter
    c = th.contact
    turn = 2 * math.pi / p.helix.wavenumber
    assert max(abs(c.s1), abs(c.s2)) < 1.5 * turn  # between the core and the first turns
    # an independent check of the pair: the chord is normal to both tangents
    from tendril.frame import rod_shape

    sh = rod_shape(p, np.array([c.s1, c.s2]))
    chord = sh.x[1] - sh.x[0]
    assert np.linalg.norm(chord) == pytest.approx(th.diameter, rel=1e-8)
    np.testing.assert_allclose(sh.tangent @ chord, 0.0, atol=1e-7)


def test_perversion_passes_through_itself_beyond_0954967():
    before = _perversion(0.953)
    assert first_self_intersection(before) is None
    assert max_diameter(before).diameter > 0.01
    after = _perversion(0.957)
    hit = first_self_intersection(after)
    assert hit is not None and hit.distance <= 1e-7
    # by the mirror symmetry the crossing is at s and -s, in the plane z = 0
    assert hit.s1 == pytest.approx(-hit.s2, abs=1e-6)
    assert hit.point[2] == pytest.approx(0.0, abs=1e-7)
    assert max_diameter(after).diameter <= 1e-7
