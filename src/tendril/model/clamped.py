"""The Kirchhoff rod with its position and frame: the 13-component state of a finite rod.

State X = (x, q, F, kappa): the centerline x (3), the unit quaternion q = (w, v1, v2, v3) of the
director frame (d_i = R(q) e_i), the force F and the curvature kappa in the director frame
(eqs. (1)-(6), (17)-(19) and (26)-(31), intrinsic twist tau0 allowed):

    x' = d3 = R(q) e3,      q' = q (0, kappa) / 2   (d_i' = kappa x d_i, eq. (3)),
    (F, kappa)' = g(F, kappa), the 6-D system of :func:`tendril.model.kirchhoff.rhs`.

The force and curvature part does not see x and q.  The ODE conserves |q| (q' is orthogonal to q
in R^4), the spatial force n = R F (eq. (17): no body loads), the spatial wrench m + x x n with
m = R M (eq. (18)) and the first integrals I1, I2 = |F|^2, I3 = F . M of (23)-(25).
All functions are vectorised over leading axes: X has shape (..., 13).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kirchhoff import jacobian as jacobian6
from .kirchhoff import moment
from .kirchhoff import rhs as rhs6
from .rod import Rod

__all__ = ["DIMENSION", "X", "Q", "F", "KAPPA", "rhs", "jacobian", "rotation_matrix", "quat_mul", "quat_conj",
           "axis_quaternion", "straight_state", "spatial_force", "spatial_moment", "wrench_drift"]

DIMENSION = 13
#: index slices of the state
X, Q, F, KAPPA = slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13)


def _state(Xs: ArrayLike) -> NDArray:
    a = np.asarray(Xs, dtype=float)
    if a.shape[-1:] != (DIMENSION,):
        raise ValueError(f"state X must have shape (..., 13), got {a.shape}")
    return a


def quat_mul(a: ArrayLike, b: ArrayLike) -> NDArray:
    """Hamilton product a b of quaternions (w, v), shape (..., 4)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    w1, v1 = a[..., 0], a[..., 1:]
    w2, v2 = b[..., 0], b[..., 1:]
    w = w1 * w2 - np.sum(v1 * v2, axis=-1)
    v = w1[..., None] * v2 + w2[..., None] * v1 + np.cross(v1, v2)
    return np.concatenate([w[..., None], v], axis=-1)


def quat_conj(q: ArrayLike) -> NDArray:
    """Conjugate (w, -v)."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def axis_quaternion(turns: float) -> NDArray:
    """The rotation by 2 pi ``turns`` about e3: (cos(pi turns), 0, 0, sin(pi turns))."""
    a = np.pi * float(turns)
    return np.array([np.cos(a), 0.0, 0.0, np.sin(a)])


def rotation_matrix(q: ArrayLike) -> NDArray:
    """R(q), columns d1, d2, d3, shape (..., 3, 3) (q need not be normalised: R is divided by |q|^2)."""
    q = np.asarray(q, dtype=float)
    w, a, b, c = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    n = w * w + a * a + b * b + c * c
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = w * w + a * a - b * b - c * c
    R[..., 0, 1] = 2 * (a * b - w * c)
    R[..., 0, 2] = 2 * (a * c + w * b)
    R[..., 1, 0] = 2 * (a * b + w * c)
    R[..., 1, 1] = w * w - a * a + b * b - c * c
    R[..., 1, 2] = 2 * (b * c - w * a)
    R[..., 2, 0] = 2 * (a * c - w * b)
    R[..., 2, 1] = 2 * (b * c + w * a)
    R[..., 2, 2] = w * w - a * a - b * b + c * c
    return R / n[..., None, None]


def rhs(Xs: ArrayLike, rod: Rod) -> NDArray:
    """X' for the 13-component state: eqs. (2)-(3) for x and q, (26)-(31) with tau0 for (F, kappa)."""
    Xs = _state(Xs)
    w, v = Xs[..., 3], Xs[..., 4:7]
    k = Xs[..., KAPPA]
    out = np.empty_like(Xs)
    a, b, c = v[..., 0], v[..., 1], v[..., 2]
    out[..., 0] = 2 * (a * c + w * b)
    out[..., 1] = 2 * (b * c - w * a)
    out[..., 2] = w * w - a * a - b * b + c * c
    out[..., 3] = -0.5 * np.sum(v * k, axis=-1)
    out[..., 4:7] = 0.5 * (w[..., None] * k + np.cross(v, k))
    out[..., 7:13] = rhs6(Xs[..., 7:13], rod)
    return out


def jacobian(Xs: ArrayLike, rod: Rod) -> NDArray:
    """Analytic Jacobian of :func:`rhs`, shape (..., 13, 13)."""
    Xs = _state(Xs)
    w, a, b, c = (Xs[..., i] for i in range(3, 7))
    k1, k2, k3 = (Xs[..., i] for i in range(10, 13))
    J = np.zeros(Xs.shape[:-1] + (13, 13))
    J[..., 0, 3:7] = np.stack([2 * b, 2 * c, 2 * w, 2 * a], axis=-1)
    J[..., 1, 3:7] = np.stack([-2 * a, -2 * w, 2 * c, 2 * b], axis=-1)
    J[..., 2, 3:7] = np.stack([2 * w, -2 * a, -2 * b, 2 * c], axis=-1)
    h = 0.5
    J[..., 3, 4], J[..., 3, 5], J[..., 3, 6] = -h * k1, -h * k2, -h * k3
    J[..., 3, 10], J[..., 3, 11], J[..., 3, 12] = -h * a, -h * b, -h * c
    J[..., 4, 3], J[..., 4, 5], J[..., 4, 6] = h * k1, h * k3, -h * k2
    J[..., 4, 10], J[..., 4, 11], J[..., 4, 12] = h * w, -h * c, h * b
    J[..., 5, 3], J[..., 5, 4], J[..., 5, 6] = h * k2, -h * k3, h * k1
    J[..., 5, 10], J[..., 5, 11], J[..., 5, 12] = h * c, h * w, -h * a
    J[..., 6, 3], J[..., 6, 4], J[..., 6, 5] = h * k3, h * k2, -h * k1
    J[..., 6, 10], J[..., 6, 11], J[..., 6, 12] = -h * b, h * a, h * w
    J[..., 7:13, 7:13] = jacobian6(Xs[..., 7:13], rod)
    return J


def straight_state(s: ArrayLike, tension: float) -> NDArray:
    """The straight rod under axial force T: x = s e3, q = 1, F = T e3, kappa = 0 (an equilibrium of
    (26)-(31) for every T, held by the end moment M = (-K, 0, -Gamma tau0))."""
    s = np.asarray(s, dtype=float)
    out = np.zeros(s.shape + (13,))
    out[..., 2] = s
    out[..., 3] = 1.0
    out[..., 9] = float(tension)
    return out


def spatial_force(Xs: ArrayLike) -> NDArray:
    """n = R(q) F, the force in the fixed frame (constant along a solution, eq. (17))."""
    Xs = _state(Xs)
    return np.einsum("...ij,...j->...i", rotation_matrix(Xs[..., Q]), Xs[..., F])


def spatial_moment(Xs: ArrayLike, rod: Rod) -> NDArray:
    """m = R(q) M with M from (19), in the fixed frame."""
    Xs = _state(Xs)
    return np.einsum("...ij,...j->...i", rotation_matrix(Xs[..., Q]), moment(Xs[..., 7:13], rod))


def wrench_drift(Xs: ArrayLike, rod: Rod) -> NDArray:
    """(n, m + x x n) along the rows of X, shape (..., 6): both are constant on a solution (eqs.
    (17)-(18) with no body loads); their spread measures the drift of the discretisation."""
    Xs = _state(Xs)
    n = spatial_force(Xs)
    return np.concatenate([n, spatial_moment(Xs, rod) + np.cross(Xs[..., X], n)], axis=-1)
