"""The compiled kernels against the model they compile: the deviation right-hand side and its
Jacobian against :func:`tendril.rhs` / :func:`tendril.jacobian` (including the intrinsic twist
tau0), the level set against :func:`tendril.first_integrals`, to round-off."""

import numpy as np
import pytest

from tendril import Rod, first_integrals, helix_state, jacobian, rhs
from tendril.numerics import kernels as kn
from tendril.numerics.system import KirchhoffSystem, kernel_params

RODS = [Rod(), Rod(K=1.3, Lambda=0.6, Gamma=0.9, tau0=0.4), Rod(K=0.8, Lambda=1.7, Gamma=0.5, tau0=-0.7)]


def _fixed_point(rod: Rod) -> np.ndarray:
    """A helix state of ``rod``, eqs. (35)-(36) with tau0 (the deviation kernels expand about a fixed point)."""
    X = helix_state(rod, 0.6 * rod.K, 0.45)
    assert np.max(np.abs(rhs(X, rod))) < 1e-14
    return X


@pytest.mark.parametrize("rod", RODS, ids=["paper", "twisted+", "twisted-"])
def test_deviation_rhs_and_jacobian_match_the_model(rod):
    rng = np.random.default_rng(7)
    Xs = _fixed_point(rod)
    p = kernel_params(rod)
    for _ in range(20):
        Y = rng.normal(scale=0.5, size=6)
        Z = rng.normal(size=6)
        out = np.empty(12)
        kn.dev_rhs(np.concatenate([Y, Z]), Xs, p, 1, out)
        X = Xs + Y
        scale = 1.0 + np.max(np.abs(X)) ** 2
        np.testing.assert_allclose(out[:6], rhs(X, rod), rtol=0, atol=1e-14 * scale)
        np.testing.assert_allclose(out[6:], jacobian(X, rod) @ Z, rtol=0, atol=1e-14 * scale * np.max(np.abs(Z)))
        J = np.empty((6, 6))
        kn.jac_dev(Y, Xs, p, J)
        np.testing.assert_allclose(J, jacobian(X, rod), rtol=0, atol=1e-15 * scale)
        dI = kn.level_set_deviation(Xs, p, Y[None, :])[0]
        np.testing.assert_allclose(dI, first_integrals(X, rod) - first_integrals(Xs, rod), rtol=0,
                                   atol=1e-14 * scale)


def test_system_object_wraps_the_kernel():
    rod = RODS[1]
    sysm = KirchhoffSystem(rod, _fixed_point(rod))
    Y = np.array([[0.1, -0.2, 0.05, 0.3, -0.1, 0.2], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(sysm.rhs(Y), rhs(sysm.reference + Y, rod), atol=1e-14)
    with pytest.raises(ValueError):
        sysm.reference[0] = 1.0  # read-only


@pytest.mark.parametrize("n", [3, 8, 24])
def test_kept_lu_factors_solve_with_pivoting(n):
    """The stage-matrix factors kept by the Gauss kernels (``_lu_factor_solve``, getrf's convention)
    solve new right-hand sides (``_lu_apply``) as numpy.linalg.solve does, also where partial pivoting
    reorders the rows (random matrices without a dominant diagonal)."""
    from tendril.numerics.kernels import collocation as kc

    rng = np.random.default_rng(n)
    swapped = 0
    for _ in range(20):
        A, b = rng.standard_normal((n, n)), rng.standard_normal(n)
        M, R, piv = A.copy(), rng.standard_normal((n, 2)), np.zeros(n, dtype=np.int64)
        R0 = R.copy()
        kc._lu_factor_solve(M, R, piv)
        swapped += bool(np.any(piv != np.arange(n)))
        x = b.copy()
        kc._lu_apply(M, piv, x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(R, np.linalg.solve(A, R0), rtol=1e-9, atol=1e-9)
    assert swapped >= 15  # most of them needed row swaps
