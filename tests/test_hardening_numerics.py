"""Issue 11, numerical hardening: every check reproduces an audit finding and compares with a source
independent of the code under test (a scaling law, a closed form, NumPy/SciPy eigenvalues or matrix
exponentials, a finer mesh or the other method, an independent integrator)."""

import gc
import math
import time
import tracemalloc

import numpy as np
import pytest
import scipy.linalg as sla

import tendril.numerics.collocation as colloc_mod
import tendril.numerics.shooting as shooting_mod
from tendril import (
    ConvergenceError,
    ParameterError,
    Rod,
    T_star,
    approximate_perversion,
    asymptotic_helix,
    find_connections,
    jacobian,
    perversion_family,
    solve_perversion,
)
from tendril.family import MAX_DENSE, continue_family
from tendril.helices.equilibria import spectrum_ranges, spectrum_transitions
from tendril.normal_forms.reduction import normal_form_coefficients
from tendril.numerics import kernels as kn
from tendril.numerics.collocation import solve_half_orbit
from tendril.numerics.shooting import fixed_point_subspaces, make_chart

ROD = Rod()
SCALE = np.array([2, 2, 2, 1, 1, 1])  # F ~ K^2, kappa ~ K (ERRATA 2)


def _spectrum_by_numpy(rod, helix):
    """Class of the four nonzero eigenvalues of the Jacobian of (26)-(31) at X+ by LAPACK's eig."""
    ev = np.linalg.eigvals(jacobian(helix.state, rod))
    ev = ev[np.argsort(np.abs(ev))][2:]  # drop the double zero
    re, im = np.abs(ev.real), np.abs(ev.imag)
    scale = np.max(np.abs(ev))
    if np.all(im <= 1e-7 * scale):
        return "real"
    if np.all(re <= 1e-7 * scale):
        return "imaginary"
    return "complex"


# -- 4: family memory -----------------------------------------------------------------------------


def _family_memory(n):
    perversion_family(ROD, n=8)  # compile and warm up outside the measurement
    gc.collect()
    tracemalloc.start()
    try:
        fam = perversion_family(ROD, n=n)
        gc.collect()
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return fam, current, peak


def test_family_members_are_compact():
    """Before: ~16 kB kept and ~130 kB at the peak per member (13 GB at n = 100000).  Now the kept
    family (table, status and the recipe of each member) and the peak's growth per member are a few
    hundred bytes and a few kB."""
    fam_a, cur_a, peak_a = _family_memory(150)
    fam_b, cur_b, peak_b = _family_memory(450)
    assert cur_b / 450 < 2_000
    assert (peak_b - peak_a) / 300 < 10_000
    assert fam_b.ok and fam_a.ok


def test_compact_members_rebuild_exactly_and_dense_is_capped():
    T = [0.3, 0.7, 1.1, 1.25]  # 1.25 > T*: a collocation member
    dense = perversion_family(Rod(K=3.0), [3 * 3 * t for t in T], dense=True)
    compact = perversion_family(Rod(K=3.0), [3 * 3 * t for t in T])
    s = np.linspace(-15, 15, 201)
    for i in range(len(T)):
        assert np.array_equal(dense[i].evaluate(s), compact[i].evaluate(s))
        assert compact[i].width == dense[i].width
    with pytest.raises(ParameterError, match=f"at most {MAX_DENSE}"):
        perversion_family(ROD, n=MAX_DENSE + 1, dense=True)


# -- 5: scale invariance in K ---------------------------------------------------------------------


def test_random_rods_scale_with_K():
    """ERRATA 2: the rod with curvature K at tension K^2 T is the K = 1 rod at T, with s -> s/K,
    F -> K^2 F, kappa -> K kappa; so kappa1(0)/K, width K, length excess K, max kappa3 / K and the
    whole orbit agree with the K = 1 solve to far below tol, for K from 1e-6 to 1e6."""
    rng = np.random.default_rng(11)
    tol = 1e-10
    for _ in range(6):
        K = 10 ** rng.uniform(-6, 6)
        L, G, frac = 10 ** rng.uniform(-0.5, 0.5), rng.uniform(0.4, 1.2), rng.uniform(0.1, 0.9)
        unit = solve_perversion(Rod(1.0, L, G), frac / G)
        pv = solve_perversion(Rod(K, L, G), frac * K * K / G)
        assert pv.tension == pytest.approx(K * K * unit.tension, rel=1e-14)
        assert abs(pv.symmetry_point[3] / K - unit.symmetry_point[3]) <= 0.1 * tol
        assert abs(pv.width * K - unit.width) <= 0.1 * tol * unit.width
        assert abs(pv.length_excess * K - unit.length_excess) <= 0.1 * tol
        assert abs(pv.max_twist_density / K - unit.max_twist_density) <= 0.1 * tol
        s = np.linspace(-unit.s_core - 5, unit.s_core + 5, 301)
        X = pv.evaluate(s / K) / K**SCALE
        assert np.max(np.abs(X - unit.evaluate(s))) <= 0.1 * tol


def test_tiny_K_is_as_fast_as_K_one():
    # before: K = 1e-8 failed after 268 s
    t0 = time.perf_counter()
    pv = solve_perversion(Rod(K=1e-8), mu=-1e-9)
    assert time.perf_counter() - t0 < 10
    unit = solve_perversion(ROD, mu=-0.1)
    assert pv.symmetry_point[3] * 1e8 == pytest.approx(unit.symmetry_point[3], abs=1e-11)


def test_width_is_the_scale_free_state_distance():
    """The width by brute force from evaluate(): the outermost s where the distance from the
    helix, in (F/K^2, kappa/K), exceeds 1 % of |X+ - X-| in the same units (for K = 1 the scaled
    state: the default values do not change)."""
    for K in (1.0, 4.0):
        pv = solve_perversion(Rod(K=K), K * K * 0.5)
        h = pv.helix
        D = K**SCALE
        thr = 0.01 * np.linalg.norm((h.state - h.state_minus) / D)

        def excess(u, pv=pv, X=h.state, D=D, thr=thr):
            return np.linalg.norm((pv.evaluate(u) - X) / D, axis=-1) - thr

        s = np.linspace(-pv.s_core, 0, 40001)
        e = excess(s)
        i = int(np.argmax(e > 0))
        lo, hi = s[i - 1], s[i]
        for _ in range(60):
            m = 0.5 * (lo + hi)
            lo, hi = (m, hi) if excess(np.array([m]))[0] < 0 else (lo, m)
        assert pv.width == pytest.approx(-2 * lo, rel=1e-9)
    assert solve_perversion(Rod(K=4.0), 8.0).width * 4 == pytest.approx(solve_perversion(ROD, 0.5).width, rel=1e-11)


def test_family_scales_with_K():
    K = 7.3
    a = perversion_family(ROD, n=12)
    b = perversion_family(Rod(K=K), n=12)
    assert np.allclose(b.table["T"] / K**2, a.table["T"], rtol=1e-13)
    assert np.allclose(b.table["width"] * K, a.table["width"], rtol=1e-9)
    assert np.allclose(b.table["kappa1_0"] / K, a.table["kappa1_0"], atol=1e-11)
    assert np.allclose(b.table["drift"], a.table["drift"], atol=1e-13)  # diagnostics are scale-free


# -- 6: thin ribbons ------------------------------------------------------------------------------


@pytest.mark.parametrize("rod", [Rod(Lambda=0.002), Rod(Lambda=1e-3), Rod(1, 0.01, 1.3), ROD, Rod(Lambda=20)])
def test_spectrum_transitions_against_numpy_eigenvalues(rod):
    """Before: T_star(Rod(Lambda=0.002)) said 'no real-spectrum range exists'.  Every transition
    separates the classes that LAPACK's eigenvalues of the Jacobian give just above and below it,
    and between transitions the class is constant (a scan of 400 curvatures)."""
    tr = spectrum_transitions(rod)
    assert len(tr) in (1, 3)
    assert T_star(rod) == tr[0].tension and tr[0].above == "real" and tr[0].below == "complex"
    for t in tr:
        for T, cls in ((t.tension * (1 + 1e-7), t.above), (t.tension * (1 - 1e-7), t.below)):
            h = asymptotic_helix(rod, T)
            assert h.spectrum == cls == _spectrum_by_numpy(rod, h)
    for r in spectrum_ranges(rod):
        for k in np.linspace(r.curvature[0], r.curvature[1], 402)[1:-1]:
            if min(k - r.curvature[0], r.curvature[1] - k) > 1e-6 * rod.K:
                assert _spectrum_by_numpy(rod, asymptotic_helix(rod, kappa=k)) == r.spectrum


def test_thin_ribbon_perversions_solve_in_every_range():
    """Before: solve_perversion(Rod(Lambda=1e-3)) failed through T_star.  In the complex ranges the
    two methods agree; in the middle real range (shooting does not resolve it) collocation agrees with
    itself on a twice finer mesh; both ends sit on Fix(R1) with F3 = +T (ERRATA 31)."""
    rod = Rod(Lambda=1e-3)
    for T in (0.0667, 1.2, 1.32):  # complex
        a, b = solve_perversion(rod, T, method="shooting"), solve_perversion(rod, T, method="collocation")
        s = np.linspace(-a.s_core, a.s_core, 301)
        assert np.max(np.abs(a.evaluate(s) - b.evaluate(s))) < 1e-8
    pv = solve_perversion(rod, 0.667)
    assert pv.helix.spectrum == "real" and pv.diagnostics.method == "collocation"
    s = np.linspace(pv._s[0], 0.0, 2 * (len(pv._s) - 1) + 1)
    ref = solve_half_orbit(rod, pv._sub, s, lambda u: pv._half(np.minimum(u, 0.0)), tol=1e-13)
    assert np.max(np.abs(ref.Y[::2] - pv._Y)) <= 1e-10
    X0 = pv.symmetry_point
    assert max(abs(X0[0]), abs(X0[1]), abs(X0[5])) < 1e-10 and X0[2] == pytest.approx(0.667, abs=1e-10)


@pytest.mark.parametrize("Lambda", [1e-12, 1e-6, 1e6, 1e12])
def test_every_valid_lambda_gives_a_result_or_a_named_error(Lambda):
    """The helices and their spectrum exist for every Lambda of the valid range; a perversion is found
    or the failure is a ConvergenceError saying what failed (1e-12 only at the helix level: its
    failure takes minutes, issue 10)."""
    rod = Rod(Lambda=Lambda)
    T = 0.9 * rod.critical_tension
    h = asymptotic_helix(rod, T)
    assert h.spectrum == _spectrum_by_numpy(rod, h) and T_star(rod) > 0
    if Lambda == 1e-12:
        return
    try:
        pv = solve_perversion(rod, T)
    except ConvergenceError as e:
        assert "no perversion at T" in str(e)
    else:
        assert pv.diagnostics.first_integral_drift <= 1e-10


# -- 7: no unnamed exceptions on valid rods ----------------------------------------------------------


def test_audit_rod_solves_and_both_methods_agree():
    # before: ZeroDivisionError in the manifold start
    rod = Rod(0.2, 0.05, 1.0)
    a = solve_perversion(rod, 0.005)
    b = solve_perversion(rod, 0.005, method="collocation")
    s = np.linspace(-a.s_core, a.s_core, 301)
    assert np.max(np.abs((a.evaluate(s) - b.evaluate(s)) / 0.2**SCALE)) < 1e-8


@pytest.mark.parametrize("kwargs,name", [
    ({"K": 1e300}, "K"), ({"K": 1e-300}, "K"), ({"Lambda": 1e300}, "Lambda"), ({"Lambda": 1e-300}, "Lambda"),
    ({"Gamma": 1e-300}, "Gamma"), ({"tau0": 1e300}, "tau0"),
])
def test_extreme_parameters_are_rejected_with_the_range(kwargs, name):
    with pytest.raises(ParameterError, match=rf"{name} = .* valid range: \["):
        Rod(**kwargs)


def test_random_rods_raise_only_named_errors():
    rng = np.random.default_rng(7)
    for _ in range(5):
        rod = Rod(10 ** rng.uniform(-3, 3), 10 ** rng.uniform(-2, 2), rng.uniform(0.05, 1.3))
        T = rng.uniform(0.01, 0.99) * rod.critical_tension
        for method in ("shooting", "collocation", "auto"):
            try:
                solve_perversion(rod, T, method=method)
            except (ParameterError, ConvergenceError):
                pass


def test_numerical_exception_in_a_shot_is_a_failed_shot(monkeypatch):
    h = asymptotic_helix(ROD, mu=-0.1)
    sub = fixed_point_subspaces(ROD, h)
    chart = make_chart(sub)

    def boom(*args):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(shooting_mod.kn, "shoot", boom)
    sh = shooting_mod.shoot(ROD, sub, chart, 1.0, rtol=1e-10)
    assert not sh.ok and "ZeroDivisionError" in sh.reason
    with pytest.raises(ConvergenceError, match="ZeroDivisionError"):
        shooting_mod.solve_label(ROD, sub, chart, 1.0, rtol=1e-10, tol=1e-10)


def test_numerical_exception_in_a_newton_step_is_a_failed_step(monkeypatch):
    pv = solve_perversion(ROD, mu=-0.1)

    def boom(*args):
        raise FloatingPointError("overflow")

    monkeypatch.setattr(colloc_mod.kn, "bvp_banded_solve", boom)
    with pytest.raises(ConvergenceError, match="FloatingPointError in Newton step 1"):
        solve_half_orbit(ROD, pv._sub, pv.nodes[0], lambda u: pv.deviation(u), tol=1e-10)


# -- 8: knobs are validated -------------------------------------------------------------------------


@pytest.mark.parametrize("call,name", [
    (lambda: perversion_family(ROD, n=5, tol=1.0), "tol"),
    (lambda: perversion_family(ROD, n=5, tol=1e-14), "tol"),
    (lambda: perversion_family(ROD, [0.5, math.nan]), "tensions"),
    (lambda: perversion_family(ROD, n=5, dense="yes"), "dense"),
    (lambda: perversion_family(ROD, parameter="Gamma", values=[], tension=0.5), "values"),
    (lambda: continue_family(np.array([0.5]), lambda T: (ROD, asymptotic_helix(ROD, T)), tol=0.1), "tol"),
    (lambda: continue_family(np.array([0.5]), "member"), "member_of"),
    (lambda: solve_perversion(ROD, 0.5, tol=1e-3), "tol"),
    (lambda: find_connections(ROD, 0.5, n_labels=100.5), "n_labels"),
    (lambda: find_connections(ROD, 0.5, s_limit=1e9), "s_limit"),
])
def test_numeric_knobs_have_ranges(call, name):
    with pytest.raises(ParameterError, match=name):
        call()


# -- 11: fail fast near K^2/Gamma; true messages ---------------------------------------------------


def test_next_to_the_critical_tension_fails_fast_with_the_reason():
    # before: failed after 71 s
    T = (1 - 1e-9) * ROD.critical_tension
    t0 = time.perf_counter()
    with pytest.raises(ConvergenceError, match="approximate_perversion"):
        solve_perversion(ROD, T)
    assert time.perf_counter() - t0 < 5
    # where it is reached, the orbit agrees with the normal form of sections 4-6 (error O(mu))
    T = (1 - 1e-6) * ROD.critical_tension
    ex, nf = solve_perversion(ROD, T), approximate_perversion(ROD, T)
    assert ex.symmetry_point[3] == pytest.approx(nf.evaluate(0.0)[3], rel=1e-4)


def test_self_intersection_of_a_very_long_orbit_says_what_failed():
    """Before: a ParameterError about an 's' the user never gave (the frame integration's cap on
    the search window).  A perversion with a core of ~1e6 (K = 1e-5, solved at K = 1) shows it."""
    pv = solve_perversion(Rod(K=1e-5), 0.5e-10)
    with pytest.raises(ConvergenceError, match="self-intersection search was not done"):
        _ = pv.self_intersection


# -- 12: NaN arguments ---------------------------------------------------------------------------


def test_nan_arguments_are_parameter_errors():
    pv = solve_perversion(ROD, mu=-0.1)
    c = find_connections(ROD, kappa=0.41, max_crossings=1)[0]
    for f in (pv.deviation, c.deviation):
        with pytest.raises(ParameterError, match="not finite"):
            f(math.nan)
        with pytest.raises(ParameterError, match="not finite"):
            f([-1.0, -math.inf])
    nf = normal_form_coefficients(ROD)
    for g in (nf.psi, lambda m: nf.psi6(m, 0.0), lambda m: nf.psi6(-0.1, m), nf.psi_tilde):
        with pytest.raises(ParameterError, match="not finite"):
            g(math.nan)


# -- 13: second audit ------------------------------------------------------------------------------


@pytest.mark.parametrize("A", [[[0.56115615, 8.08743149], [-0.23187945, 0.40139362]],  # the audit's rod
                               [[0.1, 1000.0], [0.0, 0.2]], [[0.3, 50.0], [-0.01, 0.35]]])
def test_flow_to_radius_against_scipy_expm(A):
    """|L^T exp(A t) xi| = r for strongly non-normal A (plain Newton overshot into overflow and a
    ZeroDivisionError), checked with SciPy's matrix exponential."""
    A = np.array(A)
    M = sla.solve_continuous_lyapunov(A.T, 2 * np.eye(2))  # A^T M + M A = 2 I
    LT = np.linalg.cholesky(M).T
    r = 1e-9
    for ang in np.linspace(0, 2 * math.pi, 181):
        xi = np.linalg.solve(LT, [math.cos(ang), math.sin(ang)])
        t0 = math.log(r / np.linalg.norm(xi)) / (0.5 * np.trace(A))
        t, x0, x1 = kn.flow_to_radius(A, LT, xi, r, t0)
        x = sla.expm(A * t) @ xi
        assert np.linalg.norm(LT @ x) == pytest.approx(r, rel=1e-10)
        assert np.allclose([x0, x1], x, rtol=1e-9, atol=1e-9 * np.linalg.norm(x))


def test_strongly_non_normal_rod_solves_and_its_family_too():
    rod = Rod(1, 1, 0.08)
    a = solve_perversion(rod, kappa=0.9553846153846154)
    b = solve_perversion(rod, kappa=0.9553846153846154, method="collocation")
    s = np.linspace(-a.s_core, a.s_core, 301)
    assert np.max(np.abs(a.evaluate(s) - b.evaluate(s))) < 1e-8
    fam = perversion_family(rod, n=40)
    assert fam.ok and np.max(fam.table["drift"]) <= 1e-10


def test_imaginary_spectrum_class_and_no_perversion_there():
    rod = Rod(1, 0.01, 1.3)
    h = asymptotic_helix(rod, 0.7)  # before: ValueError: math domain error
    assert h.spectrum == "imaginary" == _spectrum_by_numpy(rod, h)
    ev = np.sort(np.abs(np.linalg.eigvals(jacobian(h.state, rod)).imag))[2:]
    assert np.allclose(sorted(np.abs(h.eigenvalues.imag))[2:], ev, rtol=1e-9)
    assert h.rates == pytest.approx((1.3087, 2.4007), abs=1e-4)
    with pytest.raises(ParameterError, match="purely imaginary") as e:
        solve_perversion(rod, 0.7)
    assert "0.5901240119" in str(e.value) and "0.76214515" in str(e.value)
    for T in (0.59, 0.763):  # just inside the ranges the message gives: an unstable manifold, by LAPACK
        assert _spectrum_by_numpy(rod, asymptotic_helix(rod, T)) == "complex"


def test_collocation_error_estimate_has_a_margin():
    """Lambda = 20, kappa = 0.05: before, certified with kappa1(0) off by 1.06e-10 > tol.  The
    reference is the same problem on an 8 times finer mesh."""
    pv = solve_perversion(Rod(1, 20, 0.75), kappa=0.05)
    assert pv.diagnostics.method == "collocation" and pv.diagnostics.error_estimate <= 0.25e-10
    s = np.linspace(pv._s[0], 0.0, 8 * (len(pv._s) - 1) + 1)
    ref = solve_half_orbit(pv._urod, pv._sub, s, lambda u: pv._half(np.minimum(u, 0.0)), tol=1e-13)
    assert np.max(np.abs(ref.Y[::8] - pv._Y)) <= 1e-10


def test_suprema_above_T_star_are_the_asymptotic_values():
    """Above T* kappa3 and the curvature rise monotonically to tau and kappa along the tail: the
    suprema are the closed forms tau = sqrt(kappa (K - kappa)/Gamma) (50) and kappa, not the core
    ends (before: 4e-10 to 7e-10 below them)."""
    for tol in (1e-10, 1e-8):
        pv = solve_perversion(ROD, kappa=0.05, tol=tol)
        tau = math.sqrt(0.05 * 0.95 / 0.75)
        assert pv.max_twist_density == pytest.approx(tau, rel=1e-14)
        assert pv.max_curvature == pytest.approx(0.05, rel=1e-14)
        s = np.linspace(-pv.s_core - 100, pv.s_core + 100, 20001)
        assert np.max(pv.twist_density(s)) <= tau * (1 + 1e-14)
    pv = solve_perversion(ROD, kappa=0.5)  # below T*: the overshoot, against SciPy's bounded search
    from scipy.optimize import minimize_scalar

    s = np.linspace(-pv.s_core, 0, 20001)
    i = int(np.argmax(pv.twist_density(s)))
    r = minimize_scalar(lambda u: -float(pv.twist_density(u)), bounds=(s[i - 1], s[i + 1]), method="bounded",
                        options={"xatol": 1e-12})
    assert pv.max_twist_density == pytest.approx(-r.fun, abs=1e-12)


@pytest.mark.parametrize("rod,T", [(Rod(2, 0.5, 0.75), 5.1844146036), (Rod(1, 2, 1.1), 0.875709260976)])
def test_tol_1e13_above_T_star(rod, T):
    """Before: failed (the shooting anchor's F2 floor and Newton corrections below rounding).  The
    reference is the collocation on a twice finer mesh."""
    pv = solve_perversion(rod, T, tol=1e-13)
    assert pv.helix.spectrum == "real"
    s = np.linspace(pv._s[0], 0.0, 2 * (len(pv._s) - 1) + 1)
    ref = solve_half_orbit(pv._urod, pv._sub, s, lambda u: pv._half(np.minimum(u, 0.0)), tol=1e-13)
    assert np.max(np.abs(ref.Y[::2] - pv._Y)) <= 1e-13


def test_contact_extremes_found_by_the_fuzz_sweep():
    """helices.contact: (tau/kappa)^2 overflowed for kappa < 1e-154, a text kappa gave ValueError and
    D = 1e308 a ZeroDivisionError.  The optimal helix has pitch/radius 2.512047247 for every D
    (Maritan et al., ERRATA 16); a nearly straight coil has no next-turn contact (infinite distance)."""
    from tendril.helices import contact

    assert contact.turn_contact_distance(1e-200, 0.1) == math.inf
    assert contact.is_admissible(1e-200, 0.1, 0.5) is True
    with pytest.raises(ParameterError, match="kappa"):
        contact.is_admissible("", 0.1, 0.5)
    for D in (1.0, 1e308):
        assert contact.optimal_helix(D).pitch_over_radius == pytest.approx(2.512047247, abs=1e-9)


def test_one_step_coarse_solve_of_a_half_perversion_is_the_converged_one():
    """The second-mesh solve of the error estimate stops after one Newton step when the quadratic
    bound from the fine mesh's observed constant allows it (collocation.solve_coarse): its solution
    agrees with the coarse solve iterated to the plain stopping rule, on a half perversion above T*."""
    from tendril.numerics.bc import HeteroclinicHalfOrbit
    from tendril.numerics.collocation import coarse_guess, solve_coarse, solve_collocation
    from tendril.numerics.system import KirchhoffSystem

    pv = solve_perversion(ROD, 1.3)
    assert pv.diagnostics.method == "collocation"
    system, bc = KirchhoffSystem(pv._urod, pv._sub.Xs), HeteroclinicHalfOrbit(pv._urod, pv._sub)
    mesh = np.linspace(pv._s[0], 0.0, 2 * (pv._s.size // 2) + 1)  # even: every other point ends at 0 too
    fine = solve_collocation(system, bc, mesh, lambda u: 1.001 * pv._half(np.minimum(u, 0.0)), tol=1e-10)
    assert fine.iterations >= 3 and math.isfinite(fine.newton_constant)
    quick = solve_coarse(system, bc, fine, tol=1e-10)
    full = solve_collocation(system, bc, fine.s[::2], coarse_guess(system, fine.s, np.asarray(fine.Y)), tol=1e-10)
    assert quick.iterations == 1 < full.iterations
    assert np.max(np.abs(quick.Y - full.Y)) <= 1e-13
