"""The linearisation of the clamped rod's Gauss stage equations on many intervals at once,
compiled (see :mod:`._jit`): :func:`linearise_clamped`.

When the stages of every interval are known (a Newton step of the collocation equations, or the
derivatives of a shooting sweep after its stage solves), the linearisations of the intervals are
independent.  They are done :data:`LANES` intervals at a time, with the interval as the last,
contiguous array axis ("lane"), so that every scalar operation of the block elimination of
:func:`.collocation._interval_clamped` becomes one loop over the lanes, which the compiler turns
into vector instructions.  The arithmetic of each lane is that of the scalar kernel, operation for
operation (the same results to the last bit, without contraction to fused multiply-adds), including
partial pivoting: the pivot search is a compare and select per lane, a row swap is done per lane
where that lane's pivot row differs.  Some 2x faster than the scalar kernel per interval (the
elimination is bound by its loads and stores: three loads and one store per multiply-subtract).

Its users (:func:`.collocation.gauss_newton_system`, :func:`.collocation.gauss_shoot_derivatives`)
call it from Python: numba optimises a kernel again inside every kernel that calls it, and this one
takes some 8 s to compile.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .clamped import clamped_jac, clamped_rhs

__all__ = ["LANES", "linearise_clamped"]

#: intervals per chunk: long enough loops over the lanes for the vector code (its setup, a test
#: that the rows do not overlap, is paid per loop: 8 lanes gained nothing, 32 and 64 about 2x), and
#: a chunk's arrays (0.9 MB at 64 lanes: the stage matrices 24 x 31 and 16 x 27 per lane) stay in
#: the L2 cache
LANES = 64
_N = 13


@jit
def _lane_work(m):
    """The chunk's arrays for m stages, lanes last: (Mw (6m, 6m + 7), Mq (4m, 4m + 11), the stage
    residuals r (m, 13), the Jacobian blocks Jw (m, 6, 6) = d(F, kappa)'/d(F, kappa),
    Jqq (m, 4, 4), Jqw (m, 4, 6), Jxq (m, 3, 4), the x rows X (m, 3, 11), the coupling products
    V (6, 7) and U (4, 11), the pivots Pw (6m,), Pq (4m,), per lane (h, largest stage residual,
    smallest pivot) and the inverse pivots (6m,) of :func:`_lane_lu`)."""
    B = LANES
    return (np.empty((6 * m, 6 * m + 7, B)), np.empty((4 * m, 4 * m + 11, B)), np.empty((m, _N, B)),
            np.empty((m, 6, 6, B)), np.empty((m, 4, 4, B)), np.empty((m, 4, 6, B)), np.empty((m, 3, 4, B)),
            np.empty((m, 3, 11, B)), np.empty((6, 7, B)), np.empty((4, 11, B)),
            np.empty((6 * m, B), dtype=np.int64), np.empty((4 * m, B), dtype=np.int64),
            np.empty((3, B)), np.empty((6 * m, B)))


@jit
def _lane_stages(Ymesh, Kst, hs, Xs, p, Ga, i0, nb, r, Jw, Jqq, Jqw, Jxq, lane, Ystage, gv, J):
    """The stage residuals g(y + h sum_l A_jl K_l) - K_j and the Jacobian blocks at the stages of
    intervals i0 .. i0 + nb - 1 into lanes 0 .. nb - 1.  lane[0] = h, lane[1] = the largest
    residual."""
    m = Ga.shape[0]
    for b in range(nb):
        i = i0 + b
        h = hs[i]
        lane[0, b] = h
        res = 0.0
        for j in range(m):
            for q in range(_N):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * Kst[i, l, q]
                Ystage[q] = Ymesh[i, q] + h * acc
            clamped_rhs(Ystage, Xs, p, gv)
            clamped_jac(Ystage, Xs, p, J)
            for q in range(_N):
                d = gv[q] - Kst[i, j, q]
                r[j, q, b] = d
                res = max(res, abs(d))
            for a in range(6):
                for c in range(6):
                    Jw[j, a, c, b] = J[7 + a, 7 + c]
            for a in range(4):
                for c in range(4):
                    Jqq[j, a, c, b] = J[3 + a, 3 + c]
                for c in range(6):
                    Jqw[j, a, c, b] = J[3 + a, 7 + c]
            for a in range(3):
                for c in range(4):
                    Jxq[j, a, c, b] = J[a, 3 + c]
        lane[1, b] = res


@jit
def _lane_lu(M, n, nb, piv, inv, lane):
    """:func:`.collocation._lu_factor_solve` in the lanes b < nb: M (n, n + k, LANES) holds the matrices
    and k right-hand sides; on return its first n columns the factors (U and the multipliers of
    L), the others the solutions, piv[c] the row swapped with row c at step c, inv[c] = 1 / U_cc.
    lane[2] becomes min(lane[2], smallest pivot magnitude) (0: singular, that lane's factors are
    then meaningless)."""
    B = nb
    ncol = M.shape[1]
    best = np.empty(B)
    pv = np.empty(B, dtype=np.int64)
    for c in range(n):
        for b in range(B):
            best[b] = abs(M[c, c, b])
            pv[b] = c
        for r in range(c + 1, n):
            for b in range(B):
                v = abs(M[r, c, b])
                big = v > best[b]
                best[b] = v if big else best[b]
                pv[b] = r if big else pv[b]
        swap = False
        for b in range(B):
            piv[c, b] = pv[b]
            lane[2, b] = min(lane[2, b], best[b])
            swap = swap or pv[b] != c
            if best[b] == 0.0:  # singular in this lane: go on with a unit pivot there
                M[c, c, b] = 1.0
        if swap:
            for b in range(B):
                q = pv[b]
                if q != c:
                    for j in range(ncol):
                        M[c, j, b], M[q, j, b] = M[q, j, b], M[c, j, b]
        for b in range(B):
            inv[c, b] = 1.0 / M[c, c, b]
        for r in range(c + 1, n):
            for b in range(B):
                M[r, c, b] *= inv[c, b]
            for j in range(c + 1, ncol):
                for b in range(B):
                    M[r, j, b] -= M[r, c, b] * M[c, j, b]
    for c in range(n - 1, -1, -1):
        for j in range(n, ncol):
            for q in range(c + 1, n):
                for b in range(B):
                    M[c, j, b] -= M[c, q, b] * M[q, j, b]
            for b in range(B):
                M[c, j, b] *= inv[c, b]


@jit
def _lane_stage_matrix(M, Jd, Ga, h, ncol0, nb):
    """M[:, :4 nd] = I - h A (x) Jd_j by row blocks (Jd (m, nd, nd, LANES), the diagonal block
    of a group), and M[:, 4 nd + c] = Jd[j, :, c] (the columns for the group's own dy)."""
    B = nb
    m = Ga.shape[0]
    nd = Jd.shape[1]
    for j in range(m):
        for a in range(nd):
            row = nd * j + a
            for l in range(m):
                g = Ga[j, l]
                for c in range(nd):
                    for b in range(B):
                        M[row, nd * l + c, b] = (-h[b] * g) * Jd[j, a, c, b]
            for b in range(B):
                M[row, row, b] += 1.0
            for c in range(nd):
                for b in range(B):
                    M[row, ncol0 + c, b] = Jd[j, a, c, b]


@jit
def _lane_couple(M, nd, col0, Ga, j, h, W, nb):
    """W[b, c] = h sum_l A_jl M[nd l + b, col0 + c] (the stage increments h A dK of a solved group
    at stage j, for the next group's right-hand sides)."""
    B = nb
    m = Ga.shape[0]
    for a in range(W.shape[0]):
        for c in range(W.shape[1]):
            for b in range(B):
                W[a, c, b] = 0.0
            for l in range(m):
                g = Ga[j, l]
                for b in range(B):
                    W[a, c, b] += g * M[nd * l + a, col0 + c, b]
            for b in range(B):
                W[a, c, b] = h[b] * W[a, c, b]


@jit
def _lane_chunk(Ga, nb, Mw, Mq, r, Jw, Jqq, Jqw, Jxq, X, V, U, Pw, Pq, lane, inv):
    """The block elimination of :func:`.collocation._interval_clamped` in the lanes b < nb, after
    :func:`_lane_stages`: w = (F, kappa) (Mw), then q (Mq), then the x rows (X)."""
    B = nb
    m = Ga.shape[0]
    h = lane[0]
    # w: (I - h A (x) Jww) dKw = Jww dy_w + r_w; 6 columns for dy_w, 1 for t
    _lane_stage_matrix(Mw, Jw, Ga, h, 6 * m, nb)
    for j in range(m):
        for a in range(6):
            for b in range(B):
                Mw[6 * j + a, 6 * m + 6, b] = r[j, 7 + a, b]
    for b in range(B):
        lane[2, b] = np.inf
    _lane_lu(Mw, 6 * m, nb, Pw, inv, lane)
    # q: (I - h A (x) Jqq) dKq = Jqq dy_q + Jqw (dy_w + h sum_l A_jl dKw_l) + r_q
    _lane_stage_matrix(Mq, Jqq, Ga, h, 4 * m, nb)
    for j in range(m):
        _lane_couple(Mw, 6, 6 * m, Ga, j, h, V, nb)
        for a in range(4):
            row = 4 * j + a
            for c in range(7):
                col = 4 * m + 4 + c
                for b in range(B):
                    Mq[row, col, b] = 0.0
                for e in range(6):
                    for b in range(B):
                        Mq[row, col, b] += Jqw[j, a, e, b] * V[e, c, b]
                if c < 6:
                    for b in range(B):
                        Mq[row, col, b] += Jqw[j, a, c, b]
                else:
                    for b in range(B):
                        Mq[row, col, b] += r[j, 3 + a, b]
    _lane_lu(Mq, 4 * m, nb, Pq, inv, lane)
    # x: dKx = Jxq (dy_q + h sum_l A_jl dKq_l) + r_x; columns dy_q (4), dy_w (6), t (1)
    for j in range(m):
        _lane_couple(Mq, 4, 4 * m, Ga, j, h, U, nb)
        for a in range(3):
            for c in range(11):
                for b in range(B):
                    X[j, a, c, b] = 0.0
                for e in range(4):
                    for b in range(B):
                        X[j, a, c, b] += Jxq[j, a, e, b] * U[e, c, b]
                if c < 4:
                    for b in range(B):
                        X[j, a, c, b] += Jxq[j, a, c, b]
                elif c == 10:
                    for b in range(B):
                        X[j, a, c, b] += r[j, a, b]


@jit
def _lane_rows(src, ncol, nb, dst, i0):
    """dst[i0 + b, a, c] = src[a, c, b] for the lanes b < nb, the rows a of src and c < ncol: a
    chunk's matrices back to interval-major storage, row by row (a row of all lanes is read from
    the cache, each lane's written contiguously)."""
    for a in range(src.shape[0]):
        for b in range(nb):
            for c in range(ncol):
                dst[i0 + b, a, c] = src[a, c, b]


@jit
def _lane_scatter(Mw, Mq, X, lane, i0, nb, m, S_out, t_out, res_out, pm_out):
    """S_i, t_i, the stage residual and the smallest pivot of the chunk's intervals, from lanes:
    the x rows of stage j from X[j], the q rows from Mq, the w rows from Mw (the columns after
    the factors); S is zero left of column 3 (the stages never see x), and of 7 in the w rows."""
    for b in range(nb):
        i = i0 + b
        res_out[i] = lane[1, b]
        pm_out[i] = lane[2, b]
        for j in range(m):
            for a in range(3):
                row = _N * j + a
                for c in range(3):
                    S_out[i, row, c] = 0.0
                for c in range(10):
                    S_out[i, row, 3 + c] = X[j, a, c, b]
                t_out[i, row] = X[j, a, 10, b]
            for a in range(4):
                row = _N * j + 3 + a
                for c in range(3):
                    S_out[i, row, c] = 0.0
                for c in range(10):
                    S_out[i, row, 3 + c] = Mq[4 * j + a, 4 * m + c, b]
                t_out[i, row] = Mq[4 * j + a, 4 * m + 10, b]
            for a in range(6):
                row = _N * j + 7 + a
                for c in range(7):
                    S_out[i, row, c] = 0.0
                for c in range(6):
                    S_out[i, row, 7 + c] = Mw[6 * j + a, 6 * m + c, b]
                t_out[i, row] = Mw[6 * j + a, 6 * m + 6, b]


@jit
def _lane_keep(Mw, Mq, Jqw, Jxq, pw, pq, i0, nb, m, Fw, Fq, Pw, Pq, Cqw, Cxq):
    """Keep the chunk's factored stage matrices Mw, Mq with their pivots and the coupling blocks
    dq'/dw, dx'/dq of the Jacobian at the stages, interval by interval, for
    :func:`.collocation._frozen_correction`."""
    _lane_rows(Mw, 6 * m, nb, Fw, i0)
    _lane_rows(Mq, 4 * m, nb, Fq, i0)
    for b in range(nb):
        i = i0 + b
        for a in range(6 * m):
            Pw[i, a] = pw[a, b]
        for a in range(4 * m):
            Pq[i, a] = pq[a, b]
        for j in range(m):
            for a in range(4):
                for c in range(6):
                    Cqw[i, j, a, c] = Jqw[j, a, c, b]
            for a in range(3):
                for c in range(4):
                    Cxq[i, j, a, c] = Jxq[j, a, c, b]


@jit
def linearise_clamped(Ymesh, Kst, hs, Xs, p, Ga, S_out, t_out, res_out, pm_out, keep, Fw, Fq, Pw, Pq, Cqw, Cxq):
    """:func:`.collocation._interval_clamped` on every interval i < N = hs.size at y_i = Ymesh[i]
    and the stages Kst (N, m, 13), :data:`LANES` intervals at a time: the stage sensitivities
    S_out[i] = dK_i/dy_i (N, 13 m, 13) and Newton corrections t_out[i] (N, 13 m) (dK_i = S_i dy_i
    + t_i, the linearised stage equations K_j = g(y + h sum_l A_jl K_l), eqs. (2)-(3), (26)-(31)),
    the largest stage residual res_out[i] and smallest pivot magnitude pm_out[i] (0: singular).
    With ``keep``, also what :func:`.collocation._frozen_correction` takes of each interval: the
    factored stage matrices Fw (N, 6m, 6m) and Fq (N, 4m, 4m) (U and the multipliers of L) with
    their pivots Pw, Pq (LAPACK getrf's convention) and the coupling blocks Cqw (N, m, 4, 6) =
    dq'/dw and Cxq (N, m, 3, 4) = dx'/dq at the stages."""
    N = hs.shape[0]
    m = Ga.shape[0]
    Mw, Mq, r, Jw, Jqq, Jqw, Jxq, X, V, U, pw, pq, lane, inv = _lane_work(m)
    Ystage = np.empty(_N)
    gv = np.empty(_N)
    J = np.empty((_N, _N))
    for i0 in range(0, N, LANES):
        nb = min(LANES, N - i0)
        _lane_stages(Ymesh, Kst, hs, Xs, p, Ga, i0, nb, r, Jw, Jqq, Jqw, Jxq, lane, Ystage, gv, J)
        _lane_chunk(Ga, nb, Mw, Mq, r, Jw, Jqq, Jqw, Jxq, X, V, U, pw, pq, lane, inv)
        _lane_scatter(Mw, Mq, X, lane, i0, nb, m, S_out, t_out, res_out, pm_out)
        if keep:
            _lane_keep(Mw, Mq, Jqw, Jxq, pw, pq, i0, nb, m, Fw, Fq, Pw, Pq, Cqw, Cxq)
