"""Frame and centerline (tendril.frame): closed-form helices (37), an exact rotating frame, the
reference perversion (perversion.json) when tendril.perversion exists."""

import math

import numpy as np
import pytest
from scipy.stats import linregress

from tendril import ParameterError, Rod
from tendril.frame import HelixOrbit, arclength_grid, default_half_length, rod_shape
from tendril.orbit import RodOrbit

ROD = Rod()


def helix37(kappa: float, tau: float, s: np.ndarray) -> np.ndarray:
    """Eq. (37); for tau < 0 the curve traced with d3 . e3 > 0 is the mirror image y -> -y of
    the tau > 0 one (the same left-handed helix, with the axis pointing along F)."""
    lam = math.hypot(kappa, tau)
    r = kappa / lam**2
    x = np.stack([r * np.cos(lam * s), r * np.sin(lam * s), abs(tau) * s / lam], axis=1)
    if tau < 0:
        x[:, 1] *= -1
    return x


@pytest.mark.parametrize("T", [0.05, 0.5, 1.2, 1.3])
@pytest.mark.parametrize("hand", ["right", "left"])
def test_helix_is_eq37(T, hand):
    orbit = HelixOrbit(ROD, T, handedness=hand)
    k, t = orbit.state[3], orbit.state[5]
    s = np.linspace(-60.0, 80.0, 1401)
    sh = rod_shape(orbit, s)
    np.testing.assert_allclose(sh.x, helix37(k, t, s), rtol=0, atol=1e-11)
    assert sh.orthonormality_error <= 1e-12
    assert sh.force_drift <= 1e-12
    assert sh.moment_drift <= 1e-11
    # d_i . e3 = F_i/|F| (the axis is the direction of the force)
    np.testing.assert_allclose(sh.d[:, :, 2], sh.states[:, :3] / np.linalg.norm(sh.states[:, :3], axis=1)[:, None],
                               atol=1e-13)
    assert np.all(sh.handedness == (1 if hand == "right" else -1))
    np.testing.assert_allclose(sh.torsion, t, atol=1e-14)


def test_helix_radius_and_pitch_against_references(statics_ref, perversion_ref):
    h = statics_ref["asymptotic_helix"][0]
    lam2 = h["curvature"] ** 2 + h["torsion"] ** 2
    sh = rod_shape(HelixOrbit(ROD, h["tension"]), np.linspace(-20, 20, 401))
    np.testing.assert_allclose(sh.axis_distance, h["curvature"] / lam2, rtol=1e-10)
    c = perversion_ref["centerline"]
    orbit = HelixOrbit(ROD, mu=perversion_ref["mu"])
    turn = 2 * math.pi / math.hypot(perversion_ref["helix"]["curvature"], perversion_ref["helix"]["torsion"])
    s = np.array([-3.0, -3.0 + turn, 10.0, 10.0 + turn, 10 + 5 * turn])
    sh = rod_shape(orbit, s)
    np.testing.assert_allclose(sh.axis_distance, c["helix_radius"], rtol=1e-9)
    assert sh.x[1, 2] - sh.x[0, 2] == pytest.approx(c["helix_pitch"], rel=1e-9)
    assert sh.x[4, 2] - sh.x[2, 2] == pytest.approx(5 * c["helix_pitch"], rel=1e-9)
    np.testing.assert_allclose(sh.x[1, :2], sh.x[0, :2], atol=1e-10)  # one turn: back over the same point
    assert (sh.x[4, 2] - sh.x[2, 2]) / (5 * turn) == pytest.approx(c["axial_speed_far"], rel=1e-9)


class ExactFrame(RodOrbit):
    """Not a rod equilibrium: R(s) = Rz(phi) Rx(theta) with known body curvature
    kappa = (theta', phi' sin theta, phi' cos theta) (from R^T R' = [kappa]_x) and F = R^T e3."""

    rod = ROD
    helix = None

    @staticmethod
    def angles(s):
        return (0.7 * np.sin(0.8 * s) + 0.3 * s, 0.5 * s + 0.4 * np.cos(1.3 * s),
                0.56 * np.cos(0.8 * s) + 0.3, 0.5 - 0.52 * np.sin(1.3 * s))

    def R(self, s):
        th, ph, _, _ = self.angles(np.atleast_1d(np.asarray(s, float)))
        c, sn, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
        z, o = np.zeros_like(th), np.ones_like(th)
        Rx = np.stack([np.stack([o, z, z], -1), np.stack([z, c, -sn], -1), np.stack([z, sn, c], -1)], -2)
        Rz = np.stack([np.stack([cp, -sp, z], -1), np.stack([sp, cp, z], -1), np.stack([z, z, o], -1)], -2)
        return Rz @ Rx

    def evaluate(self, s):
        s = np.asarray(s, float)
        th, ph, dth, dph = self.angles(s)
        F = self.R(s.ravel())[:, 2, :].reshape(s.shape + (3,))  # R^T e3
        return np.concatenate([F, np.stack([dth, dph * np.sin(th), dph * np.cos(th)], -1)], -1)


@pytest.fixture(scope="module")
def exact():
    o = ExactFrame()
    s = np.linspace(-10, 10, 21)
    R0T = o.R(0.0)[0].T
    R = np.einsum("ij,njk->nik", R0T, o.R(s))  # the frame started at d_i(0) = e_i
    nodes, weights = np.polynomial.legendre.leggauss(40)  # exact to rounding on each unit piece

    def piece(a, b):  # int_a^b d3 ds
        u = 0.5 * (a + b) + 0.5 * (b - a) * nodes
        return 0.5 * (b - a) * np.einsum("k,kij->ij", weights, np.einsum("ij,njk->nik", R0T, o.R(u)))[:, 2]

    steps = np.array([piece(a, b) for a, b in zip(s[:-1], s[1:], strict=True)])
    x = np.concatenate([[np.zeros(3)], np.cumsum(steps, axis=0)])
    x -= x[10]  # x(0) = 0
    return o, s, R, x


def test_sixth_order_convergence_against_exact_frame(exact):
    o, s, R, x = exact
    hs = np.array([0.2, 0.1, 0.05])
    ef, ex = [], []
    for h in hs:
        sh = rod_shape(o, s, max_step=h, place=False)
        ef.append(np.abs(np.transpose(sh.d, (0, 2, 1)) - R).max())
        ex.append(np.abs(sh.x - x).max())
        assert sh.orthonormality_error <= 1e-14
    assert ef[-1] < 1e-10 and ex[-1] < 1e-10
    assert 5.0 <= linregress(np.log(hs), np.log(ef)).slope <= 7.0
    assert 5.0 <= linregress(np.log(hs), np.log(ex)).slope <= 7.0


def test_placement_puts_force_on_e3(exact):
    o, s, _, _ = exact
    sh = rod_shape(o, s)
    F = sh.states[:, :3]
    np.testing.assert_allclose(sh.d[:, :, 2], F / np.linalg.norm(F, axis=1)[:, None], atol=1e-10)
    np.testing.assert_allclose(sh.force, [0, 0, 1], atol=1e-15)
    assert sh.x[10, 2] == pytest.approx(0.0, abs=1e-15)  # x(0) at z = 0


def test_grids_agree_and_long_rods_stay_orthonormal():
    orbit = HelixOrbit(ROD, 0.3)
    fine = rod_shape(orbit, np.linspace(-50, 50, 10001))
    coarse = rod_shape(orbit, np.linspace(-50, 50, 11))
    np.testing.assert_allclose(coarse.x, fine.x[::1000], atol=1e-11)
    np.testing.assert_allclose(coarse.d, fine.d[::1000], atol=1e-12)
    long = rod_shape(orbit, np.array([-5000.0, 5000.0]))
    assert long.orthonormality_error <= 1e-12
    np.testing.assert_allclose(long.axis_distance, orbit.helix.radius, rtol=1e-9)


def test_one_sided_and_scalar_grids():
    orbit = HelixOrbit(ROD, 0.7)
    full = rod_shape(orbit, np.linspace(-4, 4, 9))
    neg = rod_shape(orbit, np.linspace(-4, -1, 4))
    pos = rod_shape(orbit, 2.5)
    np.testing.assert_allclose(neg.x, full.x[:4], atol=1e-13)
    assert pos.x.shape == (1, 3) and pos.s.tolist() == [2.5]
    np.testing.assert_allclose(pos.x[0], helix37(orbit.state[3], orbit.state[5], np.array([2.5]))[0], atol=1e-13)


def test_interpolate_and_resample():
    orbit = HelixOrbit(ROD, 0.9, handedness="left")
    sh = rod_shape(orbit, np.linspace(-10, 10, 201))
    mid = np.linspace(-9.95, 9.95, 37)
    x, dx, d2x = sh.interpolate(mid)
    k, t = orbit.state[3], orbit.state[5]
    np.testing.assert_allclose(x, helix37(k, t, mid), atol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(dx, axis=1), 1.0, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(d2x, axis=1), k, atol=1e-6)  # |x''| = curvature
    again = sh.resample(mid)
    np.testing.assert_allclose(again.x, x, atol=1e-10)
    with pytest.raises(ParameterError, match="s must lie"):
        sh.interpolate([11.0])


def test_windows_and_bad_input():
    orbit = HelixOrbit(ROD, 0.5)
    lam = math.hypot(orbit.state[3], orbit.state[5])
    assert default_half_length(orbit, 2) == pytest.approx(4 * math.pi / lam)
    g = arclength_grid(orbit, ds=0.1)
    assert g[0] == -g[-1] and np.diff(g).max() <= 0.1 + 1e-12
    for bad in ([1.0, 0.5], [0.0, np.nan], []):
        with pytest.raises(ParameterError, match="s must"):
            rod_shape(orbit, bad)
    with pytest.raises(ParameterError, match="max_step"):
        rod_shape(orbit, [0.0, 1.0], max_step=0.0)
    with pytest.raises(ParameterError, match="handedness"):
        HelixOrbit(ROD, 0.5, handedness="up")


# --- the perversion (tendril.perversion, written by another helper) ---------------------------

def _perversion(**kw):
    from tendril.perversion import solve_perversion

    return solve_perversion(ROD, **kw)


@pytest.fixture(scope="module")
def perversion_shape(perversion_ref):
    p = _perversion(mu=perversion_ref["mu"])
    S = default_half_length(p, turns=4)
    return p, rod_shape(p, np.linspace(-S, S, 4001))


def test_perversion_frame_and_symmetry(perversion_shape):
    p, sh = perversion_shape
    assert sh.orthonormality_error <= 1e-12
    assert sh.force_drift <= 1e-8 and sh.moment_drift <= 1e-7
    i0 = sh.s.size // 2
    assert sh.s[i0] == 0.0
    np.testing.assert_allclose(sh.x[i0, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(sh.d[i0, 2], [0, 0, 1], atol=1e-9)  # F = (0, 0, T) at the symmetry point
    # mirror symmetry about the plane z = 0 through x(0) (NUMERICS.md)
    np.testing.assert_allclose(sh.x[::-1], sh.x * [1, 1, -1], atol=1e-8)


def test_perversion_tails_are_the_coaxial_helices(perversion_shape, perversion_ref):
    p, sh = perversion_shape
    c = perversion_ref["centerline"]
    turn = 2 * math.pi / math.hypot(perversion_ref["helix"]["curvature"], perversion_ref["helix"]["torsion"])
    far = np.abs(sh.s) >= sh.s[-1] - turn
    np.testing.assert_allclose(sh.axis_distance[far], c["helix_radius"], rtol=1e-7)
    ends = rod_shape(p, np.array([-sh.s[-1], -sh.s[-1] + turn, sh.s[-1] - turn, sh.s[-1]]))
    for a, b in ((0, 1), (2, 3)):
        assert ends.x[b, 2] - ends.x[a, 2] == pytest.approx(c["helix_pitch"], rel=1e-7)


def test_perversion_axial_length_excess(perversion_shape, perversion_ref):
    p, sh = perversion_shape
    c, h = perversion_ref["centerline"], perversion_ref["helix"]
    speed = h["torsion"] / math.hypot(h["curvature"], h["torsion"])  # tau/lambda to 16 digits
    assert speed == pytest.approx(c["axial_speed_far"], abs=1e-10)
    excess = sh.axial_length - (sh.s[-1] - sh.s[0]) * speed
    assert excess == pytest.approx(c["axial_length_excess_vs_helix"], abs=2e-8)
