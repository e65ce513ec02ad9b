"""Gauss-Legendre collocation (m = 4 stages, order 8 at the mesh points), condensed per interval,
and the band solver of the mesh equations with separated boundary conditions, compiled (see
:mod:`._jit`)."""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .system import dev_rhs, jac_dev

__all__ = ["GAUSS_A", "GAUSS_B", "GAUSS_C", "gauss_newton_system", "gauss_stage_guess", "gauss_update",
           "bvp_banded_solve"]

_GAUSS_M = 4


def _gauss_tableau(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre collocation tableau (c, A, b) with m stages (Hairer-Wanner II, IV.5)."""
    x, w = np.polynomial.legendre.leggauss(m)
    c = 0.5 * (x + 1.0)
    b = 0.5 * w
    # a_ij = int_0^{c_i} l_j(t) dt with l_j the Lagrange polynomials on the nodes c
    V = np.vander(c, m, increasing=True)  # V[i, k] = c_i^k
    coef = np.linalg.inv(V)               # l_j(t) = sum_k coef[k, j] t^k
    pw = np.array([[ci ** (k + 1) / (k + 1) for k in range(m)] for ci in c])
    A = pw @ coef
    return c, A, b


GAUSS_C, GAUSS_A, GAUSS_B = _gauss_tableau(_GAUSS_M)
assert np.allclose(GAUSS_A.sum(axis=1), GAUSS_C) and abs(GAUSS_B.sum() - 1.0) < 1e-15


@jit
def _lu_solve_inplace(M, R):
    """Solve M X = R (M n x n, R n x k) by Gaussian elimination with partial pivoting; R is
    overwritten by X, M by its factors.  Returns the smallest pivot magnitude."""
    n = M.shape[0]
    k = R.shape[1]
    pmin = np.inf
    for c in range(n):
        piv = c
        best = abs(M[c, c])
        for r in range(c + 1, n):
            if abs(M[r, c]) > best:
                best = abs(M[r, c])
                piv = r
        pmin = min(pmin, best)
        if best == 0.0:
            return 0.0
        if piv != c:
            for j in range(n):
                M[c, j], M[piv, j] = M[piv, j], M[c, j]
            for j in range(k):
                R[c, j], R[piv, j] = R[piv, j], R[c, j]
        inv = 1.0 / M[c, c]
        for r in range(c + 1, n):
            f = M[r, c] * inv
            if f != 0.0:
                for j in range(c + 1, n):
                    M[r, j] -= f * M[c, j]
                for j in range(k):
                    R[r, j] -= f * R[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / M[c, c]
        for j in range(k):
            acc = R[c, j]
            for q in range(c + 1, n):
                acc -= M[c, q] * R[q, j]
            R[c, j] = acc * inv
    return pmin


@jit
def gauss_newton_system(Ymesh, Kst, hs, Xs, p, Ga, Gb, G_out, c_out, S_out, t_out):
    """Linearise the Gauss collocation equations of Y' = g(X* + Y) on every interval and
    eliminate the stage unknowns.

    Unknowns: mesh values Ymesh (N+1, 6) and stage derivatives Kst (N, m, 6).  Equations per
    interval i (width h = hs[i]): K_j = g(X* + y_i + h sum_l A_jl K_l) and
    y_{i+1} = y_i + h sum_j b_j K_j.  With the Newton corrections dK = S_i dy_i + t_i the mesh
    equations become dy_{i+1} = G_i dy_i + c_i; this fills G_out (N, 6, 6), c_out (N, 6) and
    S_out (N, 6m, 6), t_out (N, 6m).  Returns (max residual, smallest pivot).
    """
    N = hs.shape[0]
    m = Ga.shape[0]
    nm = 6 * m
    M = np.empty((nm, nm))
    R = np.empty((nm, 7))
    J = np.empty((m, 6, 6))
    Ystage = np.empty(6)
    gv = np.empty(6)
    res_max = 0.0
    pmin = np.inf
    for i in range(N):
        h = hs[i]
        # stage residuals and Jacobians
        for j in range(m):
            for q in range(6):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * Kst[i, l, q]
                Ystage[q] = Ymesh[i, q] + h * acc
            dev_rhs(Ystage, Xs, p, 0, gv)
            jac_dev(Ystage, Xs, p, J[j])
            for q in range(6):
                r = gv[q] - Kst[i, j, q]
                R[6 * j + q, 6] = r
                res_max = max(res_max, abs(r))
        # M = I - h (A (x) J_j) row-blockwise; RHS columns 0..5: J_j (for dy_i)
        for j in range(m):
            for q in range(6):
                row = 6 * j + q
                for l in range(m):
                    for r_ in range(6):
                        M[row, 6 * l + r_] = -h * Ga[j, l] * J[j, q, r_]
                M[row, row] += 1.0
                for r_ in range(6):
                    R[row, r_] = J[j, q, r_]
        pm = _lu_solve_inplace(M, R)
        pmin = min(pmin, pm)
        for row in range(nm):
            for r_ in range(6):
                S_out[i, row, r_] = R[row, r_]
            t_out[i, row] = R[row, 6]
        # mesh equation residual y_i + h sum b_j K_j - y_{i+1} and its condensed form
        for q in range(6):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * Kst[i, j, q]
            rmesh = Ymesh[i, q] + h * acc - Ymesh[i + 1, q]
            res_max = max(res_max, abs(rmesh))
            cc = rmesh
            for j in range(m):
                cc += h * Gb[j] * t_out[i, 6 * j + q]
            c_out[i, q] = cc
            for r_ in range(6):
                g = 1.0 if r_ == q else 0.0
                for j in range(m):
                    g += h * Gb[j] * S_out[i, 6 * j + q, r_]
                G_out[i, q, r_] = g
    return res_max, pmin


@jit
def gauss_stage_guess(Yst, Xs, p, Kst):
    """Stage derivatives K = g(X* + Y) from stage values Yst (N, m, 6)."""
    N, m = Yst.shape[0], Yst.shape[1]
    for i in range(N):
        for j in range(m):
            dev_rhs(Yst[i, j], Xs, p, 0, Kst[i, j])


@jit
def gauss_update(Ymesh, Kst, dy, S, t):
    """Apply the Newton correction: y += dy, K_i += S_i dy_i + t_i."""
    N, m = Kst.shape[0], Kst.shape[1]
    for i in range(N):
        for j in range(m):
            for q in range(6):
                acc = t[i, 6 * j + q]
                for r in range(6):
                    acc += S[i, 6 * j + q, r] * dy[i, r]
                Kst[i, j, q] += acc
    for i in range(N + 1):
        for q in range(6):
            Ymesh[i, q] += dy[i, q]


@jit
def bvp_banded_solve(G, c, BL, rL, BR, rR):
    """Solve BL dy_0 = rL, dy_{i+1} - G_i dy_i = c_i (i < N), BR dy_N = rR for dy (N+1, 6).

    The unknowns dy_0..dy_N and the equations in this order form a band matrix (lower bandwidth
    kL + 5, upper 11 - kL for kL = rows of BL); it is factored by Gaussian elimination with partial
    pivoting inside the band (as LAPACK gbsv), which is stable for the dichotomic systems of
    connecting orbits, unlike condensing to a single-shooting matrix product.
    Returns (dy, smallest pivot / largest entry)."""
    N = G.shape[0]
    kL = BL.shape[0]
    n = 6 * (N + 1)
    kl = kL + 5
    ku = 11 - kL
    wd = 2 * kl + ku + 1
    A = np.zeros((n, wd))  # A[i, j - i + kl] = a_ij
    b = np.zeros(n)
    for r in range(kL):
        for q in range(6):
            A[r, q - r + kl] = BL[r, q]
        b[r] = rL[r]
    for i in range(N):
        for q in range(6):
            row = kL + 6 * i + q
            for q2 in range(6):
                A[row, 6 * i + q2 - row + kl] = -G[i, q, q2]
            A[row, 6 * i + 6 + q - row + kl] += 1.0
            b[row] = c[i, q]
    for r in range(6 - kL):
        row = n - (6 - kL) + r
        for q in range(6):
            A[row, 6 * N + q - row + kl] = BR[r, q]
        b[row] = rR[r]
    amax = 0.0
    for i in range(n):
        for j in range(wd):
            amax = max(amax, abs(A[i, j]))
    pmin = np.inf
    for col in range(n):
        last = min(n - 1, col + kl)
        piv = col
        best = abs(A[col, kl])
        for r in range(col + 1, last + 1):
            v = abs(A[r, col - r + kl])
            if v > best:
                best = v
                piv = r
        pmin = min(pmin, best)
        if best == 0.0:
            return np.zeros((N + 1, 6)), 0.0
        cend = min(n - 1, col + ku + kl)
        if piv != col:
            for cc in range(col, cend + 1):
                jp = cc - piv + kl
                jc = cc - col + kl
                A[piv, jp], A[col, jc] = A[col, jc], A[piv, jp]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / A[col, kl]
        for r in range(col + 1, last + 1):
            f = A[r, col - r + kl] * inv
            if f != 0.0:
                for cc in range(col + 1, cend + 1):
                    A[r, cc - r + kl] -= f * A[col, cc - col + kl]
                b[r] -= f * b[col]
    x = np.empty(n)
    for col in range(n - 1, -1, -1):
        acc = b[col]
        cend = min(n - 1, col + ku + kl)
        for cc in range(col + 1, cend + 1):
            acc -= A[col, cc - col + kl] * x[cc]
        x[col] = acc / A[col, kl]
    return x.reshape((N + 1, 6)), pmin / amax
