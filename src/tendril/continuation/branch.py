"""The result of a continuation: a :class:`Branch` of points with a table of recorded quantities,
the :class:`~tendril._validate.Status` of each point and the :class:`SpecialPoint` s found on it.

Modelled on BifurcationKit.jl's ``ContResult`` (a table of the branch, per-point stability and
special points; Veltz 2020) with diffrax's convention for failures: a point that failed is recorded
with its Status and the reason in words, the good points before it are kept.  Members (the
caller's solution objects) are built on demand from a sequence or a function of the index.  Every
array a branch holds is a read-only copy, and the table is a read-only mapping.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tendril._validate import ParameterError, Status

__all__ = ["SpecialPoint", "Branch", "KINDS"]

Array = NDArray[np.float64]

#: the kinds of special points
KINDS: tuple[str, ...] = ("fold", "branch_point", "end")


def _frozen(a: Any, ndim: int | None = None, name: str = "array") -> Array:
    out = np.array(a, dtype=float)  # a copy
    if ndim is not None and out.ndim != ndim:
        raise ParameterError(f"{name} must be a {ndim}-D array, got shape {out.shape}")
    out.setflags(write=False)
    return out


def _json_float(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass(frozen=True, eq=False)
class SpecialPoint:
    """A fold, a branch point or the end of a branch.

    ``index`` is the point of the branch at or just before it, ``parameter`` and ``u`` the parameter
    and state there, ``test_value`` the test function there (folds: the parameter component of the
    unit tangent; branch points: the sign of the determinant of the bordered Jacobian times its
    reciprocal condition number; ends: the distance to the bound, NaN where the run stopped for another reason),
    ``located`` whether the location converged (False: only bracketed between two points), ``member``
    the caller's solution object there (if the problem builds members), ``tangent`` the unit tangent
    (du, dp) of the branch there (for :func:`~tendril.continuation.switch_branch`).
    """

    kind: str
    index: int
    parameter: float
    u: Array
    test_value: float
    located: bool
    member: Any = None
    tangent: Array | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError(f"kind = {self.kind!r} is not a known special point; choose one of {KINDS}")
        object.__setattr__(self, "index", int(self.index))
        object.__setattr__(self, "parameter", float(self.parameter))
        object.__setattr__(self, "u", _frozen(self.u, 1, "u"))
        object.__setattr__(self, "test_value", float(self.test_value))
        object.__setattr__(self, "located", bool(self.located))
        if self.tangent is not None:
            object.__setattr__(self, "tangent", _frozen(self.tangent, 1, "tangent"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe (non-finite numbers as None), without the member and the tangent."""
        return {"kind": self.kind, "index": self.index, "parameter": _json_float(self.parameter),
                "u": [_json_float(x) for x in self.u], "test_value": _json_float(self.test_value),
                "located": self.located}


class Branch:
    """Points along a solution branch in the parameter named ``parameter`` (immutable).

    ``table`` maps column names to read-only 1-D arrays, one entry per point: the parameter, "ds"
    (the arclength step that reached the point; 0 for natural continuation), "residual",
    "iterations" and every monitored quantity (NaN where a point failed).  ``status`` and
    ``reasons`` give per point the :class:`~tendril._validate.Status` and "" or the failure in
    words; ``special_points`` the folds, branch points and the end; ``stop`` why the run ended
    (``SUCCESS``: it reached its parameter range or p_end; ``MAX_STEPS``; or the failure).
    ``branch[i]`` is the member at point i, from ``members`` (a sequence, or a function index ->
    member, called once per index and cached), or else the state u_i (a row of ``states``); None at
    a failed point.  Branches compare by identity.
    """

    __slots__ = ("_parameter", "_table", "_status", "_reasons", "_special", "_source", "_stop", "_states",
                 "_cache")
    _parameter: str
    _table: Mapping[str, Array]
    _status: tuple[Status, ...]
    _reasons: tuple[str, ...]
    _special: tuple[SpecialPoint, ...]
    _source: tuple[Any, ...] | Callable[[int], Any] | None
    _stop: Status
    _states: Array | None
    _cache: dict[int, Any]

    def __init__(
        self,
        parameter: str,
        table: Mapping[str, Any],
        status: Sequence[Status],
        reasons: Sequence[str],
        special_points: Sequence[SpecialPoint] = (),
        members: Sequence[Any] | Callable[[int], Any] | None = None,
        *,
        stop: Status = Status.SUCCESS,
        states: Any = None,
    ) -> None:
        cols = {str(k): _frozen(v, 1, f"table[{k!r}]") for k, v in table.items()}
        for col in (parameter, "ds"):
            if col not in cols:
                raise ParameterError(f"the table of a branch needs a column {col!r}; it has {sorted(cols)}")
        m = len(cols[parameter])
        bad = [k for k, v in cols.items() if len(v) != m]
        if bad:
            raise ParameterError(f"table columns {bad} do not have {m} entries like {parameter!r}")
        st = tuple(status)
        rs = tuple(str(r) for r in reasons)
        if len(st) != m or len(rs) != m or not all(isinstance(s, Status) for s in st):
            raise ParameterError(f"status and reasons need one entry (a Status, a str) per point ({m})")
        if not isinstance(stop, Status):
            raise ParameterError(f"stop = {stop!r} is not a Status")
        sps = tuple(special_points)
        if not all(isinstance(s, SpecialPoint) for s in sps):
            raise ParameterError("special_points must be SpecialPoint objects")
        frozen_states: Array | None = None
        if states is not None:
            frozen_states = _frozen(states, 2, "states")
            if frozen_states.shape[0] != m:
                raise ParameterError(f"states has {frozen_states.shape[0]} rows for {m} points")
        source: tuple[Any, ...] | Callable[[int], Any] | None
        if members is None or callable(members):
            source = members
        else:
            source = tuple(members)
            if len(source) != m:
                raise ParameterError(f"members has {len(source)} entries for {m} points")
        set_ = object.__setattr__
        set_(self, "_parameter", str(parameter))
        set_(self, "_table", MappingProxyType(cols))
        set_(self, "_status", st)
        set_(self, "_reasons", rs)
        set_(self, "_special", sps)
        set_(self, "_source", source)
        set_(self, "_stop", stop)
        set_(self, "_states", frozen_states)
        set_(self, "_cache", {})

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"a Branch is immutable; cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"a Branch is immutable; cannot delete {name!r}")

    @property
    def parameter(self) -> str:
        """The name of the continued parameter."""
        return self._parameter

    @property
    def table(self) -> Mapping[str, Array]:
        """Column name -> read-only 1-D array, one entry per point."""
        return self._table

    @property
    def status(self) -> tuple[Status, ...]:
        return self._status

    @property
    def reasons(self) -> tuple[str, ...]:
        return self._reasons

    @property
    def special_points(self) -> tuple[SpecialPoint, ...]:
        return self._special

    @property
    def stop(self) -> Status:
        """Why the run ended (SUCCESS: it reached the end of its parameter range)."""
        return self._stop

    @property
    def states(self) -> Array | None:
        """The states u_i as rows of a read-only (points, n) array (None if not given)."""
        return self._states

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, i: int) -> Any:
        m = len(self)
        if isinstance(i, bool) or not isinstance(i, int | np.integer):
            raise TypeError(f"branch indices are integers, not {type(i).__name__}")
        k = int(i) + m if i < 0 else int(i)
        if not 0 <= k < m:
            raise IndexError(f"point {i} is not on the branch of {m} points")
        if k not in self._cache:
            self._cache[k] = self._member(k)
        return self._cache[k]

    def _member(self, k: int) -> Any:
        if self._source is None:
            return None if self._states is None or not self._status[k].ok else self._states[k]
        if callable(self._source):
            return self._source(k)
        return self._source[k]

    @property
    def members(self) -> tuple[Any, ...]:
        """Every member, in order (builds those not yet built)."""
        return tuple(self[k] for k in range(len(self)))

    @property
    def values(self) -> Array:
        """The parameter column."""
        return self.table[self.parameter]

    @property
    def ok(self) -> bool:
        """True when every point converged."""
        return all(s.ok for s in self.status)

    def points(self, kind: str) -> tuple[SpecialPoint, ...]:
        """The special points of one kind ("fold", "branch_point", "end")."""
        if kind not in KINDS:
            raise ParameterError(f"kind = {kind!r} is not a known special point; choose one of {KINDS}")
        return tuple(sp for sp in self.special_points if sp.kind == kind)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dict (``json.dumps(..., allow_nan=False)`` works): non-finite numbers become
        None, statuses their names; members and states are left out."""
        return {
            "parameter": self.parameter,
            "points": len(self),
            "ok": self.ok,
            "stop": self.stop.name,
            "table": {k: [_json_float(x) for x in v] for k, v in self.table.items()},
            "status": [s.name for s in self.status],
            "reasons": list(self.reasons),
            "special_points": [sp.to_dict() for sp in self.special_points],
        }

    def summary(self) -> list[tuple[str, str]]:
        """(label, value) rows of text for a command line."""
        v = self.values
        good = np.array([s.ok for s in self.status], dtype=bool)
        rows: list[tuple[str, str]] = [
            ("parameter", self.parameter),
            ("points", f"{len(self)} ({int(good.sum())} converged)"),
        ]
        if good.any():
            rows.append(("range", f"[{v[good].min():.10g}, {v[good].max():.10g}]"))
        rows.append(("stop", self.stop.name if self.stop.ok else f"{self.stop.name}: {self.stop.message}"))
        for k, (s, r) in enumerate(zip(self.status, self.reasons, strict=True)):
            if not s.ok:
                rows.append((f"point {k}", f"{s.name}: {r}" if r else s.name))
        for sp in self.special_points:
            where = f"{self.parameter} = {sp.parameter:.12g} after point {sp.index}"
            rows.append((sp.kind, where + ("" if sp.located else " (bracketed, not located)")))
        return rows

    def __repr__(self) -> str:
        sp = ", ".join(f"{s.kind} at {s.parameter:.6g}" for s in self.special_points)
        return (f"Branch(parameter={self.parameter!r}, points={len(self)}, ok={self.ok}, stop={self.stop.name}, "
                f"columns={list(self.table)}, special_points=[{sp}])")
