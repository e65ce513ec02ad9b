"""Gauss-Legendre collocation (m = 4 stages, order 8 at the mesh points), condensed per interval,
and the band solver of the mesh equations with separated boundary conditions, compiled (see
:mod:`._jit`).

The kernels take the dimension n of the state from the arrays and the system by its number
``kind``: :data:`KIRCHHOFF` (the 6-D system (26)-(31) in deviation form, :mod:`.system`) or
:data:`CLAMPED` (the 13-component finite rod (x, q, F, kappa), :mod:`.clamped`)."""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .batched import linearise_clamped
from .clamped import clamped_jac, clamped_rhs
from .system import dev_rhs, jac_dev

__all__ = ["GAUSS_A", "GAUSS_B", "GAUSS_C", "KIRCHHOFF", "CLAMPED", "gauss_newton_system", "gauss_newton_kirchhoff",
           "gauss_stage_guess", "gauss_update", "gauss_step_maps",
           "gauss_newton_generic", "gauss_shoot_clamped", "gauss_shoot_derivatives", "gauss_segment_products",
           "bvp_banded_solve", "bvp_band_matrix"]

_GAUSS_M = 4
#: the systems the kernels know (the ``kind`` argument)
KIRCHHOFF = 0
CLAMPED = 1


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
def _system_rhs(kind, Y, Xs, p, out):
    """Y' of the system ``kind`` at X* + Y."""
    if kind == CLAMPED:
        clamped_rhs(Y, Xs, p, out)
    else:
        dev_rhs(Y, Xs, p, 0, out)


@jit
def _system_jac(kind, Y, Xs, p, J):
    """The Jacobian of the system ``kind`` at X* + Y."""
    if kind == CLAMPED:
        clamped_jac(Y, Xs, p, J)
    else:
        jac_dev(Y, Xs, p, J)


@jit
def _lu_factor_solve(M, R, piv):
    """Solve M X = R (M n x n, R n x k) by Gaussian elimination with partial pivoting, R overwritten
    by X; on return M holds U and, below the diagonal, the multipliers of L, and piv[c] the row
    swapped with row c at step c (LAPACK getrf's convention), for :func:`_lu_apply`.  Returns the
    smallest pivot magnitude (0: singular)."""
    n = M.shape[0]
    k = R.shape[1]
    pmin = np.inf
    for c in range(n):
        p = c
        best = abs(M[c, c])
        for r in range(c + 1, n):
            if abs(M[r, c]) > best:
                best = abs(M[r, c])
                p = r
        pmin = min(pmin, best)
        piv[c] = p
        if best == 0.0:
            return 0.0
        if p != c:
            for j in range(n):
                M[c, j], M[p, j] = M[p, j], M[c, j]
            for j in range(k):
                R[c, j], R[p, j] = R[p, j], R[c, j]
        inv = 1.0 / M[c, c]
        for r in range(c + 1, n):
            f = M[r, c] * inv
            M[r, c] = f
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
def _lu_apply(M, piv, b):
    """Solve with the factors of :func:`_lu_factor_solve`: b (n,) is overwritten by M^-1 b.  The
    factorisation swaps whole rows, multipliers included (getrf's P A = L U), so all the row swaps
    are applied to b first (getrs), then the two triangular solves."""
    n = M.shape[0]
    for c in range(n):
        p = piv[c]
        if p != c:
            b[c], b[p] = b[p], b[c]
    for c in range(n):
        for r in range(c + 1, n):
            b[r] -= M[r, c] * b[c]
    for c in range(n - 1, -1, -1):
        acc = b[c]
        for q in range(c + 1, n):
            acc -= M[c, q] * b[q]
        b[c] = acc / M[c, c]


@jit
def _clamped_work(m):
    """The scratch arrays of :func:`_interval_clamped` for m stages: (Mw, Bw, Mq, Bq, V, U, pw, pq),
    pw and pq the pivots of the factored Mw and Mq."""
    return (np.empty((6 * m, 6 * m)), np.empty((6 * m, 7)), np.empty((4 * m, 4 * m)), np.empty((4 * m, 11)),
            np.empty((6, 7)), np.empty((4, 11)), np.empty(6 * m, dtype=np.int64), np.empty(4 * m, dtype=np.int64))


@jit
def _interval_clamped(y, Ki, h, Xs, p, Ga, R, J, Ystage, gv, work):
    """:func:`_interval` for the clamped rod (n = 13), by blocks: the (F, kappa) stages do not see q
    and x, the q stages not x, and x' = d3(q) (eqs. (2)-(3)): the stage system is block triangular
    in the groups w = (F, kappa), q, x, with the x block the identity, and the stages never depend
    on the mesh value of x (those columns of S are zero).  Solved group by group (a fifth of the
    work of the full elimination).  Fills R as :func:`_interval` does; ``work`` is
    :func:`_clamped_work` (no allocation per interval), left with the factored Mw and Mq and their
    pivots (what :func:`.batched.linearise_clamped` keeps, many intervals at a time)."""
    m = Ga.shape[0]
    n = 13
    res_max = 0.0
    for j in range(m):
        for q in range(n):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * Ki[l, q]
            Ystage[q] = y[q] + h * acc
        clamped_rhs(Ystage, Xs, p, gv)
        clamped_jac(Ystage, Xs, p, J[j])
        for q in range(n):
            res_max = max(res_max, abs(gv[q] - Ki[j, q]))
            R[n * j + q, n] = gv[q] - Ki[j, q]
    for r_ in range(n * m):
        for c in range(n):
            R[r_, c] = 0.0
    # w = (F, kappa): (I - h A (x) Jww) dKw = Jww dy_w + r_w; 6 columns for dy_w, 1 for t
    Mw, Bw, Mq, Bq, V, U, pw, pq = work
    for j in range(m):
        for a in range(6):
            row = 6 * j + a
            for l in range(m):
                f = -h * Ga[j, l]
                for b in range(6):
                    Mw[row, 6 * l + b] = f * J[j, 7 + a, 7 + b]
            Mw[row, row] += 1.0
            for b in range(6):
                Bw[row, b] = J[j, 7 + a, 7 + b]
            Bw[row, 6] = R[n * j + 7 + a, n]
    pm = _lu_factor_solve(Mw, Bw, pw)
    # q: (I - h A (x) Jqq) dKq = Jqq dy_q + Jqw (dy_w + h sum_l A_jl dKw_l) + r_q
    # columns: dy_q (4), dy_w (6), t (1)
    for j in range(m):
        for b in range(6):
            for c in range(7):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * Bw[6 * l + b, c]
                V[b, c] = h * acc
        for a in range(4):
            row = 4 * j + a
            for l in range(m):
                f = -h * Ga[j, l]
                for b in range(4):
                    Mq[row, 4 * l + b] = f * J[j, 3 + a, 3 + b]
            Mq[row, row] += 1.0
            for b in range(4):
                Bq[row, b] = J[j, 3 + a, 3 + b]
            for c in range(7):
                acc = 0.0
                for b in range(6):
                    acc += J[j, 3 + a, 7 + b] * V[b, c]
                if c < 6:
                    acc += J[j, 3 + a, 7 + c]
                    Bq[row, 4 + c] = acc
                else:
                    Bq[row, 10] = acc + R[n * j + 3 + a, n]
    pm = min(pm, _lu_factor_solve(Mq, Bq, pq))
    # x: dKx = Jxq (dy_q + h sum_l A_jl dKq_l) + r_x; columns dy_q (4), dy_w (6), t (1)
    for j in range(m):
        for b in range(4):
            for c in range(11):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * Bq[4 * l + b, c]
                U[b, c] = h * acc
        for a in range(3):
            row = n * j + a
            for c in range(11):
                acc = 0.0
                for b in range(4):
                    acc += J[j, a, 3 + b] * U[b, c]
                if c < 4:
                    acc += J[j, a, 3 + c]
                    R[row, 3 + c] = acc
                elif c < 10:
                    R[row, 3 + c] = acc
                else:
                    R[row, n] = acc + R[row, n]
    for j in range(m):
        for a in range(6):
            for c in range(6):
                R[n * j + 7 + a, 7 + c] = Bw[6 * j + a, c]
            R[n * j + 7 + a, n] = Bw[6 * j + a, 6]
        for a in range(4):
            for c in range(10):
                R[n * j + 3 + a, 3 + c] = Bq[4 * j + a, c]
            R[n * j + 3 + a, n] = Bq[4 * j + a, 10]
    return res_max, pm


@jit
def _stage_correction_clamped(y, Ki, h, Xs, p, Ga, J, Ystage, gv, work, dK):
    """The Newton correction dK (m, 13) of the stages of one interval of the clamped rod at fixed y,
    without the sensitivities S of :func:`_interval_clamped` (the same block elimination, one
    right-hand side).  Returns the smallest pivot."""
    m = Ga.shape[0]
    n = 13
    Mw, Bw, Mq, Bq, V, U = work[0], work[1], work[2], work[3], work[4], work[5]
    for j in range(m):
        for q in range(n):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * Ki[l, q]
            Ystage[q] = y[q] + h * acc
        clamped_rhs(Ystage, Xs, p, gv)
        clamped_jac(Ystage, Xs, p, J[j])
        for q in range(n):
            dK[j, q] = gv[q] - Ki[j, q]
    bw = Bw[:, 6:7]
    for j in range(m):
        for a in range(6):
            row = 6 * j + a
            for l in range(m):
                f = -h * Ga[j, l]
                for b in range(6):
                    Mw[row, 6 * l + b] = f * J[j, 7 + a, 7 + b]
            Mw[row, row] += 1.0
            bw[row, 0] = dK[j, 7 + a]
    pm = _lu_factor_solve(Mw, bw, work[6])
    bq = Bq[:, 10:11]
    for j in range(m):
        for b in range(6):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * bw[6 * l + b, 0]
            V[b, 0] = h * acc
        for a in range(4):
            row = 4 * j + a
            for l in range(m):
                f = -h * Ga[j, l]
                for b in range(4):
                    Mq[row, 4 * l + b] = f * J[j, 3 + a, 3 + b]
            Mq[row, row] += 1.0
            acc = dK[j, 3 + a]
            for b in range(6):
                acc += J[j, 3 + a, 7 + b] * V[b, 0]
            bq[row, 0] = acc
    pm = min(pm, _lu_factor_solve(Mq, bq, work[7]))
    for j in range(m):
        for b in range(4):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * bq[4 * l + b, 0]
            U[b, 0] = h * acc
        for a in range(3):
            acc = dK[j, a]
            for b in range(4):
                acc += J[j, a, 3 + b] * U[b, 0]
            dK[j, a] = acc
        for a in range(4):
            dK[j, 3 + a] = bq[4 * j + a, 0]
        for a in range(6):
            dK[j, 7 + a] = bw[6 * j + a, 0]
    return pm


@jit
def _frozen_correction(y, Ki, h, Xs, p, Ga, i, Fw, Fq, Pw, Pq, Cqw, Cxq, Ystage, gv, dK, bw, bq, V, U, goal):
    """A simplified-Newton correction dK of the stages of interval i of the clamped rod: the exact
    stage residual, solved with the stage matrices of the last linearisation of that interval
    (:func:`.batched.linearise_clamped` with ``keep``: Fw, Fq, Pw, Pq, and the coupling blocks
    Cqw = dq'/dw, Cxq = dx'/dq at its stages; the block elimination of
    :func:`_stage_correction_clamped` with the factors kept, no Jacobian and no factorisation).
    Returns the largest stage residual; when it is at most ``goal``, dK is not computed (zero)."""
    m = Ga.shape[0]
    n = 13
    res = 0.0
    for j in range(m):
        for q in range(n):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * Ki[l, q]
            Ystage[q] = y[q] + h * acc
        clamped_rhs(Ystage, Xs, p, gv)
        for q in range(n):
            r = gv[q] - Ki[j, q]
            dK[j, q] = r
            res = max(res, abs(r))
    if res <= goal:
        for j in range(m):
            for q in range(n):
                dK[j, q] = 0.0
        return res
    for j in range(m):
        for a in range(6):
            bw[6 * j + a] = dK[j, 7 + a]
    _lu_apply(Fw[i], Pw[i], bw)
    for j in range(m):
        for b in range(6):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * bw[6 * l + b]
            V[b] = h * acc
        for a in range(4):
            acc = dK[j, 3 + a]
            for b in range(6):
                acc += Cqw[i, j, a, b] * V[b]
            bq[4 * j + a] = acc
    _lu_apply(Fq[i], Pq[i], bq)
    for j in range(m):
        for b in range(4):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * bq[4 * l + b]
            U[b] = h * acc
        for a in range(3):
            acc = dK[j, a]
            for b in range(4):
                acc += Cxq[i, j, a, b] * U[b]
            dK[j, a] = acc
        for a in range(4):
            dK[j, 3 + a] = bq[4 * j + a]
        for a in range(6):
            dK[j, 7 + a] = bw[6 * j + a]
    return res


@jit
def _interval(kind, y, Ki, h, Xs, p, Ga, M, R, J, Ystage, gv, work):
    """The stage equations K_j = g(X* + y + h sum_l A_jl K_l) of one interval, linearised and solved:
    on return R[:, :n] = S (dK = S dy + t) and R[:, n] = t, the Newton correction of the stages at
    fixed y.  Returns (max stage residual, smallest pivot).  ``work``: :func:`_clamped_work`."""
    if kind == CLAMPED:
        return _interval_clamped(y, Ki, h, Xs, p, Ga, R, J, Ystage, gv, work)
    m = Ga.shape[0]
    n = y.shape[0]
    res_max = 0.0
    for j in range(m):
        for q in range(n):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * Ki[l, q]
            Ystage[q] = y[q] + h * acc
        _system_rhs(kind, Ystage, Xs, p, gv)
        _system_jac(kind, Ystage, Xs, p, J[j])
        for q in range(n):
            r = gv[q] - Ki[j, q]
            R[n * j + q, n] = r
            res_max = max(res_max, abs(r))
    # M = I - h (A (x) J_j) row-blockwise; RHS columns 0..n-1: J_j (for dy)
    for j in range(m):
        for q in range(n):
            row = n * j + q
            for l in range(m):
                a = -h * Ga[j, l]
                for r_ in range(n):
                    M[row, n * l + r_] = a * J[j, q, r_]
            M[row, row] += 1.0
            for r_ in range(n):
                R[row, r_] = J[j, q, r_]
    pm = _lu_factor_solve(M, R, np.empty(M.shape[0], dtype=np.int64))
    return res_max, pm


#: the kept factors of :func:`.batched.linearise_clamped` where none are kept
_NO_KEEP = (np.empty((0, 0, 0)), np.empty((0, 0, 0)), np.empty((0, 0), dtype=np.int64), np.empty((0, 0), dtype=np.int64),
            np.empty((0, 0, 0, 0)), np.empty((0, 0, 0, 0)))


def gauss_newton_system(kind, Ymesh, Kst, hs, Xs, p, Ga, Gb, G_out, c_out, S_out, t_out, kept=None):
    """Linearise the Gauss collocation equations of Y' = g(X* + Y) (system ``kind``) on every
    interval and eliminate the stage unknowns.

    Unknowns: mesh values Ymesh (N+1, n) and stage derivatives Kst (N, m, n).  Equations per
    interval i (width h = hs[i]): K_j = g(X* + y_i + h sum_l A_jl K_l) and
    y_{i+1} = y_i + h sum_j b_j K_j.  With the Newton corrections dK = S_i dy_i + t_i the mesh
    equations become dy_{i+1} = G_i dy_i + c_i; this fills G_out (N, n, n), c_out (N, n) and
    S_out (N, n m, n), t_out (N, n m).  Returns (max residual, smallest pivot).

    The clamped rod's intervals are linearised many at a time (:func:`.batched.linearise_clamped`,
    the numbers of the scalar :func:`_interval_clamped`), the others one by one
    (:func:`gauss_newton_generic`).  Plain Python over the two kernels, not a kernel: a kernel
    calling :func:`.batched.linearise_clamped` would compile its code once more (some 10 s).
    ``kept`` (the clamped rod only): the arrays (Fw, Fq, Pw, Pq, Cqw, Cxq) that receive the factored
    stage matrices (see :func:`.batched.linearise_clamped`)."""
    if kind != CLAMPED:
        return gauss_newton_generic(kind, Ymesh, Kst, hs, Xs, p, Ga, Gb, G_out, c_out, S_out, t_out)
    N = hs.shape[0]
    res, pm = np.empty(N), np.empty(N)
    linearise_clamped(Ymesh, Kst, hs, Xs, p, Ga, S_out, t_out, res, pm, kept is not None,
                      *(_NO_KEEP if kept is None else kept))
    rmesh = _condense(Ymesh, Kst, hs, Gb, S_out, t_out, G_out, c_out)
    return max(float(np.max(res, initial=0.0)), rmesh), float(np.min(pm, initial=np.inf))


@jit
def gauss_newton_generic(kind, Ymesh, Kst, hs, Xs, p, Ga, Gb, G_out, c_out, S_out, t_out):
    """:func:`gauss_newton_system` interval by interval (:func:`_interval`), for any ``kind``."""
    N = hs.shape[0]
    m = Ga.shape[0]
    n = Ymesh.shape[1]
    nm = n * m
    res_max = 0.0
    pmin = np.inf
    M = np.empty((nm, nm))
    R = np.empty((nm, n + 1))
    J = np.empty((m, n, n))
    Ystage = np.empty(n)
    gv = np.empty(n)
    work = _clamped_work(m)
    for i in range(N):
        rm, pm_i = _interval(kind, Ymesh[i], Kst[i], hs[i], Xs, p, Ga, M, R, J, Ystage, gv, work)
        res_max = max(res_max, rm)
        pmin = min(pmin, pm_i)
        for row in range(nm):
            for r_ in range(n):
                S_out[i, row, r_] = R[row, r_]
            t_out[i, row] = R[row, n]
    return max(res_max, _condense(Ymesh, Kst, hs, Gb, S_out, t_out, G_out, c_out)), pmin


@jit
def _condense(Ymesh, Kst, hs, Gb, S, t, G_out, c_out):
    """The mesh equations y_{i+1} = y_i + h sum_j b_j K_j with dK_i = S_i dy_i + t_i: G_out[i] =
    I + h sum_j b_j S_ij and c_out[i] = y_i + h sum_j b_j (K_ij + t_ij) - y_{i+1}.  Returns the
    largest mesh residual |y_i + h sum_j b_j K_ij - y_{i+1}|."""
    N = hs.shape[0]
    m = Gb.shape[0]
    n = Ymesh.shape[1]
    res_max = 0.0
    for i in range(N):
        h = hs[i]
        for q in range(n):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * Kst[i, j, q]
            rmesh = Ymesh[i, q] + h * acc - Ymesh[i + 1, q]
            res_max = max(res_max, abs(rmesh))
            cc = rmesh
            for j in range(m):
                cc += h * Gb[j] * t[i, n * j + q]
            c_out[i, q] = cc
            for r_ in range(n):
                g = 1.0 if r_ == q else 0.0
                for j in range(m):
                    g += h * Gb[j] * S[i, n * j + q, r_]
                G_out[i, q, r_] = g
    return res_max


@jit
def gauss_newton_kirchhoff(Ymesh, Kst, hs, Xs, p, Ga, Gb, G_out, c_out, S_out, t_out):
    """:func:`gauss_newton_system` for the 6-D system (26)-(31) (:data:`KIRCHHOFF`) with the
    dimension fixed at compile time: loops of known length, no dispatch on the system (some 3
    times faster than the n-generic kernel, and compiled without the 13-D system).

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
    piv = np.empty(nm, dtype=np.int64)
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
        pm = _lu_factor_solve(M, R, piv)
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
def gauss_step_maps(kind, Ymesh, Kst, hs, Xs, p, Ga, Gb, tol, max_iter, Phi_out, G_out):
    """The Gauss step map of every interval: y_i -> Phi_i(y_i) = y_i + h sum_j b_j K_j with the stage
    equations solved by Newton's method at fixed y_i (from the stages Kst, updated in place) to a
    correction below ``tol`` (at most ``max_iter`` iterations), and its derivative
    G_i = I + h sum_j b_j S_j (implicit function theorem).  Fills Phi_out (N, n), G_out (N, n, n).
    Returns the largest last stage correction (above ``tol``: not converged; inf: singular)."""
    N = hs.shape[0]
    m = Ga.shape[0]
    n = Ymesh.shape[1]
    nm = n * m
    M = np.empty((nm, nm))
    R = np.empty((nm, n + 1))
    J = np.empty((m, n, n))
    Ystage = np.empty(n)
    gv = np.empty(n)
    work = _clamped_work(m)
    worst = 0.0
    for i in range(N):
        h = hs[i]
        step = np.inf
        for _ in range(max_iter):
            _, pm = _interval(kind, Ymesh[i], Kst[i], h, Xs, p, Ga, M, R, J, Ystage, gv, work)
            if pm == 0.0:
                return np.inf
            step = 0.0
            for j in range(m):
                for q in range(n):
                    d = R[n * j + q, n]
                    Kst[i, j, q] += d
                    step = max(step, abs(d))
            if step <= tol:
                break
        # the derivative at the converged stages
        _, pm = _interval(kind, Ymesh[i], Kst[i], h, Xs, p, Ga, M, R, J, Ystage, gv, work)
        if pm == 0.0:
            return np.inf
        worst = max(worst, step)
        for q in range(n):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * Kst[i, j, q]
            Phi_out[i, q] = Ymesh[i, q] + h * acc
            for r_ in range(n):
                g = 1.0 if r_ == q else 0.0
                for j in range(m):
                    g += h * Gb[j] * R[n * j + q, r_]
                G_out[i, q, r_] = g
    return worst


@jit
def _stage_residual_clamped(y, Ki, h, Xs, p, Ga, Ystage, gv):
    """max |g(y + h sum_l A_jl K_l) - K_j| over the stages of one interval of the clamped rod (the
    residual of its stage equations; m right-hand sides, no Jacobian)."""
    m = Ga.shape[0]
    n = 13
    res = 0.0
    for j in range(m):
        for q in range(n):
            acc = 0.0
            for l in range(m):
                acc += Ga[j, l] * Ki[l, q]
            Ystage[q] = y[q] + h * acc
        clamped_rhs(Ystage, Xs, p, gv)
        for q in range(n):
            res = max(res, abs(gv[q] - Ki[j, q]))
    return res


@jit
def gauss_shoot_clamped(Ynodes, first, hs, Kst, Sst, Yst, warm, kept, Fw, Fq, Pw, Pq, Cqw, Cxq, Xs, p, Ga, Gb, tol,
                        max_iter, Ymesh_out, Yend_out):
    """Multiple shooting with Gauss steps for the clamped rod (n = 13): segment k starts at Ynodes[k]
    on mesh point first[k] (first[-1] = N) and is integrated step by step, from the stages Kst
    (updated in place), to mesh point first[k + 1]; cheaper from one call to the next.

    * Predictor: ``Sst`` (N, 13 m, 13) and ``Yst`` (N + 1, 13) hold the stage sensitivities
      S_i = dK_i/dy_i of the last linearisation and the mesh values of the last call (``warm``:
      they do); the stages start from K_i + S_i (y_i - y_i^last), within O(|y_i - y_i^last|^2).
    * Simplified Newton: while they contract, stage corrections with the factored stage matrices of
      the interval's last linearisation (:func:`_frozen_correction`; ``kept``: Fw, Fq, Pw, Pq, Cqw,
      Cxq hold them), then Newton corrections (:func:`_stage_correction_clamped`), until the stage
      residual (:func:`_stage_residual_clamped`, relative to max(1, |K|)) is below ``tol``.

    Fills the mesh values Ymesh_out (N+1, 13) (a node's row is the node) and the segment ends
    Yend_out (M, 13) (Yend_out[k] - Ynodes[k + 1] is the shooting defect), and Yst (the next
    predictor is of first order even without new sensitivities); the derivatives at the returned
    stages are :func:`gauss_shoot_derivatives`.  Returns the largest final stage residual relative
    to max(1, |K|) (inf: a singular stage system, or ``max_iter`` iterations without convergence)."""
    M = first.shape[0] - 1
    m = Ga.shape[0]
    n = 13
    J = np.empty((m, n, n))
    Ystage = np.empty(n)
    gv = np.empty(n)
    work = _clamped_work(m)
    dK = np.empty((m, n))
    dy = np.empty(n)
    y = np.empty(n)
    bw = np.empty(6 * m)
    bq = np.empty(4 * m)
    V1 = np.empty(6)
    U1 = np.empty(4)
    worst = 0.0
    for k in range(M):
        for q in range(n):
            y[q] = Ynodes[k, q]
            Ymesh_out[first[k], q] = y[q]
        for i in range(first[k], first[k + 1]):
            h = hs[i]
            Ki = Kst[i]
            if warm:  # K += S (y - y_last)
                for q in range(n):
                    dy[q] = y[q] - Yst[i, q]
                for j in range(m):
                    for q in range(n):
                        acc = 0.0
                        for r_ in range(n):
                            acc += Sst[i, n * j + q, r_] * dy[r_]
                        Ki[j, q] += acc
            big = 1.0  # the residual is relative to max(1, |K|): its rounding floor
            for j in range(m):
                for q in range(n):
                    big = max(big, abs(Ki[j, q]))
            goal = tol * big
            res = np.inf  # the residual before the last correction: an upper bound of the one after it
            if kept:
                prev = np.inf
                for _ in range(max_iter):
                    r0 = _frozen_correction(y, Ki, h, Xs, p, Ga, i, Fw, Fq, Pw, Pq, Cqw, Cxq, Ystage, gv, dK, bw, bq,
                                            V1, U1, goal)
                    if not r0 < 0.5 * prev:  # not contracting (or not finite): Newton below
                        break
                    if r0 <= goal:
                        res = r0
                        break
                    for j in range(m):
                        for q in range(n):
                            Ki[j, q] += dK[j, q]
                    res = r0
                    prev = r0
            if res > goal:
                res = _stage_residual_clamped(y, Ki, h, Xs, p, Ga, Ystage, gv)
            it = 0
            while res > goal:
                if it >= max_iter:
                    return np.inf
                if _stage_correction_clamped(y, Ki, h, Xs, p, Ga, J, Ystage, gv, work, dK) == 0.0:
                    return np.inf
                for j in range(m):
                    for q in range(n):
                        Ki[j, q] += dK[j, q]
                it += 1
                res = _stage_residual_clamped(y, Ki, h, Xs, p, Ga, Ystage, gv)
            worst = max(worst, res / big)
            for q in range(n):
                Yst[i, q] = y[q]
                acc = 0.0
                for j in range(m):
                    acc += Gb[j] * Ki[j, q]
                Ymesh_out[i + 1, q] = y[q] + h * acc
                y[q] = Ymesh_out[i + 1, q]
        for q in range(n):
            Yend_out[k, q] = y[q]
    return worst


def gauss_shoot_derivatives(first, hs, Kst, Ymesh, Sst, Fw, Fq, Pw, Pq, Cqw, Cxq, Xs, p, Ga, Gb, Gseg_out):
    """The derivatives of the shoot :func:`gauss_shoot_clamped` at the stages Kst and mesh values
    Ymesh it returned: the linearisation of every interval (:func:`.batched.linearise_clamped`,
    many intervals at a time) gives the stage sensitivities Sst = dK_i/dy_i (the next predictor),
    the kept factors Fw, Fq, Pw, Pq, Cqw, Cxq (the next simplified Newton) and the step derivatives
    G_i = I + h sum_j b_j S_ij, the derivatives of the discrete step maps at these stages (exact to
    their residual); Gseg_out (M, 13, 13) the segment derivatives, the products of the G_i
    (:func:`gauss_segment_products`).  Returns False when a stage matrix is singular.  Plain Python
    over the two kernels (see :func:`gauss_newton_system`)."""
    N = hs.shape[0]
    res, pm = np.empty(N), np.empty(N)
    t = np.empty((N, Sst.shape[1]))  # the Newton corrections at the converged stages: not needed
    linearise_clamped(Ymesh, Kst, hs, Xs, p, Ga, Sst, t, res, pm, True, Fw, Fq, Pw, Pq, Cqw, Cxq)
    if not np.all(pm > 0.0):
        return False
    gauss_segment_products(first, hs, Gb, Sst, Gseg_out)
    return True


@jit
def gauss_segment_products(first, hs, Gb, Sst, Gseg_out):
    """Gseg_out[k] = G_{i1 - 1} ... G_{i0} (i0 = first[k], i1 = first[k + 1]) with the step
    derivatives G_i = I + h sum_j b_j S_ij.  They are block triangular in (x, q, w) (the stages see
    neither x nor, in w, q): row q has non-zero entries from column lo on only, and so have the
    products."""
    M = first.shape[0] - 1
    m = Gb.shape[0]
    n = 13
    Gi = np.empty((n, n))
    Gacc = np.empty((n, n))
    tmp = np.zeros((n, n))
    hb = np.empty(m)
    for k in range(M):
        for q in range(n):
            for r_ in range(n):
                Gacc[q, r_] = 1.0 if q == r_ else 0.0
        for i in range(first[k], first[k + 1]):
            for j in range(m):
                hb[j] = hs[i] * Gb[j]
            for q in range(n):
                lo = 0 if q < 3 else (3 if q < 7 else 7)
                for r_ in range(lo, n):
                    g = 1.0 if r_ == q else 0.0
                    for j in range(m):
                        g += hb[j] * Sst[i, n * j + q, r_]
                    Gi[q, r_] = g
            for q in range(n):
                lo = 0 if q < 3 else (3 if q < 7 else 7)
                for r_ in range(lo, n):
                    acc = 0.0
                    for l in range(lo, n):
                        acc += Gi[q, l] * Gacc[l, r_]
                    tmp[q, r_] = acc
            for q in range(n):
                for r_ in range(n):
                    Gacc[q, r_] = tmp[q, r_]
        for q in range(n):
            for r_ in range(n):
                Gseg_out[k, q, r_] = Gacc[q, r_]


@jit
def gauss_stage_guess(kind, Yst, Xs, p, Kst):
    """Stage derivatives K = g(X* + Y) from stage values Yst (N, m, n)."""
    N, m = Yst.shape[0], Yst.shape[1]
    for i in range(N):
        for j in range(m):
            _system_rhs(kind, Yst[i, j], Xs, p, Kst[i, j])


@jit
def gauss_update(Ymesh, Kst, dy, S, t):
    """Apply the Newton correction: y += dy, K_i += S_i dy_i + t_i."""
    N, m, n = Kst.shape[0], Kst.shape[1], Kst.shape[2]
    for i in range(N):
        for j in range(m):
            for q in range(n):
                acc = t[i, n * j + q]
                for r in range(n):
                    acc += S[i, n * j + q, r] * dy[i, r]
                Kst[i, j, q] += acc
    for i in range(N + 1):
        for q in range(n):
            Ymesh[i, q] += dy[i, q]


@jit
def _larger(amax, v):
    """max(amax, |v|), and NaN once either is NaN (the band matrix of a failed linearisation)."""
    a = abs(v)
    if amax != amax or a != a:
        return np.nan
    return a if a > amax else amax


@jit
def bvp_band_matrix(G, c, BL, rL, BR, rR):
    """The band system of :func:`bvp_banded_solve` in LAPACK's ``gbsv`` storage: returns
    (ab (2 kl + ku + 1, n), Fortran-ordered, b (n,), kl, ku, the largest |entry|, NaN if an entry
    is not finite) with ab[kl + ku + i - j, j] = a_ij."""
    N = G.shape[0]
    d = G.shape[1]
    kL = BL.shape[0]
    n = d * (N + 1)
    kl = kL + d - 1
    ku = 2 * d - 1 - kL
    off = kl + ku
    ab = np.zeros((n, 2 * kl + ku + 1)).T  # Fortran order: what gbsv takes without a copy, and the
    b = np.empty(n)                          # entries of one column are neighbours in memory
    amax = 1.0  # the identity blocks
    for r in range(kL):
        for q in range(d):
            ab[off + r - q, q] = BL[r, q]
            amax = _larger(amax, BL[r, q])
        b[r] = rL[r]
    for i in range(N):
        for q in range(d):
            row = kL + d * i + q
            for q2 in range(d):
                col = d * i + q2
                ab[off + row - col, col] = -G[i, q, q2]
                amax = _larger(amax, G[i, q, q2])
            col = d * i + d + q
            ab[off + row - col, col] += 1.0
            b[row] = c[i, q]
    for r in range(d - kL):
        row = n - (d - kL) + r
        for q in range(d):
            col = d * N + q
            ab[off + row - col, col] = BR[r, q]
            amax = _larger(amax, BR[r, q])
        b[row] = rR[r]
    return ab, b, kl, ku, amax


@jit
def bvp_banded_solve(G, c, BL, rL, BR, rR):
    """Solve BL dy_0 = rL, dy_{i+1} - G_i dy_i = c_i (i < N), BR dy_N = rR for dy (N+1, n).

    The unknowns dy_0..dy_N and the equations in this order form a band matrix (lower bandwidth
    kL + n - 1, upper 2n - 1 - kL for kL = rows of BL); it is factored by Gaussian elimination with
    partial pivoting inside the band (as LAPACK gbsv), which is stable for the dichotomic systems of
    connecting orbits, unlike condensing to a single-shooting matrix product.
    Returns (dy, smallest pivot / largest entry)."""
    N = G.shape[0]
    d = G.shape[1]
    kL = BL.shape[0]
    n = d * (N + 1)
    kl = kL + d - 1
    ku = 2 * d - 1 - kL
    wd = 2 * kl + ku + 1
    A = np.zeros((n, wd))  # A[i, j - i + kl] = a_ij
    b = np.zeros(n)
    for r in range(kL):
        for q in range(d):
            A[r, q - r + kl] = BL[r, q]
        b[r] = rL[r]
    for i in range(N):
        for q in range(d):
            row = kL + d * i + q
            for q2 in range(d):
                A[row, d * i + q2 - row + kl] = -G[i, q, q2]
            A[row, d * i + d + q - row + kl] += 1.0
            b[row] = c[i, q]
    for r in range(d - kL):
        row = n - (d - kL) + r
        for q in range(d):
            A[row, d * N + q - row + kl] = BR[r, q]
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
            return np.zeros((N + 1, d)), 0.0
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
    return x.reshape((N + 1, d)), pmin / amax
