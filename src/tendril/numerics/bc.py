"""Boundary conditions for :func:`tendril.numerics.collocation.solve_collocation`, passed in by the
caller (as ``bc`` to SciPy's ``solve_bvp``), one object per problem.

They are *separated*: ``n_left`` conditions on Y(a) and ``dimension - n_left`` on Y(b), each
returning its residual and Jacobian, which keeps the collocation matrix banded (the stable band
solve of :func:`tendril.numerics.kernels.bvp_banded_solve`).  Y is the deviation X - X* from the
system's reference state X*.

* :class:`HeteroclinicHalfOrbit` -- the half perversion on [-L, 0] (section 7, ERRATA 31).
* :class:`ChainQuarter` -- a quarter period of a periodic chain of perversions on [0, q]: the
  centre of a perversion on Fix(R1) at s = 0, the middle of a helical segment on Fix(R2) at s = q.

A clamped finite rod (issue 9) adds its own: position and frame at both ends.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..model.rod import Rod
from .manifold import Subspaces, level_set_deviation, level_set_gradient

__all__ = ["BoundaryConditions", "HeteroclinicHalfOrbit", "ChainQuarter"]


class BoundaryConditions(Protocol):
    """Separated boundary conditions: ``left(Ya)`` -> (residual (n_left,), Jacobian (n_left, 6)),
    ``right(Yb)`` -> (residual (6 - n_left,), Jacobian (6 - n_left, 6))."""

    n_left: int

    def left(self, Ya: NDArray) -> tuple[NDArray, NDArray]: ...

    def right(self, Yb: NDArray) -> tuple[NDArray, NDArray]: ...


class HeteroclinicHalfOrbit:
    """The half perversion leaving X+ = ``sub.Xs``, on [-L, 0]:

    * at s = -L: no component along the stable subspace of X+ (W_s^T Y = 0, 2 conditions) and the
      level set of the first integrals I1 = I1(X+), I2 = I2(X+) (eqs. (23)-(24), 2 conditions),
      which fix the centre components exactly where a linear projection would leave O(|Y|^2);
    * at s = 0: Fix(R1) = {F1 = F2 = 0} (ERRATA 31); kappa3(0) = 0 and F3(0) = +-T then follow
      from I3 = 0 (eq. (55)) and I2 = T^2.
    """

    n_left = 4

    def __init__(self, rod: Rod, sub: Subspaces) -> None:
        self.rod, self.sub = rod, sub
        self._BR = np.zeros((2, 6))
        self._BR[0, 0] = self._BR[1, 1] = 1.0

    def left(self, Ya: NDArray) -> tuple[NDArray, NDArray]:
        Ws, Xs = self.sub.Ws, self.sub.Xs
        r = np.concatenate([Ws.T @ Ya, level_set_deviation(self.rod, Xs, Ya)[:2]])
        return r, np.vstack([Ws.T, level_set_gradient(self.rod, Xs, Ya)[:2]])

    def right(self, Yb: NDArray) -> tuple[NDArray, NDArray]:
        Xs = self.sub.Xs
        return np.array([Xs[0] + Yb[0], Xs[1] + Yb[1]]), self._BR


class ChainQuarter:
    """A quarter period [0, q] of a periodic chain at tension T (:mod:`tendril.orbits.periodic`):
    X(0) = (0, 0, T, kappa1, kappa2, 0) on Fix(R1) with |F| = T (4 conditions: F1 = F2 = kappa3 = 0,
    F3 = T), and X(q) on Fix(R2) (F2 = kappa2 = 0), about the reference state ``Xs``."""

    n_left = 4

    def __init__(self, Xs: NDArray, tension: float) -> None:
        self.Xs, self.tension = np.asarray(Xs, dtype=float), float(tension)
        e = np.eye(6)
        self._BL, self._BR = e[[0, 1, 5, 2]], e[[1, 4]]

    def left(self, Ya: NDArray) -> tuple[NDArray, NDArray]:
        X = self.Xs + Ya
        return np.array([X[0], X[1], X[5], X[2] - self.tension]), self._BL

    def right(self, Yb: NDArray) -> tuple[NDArray, NDArray]:
        X = self.Xs + Yb
        return np.array([X[1], X[4]]), self._BR
