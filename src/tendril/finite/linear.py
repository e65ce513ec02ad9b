"""The straight clamped rod and its critical tensions (issue 9, item 2).

The straight state x = s e3, q = 1, F = T e3, kappa = 0 solves (26)-(31) for every T.  Linearised
about it, the 13-component system (:mod:`tendril.model.clamped`) is Y' = A(T) Y with constant A; the
axial part (x3, F3, q0) decouples, and what is left is the 10-dimensional transverse system
Z = (x1, x2, q1, q2, q3, F1, F2, kappa1, kappa2, kappa3):

    x1' = 2 q2,  x2' = -2 q1,  q' = kappa / 2,  F1' = -T kappa2,  F2' = T kappa1,
    kappa1' = F2 + Gamma tau0 kappa2,  kappa2' = -(F1 + Gamma tau0 kappa1 - K kappa3) / Lambda,
    kappa3' = -K kappa2 / Gamma

(eqs. (26)-(31) linearised at F = (0, 0, T), kappa = 0).  Clamped at both ends, Z(0) has
x = q = 0 and five free components c = (F1, F2, kappa)(0); at s = L the five conditions
x1 = x2 = q = 0.  A critical tension (a bifurcation of the straight branch, under force or under
displacement control: the axial part is regular in both) is a root of

    D(T) = det B_R Phi(L; T) C,   Phi(L; T) = expm(A(T) L),

with C the columns of the free components and B_R the rows of the conditions.  For long rods
Phi(L) overflows; it is computed as a product of step propagators expm(A h) with a QR
factorisation after each step (continuous orthonormalisation, the Riccati/compound-matrix idea):
Phi(L) C = U_N R_N ... R_1 with orthonormal U_N and triangular R_k of positive diagonal, so that
det(B_R U_N) has the sign and the roots of D.  As L -> oo the critical tensions accumulate at the
threshold of the infinite straight rod, K^2 / Gamma for tau0 = 0 and any Lambda (eq. (84)); then
T_j = K^2/Gamma - Lambda omega_j^2 with omega_j L = 2 pi j (symmetric modes) or tan(omega L/2) =
omega L/2 (antisymmetric ones), so K^2/Gamma - T_1 = Lambda K^2/N^2 for N natural turns (checked in
tests/test_finite_audit.py by a closed form derived there).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, Status, check_choice, check_int
from ..model import clamped as cm
from ..model.rod import Rod
from .problem import ClampedRod

__all__ = ["CriticalTension", "critical_tensions", "threshold_tension", "straight_matrix", "transverse_matrix", "clamped_determinant",
           "TRANSVERSE", "FREE", "CONDITIONS"]

#: indices in the 13-component state of the transverse variables Z
TRANSVERSE = np.array([0, 1, 4, 5, 6, 7, 8, 10, 11, 12])
#: in Z: the free components at s = 0 (F1, F2, kappa) and the conditions at s = L (x1, x2, q)
FREE = np.arange(5, 10)
CONDITIONS = np.arange(0, 5)


def straight_matrix(rod: Rod, tension: float) -> NDArray:
    """A(T) = the 13 x 13 Jacobian of :func:`tendril.model.clamped.rhs` at the straight state."""
    return cm.jacobian(cm.straight_state(0.0, tension), rod)


def transverse_matrix(rod: Rod, tension: float) -> NDArray:
    """The 10 x 10 transverse block of A(T) (module docstring)."""
    return straight_matrix(rod, tension)[np.ix_(TRANSVERSE, TRANSVERSE)]


def _propagate(rod: Rod, tension: float, L: float, keep: bool = False
               ) -> tuple[NDArray, list[NDArray], list[NDArray], NDArray]:
    """Orthonormalised propagation of the free columns: (U_N, [U_k], [R_k], step grid)."""
    from scipy.linalg import expm, qr

    A = transverse_matrix(rod, tension)
    rate = max(float(np.max(np.abs(np.linalg.eigvals(A)))), rod.K, 1e-300)
    steps = max(1, math.ceil(L * rate / 3.0))  # growth <= e^3 between orthonormalisations
    h = L / steps
    E = expm(A * h)
    U = np.eye(10)[:, FREE]
    Us, Rs = [U], []
    for _ in range(steps):
        Q, R = qr(E @ U, mode="economic")
        d = np.sign(np.diag(R))
        d[d == 0] = 1.0
        U, R = Q * d, R * d[:, None]
        if keep:
            Us.append(U)
            Rs.append(R)
    return U, Us, Rs, np.linspace(0.0, L, steps + 1)


def clamped_determinant(rod: Rod, length: float, tension: float) -> float:
    """det(B_R U_N) (module docstring): the sign and roots of det B_R expm(A(T) L) C."""
    U = _propagate(rod, tension, length)[0]
    return float(np.linalg.det(U[CONDITIONS]))


@immutable
@dataclass(frozen=True)
class CriticalTension:
    """One critical tension of the straight clamped rod: ``tension``, the mode (Z on ``s``, columns as
    :data:`TRANSVERSE`), ``symmetry`` ("symmetric": the bending curvature kappa1 of the mode is even
    about s = L/2, the perversion reversor R1 of (32) applied to the reversed rod; "antisymmetric":
    odd), ``index`` (1 for the largest), ``determinant_slope`` (dD/dT there, sign only meaningful)."""

    index: int
    tension: float
    symmetry: str
    s: NDArray
    mode: NDArray

    def mode_state(self, amplitude: float = 1.0) -> NDArray:
        """The mode as a 13-component perturbation on ``s`` (zeros in the axial components)."""
        out = np.zeros((self.s.size, 13))
        out[:, TRANSVERSE] = amplitude * self.mode
        return out


def _symmetry(mode: NDArray) -> str:
    """"symmetric" when the deflection (x1, x2) of the centerline is even about s = L/2, else
    "antisymmetric" (the grid is uniform, so reversing it is s -> L - s)."""
    x = mode[:, :2]
    c = float(np.sum(x * x[::-1]) / max(float(np.sum(x * x)), 1e-300))
    return "symmetric" if c > 0 else "antisymmetric"


def _mode(rod: Rod, L: float, T: float) -> tuple[NDArray, NDArray]:
    U, Us, Rs, grid = _propagate(rod, T, L, keep=True)
    v = np.linalg.svd(U[CONDITIONS])[2][-1]  # null vector of B_R U_N
    vs = [v]
    for R in reversed(Rs):  # v_{k-1} = R_k^{-1} v_k
        vs.append(np.linalg.solve(R, vs[-1]))
    vs.reverse()
    Z = np.array([Uk @ vk for Uk, vk in zip(Us, vs, strict=True)])
    i, j = np.unravel_index(int(np.argmax(np.abs(Z[:, 7:10]))), (Z.shape[0], 3))
    return grid, Z / Z[i, 7 + j]  # max |kappa| = 1, positive there


def threshold_tension(rod: Rod) -> float:
    """The threshold of the infinite straight rod: the largest T at which the transverse matrix
    A(T) has a non-zero imaginary eigenvalue (bounded oscillating perturbations: the long rod
    buckles); K^2/Gamma for Lambda = 1, tau0 = 0 (eq. (84)).  By bisection from above."""
    def oscillates(T: float) -> bool:
        lam = np.linalg.eigvals(transverse_matrix(rod, T))
        big = max(float(np.max(np.abs(lam))), 1e-300)
        return bool(np.any((np.abs(lam.real) <= 1e-7 * big) & (np.abs(lam.imag) > 1e-7 * big)))

    hi = 2.0 * max(rod.K**2 / rod.Gamma, rod.K**2 / rod.Lambda, rod.K**2, (rod.Gamma * rod.tau0) ** 2)
    while oscillates(hi):
        hi *= 2.0
    lo = hi / 2.0
    while not oscillates(lo):
        lo -= hi
        if lo < -1e6 * hi:
            raise ConvergenceError(f"the straight rod has no oscillating perturbations for T >= {lo:.3g}",
                                   Status.TOLERANCE_NOT_MET)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if oscillates(mid) else (lo, mid)
    return lo


def critical_tensions(problem: ClampedRod, k: int = 3, *, method: str = "determinant", spacing: float = 0.25
                      ) -> tuple[CriticalTension, ...]:
    """The first ``k`` critical tensions of the straight clamped rod ``problem``, largest first, with
    their mode shapes and symmetry.

    ``method`` "determinant" (default): roots of the orthonormalised clamped determinant of the
    linearisation (module docstring); "continuation": the branch points that
    :func:`tendril.continuation.palc` locates on the straight branch of the discretised equations
    in force control (:class:`~tendril.finite.ClampedEquations`, sign changes of the determinant of
    the bordered Jacobian), an independent second method (the modes are those of the linearisation
    at the tensions found).

    Determinant: the roots are bracketed on the tensions
    T = T_oo - (sigma / L)^2 (T_oo: :func:`threshold_tension`), sigma = 0, ``spacing``, 2 ``spacing``,
    ... (the roots lie about pi apart in sigma: for Lambda = 1, tau0 = 0 they are
    T_oo - P_j with P_j the Euler loads of the clamped column, 4 pi^2 / L^2, 8.18 pi^2 / L^2, ...),
    and above T_oo up to 2 T_oo; refined by Brent's method to rounding."""
    from scipy.optimize import brentq

    if not isinstance(problem, ClampedRod):
        raise ParameterError(f"problem = {problem!r} is not a ClampedRod")
    k = check_int("k", k, lo=1, hi=50)
    check_choice("method", method, ("determinant", "continuation"))
    rod, L = problem.rod, problem.L
    if method == "continuation":
        return tuple(_with_mode(problem, i + 1, T) for i, T in enumerate(_branch_points(problem, k)))
    T_oo = threshold_tension(rod)
    top = abs(T_oo) + rod.K**2
    above = list(T_oo + top * np.linspace(1.0, 0.0, 21)[:-1])
    limit = 1e4 * (top + (2 * math.pi * k / L) ** 2)

    def D(T: float) -> float:
        return clamped_determinant(rod, L, T)

    def tensions() -> Iterator[float]:
        yield from above
        j = 0
        while True:
            T = T_oo - (j * spacing / L) ** 2
            if T < -limit:
                return
            yield T
            j += 1

    found: list[float] = []
    prev_T = math.nan
    prev_D = 0.0
    for T in tensions():
        d = D(T)
        if prev_T == prev_T and prev_D * d < 0:
            found.append(brentq(D, T, prev_T, xtol=1e-15, rtol=1e-15))
        elif d == 0.0:
            found.append(T)
        if len(found) >= k:
            break
        prev_T, prev_D = T, d
    if len(found) < k:
        raise ConvergenceError(f"found {len(found)} of k = {k} critical tensions above T = {-limit:.3g}; "
                               "lower spacing", Status.TOLERANCE_NOT_MET)
    return tuple(_with_mode(problem, i + 1, T) for i, T in enumerate(found[:k]))


def _with_mode(problem: ClampedRod, index: int, T: float) -> CriticalTension:
    s, Z = _mode(problem.rod, problem.L, T)
    return CriticalTension(index, float(T), _symmetry(Z), s, Z)


def _branch_points(problem: ClampedRod, k: int) -> list[float]:
    """The first k branch points of the straight branch in force control, by PALC from 2 T_oo down."""
    from ..continuation import PALCSettings, palc
    from .equations import ClampedEquations

    eq = ClampedEquations(problem, "tension")
    T_oo = threshold_tension(problem.rod)
    top = abs(T_oo) + problem.rod.K**2
    T0 = T_oo + top
    found: list[float] = []
    while len(found) < k:
        step = min(0.5 * top, 0.25 * (2 * math.pi / problem.L) ** 2)
        settings = PALCSettings(ds=step, ds_min=1e-6 * step, ds_max=step, theta=1.0 - 1e-9, tol=1e-11,
                                locate_tol=1e-13, bisection_steps=60, detect_folds=False,
                                p_min=T0 - 400 * step, max_steps=402)
        branch = palc(eq.problem_for_continuation(), eq.straight(T0), T0, settings=settings, direction=-1)
        found += [sp.parameter for sp in branch.points("branch_point")]
        T0 = float(branch.table["tension"][-1])
        if branch.stop is not Status.SUCCESS or T0 < -1e4 * top:
            break
    if len(found) < k:
        raise ConvergenceError(f"found {len(found)} of k = {k} branch points on the straight branch down to "
                               f"T = {T0:.6g}", Status.TOLERANCE_NOT_MET)
    return found[:k]
