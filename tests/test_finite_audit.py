"""Independent audit of :mod:`tendril.finite` (issue 9): every expected value here comes from a
method of its own applied to the sampled solution (``state``/``centerline``/``frame``), never from
the quantity the solution reports.

* energy: composite Simpson on a uniform grid of the curvatures (eq. (20)), and dE/dz = T, dE/dn =
  2 pi m3 (the end force and torque are the multipliers of the clamp constraints) by central
  differences of solutions at neighbouring controls;
* writhe: the Gauss double integral of the centerline closed by half-lines along e3 at both ends
  (the closure the solution's docstring states), as the exact solid-angle sum of a polygon
  (Klenin & Langowski, Biopolymers 54 (2000) 307) with Richardson extrapolation in the chord
  length; twist by Simpson; Lk = Tw + Wr against the end rotation n;
* global balance (eqs. (17)-(18), no body loads): n = R F constant, m(L) - m(0) = -int d3 x n ds,
  and the end reactions; the local equations x' = d3, d_i' = omega x d_i, m' = -d3 x n by finite
  differences of the samples;
* the clamp conditions on the sampled centerline and frame;
* the reversal symmetries (section 3's reversibility, written for the clamped rod): a symmetric
  one-perversion state is invariant under s -> L - s composed with the mirror in the plane
  x3 = z/2 (handedness flips: kappa1, kappa2 even, kappa3 odd; needs tau0 = 0), a two-perversion
  state under s -> L - s composed with the half turn about the horizontal axis e2 through the midpoint
  (handedness kept: kappa1, kappa3 even, kappa2 odd);
* the perversion count from the sign changes of the torsion (x' x x'') . x''' / |x' x x''|^2 of
  the sampled centerline;
* the maximum curvature by a dense search refined by a bounded scalar minimisation, and the
  largest admissible diameter D = min(2 / max kappa, the closest double-critical pair) with the
  pairs found as local minima of the brute-force distance matrix, refined by Nelder-Mead;
* the critical tensions of the straight clamped rod: for tau0 = 0 in closed form (derived below,
  T = K^2/Gamma - Lambda omega^2 with omega L = 2 pi j or tan(omega L/2) = omega L/2), modes
  included; with tau0 by Chebyshev collocation of the linearised problem (a generalised
  eigenvalue problem in T);
* force control at the tension of a displacement-controlled state returns that state, and a
  finer mesh of another size the same state.

The infinite rod as a limit (N = 20-40) is tests/test_finite_limit.py's; at N <= 10 the helices
are still a few 1e-3 from eq. (52) in curvature, and longer rods cost too much for this file.
"""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq, minimize, minimize_scalar

import tendril
from tendril.finite import ClampedRod, solve_clamped

E3 = np.array([0.0, 0.0, 1.0])
MIRROR = np.diag([1.0, 1.0, -1.0])  # the mirror in a horizontal plane
HALF_TURN = np.diag([-1.0, 1.0, -1.0])  # the half turn about e2
GRID = 4000  # Simpson intervals (even)

ISO = tendril.Rod(K=1.0, Lambda=1.0, Gamma=0.7)
RIBBON = tendril.Rod(K=1.0, Lambda=2.0, Gamma=0.3)
TWISTED = tendril.Rod(K=1.0, Lambda=1.0, Gamma=0.7, tau0=0.2)


class Case:
    """A solved state with the controls it was asked for."""

    def __init__(self, sol, z, rotation, perversions):
        self.sol, self.z, self.rotation, self.perversions = sol, z, rotation, perversions
        self.L = sol.problem.L
        self.s = np.linspace(0.0, self.L, GRID + 1)
        self.h = self.L / GRID
        self.X = sol.state(self.s)
        self.R = sol.frame(self.s)


_CACHE: dict[str, Case] = {}


def _case(name):
    if name in _CACHE:
        return _CACHE[name]
    if name == "rotated":
        base = _case("iso1").sol
        p = base.problem
        sol = solve_clamped(p, z=0.7 * p.L, rotation=0.25, guess=base)
        _CACHE[name] = Case(sol, 0.7 * p.L, 0.25, 1)
        return _CACHE[name]
    if name == "full_turn":  # the end clamp turned once, in steps of 1/20 turn from "rotated"
        sol = _case("rotated").sol
        p = sol.problem
        for n in np.arange(6, 21) / 20:
            sol = solve_clamped(p, z=0.7 * p.L, rotation=float(n), guess=sol)
        _CACHE[name] = Case(sol, 0.7 * p.L, 1.0, 1)
        return _CACHE[name]
    rod, N, zr, pv = {"iso1": (ISO, 3, 0.7, 1), "iso2": (ISO, 3, 0.7, 2), "ribbon": (RIBBON, 3, 0.8, 1),
                      "twisted": (TWISTED, 3, 0.75, 1), "close": (ISO, 3, 0.4, 1)}[name]
    p = ClampedRod(rod, turns=N)
    sol = solve_clamped(p, z=zr * p.L, perversions=pv)
    _CACHE[name] = Case(sol, zr * p.L, 0.0, pv)
    return _CACHE[name]


ALL = ["iso1", "iso2", "ribbon", "twisted", "rotated", "full_turn", "close"]


def simpson(y, h):
    """Composite Simpson over the first axis of samples on a uniform grid (even number of intervals)."""
    return h / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum(axis=0) + 2.0 * y[2:-1:2].sum(axis=0))


def energy_density(X, rod):
    k = X[:, 10:13]
    return (k[:, 0] - rod.K) ** 2 + rod.Lambda * k[:, 1] ** 2 + rod.Gamma * (k[:, 2] - rod.tau0) ** 2


def body_moment(X, rod):
    """M = (kappa1 - K, Lambda kappa2, Gamma (kappa3 - tau0)) (eq. (19), scaled)."""
    k = X[:, 10:13]
    return np.stack([k[:, 0] - rod.K, rod.Lambda * k[:, 1], rod.Gamma * (k[:, 2] - rod.tau0)], axis=1)


def polygon_writhe(P):
    """Gauss writhe of the open polygon P (vertices in order) whose first and last segments are
    collinear half-line stand-ins (their pair is skipped: it contributes zero), as the sum over
    non-adjacent segment pairs of the signed solid angle / 4 pi (Klenin & Langowski 2000)."""
    A, B = P[:-1], P[1:]
    n = len(A)
    total = 0.0

    def unit(v):
        # a zero normal (collinear segment pairs, e.g. an end exactly on the axis): that pair
        # contributes zero solid angle
        nv = np.linalg.norm(v, axis=1)[:, None]
        return np.divide(v, nv, out=np.zeros_like(v), where=nv > 0)

    def asin_dot(a, b):
        return np.arcsin(np.clip(np.sum(a * b, axis=1), -1.0, 1.0))

    for i in range(n - 2):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]
        p1, p2, p3, p4 = A[i], B[i], A[j], B[j]
        r13, r14, r23, r24 = p3 - p1, p4 - p1, p3 - p2, p4 - p2
        n1, n2 = unit(np.cross(r13, r14)), unit(np.cross(r14, r24))
        n3, n4 = unit(np.cross(r24, r23)), unit(np.cross(r23, r13))
        omega = asin_dot(n1, n2) + asin_dot(n2, n3) + asin_dot(n3, n4) + asin_dot(n4, n1)
        total += float(np.sum(omega * np.sign(np.sum(np.cross(p4 - p3, p2 - p1) * r13, axis=1))))
    return 2.0 * total / (4.0 * math.pi)


def gauss_writhe(case, chords):
    """Writhe of the centerline closed by the half-lines x3 < 0 and x3 > z of the e3 axis (each
    a segment 1e4 L long: the rest of the line adds O(1e-8 / L^2))."""
    s = np.linspace(0.0, case.L, chords + 1)
    x = case.sol.centerline(s)
    far = 1e4 * case.L
    P = np.vstack([[0.0, 0.0, -far], x, [0.0, 0.0, x[-1, 2] + far]])
    return polygon_writhe(P)


def own_writhe(case):
    w1, w2 = gauss_writhe(case, 400), gauss_writhe(case, 800)
    return (4.0 * w2 - w1) / 3.0, abs(w2 - w1) / 3.0  # Richardson for the O(h^2) polygon error


def centerline_torsion(case):
    """Torsion of the sampled centerline by central differences, without 20 samples at each clamp."""
    x = case.X[:, 0:3]
    d1 = np.gradient(x, case.h, axis=0)
    d2 = np.gradient(d1, case.h, axis=0)
    d3 = np.gradient(d2, case.h, axis=0)
    c = np.cross(d1, d2)
    tau = np.sum(c * d3, axis=1) / np.sum(c * c, axis=1)
    return case.s[20:-20], tau[20:-20]


def axis_rotation(turns):
    a = 2.0 * math.pi * turns
    return np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])


# -- (a) energy -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_energy_by_own_quadrature(name):
    c = _case(name)
    rod = c.sol.rod
    E = 0.5 * simpson(energy_density(c.X, rod), c.h)
    assert c.sol.energy == pytest.approx(E, rel=1e-9)


@pytest.mark.parametrize("name", ["iso1", "twisted"])
def test_energy_derivative_is_the_tension(name):
    # under displacement control the end force is the multiplier of x3(L) = z: dE/dz = n3(L)
    c = _case(name)
    dz = 1e-3
    up = solve_clamped(c.sol.problem, z=c.z + dz, guess=c.sol)
    down = solve_clamped(c.sol.problem, z=c.z - dz, guess=c.sol)
    dEdz = (up.energy - down.energy) / (2 * dz)
    assert c.sol.tension == pytest.approx(dEdz, abs=1e-7)


def test_energy_derivative_is_the_torque():
    # the end rotation 2 pi n is conjugate to the axial moment: dE/dn = 2 pi m3(L)
    c = _case("rotated")
    dn = 1e-3
    p = c.sol.problem
    up = solve_clamped(p, z=c.z, rotation=c.rotation + dn, guess=c.sol)
    down = solve_clamped(p, z=c.z, rotation=c.rotation - dn, guess=c.sol)
    dEdn = (up.energy - down.energy) / (2 * dn)
    m3 = (c.R[-1] @ body_moment(c.X[-1:], p.rod)[0])[2]
    assert 2 * math.pi * m3 == pytest.approx(dEdn, rel=1e-5)
    assert c.sol.torque == pytest.approx(m3, rel=1e-10)


# -- (b) twist, writhe, link ----------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_writhe_by_gauss_integral(name):
    c = _case(name)
    Wr, err = own_writhe(c)
    assert err < 1e-4  # the polygon has converged to its O(h^2) regime
    assert c.sol.writhe == pytest.approx(Wr, abs=1e-6)


@pytest.mark.parametrize("name", ALL)
def test_link_is_the_end_rotation(name):
    # Calugareanu-White for the rod closed by half-lines along e3 carrying the clamps' frames:
    # Lk = n (the end rotation, in turns) for states joined to the straight rod
    c = _case(name)
    Tw = simpson(c.X[:, 12], c.h) / (2 * math.pi)
    Wr, _ = own_writhe(c)
    assert c.sol.twist == pytest.approx(Tw, abs=1e-9)
    assert Tw + Wr == pytest.approx(c.rotation, abs=1e-6)
    assert c.sol.link == pytest.approx(c.rotation, abs=1e-6)


# -- (c) force and moment balance -----------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_global_balance(name):
    c = _case(name)
    rod = c.sol.rod
    n = np.einsum("nij,nj->ni", c.R, c.X[:, 7:10])  # n = R F, eq. (17)
    m = np.einsum("nij,nj->ni", c.R, body_moment(c.X, rod))
    scale = max(1.0, float(np.max(np.abs(m))))
    assert np.max(np.ptp(n, axis=0)) < 1e-9  # constant in the lab frame
    er = c.sol.end_reactions()
    np.testing.assert_allclose(er["force_L"], n[-1], atol=1e-10)
    np.testing.assert_allclose(er["force_0"], -n[0], atol=1e-10)
    np.testing.assert_allclose(er["moment_L"], m[-1], atol=1e-10 * scale)
    np.testing.assert_allclose(er["moment_0"], -m[0], atol=1e-10 * scale)
    assert c.sol.tension == pytest.approx(n[-1, 2], abs=1e-10)
    # m(L) - m(0) = -int d3 x n ds (18) by Simpson, and = -(x(L) - x(0)) x n
    d3 = c.R[:, :, 2]
    jump = -simpson(np.cross(d3, n[-1]), c.h)
    np.testing.assert_allclose(m[-1] - m[0], jump, atol=1e-9 * scale)
    chord = c.X[-1, 0:3] - c.X[0, 0:3]
    np.testing.assert_allclose(er["moment_L"] + er["moment_0"], -np.cross(chord, er["force_L"]), atol=1e-9 * scale)
    # the clamps' reactions balance: the total force vanishes (the moment about the origin: above)
    np.testing.assert_allclose(er["force_0"] + er["force_L"], 0.0, atol=1e-10)


@pytest.mark.parametrize("name", ALL)
def test_local_equations_by_differences(name):
    # x' = d3, d_i' = omega x d_i with omega = R kappa (eq. (3)), m' + d3 x n = 0 (eq. (18)):
    # fourth-order central differences of the samples (error ~ h^4 |f^(5)| / 30)
    c = _case(name)
    rod = c.sol.rod
    h = 1e-2
    s = np.linspace(0.1, c.L - 0.1, 97)
    offs = np.array([-2, -1, 1, 2]) * h
    wts = np.array([1.0, -8.0, 8.0, -1.0]) / (12 * h)
    Xs = c.sol.state(s[:, None] + offs[None, :])  # (97, 4, 13)
    Rs = c.sol.frame(s[:, None] + offs[None, :])
    X0, R0 = c.sol.state(s), c.sol.frame(s)
    dx = np.einsum("k,nki->ni", wts, Xs[:, :, 0:3])
    np.testing.assert_allclose(dx, R0[:, :, 2], atol=1e-7)
    dR = np.einsum("k,nkij->nij", wts, Rs)
    omega = np.einsum("nij,nj->ni", R0, X0[:, 10:13])
    np.testing.assert_allclose(dR, np.cross(omega[:, :, None], R0, axis=1), atol=1e-7)
    m = np.einsum("nkij,nkj->nki", Rs, body_moment(Xs.reshape(-1, 13), rod).reshape(Xs.shape[0], 4, 3))
    dm = np.einsum("k,nki->ni", wts, m)
    n = np.einsum("nij,nj->ni", R0, X0[:, 7:10])
    np.testing.assert_allclose(dm, -np.cross(R0[:, :, 2], n), atol=1e-7)


# -- (d) clamps -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_clamp_conditions(name):
    c = _case(name)
    np.testing.assert_allclose(c.X[0, 0:3], 0.0, atol=1e-12)
    np.testing.assert_allclose(c.R[0], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(c.X[-1, 0:3], [0.0, 0.0, c.z], atol=1e-10)
    np.testing.assert_allclose(c.R[-1], axis_rotation(c.rotation), atol=1e-10)
    assert c.sol.z == pytest.approx(c.z, abs=1e-10)
    # the frame stays orthonormal and the rod inextensible: |x'| = 1 is d3 of a rotation
    np.testing.assert_allclose(np.einsum("nji,njk->nik", c.R, c.R), np.broadcast_to(np.eye(3), c.R.shape), atol=1e-12)


# -- (e) reversal symmetry ------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["iso1", "ribbon"])
def test_one_perversion_state_is_mirror_symmetric(name):
    # (x, d1, d2, d3)(L - s) = (P x + z e3, P d1, P d2, -P d3)(s) with P the mirror x3 -> -x3:
    # a symmetry of the equations for tau0 = 0 (kappa3 -> -kappa3) and of the clamps
    c = _case(name)
    Xr, Rr = c.X[::-1], c.R[::-1]
    np.testing.assert_allclose(Xr[:, 0:3], c.X[:, 0:3] @ MIRROR + c.z * E3, atol=1e-9)
    np.testing.assert_allclose(Rr, MIRROR @ c.R @ np.diag([1.0, 1.0, -1.0]), atol=1e-9)
    np.testing.assert_allclose(Xr[:, 10:13], c.X[:, 10:13] * [1.0, 1.0, -1.0], atol=1e-9)
    np.testing.assert_allclose(Xr[:, 7:10], c.X[:, 7:10] * [-1.0, -1.0, 1.0], atol=1e-9)
    # the symmetric state's end force is axial: n = -P n
    np.testing.assert_allclose(c.sol.end_reactions()["force_L"][:2], 0.0, atol=1e-9)


def test_two_perversion_state_is_half_turn_symmetric():
    # (x, d1, d2, d3)(L - s) = (Q x + z e3, -Q d1, Q d2, -Q d3)(s), Q the half turn about e2
    c = _case("iso2")
    Xr, Rr = c.X[::-1], c.R[::-1]
    np.testing.assert_allclose(Xr[:, 0:3], c.X[:, 0:3] @ HALF_TURN + c.z * E3, atol=1e-9)
    np.testing.assert_allclose(Rr, HALF_TURN @ c.R @ np.diag([-1.0, 1.0, -1.0]), atol=1e-9)
    np.testing.assert_allclose(Xr[:, 10:13], c.X[:, 10:13] * [1.0, -1.0, 1.0], atol=1e-9)


# -- (f) perversions ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_perversion_count_from_centerline_torsion(name):
    c = _case(name)
    s, tau = centerline_torsion(c)
    decided = np.abs(tau) > 0.2 * np.median(np.abs(tau))  # a graze of zero is not a perversion
    sign = np.sign(tau[decided])
    changes = int(np.sum(sign[1:] != sign[:-1]))
    assert changes == c.perversions
    assert c.sol.perversions == changes
    # the segments' handedness is the sign of the torsion's mean over them (not its value at one
    # point: at z = 0.4 L the torsion grazes zero, -0.005, in the middle of each helix)
    for seg in c.sol.segments:
        inside = (s > seg.start) & (s < seg.end)
        assert seg.handedness == int(np.sign(np.mean(tau[inside])))


# -- curvature and thickness ----------------------------------------------------------------------
def own_max_curvature(case):
    s = case.s
    kappa = np.hypot(*case.X[:, 10:12].T)
    i = int(np.argmax(kappa))
    if i in (0, s.size - 1):
        return float(kappa[i])
    r = minimize_scalar(lambda q: -math.hypot(*case.sol.state(q)[10:12]), bounds=(s[i - 1], s[i + 1]),
                        method="bounded", options={"xatol": 1e-11})
    return float(max(-r.fun, kappa[i]))


def own_contact_distance(case, points=801):
    """The closest double-critical pair: interior local minima of |x(s1) - x(s2)| on a grid, away
    from the diagonal, refined by Nelder-Mead; inf when there is none."""
    s = np.linspace(0.0, case.L, points)
    x = case.sol.centerline(s)
    D = np.linalg.norm(x[:, None] - x[None], axis=2)
    n = points
    core = D[1:-1, 1:-1]
    nb = np.min([D[1 + a:n - 1 + a, 1 + b:n - 1 + b] for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0)],
                axis=0)
    I, J = np.nonzero((core < nb) & (np.abs(np.subtract.outer(s[1:-1], s[1:-1])) > 1.0))
    if I.size == 0:
        return math.inf
    k = int(np.argmin(core[I, J]))
    start = np.array([s[I[k] + 1], s[J[k] + 1]])

    def dist(q):
        a, b = np.clip(q, 0.0, case.L)
        return float(np.linalg.norm(case.sol.centerline(a) - case.sol.centerline(b)))

    r = minimize(dist, start, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14})
    return float(r.fun)


@pytest.mark.parametrize("name", ALL)
def test_max_curvature_by_own_search(name):
    c = _case(name)
    assert c.sol.max_curvature == pytest.approx(own_max_curvature(c), rel=1e-8)


@pytest.mark.parametrize("name", ["iso1", "close"])
def test_max_diameter_by_brute_force(name):
    c = _case(name)
    th = c.sol.max_diameter()
    curv = 2.0 / own_max_curvature(c)
    contact = own_contact_distance(c)
    assert th.curvature_diameter == pytest.approx(curv, rel=1e-8)
    if math.isinf(contact):
        assert math.isinf(th.contact_diameter) or th.contact_diameter > curv
    else:
        assert th.contact_diameter == pytest.approx(contact, rel=1e-8)
    assert th.diameter == pytest.approx(min(curv, contact), rel=1e-8)
    assert c.sol.self_intersection() is None  # the closest pair is far apart (contact > 0)
    assert contact > 0.1


# -- the straight rod's critical tensions -----------------------------------------------------------
# Linearised at the straight state (F = T e3, kappa = 0), with theta the small rotation and tau0 = 0,
# the clamped problem splits: (kappa1, F2, theta1, x2) has kappa1'' = T kappa1 and no nonzero
# solution; (kappa2, kappa3, F1, theta2, theta3, x1) gives Gamma kappa3' = -K kappa2,
# F1 = (T Gamma / K) kappa3 + C, kappa3'' = -omega^2 kappa3 + const with
# omega^2 = (K^2 - Gamma T) / (Gamma Lambda), and the three end conditions theta2 = theta3 = x1 = 0
# at s = L have the determinant L (L sin(omega L) - 2 (1 - cos(omega L)) / omega): the critical
# tensions are T = K^2 / Gamma - Lambda omega^2 with omega L / 2 = pi j (kappa3 = sin(omega s): odd
# about L/2, the mirror-symmetric one-perversion branch) or tan(omega L / 2) = omega L / 2
# (kappa3 = cos(omega (s - L/2)) - cos(omega L / 2): even, the half-turn-symmetric branch).
def closed_form_critical(problem):
    """The three largest critical tensions and their omega (tau0 = 0), largest first."""
    u1 = brentq(lambda u: math.tan(u) - u, math.pi + 0.1, 1.5 * math.pi - 1e-12, xtol=1e-15)
    L, rod = problem.L, problem.rod
    omegas = [2 * math.pi / L, 2 * u1 / L, 4 * math.pi / L]
    return [rod.K**2 / rod.Gamma - rod.Lambda * w**2 for w in omegas], omegas


@pytest.mark.parametrize(("rod", "turns"), [(ISO, 3), (ISO, 10), (tendril.Rod(K=1.3, Lambda=2.0, Gamma=0.3), 3)])
def test_critical_tensions_closed_form(rod, turns):
    p = ClampedRod(rod, turns=turns)
    ct = tendril.finite.critical_tensions(p, 3)
    Tcf, _ = closed_form_critical(p)
    assert [c.tension for c in ct] == pytest.approx(Tcf, rel=1e-12)
    assert [c.symmetry for c in ct] == ["symmetric", "antisymmetric", "symmetric"]
    # towards the infinite rod: K^2/Gamma - T1 = Lambda (2 pi / L)^2 = Lambda K^2 / N^2
    assert rod.K**2 / rod.Gamma - ct[0].tension == pytest.approx(rod.Lambda * rod.K**2 / turns**2, rel=1e-10)
    # the straight state at z = L is returned at the branch's critical tension
    assert solve_clamped(p, z=p.L, perversions=2).tension == pytest.approx(Tcf[1], rel=1e-12)


def test_critical_modes_closed_form():
    p = ClampedRod(ISO, turns=3)
    ct = tendril.finite.critical_tensions(p, 2)
    _, (w1, w2, _) = closed_form_critical(p)
    h = 0.5 * p.L
    # (kappa3, kappa3') of the two modes, up to a factor
    shapes = [(w1, lambda s: np.sin(w1 * s), lambda s: w1 * np.cos(w1 * s)),
              (w2, lambda s: np.cos(w2 * (s - h)) - math.cos(w2 * h), lambda s: -w2 * np.sin(w2 * (s - h)))]
    for c, (_, k3, dk3) in zip(ct, shapes, strict=True):
        kappa = c.mode[:, 7:10]  # (kappa1, kappa2, kappa3) among the TRANSVERSE columns
        ref3 = k3(c.s)
        a = float(np.dot(kappa[:, 2], ref3) / np.dot(ref3, ref3))
        scale = float(np.max(np.abs(kappa)))
        np.testing.assert_allclose(kappa[:, 2], a * ref3, atol=1e-10 * scale)
        np.testing.assert_allclose(kappa[:, 1], -(ISO.Gamma / ISO.K) * a * dk3(c.s), atol=1e-10 * scale)
        np.testing.assert_allclose(kappa[:, 0], 0.0, atol=1e-10 * scale)


def spectral_critical(problem, n=60):
    """Critical tensions with tau0 by Chebyshev collocation of the linearised clamped problem
    (Driscoll & Hale's rectangular collocation: the ODE at n - 1 first-kind points, the 10 clamp
    conditions as rows): the finite real eigenvalues T of (D - A0) Z = T A1 Z, largest first."""
    L, rod = problem.L, problem.rod
    K, Lam, G, t0 = rod.K, rod.Lambda, rod.Gamma, rod.tau0
    k = np.arange(n)
    x = np.cos(np.pi * k / (n - 1))
    c = np.where((k == 0) | (k == n - 1), 2.0, 1.0) * (-1.0) ** k
    dX = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dX + np.eye(n))
    D -= np.diag(D.sum(axis=1))
    D *= -2.0 / L  # s = L (1 - x) / 2
    y = np.cos(np.pi * (np.arange(n - 1) + 0.5) / (n - 1))
    wb = (-1.0) ** k * np.where((k == 0) | (k == n - 1), 0.5, 1.0)
    W = wb[None, :] / (y[:, None] - x[None, :])
    P = W / W.sum(axis=1)[:, None]
    # Z = (theta1, theta2, theta3, x1, x2, kappa1, kappa2, kappa3, F1, F2)
    A0, A1 = np.zeros((10, 10)), np.zeros((10, 10))
    A0[0, 5] = A0[1, 6] = A0[2, 7] = 1.0  # theta' = kappa
    A0[3, 1], A0[4, 0] = 1.0, -1.0  # x' = theta x e3
    A0[5, 9], A0[5, 6] = 1.0, G * t0  # kappa1' = F2 + Gamma tau0 kappa2 (moment balance at M0 = (-K, 0, -Gamma tau0))
    A0[6, 7], A0[6, 5], A0[6, 8] = K / Lam, -G * t0 / Lam, -1.0 / Lam
    A0[7, 6] = -K / G
    A1[8, 6], A1[9, 5] = -1.0, 1.0  # F1' = -T kappa2, F2' = T kappa1
    bc = np.zeros((10, 10 * n))
    for comp in range(5):  # theta = x1 = x2 = 0 at s = 0 (x = 1, index 0) and s = L (index n - 1)
        bc[comp, comp * n] = 1.0
        bc[5 + comp, comp * n + n - 1] = 1.0
    A = np.vstack([np.kron(np.eye(10), P @ D) - np.kron(A0, P), bc])
    B = np.vstack([np.kron(A1, P), np.zeros((10, 10 * n))])
    ev = scipy.linalg.eigvals(A, B)
    ok = np.isfinite(ev) & (np.abs(ev.imag) < 1e-8) & (ev.real > 0)
    return np.sort(ev.real[ok])[::-1]


def test_critical_tensions_with_intrinsic_twist_by_spectral_collocation():
    p = ClampedRod(TWISTED, turns=3)
    ct = tendril.finite.critical_tensions(p, 3)
    T48, T64 = spectral_critical(p, 48)[:3], spectral_critical(p, 64)[:3]
    np.testing.assert_allclose(T64, T48, rtol=1e-11)  # converged
    np.testing.assert_allclose([c.tension for c in ct], T64, rtol=1e-10)
    # intrinsic twist moves the thresholds: not the closed form of tau0 = 0
    assert abs(ct[0].tension - closed_form_critical(p)[0][0]) > 1e-4


# -- controls and meshes ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["iso1", "twisted"])
def test_force_control_returns_the_same_state(name):
    c = _case(name)
    back = solve_clamped(c.sol.problem, tension=c.sol.tension, guess=c.sol)
    assert back.z == pytest.approx(c.z, abs=1e-8)
    np.testing.assert_allclose(back.state(c.s[::40]), c.X[::40], atol=1e-8)


def test_a_finer_mesh_gives_the_same_state():
    c = _case("iso2")
    fine = solve_clamped(c.sol.problem, z=c.z, guess=c.sol, intervals=2 * (c.sol.s.size - 1) + 14)
    assert fine.tension == pytest.approx(c.sol.tension, abs=1e-9)
    mid = 0.5 * c.L
    assert np.hypot(*fine.state(mid)[10:12]) == pytest.approx(np.hypot(*c.sol.state(mid)[10:12]), abs=1e-9)
    np.testing.assert_allclose(fine.state(c.s[::40]), c.X[::40], atol=1e-9)
