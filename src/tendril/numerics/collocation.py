"""Gauss-Legendre collocation of boundary value problems of the rod (section 7), with the system,
the interval and the boundary conditions passed in by the caller (like SciPy's
``solve_bvp(fun, bc, x, y)``).

:func:`solve_collocation` solves Y' = g(X* + Y) (a :class:`~tendril.numerics.system.KirchhoffSystem`)
on a given mesh with separated boundary conditions (:mod:`tendril.numerics.bc`) by Newton's method;
:func:`collocate` adds the error estimate and mesh refinement.  The collocation uses m = 4 Gauss
points per interval (order 8 at the mesh points).  Gauss methods conserve quadratic first
integrals exactly, and I1, I2, I3 are quadratic, so a discrete orbit stays on the level set fixed
at one end.  The stage unknowns are eliminated interval by interval and the mesh corrections
solved as one band system (:func:`tendril.numerics.kernels.bvp_banded_solve`; for the clamped rod
on segment nodes, :func:`_segment_solve`).  The
discretisation error is estimated from a second solution on every other mesh point (error ratio
2^8).

:func:`solve_half_orbit` and :func:`collocate_half_orbit` are the half perversion on [-L, 0]
(:class:`~tendril.numerics.bc.HeteroclinicHalfOrbit`).  Its truncation length L is the caller's
choice, from the real part of the slowest unstable eigenvalue
(:func:`tendril.orbits.perversion.solve_perversion` takes the core of a neighbouring orbit plus
ln(1e-2 |X+ - X-| / 1e-9) / Re(lambda), so that |Y(-L)| <= 1e-9).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError, ParameterError, Status, check_real
from ..model import clamped as clamped_model
from ..model.rod import Rod
from . import kernels as kn
from .bc import BoundaryConditions, HeteroclinicHalfOrbit
from .manifold import Subspaces
from .system import NUMERICAL_ERRORS, KirchhoffSystem, kernel_params

__all__ = ["BVPSolution", "BandLinearisation", "solve_collocation", "collocate", "solve_half_orbit", "collocate_half_orbit",
           "mesh_step", "MESH_STEP", "FAST_STEP", "SAFETY", "ClampedSystem", "GaussShooting", "cubic_hermite",
           "coarse_guess", "solve_coarse", "NEWTON_MARGIN", "StageFactors", "linearise_at"]

#: Mesh step in units of 1/|lambda| (lambda the slowest unstable eigenvalue of X+): the order-8
#: scheme then meets 1e-10 with margin (the error estimate refines the mesh if not).
MESH_STEP = 0.4
#: The error estimate must be below SAFETY * tol (see :func:`collocate`).
SAFETY = 0.25
#: Largest step in units of 1/rho2, the fast real rate near K^2/Gamma: the Gauss stability function
#: tends to 1 for large h rho, and the discrete fast modes must still grow or decay (|R(20)| = 7).
FAST_STEP = 20.0


def mesh_step(eigenvalues: tuple[float, float], spectrum: str) -> float:
    """Mesh step for the unstable rates of X+: (sigma, nu) when ``spectrum`` is "complex",
    (rho1, rho2) when "real" (see MESH_STEP and FAST_STEP)."""
    if spectrum == "complex":
        return MESH_STEP / abs(complex(*eigenvalues))
    return min(MESH_STEP / eigenvalues[0], FAST_STEP / eigenvalues[1])


@dataclass(frozen=True, eq=False)
class BVPSolution:
    """A collocation solution: mesh ``s`` (N+1,) from a to b, deviation ``Y`` (N+1, 6), Newton
    ``iterations``, the final ``residual`` (max over the collocation equations) and ``correction``
    (last Newton step), ``error_estimate`` (max difference from the solution on every other mesh
    point divided by 2^8 - 1; NaN when not computed), and ``status``
    (:class:`~tendril.Status`, ``SUCCESS`` unless ``throw=False`` recorded a failure, whose text is
    ``message``).  Arrays are read-only."""

    s: NDArray
    Y: NDArray
    iterations: int
    residual: float
    correction: float
    error_estimate: float
    status: Status = Status.SUCCESS
    message: str = ""
    #: the stage derivatives K (N, 4, n) of the last iterate and the factored linearisation of the
    #: last Newton step (the band LAPACK path of the clamped rod only; None otherwise)
    stages: NDArray | None = field(default=None, repr=False)
    linearisation: BandLinearisation | None = field(default=None, repr=False)
    #: the observed quadratic convergence constant: max over the Newton history of
    #: step_(k+1) / step_k^2 (the error after a step over its square; NaN under two steps)
    newton_constant: float = math.nan

    def __post_init__(self) -> None:
        for name in ("s", "Y"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def ok(self) -> bool:
        return self.status.ok


@dataclass(frozen=True, eq=False)
class BandLinearisation:
    """The band LU factors (LAPACK ``dgbsv``: ``lu``, ``piv``, ``kl``, ``ku``) of the collocation
    Jacobian of the last Newton step and its stage maps S (dK_i = S_i dy_i on interval i), for the
    derivative of a solution with respect to a parameter p of the right boundary condition
    (:meth:`sensitivity`): one band back substitution, no new linearisation.  For the clamped rod
    the factors are of the equations on the segment nodes ``nodes`` and the mesh values follow
    from the step derivatives ``G`` (:func:`_segment_solve`)."""

    lu: NDArray
    piv: NDArray
    kl: int
    ku: int
    S: NDArray
    G: NDArray | None = None
    nodes: NDArray | None = None
    #: the factored stage matrices of every interval, for right-hand sides in the stage equations
    #: (:meth:`solve`; :func:`linearise_at`, ``solve_collocation(..., keep=True)``); None otherwise
    factors: StageFactors | None = None

    def sensitivity(self, right_dp: NDArray) -> tuple[NDArray, NDArray]:
        """(dY/dp (N+1, n), dK/dp (N, m, n)) from d right(Y(b); p) / dp (``right_dp``, shape
        (n - kL,)): the collocation equations do not depend on p, so J dY/dp = -(0, ..., 0,
        right_dp) (the implicit function theorem), and the stages follow by dK = S dY."""
        return self.solve(None, None, np.zeros(self.S.shape[2] - right_dp.size), -right_dp)

    def solve(self, stage_rhs: NDArray | None, mesh_rhs: NDArray | None, rL: NDArray, rR: NDArray
              ) -> tuple[NDArray, NDArray]:
        """(dY (N+1, n), dK (N, m, n)) solving the linearised collocation equations of the factored
        Jacobian J for a right-hand side: dK_ij - J_ij (dy_i + h sum_l A_jl dK_il) = stage_rhs[i, j]
        (N, m, n), dy_{i+1} - dy_i - h sum_j b_j dK_ij = mesh_rhs[i] (N, n) (None: zero), BL dy_0 = rL,
        BR dy_N = rR.  The stage equations are solved with the kept stage factors (needs
        :attr:`factors` when stage_rhs is given), then the mesh equations with the band factors."""
        from scipy.linalg.lapack import dgbtrs

        N, nm, d = self.S.shape
        c = np.zeros((N, d)) if mesh_rhs is None else np.array(mesh_rhs, dtype=float)
        T = np.zeros((N, nm // d, d)) if stage_rhs is None else np.empty((N, nm // d, d))
        if stage_rhs is not None:
            if self.factors is None:
                raise ValueError("this linearisation kept no stage factors (linearise_at keeps them)")
            self.factors.solve(stage_rhs, c, T)
        if self.nodes is None:
            b = np.concatenate([rL, c.ravel(), rR])
        else:
            assert self.G is not None
            M = self.nodes.size - 1
            q = np.empty((M, d))
            kn.segment_rhs(self.G, c, self.nodes, M, q)
            b = np.concatenate([rL, q.ravel(), rR])
        x, info = dgbtrs(self.lu, self.kl, self.ku, b, self.piv)
        if info != 0:
            raise ValueError(f"dgbtrs failed (info = {info})")
        if self.nodes is None:
            dY = x.reshape(N + 1, d)
        else:
            dY = np.empty((N + 1, d))
            kn.expand_segments(self.G, c, self.nodes, self.nodes.size - 1, x.reshape(-1, d), dY)
        kn.stage_map(self.S, dY, T, T)
        return dY, T


class StageFactors:
    """The factored stage matrices (I - h A (x) J) of every interval of a clamped-rod linearisation
    (kept by :func:`tendril.numerics.kernels.linearise_clamped`), copied into lanes (the interval
    the last axis: :func:`tendril.numerics.kernels.lane_factors`), and :meth:`solve` for new
    right-hand sides of the stage equations (0.15 ms on 304 intervals, a third of the interval by
    interval back substitution of the shooting's simplified Newton steps)."""

    def __init__(self, hs: NDArray, kept: tuple[NDArray, ...]) -> None:
        Fw, Fq, Pw, Pq, Cqw, Cxq = kept
        N, m = Cqw.shape[0], Cqw.shape[1]
        self.hs = np.ascontiguousarray(hs, dtype=float)
        self._lanes = (np.empty((6 * m, 6 * m, N)), np.empty((4 * m, 4 * m, N)), np.empty((6 * m, N), dtype=np.int64),
                       np.empty((4 * m, N), dtype=np.int64), np.empty((m, 4, 6, N)), np.empty((m, 3, 4, N)))
        kn.lane_factors(Fw, Fq, Pw, Pq, Cqw, Cxq, *self._lanes)

    def solve(self, B: NDArray, c: NDArray, T: NDArray) -> None:
        """T (N, m, 13) with (I - h A (x) J_i) T_i = B_i (B (N, m, 13)), and c (N, 13) += h sum_j b_j T_ij.
        The scratch is per call: solutions sharing a series may be solved from several threads."""
        N, m = B.shape[0], B.shape[1]
        kn.lane_stage_solve(self.hs, kn.GAUSS_A, kn.GAUSS_B, *self._lanes, np.ascontiguousarray(B, dtype=float), T, c,
                            np.empty((6 * m, N)), np.empty((4 * m, N)), np.empty((6, N)))


def _fail(error: ConvergenceError, s: NDArray, Y: NDArray, iterations: int, throw: bool) -> BVPSolution:
    if throw:
        raise error
    return BVPSolution(s, Y, iterations, math.nan, math.nan, math.nan, error.status, str(error))


def solve_collocation(system: KirchhoffSystem | ClampedSystem, bc: BoundaryConditions, s: NDArray,
                      guess: Callable[[NDArray], NDArray], *, tol: float, max_iter: int = 25,
                      throw: bool = True, stages: NDArray | None = None,
                      newton_constant: float | None = None, keep: bool = False) -> BVPSolution:
    """Newton's method for the collocation equations of ``system`` with boundary conditions ``bc``
    on the mesh ``s`` (increasing), starting from ``guess`` (a function s -> Y of shape (n, 6)) at
    the mesh and stage points, or at the mesh points only with the first stage derivatives K given
    as ``stages`` (N, 4, n) (a predicted solution's).

    Stops when the Newton correction, or the next one predicted by quadratic convergence, is below
    1e-3 ``tol``; with ``newton_constant`` C (a bound on the error after a Newton step over the
    step squared, measured on a neighbouring problem: :attr:`BVPSolution.newton_constant` of the
    solution on the finer mesh), also when C step^2, the error that quadratic convergence leaves
    after this step, is below 1e-3 ``tol``.  Otherwise (no convergence in ``max_iter`` iterations, divergence, a singular
    system) raises :class:`ConvergenceError` with the history, or with ``throw=False`` returns the
    last iterate with that status.  ``keep`` (the clamped rod): the solution's linearisation keeps
    the factored stage matrices of the last Newton step (:attr:`BandLinearisation.factors`, for
    :mod:`tendril.numerics.series`)."""
    s = np.asarray(s, dtype=float)
    hs = np.diff(s)
    N, m, d = hs.size, kn.GAUSS_C.size, system.dimension
    kind = getattr(system, "kernel", kn.KIRCHHOFF)  # the compiled system (KirchhoffSystem: the 6-D one)
    Xs, p = system.reference, system.params
    Y = np.ascontiguousarray(guess(s), dtype=float)
    Kst = _first_stages(kind, guess, s, hs, stages, Xs, p, d)
    G, c = np.empty((N, d, d)), np.empty((N, d))
    S, t = np.empty((N, d * m, d)), np.empty((N, d * m))
    kept = _kept_arrays(N, m) if keep and kind == kn.CLAMPED else None
    history = []
    status = Status.MAX_ITERATIONS
    # corrections cannot fall below the rounding of the state: ~16 ulp of its largest component
    floor = 16.0 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(Xs))))
    target = max(1e-3 * tol, floor)
    why = ""
    lin: tuple[NDArray, NDArray, int, int, NDArray, NDArray] | None = None
    for it in range(1, max_iter + 1):
        try:
            if kind == kn.KIRCHHOFF:  # the 6-D kernel of fixed size (the n-generic one is slower)
                res, pmin = kn.gauss_newton_kirchhoff(Y, Kst, hs, Xs, p, kn.GAUSS_A, kn.GAUSS_B, G, c, S, t)
            else:
                res, pmin = kn.gauss_newton_system(kind, Y, Kst, hs, Xs, p, kn.GAUSS_A, kn.GAUSS_B, G, c, S, t, kept)
            rL, BL = bc.left(Y[0])
            rR, BR = bc.right(Y[-1])
            if kind == kn.CLAMPED:  # the 13-D system: on the segment nodes, by LAPACK's gbsv
                dy, cond, lin = _segment_solve(G, c, BL, -rL, BR, -rR)
            else:
                dy, cond = kn.bvp_banded_solve(G, c, BL, -rL, BR, -rR)
        except NUMERICAL_ERRORS as e:  # a floating-point failure is a failed Newton step
            why = f" ({type(e).__name__} in Newton step {it}: {e})"
            status = Status.DIVERGED
            break
        step = float(np.max(np.abs(dy)))
        history.append((res, step))
        if pmin == 0.0 or cond == 0.0 or not math.isfinite(step):
            status = Status.SINGULAR if math.isfinite(step) else Status.DIVERGED
            break
        kn.gauss_update(Y, Kst, dy, S, t)
        # converged when this correction, or the next one predicted from quadratic convergence
        # (step^3 / previous^2), is below 1e-3 tol (or the rounding floor, for tol near 1e-13)
        prev = history[-2][1] if len(history) > 1 else 0.0
        if (step <= target or (step < 1e-4 * prev and step**3 <= target * prev**2)
                or (newton_constant is not None and newton_constant * step**2 <= target)):
            return _converged(s, Y, Kst, it, res, step, history, lin, S, kept)
        # or when the corrections have stopped decreasing at a noise floor below 1e-2 tol: the
        # equations are met to rounding and the band solve of a long, ill-conditioned orbit turns
        # that rounding into corrections of this size, which bound the remaining error
        if it >= 3 and step <= 1e-2 * tol and step > 0.1 * prev and prev <= 1e-2 * tol:
            return _converged(s, Y, Kst, it, res, step, history, lin, S, kept)
        if it >= 4 and step > 0.5 * history[-2][1] and step > 1e-6:
            status = Status.DIVERGED  # not converging (Newton's method should at least halve the step)
            break
    hist = ", ".join(f"({r:.2g}, {d:.2g})" for r, d in history[-4:])
    error = ConvergenceError(
        f"collocation Newton iteration failed on {N} intervals of [{s[0]:.6g}, {s[-1]:.6g}] after "
        f"{len(history)} iterations{why}; last (residual, correction) = {hist}. Try a closer initial guess "
        "(continuation from a neighbouring tension) or a finer mesh", status)
    return _fail(error, s, Y, len(history), throw)


def _first_stages(kind: int, guess: Callable[[NDArray], NDArray], s: NDArray, hs: NDArray,
                  stages: NDArray | None, Xs: NDArray, p: NDArray, d: int) -> NDArray:
    """The first stage derivatives: ``stages`` (checked and copied) or g(guess) at the stage points."""
    N, m = hs.size, kn.GAUSS_C.size
    if stages is not None:
        K = np.array(stages, dtype=float)
        if K.shape != (N, m, d) or not np.all(np.isfinite(K)):
            raise ParameterError(f"stages must be finite of shape {(N, m, d)} (intervals, stages, dimension), "
                                 f"got shape {K.shape}")
        return K
    stage_s = s[:-1, None] + kn.GAUSS_C[None, :] * hs[:, None]
    K = np.empty((N, m, d))
    kn.gauss_stage_guess(kind, np.ascontiguousarray(guess(stage_s.ravel()).reshape(N, m, d)), Xs, p, K)
    return K


def _kept_arrays(N: int, m: int) -> tuple[NDArray, ...]:
    """Arrays for the factored stage matrices of N intervals of the clamped rod (Fw, Fq, Pw, Pq,
    Cqw, Cxq of :func:`tendril.numerics.kernels.linearise_clamped` with ``keep``)."""
    return (np.empty((N, 6 * m, 6 * m)), np.empty((N, 4 * m, 4 * m)), np.empty((N, 6 * m), dtype=np.int64),
            np.empty((N, 4 * m), dtype=np.int64), np.empty((N, m, 4, 6)), np.empty((N, m, 3, 4)))


def linearise_at(system: ClampedSystem, bc: BoundaryConditions, s: NDArray, Y: NDArray, K: NDArray
                 ) -> BandLinearisation:
    """The factored Jacobian of the clamped rod's collocation equations at the mesh values Y and
    stages K on the mesh s, with its stage factors (:class:`StageFactors`): one linearisation, for
    :mod:`tendril.numerics.series`.  Raises :class:`ConvergenceError` (SINGULAR) where it is singular."""
    s = np.asarray(s, dtype=float)
    hs = np.diff(s)
    Y, K = np.ascontiguousarray(Y, dtype=float), np.ascontiguousarray(K, dtype=float)
    N, m, d = K.shape
    G, c, S, t = np.empty((N, d, d)), np.empty((N, d)), np.empty((N, d * m, d)), np.empty((N, d * m))
    kept = _kept_arrays(N, m)
    _, pmin = kn.gauss_newton_system(system.kernel, Y, K, hs, system.reference, system.params, kn.GAUSS_A,
                                     kn.GAUSS_B, G, c, S, t, kept)
    rL, BL = bc.left(Y[0])
    rR, BR = bc.right(Y[-1])
    _, cond, lin = _segment_solve(G, c, BL, -rL, BR, -rR)
    if pmin == 0.0 or cond == 0.0:
        raise ConvergenceError(f"the collocation Jacobian on {N} intervals is singular (smallest stage pivot "
                               f"{pmin:.3g}, node system {cond:.3g})", Status.SINGULAR)
    return BandLinearisation(*lin[:4], S, G=lin[5], nodes=lin[4], factors=StageFactors(hs, kept))


def _converged(s: NDArray, Y: NDArray, Kst: NDArray, it: int, res: float, step: float,
               history: list[tuple[float, float]], lin: tuple[NDArray, NDArray, int, int, NDArray, NDArray] | None,
               S: NDArray, kept: tuple[NDArray, ...] | None = None) -> BVPSolution:
    """The converged solution with its stages, the factored last linearisation (band LAPACK path)
    and the observed quadratic constant max step_(k+1) / step_k^2."""
    steps = [h[1] for h in history]
    ratios = [b / a**2 for a, b in zip(steps[:-1], steps[1:], strict=True) if a > 0.0]
    factors = None if kept is None else StageFactors(np.diff(s), kept)
    band = None if lin is None else BandLinearisation(*lin[:4], S, G=lin[5], nodes=lin[4], factors=factors)
    return BVPSolution(s, Y, it, res, step, math.nan, stages=Kst, linearisation=band,
                       newton_constant=max(ratios) if ratios else math.nan)


#: the largest entry of a segment's product of step derivatives (:func:`_segment_solve`): the
#: recurrence inside a segment amplifies rounding by at most this factor
SEGMENT_GROWTH = 100.0


def _segment_solve(G: NDArray, c: NDArray, BL: NDArray, rL: NDArray, BR: NDArray, rR: NDArray
                   ) -> tuple[NDArray, float, tuple[NDArray, NDArray, int, int, NDArray, NDArray]]:
    """BL dy_0 = rL, dy_{i+1} - G_i dy_i = c_i, BR dy_N = rR for the 13-D clamped rod, on segment
    nodes (:mod:`tendril.numerics.kernels.segments`: products up to :data:`SEGMENT_GROWTH`, the
    node equations by LAPACK ``dgbsv``, band LU with partial pivoting, then the recurrence inside
    the segments): (dy, smallest pivot / largest entry of the node system (0 when singular), the
    factors (lu, piv, kl, ku, nodes, G) for further right-hand sides).  Some 4x less work than the
    band system of all mesh points (:func:`tendril.numerics.kernels.bvp_band_matrix`) with the same
    pivoting across the segments (docs/benchmarks.md)."""
    from scipy.linalg.lapack import dgbsv

    N, d = G.shape[0], G.shape[1]
    P, q, nodes = np.empty((N, d, d)), np.empty((N, d)), np.empty(N + 1, dtype=np.int64)
    M = kn.condense_segments(G, c, SEGMENT_GROWTH, P, q, nodes)
    nodes = nodes[:M + 1]
    ab, b, kl, ku, amax = kn.bvp_band_matrix(P[:M], q[:M], BL, rL, BR, rR)
    lu, piv, x, info = dgbsv(kl, ku, ab, b, overwrite_ab=True, overwrite_b=True)
    lin = (lu, piv, kl, ku, nodes, G)
    if info != 0 or not amax > 0:
        return np.zeros((N + 1, d)), 0.0, lin
    dy = np.empty((N + 1, d))
    kn.expand_segments(G, c, nodes, M, x.reshape(M + 1, d), dy)
    return dy, float(np.min(np.abs(lu[kl + ku]))) / amax, lin


#: the factor on the quadratic convergence constant measured on the fine mesh that bounds the
#: coarse mesh's (the same equations, half the intervals) in the one-step stopping rule of
#: :func:`solve_coarse`
NEWTON_MARGIN = 100.0


def coarse_guess(system: KirchhoffSystem | ClampedSystem, s: NDArray, Y: NDArray) -> Callable[[NDArray], NDArray]:
    """Newton guess for the solve on every other point of ``s``: the quintic interpolating spline of
    the mesh values Y (accurate to the order-8 discretisation error), so that the coarse stages
    start within O(h^6) and not the O(h^4) of :func:`cubic_hermite` (on a 10-turn clamped rod one
    Newton iteration fewer); the cubic Hermite on meshes of fewer than 8 points."""
    if s.size < 8:
        return cubic_hermite(system, s, Y)
    from scipy.interpolate import make_interp_spline

    return make_interp_spline(s, Y, k=5)


def solve_coarse(system: KirchhoffSystem | ClampedSystem, bc: BoundaryConditions, fine: BVPSolution, *,
                 tol: float, throw: bool = True) -> BVPSolution:
    """Newton on every other point of the fine mesh from the fine solution (:func:`coarse_guess`),
    for the error estimate.  The start is within the coarse discretisation error, so the first step
    is of that size and quadratic convergence leaves C step^2 after it; C is bounded by
    NEWTON_MARGIN max(C_fine, 1), C_fine the constant observed on the fine mesh (the same equations
    on twice the intervals), and one step suffices when that bound times step^2 is below 1e-3 tol
    (:func:`solve_collocation`, ``newton_constant``; measured on a 10-turn clamped rod: C_fine =
    0.24, first coarse step 1.5e-9, bound 2e-16; on the half perversions of a family 3 steps -> 1)."""
    C = fine.newton_constant
    bound = NEWTON_MARGIN * max(C, 1.0) if math.isfinite(C) else None
    return solve_collocation(system, bc, fine.s[::2], coarse_guess(system, np.asarray(fine.s), np.asarray(fine.Y)),
                             tol=tol, throw=throw, newton_constant=bound)


def collocate(system: KirchhoffSystem, bc: BoundaryConditions, guess: Callable[[NDArray], NDArray], *,
              interval: tuple[float, float], step: float, tol: float, max_refine: int = 3,
              safety: float = SAFETY, throw: bool = True) -> BVPSolution:
    """Collocation on a uniform mesh of ``interval`` with spacing about ``step``, with the error
    estimated from the solution on every other node; the mesh is refined (up to ``max_refine``
    times) until the estimate is below ``safety`` * ``tol`` (:data:`SAFETY`: the estimate assumes
    the asymptotic h^8 regime, which the coarse mesh need not be in; it fell short of the true error
    by up to 1.8x at Lambda = 20).  Raises :class:`ConvergenceError` (or, with ``throw=False``,
    returns the last solution with status TOLERANCE_NOT_MET) when it cannot be met."""
    safety = check_real("safety", safety, lo=0.0, hi=1.0, hi_closed=True)
    max_refine = int(check_real("max_refine", max_refine, lo=0, hi=20, lo_closed=True, hi_closed=True))
    goal = safety * tol
    a, b = interval
    length = b - a
    h = step
    est = math.inf
    for _ in range(max_refine + 1):
        N = 2 * max(4, math.ceil(length / h / 2))
        s = np.linspace(a, b, N + 1)
        fine = solve_collocation(system, bc, s, guess, tol=tol, throw=throw)
        if not fine.ok:
            return fine
        coarse = solve_coarse(system, bc, fine, tol=tol, throw=throw)
        if not coarse.ok:
            return coarse
        est = float(np.max(np.abs(coarse.Y - fine.Y[::2]))) / 255.0
        if est <= goal:
            return BVPSolution(fine.s, fine.Y, fine.iterations + coarse.iterations, fine.residual,
                               fine.correction, est)
        h = length / N * min(0.8, 0.9 * (goal / est) ** 0.125)
        guess = cubic_hermite(system, fine.s, fine.Y)
    error = ConvergenceError(
        f"collocation error estimate {est:.3g} above {safety:g} tol = {goal:.3g} (the margin for an estimate "
        f"that can fall short) after {max_refine} mesh refinements "
        f"(last step {length / N:.3g} on [{a:.6g}, {b:.6g}]); loosen tol or raise max_refine",
        Status.TOLERANCE_NOT_MET)
    return _fail(error, fine.s, fine.Y, fine.iterations, throw)


def solve_half_orbit(rod: Rod, sub: Subspaces, s: NDArray, guess: Callable[[NDArray], NDArray], *,
                     tol: float, max_iter: int = 25) -> BVPSolution:
    """:func:`solve_collocation` of the half perversion on the mesh ``s`` (s[-1] = 0)."""
    return solve_collocation(KirchhoffSystem(rod, sub.Xs), HeteroclinicHalfOrbit(rod, sub), s, guess, tol=tol,
                             max_iter=max_iter)


def collocate_half_orbit(rod: Rod, sub: Subspaces, guess: Callable[[NDArray], NDArray], *, length: float,
                         step: float, tol: float, max_refine: int = 3) -> BVPSolution:
    """:func:`collocate` of the half perversion on [-``length``, 0]."""
    return collocate(KirchhoffSystem(rod, sub.Xs), HeteroclinicHalfOrbit(rod, sub), guess,
                     interval=(-length, 0.0), step=step, tol=tol, max_refine=max_refine)


@dataclass(frozen=True, eq=False)
class ClampedSystem:
    """The 13-component finite rod X = (x, q, F, kappa) of :mod:`tendril.model.clamped` for the
    collocation (the compiled kernel :data:`~tendril.numerics.kernels.CLAMPED`); its reference state
    is zero, so the deviation Y is the state X."""

    rod: Rod
    dimension: int = 13
    kernel: int = kn.CLAMPED
    reference: NDArray = field(init=False)
    params: NDArray = field(init=False)

    def __post_init__(self) -> None:
        ref = np.zeros(13)
        ref.setflags(write=False)
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "params", kernel_params(self.rod))

    def rhs(self, Y: NDArray) -> NDArray:
        """X' for X of shape (13,) or (n, 13) (eqs. (2)-(3), (26)-(31))."""
        return clamped_model.rhs(np.atleast_2d(np.asarray(Y, dtype=float)), self.rod)


class GaussShooting:
    """The Gauss collocation of the clamped rod's ``system`` on the mesh ``s`` as multiple shooting (the
    infinite rod's 6-D system is solved by :func:`solve_collocation` alone): the unknowns are the
    states at the nodes s[first[k]] (first[0] = 0, first[-1] = N), and each segment between nodes is
    integrated by the Gauss steps of the mesh (the same discrete solution as
    :func:`solve_collocation` on that mesh).  Keeps the stages of the last call as the start of the
    next one (for the clamped rod with their sensitivities, a first-order predictor:
    :func:`tendril.numerics.kernels.gauss_shoot_clamped`).  :meth:`shoot` returns (mesh values
    (N+1, n), segment ends (M, n), segment derivatives (M, n, n)), or raises
    :class:`ConvergenceError` when a stage solve fails."""

    #: the stage residual (relative to max(1, |K|)) every shoot solves to; the step derivatives are
    #: those at these stages, exact to about this
    STAGE_TOL = 1e-13
    STAGE_ITER = 12

    def __init__(self, system: ClampedSystem, s: NDArray, first: NDArray) -> None:
        if getattr(system, "kernel", None) != kn.CLAMPED:
            raise ParameterError(f"system = {system!r}: GaussShooting takes the clamped rod's ClampedSystem")
        self.system = system
        self.s = np.asarray(s, dtype=float)
        self.hs = np.diff(self.s)
        self.first = np.asarray(first, dtype=np.int64)
        n, N = system.dimension, self.hs.size
        m = kn.GAUSS_C.size
        self.Kst = np.zeros((N, m, n))
        # the sensitivities and mesh values of the last call (the predictor), and the factored
        # stage matrices of the last linearisation of each interval
        self._Sst = np.zeros((N, n * m, n))
        self._Yst = np.zeros((N + 1, n))
        self._Fw, self._Fq = np.zeros((N, 6 * m, 6 * m)), np.zeros((N, 4 * m, 4 * m))
        self._Pw, self._Pq = np.zeros((N, 6 * m), dtype=np.int64), np.zeros((N, 4 * m), dtype=np.int64)
        self._Cqw, self._Cxq = np.zeros((N, m, 4, 6)), np.zeros((N, m, 3, 4))
        self._kept = False
        self._fresh = True
        # (nodes, mesh values, segment ends) of the last successful shoot, whose stages Kst holds
        self._last: tuple[bytes, NDArray, NDArray] | None = None

    def _start(self, nodes: NDArray) -> None:
        """Stages from the node states: K = g(X(node)) on its segment (and no sensitivities)."""
        for k in range(self.first.size - 1):
            self.Kst[self.first[k]:self.first[k + 1]] = self.system.rhs(nodes[k])[0]
        self._Sst[:] = 0.0
        self._kept = False

    def _kernel(self, nodes: NDArray, warm: bool, derivatives: bool, Y: NDArray, ends: NDArray, Gs: NDArray
                ) -> tuple[float, str]:
        """The stage solves (:func:`tendril.numerics.kernels.gauss_shoot_clamped`), then with
        ``derivatives`` the linearisation of every interval at the solved stages
        (:meth:`_derivatives`): (largest relative stage residual, inf if failed; why)."""
        sysm = self.system
        try:
            worst = kn.gauss_shoot_clamped(nodes, self.first, self.hs, self.Kst, self._Sst, self._Yst, warm,
                                           self._kept, self._Fw, self._Fq, self._Pw, self._Pq, self._Cqw, self._Cxq,
                                           sysm.reference, sysm.params, kn.GAUSS_A, kn.GAUSS_B, self.STAGE_TOL,
                                           self.STAGE_ITER, Y, ends)
            if derivatives and worst < math.inf and not self._derivatives(Y, Gs):
                return math.inf, " (a singular stage matrix)"
        except NUMERICAL_ERRORS as e:
            return math.inf, f" ({type(e).__name__}: {e})"
        return float(worst), ""

    def _derivatives(self, Y: NDArray, Gs: NDArray) -> bool:
        """The segment derivatives Gs at the stages Kst and mesh values ``Y`` of a shoot, and the
        sensitivities and factors kept for the next one
        (:func:`tendril.numerics.kernels.gauss_shoot_derivatives`); False when a stage matrix is
        singular."""
        sysm = self.system
        return bool(kn.gauss_shoot_derivatives(self.first, self.hs, self.Kst, Y, self._Sst, self._Fw, self._Fq,
                                               self._Pw, self._Pq, self._Cqw, self._Cxq, sysm.reference, sysm.params,
                                               kn.GAUSS_A, kn.GAUSS_B, Gs))

    def shoot(self, nodes: NDArray, derivatives: bool = True) -> tuple[NDArray, NDArray, NDArray]:
        """(mesh values, segment ends, segment derivatives) from the node states ``nodes``; with
        ``derivatives`` False the segment derivatives are not computed (NaN): the same stage solves
        without the linearisation of every interval after them, which is most of the work when the
        stages were converged already (:func:`tendril.numerics.kernels.gauss_shoot_clamped`)."""
        n, N, M = self.system.dimension, self.hs.size, self.first.size - 1
        nodes = np.ascontiguousarray(nodes, dtype=float).reshape(M + 1, n)
        key = nodes.tobytes()
        if derivatives and self._last is not None and self._last[0] == key:
            again = self._derivatives_again(self._last[1], self._last[2])
            if again is not None:
                return again
        self._last = None
        Y, ends = np.empty((N + 1, n)), np.empty((M, n))
        Gs = np.empty((M, n, n)) if derivatives else np.full((M, n, n), np.nan)
        warm = not self._fresh
        if self._fresh:
            self._start(nodes)
            self._fresh = False
        worst, why = self._kernel(nodes, warm, derivatives, Y, ends, Gs)
        ok = worst <= 1e3 * self.STAGE_TOL and bool(np.all(np.isfinite(ends)))
        if not ok and warm:  # the predicted stages failed: once more from the node states
            self._start(nodes)
            worst, why = self._kernel(nodes, False, derivatives, Y, ends, Gs)
            ok = worst <= 1e3 * self.STAGE_TOL and bool(np.all(np.isfinite(ends)))
        if not ok:
            self._fresh = True
            raise ConvergenceError(f"the Gauss stage equations of a shooting segment did not converge (stage "
                                   f"error {worst:.3g}){why}; take smaller continuation steps or a finer mesh",
                                   Status.DIVERGED)
        self._kept = self._kept or derivatives  # every interval's stage matrices are kept now
        self._last = (key, Y.copy(), ends.copy())
        return Y, ends, Gs

    def _derivatives_again(self, Y: NDArray, ends: NDArray) -> tuple[NDArray, NDArray, NDArray] | None:
        """:meth:`shoot` with derivatives at the nodes of the last shoot, which returned ``Y`` and
        ``ends``: its stages are solved, only the derivatives are computed
        (:func:`tendril.numerics.kernels.gauss_shoot_derivatives`); None when a stage matrix is
        singular (then the whole shoot is done again, from fresh stages)."""
        Y, ends = Y.copy(), ends.copy()
        Gs = np.empty((ends.shape[0], ends.shape[1], ends.shape[1]))
        try:
            ok = self._derivatives(Y, Gs)
        except NUMERICAL_ERRORS:
            ok = False
        if not ok:
            self._fresh = True
            return None
        self._kept = True
        return Y, ends, Gs


def cubic_hermite(system: KirchhoffSystem | ClampedSystem, s: NDArray, Y: NDArray) -> Callable[[NDArray], NDArray]:
    """Piecewise cubic Hermite interpolant of mesh values (with Y' = g(X* + Y)), as a Newton guess."""
    dY = system.rhs(Y)

    def f(x: NDArray) -> NDArray:
        x = np.asarray(x, dtype=float)
        i = np.clip(np.searchsorted(s, x) - 1, 0, len(s) - 2)
        h = (s[i + 1] - s[i])[:, None]
        t = ((x - s[i])[:, None]) / h
        h00, h10 = (1 + 2 * t) * (1 - t) ** 2, t * (1 - t) ** 2
        h01, h11 = t * t * (3 - 2 * t), t * t * (t - 1)
        return h00 * Y[i] + h10 * h * dY[i] + h01 * Y[i + 1] + h11 * h * dY[i + 1]

    return f
