"""Gauss-Legendre collocation of the half perversion as a boundary value problem (section 7).

On [-L, 0] the deviation Y = X - X+ solves Y' = g(X+ + Y) (26)-(31) with

* at s = -L: no component along the stable subspace of X+ (W_s^T Y = 0, 2 projection conditions)
  and the level set of the first integrals I1 = I1(X+), I2 = I2(X+) (2 conditions, eqs. (23)-(24)),
  which fix the centre components exactly where a linear projection would leave O(|Y|^2);
* at s = 0: Fix(R1) = {F1 = F2 = 0} (ERRATA 31); kappa3(0) = 0 and F3(0) = +-T then follow from
  I3 = 0 (eq. (55)) and I2 = T^2.

The collocation uses m = 4 Gauss points per interval (order 8 at the mesh points).  Gauss methods
conserve quadratic first integrals exactly, and I1, I2, I3 are quadratic, so the discrete orbit
stays on the level set fixed at s = -L.  The stage unknowns are eliminated interval by interval and
the mesh corrections solved as one band system (:func:`tendril._kernels.bvp_banded_solve`).
The discretisation error is estimated from a second solution on every other mesh point
(error ratio 2^8).  The truncation length L is the caller's choice, from the real part of the
slowest unstable eigenvalue (:func:`tendril.perversion.solve_perversion` takes the core of a
neighbouring orbit plus ln(1e-2 |X+ - X-| / 1e-9) / Re(lambda), so that |Y(-L)| <= 1e-9).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError
from ..model.rod import Rod
from . import kernels as kn
from .manifold import Subspaces, level_set_deviation, level_set_gradient
from .system import kernel_params

__all__ = ["BVPSolution", "solve_half_orbit", "collocate_half_orbit", "mesh_step", "MESH_STEP", "FAST_STEP"]

#: Mesh step in units of 1/|lambda| (lambda the slowest unstable eigenvalue of X+): the order-8
#: scheme then meets 1e-10 with margin (the error estimate refines the mesh if not).
MESH_STEP = 0.4
#: Largest step in units of 1/rho2, the fast real rate near K^2/Gamma: the Gauss stability function
#: tends to 1 for large h rho, and the discrete fast modes must still grow or decay (|R(20)| = 7).
FAST_STEP = 20.0


def mesh_step(eigenvalues: tuple[float, float], spectrum: str) -> float:
    """Mesh step for the unstable rates of X+: (sigma, nu) when ``spectrum`` is "complex",
    (rho1, rho2) when "real" (see MESH_STEP and FAST_STEP)."""
    if spectrum == "complex":
        return MESH_STEP / abs(complex(*eigenvalues))
    return min(MESH_STEP / eigenvalues[0], FAST_STEP / eigenvalues[1])


@dataclass(frozen=True)
class BVPSolution:
    """A converged collocation solution: mesh ``s`` (N+1,) from -L to 0, deviation ``Y`` (N+1, 6),
    Newton ``iterations``, the final ``residual`` (max over the collocation equations) and
    ``correction`` (last Newton step), and ``error_estimate`` (max difference from the solution on
    every other mesh point divided by 2^8 - 1; NaN when not computed)."""

    s: NDArray
    Y: NDArray
    iterations: int
    residual: float
    correction: float
    error_estimate: float


def solve_half_orbit(rod: Rod, sub: Subspaces, s: NDArray, guess: Callable[[NDArray], NDArray], *,
                     tol: float, max_iter: int = 25) -> BVPSolution:
    """Newton's method for the collocation equations on the mesh ``s`` (increasing, s[-1] = 0)
    starting from ``guess`` (a function s -> Y of shape (n, 6)) at the mesh and stage points.

    Stops when the Newton correction, or the next one predicted by quadratic convergence, is below
    1e-3 ``tol``; raises :class:`ConvergenceError` with the history when that is not reached in
    ``max_iter`` iterations or the iteration diverges."""
    s = np.asarray(s, dtype=float)
    hs = np.diff(s)
    N, m = hs.size, kn.GAUSS_C.size
    Xs, p = sub.Xs, kernel_params(rod)
    Y = np.ascontiguousarray(guess(s), dtype=float)
    stage_s = s[:-1, None] + kn.GAUSS_C[None, :] * hs[:, None]
    Kst = np.empty((N, m, 6))
    kn.gauss_stage_guess(np.ascontiguousarray(guess(stage_s.ravel()).reshape(N, m, 6)), Xs, p, Kst)
    G, c = np.empty((N, 6, 6)), np.empty((N, 6))
    S, t = np.empty((N, 6 * m, 6)), np.empty((N, 6 * m))
    BR = np.zeros((2, 6))
    BR[0, 0] = BR[1, 1] = 1.0
    history = []
    for it in range(1, max_iter + 1):
        res, pmin = kn.gauss_newton_system(Y, Kst, hs, Xs, p, kn.GAUSS_A, kn.GAUSS_B, G, c, S, t)
        BL = np.vstack([sub.Ws.T, level_set_gradient(rod, Xs, Y[0])[:2]])
        rL = -np.concatenate([sub.Ws.T @ Y[0], level_set_deviation(rod, Xs, Y[0])[:2]])
        rR = -np.array([Xs[0] + Y[-1, 0], Xs[1] + Y[-1, 1]])
        dy, cond = kn.bvp_banded_solve(G, c, BL, rL, BR, rR)
        step = float(np.max(np.abs(dy)))
        history.append((res, step))
        if pmin == 0.0 or cond == 0.0 or not math.isfinite(step):
            break
        kn.gauss_update(Y, Kst, dy, S, t)
        # converged when this correction, or the next one predicted from quadratic convergence
        # (step^3 / previous^2), is below 1e-3 tol
        prev = history[-2][1] if len(history) > 1 else 0.0
        if step <= 1e-3 * tol or (step < 1e-4 * prev and step**3 <= 1e-3 * tol * prev**2):
            return BVPSolution(s, Y, it, res, step, math.nan)
        if it >= 4 and step > 0.5 * history[-2][1] and step > 1e-6:
            break  # not converging (Newton's method should at least halve the step)
    hist = ", ".join(f"({r:.2g}, {d:.2g})" for r, d in history[-4:])
    raise ConvergenceError(
        f"collocation Newton iteration failed on {N} intervals of [{s[0]:.6g}, 0] after {len(history)} "
        f"iterations; last (residual, correction) = {hist}. Try a closer initial guess (continuation "
        "from a neighbouring tension) or a finer mesh")


def collocate_half_orbit(rod: Rod, sub: Subspaces, guess: Callable[[NDArray], NDArray], *, length: float,
                         step: float, tol: float, max_refine: int = 3) -> BVPSolution:
    """Collocation on a uniform mesh of [-``length``, 0] with spacing about ``step``, with the
    error estimated from the solution on every other node; the mesh is refined (up to
    ``max_refine`` times) until the estimate is below ``tol``.  Raises :class:`ConvergenceError`
    when it cannot be met."""
    h = step
    est = math.inf
    for _ in range(max_refine + 1):
        N = 2 * max(4, math.ceil(length / h / 2))
        s = np.linspace(-length, 0.0, N + 1)
        fine = solve_half_orbit(rod, sub, s, guess, tol=tol)
        coarse = solve_half_orbit(rod, sub, s[::2], _cubic_hermite(rod, sub, fine.s, fine.Y), tol=tol)
        est = float(np.max(np.abs(coarse.Y - fine.Y[::2]))) / 255.0
        if est <= tol:
            return BVPSolution(fine.s, fine.Y, fine.iterations + coarse.iterations, fine.residual,
                               fine.correction, est)
        h = length / N * min(0.8, 0.9 * (tol / est) ** 0.125)
        guess = _cubic_hermite(rod, sub, fine.s, fine.Y)
    raise ConvergenceError(
        f"collocation error estimate {est:.3g} above tol = {tol:.3g} after {max_refine} mesh refinements "
        f"(last step {length / N:.3g} on [-{length:.6g}, 0]); loosen tol or raise max_refine")


def _cubic_hermite(rod: Rod, sub: Subspaces, s: NDArray, Y: NDArray) -> Callable[[NDArray], NDArray]:
    """Piecewise cubic Hermite interpolant of mesh values (with Y' = g(X+ + Y)), as a Newton guess."""
    dY = np.empty_like(Y)
    p = kernel_params(rod)
    for i in range(len(s)):
        kn.dev_rhs(Y[i], sub.Xs, p, 0, dY[i])

    def f(x: NDArray) -> NDArray:
        x = np.asarray(x, dtype=float)
        i = np.clip(np.searchsorted(s, x) - 1, 0, len(s) - 2)
        h = (s[i + 1] - s[i])[:, None]
        t = ((x - s[i])[:, None]) / h
        h00, h10 = (1 + 2 * t) * (1 - t) ** 2, t * (1 - t) ** 2
        h01, h11 = t * t * (3 - 2 * t), t * t * (t - 1)
        return h00 * Y[i] + h10 * h * dY[i] + h01 * Y[i + 1] + h11 * h * dY[i + 1]

    return f
