"""Evaluating a collocation solution of the clamped rod between its mesh points, compiled (see
:mod:`._jit`): :func:`gauss_partial_steps`.

The state at s in a mesh interval [s_i, s_i+1] is the Gauss step of width s - s_i from the mesh
value Y_i (the collocation polynomial of the step is the solution's own interpolant of order 8):
its stage equations K_j = g(Y_i + h sum_l A_jl K_l) are solved at fixed Y_i, and only the end value
Y_i + h sum_j b_j K_j is wanted, no derivative.  :func:`.collocation.gauss_step_maps` solves the
same equations with the stage sensitivities at every Newton iteration and the step derivative at
the end (13 right-hand sides in each elimination); here each Newton correction is the one
right-hand side of :func:`.collocation._stage_correction_clamped`, about a third of that work.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .collocation import _clamped_work, _stage_correction_clamped, _stage_residual_clamped

__all__ = ["gauss_partial_steps"]


@jit
def gauss_partial_steps(Y0, K, h, Xs, p, Ga, Gb, tol, max_iter, out):
    """Gauss steps of the clamped rod (n = 13) from Y0[k] over h[k] for every k: the stages K[k]
    (m, 13) (a first guess, updated in place) solved by Newton's method until the stage residual is
    at most ``tol`` max(1, |K|), at most ``max_iter`` corrections; out[k] = Y0[k] + h[k] sum_j b_j K[k, j].
    Returns the largest final stage residual relative to max(1, |K|) (inf: a singular stage
    matrix, or no convergence)."""
    m = Ga.shape[0]
    n = 13
    J = np.empty((m, n, n))
    Ystage = np.empty(n)
    gv = np.empty(n)
    dK = np.empty((m, n))
    work = _clamped_work(m)
    worst = 0.0
    for k in range(h.shape[0]):
        Ki = K[k]
        big = 1.0
        for j in range(m):
            for q in range(n):
                big = max(big, abs(Ki[j, q]))
        res = _stage_residual_clamped(Y0[k], Ki, h[k], Xs, p, Ga, Ystage, gv)
        it = 0
        while res > tol * big:
            if it >= max_iter:
                return np.inf
            if _stage_correction_clamped(Y0[k], Ki, h[k], Xs, p, Ga, J, Ystage, gv, work, dK) == 0.0:
                return np.inf
            for j in range(m):
                for q in range(n):
                    Ki[j, q] += dK[j, q]
            it += 1
            res = _stage_residual_clamped(Y0[k], Ki, h[k], Xs, p, Ga, Ystage, gv)
        worst = max(worst, res / big)
        for q in range(n):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * Ki[j, q]
            out[k, q] = Y0[k, q] + h[k] * acc
    return worst
