"""Critical tensions of the straight clamped rod, by two methods, against a closed form and the
infinite-rod limit K^2/Gamma.

Closed form (Lambda = 1, tau0 = 0): the transverse linearisation (tendril.finite.linear) splits into
two planes.  In the first, u = x1 obeys u'''' + (K^2/Gamma - T) u'' = 0 (from F1' = -T kappa2,
kappa2' = -(F1 - K kappa3), kappa3' = -K kappa2/Gamma, u'' = kappa2), in the second w = x2 obeys
w'''' - T w'' = 0; clamped ends give u = u' = 0 at both ends: the Euler column with the compressive
load P = K^2/Gamma - T (first plane) or P = -T (second), whose critical loads are the clamped-clamped
Euler loads P = (2 pi j / L)^2 (symmetric modes, u = 1 - cos(2 pi j s/L)) and (2 x_j / L)^2 with
tan x_j = x_j (antisymmetric).  So T_j = K^2/Gamma - P_j (and -P_j), and K^2/Gamma - T_1 = (2 pi/L)^2:
the critical tensions tend to K^2/Gamma at the rate L^-2.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tendril import Rod
from tendril.finite import ClampedRod, critical_tensions, threshold_tension


def _euler_loads(L, n=6):
    """The clamped-clamped Euler loads, ascending, with the symmetry of the mode."""
    sym = [((2 * math.pi * j / L) ** 2, "symmetric") for j in range(1, n + 1)]
    anti = [((2 * brentq(lambda x: math.tan(x) - x, j * math.pi + 0.1, j * math.pi + math.pi / 2 - 1e-9) / L) ** 2,
             "antisymmetric") for j in range(1, n + 1)]
    return sorted(sym + anti)


def _closed_form(rod, L, k):
    Tc = rod.K**2 / rod.Gamma
    first = [(Tc - P, sym) for P, sym in _euler_loads(L)]
    second = [(-P, sym) for P, sym in _euler_loads(L)]
    return sorted(first + second, key=lambda t: -t[0])[:k]


@pytest.mark.parametrize("K, Gamma, turns", [(1.0, 0.75, 1.0), (1.0, 0.75, 2.0), (1.5, 0.3, 3.0), (1.0, 1.2, 6.5)])
def test_critical_tensions_match_the_clamped_euler_column(K, Gamma, turns):
    rod = Rod(K=K, Lambda=1.0, Gamma=Gamma)
    P = ClampedRod(rod, turns=turns)
    got = critical_tensions(P, 3)
    want = _closed_form(rod, P.L, 3)
    for c, (T, sym) in zip(got, want, strict=True):
        assert c.tension == pytest.approx(T, rel=1e-12, abs=1e-12)
        assert c.symmetry == sym
    assert [c.index for c in got] == [1, 2, 3]


def test_first_mode_shape_is_the_euler_mode():
    P = ClampedRod(Rod(), turns=3)
    c = critical_tensions(P, 1)[0]
    u = c.mode[:, 0]  # x1
    expect = 1.0 - np.cos(2 * math.pi * c.s / P.L)
    a = np.dot(u, expect) / np.dot(expect, expect)
    assert np.max(np.abs(u - a * expect)) < 1e-9 * np.max(np.abs(u))


def test_threshold_of_the_infinite_rod():
    assert threshold_tension(Rod(K=1.2, Gamma=0.6)) == pytest.approx(1.44 / 0.6, rel=1e-12)


def test_limit_K2_over_Gamma_at_rate_L_minus_2():
    """K^2/Gamma - T_1 ~ C L^p: the fitted p is -2 (closed form: C = 4 pi^2)."""
    rod = Rod()
    Ls, gaps = [], []
    for N in (5, 10, 20, 40):
        P = ClampedRod(rod, turns=N)
        Ls.append(P.L)
        gaps.append(rod.K**2 / rod.Gamma - critical_tensions(P, 1)[0].tension)
    p, logC = np.polyfit(np.log(Ls), np.log(gaps), 1)
    assert p == pytest.approx(-2.0, abs=1e-6)
    assert math.exp(logC) == pytest.approx(4 * math.pi**2, rel=1e-5)


def test_limit_for_a_ribbon_with_intrinsic_twist():
    """No closed form: the critical tensions approach the threshold T_oo of the infinite rod from
    below, with the gap falling like L^-2 (fitted exponent within 5 %)."""
    rod = Rod(Lambda=2.5, Gamma=0.4, tau0=0.3)
    T_oo = threshold_tension(rod)
    Ls, gaps = [], []
    for N in (8, 16, 32):
        P = ClampedRod(rod, turns=N)
        Ls.append(P.L)
        gaps.append(T_oo - critical_tensions(P, 1)[0].tension)
    assert all(g > 0 for g in gaps)
    p = np.polyfit(np.log(Ls), np.log(gaps), 1)[0]
    assert p == pytest.approx(-2.0, abs=0.1)


@pytest.mark.parametrize("rod", [Rod(), Rod(Lambda=2.0, Gamma=0.5, tau0=0.3)])
def test_determinant_against_branch_points_of_the_discretised_equations(rod):
    """Method (a), the linearisation, against method (b), PALC's branch points on the straight branch
    of the collocation equations (order 8 on its mesh: agreement to 1e-8)."""
    P = ClampedRod(rod, turns=1)
    a = critical_tensions(P, 2)
    b = critical_tensions(P, 2, method="continuation")
    for x, y in zip(a, b, strict=True):
        assert x.tension == pytest.approx(y.tension, abs=1e-8)
        assert x.symmetry == y.symmetry
