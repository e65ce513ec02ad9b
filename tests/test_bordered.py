"""The banded factorisation of the clamped rod's bordered Jacobian (issue 9, "Numbers";
:class:`tendril.finite.equations.BlockJacobian`, :func:`tendril.continuation.newton.factor_banded`),
checked against the dense LU (LAPACK getrf/gecon), numpy's determinant and the exact inverse, on
random block bidiagonal matrices (regular, with a singular F_u as at a fold, across a branch point)
and on the real branch of a clamped rod, and a palc branch against the dense path."""

from __future__ import annotations

import numpy as np
import pytest

from tendril import Rod
from tendril.continuation import PALCSettings
from tendril.continuation.newton import BandFactored, Factored, bordered, factor
from tendril.finite import ClampedRod, branch_from_straight
from tendril.finite.equations import BlockJacobian, ClampedEquations

ROD = Rod(1.0, 1.0, 0.75)


def _random_blocks(rng: np.random.Generator, M: int) -> tuple[BlockJacobian, np.ndarray, np.ndarray]:
    """A block bidiagonal F_u with M segments (G_k of bounded growth), F_p on the right clamp's rows
    only, and a border row."""
    G = np.eye(13) + 0.6 * rng.standard_normal((M, 13, 13))
    Fu = BlockJacobian(rng.standard_normal((7, 13)), G, rng.standard_normal((6, 13)))
    n = Fu.shape[0]
    Fp = np.zeros(n)
    Fp[n - 6:] = rng.standard_normal(6)
    return Fu, Fp, rng.standard_normal(n + 1) / n


def _exact_rcond(A: np.ndarray) -> float:
    return float(1.0 / (np.abs(A).sum(axis=0).max() * np.abs(np.linalg.inv(A)).sum(axis=0).max()))


def _check_against_dense(Fu: BlockJacobian, Fp: np.ndarray, row: np.ndarray, rng: np.random.Generator) -> None:
    Jd = bordered(Fu.toarray(), Fp, row)
    sign = np.linalg.slogdet(Jd)[0]
    b = rng.standard_normal(Jd.shape[0])
    x = np.linalg.solve(Jd, b)
    for equilibrate in (False, True):
        fb, fd = factor(bordered(Fu, Fp, row), equilibrate=equilibrate), factor(Jd, equilibrate=equilibrate)
        assert isinstance(fb, BandFactored) and isinstance(fd, Factored)
        assert fb.sign == sign == fd.sign
        DJ = Jd * fb.row_scale[:, None]
        exact = _exact_rcond(DJ)
        assert exact * (1 - 1e-10) <= fb.rcond <= 10 * exact  # a lower estimate of ||(D J)^-1||
        assert fb.rcond == pytest.approx(fd.rcond, rel=0.5)  # the same estimator as gecon
        assert np.max(np.abs(fb.solve(b) - x)) <= 1e3 * np.finfo(float).eps / exact * np.max(np.abs(x))


@pytest.mark.parametrize("seed", range(10))
def test_random_sign_condition_and_solution(seed):
    rng = np.random.default_rng(seed)
    Fu, Fp, row = _random_blocks(rng, int(rng.integers(1, 7)))
    if seed % 2:  # both signs of det
        Fu.right[0] *= -1.0
    _check_against_dense(Fu, Fp, row, rng)


@pytest.mark.parametrize("seed", range(4))
def test_singular_F_u_at_a_fold(seed):
    """F_u exactly singular (a null vector through all nodes: x_0 in the null space of the left
    clamp, x_{k+1} = G_k x_k, the right clamp made to vanish on x_M); the bordered matrix is regular."""
    rng = np.random.default_rng(100 + seed)
    Fu, Fp, row = _random_blocks(rng, 3 + seed)
    x = np.linalg.svd(Fu.left)[2][-1]
    for G in Fu.G:
        x = G @ x
    Fu.right[:] -= np.outer(Fu.right @ x, x) / (x @ x)
    assert np.linalg.svd(Fu.toarray(), compute_uv=False)[-1] < 1e-12 * np.linalg.norm(Fu.toarray(), 2)
    _check_against_dense(Fu, Fp, row, rng)


def test_sign_changes_across_a_branch_point():
    """J(t) = J_0 - t v w^T with J_0 singular (structured, v = F_p): det J(t) is linear in t with a
    root at t = 0; the banded sign follows numpy's on both sides, and J_0 itself is singular."""
    rng = np.random.default_rng(7)
    Fu, Fp, row = _random_blocks(rng, 4)
    Jd = bordered(Fu.toarray(), Fp, row)
    # make the border row a combination of the others: then J is singular
    c = rng.standard_normal(Jd.shape[0] - 1)
    c[: Jd.shape[0] - 7] = 0.0  # combination of the right clamp rows only keeps it cheap to write
    singular_row = c @ Jd[:-1]
    assert factor(bordered(Fu, Fp, singular_row)) is None
    assert factor(bordered(Fu, Fp, singular_row), equilibrate=True) is None
    for t in (-1e-6, -1e-3, 1e-3, 1e-6):
        r = singular_row + t * row
        sign = np.linalg.slogdet(bordered(Fu.toarray(), Fp, r))[0]
        fb = factor(bordered(Fu, Fp, r))
        assert fb is not None and fb.sign == sign
    s = {factor(bordered(Fu, Fp, singular_row + t * row)).sign for t in (-1e-4, 1e-4)}  # type: ignore[union-attr]
    assert s == {-1.0, 1.0}


def test_not_finite_zero_row_and_dense_fallback():
    rng = np.random.default_rng(3)
    Fu, Fp, row = _random_blocks(rng, 2)
    assert factor(bordered(Fu, Fp, np.zeros_like(row)), equilibrate=True) is None
    G = Fu.G.copy()
    G[1, 2, 3] = np.nan
    assert factor(bordered(BlockJacobian(Fu.left, G, Fu.right), Fp, row)) is None
    Fp2 = Fp.copy()
    Fp2[0] = 1.0  # F_p outside the right clamp: the dense LU
    f = factor(bordered(Fu, Fp2, row))
    assert isinstance(f, Factored)
    assert f.sign == np.linalg.slogdet(bordered(Fu.toarray(), Fp2, row))[0]
    assert np.array_equal(np.asarray(Fu), Fu.toarray())


@pytest.fixture(scope="module")
def tension_branch():
    """The first 60 points of the one-perversion branch of a 3-turn rod under tension control (two
    branch points and a fold on it), with every bordered matrix the corrector and tangents factored."""
    seen: list[tuple[BlockJacobian, np.ndarray, np.ndarray]] = []
    eq = ClampedEquations(ClampedRod(ROD, turns=3), "tension")
    orig = BlockJacobian.bordered

    def spy(self, Fp, row):
        seen.append((self, Fp.copy(), row.copy()))
        return orig(self, Fp, row)

    settings = PALCSettings(ds=0.05, ds_max=0.5, tol=1e-10, max_steps=60)
    BlockJacobian.bordered = spy  # type: ignore[method-assign]
    try:
        banded = branch_from_straight(eq.problem, mode=1, control="tension", equations=eq, settings=settings)[0]
    finally:
        BlockJacobian.bordered = orig  # type: ignore[method-assign]
    return banded, seen, eq, settings


def test_real_branch_matrices_against_dense(tension_branch):
    """Every bordered matrix of the real branch (near its folds and branch points too): the sign of
    det from numpy's LU, the solution to near machine precision of the dense LU's."""
    _, seen, _, _ = tension_branch
    assert len(seen) > 100
    eps = np.finfo(float).eps
    for Fu, Fp, row in seen[::3]:
        Jd = bordered(Fu.toarray(), Fp, row)
        fd, fb = factor(Jd, equilibrate=True), factor(bordered(Fu, Fp, row), equilibrate=True)
        assert isinstance(fb, BandFactored) and fd is not None
        assert fb.sign == np.linalg.slogdet(Jd)[0] == fd.sign
        b = np.append(np.zeros(Fp.size), 1.0)
        x = fd.solve(b)
        assert np.max(np.abs(fb.solve(b) - x)) <= 100 * eps / fd.rcond * np.max(np.abs(x))


def test_palc_branch_same_as_dense(tension_branch):
    """The same branch with the dense LU (``banded=False``): the same points to rounding, the same
    special points, test functions to rounding."""
    banded, _, eq, settings = tension_branch
    fresh = ClampedEquations(eq.problem, "tension")
    fresh.problem_for_continuation = lambda: ClampedEquations.problem_for_continuation(fresh, banded=False)
    dense = branch_from_straight(eq.problem, mode=1, control="tension", equations=fresh, settings=settings)[0]
    assert len(banded) == len(dense)
    assert np.max(np.abs(np.asarray(banded.states) - np.asarray(dense.states))) < 1e-9
    assert [(s.kind, s.index) for s in banded.special_points] == [(s.kind, s.index) for s in dense.special_points]
    assert {s.kind for s in banded.special_points} >= {"fold", "branch_point"}
    for a, b in zip(banded.special_points, dense.special_points, strict=True):
        assert a.parameter == pytest.approx(b.parameter, abs=1e-9)
    for col in ("fold_test", "bp_test"):
        np.testing.assert_allclose(banded.table[col], dense.table[col], rtol=1e-6, atol=1e-12)


def test_problem_for_continuation_offers_the_blocks():
    eq = ClampedEquations(ClampedRod(ROD, turns=2), "z")
    u = eq.straight(1.0)
    Fu, Fp = eq.problem_for_continuation().derivatives(u, eq.problem.L)
    assert isinstance(Fu, BlockJacobian)
    S, Fps = eq.sparse_jacobian(u, eq.problem.L)  # assembled on its own, from the same blocks
    Jd = S.toarray()
    assert np.array_equal(Fu.toarray(), Jd) and np.array_equal(Fp, Fps)
    Fu2, _ = eq.problem_for_continuation(banded=False).derivatives(u, eq.problem.L)
    assert isinstance(Fu2, np.ndarray)
    # the straight state under "z": F_u is singular (a line of solutions), the bordered matrix is not
    t = np.zeros(eq.size + 1)
    t[9::13] = 1.0  # along dT (the force component of every node)
    f = factor(bordered(Fu, Fp, t))
    assert isinstance(f, BandFactored)
    assert f.sign == np.linalg.slogdet(bordered(Jd, Fp, t))[0]
