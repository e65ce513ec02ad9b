"""The 13-component clamped-rod model (x, q, F, kappa): its right-hand side against the 6-D Kirchhoff
system, its Jacobians (NumPy and compiled) against finite differences, its invariants, the straight
state, and the clamp boundary conditions."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tendril import Rod, rhs
from tendril.model import clamped as cm
from tendril.numerics.bc import ClampedEnds
from tendril.numerics.kernels.clamped import clamped_jac, clamped_rhs
from tendril.numerics.system import kernel_params

RODS = [Rod(), Rod(K=1.3, Lambda=0.4, Gamma=0.2, tau0=0.7), Rod(K=0.8, Lambda=3.0, Gamma=1.1, tau0=-0.4)]


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, 13))
    X[:, 3:7] /= np.linalg.norm(X[:, 3:7], axis=1)[:, None]
    return X


@pytest.mark.parametrize("rod", RODS)
def test_force_curvature_part_is_the_kirchhoff_system(rod):
    X = _random_states(20)
    assert np.array_equal(cm.rhs(X, rod)[:, 7:13], rhs(X[:, 7:13], rod))


@pytest.mark.parametrize("rod", RODS)
def test_frame_equations(rod):
    """q' = q (0, kappa)/2 gives R' = R [kappa]_x (d_i' = kappa x d_i, eq. (3)) and x' = d3 (eq. (2))."""
    X = _random_states(10, 1)
    dX = cm.rhs(X, rod)
    R = cm.rotation_matrix(X[:, 3:7])
    eps = 1e-6
    dR = (cm.rotation_matrix(X[:, 3:7] + eps * dX[:, 3:7]) - cm.rotation_matrix(X[:, 3:7] - eps * dX[:, 3:7])) / (2 * eps)
    k = X[:, 10:13]
    hat = np.zeros((10, 3, 3))
    hat[:, 0, 1], hat[:, 0, 2], hat[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    hat -= np.transpose(hat, (0, 2, 1))
    assert np.allclose(dR, R @ hat, atol=1e-8)
    assert np.allclose(dX[:, 0:3], R[:, :, 2], atol=1e-14)
    # |q| is conserved: q . q' = 0 exactly
    assert np.max(np.abs(np.sum(X[:, 3:7] * dX[:, 3:7], axis=1))) < 1e-15


@pytest.mark.parametrize("rod", RODS)
def test_jacobians_against_finite_differences_and_the_compiled_kernel(rod):
    X = _random_states(5, 2)
    J = cm.jacobian(X, rod)
    h = 1e-6
    for i in range(5):
        Jfd = np.empty((13, 13))
        for j in range(13):
            e = np.zeros(13)
            e[j] = h
            Jfd[:, j] = (cm.rhs(X[i] + e, rod) - cm.rhs(X[i] - e, rod)) / (2 * h)
        assert np.allclose(J[i], Jfd, atol=1e-8)
        out, Jk = np.empty(13), np.empty((13, 13))
        p = kernel_params(rod)
        clamped_rhs(X[i], np.zeros(13), p, out)
        clamped_jac(X[i], np.zeros(13), p, Jk)
        assert np.allclose(out, cm.rhs(X[i], rod), rtol=1e-14, atol=1e-14)
        assert np.allclose(Jk, J[i], rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("rod", RODS)
@pytest.mark.parametrize("T", [-2.0, 0.0, 0.7, 5.0])
def test_straight_state_is_an_equilibrium_for_every_tension(rod, T):
    s = np.linspace(0.0, 7.0, 9)
    X = cm.straight_state(s, T)
    dX = cm.rhs(X, rod)
    expect = np.zeros_like(X)
    expect[:, 2] = 1.0  # x' = e3, everything else constant
    assert np.array_equal(dX, expect)
    assert np.array_equal(cm.spatial_force(X), np.tile([0.0, 0.0, T], (9, 1)))


@pytest.mark.parametrize("rod", RODS[1:])
def test_wrench_and_first_integrals_are_conserved(rod):
    """n = R F and m + x x n are constant (eqs. (17)-(18)), and so are |F|^2, F . M (eqs. (24)-(25))."""
    X0 = _random_states(1, 3)[0] * np.r_[np.ones(7), 0.3 * np.ones(6)]
    X0[3:7] /= np.linalg.norm(X0[3:7])
    sol = solve_ivp(lambda s, y: cm.rhs(y, rod), (0.0, 6.0), X0, rtol=1e-12, atol=1e-12, method="DOP853",
                    dense_output=True)
    Y = sol.sol(np.linspace(0, 6, 50)).T
    W = cm.wrench_drift(Y, rod)
    assert np.max(np.ptp(W, axis=0)) < 1e-9
    assert np.max(np.abs(np.linalg.norm(Y[:, 3:7], axis=1) - 1)) < 1e-10


def test_axis_quaternion_and_products():
    q = cm.axis_quaternion(0.25)
    R = cm.rotation_matrix(q)
    assert np.allclose(R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    a, b = _random_states(2, 4)[:, 3:7]
    assert np.allclose(cm.rotation_matrix(cm.quat_mul(a, b)), cm.rotation_matrix(a) @ cm.rotation_matrix(b))
    assert np.allclose(cm.quat_mul(a, cm.quat_conj(a)), [1, 0, 0, 0])


@pytest.mark.parametrize("control", ["z", "tension", "rotation"])
def test_clamp_conditions_and_their_derivatives(control):
    bc = ClampedEnds(control, z=3.0, tension=0.8, rotation=0.3)
    Y = _random_states(2, 5)
    rl, BL = bc.left(Y[0])
    assert rl.shape == (7,) and BL.shape == (7, 13)
    rr, BR = bc.right(Y[1])
    assert rr.shape == (6,) and BR.shape == (6, 13)
    h = 1e-6
    Jfd = np.empty((6, 13))
    for j in range(13):
        e = np.zeros(13)
        e[j] = h
        Jfd[:, j] = (bc.right(Y[1] + e)[0] - bc.right(Y[1] - e)[0]) / (2 * h)
    assert np.allclose(BR, Jfd, atol=1e-8)
    dp = (bc.at(bc.value + h).right(Y[1])[0] - bc.at(bc.value - h).right(Y[1])[0]) / (2 * h)
    assert np.allclose(bc.right_dp(Y[1]), dp, atol=1e-8)
    # the clamped end itself satisfies them: on the axis at z (or with axial force T), frame rotated by 2 pi n
    end = np.zeros(13)
    end[2] = 3.0
    end[3:7] = cm.axis_quaternion(0.3)
    end[9] = 0.8
    assert np.max(np.abs(bc.right(end)[0])) < 1e-15
    start = cm.straight_state(0.0, 1.0)
    assert np.max(np.abs(bc.left(start)[0])) == 0.0
