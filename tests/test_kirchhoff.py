import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from tendril import R1, R1R2, R2, Rod, first_integrals, jacobian, rhs

rods = st.builds(Rod, K=st.floats(0.2, 5.0), Lambda=st.floats(0.2, 5.0), Gamma=st.floats(0.2, 1.3),
                 tau0=st.floats(-1.0, 1.0))
states = st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6).map(np.array)


def test_rhs_is_paper_26_31():
    rod = Rod(K=1.3, Lambda=0.7, Gamma=0.8)
    F1, F2, F3, k1, k2, k3 = X = np.array([0.3, -0.2, 0.9, 0.5, 0.4, -0.6])
    K, L, G = 1.3, 0.7, 0.8
    expected = [F2 * k3 - F3 * k2, F3 * k1 - F1 * k3, F1 * k2 - F2 * k1, F2 + (L - G) * k3 * k2,
                -(F1 + (1 - G) * k3 * k1 - K * k3) / L, ((1 - L) * k1 * k2 - K * k2) / G]
    np.testing.assert_allclose(rhs(X, rod), expected, rtol=1e-15)


def test_vectorised_shapes():
    rod = Rod()
    X = np.random.default_rng(0).normal(size=(4, 3, 6))
    assert rhs(X, rod).shape == (4, 3, 6)
    assert jacobian(X, rod).shape == (4, 3, 6, 6)
    assert first_integrals(X, rod).shape == (4, 3, 3)
    np.testing.assert_array_equal(rhs(X, rod)[2, 1], rhs(X[2, 1], rod))
    with pytest.raises(ValueError, match="shape"):
        rhs(np.zeros(5), rod)


@settings(max_examples=40, deadline=None)
@given(rods, states)
def test_jacobian_matches_central_differences(rod, X):
    h = 1e-6
    fd = np.stack([(rhs(X + h * e, rod) - rhs(X - h * e, rod)) / (2 * h) for e in np.eye(6)], axis=-1)
    np.testing.assert_allclose(jacobian(X, rod), fd, atol=1e-7 * (1 + np.abs(fd).max()))


@settings(max_examples=40, deadline=None)
@given(rods, states)
def test_first_integrals_have_zero_derivative_along_the_flow(rod, X):
    h = 1e-6
    grad = np.stack([(first_integrals(X + h * e, rod) - first_integrals(X - h * e, rod)) / (2 * h)
                     for e in np.eye(6)], axis=-1)
    dI = grad @ rhs(X, rod)
    np.testing.assert_allclose(dI, 0.0, atol=1e-7 * (1 + np.abs(grad).max()))


def _flow(rod, X0, s1):
    sol = solve_ivp(lambda s, X: rhs(X, rod), (0.0, s1), X0, method="DOP853", rtol=1e-13, atol=1e-13)
    return sol


def test_first_integrals_conserved_along_trajectory():
    rod = Rod(K=1.0, Lambda=0.6, Gamma=0.9, tau0=0.2)
    X0 = np.array([0.2, -0.1, 1.0, 0.7, 0.1, 0.3])
    sol = _flow(rod, X0, 40.0)
    I = first_integrals(sol.y.T, rod)
    assert np.abs(I - I[0]).max() < 1e-10


@pytest.mark.parametrize("R", [R1, R2])
def test_reversors(R):
    # If X(s) solves (22), R X(-s) solves it too (eqs. (32)-(33), tau0 = 0):
    # flowing R X(s1) forward by s1 must land on R X(0).
    rod = Rod(K=1.2, Lambda=0.8, Gamma=0.75)
    X0 = np.array([0.3, 0.2, 1.1, 0.5, -0.4, 0.2])
    X1 = _flow(rod, X0, 3.0).y[:, -1]
    back = _flow(rod, R(X1), 3.0).y[:, -1]
    np.testing.assert_allclose(back, R(X0), atol=1e-10)
    np.testing.assert_allclose(R(R(X0)), X0)


def test_R1R2_is_a_symmetry():
    rod = Rod(K=1.2, Lambda=0.8, Gamma=0.75)
    X0 = np.array([0.3, 0.2, 1.1, 0.5, -0.4, 0.2])
    np.testing.assert_allclose(rhs(R1R2(X0), rod), R1R2(rhs(X0, rod)), atol=1e-15)
