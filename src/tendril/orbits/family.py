"""The family of perversions along a parameter (section 7, Figs. 21-22), by continuation.

:func:`perversion_family` computes members one after the other, each predicted from its
neighbours (:func:`tendril.perversion.continue_perversion`: extrapolated shooting labels, or
extrapolated orbits in the collocation region), starting in the middle of the range where a
perversion is found without a guess and sweeping to both ends.  The continued parameter is named,
not hard-wired: the loop takes a function value -> (Rod, Helix); only "tension" is offered now.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_path
from .._validate import ConvergenceError, ParameterError, Status, check_choice, check_real
from .._version import __version__
from ..continuation import Failure, follow
from ..helices.equilibria import Helix, asymptotic_helix, tension_of_kappa
from ..model.rod import Rod, check_rod
from .perversion import METHODS, Perversion, continue_perversion
from .vocabulary import TABLE_COLUMNS, json_safe

__all__ = ["Family", "perversion_family", "continue_family", "PARAMETERS", "TABLE_COLUMNS"]

PARAMETERS = ("tension", "Gamma", "Lambda")

#: Neighbours a member is predicted from (:func:`tendril.perversion.continue_perversion` uses up to
#: six for the shooting labels: along the default family that leaves most first shots within 1e-8).
_CHAIN = 6




class Family:
    """Perversions along a continued ``parameter`` with ``values``.

    ``table``: dict of NumPy arrays, one entry per :data:`TABLE_COLUMNS` (``method`` is an array of
    strings), led by a column of the parameter's values when it is not the tension.  ``family[i]`` / ``family.members`` give the :class:`Perversion` objects; unless the
    family was computed with ``dense=True`` they are rebuilt on demand from the stored half-orbit
    nodes (a few hundred floats per member).
    """

    def __init__(self, parameter: str, values: NDArray, members: Sequence[Perversion | Failure], *,
                 dense: bool) -> None:
        self.parameter = parameter
        self.values = np.asarray(values, dtype=float)
        self.table = _table(members)
        if parameter != "tension":
            self.table = {parameter: self.values.copy(), **self.table}
        for col in self.table.values():
            col.setflags(write=False)
        self.values.setflags(write=False)
        #: per member: its :class:`tendril.Status` and, for a failure, the reason (``throw=False``)
        self.status = tuple(m.status if isinstance(m, Failure) else Status.SUCCESS for m in members)
        self.reasons = tuple(m.reason if isinstance(m, Failure) else "" for m in members)
        self.dense = dense
        self._members: list[Perversion | _Compact | Failure] = [
            m if dense or isinstance(m, Failure) else _Compact(m) for m in members]

    def __len__(self) -> int:
        return self.values.size

    def __getitem__(self, i: int) -> Perversion:
        m = self._members[i]
        if isinstance(m, Failure):
            raise ConvergenceError(f"member {i} of the family failed: {m.reason}", m.status)
        return m.rebuild() if isinstance(m, _Compact) else m

    @property
    def ok(self) -> bool:
        """Whether every member converged."""
        return all(s.ok for s in self.status)

    @property
    def members(self) -> list[Perversion]:
        return [self[i] for i in range(len(self))]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: parameter, tendril version, the table as lists (null for a failed member), and
        each member's status and reason."""
        return {"parameter": self.parameter, "tendril_version": __version__,
                "table": json_safe(self.table), "status": [s.name for s in self.status],
                "reasons": list(self.reasons)}

    def summary(self) -> list[tuple[str, Any]]:
        """The rows the CLI prints: ranges of the table's quantities and the worst diagnostics."""
        tb, ok = self.table, np.array([s.ok for s in self.status])

        def span(k: str) -> list[float]:
            return [float(tb[k][ok].min()), float(tb[k][ok].max())] if ok.any() else []

        def worst(k: str) -> float:
            return float(tb[k][ok].max()) if ok.any() else math.nan

        return [("members", len(self)), ("parameter", self.parameter), ("failed", int(np.count_nonzero(~ok))),
                ("kappa range", span("kappa")), ("width range", span("width")),
                ("length excess range", span("length_excess")), ("max kappa3", worst("max_kappa3")),
                ("methods", {m: int(np.sum(tb["method"] == m)) for m in sorted(set(tb["method"].tolist()))}),
                ("max first-integral drift", worst("drift")), ("max end distance", worst("end_distance")),
                ("max connection residual", worst("connection_residual"))]

    def to_csv_text(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf)
        cols = list(self.table)
        w.writerow(cols)
        for i in range(len(self)):
            w.writerow([self.table[c][i] if c == "method" else repr(float(self.table[c][i])) for c in cols])
        return buf.getvalue()

    def save(self, path: str | os.PathLike) -> str:
        """Write the table atomically as CSV (``.csv``) or JSON (``.json``); returns the format."""
        ext = os.path.splitext(os.fspath(path))[1].lower()
        if ext not in (".csv", ".json"):
            raise ParameterError(f"output file {os.fspath(path)!r} has extension {ext!r}; valid: '.csv', '.json'")
        with atomic_path(path) as tmp:
            if ext == ".csv":
                tmp.write_text(self.to_csv_text())
            else:
                tmp.write_text(json.dumps(self.to_dict(), indent=1))
        return ext[1:]


class _Compact:
    """What is kept of a member when the family is not dense: enough to rebuild it exactly."""

    def __init__(self, pv: Perversion) -> None:
        self.rod, self.helix = pv.rod, pv.helix
        self.s, self.Y = pv._s, pv._Y
        self.diag = pv.diagnostics

    def rebuild(self) -> Perversion:
        from ..numerics.shooting import fixed_point_subspaces

        d = asdict(self.diag)
        return Perversion(self.rod, self.helix, fixed_point_subspaces(self.rod, self.helix), self.s, self.Y,
                          method=d["method"], iterations=d["iterations"],
                          time_s=d["time_s"], tol=d["tol"], error_estimate=d["error_estimate"])


def perversion_family(rod: Rod, tensions: Sequence[float] | None = None, *, n: int | None = None,
                      parameter: str = "tension", values: Sequence[float] | None = None,
                      tension: float | None = None, method: str = "auto", tol: float = 1e-10,
                      dense: bool = False, progress: Callable[[int, int], None] | None = None,
                      throw: bool = True) -> Family:
    """The perversions of ``rod`` at the given ``tensions``, or at ``n`` (default 200) tensions whose
    asymptotic curvatures are evenly spaced from 0.02 K to 0.98 K.

    ``parameter`` names the continued parameter: "tension" (the default, as above), or "Gamma" /
    "Lambda", continued through the given ``values`` at the fixed ``tension`` (the other rod
    parameters from ``rod``; for "Gamma" every value must keep tension < K^2/Gamma and Gamma < 4/3).
    ``method``/``tol`` as in :func:`tendril.solve_perversion`; ``dense`` keeps every member in memory
    (otherwise members are rebuilt on demand from their nodes); ``progress(done, total)`` is called
    after each member.  ``throw=False`` records a member that cannot be computed (its Status and
    reason in ``family.status`` / ``family.reasons``, NaN in its table row) instead of raising
    :class:`ConvergenceError`.
    """
    check_rod(rod)
    check_choice("parameter", parameter, PARAMETERS)
    check_choice("method", method, METHODS)
    rod.require_perversion_regime("a perversion family")
    if parameter != "tension":
        return _family_in_rod_parameter(rod, parameter, values, tension, tensions, n, method, tol, dense,
                                        progress, throw)
    if values is not None or tension is not None:
        raise ParameterError("values= and tension= go with parameter='Gamma' or 'Lambda'; "
                             "for the tension family give tensions= or n=")
    if tensions is not None and n is not None:
        raise ParameterError("give either tensions or n, not both")
    grid: NDArray
    if tensions is None:
        if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer))):
            raise ParameterError(f"n = {n!r} is not an integer; valid range: 2 <= n <= 100000")
        n = 200 if n is None else int(check_real("n", n, lo=2, hi=100_000, lo_closed=True, hi_closed=True))
        kappas = np.linspace(0.02 * rod.K, 0.98 * rod.K, n)
        grid = np.array([tension_of_kappa(rod, k) for k in kappas])
    else:
        grid = np.asarray(tensions, dtype=float).ravel()
        if grid.size < 1:
            raise ParameterError("tensions is empty; give at least one tension in (0, K^2/Gamma)")
    members = continue_family(grid, lambda T: (rod, asymptotic_helix(rod, T)), method=method, tol=tol,
                              progress=progress, throw=throw)
    return Family(parameter, grid, members, dense=dense)


def _family_in_rod_parameter(rod: Rod, parameter: str, values: Sequence[float] | None, tension: float | None,
                             tensions: Sequence[float] | None, n: int | None, method: str, tol: float,
                             dense: bool, progress: Callable[[int, int], None] | None, throw: bool) -> Family:
    """Continuation in Gamma or Lambda at fixed tension (see :func:`perversion_family`)."""
    if tensions is not None or n is not None:
        raise ParameterError(f"parameter = {parameter!r} takes values= and tension=, not tensions= or n=")
    if values is None or tension is None:
        raise ParameterError(f"parameter = {parameter!r} needs values= (the {parameter} values) and tension=")
    v = np.asarray(values, dtype=float).ravel()
    if v.size < 1:
        raise ParameterError("values is empty; give at least one value of the continued parameter")
    rods = {float(x): _with(rod, parameter, float(x)) for x in v}  # validates each value
    for r in rods.values():
        r.require_perversion_regime("a perversion family")

    def member_of(x: float) -> tuple[Rod, Helix]:
        r = rods[x] if x in rods else _with(rod, parameter, x)
        return r, asymptotic_helix(r, tension)

    members = continue_family(v, member_of, method=method, tol=tol, progress=progress, throw=throw)
    return Family(parameter, v, members, dense=dense)


def _with(rod: Rod, parameter: str, value: float) -> Rod:
    """``rod`` with ``parameter`` ("Gamma" or "Lambda") set to ``value`` (validated by Rod)."""
    return replace(rod, Gamma=value) if parameter == "Gamma" else replace(rod, Lambda=value)


def continue_family(values: NDArray, member_of: Callable[[float], tuple[Rod, Helix]], *, method: str = "auto",
                    tol: float = 1e-10, progress: Callable[[int, int], None] | None = None,
                    throw: bool = True) -> list[Perversion | Failure]:
    """Continuation along ``values`` of a parameter (:func:`tendril.continuation.follow`);
    ``member_of(value)`` gives the (Rod, Helix) of the member at that value (for "tension": the
    fixed rod and the asymptotic helix at T).

    The sorted values are visited starting from the member whose asymptotic curvature is nearest
    0.3 K (found without a guess) and sweeping up, then down; each member is predicted from up to
    ``_CHAIN`` (six) neighbours (:func:`tendril.orbits.perversion.continue_perversion`).  A member
    that fails is approached through halved parameter steps; with ``throw=False`` one that still
    fails is a :class:`tendril.continuation.Failure` (value, Status, reason) in the result.
    Returns the members in the order of ``values``.
    """
    v_in = np.asarray(values, dtype=float)
    v = [float(x) for x in np.sort(v_in, kind="stable")]
    specs = {x: member_of(x) for x in v}  # validates every value before any solve
    start = int(np.argmin([abs(specs[x][1].curvature - 0.3 * specs[x][0].K) for x in v]))

    def solve(value: float, previous: list[tuple[float, Perversion]]) -> Perversion:
        rod, helix = specs[value] if value in specs else member_of(value)
        return continue_perversion(rod, helix, previous, parameter=value, method=method, tol=tol)

    return follow(v_in, solve, start=start, chain=_CHAIN, max_halvings=6, throw=throw, progress=progress)


def _table(members: Sequence[Perversion | Failure]) -> dict[str, NDArray]:
    rows = []
    for pv in members:
        if isinstance(pv, Failure):
            rows.append((*[math.nan] * (len(TABLE_COLUMNS) - 1), "failed"))
            continue
        rows.append(tuple(pv.record().values()))
    cols: list[tuple[Any, ...]] = list(zip(*rows, strict=True)) if rows else [() for _ in TABLE_COLUMNS]
    table = {c: np.array(col, dtype=float) for c, col in zip(TABLE_COLUMNS[:-1], cols[:-1], strict=True)}
    table["method"] = np.array(cols[-1], dtype=str)
    return table
