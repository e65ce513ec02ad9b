"""The static Kirchhoff system (17)-(19) as a 6-D ODE, eqs. (26)-(31).

State X = (F1, F2, F3, kappa1, kappa2, kappa3) in the director frame, intrinsic curvature
kappa^(u) = (K, 0, tau0).  All functions are vectorised over leading axes: X has shape (..., 6).
With M = (kappa1 - K, Lambda kappa2, Gamma (kappa3 - tau0)) (eq. (19)):

    F' = F x kappa,             M' = M x kappa + (F2, -F1, 0).

For tau0 = 0 this is exactly (26)-(31).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .rod import Rod

__all__ = ["rhs", "jacobian", "first_integrals", "R1", "R2", "R1R2", "moment"]


def _split(X: ArrayLike) -> tuple[NDArray, ...]:
    X = np.asarray(X, dtype=float)
    if X.shape[-1:] != (6,):
        raise ValueError(f"state X must have shape (..., 6), got {X.shape}")
    return tuple(X[..., i] for i in range(6))


def rhs(X: ArrayLike, rod: Rod) -> NDArray:
    """Right-hand side g(X) of (22), eqs. (26)-(31) with the intrinsic twist tau0 added."""
    F1, F2, F3, k1, k2, k3 = _split(X)
    K, L, G, t0 = rod.K, rod.Lambda, rod.Gamma, rod.tau0
    return np.stack(
        [
            F2 * k3 - F3 * k2,
            F3 * k1 - F1 * k3,
            F1 * k2 - F2 * k1,
            F2 + (L - G) * k3 * k2 + G * t0 * k2,
            -(F1 + (1.0 - G) * k3 * k1 - K * k3 + G * t0 * k1) / L,
            ((1.0 - L) * k1 * k2 - K * k2) / G,
        ],
        axis=-1,
    )


def jacobian(X: ArrayLike, rod: Rod) -> NDArray:
    """Analytic Jacobian dg/dX of :func:`rhs`, shape (..., 6, 6)."""
    F1, F2, F3, k1, k2, k3 = _split(X)
    K, L, G, t0 = rod.K, rod.Lambda, rod.Gamma, rod.tau0
    J = np.zeros(np.shape(F1) + (6, 6))
    J[..., 0, 1], J[..., 0, 2], J[..., 0, 4], J[..., 0, 5] = k3, -k2, -F3, F2
    J[..., 1, 0], J[..., 1, 2], J[..., 1, 3], J[..., 1, 5] = -k3, k1, F3, -F1
    J[..., 2, 0], J[..., 2, 1], J[..., 2, 3], J[..., 2, 4] = k2, -k1, -F2, F1
    J[..., 3, 1] = 1.0
    J[..., 3, 4] = (L - G) * k3 + G * t0
    J[..., 3, 5] = (L - G) * k2
    J[..., 4, 0] = -1.0 / L
    J[..., 4, 3] = -((1.0 - G) * k3 + G * t0) / L
    J[..., 4, 5] = -((1.0 - G) * k1 - K) / L
    J[..., 5, 3] = (1.0 - L) * k2 / G
    J[..., 5, 4] = ((1.0 - L) * k1 - K) / G
    return J


def moment(X: ArrayLike, rod: Rod) -> NDArray:
    """Moment M in the director frame, eq. (19): (kappa1 - K, Lambda kappa2, Gamma(kappa3 - tau0))."""
    _, _, _, k1, k2, k3 = _split(X)
    return np.stack([k1 - rod.K, rod.Lambda * k2, rod.Gamma * (k3 - rod.tau0)], axis=-1)


def first_integrals(X: ArrayLike, rod: Rod) -> NDArray:
    """(I1, I2, I3) of eqs. (23)-(25), shape (..., 3).

    I1 = kappa1^2 + Lambda kappa2^2 + Gamma kappa3^2 + 2 F3   (energy; holds for any tau0),
    I2 = |F|^2,   I3 = F . M  with M from (19).
    """
    F1, F2, F3, k1, k2, k3 = _split(X)
    M = moment(X, rod)
    I1 = k1**2 + rod.Lambda * k2**2 + rod.Gamma * k3**2 + 2.0 * F3
    I2 = F1**2 + F2**2 + F3**2
    I3 = F1 * M[..., 0] + F2 * M[..., 1] + F3 * M[..., 2]
    return np.stack([I1, I2, I3], axis=-1)


_R1 = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, -1.0])
_R2 = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0])


def R1(X: ArrayLike) -> NDArray:
    """Reversor (32): (F1, F2, kappa3) -> -(F1, F2, kappa3), with s -> -s.

    If X(s) solves (22) then R1 X(-s) does.  R1 maps X+ to X- (section 3.2, docs/errata.md #31).
    """
    return np.asarray(X, dtype=float) * _R1


def R2(X: ArrayLike) -> NDArray:
    """Reversor (33): (F2, kappa2) -> -(F2, kappa2), with s -> -s."""
    return np.asarray(X, dtype=float) * _R2


def R1R2(X: ArrayLike) -> NDArray:
    """The symmetry R1 R2 (no reversal of s): (F1, kappa2, kappa3) -> -(F1, kappa2, kappa3)."""
    return np.asarray(X, dtype=float) * (_R1 * _R2)
