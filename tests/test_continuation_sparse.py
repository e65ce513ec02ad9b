"""The sparse path of the continuation layer (a jacobian that returns a scipy.sparse F_u: SuperLU),
checked against the dense path (LAPACK) and against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import brentq

from tendril import Rod
from tendril.continuation import ContinuationProblem, PALCSettings, palc, switch_branch
from tendril.continuation.newton import SparseFactored, bordered, factor


def _exact_rcond(A: np.ndarray) -> float:
    return 1.0 / (np.abs(A).sum(axis=0).max() * np.abs(np.linalg.inv(A)).sum(axis=0).max())


@pytest.mark.parametrize("seed", range(12))
def test_sparse_determinant_sign_and_condition(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 40))
    A = sp.random(n, n, density=0.15, random_state=seed, format="csc") + sp.diags(rng.standard_normal(n))
    A = A[rng.permutation(n)][:, rng.permutation(n)]  # pivoting and column orderings of both parities
    dense = A.toarray()
    sign, logdet = np.linalg.slogdet(dense)
    assume = sign != 0 and _exact_rcond(dense) > 1e-12
    if not assume:
        pytest.skip("singular sample")
    for equilibrate in (False, True):
        fs, fd = factor(A, equilibrate=equilibrate), factor(dense, equilibrate=equilibrate)
        assert isinstance(fs, SparseFactored) and fd is not None
        assert fs.sign == sign == fd.sign  # D > 0 does not change the sign
    fs = factor(A)
    assert fs is not None
    exact = _exact_rcond(dense)
    assert exact * (1 - 1e-12) <= fs.rcond <= 10 * exact  # onenormest bounds ||A^-1|| from below
    b = rng.standard_normal(n)
    assert np.allclose(dense @ fs.solve(b), b, atol=1e-9 * np.abs(b).max() / exact)


def test_sparse_singular_is_none():
    A = sp.csc_matrix(np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]]))
    assert factor(A) is None
    assert factor(sp.csc_matrix(np.array([[1.0, np.nan], [0.0, 1.0]]))) is None


def test_bordered_sparse_equals_dense():
    rng = np.random.default_rng(3)
    Fu = rng.standard_normal((6, 6))
    Fp, row = rng.standard_normal(6), rng.standard_normal(7)
    assert np.array_equal(bordered(sp.csc_matrix(Fu), Fp, row).toarray(), bordered(Fu, Fp, row))


def _bratu(N: int, sparse: bool) -> ContinuationProblem:
    """u'' + lambda e^u = 0 on (0, 1), u(0) = u(1) = 0, by central differences (tridiagonal F_u)."""
    h = 1.0 / (N + 1)
    D2 = sp.diags([np.ones(N - 1), -2.0 * np.ones(N), np.ones(N - 1)], [-1, 0, 1], format="csc") / h**2

    def jac(u, lam):
        Fu = D2 + sp.diags(lam * np.exp(u))
        return (Fu if sparse else Fu.toarray()), np.exp(u)

    return ContinuationProblem(lambda u, lam: D2 @ u + lam * np.exp(u), jac,
                               monitor=lambda u, lam: {"u_max": float(np.max(u))}, parameter="lambda")


def test_palc_sparse_equals_dense_on_the_bratu_fold():
    N = 60
    s = PALCSettings(p_min=1.0, p_max=3.6, ds=0.05, ds_max=0.2)
    bd = palc(_bratu(N, False), np.zeros(N), 1e-3 + 0.999, settings=s)
    bs = palc(_bratu(N, True), np.zeros(N), 1e-3 + 0.999, settings=s)
    assert bd.ok and bs.ok and len(bd) == len(bs)
    assert np.max(np.abs(bd.states - bs.states)) < 1e-9
    assert np.max(np.abs(bd.values - bs.values)) < 1e-10
    assert np.array_equal(np.sign(bd.table["fold_test"]), np.sign(bs.table["fold_test"]))
    assert np.array_equal(np.sign(bd.table["bp_test"]), np.sign(bs.table["bp_test"]))
    fd, fs = bd.points("fold"), bs.points("fold")
    assert len(fd) == len(fs) == 1 and fs[0].located and not bs.points("branch_point")
    assert abs(fs[0].parameter - fd[0].parameter) < 1e-10
    # the continuum fold lambda* = 8 y^2 / cosh^2 y with y tanh y = 1 (the discretisation: O(h^2))
    y = brentq(lambda t: t * math.tanh(t) - 1.0, 0.5, 2.0)
    lam_star = 8.0 * y**2 / math.cosh(y) ** 2
    assert abs(fs[0].parameter - lam_star) < 2.0 / (N + 1) ** 2


def _pitchfork(sparse: bool) -> ContinuationProblem:
    """x' = lam x - x^3 coupled to a stable direction: (lam x - x^3, -2 y + x^2); pitchfork at lam = 0."""
    def F(u, lam):
        return np.array([lam * u[0] - u[0] ** 3, -2.0 * u[1] + u[0] ** 2])

    def jac(u, lam):
        J = np.array([[lam - 3.0 * u[0] ** 2, 0.0], [2.0 * u[0], -2.0]])
        return (sp.csc_matrix(J) if sparse else J), np.array([u[0], 0.0])

    return ContinuationProblem(F, jac, parameter="lam")


def test_sparse_branch_point_and_switch():
    s = PALCSettings(p_min=-1.0, p_max=1.0)
    b = palc(_pitchfork(True), [0.0, 0.0], -1.0, settings=s)
    bps = b.points("branch_point")
    assert len(bps) == 1 and bps[0].located and abs(bps[0].parameter) < 1e-8
    bd = palc(_pitchfork(False), [0.0, 0.0], -1.0, settings=s).points("branch_point")
    assert abs(bd[0].parameter - bps[0].parameter) < 1e-12
    nb = switch_branch(_pitchfork(True), bps[0], settings=s, direction=+1)
    x, lam = nb.states[1:, 0], nb.values[1:]
    far = lam > 0.01
    assert nb.ok and np.max(np.abs(x[far] - np.sqrt(lam[far]))) < 1e-8  # x = sqrt(lam) exactly


def test_clamped_sparse_jacobian_is_the_dense_one():
    from tendril.finite import ClampedRod
    from tendril.finite.equations import ClampedEquations

    problem = ClampedRod(Rod(1.0, 1.3, 0.75), turns=2)
    eq = ClampedEquations(problem, "z")
    rng = np.random.default_rng(0)
    u = eq.straight(0.5) + 1e-2 * rng.standard_normal(eq.size)
    J, Fp = eq.jacobian(u, 0.9 * problem.L)
    S, Sp = eq.sparse_jacobian(u, 0.9 * problem.L)
    assert sp.issparse(S) and np.array_equal(S.toarray(), J) and np.array_equal(Sp, Fp)
