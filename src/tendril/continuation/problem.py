"""The problem F(u, p) = 0 (u in R^n, one scalar parameter p) and the settings of the two
continuation methods, validated when they are made.

:class:`ContinuationProblem` holds the residual and, optionally, its derivatives (F_u, F_p); without
them, finite differences are used (central by default: error O(h^2) with h = eps^(1/3) max(1, |x|),
Dennis & Schnabel, *Numerical Methods for Unconstrained Optimization*, section 5.6).
:class:`PALCSettings` configures pseudo-arclength continuation (Keller 1977; Allgower & Georg,
*Introduction to Numerical Continuation Methods*, 2003, chapter 2), :class:`NaturalSettings` natural
continuation in the parameter.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tendril._validate import ParameterError, check_choice, check_real

__all__ = ["ContinuationProblem", "PALCSettings", "NaturalSettings", "RESERVED_COLUMNS", "DEFAULT_PALC",
           "DEFAULT_NATURAL"]

Array = NDArray[np.float64]

#: table columns every branch has besides the parameter; a monitored quantity may not use them
RESERVED_COLUMNS: tuple[str, ...] = ("ds", "residual", "iterations", "fold_test", "bp_test")

_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True, eq=False)
class ContinuationProblem:
    """F(u, p) = 0 with u in R^n and a scalar parameter p.

    ``residual(u, p)`` returns F (shape (n,)); ``jacobian(u, p)`` returns (F_u, F_p) of shapes (n, n)
    and (n,) (None: finite differences, ``fd`` = "central" or "forward"; F_u may be a
    ``scipy.sparse`` matrix: the linear systems are then solved by sparse LU, SuperLU; or an object
    that factors its own bordered matrices, with ``shape``, ``toarray()``, ``bordered(F_p, row)`` and
    ``factor_structured(equilibrate)``, :mod:`tendril.continuation.newton`); ``monitor(u, p)`` returns
    the quantities recorded at each point of a branch (a mapping name -> float); ``parameter`` names
    p in tables and messages; ``member(u, p)`` builds a solution object of the caller's own kind,
    on demand (``branch[i]``).
    """

    residual: Callable[[Array, float], Any]
    jacobian: Callable[[Array, float], tuple[Any, Any]] | None = None
    monitor: Callable[[Array, float], Mapping[str, float]] | None = None
    parameter: str = "p"
    member: Callable[[Array, float], Any] | None = None
    fd: str = "central"

    def __post_init__(self) -> None:
        if not callable(self.residual):
            raise ParameterError(f"residual = {self.residual!r} is not callable; give a function F(u, p) -> array")
        for name in ("jacobian", "monitor", "member"):
            f = getattr(self, name)
            if f is not None and not callable(f):
                raise ParameterError(f"{name} = {f!r} is neither None nor callable")
        if not isinstance(self.parameter, str) or not self.parameter or self.parameter in RESERVED_COLUMNS:
            raise ParameterError(f"parameter = {self.parameter!r} must be a non-empty name other than "
                                 f"{', '.join(RESERVED_COLUMNS)}")
        check_choice("fd", self.fd, ("central", "forward"))

    def F(self, u: Array, p: float) -> Array:
        """The residual as a float array of shape (n,)."""
        r = np.asarray(self.residual(u, float(p)), dtype=float).reshape(-1)
        if r.shape != u.shape:
            raise ParameterError(f"residual(u, p) has {r.size} components but u has {u.size}; F must map "
                                 "R^n x R to R^n")
        return r

    def derivatives(self, u: Array, p: float, F0: Array | None = None) -> tuple[Any, Array]:
        """(F_u, F_p) at (u, p): from ``jacobian`` or by finite differences (``F0`` = F(u, p) saves
        one evaluation for forward differences).  A sparse F_u (any ``scipy.sparse`` matrix or
        array) is returned as a CSC matrix, a structured one (with ``bordered``) as it is; otherwise
        F_u is a dense array."""
        n = u.size
        if self.jacobian is not None:
            Fu_raw, Fp_raw = self.jacobian(u, float(p))
            if _is_sparse(Fu_raw):  # kept sparse (CSC): the corrector then factors by SuperLU
                Fu = Fu_raw.tocsc().astype(float)
            elif hasattr(Fu_raw, "bordered"):  # it factors its own bordered matrices (newton.py)
                Fu = Fu_raw
            else:
                Fu = np.asarray(Fu_raw, dtype=float)
            Fp = np.asarray(Fp_raw, dtype=float).reshape(-1)
            if tuple(Fu.shape) != (n, n) or Fp.shape != (n,):
                raise ParameterError(f"jacobian(u, p) returned shapes {Fu.shape} and {Fp.shape}; expected "
                                     f"({n}, {n}) and ({n},)")
            return Fu, Fp
        x = np.append(u, float(p))
        J = np.empty((n, n + 1))
        central = self.fd == "central"
        base = None if central else (F0 if F0 is not None else self.F(u, p))
        step = _EPS ** (1 / 3) if central else math.sqrt(_EPS)
        for j in range(n + 1):
            h = step * max(1.0, abs(x[j]))
            xp = x.copy()
            xp[j] += h
            hp = xp[j] - x[j]  # the step actually taken (exact in floating point)
            fp = self.F(xp[:n], xp[n])
            if central:
                xm = x.copy()
                xm[j] -= h
                hm = x[j] - xm[j]
                J[:, j] = (fp - self.F(xm[:n], xm[n])) / (hp + hm)
            else:
                assert base is not None
                J[:, j] = (fp - base) / hp
        return J[:, :n], J[:, n]


def _is_sparse(a: Any) -> bool:
    """Whether ``a`` is a scipy.sparse matrix or array (without importing scipy.sparse for dense input)."""
    return type(a).__module__.startswith("scipy.sparse")


def _check_int(name: str, value: Any, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < lo:
        raise ParameterError(f"{name} = {value!r} must be an integer >= {lo}")
    return int(value)


def _check_bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ParameterError(f"{name} = {value!r} must be True or False")
    return bool(value)


def _check_bound(name: str, value: Any, sign: int) -> float:
    """A finite number, or +inf/-inf on its own side (sign = -1 for a lower bound)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number; valid range: any number or "
                             f"{'-' if sign < 0 else '+'}inf") from None
    if math.isinf(x) and x * sign > 0:
        return x
    return check_real(name, x, why=f" or {'-' if sign < 0 else '+'}inf")


def _check_steps(prefix: str, ds: Any, ds_min: Any, ds_max: Any) -> None:
    lo = check_real(f"{prefix}_min", ds_min, lo=0.0)
    hi = check_real(f"{prefix}_max", ds_max, lo=lo, lo_closed=True, why=f" (at least {prefix}_min)")
    check_real(prefix, ds, lo=lo, hi=hi, lo_closed=True, hi_closed=True, why=f" ([{prefix}_min, {prefix}_max])")


@dataclass(frozen=True)
class PALCSettings:
    """Settings of :func:`tendril.continuation.palc` (pseudo-arclength continuation).

    ``ds`` is the first arclength step, kept in [``ds_min``, ``ds_max``]: it grows by 1.5 after a step
    that converged in at most 4 Newton updates and halves after a failed one, and the run stops
    with ``STEP_TOO_SMALL`` below ``ds_min``.  Arclength is measured in the norm
    ||(u, p)||^2 = (1 - theta) |u|^2 / n + theta p^2 (``theta`` weights the parameter; the 1/n makes
    the step independent of the discretisation).  The run stops where p leaves [``p_min``, ``p_max``]
    (the end point is put on the bound) or after ``max_steps`` points.  Newton's method stops at
    ||F||_inf <= ``tol`` (or an update below ``tol`` relative to the solution) within ``max_iter``
    iterations.  Folds (``detect_folds``) and branch points (``detect_branch_points``) are located
    in arclength to ``locate_tol`` in at most ``bisection_steps`` corrector solves.  ``predictor`` is
    "curvature" (default: the tangent step plus (ds^2 / 2) times the branch's curvature, estimated
    from the last two unit tangents; error O(ds^3)), "tangent" (Euler, O(ds^2)) or "secant" (along
    the line through the last two points).
    """

    ds: float = 0.01
    ds_min: float = 1e-8
    ds_max: float = 0.1
    p_min: float = -math.inf
    p_max: float = math.inf
    max_steps: int = 1000
    tol: float = 1e-10
    max_iter: int = 10
    theta: float = 0.5
    detect_folds: bool = True
    detect_branch_points: bool = True
    bisection_steps: int = 30
    locate_tol: float = 1e-10
    predictor: str = "curvature"

    def __post_init__(self) -> None:
        _check_steps("ds", self.ds, self.ds_min, self.ds_max)
        lo = _check_bound("p_min", self.p_min, -1)
        hi = _check_bound("p_max", self.p_max, +1)
        if not lo < hi:
            raise ParameterError(f"p_min = {lo:.12g} must be below p_max = {hi:.12g}")
        _check_int("max_steps", self.max_steps, 1)
        check_real("tol", self.tol, lo=0.0)
        _check_int("max_iter", self.max_iter, 1)
        check_real("theta", self.theta, lo=0.0, hi=1.0, why=" (the weight of the parameter in the norm)")
        _check_bool("detect_folds", self.detect_folds)
        _check_bool("detect_branch_points", self.detect_branch_points)
        _check_int("bisection_steps", self.bisection_steps, 1)
        check_real("locate_tol", self.locate_tol, lo=0.0)
        check_choice("predictor", self.predictor, ("tangent", "secant", "curvature"))


@dataclass(frozen=True)
class NaturalSettings:
    """Settings of :func:`tendril.continuation.natural` (natural continuation in the parameter).

    ``dp`` is the first parameter step (its sign comes from the direction of p_end), kept in
    [``dp_min``, ``dp_max``]: it grows by 1.5 after a step that converged in at most 3 Newton
    iterations and halves after a failed one.  The predictor is the Lagrange polynomial through the
    last ``order`` points (1: the last point, 2: the secant, 3: a parabola).  ``tol``, ``max_iter`` and
    ``max_steps`` as in :class:`PALCSettings`.  When the step falls below ``dp_min`` the run stops with
    ``SINGULAR`` if the branch has turned vertical there (the parameter component of its unit tangent,
    in the norm of :class:`PALCSettings` with weight ``theta``, is below ``singular_tol``: a fold, which
    natural continuation cannot pass), else with ``STEP_TOO_SMALL``.
    """

    dp: float = 0.01
    dp_min: float = 1e-8
    dp_max: float = 0.1
    max_steps: int = 1000
    tol: float = 1e-10
    max_iter: int = 10
    order: int = 3
    theta: float = 0.5
    singular_tol: float = 1e-2

    def __post_init__(self) -> None:
        _check_steps("dp", self.dp, self.dp_min, self.dp_max)
        _check_int("max_steps", self.max_steps, 1)
        check_real("tol", self.tol, lo=0.0)
        _check_int("max_iter", self.max_iter, 1)
        _check_int("order", self.order, 1)
        check_real("theta", self.theta, lo=0.0, hi=1.0, why=" (the weight of the parameter in the norm)")
        check_real("singular_tol", self.singular_tol, lo=0.0, hi=1.0)


#: the default settings (frozen, so one instance serves every call)
DEFAULT_PALC = PALCSettings()
DEFAULT_NATURAL = NaturalSettings()
