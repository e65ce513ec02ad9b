"""The family on the continuation layer: reproduced to 1e-10 against the natural-parameter loop it
replaced (written out here as the reference, verbatim from tendril 0.1.0's ``family.continue_family``),
and per-member status with ``throw=False``."""

import numpy as np
import pytest

from tendril import ConvergenceError, Rod, Status, perversion_family
from tendril.helices import asymptotic_helix, tension_of_kappa
from tendril.orbits import perversion as pmod

ROD = Rod()
CHAIN = 6


def _reference_loop(values, member_of, tol):
    """tendril 0.1.0's private loop: start nearest 0.3 K, sweep up then down, six neighbours, halving."""
    v_in = np.asarray(values, dtype=float)
    order = np.argsort(v_in, kind="stable")
    v = v_in[order]
    specs = [member_of(float(x)) for x in v]
    start = int(np.argmin([abs(h.curvature - 0.3 * r.K) for r, h in specs]))
    out = [None] * len(v)

    def halving(rod, helix, value, chain, depth=6):
        try:
            return pmod.continue_perversion(rod, helix, chain, parameter=value, tol=tol)
        except ConvergenceError:
            if not chain or depth == 0:
                raise
        mid_v = 0.5 * (chain[-1][0] + value)
        mid = halving(*member_of(mid_v), mid_v, chain, depth - 1)
        return halving(rod, helix, value, (chain + [(mid_v, mid)])[-CHAIN:], depth - 1)

    for sweep in (range(start, len(v)), range(start - 1, -1, -1)):
        chain = [(v[j], out[j]) for j in range(min(start + CHAIN - 1, len(v) - 1), start - 1, -1)] \
            if sweep.step < 0 else []
        for j in sweep:
            rod, helix = specs[j]
            if chain and v[j] == chain[-1][0]:
                out[j] = chain[-1][1]
            else:
                out[j] = halving(rod, helix, float(v[j]), chain)
                chain = (chain + [(float(v[j]), out[j])])[-CHAIN:]
    result = [None] * len(v)
    for k, i in enumerate(order):
        result[int(i)] = out[k]
    return result


def test_family_matches_the_loop_it_replaced():
    tol = 1e-10
    T = [tension_of_kappa(ROD, k) for k in np.linspace(0.05, 0.95, 24)]
    fam = perversion_family(ROD, T, tol=tol)
    ref = _reference_loop(T, lambda t: (ROD, asymptotic_helix(ROD, t)), tol)
    assert fam.ok and all(s is Status.SUCCESS for s in fam.status)
    for i, pv in enumerate(ref):
        X0 = pv.symmetry_point
        assert fam.table["kappa1_0"][i] == pytest.approx(X0[3], abs=tol)
        assert fam.table["kappa2_0"][i] == pytest.approx(X0[4], abs=tol)
        assert fam.table["width"][i] == pytest.approx(pv.width, abs=1e3 * tol)
        np.testing.assert_allclose(fam[i].evaluate([-3.0, -0.5, 0.0, 2.0]), pv.evaluate([-3.0, -0.5, 0.0, 2.0]),
                                   rtol=0, atol=tol)


def test_throw_false_records_a_failed_member(monkeypatch):
    T = [tension_of_kappa(ROD, k) for k in (0.25, 0.3, 0.35)]
    bad = T[2]
    real = pmod.continue_perversion

    def failing(rod, helix, previous, **kw):
        if helix.tension == bad:
            raise ConvergenceError("injected failure", Status.MAX_ITERATIONS)
        return real(rod, helix, previous, **kw)

    monkeypatch.setattr("tendril.orbits.family.continue_perversion", failing)
    with pytest.raises(ConvergenceError, match="injected"):
        perversion_family(ROD, T)
    fam = perversion_family(ROD, T, throw=False)
    assert fam.status == (Status.SUCCESS, Status.SUCCESS, Status.MAX_ITERATIONS)
    assert "injected" in fam.reasons[2] and not fam.ok
    assert np.isnan(fam.table["width"][2]) and np.isfinite(fam.table["width"][:2]).all()
    with pytest.raises(ConvergenceError, match="member 2"):
        fam[2]
    assert fam.to_dict()["table"]["width"][2] is None
    with pytest.raises(ValueError):
        fam.table["width"][0] = 0.0
