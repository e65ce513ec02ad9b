"""The 13-component rod state (x, q, F, kappa) of a finite rod (:mod:`tendril.model.clamped`):
right-hand side and Jacobian, compiled (see :mod:`._jit`).

Same calling convention as the 6-D :func:`.system.dev_rhs`: the state is X = X* + Y with a
reference ``Xs`` (zero for the clamped rod) and ``p`` = (K, Lambda, Gamma, tau0).
"""

from __future__ import annotations

from ._jit import jit

__all__ = ["clamped_rhs", "clamped_jac", "clamped_bilinear"]


@jit
def clamped_rhs(Y, Xs, p, out):
    """X' = (d3, q (0, kappa)/2, g(F, kappa)) at X = Xs + Y: eqs. (2)-(3) and (26)-(31) with tau0."""
    K = p[0]
    L = p[1]
    G = p[2]
    Gt = G * p[3]
    w, a, b, c = Xs[3] + Y[3], Xs[4] + Y[4], Xs[5] + Y[5], Xs[6] + Y[6]
    F1, F2, F3 = Xs[7] + Y[7], Xs[8] + Y[8], Xs[9] + Y[9]
    k1, k2, k3 = Xs[10] + Y[10], Xs[11] + Y[11], Xs[12] + Y[12]
    out[0] = 2.0 * (a * c + w * b)
    out[1] = 2.0 * (b * c - w * a)
    out[2] = w * w - a * a - b * b + c * c
    out[3] = -0.5 * (a * k1 + b * k2 + c * k3)
    out[4] = 0.5 * (w * k1 + b * k3 - c * k2)
    out[5] = 0.5 * (w * k2 + c * k1 - a * k3)
    out[6] = 0.5 * (w * k3 + a * k2 - b * k1)
    out[7] = F2 * k3 - F3 * k2
    out[8] = F3 * k1 - F1 * k3
    out[9] = F1 * k2 - F2 * k1
    out[10] = F2 + (L - G) * k3 * k2 + Gt * k2
    out[11] = -(F1 + (1.0 - G) * k3 * k1 - K * k3 + Gt * k1) / L
    out[12] = ((1.0 - L) * k1 * k2 - K * k2) / G


@jit
def clamped_jac(Y, Xs, p, J):
    """Jacobian of :func:`clamped_rhs` at X = Xs + Y, into J (13, 13)."""
    K = p[0]
    L = p[1]
    G = p[2]
    Gt = G * p[3]
    w, a, b, c = Xs[3] + Y[3], Xs[4] + Y[4], Xs[5] + Y[5], Xs[6] + Y[6]
    F1, F2, F3 = Xs[7] + Y[7], Xs[8] + Y[8], Xs[9] + Y[9]
    k1, k2, k3 = Xs[10] + Y[10], Xs[11] + Y[11], Xs[12] + Y[12]
    for i in range(13):
        for j in range(13):
            J[i, j] = 0.0
    J[0, 3], J[0, 4], J[0, 5], J[0, 6] = 2.0 * b, 2.0 * c, 2.0 * w, 2.0 * a
    J[1, 3], J[1, 4], J[1, 5], J[1, 6] = -2.0 * a, -2.0 * w, 2.0 * c, 2.0 * b
    J[2, 3], J[2, 4], J[2, 5], J[2, 6] = 2.0 * w, -2.0 * a, -2.0 * b, 2.0 * c
    J[3, 4], J[3, 5], J[3, 6] = -0.5 * k1, -0.5 * k2, -0.5 * k3
    J[3, 10], J[3, 11], J[3, 12] = -0.5 * a, -0.5 * b, -0.5 * c
    J[4, 3], J[4, 5], J[4, 6] = 0.5 * k1, 0.5 * k3, -0.5 * k2
    J[4, 10], J[4, 11], J[4, 12] = 0.5 * w, -0.5 * c, 0.5 * b
    J[5, 3], J[5, 4], J[5, 6] = 0.5 * k2, -0.5 * k3, 0.5 * k1
    J[5, 10], J[5, 11], J[5, 12] = 0.5 * c, 0.5 * w, -0.5 * a
    J[6, 3], J[6, 4], J[6, 5] = 0.5 * k3, 0.5 * k2, -0.5 * k1
    J[6, 10], J[6, 11], J[6, 12] = -0.5 * b, 0.5 * a, 0.5 * w
    J[7, 8], J[7, 9], J[7, 11], J[7, 12] = k3, -k2, -F3, F2
    J[8, 7], J[8, 9], J[8, 10], J[8, 12] = -k3, k1, F3, -F1
    J[9, 7], J[9, 8], J[9, 10], J[9, 11] = k2, -k1, -F2, F1
    J[10, 8] = 1.0
    J[10, 11] = (L - G) * k3 + Gt
    J[10, 12] = (L - G) * k2
    J[11, 7] = -1.0 / L
    J[11, 10] = -((1.0 - G) * k3 + Gt) / L
    J[11, 12] = -((1.0 - G) * k1 - K) / L
    J[12, 10] = (1.0 - L) * k2 / G
    J[12, 11] = ((1.0 - L) * k1 - K) / G


@jit
def clamped_bilinear(v, u, p, out):
    """The symmetric bilinear form B of :func:`clamped_rhs` (reference zero): the right-hand side
    g is a quadratic polynomial with g(0) = 0, g(X) = g'(0) X + B(X, X), so that
    g(X + V) = g(X) + g'(X) V + B(V, V) exactly; into out (13,)."""
    L = p[1]
    G = p[2]
    w, a, b, c = v[3], v[4], v[5], v[6]
    F1, F2, F3 = v[7], v[8], v[9]
    k1, k2, k3 = v[10], v[11], v[12]
    w_, a_, b_, c_ = u[3], u[4], u[5], u[6]
    G1, G2, G3 = u[7], u[8], u[9]
    l1, l2, l3 = u[10], u[11], u[12]
    out[0] = a * c_ + c * a_ + w * b_ + b * w_
    out[1] = b * c_ + c * b_ - w * a_ - a * w_
    out[2] = w * w_ - a * a_ - b * b_ + c * c_
    out[3] = -0.25 * (a * l1 + a_ * k1 + b * l2 + b_ * k2 + c * l3 + c_ * k3)
    out[4] = 0.25 * (w * l1 + w_ * k1 + b * l3 + b_ * k3 - c * l2 - c_ * k2)
    out[5] = 0.25 * (w * l2 + w_ * k2 + c * l1 + c_ * k1 - a * l3 - a_ * k3)
    out[6] = 0.25 * (w * l3 + w_ * k3 + a * l2 + a_ * k2 - b * l1 - b_ * k1)
    out[7] = 0.5 * (F2 * l3 + G2 * k3 - F3 * l2 - G3 * k2)
    out[8] = 0.5 * (F3 * l1 + G3 * k1 - F1 * l3 - G1 * k3)
    out[9] = 0.5 * (F1 * l2 + G1 * k2 - F2 * l1 - G2 * k1)
    out[10] = 0.5 * (L - G) * (k3 * l2 + l3 * k2)
    out[11] = -0.5 * (1.0 - G) * (k3 * l1 + l3 * k1) / L
    out[12] = 0.5 * (1.0 - L) * (k1 * l2 + l1 * k2) / G
