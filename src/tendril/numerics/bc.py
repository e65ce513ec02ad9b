"""Boundary conditions for :func:`tendril.numerics.collocation.solve_collocation`, passed in by the
caller (as ``bc`` to SciPy's ``solve_bvp``), one object per problem.

They are *separated*: ``n_left`` conditions on Y(a) and ``dimension - n_left`` on Y(b), each
returning its residual and Jacobian, which keeps the collocation matrix banded (the stable band
solve of :func:`tendril.numerics.kernels.bvp_banded_solve`).  Y is the deviation X - X* from the
system's reference state X*.

* :class:`HeteroclinicHalfOrbit` -- the half perversion on [-L, 0] (section 7, docs/errata.md #31).
* :class:`ChainQuarter` -- a quarter period of a periodic chain of perversions on [0, q]: the
  centre of a perversion on Fix(R1) at s = 0, the middle of a helical segment on Fix(R2) at s = q.

* :class:`ClampedEnds` -- a finite rod clamped at both ends (issue 9), in the 13-component state
  (x, q, F, kappa) of :mod:`tendril.model.clamped`: position and frame at s = 0 and s = L, with the
  end distance, the axial force or the end rotation as the controlled parameter.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..model.rod import Rod
from .manifold import Subspaces, level_set_deviation, level_set_gradient

__all__ = ["BoundaryConditions", "HeteroclinicHalfOrbit", "ChainQuarter", "ClampedEnds", "CLAMP_CONTROLS"]


class BoundaryConditions(Protocol):
    """Separated boundary conditions on a state of dimension n (6 for the Kirchhoff system):
    ``left(Ya)`` -> (residual (n_left,), Jacobian (n_left, n)), ``right(Yb)`` -> (residual
    (n - n_left,), Jacobian (n - n_left, n))."""

    n_left: int

    def left(self, Ya: NDArray) -> tuple[NDArray, NDArray]: ...

    def right(self, Yb: NDArray) -> tuple[NDArray, NDArray]: ...


class HeteroclinicHalfOrbit:
    """The half perversion leaving X+ = ``sub.Xs``, on [-L, 0]:

    * at s = -L: no component along the stable subspace of X+ (W_s^T Y = 0, 2 conditions) and the
      level set of the first integrals I1 = I1(X+), I2 = I2(X+) (eqs. (23)-(24), 2 conditions),
      which fix the centre components exactly where a linear projection would leave O(|Y|^2);
    * at s = 0: Fix(R1) = {F1 = F2 = 0} (docs/errata.md #31); kappa3(0) = 0 and F3(0) = +-T then follow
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


#: the controlled quantity of :class:`ClampedEnds`: end distance z, axial force T, end rotation n
CLAMP_CONTROLS = ("z", "tension", "rotation")


class ClampedEnds:
    """Both ends clamped, for the state X = (x, q, F, kappa) (reference zero, so Y = X):

    * s = 0: x(0) = 0 and q(0) = (1, 0, 0, 0), the identity frame (7 conditions);
    * s = L: x1 = x2 = 0 (the end on the axis) and the frame R(q_n), the rotation by 2 pi ``rotation``
      about e3, as the 3 conditions vec(conj(q_n) q(L)) = 0 (|q| = 1 is conserved by the ODE, so
      these fix q(L) = +-q_n), and x3(L) = ``z`` (displacement control, ``control`` "z" or
      "rotation") or n3(L) = (R(q) F)_3 = ``tension`` (force control, "tension": the axial force on
      the rod at s = L; with R(q_n) about e3, n3 = F3).

    ``control`` names the parameter that :meth:`right_dp` differentiates and :meth:`at` replaces;
    ``value`` is its current value.
    """

    n_left = 7

    def __init__(self, control: str, *, z: float = 0.0, tension: float = 0.0, rotation: float = 0.0) -> None:
        if control not in CLAMP_CONTROLS:
            raise ValueError(f"control = {control!r}; choose one of {CLAMP_CONTROLS}")
        self.control = control
        self.z, self.tension, self.rotation = float(z), float(tension), float(rotation)
        th = np.pi * self.rotation
        self._c, self._s = math.cos(th), math.sin(th)
        self._BL = np.eye(13)[:7]
        self._BL0 = np.zeros(7)
        self._BL0[3] = 1.0

    @property
    def value(self) -> float:
        return {"z": self.z, "tension": self.tension, "rotation": self.rotation}[self.control]

    def at(self, value: float) -> ClampedEnds:
        """The same clamps with the controlled parameter set to ``value``."""
        kw = {"z": self.z, "tension": self.tension, "rotation": self.rotation}
        kw[self.control] = float(value)
        return ClampedEnds(self.control, **kw)

    def left(self, Ya: NDArray) -> tuple[NDArray, NDArray]:
        return Ya[:7] - self._BL0, self._BL

    def right(self, Yb: NDArray) -> tuple[NDArray, NDArray]:
        c, s = self._c, self._s
        x, w, a, b, d = Yb[:3], Yb[3], Yb[4], Yb[5], Yb[6]
        r = np.empty(6)
        B = np.zeros((6, 13))
        r[0], r[1] = x[0], x[1]
        B[0, 0] = B[1, 1] = 1.0
        if self.control == "tension":
            F1, F2, F3 = Yb[7], Yb[8], Yb[9]
            R20, R21, R22 = 2 * (a * d - w * b), 2 * (b * d + w * a), w * w - a * a - b * b + d * d
            r[2] = R20 * F1 + R21 * F2 + R22 * F3 - self.tension
            B[2, 3] = 2 * (-b * F1 + a * F2 + w * F3)
            B[2, 4] = 2 * (d * F1 + w * F2 - a * F3)
            B[2, 5] = 2 * (-w * F1 + d * F2 - b * F3)
            B[2, 6] = 2 * (a * F1 + b * F2 + d * F3)
            B[2, 7], B[2, 8], B[2, 9] = R20, R21, R22
        else:
            r[2] = x[2] - self.z
            B[2, 2] = 1.0
        # vec(conj(q_n) q) with q_n = (c, 0, 0, s)
        r[3] = c * a + s * b
        r[4] = c * b - s * a
        r[5] = c * d - s * w
        B[3, 4], B[3, 5] = c, s
        B[4, 4], B[4, 5] = -s, c
        B[5, 3], B[5, 6] = -s, c
        return r, B

    def right_dp(self, Yb: NDArray) -> NDArray:
        """d right(Yb) / d value, shape (6,)."""
        out = np.zeros(6)
        if self.control != "rotation":
            out[2] = -1.0
            return out
        c, s = self._c, self._s
        w, a, b, d = Yb[3], Yb[4], Yb[5], Yb[6]
        out[3] = np.pi * (-s * a + c * b)
        out[4] = np.pi * (-s * b - c * a)
        out[5] = np.pi * (-s * d - c * w)
        return out
