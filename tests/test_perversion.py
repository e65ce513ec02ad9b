"""The perversion solver (issue 3): reference values, the two methods against each other, and
properties that an independent computation can check (first integrals, R1 reversibility, tails)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from tendril import (
    ConvergenceError,
    ParameterError,
    Rod,
    T_star,
    asymptotic_helix,
    first_integrals,
    rhs,
    solve_perversion,
)
from tendril import shooting as shooting_mod
from tendril.cli import main

ROD = Rod()


@pytest.fixture(scope="module")
def paper(perversion_ref):
    """The paper's perversion (mu = -0.1) by both methods."""
    return {m: solve_perversion(ROD, mu=perversion_ref["mu"], method=m) for m in ("shooting", "collocation")}


@pytest.fixture(scope="module")
def pairs():
    """Shooting and collocation at tensions from just above T* (real unstable rates) to T -> 0."""
    out = {}
    for kappa in (0.08, 0.5, 0.95):
        out[kappa] = (solve_perversion(ROD, kappa=kappa, method="shooting"),
                      solve_perversion(ROD, kappa=kappa, method="collocation"))
    return out


# -- reference values (independent computation, ../shared/reference/perversion.json) --------------


@pytest.mark.parametrize("method", ["shooting", "collocation"])
def test_reference_symmetry_point_and_helix(paper, perversion_ref, method):
    pv, ref, tol = paper[method], perversion_ref, perversion_ref["tolerance_abs"]
    assert pv.tension == pytest.approx(ref["tension"], abs=1e-12)
    X0 = pv.symmetry_point
    sp = ref["symmetry_point"]
    assert X0[3] == pytest.approx(sp["kappa1"], abs=tol)
    assert abs(X0[4]) == pytest.approx(sp["abs_kappa2"], abs=tol)
    assert math.hypot(X0[3], X0[4]) == pytest.approx(sp["curvature"], abs=tol)
    for i, key in ((0, "F1"), (1, "F2"), (2, "F3"), (5, "kappa3")):
        assert X0[i] == pytest.approx(sp[key], abs=tol)
    h = pv.helix
    for key, val in (("curvature", h.curvature), ("torsion", h.torsion), ("gamma", h.gamma),
                     ("sigma", h.rates[0]), ("nu", h.rates[1])):
        assert val == pytest.approx(ref["helix"][key], abs=tol)


@pytest.mark.parametrize("method", ["shooting", "collocation"])
def test_reference_profile_and_length_excess(paper, perversion_ref, method):
    pv, prof = paper[method], perversion_ref["profile"]
    # max |kappa3| and the curvature minimum (given to 7 digits and |s| to 2 decimals)
    s = np.linspace(-8, 8, 3201)
    j = int(np.argmax(np.abs(pv.twist_density(s))))
    mx = minimize_scalar(lambda u: -abs(float(pv.twist_density(u))), bounds=(s[j - 1], s[j + 1]),
                         method="bounded", options={"xatol": 1e-12})
    assert -mx.fun == pytest.approx(prof["max_abs_kappa3"], abs=5e-8)
    assert pv.max_twist_density == pytest.approx(-mx.fun, abs=1e-12)
    s = np.linspace(0, 6, 601)
    i = int(np.argmin(pv.curvature(s)))
    mn = minimize_scalar(lambda u: float(pv.curvature(u)), bounds=(s[i - 1], s[i + 1]), method="bounded",
                         options={"xatol": 1e-12})
    assert mn.fun == pytest.approx(prof["min_curvature"], abs=5e-8)
    assert mn.x == pytest.approx(prof["abs_s_at_min_curvature"], abs=5e-3)
    assert pv.length_excess == pytest.approx(perversion_ref["centerline"]["axial_length_excess_vs_helix"], abs=1e-8)


def test_width_matches_numerics_notes():
    """NUMERICS.md (independent computations): width ~11.4 near kappa = 0.22, 41.6 at 0.02, 75.8 at 0.98."""
    assert solve_perversion(ROD, kappa=0.22).width == pytest.approx(11.4, abs=0.05)
    assert solve_perversion(ROD, kappa=0.02).width == pytest.approx(41.6, abs=0.05)
    assert solve_perversion(ROD, kappa=0.98).width == pytest.approx(75.8, abs=0.1)


# -- two methods --------------------------------------------------------------------------------


def test_shooting_and_collocation_agree_everywhere(pairs, paper):
    assert asymptotic_helix(ROD, kappa=0.08).tension > T_star(ROD)  # one member above T*
    for sh, co in list(pairs.values()) + [(paper["shooting"], paper["collocation"])]:
        L = max(sh.s_core, co.s_core) + 20.0
        s = np.linspace(-L, L, 4001)  # core and linear tails
        assert np.max(np.abs(sh.evaluate(s) - co.evaluate(s))) <= 1e-8
        assert sh.width == pytest.approx(co.width, abs=1e-7)
        assert sh.length_excess == pytest.approx(co.length_excess, abs=1e-8)


def test_auto_picks_a_method_that_works_at_both_ends():
    low = solve_perversion(ROD, kappa=1e-5)          # K^2/Gamma - T = 1.2e-5: rates 0.0048 and 1.15
    assert low.diagnostics.method == "collocation"
    high = solve_perversion(ROD, tension=1e-3)       # T -> 0: sigma = 1e-3, width ~ 9300
    assert high.diagnostics.method == "shooting" and high.width > 9000
    for pv in (low, high):
        assert pv.diagnostics.first_integral_drift <= 1e-10
        assert pv.diagnostics.end_distance <= 1e-8
        assert pv.diagnostics.connection_residual <= 1e-10
        s = np.linspace(-pv.s_core, pv.s_core, 20001)
        assert np.max(np.abs(first_integrals(pv.evaluate(s), ROD) - pv.helix.invariants)) <= 1e-10
    with pytest.raises(ConvergenceError, match="collocation"):
        solve_perversion(ROD, kappa=0.01, method="shooting")


# -- properties checked independently -------------------------------------------------------------


def test_first_integrals_and_core_ends(pairs, paper):
    for pv in [p for pair in pairs.values() for p in pair] + list(paper.values()):
        d, h = pv.diagnostics, pv.helix
        assert d.first_integral_drift <= 1e-10 and d.end_distance <= 1e-8 and d.connection_residual <= 1e-10
        s = np.linspace(-pv.s_core - 10, pv.s_core + 10, 5001)
        assert np.max(np.abs(first_integrals(pv.evaluate(s), ROD) - h.invariants)) <= 1e-10
        assert np.max(np.abs(pv.evaluate(-pv.s_core) - h.state)) <= 1e-8
        assert np.max(np.abs(pv.evaluate(pv.s_core) - h.state_minus)) <= 1e-8
        assert np.max(np.abs(pv.evaluate(1e4) - h.state_minus)) <= 1e-12


@pytest.mark.parametrize("method", ["shooting", "collocation"])
def test_reversibility_against_independent_integration(paper, method):
    """X(s) for s > 0 is R1 X(-s); an independent DOP853 run from a node at s < 0 through the
    symmetry point must reproduce it (the forward direction amplifies errors only by e^(6 sigma))."""
    pv = paper[method]
    s_nodes, X_nodes = pv.nodes
    i = int(np.argmin(np.abs(s_nodes + 3.0)))
    s0 = s_nodes[i]
    sol = solve_ivp(lambda _, X: rhs(X, ROD), (s0, -s0), X_nodes[i], method="DOP853", rtol=1e-13, atol=1e-14,
                    dense_output=True)
    s = np.linspace(s0, -s0, 241)
    assert np.max(np.abs(sol.sol(s).T - pv.evaluate(s))) <= 1e-8
    X = pv.evaluate(s)
    assert np.allclose(pv.evaluate(-s) * np.array([-1, -1, 1, 1, 1, -1]), X, atol=1e-12, rtol=0)
    # total twist over the whole line: zero, and the independent run gives the same core integral
    assert abs(pv.total_twist) <= 1e-10
    core = np.trapezoid(sol.sol(np.linspace(s0, -s0, 20001))[5], dx=-2 * s0 / 20000)
    assert abs(core) <= 1e-8  # kappa3 is odd about the symmetry point


def test_tail_decay_rate_is_the_eigenvalue_real_part(paper):
    for pv in (paper["shooting"], paper["collocation"], solve_perversion(ROD, kappa=0.05)):
        h = pv.helix
        s_nodes, _ = pv.nodes
        if h.spectrum == "complex":  # sample |X - X+| once per half period of the spiral
            s = -pv.s_core + np.arange(0, 40) * math.pi / h.rates[1]
        else:
            s = np.linspace(-pv.s_core, 0, 400)
        d = np.linalg.norm(pv.evaluate(s) - h.state, axis=1)
        keep = d < 1e-5 * np.linalg.norm(h.state - h.state_minus)
        slope = np.polyfit(s[keep], np.log(d[keep]), 1)[0]
        assert slope == pytest.approx(h.rates[0], rel=2e-3)


def test_result_does_not_depend_on_the_start_distance(paper, monkeypatch):
    monkeypatch.setattr(shooting_mod, "START_DISTANCE", 1e-6)
    far = solve_perversion(ROD, mu=-0.1, method="shooting")
    assert far.diagnostics.end_distance == pytest.approx(1e-6, rel=0.5)
    assert np.max(np.abs(far.symmetry_point - paper["shooting"].symmetry_point)) <= 1e-11


def test_evaluate_shapes_and_any_s(paper):
    pv = paper["shooting"]
    assert pv.evaluate(0.3).shape == (6,)
    assert pv.evaluate(np.linspace(-1, 1, 7)).shape == (7, 6)
    assert pv.evaluate(np.zeros((2, 3))).shape == (2, 3, 6)
    assert pv.curvature(np.array([0.0, 1.0])).shape == (2,)
    assert np.allclose(pv.evaluate(-1e5), pv.helix.state, atol=1e-15)
    assert float(pv.twist_density(0.0)) == pytest.approx(0.0, abs=1e-12)
    json.dumps(pv.to_dict())  # JSON-ready (NaN given as null)


# -- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs,name", [
    ({"tension": 0.0}, "tension"), ({"tension": -1.0}, "tension"), ({"tension": 4 / 3}, "tension"),
    ({"tension": 2.0}, "tension"), ({"tension": math.nan}, "tension"), ({"mu": 0.1}, "mu"),
    ({"kappa": 1.0}, "kappa"), ({"tension": 1.0, "method": "newton"}, "method"),
    ({"tension": 1.0, "tol": 0.0}, "tol"), ({"tension": 1.0, "tol": 1e-2}, "tol"),
])
def test_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        solve_perversion(ROD, **kwargs)


def test_gamma_outside_perversion_regime():
    with pytest.raises(ParameterError, match="Gamma"):
        solve_perversion(Rod(Gamma=4 / 3), tension=0.5)
    with pytest.raises(ParameterError, match="Gamma"):
        solve_perversion(Rod(Gamma=2.0), tension=0.2)


# -- CLI ----------------------------------------------------------------------------------------


def test_cli_perversion_writes_files(tmp_path, capsys, perversion_ref):
    rc = main(["perversion", "--out", str(tmp_path), "--json", "--ds", "0.1"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["summary"]["kappa1_0"] == pytest.approx(perversion_ref["symmetry_point"]["kappa1"], abs=1e-8)
    doc = json.loads((tmp_path / "perversion.json").read_text())
    assert doc["tendril_version"] and doc["diagnostics"]["method"] == "shooting"
    orbit = np.loadtxt(tmp_path / "perversion_orbit.csv", delimiter=",", skiprows=1)
    assert orbit.shape[1] == 8 and np.allclose(orbit[:, 7], np.hypot(orbit[:, 4], orbit[:, 5]))
    assert (tmp_path / "perversion_centerline.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries left


@pytest.mark.parametrize("argv,name", [(["perversion", "--tension", "1.5"], "tension"),
                                       (["perversion", "--Gamma", "1.4"], "Gamma"),
                                       (["perversion", "--tol", "1"], "tol")])
def test_cli_bad_input(capsys, argv, name):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err


@pytest.mark.slow
def test_works_without_numba(perversion_ref):
    """The kernels run as plain Python when numba is missing (slow but exact)."""
    code = ("import tendril._kernels as kn; kn.HAVE_NUMBA = False\n"
            "import sys, tendril as t\n"
            "p = t.solve_perversion(t.Rod(), mu=-0.1, method='shooting')\n"
            "assert 'numba' not in sys.modules\n"
            "print(repr(float(p.symmetry_point[3])))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=True)
    assert float(out.stdout) == pytest.approx(perversion_ref["symmetry_point"]["kappa1"], abs=1e-8)


def test_self_intersection_reported_beyond_the_numerics_threshold():
    # NUMERICS.md: the centerline passes through itself once kappa > 0.954967 (T < 0.187932),
    # in the mirror plane z = 0 through x(0)
    rod = Rod()
    assert solve_perversion(rod, kappa=0.953).self_intersection is None
    si = solve_perversion(rod, kappa=0.957).self_intersection
    assert si is not None and si.s1 == pytest.approx(-si.s2, rel=1e-6)
    assert abs(si.point[2]) < 1e-6


@settings(max_examples=12, deadline=None)
@given(st.floats(0.3, 1.33), st.floats(0.3, 3.0), st.floats(0.05, 0.95))
def test_random_rods_both_methods_agree_and_certify(Gamma, Lambda, frac):
    # property test over the valid parameters, below T* where both methods apply: shooting and
    # collocation give the same certified orbit (above T* shooting refuses by design; tested above)
    from tendril.helices import kappa_of_tension

    rod = Rod(K=1.0, Lambda=Lambda, Gamma=Gamma)
    k_star = kappa_of_tension(rod, T_star(rod))
    kappa = k_star + frac * (0.95 - k_star)
    a = solve_perversion(rod, kappa=kappa, method="shooting")
    b = solve_perversion(rod, kappa=kappa, method="collocation")
    s = np.linspace(-3 * a.width, 3 * a.width, 301)
    assert np.abs(a.evaluate(s) - b.evaluate(s)).max() < 1e-8
    for pv in (a, b):
        assert pv.helix.spectrum == "complex"
        assert pv.diagnostics.first_integral_drift <= 1e-10 and pv.diagnostics.end_distance <= 1e-8
        X0 = pv.symmetry_point
        assert abs(X0[0]) < 1e-9 and abs(X0[1]) < 1e-9 and abs(X0[5]) < 1e-9 and X0[2] > 0


def test_axial_advance_is_the_integral_of_F3():
    """The self-intersection flag integrates the axial advance z(s) = int F3/T exactly from the
    member's interpolants (tail in closed form); independent trapezoids on a fine grid, past the
    core into the linear tail, must agree to their O(ds^2) error."""
    pv = solve_perversion(Rod(), kappa=0.08)
    S = pv.core_half_length + 2 * pv.turn_length
    s = np.linspace(0.0, S, 20001)
    F3 = pv.evaluate(s)[:, 2] / pv.helix.tension
    z = np.concatenate([[0.0], np.cumsum(0.5 * (F3[1:] + F3[:-1]) * np.diff(s))])
    np.testing.assert_allclose(pv._axial_advance(s), z, rtol=0, atol=1e-6)


class _Plain:
    """A perversion seen through evaluate() only: core_self_intersects then integrates z by its own
    trapezoids instead of the orbit's exact advance."""

    def __init__(self, pv):
        self.pv, self.core_half_length, self.turn_length = pv, pv.core_half_length, pv.turn_length

    def evaluate(self, s):
        return self.pv.evaluate(s)


@pytest.mark.parametrize("kappa", [0.08, 0.5, 0.9, 0.95, 0.957, 0.97, 0.98])
def test_the_self_intersection_flag_agrees_with_trapezoids_of_F3(kappa):
    """The flag from the exact axial advance of the interpolants (one compiled pass over the core)
    against the trapezoid rule of core_self_intersects on the same grid, where the trapezoids'
    least z (error O(ds^2) ~ 1e-4 here) is clearly away from 0; the threshold kappa = 0.954967 of
    NUMERICS.md separates the two answers."""
    from tendril.geometry.thickness import core_self_intersects

    pv = solve_perversion(Rod(), kappa=kappa)
    S = pv.core_half_length + 2 * pv.turn_length
    s = np.linspace(0.0, S, max(32, math.ceil(S / 0.05)) + 1)
    F3 = pv.evaluate(s)[:, 2]
    z = np.concatenate([[0.0], np.cumsum(0.5 * (F3[1:] + F3[:-1]) * np.diff(s))])[2:] / pv.helix.tension
    assert abs(z.min()) > 1e-3, z.min()  # the trapezoids' answer is not in doubt
    assert pv._self_intersecting == core_self_intersects(_Plain(pv)) == (kappa > 0.954967)
