"""Natural continuation: the parameter itself is the step variable.

:func:`natural` follows F(u, p) = 0 from p0 to p_end, predicting u at the next p by the Lagrange
polynomial through the last few points and correcting by Newton's method at fixed p (Allgower &
Georg, *Introduction to Numerical Continuation Methods*, 2003, section 1.3 and chapter 10 on
"embedding").  It cannot pass a fold, where F_u is singular and the branch turns back in p: there
the step collapses and the run stops with ``SINGULAR`` (use :func:`~tendril.continuation.palc`).

:func:`follow` is natural continuation for a black-box solver (shooting, collocation, anything
that takes a guess from its neighbours): it visits the sorted values from a start up, then down,
hands the solver the most recent solved (value, member) pairs, and approaches a value that fails
through halved parameter steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, Literal, TypeVar, overload

import numpy as np
from numpy.typing import NDArray

from tendril._validate import ConvergenceError, ParameterError, Status, check_real

from ._record import Row, as_state, assemble, failure_text, member_at, raise_if
from .branch import Branch, SpecialPoint
from .newton import correct, dense
from .problem import DEFAULT_NATURAL, ContinuationProblem, NaturalSettings, _check_int

__all__ = ["natural", "follow", "Failure", "FollowResult"]

Array = NDArray[np.float64]
M = TypeVar("M")

_FAST = 3
_GROW = 1.5


def _lagrange(points: Sequence[Row], p: float) -> Array:
    """The Lagrange polynomial through (p_i, u_i) evaluated at p."""
    out = np.zeros_like(points[0].u)
    for i, ri in enumerate(points):
        w = 1.0
        for j, rj in enumerate(points):
            if j != i:
                w *= (p - rj.p) / (ri.p - rj.p)
        out = out + w * ri.u
    return out


def _vertical(problem: ContinuationProblem, r: Row, theta: float) -> float:
    """|dp/ds| of the unit tangent at r in the arclength norm (sine of the angle between the branch
    and the state space; 0 at a fold), from the null vector of [F_u, F_p]."""
    n = r.u.size
    Fu, Fp = problem.derivatives(r.u, r.p)
    s = np.sqrt(np.append(np.full(n, (1.0 - theta) / n), theta))
    y = np.linalg.svd(np.column_stack([dense(Fu), Fp]) / s)[2][-1]
    return float(abs(y[n]) / np.linalg.norm(y))


def natural(
    problem: ContinuationProblem,
    u0: Any,
    p0: float,
    p_end: float,
    *,
    settings: NaturalSettings = DEFAULT_NATURAL,
    accept: Callable[[Array, float, Array], bool] | None = None,
    throw: bool = True,
) -> Branch:
    """Follow F(u, p) = 0 from (u0, p0) to p = ``p_end`` in steps of the parameter.

    Each step predicts u by the Lagrange polynomial through the last ``settings.order`` points and
    corrects it at fixed p; a step that fails is halved, one that converges fast grows (to dp_max).
    ``accept(u, p, u_last)``, if given, can reject a converged point (one that landed on another
    branch, say): it is then treated as a failed step.
    The branch ends at p_end (an "end" point there, stop ``SUCCESS``), after ``max_steps`` points
    (``MAX_STEPS``), or when the step falls below dp_min: ``SINGULAR`` where the branch has turned
    vertical (a fold: F_u singular) or ``STEP_TOO_SMALL`` otherwise.  With ``throw`` a failure raises
    :class:`~tendril._validate.ConvergenceError` with the numbers and the Status; without, the failed
    point is the last of the branch, with its Status and reason.  The "ds" column is 0 (no
    arclength).
    """
    if not isinstance(settings, NaturalSettings):
        raise ParameterError(f"settings = {settings!r} is not a NaturalSettings")
    s = settings
    u = as_state(u0)
    p = check_real("p0", p0)
    target = check_real("p_end", p_end)
    sign = 1.0 if target >= p else -1.0
    res = correct(problem, u, p, tol=s.tol, max_iter=s.max_iter)
    rows = [Row(res.u, res.p, 0.0, res.residual, res.iterations, res.status)]
    specials: list[SpecialPoint] = []
    if not res.status.ok:
        rows[0].reason = failure_text(problem, res.status, p, res.residual, res.iterations, 0.0,
                                      lead="the starting point did not converge: ")
        raise_if(throw, rows[0])
        return assemble(problem, rows, specials, res.status, tests=False)
    h = s.dp
    stop: Status | None = None
    while stop is None:
        last = rows[-1]
        remaining = abs(target - last.p)
        if remaining == 0.0:
            specials.append(SpecialPoint("end", len(rows) - 1, last.p, last.u, 0.0, True,
                                         member_at(problem, last.u, last.p)))
            stop = Status.SUCCESS
            break
        if len(rows) >= s.max_steps:
            stop = Status.MAX_STEPS
            break
        p_new = target if h >= remaining else last.p + sign * h
        guess = _lagrange(rows[-s.order:], p_new)
        res = correct(problem, guess, p_new, tol=s.tol, max_iter=s.max_iter)
        if res.status.ok and accept is not None and not accept(res.u, p_new, last.u):
            res = res._replace(status=Status.REJECTED)
        if res.status.ok:
            rows.append(Row(res.u, p_new, 0.0, res.residual, res.iterations))
            if res.iterations <= _FAST:
                h = min(_GROW * h, s.dp_max)
            continue
        if 0.5 * min(h, remaining) >= s.dp_min:
            h = 0.5 * min(h, remaining)
            continue
        slope = _vertical(problem, last, s.theta)
        why = Status.SINGULAR if (res.status is Status.SINGULAR or slope < s.singular_tol) else Status.STEP_TOO_SMALL
        lead = (f"the step fell below dp_min = {s.dp_min:.3g} after {problem.parameter} = {last.p:.12g}, where "
                f"the branch has |dp/ds| = {slope:.3g} (below singular_tol = {s.singular_tol:.3g}: a fold?); "
                if why is Status.SINGULAR else
                f"the step fell below dp_min = {s.dp_min:.3g} after {problem.parameter} = {last.p:.12g} "
                f"(|dp/ds| = {slope:.3g}); ")
        reason = lead + f"{why.message}. Last attempt: " + failure_text(
            problem, res.status, p_new, res.residual, res.iterations, abs(p_new - last.p))
        rows.append(Row(res.u, p_new, 0.0, res.residual, res.iterations, why, reason))
        stop = why
    if stop is not Status.SUCCESS:
        k = max(k for k, r in enumerate(rows) if r.status.ok)
        r = rows[k]
        specials.append(SpecialPoint("end", k, r.p, r.u, math.nan, False, member_at(problem, r.u, r.p)))
    branch = assemble(problem, rows, specials, stop, tests=False)
    if stop not in (Status.SUCCESS, Status.MAX_STEPS):
        raise_if(throw, rows[-1])
    return branch


@dataclass(frozen=True)
class Failure:
    """A value that :func:`follow` could not solve (with ``throw=False``): the value, the Status of
    the ConvergenceError and its message."""

    value: float
    status: Status
    reason: str

    @property
    def ok(self) -> bool:
        return False


@dataclass(frozen=True, eq=False)
class FollowResult(Generic[M]):
    """What :func:`follow` returns with ``with_status=True``: the members (a :class:`Failure` where
    a value failed), and per value its Status and reason ("" for success), all in the order of the
    values given."""

    members: tuple[M | Failure, ...]
    status: tuple[Status, ...]
    reasons: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.status)

    def __len__(self) -> int:
        return len(self.members)


@overload
def follow(values: Any, solve: Callable[[float, list[tuple[float, M]]], M], *, start: int | None = ...,
           chain: int = ..., max_halvings: int = ..., throw: bool = ...,
           progress: Callable[[int, int], None] | None = ..., with_status: Literal[False] = ...,
           ) -> list[M | Failure]: ...


@overload
def follow(values: Any, solve: Callable[[float, list[tuple[float, M]]], M], *, start: int | None = ...,
           chain: int = ..., max_halvings: int = ..., throw: bool = ...,
           progress: Callable[[int, int], None] | None = ..., with_status: Literal[True],
           ) -> FollowResult[M]: ...


def follow(
    values: Any,
    solve: Callable[[float, list[tuple[float, M]]], M],
    *,
    start: int | None = None,
    chain: int = 6,
    max_halvings: int = 6,
    throw: bool = True,
    progress: Callable[[int, int], None] | None = None,
    with_status: bool = False,
) -> list[M | Failure] | FollowResult[M]:
    """Natural continuation over ``values`` with a black-box solver; the members in the order of
    ``values``.

    ``solve(value, previous)`` returns the member at ``value`` or raises
    :class:`~tendril._validate.ConvergenceError`; ``previous`` lists up to ``chain`` most recent
    (value, member) pairs, the most recent last, to predict from.  The values are sorted (stably)
    and visited from index ``start`` of the sorted values (default: the middle) upwards, with an
    empty chain, then from ``start - 1`` downwards, with the chain of the members just above the
    start (nearest last).  A value equal to the last one solved reuses its member.  A value that
    fails is approached through the value halfway from the last solved one, recursively, at most
    ``max_halvings`` deep.  ``progress(done, total)`` is called after each value.

    With ``throw`` the ConvergenceError of a value that still fails propagates; without, that value
    gets a :class:`Failure` (value, Status, reason), which is not added to the chain, and the sweep
    goes on.  ``with_status=True`` returns a :class:`FollowResult` (members, status, reasons).
    """
    v_in = np.asarray(values, dtype=float)
    if v_in.ndim != 1 or v_in.size == 0:
        raise ParameterError(f"values must be a non-empty 1-D array of numbers, got shape {v_in.shape}")
    if not np.all(np.isfinite(v_in)):
        raise ParameterError("values must be finite numbers")
    if not callable(solve):
        raise ParameterError(f"solve = {solve!r} is not callable; give solve(value, previous) -> member")
    chain_len = _check_int("chain", chain, 1)
    depth0 = _check_int("max_halvings", max_halvings, 0)
    order = np.argsort(v_in, kind="stable")
    v = v_in[order]
    total = len(v)
    first = total // 2 if start is None else _check_int("start", start, 0)
    if first >= total:
        raise ParameterError(f"start = {start!r} is not an index of the {total} values")

    def with_halving(value: float, links: list[tuple[float, M]], depth: int) -> M:
        try:
            return solve(value, list(links))
        except ConvergenceError:
            if not links or depth == 0:
                raise
        mid = 0.5 * (links[-1][0] + value)
        m = with_halving(mid, links, depth - 1)
        return with_halving(value, (links + [(mid, m)])[-chain_len:], depth - 1)

    out: list[Any] = [None] * total
    done = 0
    for sweep in (range(first, total), range(first - 1, -1, -1)):
        # the downward sweep starts from the members just above the start
        links: list[tuple[float, M]] = (
            [(float(v[j]), out[j]) for j in range(min(first + chain_len - 1, total - 1), first - 1, -1)
             if not isinstance(out[j], Failure)] if sweep.step < 0 else [])
        seen: tuple[float, Any] | None = (float(v[first]), out[first]) if sweep.step < 0 else None
        for j in sweep:
            value = float(v[j])
            if links and value == links[-1][0]:  # a repeated value: the same member
                out[j] = links[-1][1]
            elif seen is not None and isinstance(seen[1], Failure) and value == seen[0]:
                out[j] = seen[1]  # a repeated value that failed: the same failure
            else:
                try:
                    out[j] = with_halving(value, links, depth0)
                except ConvergenceError as err:
                    if throw:
                        raise
                    out[j] = Failure(value, err.status, f"at {value:.12g}: {err}")
                else:
                    links = (links + [(value, out[j])])[-chain_len:]
            seen = (value, out[j])
            done += 1
            if progress is not None:
                progress(done, total)
    result: list[Any] = [None] * total
    for k, i in enumerate(order):
        result[int(i)] = out[k]
    if not with_status:
        return result
    status = tuple(m.status if isinstance(m, Failure) else Status.SUCCESS for m in result)
    reasons = tuple(m.reason if isinstance(m, Failure) else "" for m in result)
    return FollowResult(tuple(result), status, reasons)
