"""The one dense output of stored orbits (section 7): every result that keeps an orbit as nodes
(Perversion, Connection, PeriodicChain, the members of a Family) evaluates it here.

* :class:`Dense` -- two-point Hermite interpolation of degree 9 of a deviation Y(s) = X(s) - X*
  stored at increasing nodes, with four derivatives at each node from the ODE (26)-(31) (compiled:
  :mod:`.kernels.dense`); error ~ h^10 |Y^(10)| / (10! 2^10).
* :class:`HalfOrbit` -- a half orbit leaving the helix X+: :class:`Dense` on the computed core
  [s0, 0] and, below s0, the linear flow on the unstable subspace of X+ fitted to the core end,
  so the deviation keeps full relative precision down the tail.
* :func:`quintic_hermite` -- the vectorised quintic Hermite step interpolant (values, first and
  second derivatives at both ends) used to locate section crossings between integration steps.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import ParameterError
from ..model.rod import Rod
from . import kernels as kn
from .manifold import Subspaces
from .system import kernel_params

__all__ = ["Dense", "HalfOrbit", "quintic_hermite", "linear_tail"]


def _gauss_moments(n_points: int, degree: int) -> NDArray:
    """sum_j w_j t_j^k, k < degree, for the n-point Gauss-Legendre rule on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n_points)
    t = 0.5 + 0.5 * x
    return np.array([0.5 * w @ t**k for k in range(degree)])


#: The 5-point Gauss rule (exact to degree 9, the interpolants' degree) applied to t^k.
_GAUSS_MOMENTS = _gauss_moments(kn.HERMITE_DERIVATIVES, 2 * kn.HERMITE_DERIVATIVES)


def _frozen(a: ArrayLike) -> NDArray:
    out = np.array(a, dtype=float, order="C")
    out.setflags(write=False)
    return out


class Dense:
    """Y(u) for u in [s[0], s[-1]] from nodes ``s`` (increasing, at least 2) and deviations ``Y``
    (n, 6) about the fixed point ``Xs`` of ``rod`` (tau0 = 0: the derivative recursion of the
    kernel is written for the untwisted rod)."""

    def __init__(self, rod: Rod, Xs: NDArray, s: ArrayLike, Y: ArrayLike) -> None:
        if rod.tau0 != 0.0:
            raise ParameterError(f"tau0 = {rod.tau0:.12g} is out of range for the dense output of an orbit; "
                                 "valid: tau0 = 0 (the orbits of section 7)")
        self.s, self.Y, self.Xs = _frozen(s), _frozen(Y), _frozen(Xs)
        if self.s.ndim != 1 or self.s.size < 2 or self.Y.shape != (self.s.size, 6):
            raise ParameterError(f"dense output needs >= 2 nodes and Y of shape (n, 6); got s {self.s.shape}, "
                                 f"Y {self.Y.shape}")
        self.coef = kn.hermite_coefficients(self.s, self.Y, self.Xs, kernel_params(rod))

    @property
    def span(self) -> tuple[float, float]:
        return float(self.s[0]), float(self.s[-1])

    def __call__(self, u: ArrayLike) -> NDArray:
        """Y at the arclengths ``u`` (1-D, inside :attr:`span`), shape (n, 6)."""
        u = np.ascontiguousarray(np.atleast_1d(np.asarray(u, dtype=float)))
        out = np.empty((u.size, 6))
        kn.hermite_eval(self.s, self.coef, u, out)
        return out

    def summary(self, threshold: float) -> tuple[float, float, NDArray, NDArray]:
        """(u_cross, top, exact, gauss) of :func:`tendril.numerics.kernels.dense.hermite_summary`: the
        outermost crossing of |Y| = ``threshold``, the largest kappa3 deviation, and the integral of Y
        over the nodes exactly and by the 5-point Gauss rule (exact for the degree-9 pieces)."""
        return kn.hermite_summary(self.s, self.coef, self.Y, threshold, _GAUSS_MOMENTS)


def linear_tail(sub: Subspaces, xi: NDArray, t: NDArray) -> NDArray:
    """Qu exp(Au t) xi, shape (n, 6): the linear flow on the unstable subspace of X+."""
    return kn.linear_flow(sub.Au, xi, np.ascontiguousarray(t, dtype=float)) @ sub.Qu.T


class HalfOrbit:
    """X(u) - X+ for u <= 0 of a half orbit leaving X+: :class:`Dense` on the core [s0, 0], the
    linear flow on E^u(X+) (:func:`linear_tail`) below s0, fitted to the core's first node."""

    def __init__(self, rod: Rod, sub: Subspaces, s: ArrayLike, Y: ArrayLike) -> None:
        self.sub = sub
        self.core = Dense(rod, sub.Xs, s, Y)
        self.xi = _frozen(sub.Qu.T @ self.core.Y[0])

    @property
    def s0(self) -> float:
        return float(self.core.s[0])

    def __call__(self, u: ArrayLike) -> NDArray:
        """The deviation at ``u`` (all <= 0), shape (n, 6), with full relative precision in the tail."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if np.any(u > 0):
            raise ParameterError("deviation(u) needs u <= 0 (the half orbit leaving X+)")
        out = np.empty((u.size, 6))
        core = u >= self.s0
        if np.any(core):
            out[core] = self.core(u[core])
        if not np.all(core):
            out[~core] = linear_tail(self.sub, self.xi, u[~core] - self.s0)
        return out

    def tail_integral(self) -> NDArray:
        """int_{-inf}^{s0} (X - X+) du = Qu Au^{-1} xi: the exact integral of the linear tail."""
        return self.sub.Qu @ np.linalg.solve(self.sub.Au, self.xi)


def quintic_hermite(y0: NDArray, d0: NDArray, e0: NDArray, y1: NDArray, d1: NDArray, e1: NDArray,
                    h: NDArray, t: NDArray) -> NDArray:
    """Quintic Hermite interpolant with values y, first d and second e derivatives at both ends of
    steps of length h, at fractions t in [0, 1] (arrays broadcast over the last axis)."""
    t = t[..., None]
    h = h[..., None]
    t2, t3 = t * t, t * t * t
    t4, t5 = t3 * t, t3 * t2
    H0 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    H1 = t - 6 * t3 + 8 * t4 - 3 * t5
    H2 = 0.5 * (t2 - 3 * t3 + 3 * t4 - t5)
    H3 = 10 * t3 - 15 * t4 + 6 * t5
    H4 = -4 * t3 + 7 * t4 - 3 * t5
    H5 = 0.5 * (t3 - 2 * t4 + t5)
    return H0 * y0 + h * H1 * d0 + h * h * H2 * e0 + H3 * y1 + h * H4 * d1 + h * h * H5 * e1
