"""Neighbouring solutions of the clamped rod's collocation equations from one factorisation: the
Taylor series of the discrete solution in the boundary parameter (the asymptotic numerical method
of Cochelin, Damil and Potier-Ferry, 1994) and the simplified Newton method that corrects it.

The collocation equations F(u, p) = 0 of the clamped rod (:func:`tendril.numerics.collocation.
solve_collocation`, u = (Y, K) the mesh values and the Gauss stages) are exactly quadratic in u:
the right-hand side g (eqs. (2)-(3), (26)-(31) in the 13 components (x, q, F, kappa)) is a
quadratic polynomial, the mesh equations are linear, and under displacement control the clamps are
affine in (u, p) (x3(L) = p = z).  So the path u(p) through a solution u0 at p0 has the Taylor
series u0 + sum_n a^n u_n (a = p - p0) whose coefficients solve, with the one Jacobian J = F_u(u0):

* J u_1 = -F_p (the tangent, :meth:`BandLinearisation.sensitivity`);
* J u_n = sum_{k=1}^{n-1} B(V_k, V_{n-k}) in the stage equations, zero elsewhere (n >= 2), V_k the
  stage values of u_k and B the bilinear form of g (:func:`tendril.numerics.kernels.clamped_bilinear`).

Each coefficient is one solve with the kept factors (:meth:`BandLinearisation.solve`), no new
linearisation.  On a 10-turn rod at z = 0.61 L, the series evaluated at z = 0.6 L is within
1.8e-2, 1.2e-3, 5e-5, 2.4e-6, 1.1e-7, 3.4e-9, 1.5e-10, 4e-12 of the solution there with 1 ... 8
terms (the same as a polynomial fitted to nine solutions around 0.61 L, a second method), where
the neighbour itself is 0.63 away.

The simplified Newton method (:func:`chord_solve`) then corrects the prediction with the same J:
each step evaluates the exact residual (a right-hand side evaluation per stage) and solves with the
kept factors; the steps contract by the factor ||J^-1 (F_u(u) - J)|| ~ 2e-2 there (4e-12 -> 8e-14
in two steps).  It is stopped, and the caller's full Newton method takes over, when a step does
not shrink by half.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from . import kernels as kn
from .bc import ClampedEnds
from .collocation import BandLinearisation, BVPSolution, ClampedSystem

__all__ = ["CollocationSeries", "chord_solve", "MAX_ORDER", "CHORD_MAX_ITER", "CHORD_RHO"]

#: the most Taylor coefficients a series computes
MAX_ORDER = 12
#: the most simplified Newton steps of :func:`chord_solve`, and the largest contraction it goes on
#: with (measured on a 10-turn rod: 0.02-0.1 within 0.05 L of the factored point; a Newton step
#: costs some 7 chord steps there)
CHORD_MAX_ITER = 8
CHORD_RHO = 0.3


@dataclass(eq=False)
class CollocationSeries:
    """The Taylor series in the control parameter of the clamped rod's collocation solution about
    (Y0, K0) at the clamps ``ends`` (control "z": the only one under which the clamps are affine in
    the parameter), from the factored Jacobian ``lin`` there (:class:`BandLinearisation` with its
    stage factors) and the tangent (dY, dK) = u_1.  The coefficients are computed when first asked
    for and kept (each (N+1, 13) + 2 (N, 4, 13) floats: 0.26 MB on 304 intervals, with the
    factors 4 MB, shared by every solution corrected from the series).  ``newton_constant``: the
    quadratic convergence constant observed where ``lin`` was factored, carried on to the solutions
    corrected from it (the one-step rule of the coarse solve, :func:`.collocation.solve_coarse`)."""

    system: ClampedSystem
    ends: ClampedEnds
    Y0: NDArray
    K0: NDArray
    lin: BandLinearisation
    tangent: tuple[NDArray, NDArray]
    newton_constant: float = math.nan
    #: the series of the solution on every other mesh point (the error estimate's) near the same
    #: point, for the prediction and simplified Newton method of its solve; None if not made
    coarse: CollocationSeries | None = None
    _Y: NDArray = field(init=False, repr=False)
    _K: NDArray = field(init=False, repr=False)
    _V: NDArray = field(init=False, repr=False)
    _order: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.ends.control != "z":
            raise ValueError(f"a collocation series needs clamps affine in the parameter (control 'z'), "
                             f"not {self.ends.control!r}")
        if self.lin.factors is None:
            raise ValueError("a collocation series needs the stage factors (solve_collocation(..., keep=True))")
        Y0, K0 = np.asarray(self.Y0, dtype=float), np.asarray(self.K0, dtype=float)
        self._Y = np.empty((MAX_ORDER + 1,) + Y0.shape)
        self._K = np.empty((MAX_ORDER + 1,) + K0.shape)
        self._V = np.zeros((MAX_ORDER + 1,) + K0.shape)
        self._Y[0], self._K[0] = Y0, K0
        self._Y[1], self._K[1] = self.tangent
        self._stage_values(1)
        self._order = 1

    @property
    def p0(self) -> float:
        return self.ends.value

    def _stage_values(self, n: int) -> None:
        assert self.lin.factors is not None
        kn.stage_directions(self._Y[n], self._K[n], self.lin.factors.hs, kn.GAUSS_A, self._V[n])

    def term(self, n: int) -> tuple[NDArray, NDArray]:
        """The coefficient u_n = (Y_n, K_n) (n <= MAX_ORDER), computing those below it first."""
        rhs = np.empty(self.K0.shape)
        kL, d = self.ends.n_left, self._Y.shape[2]
        while self._order < n:
            k = self._order + 1
            kn.stage_bilinear(self._V, k, self.system.params, rhs)
            self._Y[k], self._K[k] = self.lin.solve(rhs, None, np.zeros(kL), np.zeros(d - kL))
            self._stage_values(k)
            self._order = k
        return self._Y[n], self._K[n]

    def predict(self, p: float, tol: float) -> tuple[NDArray, NDArray, NDArray, NDArray, float]:
        """(Y, K, dY/dp, dK/dp, size of the last term used) of the series at ``p``: terms are added
        while they shrink by half at least, until the last is below 1e-3 ``tol`` (or MAX_ORDER)."""
        a = p - self.p0
        last, n = math.inf, 0
        for k in range(1, MAX_ORDER + 1):
            size = abs(a) ** k * float(np.max(np.abs(self.term(k)[0])))
            if k > 2 and size > 0.5 * last:  # outside the radius of convergence: stop before it
                break
            last, n = size, k
            if size <= 1e-3 * tol:
                break
        powers = a ** np.arange(n + 1)
        slopes = np.arange(n + 1) * np.concatenate([[0.0], powers[:-1]])
        Y = np.tensordot(powers, self._Y[:n + 1], axes=1)
        K = np.tensordot(powers, self._K[:n + 1], axes=1)
        dY = np.tensordot(slopes, self._Y[:n + 1], axes=1)
        dK = np.tensordot(slopes, self._K[:n + 1], axes=1)
        return Y, K, dY, dK, last


def chord_solve(system: ClampedSystem, bc: ClampedEnds, s: NDArray, Y: NDArray, K: NDArray,
                lin: BandLinearisation, *, tol: float, newton_constant: float = math.nan) -> BVPSolution | None:
    """The simplified Newton method for the collocation equations of the clamped rod with the
    clamps ``bc`` on the mesh ``s``, from (Y, K), with the factored Jacobian ``lin`` of a
    neighbouring solution (module docstring).  A step's size is the larger of the mesh-value
    correction and h times the stage correction.  Converged when a step is below 1e-3 ``tol`` (the
    error after it is that step times the contraction, below it), or when the contraction rho of
    the last two steps makes the remaining error, step rho / (1 - rho), that small.  None (the
    caller then takes Newton's method, which factors anew) when a step is not finite, when the
    steps contract by less than CHORD_RHO, or when at that rate more than CHORD_MAX_ITER steps
    in all would be needed.  The solution carries ``lin`` and ``newton_constant`` on."""
    hs = np.diff(s)
    Y, K = np.array(Y, dtype=float), np.array(K, dtype=float)
    N, m, d = K.shape
    floor = 16.0 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(Y))))
    target = max(1e-3 * tol, floor)
    R, c = np.empty((N, m, d)), np.empty((N, d))
    prev = math.inf
    for it in range(1, CHORD_MAX_ITER + 1):
        res = kn.collocation_residual_clamped(Y, K, hs, system.reference, system.params, kn.GAUSS_A, kn.GAUSS_B, R, c)
        rL, _ = bc.left(Y[0])
        rR, _ = bc.right(Y[-1])
        res = max(res, float(np.max(np.abs(rL))), float(np.max(np.abs(rR))))
        dY, dK = lin.solve(R, c, -rL, -rR)
        step = kn.chord_update(Y, K, dY, dK, hs)
        rho = step / prev  # 0 at the first step: its contraction is not known yet
        if not (math.isfinite(step) and rho <= CHORD_RHO):
            return None
        if step <= target or (rho > 0.0 and step * rho / (1.0 - rho) <= target):
            return BVPSolution(s, Y, it, res, step, math.nan, stages=K, linearisation=lin,
                               newton_constant=newton_constant)
        if rho > 0.0 and it + math.log(target * (1.0 - rho) / (rho * step)) / math.log(rho) > CHORD_MAX_ITER:
            return None  # too slow: Newton's method is cheaper from here
        prev = step
    return None
