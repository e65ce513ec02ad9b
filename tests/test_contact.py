import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from tendril import ParameterError, Rod, asymptotic_helix
from tendril import contact as c


def test_xi_c_solves_tan_x_equals_x():
    assert math.tan(c.XI_C) == pytest.approx(c.XI_C, rel=1e-12)


def test_reference(statics_ref):
    ref = statics_ref["self_contact"]
    rod = Rod(**statics_ref["parameters"])
    assert c.critical_diameter(rod) == pytest.approx(ref["critical_diameter_D0"], rel=1e-9)
    assert c.optimal_helix(1.0).pitch_over_radius == pytest.approx(ref["optimal_helix_pitch_over_radius"], rel=1e-9)
    for row in ref["limits"]:
        lim = c.self_contact_limit(rod, row["D"])
        assert lim.kappa_max == pytest.approx(row["kappa_max"], rel=1e-9)
        assert lim.tension_min == pytest.approx(row["tension_min"], rel=1e-9)
        assert lim.active == row["active"]


def _brute_distance(kappa, tau):
    """Second method: the smallest interior local minimum of the distance from one point to the
    points up to 1.5 turns along (a grid scan refined by Brent's method)."""
    lam = math.hypot(kappa, tau)
    x0 = np.array([kappa / lam**2, 0.0, 0.0])

    def dist(xi):
        return np.linalg.norm(np.array([kappa * math.cos(xi), kappa * math.sin(xi), tau * xi]) / lam**2 - x0)

    xs = np.linspace(0.1, 3 * math.pi, 8001)
    d = np.array([dist(x) for x in xs])
    minima = [i for i in range(1, len(xs) - 1) if d[i] <= d[i - 1] and d[i] <= d[i + 1]]
    return min(minimize_scalar(dist, bracket=(xs[i - 1], xs[i], xs[i + 1]), tol=1e-12).fun for i in minima)


@pytest.mark.parametrize("kappa,tau", [(1.0, 0.1), (0.9, 0.3), (2.0, 0.5), (0.5, 0.2)])
def test_turn_distance_against_brute_force(kappa, tau):
    assert c.turn_contact_distance(kappa, tau) == pytest.approx(_brute_distance(kappa, tau), rel=1e-8)


def test_contact_curve_points_touch():
    # each point of the valid branch is a helix whose turns are exactly D apart
    D = 1.7
    for xi in np.linspace(c.XI_C + 0.05, 2 * math.pi - 0.05, 7):
        k, t = (float(v) for v in c.contact_curve(D, xi))
        assert _brute_distance(k, t) == pytest.approx(D, rel=1e-8)
    # cusp (ERRATA 16): D tau = 1, D kappa = (1 + xi_c^2)^(1/4)
    k, t = c.contact_curve(D, c.XI_C)
    assert D * t == pytest.approx(1.0, rel=1e-10)
    assert D * k == pytest.approx((1 + c.XI_C**2) ** 0.25, rel=1e-10)


def test_limit_against_scan_of_the_ellipse():
    # second method: walk along the ellipse with the direct admissibility test
    rod = Rod()
    for D in (0.5, 1.0, 2.0, 2.239, 2.5, 3.0):
        lim = c.self_contact_limit(rod, D)

        def ok(k, D=D):
            h = asymptotic_helix(rod, kappa=k)
            return c.is_admissible(h.curvature, h.torsion, D)

        ks = np.linspace(1e-3, 1 - 1e-6, 400)
        first_bad = next(k for k in ks if not ok(k))
        assert first_bad >= lim.kappa_max
        assert first_bad - lim.kappa_max < ks[1] - ks[0]
        if lim.active == "turn contact":
            h = asymptotic_helix(rod, kappa=lim.kappa_max)
            assert c.turn_contact_distance(h.curvature, h.torsion) == pytest.approx(D, rel=1e-9)


def test_regimes_switch_at_D0():
    rod = Rod(Gamma=0.6, K=1.5)
    D0 = c.critical_diameter(rod)
    # at D0 the optimal helix lies on the ellipse (50)
    o = c.optimal_helix(D0)
    assert (o.kappa - 0.75) ** 2 + 0.6 * o.tau**2 == pytest.approx(0.75**2, rel=1e-12)
    assert c.self_contact_limit(rod, D0 * 0.999).active == "turn contact"
    assert c.self_contact_limit(rod, D0 * 1.001).active == "kappa <= 2/D"
    a, b = c.self_contact_limit(rod, D0 * (1 - 1e-9)), c.self_contact_limit(rod, D0 * (1 + 1e-9))
    assert a.kappa_max == pytest.approx(b.kappa_max, rel=1e-6)  # continuous at the corner


def test_optimal_helix_is_the_corner():
    o = c.optimal_helix(2.0)
    assert o.kappa == pytest.approx(1.0, rel=1e-12)
    root = brentq(lambda x: float(c.contact_curve(2.0, x)[0]) - 1.0, c.XI_C, 2 * math.pi - 1e-9)
    assert o.xi == pytest.approx(root, rel=1e-10)


def test_is_admissible_vectorised_and_errors():
    res = c.is_admissible([1.0, 1.9, 2.1], [0.01, 2.0, 2.0], 1.0)  # pitch 0.063 < D
    assert res.tolist() == [False, True, False]  # tight coil, loose coil, kappa > 2/D
    with pytest.raises(ParameterError, match="D"):
        c.self_contact_limit(Rod(), -1.0)
    with pytest.raises(ParameterError, match="D"):
        c.is_admissible(0.1, 0.1, math.nan)


@pytest.mark.parametrize("D", [1e-140, 1e-60, 1e-8, 1e-3])
def test_thin_rods_touch_at_full_precision(D):
    # second route: the asymptotic helix at the returned tension touches its next turn at distance D
    rod = Rod()
    lim = c.self_contact_limit(rod, D)
    assert lim.active == "turn contact" and lim.kappa_max <= rod.K and lim.tension_min > 0
    h = asymptotic_helix(rod, lim.tension_min)
    assert h.torsion == pytest.approx(lim.tau, rel=1e-12)
    assert c.turn_contact_distance(h.curvature, h.torsion) == pytest.approx(D, rel=1e-12)
    # loose-coil limit: pitch 2 pi tau/lambda^2 -> D, so tau -> D K^2/(2 pi)
    assert lim.tau == pytest.approx(D / (2 * math.pi), rel=1e-3 + D)


def test_bad_inputs_of_the_contact_functions():
    with pytest.raises(ParameterError, match="D = 1e-200"):
        c.self_contact_limit(Rod(), 1e-200)
    with pytest.raises(ParameterError, match="kappa = nan"):
        c.is_admissible(math.nan, 0.1, 0.5)
    with pytest.raises(ParameterError, match="xi = 1"):
        c.contact_curve(1.0, 1.0)
