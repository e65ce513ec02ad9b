"""The clamped rod's Gauss collocation equations solved with a kept factorisation, compiled (see
:mod:`._jit`): their residual, the stage solves with the factored stage matrices of an earlier
linearisation, and the bilinear terms of their Taylor series in the boundary parameter
(:mod:`tendril.numerics.series`).

The unknowns are the mesh values Y (N+1, 13) and the stage derivatives K (N, m, 13); the equations
of interval i (width h) are K_j = g(y_i + h sum_l A_jl K_l) and y_{i+1} = y_i + h sum_j b_j K_j,
g the quadratic right-hand side of :func:`.clamped.clamped_rhs`.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .clamped import clamped_bilinear, clamped_rhs

__all__ = ["collocation_residual_clamped", "stage_directions", "stage_bilinear", "lane_factors",
           "lane_stage_solve", "stage_map", "chord_update"]

_N = 13


@jit
def collocation_residual_clamped(Y, K, hs, Xs, p, Ga, Gb, R_out, c_out):
    """The residuals of the collocation equations at (Y, K): R_out (N, m, 13) = g(stage) - K_j and
    c_out (N, 13) = y_i + h sum_j b_j K_ij - y_{i+1}.  Returns the largest |entry| of both."""
    N, m = K.shape[0], K.shape[1]
    ys = np.empty(_N)
    g = np.empty(_N)
    worst = 0.0
    for i in range(N):
        h = hs[i]
        for j in range(m):
            for q in range(_N):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * K[i, l, q]
                ys[q] = Y[i, q] + h * acc
            clamped_rhs(ys, Xs, p, g)
            for q in range(_N):
                r = g[q] - K[i, j, q]
                R_out[i, j, q] = r
                worst = max(worst, abs(r))
        for q in range(_N):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * K[i, j, q]
            r = Y[i, q] + h * acc - Y[i + 1, q]
            c_out[i, q] = r
            worst = max(worst, abs(r))
    return worst


@jit
def stage_directions(dY, dK, hs, Ga, V_out):
    """V_out[i, j] = dy_i + h sum_l A_jl dK_il: the change of the stage values (N, m, 13) for a
    change (dY, dK) of the unknowns."""
    N, m = dK.shape[0], dK.shape[1]
    for i in range(N):
        h = hs[i]
        for j in range(m):
            for q in range(_N):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * dK[i, l, q]
                V_out[i, j, q] = dY[i, q] + h * acc


@jit
def stage_bilinear(V, n, p, out):
    """out (N, m, 13) = sum_{k=1}^{n-1} B(V[k], V[n-k]) at every stage, B the bilinear form of the
    right-hand side (:func:`.clamped.clamped_bilinear`) and V (orders, N, m, 13) the stage
    directions of the Taylor coefficients: the right-hand side of the order-n equations of the
    series (the pairs k and n - k taken once, doubled)."""
    N, m = V.shape[1], V.shape[2]
    b = np.empty(_N)
    v = np.empty(_N)
    u = np.empty(_N)
    for i in range(N):
        for j in range(m):
            for q in range(_N):
                out[i, j, q] = 0.0
            for k in range(1, n // 2 + 1):
                f = 1.0 if 2 * k == n else 2.0
                for q in range(_N):  # copies, not views: a view per call costs more than the form
                    v[q] = V[k, i, j, q]
                    u[q] = V[n - k, i, j, q]
                clamped_bilinear(v, u, p, b)
                for q in range(_N):
                    out[i, j, q] += f * b[q]


@jit
def lane_factors(Fw, Fq, Pw, Pq, Cqw, Cxq, FwL, FqL, PwL, PqL, CqwL, CxqL):
    """The kept stage factors of N intervals (interval-major, as :func:`.batched.linearise_clamped`
    keeps them) copied with the interval as the last axis (FwL (6m, 6m, N), FqL (4m, 4m, N), PwL
    (6m, N), PqL (4m, N), CqwL (m, 4, 6, N), CxqL (m, 3, 4, N)), for :func:`lane_stage_solve`."""
    N = Fw.shape[0]
    m = Cqw.shape[1]
    for i in range(N):
        for r in range(6 * m):
            PwL[r, i] = Pw[i, r]
            for c in range(6 * m):
                FwL[r, c, i] = Fw[i, r, c]
        for r in range(4 * m):
            PqL[r, i] = Pq[i, r]
            for c in range(4 * m):
                FqL[r, c, i] = Fq[i, r, c]
        for j in range(m):
            for a in range(4):
                for b in range(6):
                    CqwL[j, a, b, i] = Cqw[i, j, a, b]
            for a in range(3):
                for b in range(4):
                    CxqL[j, a, b, i] = Cxq[i, j, a, b]


@jit
def _lane_apply(F, P, x):
    """x (n, N) <- M_i^-1 x[:, i] for every lane i, M_i factored in F (n, n, N) with the pivots P
    (n, N) (getrf's convention, as :func:`.collocation._lu_apply`, operation for operation)."""
    n, N = x.shape[0], x.shape[1]
    for c in range(n):
        for i in range(N):
            q = P[c, i]
            if q != c:
                x[c, i], x[q, i] = x[q, i], x[c, i]
    for c in range(n):
        for r in range(c + 1, n):
            for i in range(N):
                x[r, i] -= F[r, c, i] * x[c, i]
    for c in range(n - 1, -1, -1):
        for q in range(c + 1, n):
            for i in range(N):
                x[c, i] -= F[c, q, i] * x[q, i]
        for i in range(N):
            x[c, i] /= F[c, c, i]


@jit
def lane_stage_solve(hs, Ga, Gb, FwL, FqL, PwL, PqL, CqwL, CxqL, B, T_out, c_out, bw, bq, V):
    """T_out[i] = (I - h A (x) J_i)^-1 B[i] and c_out[i] += h sum_j b_j T_out[i, j] for every
    interval i, with the kept stage factors in lanes (:func:`lane_factors`): the block elimination
    of the shooting's simplified Newton step :func:`.collocation._frozen_correction` (w, then q,
    then x), operation for operation, with every elimination step one loop over the intervals
    (vector instructions; 3x the interval-by-interval solve).  B and T_out (N, m, 13) may be the same array; bw (6m, N), bq (4m, N), V (6, N)
    are scratch."""
    N, m = B.shape[0], B.shape[1]
    for i in range(N):
        for j in range(m):
            for a in range(6):
                bw[6 * j + a, i] = B[i, j, 7 + a]
            for a in range(4):
                bq[4 * j + a, i] = B[i, j, 3 + a]
    _lane_apply(FwL, PwL, bw)
    for j in range(m):  # the q rows: + dq'/dw (h sum_l A_jl dKw_l)
        for b in range(6):
            for i in range(N):
                V[b, i] = 0.0
            for l in range(m):
                g = Ga[j, l]
                for i in range(N):
                    V[b, i] += g * bw[6 * l + b, i]
            for i in range(N):
                V[b, i] *= hs[i]
        for a in range(4):
            for b in range(6):
                for i in range(N):
                    bq[4 * j + a, i] += CqwL[j, a, b, i] * V[b, i]
    _lane_apply(FqL, PqL, bq)
    for i in range(N):
        h = hs[i]
        for j in range(m):
            for b in range(4):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * bq[4 * l + b, i]
                V[b, 0] = h * acc
            for a in range(3):
                acc = B[i, j, a]
                for b in range(4):
                    acc += CxqL[j, a, b, i] * V[b, 0]
                T_out[i, j, a] = acc
            for a in range(4):
                T_out[i, j, 3 + a] = bq[4 * j + a, i]
            for a in range(6):
                T_out[i, j, 7 + a] = bw[6 * j + a, i]
        for q in range(_N):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * T_out[i, j, q]
            c_out[i, q] += h * acc


@jit
def stage_map(S, dY, T, K_out):
    """K_out[i, j] = S_i[j] dy_i + T[i, j] (N, m, 13): the stage corrections of a mesh correction dY
    (the stage sensitivities S (N, 13 m, 13) of a linearisation, T its stage solve).  S is zero left
    of column 3 (the stages never see x) and, in the (F, kappa) rows, left of column 7."""
    N, m = T.shape[0], T.shape[1]
    for i in range(N):
        for j in range(m):
            for q in range(_N):
                row = _N * j + q
                acc = T[i, j, q]
                for r in range(3 if q < 7 else 7, _N):
                    acc += S[i, row, r] * dY[i, r]
                K_out[i, j, q] = acc


@jit
def chord_update(Y, K, dY, dK, hs):
    """Y += dY, K += dK; returns the step's size max(|dY|, max_i h_i |dK_i|) (NaN if not finite)."""
    N, m = K.shape[0], K.shape[1]
    step = 0.0
    for i in range(N + 1):
        for q in range(_N):
            d = dY[i, q]
            Y[i, q] += d
            a = abs(d)
            step = a if a > step or a != a else step
    for i in range(N):
        h = hs[i]
        for j in range(m):
            for q in range(_N):
                d = dK[i, j, q]
                K[i, j, q] += d
                a = h * abs(d)
                step = a if a > step or a != a else step
    return step
