"""The infinite rod as the limit of long clamped rods (issue 9, item 5).

Under force control at tension T the one-perversion state of a rod of N natural turns has, away
from its core, the asymptotic helix of T (tendril.asymptotic_helix) and at its centre the symmetry
point of the perversion of T (tendril.solve_perversion), or its mirror image R1R2 (the other side of
the pitchfork at the bifurcation: the first helix left-handed instead of right-handed).  The clamps perturb the infinite solution
by a boundary layer that decays along the helix like exp(-sigma d), sigma = Re of the helix
eigenvalues (the rates of the Helix): at the middle of a helical segment (s = L/4, d = L/4) the
difference falls like exp(-sigma L/4), at the core (s = L/2) like exp(-sigma L/2).  Both rates are
fitted (the eigenvalues are complex, sigma +- i nu: the fit is to the envelope, within 25 %).
"""

import numpy as np
import pytest

from tendril import R1R2, Rod, asymptotic_helix, solve_perversion
from tendril.finite import ClampedRod, solve_clamped

T0 = 1.0


@pytest.mark.slow
def test_long_rods_tend_to_the_helix_and_the_perversion():
    rod = Rod()
    helix = asymptotic_helix(rod, T0)
    core = solve_perversion(rod, T0).evaluate(0.0)
    sigma = helix.rates[0]
    Ls, d_helix, d_core = [], [], []
    for N in (4, 6, 8, 10):
        P = ClampedRod(rod, turns=N)
        sol = solve_clamped(P, tension=T0)
        assert sol.perversions == 1
        assert sol.tension == pytest.approx(T0, abs=1e-10)
        X = sol.evaluate(np.array([P.L / 4, P.L / 2]))
        Ls.append(P.L)
        d_helix.append(np.max(np.abs(X[0] - helix.state_minus if X[0, 5] < 0 else X[0] - helix.state)))
        d_core.append(min(np.max(np.abs(X[1] - c)) for c in (core, R1R2(core))))
    # the largest rod: helix and core to the accuracy the decay predicts
    assert d_core[-1] < 1e-8
    assert d_helix[-1] < 1e-4
    rate_helix = -np.polyfit(Ls, np.log(d_helix), 1)[0]
    rate_core = -np.polyfit(Ls, np.log(d_core), 1)[0]
    assert rate_helix == pytest.approx(sigma / 4, rel=0.25)
    assert rate_core == pytest.approx(sigma / 2, rel=0.25)
    # N = 20: the helix to exp(-sigma L/4) ~ 7e-10 (times the fitted prefactor), the core to rounding
    P = ClampedRod(rod, turns=20)
    sol = solve_clamped(P, tension=T0)
    X = sol.evaluate(np.array([P.L / 4, P.L / 2]))
    helix_state = helix.state_minus if X[0, 5] < 0 else helix.state
    assert np.max(np.abs(X[0] - helix_state)) < 5e-9
    assert min(np.max(np.abs(X[1] - c)) for c in (core, R1R2(core))) < 1e-10
