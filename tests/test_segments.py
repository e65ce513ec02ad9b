"""The clamped rod's Newton systems solved on segment nodes (numerics/kernels/segments.py,
collocation._segment_solve) against a dense solve of the whole system by numpy (a second method)."""

from __future__ import annotations

import numpy as np
import pytest

from tendril.numerics import collocation as col
from tendril.numerics import kernels as kn

N, D = 60, 13


def _structured(rng: np.random.Generator, n: int) -> np.ndarray:
    """Step derivatives with the structure of the clamped rod's: block triangular in (x, q, w),
    G_xx = I, and growing modes in the w block (products reach 1e2 in a few steps)."""
    G = np.zeros((n, D, D))
    G[:, :3, :3] = np.eye(3)
    G[:, :3, 3:] = 0.3 * rng.standard_normal((n, 3, 10))
    G[:, 3:7, 3:] = 0.3 * rng.standard_normal((n, 4, 10)) + np.eye(4, 10)
    G[:, 7:, 7:] = 0.4 * rng.standard_normal((n, 6, 6)) + 1.1 * np.eye(6)
    return G


def _dense(G: np.ndarray, c: np.ndarray, BL: np.ndarray, rL: np.ndarray, BR: np.ndarray, rR: np.ndarray) -> np.ndarray:
    """The whole system BL y_0 = rL, y_{i+1} - G_i y_i = c_i, BR y_N = rR by numpy.linalg.solve."""
    n = G.shape[0]
    A = np.zeros((D * (n + 1), D * (n + 1)))
    b = np.zeros(D * (n + 1))
    A[:7, :D], b[:7] = BL, rL
    for i in range(n):
        r = 7 + D * i
        A[r:r + D, D * i:D * i + D] = -G[i]
        A[r:r + D, D * i + D:D * i + 2 * D] = np.eye(D)
        b[r:r + D] = c[i]
    A[-6:, -D:], b[-6:] = BR, rR
    return np.linalg.solve(A, b).reshape(n + 1, D)


def _system(seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    G = _structured(rng, N)
    c = rng.standard_normal((N, D))
    BL = np.zeros((7, D))
    BL[:, :7] = np.eye(7)
    BR = rng.standard_normal((6, D))
    return G, c, BL, rng.standard_normal(7), BR, rng.standard_normal(6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_segment_solve_equals_the_dense_solve(seed: int) -> None:
    G, c, BL, rL, BR, rR = _system(seed)
    dy, cond, lin = col._segment_solve(G, c, BL, rL, BR, rR)
    nodes = lin[4]
    assert 3 < nodes.size - 1 < N  # several segments, fewer than the intervals
    ref = _dense(G, c, BL, rL, BR, rR)
    assert cond > 0.0
    assert np.max(np.abs(dy - ref)) <= 1e-11 * max(1.0, float(np.max(np.abs(ref))))


def test_segment_products_stay_below_the_growth_bound() -> None:
    G, c, *_ = _system(3)
    P, q, nodes = np.empty((N, D, D)), np.empty((N, D)), np.empty(N + 1, dtype=np.int64)
    M = kn.condense_segments(G, c, 100.0, P, q, nodes)
    assert nodes[0] == 0 and nodes[M] == N
    for k in range(M):
        ref, qref = np.eye(D), np.zeros(D)
        for i in range(nodes[k], nodes[k + 1]):
            ref, qref = G[i] @ ref, G[i] @ qref + c[i]
        np.testing.assert_allclose(P[k], ref, rtol=1e-13, atol=1e-13 * np.max(np.abs(ref)))
        np.testing.assert_allclose(q[k], qref, rtol=1e-13, atol=1e-13 * np.max(np.abs(qref)))
        without_last = np.eye(D)
        for i in range(nodes[k], nodes[k + 1] - 1):
            without_last = G[i] @ without_last
        assert np.max(np.abs(without_last)) <= 100.0  # it ended at the first step past the bound


def test_sensitivity_from_the_segment_factors() -> None:
    """dY/dp from the kept node factors equals the dense solve with the right-hand side of a
    parameter in the right clamp."""
    G, c, BL, rL, BR, rR = _system(4)
    _, _, lin = col._segment_solve(G, c, BL, rL, BR, rR)
    S = np.random.default_rng(5).standard_normal((N, 4 * D, D))
    S[:, :, :3] = 0.0  # the structure of the clamped rod's stage sensitivities (what linearise_clamped
    for j in range(4):  # writes): the stages never see x, and the (F, kappa) rows not q either
        S[:, D * j + 7:D * j + D, 3:7] = 0.0
    band = col.BandLinearisation(*lin[:4], S, G=lin[5], nodes=lin[4])
    right_dp = np.random.default_rng(6).standard_normal(6)
    dY, dK = band.sensitivity(right_dp)
    ref = _dense(G, np.zeros((N, D)), BL, np.zeros(7), BR, -right_dp)
    assert np.max(np.abs(dY - ref)) <= 1e-11 * max(1.0, float(np.max(np.abs(ref))))
    np.testing.assert_allclose(dK.reshape(N, -1), np.einsum("ijk,ik->ij", S, ref[:-1]), rtol=1e-9, atol=1e-10)


def test_a_nan_step_derivative_is_a_singular_system() -> None:
    G, c, BL, rL, BR, rR = _system(7)
    G[20, 9, 8] = np.nan
    dy, cond, _ = col._segment_solve(G, c, BL, rL, BR, rR)
    assert cond == 0.0 and np.all(dy == 0.0)
