"""The family of perversions along a parameter (section 7, Figs. 21-22), by continuation.

:func:`perversion_family` computes members one after the other, each predicted from its
neighbours (:func:`tendril.perversion.continue_perversion`: extrapolated shooting labels, or
extrapolated orbits in the collocation region), starting in the middle of the range where a
perversion is found without a guess and sweeping to both ends.  The continued parameter is named,
not hard-wired: the loop takes a function value -> (Rod, Helix); only "tension" is offered now.

Memory: a member keeps its table row and how to recompute its orbit exactly (the shooting label,
or the collocation nodes), not the orbit; while the family is computed only the orbits the
continuation still predicts from are alive.  At n = 100000 (K = 1, Lambda = 1, Gamma = 0.75) the
process grew by ~0.3 GB, where every member's dense output (~130 kB) would need ~13 GB.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_path
from .._validate import ConvergenceError, ParameterError, Status, check_choice, check_real
from .._version import __version__
from ..continuation import Failure, follow
from ..helices.equilibria import Helix, asymptotic_helix, require_unstable_manifold, tension_of_kappa
from ..model.rod import Rod, check_rod
from ..numerics.shooting import make_chart
from .perversion import METHODS, Perversion, _unit, check_tol, continue_perversion
from .vocabulary import FAMILY_COLUMNS, TABLE_COLUMNS, json_safe

__all__ = ["Family", "perversion_family", "continue_family", "PARAMETERS", "TABLE_COLUMNS", "FAMILY_COLUMNS",
           "MAX_DENSE"]

PARAMETERS = ("tension", "Gamma", "Lambda")

#: Neighbours a member is predicted from (:func:`tendril.perversion.continue_perversion` uses up to
#: six for the shooting labels: along the default family that leaves most first shots within 1e-8).
_CHAIN = 6




class Family:
    """Perversions along a continued ``parameter`` with ``values``.

    ``table``: dict of NumPy arrays, one entry per :data:`FAMILY_COLUMNS` (``method`` is an array of
    strings), led by a column of the parameter's values when it is not the tension.  ``family[i]`` /
    ``family.members`` give the :class:`Perversion` objects; unless the family was computed with
    ``dense=True`` they are recomputed on demand, exactly: a shooting member from its label (one shot,
    deterministic), a collocation member from its stored nodes.  A member then costs a few hundred
    bytes (about 130 kB with ``dense=True``, which is therefore limited to :data:`MAX_DENSE` members).
    """

    def __init__(self, parameter: str, values: NDArray, members: Sequence[Perversion | _Member | Failure], *,
                 dense: bool, member_of: Callable[[float], tuple[Rod, Helix]] | None = None) -> None:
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
        self._member_of = member_of
        self._members: list[Perversion | _Member | Failure] = []
        for m in members:
            if isinstance(m, Perversion) and not dense:
                m = _Member.of(float("nan"), m, keep_row=False)
            if isinstance(m, _Member):
                m.row = None  # in the table now
            self._members.append(m)

    def __len__(self) -> int:
        return self.values.size

    def __getitem__(self, i: int) -> Perversion:
        m = self._members[i]
        if isinstance(m, Failure):
            raise ConvergenceError(f"member {i} of the family failed: {m.reason}", m.status)
        return m.rebuild(self._member_of) if isinstance(m, _Member) else m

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
                ("self-intersecting members", int(np.count_nonzero(tb["self_intersecting"][ok] == 1.0))),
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
                tmp.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False))
        return ext[1:]


class _Member:
    """What a non-dense family keeps of a member: how to recompute its orbit exactly, not the orbit.

    A shooting member keeps its label and integration tolerance (the shot from that label is
    deterministic and gives the same nodes), a collocation member its nodes (in units where K = 1);
    ``rod`` and ``helix`` are kept only where no ``member_of`` can give them again.  ``row`` is the
    member's table row until the :class:`Family` has its table."""

    __slots__ = ("value", "method", "label", "rtol", "tol", "iterations", "time_s", "error_estimate", "s", "Y",
                 "rod", "helix", "row")
    value: float
    method: str
    label: float | None
    rtol: float | None
    tol: float
    iterations: int
    time_s: float
    error_estimate: float
    s: NDArray | None
    Y: NDArray | None
    rod: Rod | None
    helix: Helix | None
    row: tuple[Any, ...] | None

    def __init__(self) -> None:
        self.row: tuple[Any, ...] | None = None

    @classmethod
    def of(cls, value: float, pv: Perversion, *, keep_row: bool = True, keep_spec: bool = True) -> _Member:
        m = cls()
        d = pv.diagnostics
        m.value, m.method, m.tol, m.iterations, m.time_s, m.error_estimate = (
            value, d.method, d.tol, d.iterations, d.time_s, d.error_estimate)
        shot = d.method == "shooting" and pv._shot_label is not None and pv._shot_rtol is not None
        m.label, m.rtol = (pv._shot_label, pv._shot_rtol) if shot else (None, None)
        m.s, m.Y = (None, None) if shot else (pv._s, pv._Y)
        m.rod, m.helix = (pv.rod, pv.helix) if keep_spec or not math.isfinite(value) else (None, None)
        m.row = tuple(pv.record().values()) if keep_row else None
        return m

    def rebuild(self, member_of: Callable[[float], tuple[Rod, Helix]] | None = None) -> Perversion:
        """The member's :class:`Perversion`, recomputed (see the class docstring)."""
        from ..numerics.shooting import fixed_point_subspaces, shoot

        if self.rod is not None and self.helix is not None:
            rod, helix = self.rod, self.helix
        elif member_of is not None:
            rod, helix = member_of(self.value)
        else:  # pragma: no cover - a _Member without its rod is made only with member_of
            raise ConvergenceError("the family member cannot be rebuilt: neither its rod nor member_of is known")
        urod, uh = _unit(rod, helix)
        sub = fixed_point_subspaces(urod, uh)
        if self.label is not None and self.rtol is not None:
            sh = shoot(urod, sub, make_chart(sub), self.label, rtol=self.rtol, derivative=False)
            if not sh.ok:  # pragma: no cover - the shot is deterministic
                raise ConvergenceError(f"the family member at {self.value:.12g} did not rebuild: {sh.reason}")
            s, Y = sh.s - sh.s[-1], sh.Y
        elif self.s is not None and self.Y is not None:
            s, Y = self.s, self.Y
        else:  # pragma: no cover
            raise ConvergenceError("the family member cannot be rebuilt: it has neither a label nor nodes")
        pv = Perversion(urod, uh, sub, s, Y, method=self.method, iterations=self.iterations, time_s=self.time_s,
                        tol=self.tol, error_estimate=self.error_estimate, label=self.label, rtol=self.rtol)
        return pv if urod is rod else pv._rescaled(rod, helix)


#: Largest family with ``dense=True`` (every member's dense output kept, ~130 kB each: ~650 MB).
MAX_DENSE = 5000


def perversion_family(rod: Rod, tensions: Sequence[float] | None = None, *, n: int | None = None,
                      parameter: str = "tension", values: Sequence[float] | None = None,
                      tension: float | None = None, method: str = "auto", tol: float = 1e-10,
                      dense: bool = False, progress: Callable[[int, int], None] | None = None,
                      throw: bool = True) -> Family:
    """The perversions of ``rod`` at the given ``tensions``, or at ``n`` (default 200, 2 <= n <= 100000)
    tensions whose asymptotic curvatures are evenly spaced from 0.02 K to 0.98 K.

    ``parameter`` names the continued parameter: "tension" (the default, as above), or "Gamma" /
    "Lambda", continued through the given ``values`` at the fixed ``tension`` (the other rod
    parameters from ``rod``; for "Gamma" every value must keep tension < K^2/Gamma and Gamma < 4/3).
    ``method``/``tol`` as in :func:`tendril.solve_perversion` (1e-13 <= tol <= 1e-4); ``dense`` keeps
    every member in memory (at most :data:`MAX_DENSE` members; otherwise members are recomputed on
    demand, see :class:`Family`); ``progress(done, total)`` is called after each member.
    ``throw=False`` records a member that cannot be computed (its Status and reason in
    ``family.status`` / ``family.reasons``, NaN in its table row) instead of raising
    :class:`ConvergenceError`.  Every member must be at a tension where X+ has an unstable manifold
    (:func:`tendril.helices.spectrum_ranges`; else :class:`ParameterError`).
    """
    check_rod(rod)
    check_choice("parameter", parameter, PARAMETERS)
    check_choice("method", method, METHODS)
    tol = check_tol(tol)
    if not isinstance(dense, (bool, np.bool_)):
        raise ParameterError(f"dense = {dense!r} is not a bool; valid: True or False")
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress = {progress!r} is not callable; give progress(done, total) or None")
    rod.require_perversion_regime("a perversion family")
    if parameter != "tension":
        return _family_in_rod_parameter(rod, parameter, values, tension, tensions, n, method, tol, bool(dense),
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
        grid = _values("tensions", tensions)
    _check_dense(bool(dense), grid.size)

    def member_of(T: float) -> tuple[Rod, Helix]:
        return rod, asymptotic_helix(rod, T)

    members = _continue(grid, member_of, method=method, tol=tol, progress=progress, throw=throw, compact=not dense)
    return Family(parameter, grid, members, dense=bool(dense), member_of=member_of)


def _values(name: str, values: Any) -> NDArray:
    """``values`` as a 1-D float array of 1 to 100000 finite numbers, else :class:`ParameterError`."""
    try:
        v = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {values!r} is not a sequence of numbers") from None
    if v.size < 1:
        raise ParameterError(f"{name} is empty; give at least one value")
    if v.size > 100_000:
        raise ParameterError(f"{name} has {v.size} values; valid: 1 to 100000 (as n)")
    if not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} = {v[~np.isfinite(v)][0]} is not finite; valid: finite numbers")
    return v


def _check_dense(dense: bool, n: int) -> None:
    if dense and n > MAX_DENSE:
        raise ParameterError(f"dense = True with {n} members would keep ~{n * 130e3 / 1e9:.2g} GB of dense output; "
                             f"valid: at most {MAX_DENSE} members with dense=True (dense=False recomputes members on "
                             "demand at a few hundred bytes each)")


def _family_in_rod_parameter(rod: Rod, parameter: str, values: Sequence[float] | None, tension: float | None,
                             tensions: Sequence[float] | None, n: int | None, method: str, tol: float,
                             dense: bool, progress: Callable[[int, int], None] | None, throw: bool) -> Family:
    """Continuation in Gamma or Lambda at fixed tension (see :func:`perversion_family`)."""
    if tensions is not None or n is not None:
        raise ParameterError(f"parameter = {parameter!r} takes values= and tension=, not tensions= or n=")
    if values is None or tension is None:
        raise ParameterError(f"parameter = {parameter!r} needs values= (the {parameter} values) and tension=")
    v = _values("values", values)
    _check_dense(dense, v.size)
    rods = {float(x): _with(rod, parameter, float(x)) for x in v}  # validates each value
    for r in rods.values():
        r.require_perversion_regime("a perversion family")

    def member_of(x: float) -> tuple[Rod, Helix]:
        r = rods[x] if x in rods else _with(rod, parameter, x)
        return r, asymptotic_helix(r, tension)

    members = _continue(v, member_of, method=method, tol=tol, progress=progress, throw=throw, compact=not dense)
    return Family(parameter, v, members, dense=dense, member_of=member_of)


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
    Returns the members in the order of ``values`` (every one in memory: for many members use
    :func:`perversion_family`, which keeps them compact).
    """
    if not callable(member_of):
        raise ParameterError(f"member_of = {member_of!r} is not callable; give member_of(value) -> (Rod, Helix)")
    check_choice("method", method, METHODS)
    tol = check_tol(tol)
    out = _continue(_values("values", values), member_of, method=method, tol=tol, progress=progress, throw=throw,
                    compact=False)
    return [m for m in out if not isinstance(m, _Member)]


def _continue(values: NDArray, member_of: Callable[[float], tuple[Rod, Helix]], *, method: str, tol: float,
              progress: Callable[[int, int], None] | None, throw: bool,
              compact: bool) -> list[Perversion | _Member | Failure]:
    """:func:`continue_family`; with ``compact`` the members are :class:`_Member` records (with their
    table rows), and only the Perversions the continuation still predicts from are kept: the last
    ``2 _CHAIN`` solved and the first ``_CHAIN`` (the downward sweep starts from those)."""
    v_in = np.asarray(values, dtype=float)
    v = [float(x) for x in np.sort(v_in, kind="stable")]
    specs = {x: member_of(x) for x in v}  # validates every value before any solve
    for rod, helix in specs.values():
        check_rod(rod)
        require_unstable_manifold(rod, helix, "a perversion family member")
    start = int(np.argmin([abs(specs[x][1].curvature - 0.3 * specs[x][0].K) for x in v]))
    live: dict[int, Perversion] = {}
    recent: list[int] = []
    pinned: list[int] = []

    def keep(m: _Member, pv: Perversion) -> None:
        live[id(m)] = pv
        if len(pinned) < _CHAIN:
            pinned.append(id(m))
            return
        recent.append(id(m))
        if len(recent) > 2 * _CHAIN:
            old = recent.pop(0)
            live.pop(old, None)

    def orbit(m: Perversion | _Member) -> Perversion:
        if isinstance(m, Perversion):
            return m
        pv = live.get(id(m))
        if pv is None:  # evicted: recompute it (exactly) and keep it for the next members
            pv = m.rebuild(member_of)
            keep(m, pv)
        return pv

    def solve(value: float, previous: list[tuple[float, Any]]) -> Perversion | _Member:
        rod, helix = specs[value] if value in specs else member_of(value)
        pv = continue_perversion(rod, helix, [(x, orbit(m)) for x, m in previous], parameter=value, method=method,
                                 tol=tol)
        if not compact:
            return pv
        m = _Member.of(value, pv, keep_spec=False)
        keep(m, pv)
        return m

    try:
        return follow(v_in, solve, start=start, chain=_CHAIN, max_halvings=6, throw=throw, progress=progress)
    finally:  # follow's recursive halving keeps ``solve`` in a reference cycle: free what it holds now
        live.clear()
        specs.clear()


def _table(members: Sequence[Perversion | _Member | Failure]) -> dict[str, NDArray]:
    rows = []
    for pv in members:
        if isinstance(pv, Failure):
            rows.append((*[math.nan] * (len(FAMILY_COLUMNS) - 1), "failed"))
            continue
        if isinstance(pv, _Member):
            if pv.row is None:  # pragma: no cover - members are made with their rows
                raise ConvergenceError("a family member has no table row")
            rows.append(pv.row)
            continue
        rows.append(tuple(pv.record().values()))
    cols: list[tuple[Any, ...]] = list(zip(*rows, strict=True)) if rows else [() for _ in FAMILY_COLUMNS]
    table = {c: np.array(col, dtype=float) for c, col in zip(FAMILY_COLUMNS[:-1], cols[:-1], strict=True)}
    table["method"] = np.array(cols[-1], dtype=str)
    return table
