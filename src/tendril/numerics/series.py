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
in two steps).  It gives up, and the caller's Newton method (which factors anew) takes over, when
the steps contract too slowly (:data:`CHORD_RHO`, :data:`CHORD_MAX_ITER`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from . import kernels as kn
from .bc import ClampedEnds
from .collocation import BandLinearisation, BVPSolution, ClampedSystem, linearise_at

__all__ = ["CollocationSeries", "chord_solve", "MAX_ORDER", "TERMS_GOAL", "CHORD_MAX_ITER", "CHORD_RHO"]

#: the most Taylor coefficients a series computes, and the size of the last term (in units of the
#: tolerance) at which a prediction stops adding terms: a term costs about a simplified Newton step,
#: but is kept for the next prediction
MAX_ORDER = 12
TERMS_GOAL = 1e-2
#: the most simplified Newton steps of :func:`chord_solve`, and the largest contraction it goes on
#: with (measured on a 10-turn rod: 0.02-0.1 within 0.05 L of the factored point; a Newton step
#: costs some 7 chord steps there)
CHORD_MAX_ITER = 8
CHORD_RHO = 0.3


@dataclass(eq=False)
class CollocationSeries:
    """The Taylor series in z of the clamped rod's collocation solution (Y0, K0) on the mesh ``s``
    at the clamps ``ends`` (control "z": the only one under which the clamps are affine in the
    parameter).  Nothing is computed until a prediction is asked for: then the Jacobian at (Y0, K0)
    is factored once unless one near it is given (:attr:`factored`;
    :func:`tendril.numerics.collocation.linearise_at`, some 3 ms on 304 intervals), and the
    coefficients are computed as far as the prediction needs them and kept (each 0.26 MB on 304
    intervals; with the factors 8 MB when all are made, 12.5 MB with the coarse mesh's series;
    shared by every solution corrected from the series).  ``newton_constant``: the quadratic
    convergence constant observed by the Newton solve of (Y0, K0), carried on to the solutions
    corrected from it.  ``coarse``: the series of the error estimate's solution on every other mesh
    point at the same clamps (:func:`tendril.finite.solve_clamped` sets it)."""

    system: ClampedSystem
    ends: ClampedEnds
    s: NDArray
    Y0: NDArray
    K0: NDArray
    newton_constant: float = math.nan
    coarse: CollocationSeries | None = None
    #: a factored Jacobian with stage factors near (Y0, K0) (the last Newton step of a solve from an
    #: accurate prediction, within its small last step); None: factored at (Y0, K0) when first needed
    factored: BandLinearisation | None = field(default=None, repr=False)
    #: the neighbour solves this solution's predecessors served (0: made by a solve from anything
    #: but a neighbour), and the neighbour solves started from this series so far
    demand: int = 0
    uses: int = field(default=0, init=False)
    _Y: NDArray = field(init=False, repr=False)
    _K: NDArray = field(init=False, repr=False)
    _V: NDArray = field(init=False, repr=False)
    _order: int = field(default=-1, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.ends.control != "z":
            raise ValueError(f"a collocation series needs clamps affine in the parameter (control 'z'), "
                             f"not {self.ends.control!r}")

    @property
    def p0(self) -> float:
        return self.ends.value

    @property
    def lin(self) -> BandLinearisation:
        """The factored Jacobian at (Y0, K0) (or the one given near it), made on first use."""
        if self.factored is None:
            self.factored = linearise_at(self.system, self.ends, self.s, self.Y0, self.K0)
        return self.factored

    def term(self, n: int) -> tuple[NDArray, NDArray]:
        """The coefficient u_n = (Y_n, K_n) (n <= MAX_ORDER), computing those below it first."""
        lin = self.lin
        assert lin.factors is not None
        if self._order < 1:  # u_0 and the tangent u_1 (J u_1 = -F_p: the clamp x3(L) = z)
            Y0, K0 = np.asarray(self.Y0, dtype=float), np.asarray(self.K0, dtype=float)
            self._Y = np.empty((MAX_ORDER + 1,) + Y0.shape)
            self._K = np.empty((MAX_ORDER + 1,) + K0.shape)
            self._V = np.zeros((MAX_ORDER + 1,) + K0.shape)
            self._Y[0], self._K[0] = Y0, K0
            self._Y[1], self._K[1] = lin.sensitivity(self.ends.right_dp(Y0[-1]))
            kn.stage_directions(self._Y[1], self._K[1], lin.factors.hs, kn.GAUSS_A, self._V[1])
            self._order = 1
        rhs = np.empty(self._K.shape[1:])
        kL, d = self.ends.n_left, self._Y.shape[2]
        while self._order < n:
            k = self._order + 1
            kn.stage_bilinear(self._V, k, self.system.params, rhs)
            self._Y[k], self._K[k] = lin.solve(rhs, None, np.zeros(kL), np.zeros(d - kL))
            kn.stage_directions(self._Y[k], self._K[k], lin.factors.hs, kn.GAUSS_A, self._V[k])
            self._order = k
        return self._Y[n], self._K[n]

    def predict(self, p: float, tol: float) -> tuple[NDArray, NDArray, NDArray, NDArray, float]:
        """(Y, K, dY/dp, dK/dp, size of the last term used) of the series at ``p``: terms are added
        while they shrink by half at least, until the last is below TERMS_GOAL ``tol`` (or
        MAX_ORDER; the simplified Newton steps take it from there).  Counts the prediction in
        :attr:`uses`."""
        self.uses += 1
        a = p - self.p0
        last, n = math.inf, 0
        for k in range(1, MAX_ORDER + 1):
            size = abs(a) ** k * float(np.max(np.abs(self.term(k)[0])))
            if not math.isfinite(size) or (k > 2 and size > 0.5 * last):  # outside the radius: stop before it
                break
            last, n = size, k
            if size <= TERMS_GOAL * tol:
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
