"""The dense Newton corrector shared by natural and pseudo-arclength continuation.

Natural continuation solves F(u, p) = 0 at fixed p (F_u du = -F); pseudo-arclength continuation
solves Keller's bordered system [F(u, p); w . (x - x_pred)] = 0 for x = (u, p), whose Jacobian
[[F_u, F_p], [w^T]] stays regular at a fold (Keller 1977; Allgower & Georg 2003, section 2.2).
Each linear system is factored once by LU (LAPACK getrf), which also gives the sign of the
determinant (the test function of branch points, Govaerts 2000, section 4.1) and a condition
estimate (gecon) that tells a singular matrix.  The corrector never raises for a numerical failure:
it returns the :class:`~tendril._validate.Status`.

When the problem's F_u is a ``scipy.sparse`` matrix (a discretised boundary value problem: block
banded), the bordered matrices are assembled sparse and factored by SuperLU
(``scipy.sparse.linalg.splu``, P_r J P_c = L U with unit-diagonal L), the sign of the determinant
is sign(prod diag U) times the parities of the two permutations, and the condition estimate is
1 / (||J||_1 ||J^-1||_1) with Higham's block 1-norm estimate of the inverse
(``scipy.sparse.linalg.onenormest``, the estimator gecon uses too).

A problem whose F_u knows its own structure offers it through two methods (duck-typed, so that
this layer needs nothing of the problem): ``F_u.bordered(F_p, row)`` returns the bordered matrix
as an object with ``toarray()`` and ``factor_structured(equilibrate)``, and :func:`factor` calls the
latter (any F_u with ``factor_structured`` is factored by it; ``toarray()`` serves the SVDs).  For
a block bidiagonal F_u (multiple shooting, :class:`tendril.finite.ClampedEquations`) the dense
border row is carried along the nodes by running sums sigma_k = sigma_{k-1} + w_k . x_k, one
unknown per node, which makes the whole system banded: :func:`factor_banded` factors that
augmented matrix A by LAPACK gbtrf (partial pivoting; Ascher, Mattheij & Russell, *Numerical
Solution of Boundary Value Problems for ODEs*, 1995, section 7.3, for the banded form of multiple
shooting), whose Schur complement on the original rows and columns is J.  The eliminated block
(the sums) is unit lower bidiagonal, so det A = det J times the parities of the two orderings;
the condition estimate is the 1-norm estimate of J^-1 (Hager 1984, Higham 1988: LAPACK lacn2, the
estimator of gecon) with the solves of A, on J itself.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from tendril._validate import Status

if TYPE_CHECKING:
    from .problem import ContinuationProblem

__all__ = ["NewtonResult", "Factored", "SparseFactored", "BandFactored", "factor", "factor_banded", "bordered",
           "permutation_sign", "dense", "correct"]

Array = NDArray[np.float64]

_EPS = float(np.finfo(float).eps)
#: a step that diverges: the update grows by more than this factor from one iteration to the next
_GROWTH = 2.0


class NewtonResult(NamedTuple):
    """The outcome of :func:`correct`: the last iterate, the iterations, ||F||_inf there, the Status;
    on success after at least one update also the factored matrix of the last iteration (row
    equilibrated) and the size ||dx||_inf of the update it gave (the distance from the point where
    that matrix was taken)."""

    u: Array
    p: float
    iterations: int
    residual: float
    status: Status
    factored: Factored | SparseFactored | BandFactored | None = None
    step: float = math.inf


@dataclass(frozen=True, eq=False)
class Factored:
    """An LU factorisation of D J, with the sign of the determinant and the reciprocal condition
    number of D J (1-norm estimate, LAPACK gecon); ``signed_rcond`` = sign * rcond lies in [-1, 1]
    and vanishes where J becomes singular.  D = 1 or, for the Newton corrector, the row
    equilibration 1/max|row| (so that equations of very different sizes, such as a shooting
    residual that grows like e^{sigma q} beside the arclength row, do not look singular)."""

    lu: Any
    piv: Any
    sign: float
    rcond: float
    row_scale: Any

    @property
    def signed_rcond(self) -> float:
        return self.sign * self.rcond

    def solve(self, b: Array) -> Array:
        from scipy.linalg import lu_solve

        return np.asarray(lu_solve((self.lu, self.piv), self.row_scale * b, check_finite=False), dtype=float)


class SparseFactored:
    """A SuperLU factorisation of D J for a sparse J, with the same fields as :class:`Factored`
    (``sign`` of det(J), ``rcond`` estimated, ``row_scale`` D) and :meth:`solve`."""

    def __init__(self, lu: Any, sign: float, rcond: float, row_scale: Array) -> None:
        self.lu, self.sign, self.rcond, self.row_scale = lu, sign, rcond, row_scale

    @property
    def signed_rcond(self) -> float:
        return self.sign * self.rcond

    def solve(self, b: Array) -> Array:
        return np.asarray(self.lu.solve(self.row_scale * b), dtype=float)


class BandFactored:
    """An LU factorisation (LAPACK gbtrf) of a banded matrix A whose Schur complement on the rows
    ``rows`` and columns ``cols`` of A (the others eliminated) is D J, for a square J with row
    equilibration D (:func:`factor_banded`); the fields and :meth:`solve` of :class:`Factored`."""

    def __init__(self, lu: Any, piv: Any, band: tuple[int, int], maps: tuple[Array, Array], sign: float,
                 row_scale: Array) -> None:
        self.lu, self.piv, self.band, self.sign, self.row_scale = lu, piv, band, sign, row_scale
        self.rows, self.cols = maps
        self.rcond = 0.0

    @property
    def signed_rcond(self) -> float:
        return self.sign * self.rcond

    def solve(self, b: Array) -> Array:
        """x with J x = b."""
        return self.apply(self.row_scale * np.asarray(b, dtype=float), False)

    def apply(self, b: Array, transpose: bool) -> Array:
        """(D J)^-1 b, or (D J)^-T b: b on the kept rows of A (columns for the transpose), zero on
        the eliminated ones, and the solution read on the kept columns (rows)."""
        from scipy.linalg.lapack import dgbtrs

        put, get = (self.cols, self.rows) if transpose else (self.rows, self.cols)
        z = np.zeros(self.lu.shape[1])
        z[put] = b
        x, _ = dgbtrs(self.lu, self.band[0], self.band[1], z[:, None], self.piv, trans=1 if transpose else 0,
                      overwrite_b=True)
        return np.asarray(x[get, 0], dtype=float)


def _inverse_norm1(f: BandFactored, n: int) -> float:
    """A lower estimate of ||(D J)^-1||_1 (n >= 2): Hager's method with Higham's refinements, step
    by step LAPACK dlacn2 (at most 5 iterations, then the alternating-sign test vector)."""
    x = f.apply(np.full(n, 1.0 / n), False)
    est = float(np.sum(np.abs(x)))
    sgn = np.where(x >= 0.0, 1.0, -1.0)
    x = f.apply(sgn, True)
    j, it = int(np.argmax(np.abs(x))), 2
    while True:
        e = np.zeros(n)
        e[j] = 1.0
        x = f.apply(e, False)
        old, est = est, float(np.sum(np.abs(x)))
        new = np.where(x >= 0.0, 1.0, -1.0)
        if np.array_equal(new, sgn) or est <= old:  # converged, or cycling (lacn2 keeps the last est)
            break
        sgn = new
        x = f.apply(sgn, True)
        last, j = j, int(np.argmax(np.abs(x)))
        if x[last] == abs(x[j]) or it >= 5:
            break
        it += 1
    alt = (1.0 + np.arange(n) / (n - 1)) * np.where(np.arange(n) % 2, -1.0, 1.0)
    return max(est, 2.0 * float(np.sum(np.abs(f.apply(alt, False)))) / (3 * n))


def factor_banded(ab: Array, band: tuple[int, int], maps: tuple[Array, Array], order_sign: float,
                  norm1: float, row_scale: Array) -> BandFactored | None:
    """Factor the banded matrix A given in LAPACK band storage ``ab`` (shape (2 kl + ku + 1, N), the
    band in its rows kl..2 kl + ku; overwritten) with ``band`` = (kl, ku), whose Schur complement on
    the rows and columns ``maps`` = (rows, cols) of A is D J (n x n: the rest of A, eliminated, a
    block of determinant > 0).  ``order_sign`` is the sign of det A / det (D J) (the parities of
    the orderings), ``norm1`` = ||D J||_1.  None where J is singular to working precision (a zero
    pivot, or a reciprocal condition number of D J below n eps) or A is not finite."""
    from scipy.linalg.lapack import dgbtrf

    kl, ku = band
    if not np.all(np.isfinite(ab)):
        return None
    lu, piv, info = dgbtrf(ab, kl, ku, overwrite_ab=True)
    d = lu[kl + ku]
    if info != 0 or np.any(d == 0.0) or not np.all(np.isfinite(d)):
        return None
    swaps = int(np.count_nonzero(piv != np.arange(piv.size)))
    sign = order_sign * float(np.prod(np.sign(d))) * (-1.0 if swaps % 2 else 1.0)
    out = BandFactored(lu, piv, band, maps, sign, row_scale)
    n = maps[0].size
    inv1 = _inverse_norm1(out, n)
    out.rcond = 1.0 / (norm1 * inv1) if norm1 > 0 and inv1 > 0 and math.isfinite(inv1) else 0.0
    if not out.rcond > n * _EPS:
        return None
    return out


def permutation_sign(perm: Array) -> float:
    """The sign of a permutation (given as an index array): (-1)^(n - number of cycles)."""
    perm = np.asarray(perm)
    seen = np.zeros(perm.size, dtype=bool)
    cycles = 0
    for start in range(perm.size):
        if not seen[start]:
            cycles += 1
            j = start
            while not seen[j]:
                seen[j] = True
                j = perm[j]
    return -1.0 if (perm.size - cycles) % 2 else 1.0


def _factor_sparse(J: Any, equilibrate: bool) -> SparseFactored | None:
    from scipy.sparse import diags
    from scipy.sparse.linalg import LinearOperator, onenormest, splu

    J = J.tocsc()
    if not np.all(np.isfinite(J.data)):
        return None
    n = J.shape[0]
    scale = np.ones(n)
    if equilibrate:
        top = np.asarray(abs(J).max(axis=1).todense()).ravel()
        if np.any(top == 0.0):
            return None
        scale = 1.0 / top
        J = (diags(scale) @ J).tocsc()
    try:
        lu = splu(J)
    except RuntimeError:  # "Factor is exactly singular"
        return None
    d = lu.U.diagonal()
    if np.any(d == 0.0) or not np.all(np.isfinite(d)):
        return None
    sign = float(np.prod(np.sign(d))) * permutation_sign(lu.perm_r) * permutation_sign(lu.perm_c)
    inv = LinearOperator((n, n), matvec=lu.solve, rmatvec=lambda b: lu.solve(b, trans="T"), dtype=float)
    norm1 = float(abs(J).sum(axis=0).max())
    inv1 = float(onenormest(inv)) if n > 4 else float(np.abs(lu.solve(np.eye(n))).sum(axis=0).max())
    rcond = 1.0 / (norm1 * inv1) if norm1 > 0 and inv1 > 0 and math.isfinite(inv1) else 0.0
    if not rcond > n * _EPS:
        return None
    return SparseFactored(lu, sign, rcond, scale)


def dense(A: Any) -> Array:
    """A as a dense float array (sparse matrices converted)."""
    return np.asarray(A.toarray() if hasattr(A, "toarray") else A, dtype=float)


def bordered(Fu: Any, Fp: Array, row: Array) -> Any:
    """The (n+1) x (n+1) matrix [[F_u, F_p], [row]]: dense, or sparse (CSC) when F_u is sparse, or
    ``Fu.bordered(Fp, row)`` when F_u offers it (module docstring)."""
    n = Fp.size
    if hasattr(Fu, "bordered"):
        return Fu.bordered(Fp, row)
    if hasattr(Fu, "tocsc"):
        from scipy.sparse import bmat, csc_matrix

        return bmat([[Fu, csc_matrix(Fp.reshape(n, 1))], [csc_matrix(row[None, :n]), csc_matrix(row[None, n:])]],
                    format="csc")
    J = np.empty((n + 1, n + 1))
    J[:n, :n] = Fu
    J[:n, n] = Fp
    J[n] = row
    return J


def factor(J: Any, *, equilibrate: bool = False) -> Factored | SparseFactored | BandFactored | None:
    """LU of the square matrix J, or None when J is singular to working precision (a zero pivot or a
    reciprocal condition number below n eps) or not finite.  A sparse J is factored by SuperLU
    (:class:`SparseFactored`), a J with ``factor_structured`` by that (module docstring)."""
    from scipy.linalg import LinAlgWarning, get_lapack_funcs, lu_factor

    if hasattr(J, "factor_structured"):
        out: Factored | SparseFactored | BandFactored | None = J.factor_structured(equilibrate)
        return out
    if hasattr(J, "tocsc"):
        return _factor_sparse(J, equilibrate)
    if not np.all(np.isfinite(J)):
        return None
    n = J.shape[0]
    scale = np.ones(n)
    if equilibrate:  # for the corrector; the branch-point test keeps the unscaled determinant
        top = np.max(np.abs(J), axis=1)
        if np.any(top == 0.0):
            return None
        scale = 1.0 / top
        J = J * scale[:, None]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LinAlgWarning)
        lu, piv = lu_factor(J, check_finite=False)
    d = np.diag(lu)
    if np.any(d == 0.0):
        return None
    (gecon,) = get_lapack_funcs(("gecon",), (lu,))
    rcond, info = gecon(lu, float(np.abs(J).sum(axis=0).max()), norm="1")
    if info != 0 or not rcond > n * _EPS:
        return None
    swaps = int(np.count_nonzero(piv != np.arange(n)))
    sign = float(np.prod(np.sign(d))) * (-1.0 if swaps % 2 else 1.0)
    return Factored(lu, piv, sign, float(rcond), scale)


def correct(
    problem: ContinuationProblem,
    u0: Array,
    p0: float,
    *,
    tol: float,
    max_iter: int,
    border: tuple[Array, Array] | None = None,
    chord: float = 0.0,
) -> NewtonResult:
    """Newton's method from (u0, p0) on F(u, p) = 0 at fixed p (``border`` None), or on the bordered
    system [F(u, p); w . (x - x_ref)] = 0 for x = (u, p) with ``border`` = (w, x_ref).

    Converged when ||F||_inf <= ``tol`` or the update is below ``tol`` max(1, ||x||_inf) (the residual
    is then at its rounding floor).  Returns the last iterate and ``SINGULAR`` (a singular Jacobian),
    ``DIVERGED`` (a non-finite value, or an update more than twice the previous one) or
    ``MAX_ITERATIONS``; it does not raise for those.

    With ``chord`` in (0, 1) the factored matrix is kept while the iteration contracts that fast
    (simplified Newton with Jacobian updates, as in the Newton iteration of implicit Runge-Kutta
    codes: Hairer & Wanner, *Solving Ordinary Differential Equations II*, section IV.8): the update
    after a Newton update reuses its matrix, and a new Jacobian is taken after an update with a kept
    matrix that was more than ``chord`` times the one before it (an update that grew is undone
    first).  Near the solution the kept matrix is within the first update of the iterate, so the
    contraction |dx_k| / |dx_(k-1)| is of the order of that update; the stopping rule is Newton's
    (the error after the last update is then far below it).  The result's ``step`` is the distance
    from the point where the returned matrix was taken.
    """
    n = u0.size
    x = np.append(np.asarray(u0, dtype=float), float(p0))
    try:
        F = problem.F(x[:n], x[n])
    except ArithmeticError:
        return NewtonResult(x[:n], float(x[n]), 0, math.inf, Status.DIVERGED)
    r = _norm(F)
    if not math.isfinite(r):
        return NewtonResult(x[:n], float(x[n]), 0, math.inf, Status.DIVERGED)
    if r <= tol:
        return NewtonResult(x[:n], float(x[n]), 0, r, Status.SUCCESS)
    previous = math.inf
    lu: Any = None
    moved = np.zeros(n + 1)  # x minus the point where lu was taken
    kept = False  # the last update used the matrix of an earlier iterate
    for it in range(1, max_iter + 1):
        if lu is None:
            try:
                Fu, Fp = problem.derivatives(x[:n], x[n], F)
            except ArithmeticError:
                return NewtonResult(x[:n], float(x[n]), it - 1, r, Status.DIVERGED)
            lu = factor(Fu if border is None else bordered(Fu, Fp, border[0]), equilibrate=True)
            if lu is None:
                return NewtonResult(x[:n], float(x[n]), it - 1, r, Status.SINGULAR)
            moved[:] = 0.0
            kept = False
        rhs = -F if border is None else -np.append(F, float(border[0] @ (x - border[1])))
        dx = lu.solve(rhs)
        if border is None:
            dx = np.append(dx, 0.0)
        before = (x, F, r)
        x = x + dx
        try:
            F = problem.F(x[:n], x[n])
        except ArithmeticError:
            F = np.full(n, np.nan)
        r = _norm(F)
        step = _norm(dx)
        moved += dx
        bad = not (math.isfinite(r) and math.isfinite(step)) or step > _GROWTH * previous
        if bad and kept:  # the kept matrix is too far away: undo, and take the Jacobian here
            (x, F, r), lu = before, None
            continue
        if not (math.isfinite(r) and math.isfinite(step)):
            return NewtonResult(x[:n], float(x[n]), it, math.inf, Status.DIVERGED)
        if r <= tol or step <= tol * max(1.0, _norm(x)):
            return NewtonResult(x[:n], float(x[n]), it, r, Status.SUCCESS, lu, _norm(moved) if chord else step)
        if bad:
            return NewtonResult(x[:n], float(x[n]), it, r, Status.DIVERGED)
        if not chord or (kept and step > chord * previous):
            lu = None
        kept = lu is not None
        previous = step
    return NewtonResult(x[:n], float(x[n]), max_iter, r, Status.MAX_ITERATIONS)


def _norm(a: Array) -> float:
    return float(np.max(np.abs(a))) if a.size else 0.0
