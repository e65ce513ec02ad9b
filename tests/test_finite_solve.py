"""Solving the clamped rod: certified solutions, two meshes, virtual work (dE/dz = T, dE/dn = 2 pi m3),
the link of Calugareanu-White-Fuller (Lk = n), perversion counts per branch, an independent
``solve_bvp`` solution in directors (tests/_finite_bvp.py), ribbons and twisted rods, bad input."""

import math

import numpy as np
import pytest

import _finite_bvp as ref
from tendril import ConvergenceError, ParameterError, Rod, Status
from tendril.finite import ClampedEquations, ClampedRod, ClampedSolution, solve_clamped
from tendril.model import clamped as cm

ROD = Rod()
P2 = ClampedRod(ROD, turns=2)


@pytest.fixture(scope="module")
def one():
    """The one-perversion state of a 2-turn rod at z = 0.6 L (continuation from the straight rod)."""
    return solve_clamped(P2, z=0.6 * P2.L)


def test_solution_certifies_itself(one):
    d = one.diagnostics
    assert isinstance(one, ClampedSolution)
    assert d.bc_residual <= 1e-10 and d.norm_drift <= 1e-10 and d.wrench_drift <= 1e-10 and d.drift <= 1e-10
    assert d.error_estimate <= 0.25e-10
    assert one.z == pytest.approx(0.6 * P2.L, abs=1e-12)
    assert one.perversions == 1
    assert one.domain == (0.0, P2.L)
    # the state at the ends is the clamp's
    X0, XL = one.state(0.0), one.state(P2.L)
    assert np.max(np.abs(X0[:7] - [0, 0, 0, 1, 0, 0, 0])) <= 1e-10
    assert np.max(np.abs(XL[[0, 1, 4, 5, 6]])) <= 1e-10
    # between mesh points: the state satisfies the ODE (finite difference of the dense output)
    s = 0.37 * P2.L
    h = 1e-4
    dX = (one.state(s + h) - one.state(s - h)) / (2 * h)
    assert np.max(np.abs(dX - cm.rhs(one.state(s), ROD))) < 1e-7


def test_state_between_mesh_points_is_the_flow_of_the_ode(one):
    """Between mesh points the solution is the Gauss step from the mesh point on the left: it agrees
    with an independent integration of (26)-(31) (scipy DOP853 at rtol 1e-13) from that mesh value
    to the discretisation error, and on the mesh it is the mesh value."""
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(3)
    i = rng.integers(0, one.s.size - 1, 12)
    frac = rng.uniform(0.05, 1.0, 12)
    for k, f in zip(i, frac, strict=True):
        s0, s1 = one.s[k], one.s[k] + f * (one.s[k + 1] - one.s[k])
        ode = solve_ivp(lambda _, X: cm.rhs(X, ROD), (s0, s1), one.Y[k], method="DOP853", rtol=1e-13, atol=1e-13)
        assert np.max(np.abs(one.state(s1) - ode.y[:, -1])) < 1e-10
    np.testing.assert_allclose(one.state(one.s[5:9]), one.Y[5:9], rtol=0, atol=1e-14)


def test_topology_samples_are_within_the_spline_error_of_the_solution(one):
    """The perversion count, the turns and the maximum-curvature bracket sample the quintic spline
    of the mesh values: within 1e-5 of the solution's own state (an O(h^6) interpolation error, on
    meshes of 0.3 / rate), and the maximum curvature is then the solution's, found by an
    independent bounded search on ``state``."""
    from scipy.optimize import minimize_scalar

    s, X = one._dense()
    assert s.size == 16 * (one.s.size - 1) + 1
    assert np.max(np.abs(X - one.state(s))) < 1e-5
    c = np.hypot(X[:, 10], X[:, 11])
    i = int(np.argmax(c))
    r = minimize_scalar(lambda q: -math.hypot(*one.state(q)[10:12]), bounds=(s[i - 1], s[i + 1]), method="bounded",
                        options={"xatol": 1e-11})
    assert one.max_curvature == pytest.approx(-r.fun, rel=1e-11)


def test_shape_is_read_from_the_state_and_equals_the_integrated_frame(one):
    """rod_shape of a clamped solution reads its quaternion and centerline (no integration) and
    agrees with the frame integrated again from its curvatures by the sixth-order Magnus scheme of
    tendril.geometry.frame (a solution without frames_at: the same evaluate, a second method)."""
    from tendril.geometry.frame import rod_shape
    from tendril.model.solution import RodSolution

    class CurvaturesOnly(RodSolution):
        rod = ROD
        domain = one.domain
        tension = one.tension
        turn_length = one.turn_length
        core_half_length = one.core_half_length

        def evaluate(self, s):
            return one.evaluate(s)

    s = np.linspace(0.0, P2.L, 201)
    read, integrated = rod_shape(one, s, place=False), rod_shape(CurvaturesOnly(), s, max_step=0.02, place=False)
    assert read.n_steps == 0 < integrated.n_steps
    assert np.max(np.abs(read.x - integrated.x)) < 1e-9 and np.max(np.abs(read.d - integrated.d)) < 1e-9
    np.testing.assert_allclose(read.x, one.centerline(s), rtol=0, atol=1e-14)
    assert read.orthonormality_error < 1e-13 and read.force_drift < 1e-9 and read.moment_drift < 1e-9


def test_two_meshes_agree(one):
    fine = solve_clamped(P2, z=one.z, guess=one, intervals=2 * (int(1.5 * (one.s.size - 1)) // 2))
    assert fine.tension == pytest.approx(one.tension, abs=1e-8)
    k_mid = np.hypot(*one.state(P2.L / 2)[10:12])
    assert np.hypot(*fine.state(P2.L / 2)[10:12]) == pytest.approx(k_mid, abs=1e-8)
    assert fine.max_curvature == pytest.approx(one.max_curvature, abs=1e-8)


def _derivative(energy, h):
    """dE/dp by central differences with one Richardson step (error O(h^4))."""
    d = [(energy(+k * h) - energy(-k * h)) / (2 * k * h) for k in (1.0, 0.5)]
    return (4 * d[1] - d[0]) / 3


def test_virtual_work_dE_dz_is_the_tension(one):
    """The clamp at s = L does the work n3 dz: dE/dz = T."""
    dE = _derivative(lambda d: solve_clamped(P2, z=one.z + d, guess=one).energy, 2e-3)
    assert dE == pytest.approx(one.tension, abs=1e-8)


def test_without_the_error_estimate_the_same_solution(one):
    a = solve_clamped(P2, z=one.z - 0.05, guess=one)
    b = solve_clamped(P2, z=one.z - 0.05, guess=one, estimate=False)
    assert math.isnan(b.diagnostics.error_estimate) and b.to_dict()["error_estimate"] is None
    assert "error_estimate" in b.to_dict()["null_reasons"]
    assert b.tension == pytest.approx(a.tension, abs=1e-12)


def test_force_control_returns_the_displacement(one):
    back = solve_clamped(P2, tension=one.tension, guess=one)
    assert back.z == pytest.approx(one.z, abs=1e-8)


def test_link_is_the_end_rotation_and_torque_is_dE_dn(one):
    """Lk = Tw + Wr = n (Calugareanu-White-Fuller, closure along e3) and dE/dn = 2 pi m3(L)."""
    assert abs(one.link) < 1e-9
    eq = ClampedEquations(P2, "rotation", z=one.z)
    from tendril.continuation import PALCSettings, palc

    br = palc(eq.problem_for_continuation(), eq.pack(one.state), 0.0,
              settings=PALCSettings(ds=0.02, ds_max=0.05, p_max=0.25, tol=1e-11))
    rotated = solve_clamped(P2, z=one.z, rotation=0.25, guess=eq.unpack(br.states[-1], 0.25))
    assert rotated.rotation == 0.25
    assert rotated.link == pytest.approx(0.25, abs=1e-9)
    dE = _derivative(lambda d: solve_clamped(P2, z=one.z, rotation=0.25 + d, guess=rotated).energy, 2e-3)
    assert dE == pytest.approx(2 * math.pi * rotated.torque, abs=1e-8)


def test_end_reactions_balance(one):
    r = one.end_reactions()
    assert np.allclose(r["force_0"] + r["force_L"], 0.0, atol=1e-10)
    # moments about the origin: m_L + x(L) x n_L + m_0 = 0
    xL = one.centerline(P2.L)
    assert np.allclose(r["moment_0"] + r["moment_L"] + np.cross(xL, r["force_L"]), 0.0, atol=1e-10)
    assert r["force_L"][2] == pytest.approx(one.tension)


@pytest.mark.parametrize("count", [2, 3])
def test_higher_branches_have_their_perversions(count):
    sol = solve_clamped(P2, z=0.7 * P2.L, perversions=count)
    assert sol.perversions == count
    assert sol.diagnostics.bc_residual <= 1e-10


def _ref_guess(sol):
    """(s, y, n) of tests/_finite_bvp.py from a ClampedSolution (lab-frame directors and moment)."""
    s = np.linspace(0.0, sol.problem.L, 400)
    X = sol.state(s)
    D = cm.rotation_matrix(X[:, 3:7])
    m = cm.spatial_moment(X, sol.rod)
    y = np.concatenate([X[:, 0:3].T, D[:, :, 0].T, D[:, :, 1].T, D[:, :, 2].T, m.T])
    return s, y, cm.spatial_force(X[-1])


@pytest.mark.slow
def test_against_an_independent_solve_bvp_in_directors(one):
    """The issue asks 1e-7; both solve to 1e-10 and agree to 1e-9 (measured: 3e-12)."""
    r = ref.solve(ROD.K, ROD.Lambda, ROD.Gamma, P2.L, z=one.z, guess=_ref_guess(one), tol=1e-10)
    assert r.tension == pytest.approx(one.tension, abs=1e-9)
    assert r.max_curvature == pytest.approx(one.max_curvature, abs=1e-9)
    assert np.allclose(r.mid_curvature, one.state(P2.L / 2)[10:13], atol=1e-9)
    assert r.energy == pytest.approx(one.energy, abs=1e-9)


@pytest.mark.parametrize("rod", [Rod(Lambda=3.0, Gamma=0.6), Rod(Lambda=0.2, Gamma=0.1),
                                 Rod(Lambda=1.0, Gamma=0.75, tau0=0.4)])
def test_ribbons_and_intrinsic_twist(rod):
    P = ClampedRod(rod, turns=2)
    sol = solve_clamped(P, z=0.8 * P.L)
    d = sol.diagnostics
    assert d.bc_residual <= 1e-10 and d.norm_drift <= 1e-10 and d.drift <= 1e-10 and d.wrench_drift <= 1e-10
    assert sol.z == pytest.approx(0.8 * P.L, abs=1e-12)
    assert sol.link == pytest.approx(0.0, abs=1e-9)
    assert sol.perversions >= 1


def test_a_target_beyond_the_fold_of_a_twisted_rods_branch_is_refused_with_the_fold():
    """With intrinsic twist the one-perversion branch from the straight rod folds back (into a
    tightening loop) before z = L/2: from scratch that z is an OUT_OF_RANGE error that says where the
    fold is, and just above the fold the branch has its state (before: "raise max_steps")."""
    import re

    P = ClampedRod(Rod(Lambda=1.0, Gamma=0.75, tau0=0.2), turns=5)
    with pytest.raises(ConvergenceError) as e:
        solve_clamped(P, z=0.5 * P.L)
    assert e.value.status is Status.OUT_OF_RANGE and "fold" in str(e.value)
    z_fold = float(re.search(r"fold at z = ([0-9.]+)", str(e.value)).group(1))
    assert 0.5 * P.L < z_fold < P.L
    sol = solve_clamped(P, z=z_fold + 0.02 * P.L)
    assert sol.perversions == 1 and sol.z == pytest.approx(z_fold + 0.02 * P.L, abs=1e-12)


def test_clamped_rod_validation():
    assert ClampedRod(ROD, turns=3).length == pytest.approx(6 * math.pi)
    assert ClampedRod(ROD, length=2 * math.pi).turns == pytest.approx(1.0)
    for kw, name in [({}, "exactly one"), ({"length": 1.0, "turns": 1.0}, "exactly one"),
                     ({"length": -1.0}, "length"), ({"turns": 0.0}, "turns"), ({"turns": math.nan}, "turns")]:
        with pytest.raises(ParameterError, match=name):
            ClampedRod(ROD, **kw)
    with pytest.raises(ParameterError, match="rod"):
        ClampedRod("rod", turns=1)  # type: ignore[arg-type]


@pytest.mark.parametrize("kw, name", [
    ({"z": 0.0}, "z"), ({"z": -1.0}, "z"), ({"z": 1.01 * P2.L}, "z"), ({"z": math.nan}, "z"),
    ({"tension": math.inf}, "tension"), ({"tension": 1e12}, "tension"),
    ({"z": 5.0, "tension": 1.0}, "inconsistent"), ({}, "one of"),
    ({"z": 5.0, "perversions": 0}, "perversions"), ({"z": 5.0, "tol": -1.0}, "tol"),
    ({"z": 5.0, "rotation": math.nan}, "rotation"), ({"z": 5.0, "guess": 3}, "guess"),
    ({"z": 5.0, "intervals": 7}, "intervals"), ({"rotation": 0.2}, "rotation"), ({"z": 5.0, "estimate": 1}, "estimate"),
    ({"z": P2.L, "rotation": 0.2}, "inconsistent"),
])
def test_bad_input_names_the_parameter(kw, name):
    with pytest.raises(ParameterError, match=name):
        solve_clamped(P2, **kw)


def test_straight_limit_and_unreachable_tension():
    """z = L: the straight rod at the critical tension (the branch's limit, closed form
    K^2/Gamma - (2 pi/L)^2); a tension above it is not on the branch: ConvergenceError."""
    P = ClampedRod(ROD, turns=1)
    s = solve_clamped(P, z=P.L)
    assert s.tension == pytest.approx(ROD.K**2 / ROD.Gamma - (2 * math.pi / P.L) ** 2, abs=1e-12)
    assert s.perversions == 0 and s.max_curvature == 0.0
    with pytest.raises(ConvergenceError, match="does not reach"):
        solve_clamped(P, tension=2.0)


def test_failure_is_a_convergence_error_with_a_status(one):
    """Too far from the guess: from its mesh values alone (z = 0.05 L; from its first-order
    prediction that state is reached, measured) and from both the prediction and, when that fails,
    the mesh values (z = 0.02 L)."""
    from tendril.finite.solution import make_solution

    for z, guess in [(0.05, make_solution(P2, one.s, one.Y)), (0.02, one)]:
        with pytest.raises(ConvergenceError) as e:
            solve_clamped(P2, z=z * P2.L, guess=guess, max_refine=0)
        assert not e.value.status.ok


def test_symmetric_state_has_opposite_helices_and_a_thickness(one):
    """The one-perversion state is symmetric (the centerline's mirror image, s -> L - s): its two
    helices have opposite handedness and the same number of turns."""
    (a, b) = one.segments
    assert a.handedness == -b.handedness
    assert a.turns == pytest.approx(-b.turns, abs=1e-6)
    assert np.sign(a.turns) == a.handedness
    assert a.end == pytest.approx(P2.L / 2, abs=P2.L / 100)
    th = one.max_diameter()
    assert 0 < th.diameter <= 2 / one.max_curvature + 1e-9
    assert one.self_intersection() is None
    labels = dict(one.summary())
    assert labels["perversions"] == 1 and "end distance z" in labels


def test_perversion_count_ignores_noise_and_short_blips():
    """handedness_segments on a synthetic twist: two long runs of opposite sign, noise below a tenth
    of the typical size and a blip of the wrong sign shorter than a quarter turn: one perversion."""
    from tendril.finite.topology import handedness_segments

    s = np.linspace(0.0, 40.0, 4001)
    X = cm.straight_state(s, 1.0)
    k3 = np.where(s < 20.0, -0.5, 0.5) + 0.02 * np.sin(37.0 * s)
    k3[(s > 8.0) & (s < 9.0)] = 0.5  # a blip of length 1 < 2 pi / 4
    X[:, 10] = 0.3
    X[:, 12] = k3
    segs = handedness_segments(s, X, ROD, 2 * math.pi)
    assert [g.handedness for g in segs] == [-1, 1]
    assert segs[0].end == pytest.approx(20.0, abs=0.05)


def test_adaptive_mesh_equidistributes_and_meets_the_tolerance():
    """From a coarse uniform mesh the refinement builds a non-uniform mesh that meets tol; a uniform
    mesh three times finer agrees to 1e-9 in the end force and the mid-point curvature."""
    P = ClampedRod(ROD, turns=4)
    sol = solve_clamped(P, z=0.4 * P.L, intervals=40)
    h = np.diff(sol.s)
    assert sol.diagnostics.error_estimate <= 0.25e-10
    assert h.max() / h.min() > 1.2
    fine = solve_clamped(P, z=0.4 * P.L, intervals=2 * (3 * h.size // 2), guess=sol)
    assert fine.tension == pytest.approx(sol.tension, abs=1e-9)
    mid = np.hypot(*sol.state(P.L / 2)[10:12])
    assert np.hypot(*fine.state(P.L / 2)[10:12]) == pytest.approx(mid, abs=1e-9)


def test_shooting_reproduces_the_collocation_solution(one):
    """The multiple shooting of ClampedEquations (Gauss steps with predicted, then simplified-Newton
    stages: numerics.kernels.gauss_shoot_clamped) integrates the same discrete equations that the
    collocation Newton solved as one band system: from the nodes of that solution it gives back its
    mesh values, cold (fresh stages) and warm (the stages of a far state, predicted from their
    sensitivities), with and without the segment derivatives."""
    eq = ClampedEquations(P2, "z", s=one.s)
    u = eq.pack(np.asarray(one.Y))
    cold = eq.mesh_values(u)
    assert np.max(np.abs(cold - one.Y)) <= 1e-11
    far = eq.pack(lambda x: cm.straight_state(x, 0.9))
    eq.jacobian(far, one.z)  # a full shoot elsewhere: its stages, sensitivities and factors are kept
    J, _ = eq.jacobian(u, one.z)
    assert np.max(np.abs(eq.mesh_values(u) - one.Y)) <= 1e-11
    assert np.max(np.abs(eq.residual(u, one.z))) <= 1e-10
    # the Jacobian is the derivative of the residual (central differences, a second method)
    rng = np.random.default_rng(3)
    v = rng.standard_normal(u.size)
    h = 1e-5
    fd = (eq.residual(u + h * v, one.z) - eq.residual(u - h * v, one.z)) / (2 * h)
    assert np.max(np.abs(J @ v - fd)) <= 1e-6 * max(1.0, float(np.max(np.abs(fd))))


def test_warm_and_cold_shoots_agree_along_a_branch():
    """Shooting a sequence of nearby states with the stages of the one before (the continuation's
    case) gives what a fresh shooter gives from scratch, to the stage tolerance."""
    eq = ClampedEquations(P2, "z")
    base = eq.pack(lambda x: cm.straight_state(x, 1.0))
    mode = np.zeros_like(base).reshape(-1, 13)
    mode[:, 10] = np.sin(np.pi * eq.s[eq.first] / P2.L)
    for a in (0.0, 0.02, 0.05, 0.1):
        u = base + a * mode.ravel()
        Jw, _ = eq.jacobian(u, P2.L)
        fresh = ClampedEquations(P2, "z")
        Jc, _ = fresh.jacobian(u, P2.L)
        assert np.max(np.abs(eq.residual(u, P2.L) - fresh.residual(u, P2.L))) <= 1e-11
        assert np.max(np.abs(Jw - Jc)) <= 1e-8 * np.max(np.abs(Jc))


def test_branch_tangents_from_the_corrector_are_the_tangents_at_the_points(monkeypatch):
    """palc takes a point's tangent from the corrector's last factorisation when that matrix was
    taken near the point: that tangent agrees with the one from the Jacobian at the point itself (a
    second factorisation there) to 1e-3 (relative; the matrix is within 2e-5 relative of the point),
    and so do the signs of the fold and branch-point tests."""
    import sys

    from tendril.continuation import PALCSettings
    from tendril.finite import branch_from_straight

    pm = sys.modules["tendril.continuation.palc"]
    seen, exact_calls = [], []
    original, exact = pm._Tracer.step_tangent, pm._tangent

    def counted(*args):
        exact_calls.append(1)
        return exact(*args)

    def step_tangent(self, row, last):
        before = len(exact_calls)
        out = original(self, row, last)
        seen.append((self, np.append(row.u, row.p), last.tangent.copy(), out, len(exact_calls) == before))
        return out

    monkeypatch.setattr(pm, "_tangent", counted)
    monkeypatch.setattr(pm._Tracer, "step_tangent", step_tangent)
    branch_from_straight(P2, control="z", target=0.25 * P2.L,
                         settings=PALCSettings(ds=0.05, ds_max=0.2, tol=1e-10, p_min=0.25 * P2.L))
    reused = [s for s in seen if s[4]]
    assert len(reused) >= 5
    for tracer, x, border, (t_got, fold, bp), _ in reused:
        t_exact, fold_exact, bp_exact = exact(tracer.problem, tracer.norm, x, border)
        assert np.max(np.abs(t_got - t_exact)) <= 1e-3 * np.max(np.abs(t_exact))
        assert np.sign(fold) == np.sign(fold_exact) and np.sign(bp) == np.sign(bp_exact)


def test_first_order_prediction_gives_the_plain_solution(one):
    """A solution carries dY/dz (one back substitution with the factored Jacobian of its last
    Newton step); solve_clamped from it as a guess starts at Y + dz dY/dz.  The same neighbour
    without its tangent (rebuilt from its mesh values) gives the same solution, in more Newton
    iterations."""
    from tendril.finite.solution import make_solution

    assert one.tangent is not None and one.tangent.ends.control == "z"
    z = one.z - 0.01 * P2.L
    predicted = solve_clamped(P2, z=z, guess=one)
    plain_guess = make_solution(P2, one.s, one.Y)
    assert plain_guess.tangent is None
    plain = solve_clamped(P2, z=z, guess=plain_guess)
    assert np.array_equal(predicted.s, plain.s)
    assert np.max(np.abs(predicted.Y - plain.Y)) <= 1e-10
    for sol in (predicted, plain):
        d = sol.diagnostics
        assert d.bc_residual <= 1e-10 and d.norm_drift <= 1e-10 and d.error_estimate <= 0.25e-10
    assert predicted.diagnostics.iterations < plain.diagnostics.iterations


@pytest.mark.parametrize("control", ["z", "tension"])
def test_tangent_is_the_derivative_of_the_solution(one, control):
    """dY/dp of the carried tangent against central differences of solves at p +- h and p +- h/2 on
    the same mesh, with one Richardson step (error O(h^4) + solve error / h)."""
    base = one if control == "z" else solve_clamped(P2, tension=one.tension, guess=one)
    p0 = base.z if control == "z" else base.tension
    fd = _derivative(lambda d: np.asarray(solve_clamped(P2, guess=base, **{control: p0 + d}).Y), 2e-3)
    assert base.tangent is not None and base.tangent.ends.control == control
    # measured: 1.4e-12 (z, |dY/dz| <= 1), 2.6e-9 (tension, |dY/dT| = 17)
    assert np.max(np.abs(base.tangent.dY - fd)) <= 1e-8 * max(1.0, float(np.max(np.abs(fd))))


def test_one_step_coarse_estimate_is_the_converged_one(one):
    """The second-mesh solve stops after one Newton step when the quadratic bound (a margin times
    the constant observed on the fine mesh) times the step squared is below 1e-3 tol: its
    solution agrees with the coarse solve iterated to the plain stopping rule."""
    from tendril.finite.solve import _coarse_solve
    from tendril.numerics.bc import ClampedEnds
    from tendril.numerics.collocation import ClampedSystem, coarse_guess, solve_collocation

    bc = ClampedEnds("z", z=one.z - 0.01 * P2.L)  # a neighbour's fine solve: a few Newton steps
    fine = solve_collocation(ClampedSystem(ROD), bc, one.s, lambda x: one.state(x), tol=1e-10)
    assert fine.iterations >= 3 and math.isfinite(fine.newton_constant) and fine.newton_constant > 0
    quick = _coarse_solve(P2, bc, fine, 1e-10)
    full = solve_collocation(ClampedSystem(ROD), bc, one.s[::2], coarse_guess(ClampedSystem(ROD), one.s,
                                                                               np.asarray(fine.Y)), tol=1e-10)
    assert quick.iterations == 1 < full.iterations
    # both within 1e-3 tol of the coarse discrete solution (measured apart: 5.9e-14, rounding)
    assert np.max(np.abs(quick.Y - full.Y)) <= 2e-13


def test_given_stages_of_the_wrong_shape_are_a_parameter_error(one):
    from tendril.numerics.bc import ClampedEnds
    from tendril.numerics.collocation import ClampedSystem, solve_collocation

    with pytest.raises(ParameterError, match="stages"):
        solve_collocation(ClampedSystem(ROD), ClampedEnds("z", z=one.z), one.s, lambda x: one.state(x), tol=1e-10,
                          stages=np.zeros((3, 4, 13)))
