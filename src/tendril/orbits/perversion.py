"""The perversion: the heteroclinic orbit X+ -> X- of (26)-(31) joining the two asymptotic helices
of opposite handedness (sections 3.2 and 7; ERRATA 9, 31, 32).

:func:`solve_perversion` computes the half orbit from X+ to the symmetry point s = 0, where
F = (0, 0, +T) (ERRATA 31: the crossing with F3 = -T is a different connection and is rejected);
the other half follows from the reversibility R1 (32): X(s) = R1 X(-s).

Methods (``method=``):

* ``"shooting"``: reversible shooting from the 2-D unstable manifold of X+ to Fix(R1)
  (:mod:`tendril.shooting`): fast, but above T* the unstable rates are real and the label of the
  orbit is resolved only to about 3e-14 (delta/epsilon)^(rho2/rho1 - 1), which exceeds the
  tolerance as T -> K^2/Gamma (NUMERICS.md).  It then raises :class:`ConvergenceError` at once.
* ``"collocation"``: Gauss collocation of the half-orbit boundary value problem with projection
  and level-set conditions (:mod:`tendril.collocation`); no conditioning limit, but it needs an
  initial orbit, taken from shooting where shooting works and otherwise by continuation from there.
* ``"auto"`` (default): shooting where its resolution bound is below tol/100 (everywhere below T*
  and a little above it), collocation elsewhere; if the first choice fails the other is tried, so
  ``auto`` fails only where both do.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, check_choice, check_real
from ..continuation import Failure
from ..helices.equilibria import Helix, T_star, asymptotic_helix, kappa_of_tension
from ..model.kirchhoff import R1
from ..model.rod import Rod, check_rod
from ..model.solution import arclength
from ..numerics import shooting as _shooting
from ..numerics.collocation import collocate_half_orbit, mesh_step
from ..numerics.dense import HalfOrbit
from ..numerics.shooting import (
    SCRATCH_SCANS,
    Chart,
    Shot,
    Subspaces,
    amplification,
    fixed_point_subspaces,
    level_set_deviation,
    make_chart,
    shoot_from_scratch,
    solve_label,
)
from .base import RodOrbit
from .vocabulary import TABLE_COLUMNS, json_safe, labelled

__all__ = ["Perversion", "PerversionDiagnostics", "solve_perversion", "continue_perversion", "METHODS",
           "WIDTH_FRACTION"]

METHODS = ("auto", "shooting", "collocation")

#: The width counts the arclength where |X(s) - X+-| exceeds this fraction of |X+ - X-|.
WIDTH_FRACTION = 0.01


@immutable
@dataclass(frozen=True)
class PerversionDiagnostics:
    """How the orbit was computed and how good it is.

    ``first_integral_drift``: max over the computed nodes of |I(X) - I(X+)| for (23)-(25);
    ``end_distance``: |X(-s_core) - X+| (= |X(s_core) - X-|), where the linear tails take over;
    ``connection_residual``: max(|F1|, |F2|, |kappa3|, |F3 - T|) at the symmetry point (Fix(R1));
    ``method``, Newton ``iterations`` (shots, or collocation iterations), ``time_s``, ``tol``;
    ``error_estimate``: the collocation discretisation error from a half-resolution solution (NaN
    for shooting, whose integration error shows in the drift).
    """

    first_integral_drift: float
    end_distance: float
    connection_residual: float
    method: str
    iterations: int
    time_s: float
    tol: float
    error_estimate: float


class Perversion(RodOrbit):
    """A perversion at tension T: the heteroclinic orbit X+ -> X-, s = 0 at its symmetry point.

    Built by :func:`solve_perversion` from the half orbit on [-s_core, 0] (nodes ``s`` and
    deviations ``Y`` = X - X+), evaluated by Hermite interpolation of degree 9 (X and four
    derivatives from the ODE at the nodes) in between, by R1 for s > 0, and beyond |s| = s_core by
    the linear flow on the unstable subspace of X+ (stable subspace of X-) fitted to the core end.
    """

    def __init__(self, rod: Rod, helix: Helix, sub: Subspaces, s: NDArray, Y: NDArray, *, method: str,
                 iterations: int, time_s: float, tol: float, error_estimate: float = math.nan,
                 label: float | None = None) -> None:
        self.rod = rod
        self._shot_label = label
        self.helix = helix
        self._sub = sub
        self._half = HalfOrbit(rod, sub, s, Y)
        self._s, self._Y = self._half.core.s, self._half.core.Y
        X0 = helix.state + self._Y[-1]
        T = helix.tension
        drift = float(np.max(np.abs(level_set_deviation(rod, helix.state, self._Y))))
        self.diagnostics = PerversionDiagnostics(
            first_integral_drift=drift, end_distance=float(np.linalg.norm(self._Y[0])),
            connection_residual=float(max(abs(X0[0]), abs(X0[1]), abs(X0[5]), abs(X0[2] - T))),
            method=method, iterations=int(iterations), time_s=float(time_s), tol=float(tol),
            error_estimate=float(error_estimate))

    # -- basic data -------------------------------------------------------------------------

    @property
    def s_core(self) -> float:
        """Half-length of the computed core [-s_core, s_core]; beyond it the tails are linear."""
        return -float(self._s[0])

    @property
    def symmetry_point(self) -> NDArray:
        """X(0) = (0, 0, T, kappa1(0), kappa2(0), 0), on Fix(R1) (ERRATA 31)."""
        return self.helix.state + self._Y[-1]

    @property
    def nodes(self) -> tuple[NDArray, NDArray]:
        """(s, X) at the computed nodes of the half orbit s in [-s_core, 0]."""
        return self._s, self.helix.state + self._Y

    @functools.cached_property
    def _label(self) -> float:
        """Label of this orbit in its own unstable-manifold chart (:class:`tendril.shooting.Chart`)."""
        return make_chart(self._sub).locate(self._Y[0]) if self._shot_label is None else self._shot_label

    # -- evaluation -------------------------------------------------------------------------

    def evaluate(self, s: ArrayLike) -> NDArray:
        """State (F1, F2, F3, kappa1, kappa2, kappa3) at arclength ``s``: (6,) for a scalar, else
        s.shape + (6,).  Any |s|: beyond the core the tails follow the linearisation at X+-."""
        s = arclength(s)
        x = s.ravel()
        out = np.empty((x.size, 6))
        left = x <= 0.0
        out[left] = self.helix.state + self.deviation(x[left])
        out[~left] = R1(self.helix.state + self.deviation(-x[~left]))
        return out[0] if s.ndim == 0 else out.reshape(s.shape + (6,))

    def deviation(self, u: ArrayLike) -> NDArray:
        """X(u) - X+ for u <= 0, shape (n, 6), with full relative precision in the tail."""
        return self._half(u)

    # -- summary quantities -----------------------------------------------------------------

    @functools.cached_property
    def _summary(self) -> tuple[float, float, NDArray, NDArray]:
        """(u_cross, top, exact, gauss) of :func:`tendril._kernels.hermite_summary` for the core
        polynomials (width threshold WIDTH_FRACTION |X+ - X-|; :meth:`tendril.numerics.dense.Dense.summary`)."""
        thr = WIDTH_FRACTION * float(np.linalg.norm(self.helix.state - self.helix.state_minus))
        return self._half.core.summary(thr)

    @property
    def width(self) -> float:
        """Arclength over which |X(s) - X+-| > WIDTH_FRACTION |X+ - X-| (X+ for s < 0, X- for
        s > 0): the "1 % state-distance measure" of NUMERICS.md; twice the outermost such s (the
        crossing bracketed on the nodes and interval midpoints, then located on the interpolant)."""
        return -2.0 * float(self._summary[0])

    @property
    def max_twist_density(self) -> float:
        """Largest kappa3 along the orbit: the overshoot of the twist density beyond tau."""
        return float(self.helix.state[5] + self._summary[1])

    @functools.cached_property
    def _half_integrals(self) -> tuple[NDArray, NDArray]:
        """(int_{-inf}^0 (X - X+) ds, int_0^inf (X - X-) ds): the left half by exact integration of
        the interpolating polynomials, the right half, X(s) = R1 X(-s), by Gauss quadrature of them
        (5 points per interval, exact for them), each plus the exact integral of its linear tail."""
        _, _, exact, gauss = self._summary
        tail = self._half.tail_integral()
        shift = self.s_core * (R1(self.helix.state) - self.helix.state_minus)  # 0: R1 X+ = X-
        return exact + tail, R1(gauss + tail) + shift

    @property
    def total_twist(self) -> float:
        """Integral of kappa3 over the whole line, net of the helices' +-tau (over any symmetric
        interval beyond the core the helix parts cancel): 0 by the R1 symmetry; computed, not assumed,
        as the sum of both half-line quadratures."""
        left, right = self._half_integrals
        return float(left[5] + right[5])

    @property
    def length_excess(self) -> float:
        """Axial length of the perverted rod minus that of a plain helix of the same arclength:
        the integral of d3.e3 - tau/lambda = (F3 - F3(X+-))/T over the whole line (e3 = F/|F|,
        so d3.e3 = F3/T; F3 = T tau/lambda on the helices, eq. (51))."""
        left, right = self._half_integrals
        return float((left[2] + right[2]) / self.tension)

    # -- output ----------------------------------------------------------------------------

    def sections(self) -> dict[str, dict[str, Any]]:
        """Parameters, asymptotic helix, summary and diagnostics in the keys of
        :mod:`tendril.orbits.vocabulary` (every key that is a family-table column has its name)."""
        h, X0, d = self.helix, self.symmetry_point, self.diagnostics
        return {
            "parameters": {"K": self.rod.K, "Lambda": self.rod.Lambda, "Gamma": self.rod.Gamma, "T": h.tension,
                           "mu": h.mu},
            "helix": {"kappa": h.curvature, "tau": h.torsion, "gamma": h.gamma, "radius": h.radius,
                      "pitch": h.pitch, "spectrum": h.spectrum, "rates": list(h.rates)},
            "summary": {"symmetry_point": X0.tolist(), "kappa1_0": float(X0[3]), "kappa2_0": float(X0[4]),
                        "curvature_0": float(math.hypot(X0[3], X0[4])), "width": self.width,
                        "total_twist": self.total_twist, "length_excess": self.length_excess,
                        "max_kappa3": self.max_twist_density, "s_core": self.s_core},
            "diagnostics": {"method": d.method, "iterations": d.iterations, "time_s": d.time_s, "tol": d.tol,
                            "drift": d.first_integral_drift, "end_distance": d.end_distance,
                            "connection_residual": d.connection_residual, "error_estimate": d.error_estimate},
        }

    def record(self) -> dict[str, Any]:
        """The flat row of this perversion in the family table (:data:`TABLE_COLUMNS`)."""
        flat = {k: v for sec in self.sections().values() for k, v in sec.items()}
        return {k: flat[k] for k in TABLE_COLUMNS}

    def to_dict(self) -> dict[str, Any]:
        """:meth:`sections` as JSON values: a NaN is null, with its reason under "null_reasons"."""
        doc = json_safe(self.sections())
        if not math.isfinite(self.diagnostics.error_estimate):
            doc["null_reasons"] = {"error_estimate": "not computed by shooting (its integration error shows in "
                                                     "the first-integral drift)"}
        return doc

    def summary(self) -> list[tuple[str, Any]]:
        """The rows the CLI prints: (label, value) for every key of :meth:`sections` but X(0)."""
        rows = labelled(self.sections(), skip=("symmetry_point",))
        return [(k, "n/a (shooting)" if k == "error estimate" and not math.isfinite(v) else v) for k, v in rows]

    def __repr__(self) -> str:
        d = self.diagnostics
        return (f"Perversion(T={self.tension:.10g}, kappa={self.helix.curvature:.10g}, width={self.width:.6g}, "
                f"method={d.method!r}, drift={d.first_integral_drift:.2g})")


# --------------------------------------------------------------------------------------------
# solving


@overload
def solve_perversion(rod: Rod, tension: float | None = ..., *, mu: float | None = ..., kappa: float | None = ...,
                     method: str = ..., tol: float = ..., throw: Literal[True] = ...) -> Perversion: ...


@overload
def solve_perversion(rod: Rod, tension: float | None = ..., *, mu: float | None = ..., kappa: float | None = ...,
                     method: str = ..., tol: float = ..., throw: Literal[False]) -> Perversion | Failure: ...


def solve_perversion(rod: Rod, tension: float | None = None, *, mu: float | None = None,
                     kappa: float | None = None, method: str = "auto", tol: float = 1e-10,
                     throw: bool = True) -> Perversion | Failure:
    """The perversion of ``rod`` at tension T (0 < T < K^2/Gamma), or given ``mu`` or the asymptotic
    curvature ``kappa`` (as :func:`tendril.asymptotic_helix`).

    ``method``: "auto" (default), "shooting" or "collocation" (see the module docstring).
    ``tol``: target accuracy of the orbit (absolute, in the scaled state), 1e-13 <= tol <= 1e-4.

    Raises :class:`ParameterError` for T outside (0, K^2/Gamma), Gamma >= 4/3 or tau0 != 0, and
    :class:`ConvergenceError` (with the numbers and its :class:`tendril.Status`) when the tolerance
    cannot be met; with ``throw=False`` that failure is returned instead, as a
    :class:`tendril.continuation.Failure` (the tension, the Status and the reason).
    """
    check_rod(rod)
    method = check_choice("method", method, METHODS)
    tol = check_real("tol", tol, lo=1e-13, hi=1e-4, lo_closed=True, hi_closed=True)
    helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
    try:
        return continue_perversion(rod, helix, [], method=method, tol=tol)
    except ConvergenceError as e:
        if throw:
            raise
        return Failure(helix.tension, e.status, str(e))


def continue_perversion(rod: Rod, helix: Helix, previous: Sequence[tuple[float, Perversion]], *,
                        parameter: float | None = None, method: str = "auto", tol: float = 1e-10) -> Perversion:
    """The perversion at ``helix`` predicted from ``previous`` = [(parameter value, Perversion), ...]
    (neighbouring solutions along a continuation, most recent last; empty: from scratch).

    ``parameter`` is this member's value of the continued parameter (the predictor extrapolates in
    it); the default is the asymptotic curvature."""
    t0 = time.perf_counter()
    p = helix.curvature if parameter is None else parameter
    sub = fixed_point_subspaces(rod, helix)
    order: tuple[str, ...]
    if method == "auto":
        order = ("shooting", "collocation") if _shooting_resolves(helix, tol) else ("collocation", "shooting")
    else:
        order = (method,)
    errors = []
    for m in order:
        try:
            solver = _by_shooting if m == "shooting" else _by_collocation
            return _certified(solver(rod, helix, sub, list(previous), p, tol, t0))
        except ConvergenceError as e:
            errors.append(f"{m}: {e}")
    raise ConvergenceError(f"no perversion at T = {helix.tension:.12g} (kappa = {helix.curvature:.6g}): "
                           + " | ".join(errors))


def _certified(pv: Perversion) -> Perversion:
    """``pv`` if its diagnostics meet its tolerance, else :class:`ConvergenceError` with the numbers."""
    d = pv.diagnostics
    bad = {name: value for name, value, limit in (
        ("first-integral drift", d.first_integral_drift, d.tol),
        ("connection residual", d.connection_residual, d.tol),
        ("end distance", d.end_distance, 10 * _shooting.START_DISTANCE),
        ("error estimate", d.error_estimate if math.isfinite(d.error_estimate) else 0.0, d.tol),
    ) if not value <= limit}
    if bad:
        raise ConvergenceError(f"{d.method}: the orbit misses tol = {d.tol:.3g}: "
                               + ", ".join(f"{k} = {v:.3g}" for k, v in bad.items()))
    return pv


def _label_resolution(helix: Helix) -> float:
    """How well F2 at the crossing is resolved by the shooting label above T*: ~3e-14 times the
    amplification (:func:`tendril.shooting.amplification`); below T* there is no such limit."""
    return 3e-14 * amplification(helix) if helix.spectrum == "real" else 0.0


def _shooting_resolves(helix: Helix, tol: float) -> bool:
    return _label_resolution(helix) <= 0.01 * tol


def _rtol(tol: float) -> float:
    return min(1e-8, max(2e-14, 1e-2 * tol))


def _slow_rate(helix: Helix) -> float:
    """Real part of the slowest unstable eigenvalue at X+ (sigma or rho1): the tail decay rate."""
    return helix.rates[0]


def _by_shooting(rod: Rod, helix: Helix, sub: Subspaces, previous: list[tuple[float, Perversion]], p: float,
                 tol: float, t0: float, *, anchored: bool = False) -> Perversion:
    """Shooting from the predicted label (or from scratch; failing that, by continuation from the
    anchor unless this is the anchor, ``anchored``)."""
    if _label_resolution(helix) > 0.1 * tol:
        raise ConvergenceError(
            f"shooting cannot meet tol = {tol:.3g} here: the unstable rates are real with ratio "
            f"{helix.rates[1] / helix.rates[0]:.4g}, so F2 is resolved only to ~3e-14 x {amplification(helix):.3g} "
            f"= {_label_resolution(helix):.3g}; use method='collocation' (or 'auto')")
    rtol = _rtol(tol)
    chart = make_chart(sub)
    shot = None
    if previous:
        label = _predict_label(previous, p)
        try:
            shot, it = solve_label(rod, sub, chart, label, rtol=rtol, tol=tol)
        except ConvergenceError:
            # the predictor missed the narrow window beside a jump: search around it
            shot, it = shoot_from_scratch(rod, sub, chart, helix.tension, rtol=rtol, tol=tol, center=label,
                                          half_width=0.5)
    if shot is None:
        # finer rescans and the fine scan of find_connections (~1500 shots) only where orbits are
        # short: as T -> 0 they are long and the continuation from the anchor is far cheaper
        short = _slow_rate(helix) > 0.05
        try:
            shot, it = shoot_from_scratch(rod, sub, chart, helix.tension, rtol=rtol, tol=tol,
                                          scans=SCRATCH_SCANS if short else SCRATCH_SCANS[:1])
        except ConvergenceError as scratch_error:
            found = _by_connection_scan(rod, helix, sub, chart, rtol, tol) if short else None
            if found is not None:
                shot, it = found
            elif anchored:
                raise scratch_error
            else:
                return _from_anchor(rod, helix, "shooting", tol, t0)
    return Perversion(rod, helix, sub, shot.s - shot.s[-1], shot.Y, method="shooting", iterations=it,
                      time_s=time.perf_counter() - t0, tol=tol, label=shot.label)


def _by_connection_scan(rod: Rod, helix: Helix, sub: Subspaces, chart: Chart, rtol: float,
                        tol: float) -> tuple[Shot, int] | None:
    """Last resort from scratch: the fine, jump-resolving scan of :func:`tendril.find_connections`
    (crossing 1, F3 = +T), whose label is then refined by :func:`solve_label`; None if it finds none
    (the window beside a jump of the crossing map can be very narrow near T* and as Gamma -> 4/3)."""
    from .connections import find_connections

    try:
        found = find_connections(rod, helix.tension, "heteroclinic", 1, tol=tol)
    except ConvergenceError:
        return None
    for c in found:
        if c.crossing == 1 and c.f3_sign > 0:
            try:
                return solve_label(rod, sub, chart, c.label, rtol=rtol, tol=tol)
            except ConvergenceError:
                continue
    return None


def _predict_label(previous: list[tuple[float, Perversion]], p: float) -> float:
    """Extrapolate (polynomially in the parameter, up to 6 members) the labels of the previous
    orbits, each in its own chart (labels are invariant only under a member's own linear flow, so
    an old start point must not be located in the new chart), unwrapped around the most recent."""
    pts = previous[-6:]
    labels = [pv._label for _, pv in pts]
    labels = [labels[-1] + math.remainder(lab - labels[-1], 2 * math.pi) for lab in labels]
    return _extrapolate([q for q, _ in pts], labels, p)


def _extrapolate(ps: Sequence[float], values: Sequence[Any], p: float) -> Any:
    """Lagrange extrapolation of values(ps) to p (values may be arrays)."""
    out = 0.0
    for j, (pj, vj) in enumerate(zip(ps, values, strict=True)):
        w = 1.0
        for k, pk in enumerate(ps):
            if k != j:
                w *= (p - pk) / (pj - pk)
        out = out + w * vj
    return out


def _by_collocation(rod: Rod, helix: Helix, sub: Subspaces, previous: list[tuple[float, Perversion]], p: float,
                    tol: float, t0: float) -> Perversion:
    omega = _slow_rate(helix)
    if not previous:
        if not _shooting_resolves(helix, tol):
            return _from_anchor(rod, helix, "collocation", tol, t0)
        previous = [(p, _by_shooting(rod, helix, sub, [], p, tol, t0))]
    pts = previous[-3:]
    ps = [q for q, _ in pts]

    def guess(s: NDArray) -> NDArray:
        s = np.asarray(s, dtype=float)
        ys = [pv.deviation(np.minimum(s * omega / _slow_rate(pv.helix), 0.0)) for _, pv in pts]
        return _extrapolate(ps, ys, p)

    # the core of the last orbit (beyond 1e-3 delta from X+) scaled to this tail rate, plus the
    # linear tail down to START_DISTANCE and a factor 10 of margin
    last = pts[-1][1]
    delta = float(np.linalg.norm(helix.state - helix.state_minus))
    core = -last._s[int(np.argmax(np.linalg.norm(last._Y, axis=1) >= 1e-3 * delta))]
    length = core * _slow_rate(last.helix) / omega + math.log(1e-2 * delta / _shooting.START_DISTANCE) / omega
    for _ in range(3):
        sol = collocate_half_orbit(rod, sub, guess, length=length, step=mesh_step(helix.rates, helix.spectrum),
                                   tol=tol)
        norms = np.linalg.norm(sol.Y, axis=1)
        if norms[0] <= _shooting.START_DISTANCE:
            break
        length += math.log(10 * norms[0] / _shooting.START_DISTANCE) / omega  # too short: extend the tail
    else:
        raise ConvergenceError(f"collocation: the orbit is still {norms[0]:.3g} from X+ at s = -{length:.6g}")
    j = int(np.argmax(norms > _shooting.START_DISTANCE)) - 1  # trim to the last node within START_DISTANCE
    return Perversion(rod, helix, sub, sol.s[j:], sol.Y[j:], method="collocation", iterations=sol.iterations,
                      time_s=time.perf_counter() - t0, tol=tol, error_estimate=sol.error_estimate)


@functools.lru_cache(maxsize=32)
def _anchor_kappa(rod: Rod) -> float:
    """Asymptotic curvature where the unstable pair is comfortably complex (1.5 kappa(T*)), from
    which the perversion is found by shooting without a guess."""
    return min(0.5 * rod.K, 1.5 * kappa_of_tension(rod, T_star(rod)))


def _from_anchor(rod: Rod, helix: Helix, method: str, tol: float, t0: float) -> Perversion:
    """Continuation in kappa from the anchor (:func:`_anchor_kappa`) to ``helix``: geometric steps,
    shooting while it resolves the connection, then ``method``; a failed step is halved."""
    k_a, k_t = _anchor_kappa(rod), helix.curvature
    ratio = 0.9
    n = max(2, math.ceil(abs(math.log(k_t / k_a)) / -math.log(ratio)))
    path = list(np.geomspace(k_a, k_t, n + 1))[1:]
    h_a = asymptotic_helix(rod, kappa=k_a)
    anchor = _by_shooting(rod, h_a, fixed_point_subspaces(rod, h_a), [], k_a, tol, t0, anchored=True)
    done: list[tuple[float, Perversion]] = [(k_a, anchor)]
    its = anchor.diagnostics.iterations
    while path:
        k = float(path[0])
        final = len(path) == 1
        hk = helix if final else asymptotic_helix(rod, kappa=k)
        try:
            pv = continue_perversion(rod, hk, done[-4:], parameter=k, method=method if final else "auto", tol=tol)
        except ConvergenceError:
            if not done or abs(math.log(k / done[-1][0])) < 1e-4:
                raise
            path.insert(0, math.sqrt(k * done[-1][0]))  # halve the step
            continue
        its += pv.diagnostics.iterations
        done.append((k, pv))
        path.pop(0)
    d = pv.diagnostics
    return Perversion(rod, helix, pv._sub, pv._s, pv._Y, method=d.method, iterations=its,
                      time_s=time.perf_counter() - t0, tol=tol, error_estimate=d.error_estimate)
