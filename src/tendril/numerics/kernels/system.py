"""The Kirchhoff right-hand side (26)-(31) in deviation form, its Jacobian and the first
integrals (23)-(25) about a fixed point, compiled (see :mod:`._jit`).

Integrating the deviation Y = X - X* instead of the state keeps full relative precision in the
tails, where |Y| is 1e-9 while |X*| is of order 1: the products are expanded as
Delta(UV) = u* dv + du (v* + dv), which has no cancellation.  ``p`` = (K, Lambda, Gamma, tau0)
(:func:`tendril.numerics.system.kernel_params`).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["dev_rhs", "jac_dev", "fixed_point_jacobian", "level_set_deviation", "level_set2"]


@jit
def dev_rhs(W, Xs, p, nv, out):
    """Y' = g(X* + Y) for the deviation Y = W[:6] from the fixed point X* (eqs. (26)-(31) with the intrinsic twist tau0),
    and for ``nv`` tangent vectors Z_k = W[6k:6k+6] the variational equation Z' = g'(X* + Y) Z.

    ``p`` = (K, Lambda, Gamma, tau0).  Exact for any X*: the constant g(X*) = 0 is never formed.
    """
    K = p[0]
    L = p[1]
    G = p[2]
    Gt = G * p[3]
    a0, a1, a2, a3, a4, a5 = Xs[0], Xs[1], Xs[2], Xs[3], Xs[4], Xs[5]
    y0, y1, y2, y3, y4, y5 = W[0], W[1], W[2], W[3], W[4], W[5]
    x0, x1, x2, x3, x4, x5 = a0 + y0, a1 + y1, a2 + y2, a3 + y3, a4 + y4, a5 + y5
    out[0] = (a1 * y5 + y1 * x5) - (a2 * y4 + y2 * x4)
    out[1] = (a2 * y3 + y2 * x3) - (a0 * y5 + y0 * x5)
    out[2] = (a0 * y4 + y0 * x4) - (a1 * y3 + y1 * x3)
    out[3] = y1 + (L - G) * (a5 * y4 + y5 * x4) + Gt * y4
    out[4] = -(y0 + (1.0 - G) * (a5 * y3 + y5 * x3) - K * y5 + Gt * y3) / L
    out[5] = ((1.0 - L) * (a3 * y4 + y3 * x4) - K * y4) / G
    for k in range(1, nv + 1):
        j = 6 * k
        z0, z1, z2, z3, z4, z5 = W[j], W[j + 1], W[j + 2], W[j + 3], W[j + 4], W[j + 5]
        out[j] = z1 * x5 + x1 * z5 - z2 * x4 - x2 * z4
        out[j + 1] = z2 * x3 + x2 * z3 - z0 * x5 - x0 * z5
        out[j + 2] = z0 * x4 + x0 * z4 - z1 * x3 - x1 * z3
        out[j + 3] = z1 + (L - G) * (z5 * x4 + x5 * z4) + Gt * z4
        out[j + 4] = -(z0 + (1.0 - G) * (z5 * x3 + x5 * z3) - K * z5 + Gt * z3) / L
        out[j + 5] = ((1.0 - L) * (z3 * x4 + x3 * z4) - K * z4) / G


@jit
def jac_dev(Y, Xs, p, J):
    """Jacobian g'(X* + Y), eqs. (26)-(31) with tau0 differentiated."""
    K, L, G, Gt = p[0], p[1], p[2], p[2] * p[3]
    x0, x1, x2 = Xs[0] + Y[0], Xs[1] + Y[1], Xs[2] + Y[2]
    x3, x4, x5 = Xs[3] + Y[3], Xs[4] + Y[4], Xs[5] + Y[5]
    for i in range(6):
        for j in range(6):
            J[i, j] = 0.0
    J[0, 1], J[0, 2], J[0, 4], J[0, 5] = x5, -x4, -x2, x1
    J[1, 0], J[1, 2], J[1, 3], J[1, 5] = -x5, x3, x2, -x0
    J[2, 0], J[2, 1], J[2, 3], J[2, 4] = x4, -x3, -x1, x0
    J[3, 1] = 1.0
    J[3, 4] = (L - G) * x5 + Gt
    J[3, 5] = (L - G) * x4
    J[4, 0] = -1.0 / L
    J[4, 3] = -((1.0 - G) * x5 + Gt) / L
    J[4, 5] = -((1.0 - G) * x3 - K) / L
    J[5, 3] = (1.0 - L) * x4 / G
    J[5, 4] = ((1.0 - L) * x3 - K) / G


@jit
def _level_set_row(a, p, y, out):
    """I(X* + y) - I(X*) for the first integrals (23)-(25), expanded exactly in y (each integral is
    quadratic, so no cancellation): out = (dI1, dI2, dI3)."""
    K = p[0]
    L = p[1]
    G = p[2]
    out[0] = (2 * a[3] + y[3]) * y[3] + L * (2 * a[4] + y[4]) * y[4] + G * (2 * a[5] + y[5]) * y[5] + 2 * y[2]
    out[1] = (2 * a[0] + y[0]) * y[0] + (2 * a[1] + y[1]) * y[1] + (2 * a[2] + y[2]) * y[2]
    out[2] = (a[0] * y[3] + y[0] * (a[3] - K + y[3]) + L * (a[1] * y[4] + y[1] * (a[4] + y[4]))
              + G * (a[2] * y[5] + y[2] * (a[5] - p[3] + y[5])))


@jit
def level_set_deviation(Xs, p, Y):
    """:func:`_level_set_row` for every row of Y (n, 6); returns (n, 3)."""
    out = np.empty((Y.shape[0], 3))
    for i in range(Y.shape[0]):
        _level_set_row(Xs, p, Y[i], out[i])
    return out


@jit
def level_set2(Xs, p, Y, r, Gr):
    """dI1, dI2 of :func:`_level_set_row` at Y and their gradients (2 x 6)."""
    L = p[1]
    G = p[2]
    a = Xs
    d = np.empty(3)
    _level_set_row(Xs, p, Y, d)
    r[0] = d[0]
    r[1] = d[1]
    for j in range(6):
        Gr[0, j] = 0.0
        Gr[1, j] = 0.0
    Gr[0, 2] = 2.0
    Gr[0, 3] = 2 * (a[3] + Y[3])
    Gr[0, 4] = 2 * L * (a[4] + Y[4])
    Gr[0, 5] = 2 * G * (a[5] + Y[5])
    for j in range(3):
        Gr[1, j] = 2 * (a[j] + Y[j])


def fixed_point_jacobian(Xs, p):
    """g'(X*) (6, 6) at the fixed point X* (eqs. (26)-(31) differentiated).  Plain Python over
    :func:`jac_dev`: a compiled wrapper would compile jac_dev's code once more (0.6 s of a first
    solve's compilation) and load one more kernel in every process."""
    J = np.empty((6, 6))
    jac_dev(np.zeros(6), np.asarray(Xs, dtype=float), p, J)
    return J
