"""Points as the continuation methods record them, and their assembly into a :class:`Branch`
(shared by :mod:`.palc` and :mod:`.natural`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tendril._validate import ConvergenceError, ParameterError, Status

from .branch import Branch, SpecialPoint
from .problem import RESERVED_COLUMNS, ContinuationProblem

Array = NDArray[np.float64]


@dataclass
class Row:
    """One point: the state, the parameter, how it was reached and, for PALC, the unit tangent and
    the fold and branch-point test functions there."""

    u: Array
    p: float
    ds: float
    residual: float
    iterations: int
    status: Status = Status.SUCCESS
    reason: str = ""
    tangent: Array | None = None
    fold_test: float = math.nan
    bp_test: float = math.nan


def as_state(u0: Any) -> Array:
    u = np.array(u0, dtype=float).reshape(-1)
    if u.size == 0 or not np.all(np.isfinite(u)):
        raise ParameterError(f"u0 must be a non-empty array of finite numbers (got {np.shape(u0)} values "
                             f"{'with non-finite entries' if u.size else ''})".rstrip())
    return u


def check_direction(direction: Any) -> int:
    if isinstance(direction, bool) or direction not in (1, -1):
        raise ParameterError(f"direction = {direction!r} must be +1 or -1")
    return int(direction)


def failure_text(problem: ContinuationProblem, status: Status, p: float, residual: float, iterations: int,
                 step: float, lead: str = "") -> str:
    """The reason of a failed point, with its numbers, and what to try."""
    return (f"{lead}{status.name} at {problem.parameter} = {p:.12g} (residual {residual:.3g} after "
            f"{iterations} Newton iterations, step {step:.3g}): {status.message}")


def raise_if(throw: bool, row: Row) -> None:
    if throw and not row.status.ok:
        raise ConvergenceError(row.reason, status=row.status)


def member_at(problem: ContinuationProblem, u: Array, p: float) -> Any:
    return None if problem.member is None else problem.member(u.copy(), float(p))


def assemble(problem: ContinuationProblem, rows: Sequence[Row], specials: Sequence[SpecialPoint], stop: Status,
             *, tests: bool) -> Branch:
    """The Branch of ``rows``: the table (with the monitored quantities of the good points, NaN
    elsewhere), the statuses, the states and, if the problem builds them, lazy members."""
    rows = tuple(rows)
    m = len(rows)
    table: dict[str, Any] = {
        problem.parameter: [r.p for r in rows],
        "ds": [r.ds for r in rows],
        "residual": [r.residual for r in rows],
        "iterations": [float(r.iterations) for r in rows],
    }
    if tests:
        table["fold_test"] = [r.fold_test for r in rows]
        table["bp_test"] = [r.bp_test for r in rows]
    if problem.monitor is not None:
        cols: dict[str, list[float]] = {}
        for k, r in enumerate(rows):
            if not r.status.ok:
                continue
            for name, value in dict(problem.monitor(r.u.copy(), r.p)).items():
                name = str(name)
                if name == problem.parameter or name in RESERVED_COLUMNS:
                    raise ParameterError(f"monitor quantity {name!r} has the name of a table column; rename it "
                                         f"(reserved: {problem.parameter}, {', '.join(RESERVED_COLUMNS)})")
                cols.setdefault(name, [math.nan] * m)[k] = float(value)
        table.update(cols)
    n = rows[0].u.size if rows else 0
    states = np.array([r.u for r in rows], dtype=float).reshape(m, n)
    members = None
    if problem.member is not None:
        build = problem.member

        def members(k: int) -> Any:
            r = rows[k]
            return build(r.u.copy(), r.p) if r.status.ok else None

    return Branch(problem.parameter, table, [r.status for r in rows], [r.reason for r in rows], specials,
                  members, stop=stop, states=states)
