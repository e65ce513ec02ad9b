"""Further connections at fixed tension: symmetric heteroclinic orbits X+ -> X- besides the simplest
perversion, and homoclinic orbits X+ -> X+ (section 3.2, Fig. 19, section 7; docs/errata.md item 31, 32).

Symmetric orbits are found by reversible shooting along the 2-D unstable manifold W^u(X+), whose
orbits are labelled by an angle u in [0, 2 pi) (:class:`tendril.shooting.Chart`: independent of
the start distance, smooth through T*):

* heteroclinic: R1-reversible (32); the orbit meets Fix(R1) = {F1 = F2 = kappa3 = 0} at its centre,
  where on the level set of X+ (I2 = T^2, I3 = 0) F = (0, 0, +T) or (0, 0, -T) (docs/errata.md item 31).
  Section: the hyperplane F1 = 0 (F1 = gamma kappa tau > 0 at X+), residual F2.
* homoclinic: R2-reversible (33); the orbit meets Fix(R2) = {F2 = kappa2 = 0} (which contains X+).
  Section: the critical points of q(X - X+) (below), residual F2; kappa2 = 0 then follows.

Crossing index.  A connection "at crossing n" has its centre at the n-th crossing of the section
along the orbit, counted from X+ in either direction.  For the heteroclinic case these are the
zeros of F1, an intrinsic count because F1 > 0 near X+.  Every hyperplane through Fix(R2) contains
X+, so its crossings would pile up in the spiralling tail; the homoclinic section is instead
{Y . B g(X) = 0}, the critical points of the quadratic form q(Y) = Y^T B Y (Y = X - X+):

    q(Y) = |L^T xi(Pi_u Y)|^2 + |L^T xi(R2 Pi_s Y)|^2 + |Pi_c Y|^2,

with Pi_u, Pi_s, Pi_c the spectral projectors onto E^u, E^s = R2 E^u, E^c at X+, xi the
coordinates in the basis Qu of E^u and |L^T xi| the chart's Lyapunov norm.  q is R2-invariant, so
q(X(s) - X+) is even about the centre of an R2-reversible orbit (the centre is a critical point and
Fix(R2) lies in the section), and it grows monotonically along the linear tail: the count does not
depend on the start distance.

Scan and verification (docs/numerics.md: root finders hit jumps of the crossing map ~40 % of the time).
``n_labels`` equally spaced orbits u are integrated (compiled DOP853, :func:`tendril.shooting.integrate`)
through ``max_crossings`` crossings, located on the quintic Hermite interpolant between the nodes.
Where the n-th crossing of neighbouring orbits jumps (it appears, disappears or moves by more than
JUMP_ARCLENGTH in s or JUMP_STATE |X+ - X-| in the state), the interval is bisected down to the
label ``resolution``, so that roots beside jumps are resolved.  Every sign change of F2 at the same
crossing between neighbours is a candidate; one across a jump at the finest level is rejected as
such, the others are refined by Newton's method in (u, s*) with the variational equations and kept
only if (a) the section and F2 vanish to ``tol``, (b) the centre lies on Fix(R1) or Fix(R2) to
1e3 ``tol`` (kappa3 = 0 and |F3| = T, or kappa2 = 0: conditions the iteration does not impose), (c)
the root is transversal (the Newton matrix is well conditioned), and (d) the crossing index,
recounted on the converged orbit, is at most ``max_crossings``.  Orbits found twice are merged.

Completeness.  The perversion and its R1R2 image X- -> X+ form a heteroclinic cycle between
saddle-foci, so infinitely many multi-pulse connections (following the perversion, turning near X-,
coming back) accumulate on the perversion's label, exponentially close to it in the number of
turns.  The scan returns those separated by more than ``resolution``; for a fixed resolution the
result does not depend on ``n_labels`` once the coarse scan resolves the smooth parts (the tests
check 360 to 2880 labels), but a finer resolution finds more.  At crossing 1 the count is finite.

Classification (on the whole orbit, both halves):

* ``reversals``: sign changes of the twist density kappa3 (6); kappa3 = +-tau on the helices, so a
  heteroclinic orbit has an odd number (1 for the simplest perversion) and a homoclinic one an even
  number.  ``torsion_reversals`` counts sign changes of the Frenet torsion of the centerline
  (kappa3 + (kappa1 kappa2' - kappa2 kappa1')/kappa^2), which also flips where the curvature dips.
* ``loops``: maximal arcs on which the tangent runs backwards along the helix axis, d3 . e3 < 0.
  F is constant in space and the tension acts along the helix axis (section 3.1), so e3 = F/|F| and
  d3 . e3 = F3/T exactly: the loops are the intervals with F3 < 0, where the axial coordinate
  z(s) = int F3/T runs backwards.  (Towards T -> 0, where the helix turns are nearly flat rings
  with d3 . e3 = tau/lambda small, the simplest perversion has such arcs too: 4 at kappa = 0.95.)
* ``max_curvature``: the supremum of the curvature, the larger of its maximum over the sampled core
  and the asymptotic kappa approached in the tails (the tight loops of docs/numerics.md have curvature
  1.5-2.1).
* ``self_intersection``: where the centerline passes through itself
  (:func:`tendril.rod_contact.first_self_intersection`, computed on first access).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, check_choice, check_real
from ..helices.equilibria import Helix, asymptotic_helix, require_unstable_manifold
from ..model.kirchhoff import R1, R2, jacobian, rhs
from ..model.rod import Rod, check_rod
from ..model.solution import arclength
from ..numerics.dense import HalfOrbit, quintic_hermite
from ..numerics.shooting import (
    START_DISTANCE,
    Chart,
    Subspaces,
    amplification,
    fixed_point_subspaces,
    integrate,
    level_set_deviation,
    make_chart,
)
from .base import RodOrbit, check_count
from .vocabulary import json_safe, scalar_rows

__all__ = ["KINDS", "Connection", "ConnectionDiagnostics", "Candidate", "ConnectionScan", "find_connections",
           "scan_connections"]

KINDS = ("heteroclinic", "homoclinic")

#: Largest step of the integration that stores an orbit for evaluation (quintic Hermite
#: interpolation between nodes, error ~ h^6 |X^(6)| / 46080: measured ~2e-11 between nodes on the
#: tightest loops, curvature 2.1, against 1e-12 at the nodes; h = 0.1 gives 1e-8 there).
DENSE_STEP = 0.03
#: Largest step in the scan (the crossings are located by the same interpolation).
SCAN_STEP = 0.5
#: Neighbouring orbits of the scan whose n-th crossings differ by more than this arclength, or by
#: more than JUMP_STATE |X+ - X-| in the state, straddle a jump of the crossing map.
JUMP_ARCLENGTH = 0.5
JUMP_STATE = 0.1
#: The refinement stops after MAX_TRACES_FACTOR * n_labels orbits in all.
MAX_TRACES_FACTOR = 20


# --------------------------------------------------------------------------------------------
# dense evaluation of a stored half orbit


def _derivatives(rod: Rod, Xs: NDArray, Y: NDArray) -> tuple[NDArray, NDArray]:
    """Y' = g(X) and Y'' = g'(X) g(X) at X = Xs + Y, from (26)-(31)."""
    X = Xs + Y
    g = rhs(X, rod)
    return g, np.einsum("...ij,...j->...i", jacobian(X, rod), g)


def _sample_grid(s: NDArray, step: float) -> NDArray:
    """The nodes ``s`` with every interval subdivided to spacing <= ``step``."""
    n = np.maximum(1, np.ceil(np.diff(s) / step).astype(int))
    parts = [s[i] + (s[i + 1] - s[i]) * np.arange(n[i]) / n[i] for i in range(len(n))]
    return np.concatenate(parts + [s[-1:]])


# --------------------------------------------------------------------------------------------
# results


@immutable
@dataclass(frozen=True)
class ConnectionDiagnostics:
    """How good a connection is.

    ``first_integral_drift``: max over the computed nodes of |I(X) - I(X+)| for (23)-(25);
    ``end_distance``: distance of the ends of the computed core from their helices (X+ at the start;
    X- or X+ at the mirrored end), where the linear tails take over;
    ``residual``: max(|section|, |F2|) at the centre after Newton (the equations solved);
    ``symmetry_residual``: distance of the centre from the fixed-point set of the reversor, with the
    conditions Newton did not impose: max(|F1|, |F2|, |kappa3|, ||F3| - T|) for R1,
    max(|F2|, |kappa2|) for R2;
    ``condition``: condition number of the Newton matrix at the root (a transversal root has a
    moderate one; a tangency or a jump of the crossing map an unbounded one);
    ``iterations``: Newton steps; ``rtol``: integration tolerance.
    """

    first_integral_drift: float
    end_distance: float
    residual: float
    symmetry_residual: float
    condition: float
    iterations: int
    rtol: float


class Connection(RodOrbit):
    """A symmetric connection leaving the helix X+ at tension T, s = 0 at its centre.

    Fields: ``kind`` ('heteroclinic', X+ -> X-, R1-reversible; 'homoclinic', X+ -> X+,
    R2-reversible), ``symmetry`` ('R1' or 'R2'), ``crossing`` (its centre is the n-th crossing of
    the section, see the module docstring), ``label`` (the orbit's label on W^u(X+): the chart
    label u in [0, 2 pi), :class:`tendril.shooting.Chart`),
    ``centre`` (X(0)), ``f3_sign`` (sign of F3 at the centre: F3 = +T or -T there for a
    heteroclinic orbit), ``reversals``, ``torsion_reversals``, ``loops``, ``max_curvature``,
    ``twist_excess`` (integral of kappa3 minus its asymptotic values: 0 for R1, by symmetry; not 0
    for a homoclinic orbit, which is not a perversion), ``s_core`` and ``diagnostics``.

    :meth:`evaluate` works on the whole line: the half orbit [-s_core, 0] is stored, the other half
    follows by the reversor (X(s) = R X(-s)), and beyond the core the tails follow the linear flow on
    the unstable subspace of X+ (for s > s_core, its image by R).
    """

    def __init__(self, rod: Rod, helix: Helix, sub: Subspaces, *, kind: str, crossing: int, label: float,
                 s: NDArray, Y: NDArray, residual: float, condition: float, iterations: int,
                 rtol: float) -> None:
        self.rod = rod
        self.helix = helix
        self.kind = kind
        self.symmetry = "R1" if kind == "heteroclinic" else "R2"
        self._R = R1 if kind == "heteroclinic" else R2
        self.crossing = int(crossing)
        self.label = float(label)
        self._sub = sub
        self._half = HalfOrbit(rod, sub, s, Y)
        self._dense = self._half.core
        X0 = helix.state + self._dense.Y[-1]
        self.centre = X0
        T = helix.tension
        self.f3_sign = 1 if X0[2] >= 0 else -1
        if kind == "heteroclinic":
            sym = max(abs(X0[0]), abs(X0[1]), abs(X0[5]), abs(abs(X0[2]) - T))
        else:
            sym = max(abs(X0[1]), abs(X0[4]))
        Xend = self._R(helix.state + self._dense.Y[0])
        target = helix.state_minus if kind == "heteroclinic" else helix.state
        self.diagnostics = ConnectionDiagnostics(
            first_integral_drift=float(np.max(np.abs(level_set_deviation(rod, helix.state, self._dense.Y)))),
            end_distance=float(max(np.linalg.norm(self._dense.Y[0]), np.linalg.norm(Xend - target))),
            residual=float(residual), symmetry_residual=float(sym), condition=float(condition),
            iterations=int(iterations), rtol=float(rtol))
        self._classify()

    @property
    def s_core(self) -> float:
        """Half-length of the computed core [-s_core, s_core]; beyond it the tails are linear."""
        return -float(self._dense.s[0])

    @property
    def end_state(self) -> NDArray:
        """The helix reached as s -> +infinity: X- (heteroclinic) or X+ (homoclinic)."""
        return self.helix.state_minus if self.kind == "heteroclinic" else self.helix.state

    def deviation(self, u: ArrayLike) -> NDArray:
        """X(u) - X+ for u <= 0, shape (n, 6), with full relative precision in the tail."""
        return self._half(u)

    def evaluate(self, s: ArrayLike) -> NDArray:
        """State (F1, F2, F3, kappa1, kappa2, kappa3) at ``s``: (6,) for a scalar, else s.shape + (6,)."""
        s = arclength(s)
        x = s.ravel()
        out = np.empty((x.size, 6))
        left = x <= 0.0
        out[left] = self.helix.state + self.deviation(x[left])
        out[~left] = self._R(self.helix.state + self.deviation(-x[~left]))
        return out[0] if s.ndim == 0 else out.reshape(s.shape + (6,))

    def _classify(self) -> None:
        u = _sample_grid(self._dense.s, 0.02)[:-1]  # the half orbit without its centre
        X = self.helix.state + self._dense(u)
        Xr = self._R(X[::-1])
        full = np.concatenate([X, Xr])  # on -u and +u: a symmetric grid without s = 0
        self.reversals = _sign_changes(full[:, 5])
        self.torsion_reversals = _sign_changes(_frenet_torsion(full, self.rod))
        neg = full[:, 2] < 0.0
        self.loops = int(np.count_nonzero(neg[1:] & ~neg[:-1]) + (1 if neg[0] else 0))
        # the supremum: the sampled core, or the asymptotic curvature approached in the tails
        self.max_curvature = float(max(np.max(np.hypot(full[:, 3], full[:, 4])), self.helix.curvature))
        # twist excess: Gauss quadrature of kappa3 - tau on the core plus the exact linear tail
        a, b = self._dense.s[:-1], self._dense.s[1:]
        xg, wg = np.polynomial.legendre.leggauss(4)
        hh = 0.5 * (b - a)
        pts = ((0.5 * (a + b))[:, None] + hh[:, None] * xg[None, :]).ravel()
        w = (hh[:, None] * wg[None, :]).ravel()
        half = w @ self._dense(pts)[:, 5] + self._half.tail_integral()[5]
        self.twist_excess = float(half + (-half if self.kind == "heteroclinic" else half))

    def to_dict(self, *, contact: bool = False) -> dict[str, Any]:
        """Summary as JSON values in the keys of :mod:`tendril.orbits.vocabulary` (with ``contact``,
        also the self-intersection)."""
        diag = asdict(self.diagnostics)
        diag["drift"] = diag.pop("first_integral_drift")
        d = {
            "kind": self.kind, "symmetry": self.symmetry, "crossing": self.crossing, "label": self.label,
            "T": self.tension, "kappa": self.helix.curvature, "mu": self.helix.mu,
            "f3_sign": self.f3_sign, "reversals": self.reversals, "torsion_reversals": self.torsion_reversals,
            "loops": self.loops, "max_curvature": self.max_curvature, "twist_excess": self.twist_excess,
            "centre": self.centre.tolist(), "s_core": self.s_core, "diagnostics": diag,
        }
        if contact:
            si = self.self_intersection
            d["self_intersection"] = None if si is None else {"s1": si.s1, "s2": si.s2,
                                                              "point": si.point.tolist()}
        return json_safe(d)

    def summary(self) -> list[tuple[str, Any]]:
        """The rows a CLI prints: the scalar entries of :meth:`to_dict`, labelled."""
        return scalar_rows(self.to_dict())

    def __repr__(self) -> str:
        return (f"Connection({self.kind}, crossing={self.crossing}, label={self.label:.10g}, "
                f"F3={'+' if self.f3_sign > 0 else '-'}, reversals={self.reversals}, loops={self.loops}, "
                f"max_curvature={self.max_curvature:.4g}, T={self.tension:.10g})")


def _sign_changes(v: NDArray) -> int:
    sgn = np.sign(v)
    sgn = sgn[sgn != 0]
    return int(np.count_nonzero(sgn[1:] != sgn[:-1]))


def _frenet_torsion(X: NDArray, rod: Rod) -> NDArray:
    """Frenet torsion kappa3 + (kappa1 kappa2' - kappa2 kappa1')/(kappa1^2 + kappa2^2), from (6) with
    kappa' from (29)-(31)."""
    g = rhs(X, rod)
    k1, k2 = X[:, 3], X[:, 4]
    c2 = k1 * k1 + k2 * k2
    with np.errstate(divide="ignore", invalid="ignore"):
        tw = np.where(c2 > 0, (k1 * g[:, 4] - k2 * g[:, 3]) / c2, 0.0)
    return X[:, 5] + tw


# --------------------------------------------------------------------------------------------
# the search


@immutable
@dataclass(frozen=True)
class Candidate:
    """A sign change of the residual F2 between the angles ``u`` at the same ``crossing`` index in
    the scan, and what became of it: ``outcome`` is 'connection' (verified and new), 'duplicate'
    (verified, found before) or the reason it was rejected; ``connection`` is the verified orbit."""

    crossing: int
    u: tuple[float, float]
    residual: tuple[float, float]
    outcome: str
    connection: Connection | None = None


@dataclass(frozen=True)
class ConnectionScan:
    """Result of :func:`scan_connections`: the verified ``connections`` (deduplicated, sorted by
    crossing and label), every ``candidate`` bracket with its outcome, the ``n_labels`` of the coarse
    scan, ``n_orbits`` integrated in all (with the refinement) and ``complete``: False when the
    refinement stopped at MAX_TRACES_FACTOR * n_labels orbits before reaching ``resolution``."""

    connections: list[Connection]
    candidates: list[Candidate]
    n_labels: int
    n_orbits: int
    complete: bool

    @property
    def rejected(self) -> list[Candidate]:
        return [c for c in self.candidates if c.outcome not in ("connection", "duplicate")]


class _Search:
    """Orbits on W^u(X+) by the angle u, their section crossings and the Newton refinement."""

    def __init__(self, rod: Rod, helix: Helix, kind: str, rtol: float, scan_rtol: float) -> None:
        self.rod, self.helix, self.kind = rod, helix, kind
        self.rtol, self.scan_rtol = rtol, scan_rtol
        self.sub = fixed_point_subspaces(rod, helix)
        self.chart = make_chart(self.sub)
        self.Xs = self.sub.Xs
        self.h0 = 0.1 / max(1.0, float(np.max(np.abs(self.sub.Au))))
        self.B = _r2_metric(self.sub, self.chart) if kind == "homoclinic" else None
        delta = float(np.linalg.norm(helix.state - helix.state_minus))
        self.s_tail = math.log(delta / START_DISTANCE) / helix.rates[0]

    def start(self, u: float) -> tuple[NDArray, NDArray]:
        """Start point Y0 of the orbit with label u and dY0/du (:meth:`tendril.shooting.Chart.start`)."""
        return self.chart.start(self.sub, self.rod, u % (2 * math.pi))

    # section and residual ----------------------------------------------------------------

    def section(self, Y: NDArray) -> NDArray:
        """Section function at deviations Y (..., 6): F1 (heteroclinic) or Y . B g (homoclinic)."""
        if self.B is None:
            return self.Xs[0] + Y[..., 0]
        g = rhs(self.Xs + Y, self.rod)
        return np.einsum("...i,ij,...j->...", Y, self.B, g)

    def section_gradient(self, Y: NDArray, g: NDArray) -> NDArray:
        if self.B is None:
            return np.eye(6)[0]
        return self.B @ g + jacobian(self.Xs + Y, self.rod).T @ (self.B @ Y)

    # scan --------------------------------------------------------------------------------

    def trace(self, u: float, n_max: int, s_limit: float) -> list[tuple[float, float, NDArray, NDArray]]:
        """The steps (s_a, s_b, Y_a, Y_b) that contain the first ``n_max`` section crossings of the
        orbit u (fewer if it has no more before ``s_limit`` or the integration fails)."""
        W = self.start(u)[0]
        s_off = 0.0
        out: list[tuple[float, float, NDArray, NDArray]] = []
        chunk = max(20.0, self.s_tail)
        f_prev = None
        while len(out) < n_max and s_off < s_limit:
            tr = integrate(self.rod, self.Xs, W, s_max=chunk, rtol=self.scan_rtol, event=None, h0=self.h0,
                           h_max=SCAN_STEP)
            S, Y = tr.s + s_off, tr.Y
            f = self.section(Y)
            if f_prev is not None and (f_prev > 0) != (f[0] > 0):
                f[0] = f_prev  # the chunk boundary is not a crossing
            for i in np.nonzero((f[:-1] > 0) != (f[1:] > 0))[0][: n_max - len(out)]:
                out.append((S[i], S[i + 1], Y[i].copy(), Y[i + 1].copy()))  # not views: they would keep Y
            if not tr.spanned:
                break
            W, s_off, f_prev = tr.W[:6], S[-1], f[-1]
        return out

    def locate(self, steps: list[tuple[float, float, NDArray, NDArray]]) -> tuple[NDArray, NDArray]:
        """Crossing arclengths (m,) and states (m, 6) of the section in the given steps, by the
        Illinois iteration on their quintic Hermite interpolants (all at once)."""
        if not steps:
            return np.empty(0), np.empty((0, 6))
        sa, sb, ya, yb = (np.array(v) for v in zip(*steps, strict=True))
        m = sa.size
        D, E = _derivatives(self.rod, self.Xs, np.concatenate([ya, yb]))
        a = (ya, D[:m], E[:m], yb, D[m:], E[m:], sb - sa)
        lo, hi = np.zeros(m), np.ones(m)
        flo, fhi = self.section(ya), self.section(yb)
        t = lo
        for _ in range(10):
            t = np.clip((lo * fhi - hi * flo) / (fhi - flo), lo, hi)
            ft = self.section(quintic_hermite(*a, t))
            left = (ft > 0) == (flo > 0)
            lo, flo, fhi = np.where(left, t, lo), np.where(left, ft, flo), np.where(left, 0.5 * fhi, fhi)
            hi, fhi, flo = np.where(left, hi, t), np.where(left, fhi, ft), np.where(left, flo, 0.5 * flo)
        return sa + t * (sb - sa), self.Xs + quintic_hermite(*a, t)

    # refinement --------------------------------------------------------------------------

    def newton(self, u: float, s: float, du_max: float, tol: float, max_iter: int = 30) \
            -> tuple[float, float, float, float, int, NDArray, NDArray] | str:
        """Newton's method on (u, s*) for section = 0 and F2 = 0 at s*, with the variational equations.

        Once converged it is repeated with steps <= DENSE_STEP, whose nodes are kept as the orbit (an
        ill-conditioned connection is then stored exactly as verified).  Returns (u, s*, residual,
        condition, iterations, nodes s - s*, deviations Y) or the reason it failed."""
        res = prev = math.inf
        h_max = 1.0
        for it in range(1, max_iter + 1):
            tr = integrate(self.rod, self.Xs, np.concatenate(self.start(u)), s_max=s, rtol=self.rtol, n_tangent=1,
                           event=None, h0=self.h0, h_max=h_max)
            if not tr.spanned:
                return f"integration failed (status {tr.status}) at u = {u:.10g}, s = {s:.6g}"
            Y, Z, g = tr.W[:6], tr.W[6:12], tr.dW[:6]
            gs = self.section_gradient(Y, g)
            f = np.array([float(self.section(Y)), self.Xs[1] + Y[1]])
            M = np.array([[gs @ Z, gs @ g], [Z[1], g[1]]])
            res = float(np.max(np.abs(f)))
            try:
                step = np.linalg.solve(M, -f)
            except np.linalg.LinAlgError:
                return "singular Newton matrix"
            if res <= tol and (res <= 1e-3 * tol or res >= 0.25 * prev):  # converged, or at the noise level
                if h_max == DENSE_STEP:
                    cond = float(np.linalg.cond(M * np.array([[1.0], [1.0 / max(abs(g[1]), 1e-300)]])))
                    return u, s, res, cond, it, tr.s - tr.s[-1], tr.Y
                h_max, prev = DENSE_STEP, math.inf
                continue
            prev = res
            scale = max(abs(step[0]) / du_max, abs(step[1]) / 2.0, 1.0)
            u, s = u + step[0] / scale, s + step[1] / scale
            if not s > 0:
                return "the crossing time became negative"
        return f"no convergence in {max_iter} Newton steps (residual {res:.3g})"


def _r2_metric(sub: Subspaces, chart: Chart) -> NDArray:
    """The matrix B of q(Y) = Y^T B Y (module docstring): R2-invariant, the chart's Lyapunov norm
    |L^T xi|^2 on E^u."""
    V = np.column_stack([sub.Qu, R2(sub.Qu.T).T, sub.Qc])  # bases of E^u, E^s = R2 E^u, E^c
    Vi = np.linalg.inv(V)
    blk = np.zeros((6, 6))
    blk[:2, :2] = blk[2:4, 2:4] = chart.LT.T @ chart.LT
    blk[4:, 4:] = np.eye(2)
    return Vi.T @ blk @ Vi


def scan_connections(rod: Rod, tension: float | None = None, kind: str = "heteroclinic", max_crossings: int = 3,
                     *, mu: float | None = None, kappa: float | None = None, n_labels: int = 720,
                     resolution: float = 1e-5, tol: float = 1e-10, s_limit: float | None = None) -> ConnectionScan:
    """:func:`find_connections` with the record of every candidate (see :class:`ConnectionScan`)."""
    check_rod(rod)
    kind = check_choice("kind", kind, KINDS)
    N = check_count("max_crossings", max_crossings, 1, 12)
    M = check_count("n_labels", n_labels, 16, 100_000)
    resolution = check_real("resolution", resolution, lo=1e-12, hi=2 * math.pi / M, lo_closed=True, hi_closed=True)
    tol = check_real("tol", tol, lo=1e-13, hi=1e-6, lo_closed=True, hi_closed=True)
    helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
    require_unstable_manifold(rod, helix, "connections leaving X+")
    A = amplification(helix)
    if 3e-14 * A > 0.1 * tol:
        raise ConvergenceError(
            f"connections cannot be verified to tol = {tol:.3g} at T = {helix.tension:.10g} (kappa = "
            f"{helix.curvature:.6g}): above T* the unstable rates are real with ratio "
            f"{helix.rates[1] / helix.rates[0]:.4g}, so shooting from W^u(X+) resolves F2 only to "
            f"~3e-14 x {A:.3g} = {3e-14 * A:.3g}; use a lower tension or a larger tol (the perversion itself: "
            "solve_perversion(method='collocation'))")
    rtol = min(1e-10, max(1e-13, 1e-2 * tol))
    srch = _Search(rod, helix, kind, rtol=rtol, scan_rtol=1e-9)
    if s_limit is None:
        s_limit = srch.s_tail + 50.0 + 40.0 * N
    s_limit = check_real("s_limit", s_limit, lo=0.0, hi=1e7, hi_closed=True,
                         why=" (the arclength followed from the start point; beyond 1e7 a scan takes hours)")
    jump_x = JUMP_STATE * float(np.linalg.norm(helix.state - helix.state_minus))

    def traces(us: list[float]) -> list[list[tuple[float, NDArray]]]:
        steps = [srch.trace(u, N, s_limit) for u in us]
        s_all, X_all = srch.locate([st for row in steps for st in row])
        ends = np.cumsum([0] + [len(row) for row in steps])
        return [list(zip(s_all[ends[i]:ends[i + 1]], X_all[ends[i]:ends[i + 1]], strict=True))
                for i in range(len(us))]

    def jump(ta: list, tb: list) -> int | None:
        """Index of the first crossing whose (s*, X*) jumps between two neighbouring orbits."""
        for n in range(max(len(ta), len(tb))):
            if n >= min(len(ta), len(tb)):
                return n
            (sa, Xa), (sb, Xb) = ta[n], tb[n]
            if abs(sa - sb) > JUMP_ARCLENGTH or float(np.max(np.abs(Xa - Xb))) > jump_x:
                return n
        return None

    # the coarse scan, then bisection of every interval whose crossing data jump, down to ``resolution``
    grid = dict(zip((2 * math.pi * k / M for k in range(M)), traces([2 * math.pi * k / M for k in range(M)]),
                    strict=True))
    complete = True
    while True:
        us = sorted(grid)
        new = [0.5 * (a + b) for a, b, nb in zip(us, us[1:] + [us[0] + 2 * math.pi], us[1:] + us[:1], strict=True)
               if b - a > 2.0 * resolution and jump(grid[a], grid[nb]) is not None]
        if not new:
            break
        if len(grid) + len(new) > MAX_TRACES_FACTOR * M:
            complete = False
            break
        grid.update(zip(new, traces(new), strict=True))
    us = sorted(grid)

    found: list[Connection] = []
    cands: list[Candidate] = []
    for i, ua in enumerate(us):
        ub = us[i + 1] if i + 1 < len(us) else us[0] + 2 * math.pi
        ta, tb = grid[ua], grid[us[(i + 1) % len(us)]]
        first_jump = jump(ta, tb)
        for n in range(min(len(ta), len(tb))):
            (sa, Xa), (sb, Xb) = ta[n], tb[n]
            ga, gb = float(Xa[1]), float(Xb[1])
            if (ga > 0) == (gb > 0):
                continue
            if first_jump is not None and n >= first_jump:
                cands.append(Candidate(n + 1, (ua, ub), (ga, gb), "jump of the crossing map"))
                continue
            w = ga / (ga - gb)
            out = srch.newton(ua + w * (ub - ua), sa + w * (sb - sa), 2.0 * (ub - ua), tol)
            outcome, orbit = _verify(srch, out, N, tol, found)
            cands.append(Candidate(n + 1, (ua, ub), (ga, gb), outcome, orbit))
    found.sort(key=lambda c: (c.crossing, c.label))
    return ConnectionScan(found, cands, M, len(us), complete)


def _verify(srch: _Search, out: tuple[float, float, float, float, int, NDArray, NDArray] | str, N: int, tol: float,
            found: list[Connection]) -> tuple[str, Connection | None]:
    """Check a Newton result (see the module docstring) and add it to ``found`` unless known."""
    if isinstance(out, str):
        return out, None
    u, s, res, cond, its, sn, Y = out
    if cond > 1e10:
        return f"not transversal (Newton matrix condition {cond:.3g})", None
    X0 = srch.Xs + Y[-1]
    T = srch.helix.tension
    sym = (max(abs(X0[5]), abs(abs(X0[2]) - T)) if srch.kind == "heteroclinic" else abs(X0[4]))
    if sym > 1e3 * tol:
        return f"off the fixed-point set of the reversor by {sym:.3g} (a spurious root of the section)", None
    f = srch.section(Y[:-1])
    n = int(np.count_nonzero((f[1:] > 0) != (f[:-1] > 0))) + 1
    if n > N:
        return f"converged to an orbit at crossing {n} > max_crossings", None
    for c in found:
        if c.crossing == n and np.max(np.abs(c.centre - X0)) <= 1e-6:
            return "duplicate", c
    found.append(Connection(srch.rod, srch.helix, srch.sub, kind=srch.kind, crossing=n, label=u % (2 * math.pi),
                            s=sn, Y=Y, residual=res, condition=cond, iterations=its, rtol=srch.rtol))
    return "connection", found[-1]


def find_connections(rod: Rod, tension: float | None = None, kind: str = "heteroclinic", max_crossings: int = 3,
                     *, mu: float | None = None, kappa: float | None = None, n_labels: int = 720,
                     resolution: float = 1e-5, tol: float = 1e-10, s_limit: float | None = None) -> list[Connection]:
    """Symmetric connections leaving the helix X+ at tension T, verified and classified (module docstring).

    Parameters
    ----------
    rod : the rod (Gamma < 4/3, tau0 = 0).
    tension : T in (0, K^2/Gamma); or give ``mu`` or the asymptotic curvature ``kappa`` instead.
    kind : 'heteroclinic' (R1-reversible X+ -> X-, the perversions) or 'homoclinic'
        (R2-reversible X+ -> X+, Fig. 19).
    max_crossings : keep the orbits whose centre is at most the ``max_crossings``-th crossing of the
        section (1 <= N <= 12).

    Other parameters
    ----------------
    n_labels : orbits in the coarse scan of W^u(X+) (labels 2 pi k / n_labels).
    resolution : finest label spacing of the refinement around jumps of the crossing map; multi-pulse
        orbits closer than this to another connection are not resolved (module docstring).
    tol : residual at which Newton's method stops (the section and F2 at the centre).
    s_limit : longest arclength followed from the start (distance 1e-9 from X+) in the scan; default
        the tail length ln(|X+ - X-|/1e-9)/sigma + 50 + 40 N.

    Returns the connections sorted by crossing and label.  The simplest perversion (the one
    :func:`tendril.solve_perversion` returns) is the heteroclinic one at crossing 1 with F3 = +T; at
    crossing 1 there is also one with F3 = -T and a tight loop.  :func:`scan_connections` gives the
    same with the record of every rejected candidate.
    """
    check_rod(rod)
    scan = scan_connections(rod, tension, kind, max_crossings, mu=mu, kappa=kappa, n_labels=n_labels,
                            resolution=resolution, tol=tol, s_limit=s_limit)
    if not scan.complete:
        warnings.warn(f"the scan stopped refining after {scan.n_orbits} orbits before reaching resolution = "
                      f"{resolution:.3g}: connections beside jumps of the crossing map may be missing; raise "
                      "n_labels or resolution", RuntimeWarning, stacklevel=2)
    return scan.connections
