"""Reversible shooting for connections leaving the helix X+ (section 7, ERRATA 9, 31, 32).

The pieces are separate so that other connections (homoclinic orbits, orbits with several
crossings, periodic chains) can reuse them:

* :func:`fixed_point_subspaces` -- the unstable, left-stable and centre subspaces of the Jacobian
  at X+ (Schur vectors: well conditioned through T*, where the unstable pair turns from complex
  to real).
* :class:`Chart` -- a label for the orbits on the 2-D unstable manifold W^u(X+) that does not
  depend on the start distance epsilon, and :meth:`Chart.start` -- the start point of the orbit
  with a given label at distance ~epsilon, corrected onto the level set of the first integrals.
* :func:`integrate` -- the compiled DOP853 integration of the deviation Y = X - X+ (with tangent
  vectors) until the n-th crossing of a coordinate level.
* :func:`shoot` / :func:`solve_label` / :func:`find_brackets` / :func:`shoot_from_scratch` --
  the shooting residual F2 at the first downward crossing of F1 = 0 (Fix(R1) = {F1 = F2 = 0}
  on the level set, ERRATA 31), its Newton solution, and the search for brackets without a guess.
* :func:`amplification` -- why shooting cannot resolve the connection towards K^2/Gamma.

Why the deviation: X+ is O(1) while the start is 1e-9 away from it; integrating Y keeps full
relative precision along the tail (error control relative to |Y|), so the result does not depend
on epsilon (NUMERICS.md: with the state itself epsilon = 1e-8 already loses digits).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .._validate import ConvergenceError
from ..helices.equilibria import Helix
from ..model.rod import Rod
from . import kernels as kn

__all__ = ["START_DISTANCE", "Subspaces", "fixed_point_subspaces", "level_set_deviation",
           "level_set_gradient", "Chart", "make_chart", "Trajectory", "integrate", "Shot", "shoot",
           "solve_label", "find_brackets", "shoot_from_scratch", "amplification"]

#: Distance |X(s) - X+| at which the computed orbit starts (and the core ends).
START_DISTANCE = 1e-9


# --------------------------------------------------------------------------------------------
# linear algebra at the fixed point


@dataclass(frozen=True)
class Subspaces:
    """Invariant subspaces of J = g'(X*) at a fixed point X* (double zero eigenvalue, ERRATA 9).

    ``Qu`` (6, 2): orthonormal basis of the unstable subspace E^u, with ``Au = Qu^T J Qu`` so that
    J Qu = Qu Au; ``Ws`` (6, 2): orthonormal basis of the left stable subspace (W_s^T Y = 0 says
    Y has no component along E^s in the spectral splitting E^u + E^c + E^s); ``Qc`` (6, 2): the
    tangent of the 2-parameter family of helices (35)-(36), the centre subspace (kernel of J).
    """

    Xs: NDArray
    J: NDArray
    Qu: NDArray
    Au: NDArray
    Qc: NDArray

    @functools.cached_property
    def Ws(self) -> NDArray:
        """The left stable subspace: the orthogonal complement of E^u + E^c (spectral projectors)."""
        return np.linalg.qr(np.column_stack([self.Qu, self.Qc]), mode="complete")[0][:, 4:]


def fixed_point_subspaces(rod: Rod, helix: Helix) -> Subspaces:
    """Subspaces of the Jacobian at X+ = ``helix.state`` from ordered real Schur forms.

    The orientation of ``Qu`` is fixed by the coordinate axes (first vector along the projection
    of the kappa3 axis, second with positive F2 component) so that it varies smoothly with T.
    """
    Xs = helix.state
    J = kn.fixed_point_jacobian(Xs, _params(rod))
    thr = 0.5 * helix.rates[0]
    # LAPACK's dgees directly (scipy.linalg.schur with sort= without its checks and workspace query)
    _, nu, _, _, Z, _, info = sla.lapack.dgees(lambda re, im: re > thr, J, sort_t=1, lwork=64)
    if info != 0 or nu != 2:
        raise ConvergenceError(f"expected 2 unstable eigenvalues at X+, found {nu} (Schur info {info}, "
                               f"eigenvalues {np.linalg.eigvals(J)})")
    Qu, Au, Qc = kn.fixed_point_bases(np.ascontiguousarray(Z[:, :2]), J, helix.curvature, helix.torsion,
                                      rod.K, rod.Gamma)
    return Subspaces(Xs=Xs, J=J, Qu=Qu, Au=Au, Qc=Qc)


def level_set_deviation(rod: Rod, Xs: NDArray, Y: NDArray) -> NDArray:
    """I(X* + Y) - I(X*) for the first integrals (23)-(25), shape (..., 3), without cancellation:
    each integral is quadratic, so the difference is expanded exactly in Y."""
    Y = np.asarray(Y, dtype=float)
    rows = np.ascontiguousarray(Y.reshape(-1, 6))
    return kn.level_set_deviation(np.asarray(Xs, dtype=float), _params(rod), rows).reshape(Y.shape[:-1] + (3,))


def level_set_gradient(rod: Rod, Xs: NDArray, Y: NDArray) -> NDArray:
    """Gradient of :func:`level_set_deviation` with respect to Y, shape (3, 6) for Y of shape (6,)."""
    x = Xs + np.asarray(Y, dtype=float)
    L, G, K = rod.Lambda, rod.Gamma, rod.K
    return np.array([
        [0.0, 0.0, 2.0, 2 * x[3], 2 * L * x[4], 2 * G * x[5]],
        [2 * x[0], 2 * x[1], 2 * x[2], 0.0, 0.0, 0.0],
        [x[3] - K, L * x[4], G * x[5], x[0], L * x[1], G * x[2]],
    ])


# --------------------------------------------------------------------------------------------
# labels of the orbits on the unstable manifold


@dataclass(frozen=True)
class Chart:
    """Labels for the orbits on the 2-D unstable manifold W^u(X+), independent of the start distance.

    Near X+ the orbits follow the linear flow xi' = Au xi on E^u (Y = Qu xi).  With M = L L^T the
    solution of Au^T M + M Au = 2 I (Lyapunov; positive definite because Au is anti-stable), the
    norm |L^T xi| grows monotonically along that flow, so every orbit crosses the circle
    |L^T xi| = 1 once: its angle there is the ``label`` (period 2 pi).  Unlike the angle theta of the
    paper's (146) this does not depend on epsilon (NUMERICS.md: theta shifts by ln(10) nu/sigma per
    decade), and it is smooth through T*, where the unstable pair turns from complex to real
    (ERRATA 9) and any eigenvector basis degenerates.
    """

    Qu: NDArray
    Au: NDArray
    LT: NDArray
    LinvT: NDArray

    def start(self, sub: Subspaces, rod: Rod, label: float, eps: float = START_DISTANCE) -> tuple[NDArray, NDArray]:
        """Start point Y0 (|Y0| <= eps) of the orbit ``label`` on the level set of X+, and dY0/dlabel.

        The linear point Qu xi is off W^u by O(eps^2); the part of that error along the centre
        directions would persist (the orbit would end on a neighbouring helix) while the stable part
        decays, so the point is moved along span(Qc) onto I1 = I1(X+), I2 = I2(X+) (eqs. (23)-(24)),
        leaving an O(eps^3) centre error."""
        W0 = np.empty(12)
        kn.manifold_start(self.Qu, self.Au, self.LT, self.LinvT, float(label), float(eps), sub.Xs, _params(rod),
                          sub.Qc, W0)
        return W0[:6], W0[6:]

    def locate(self, Y: NDArray) -> float:
        """Label of the orbit through a point Y near X+ (its E^u part): the inverse of :meth:`start`."""
        xi = self.Qu.T @ Y
        a = 0.5 * np.trace(self.Au)
        t0 = -math.log(float(np.linalg.norm(self.LT @ xi))) / a
        _, x0, x1 = kn.flow_to_radius(self.Au, self.LT, xi, 1.0, t0)
        z = self.LT @ np.array([x0, x1])
        return math.atan2(z[1], z[0])


def make_chart(sub: Subspaces) -> Chart:
    """The chart of W^u(X+) for the subspaces ``sub`` (see :class:`Chart`)."""
    (a, b), (c, d) = sub.Au.tolist()
    # Au^T M + M Au = 2 I for symmetric M = [[m1, m2], [m2, m3]]: a 3 x 3 system whose determinant
    # tr(Au) det(Au) is positive (Au anti-stable), by Cramer's rule; then M = L L^T (Cholesky)
    det = (a + d) * (a * d - b * c)
    m1 = ((a + d) * d - b * c + c * c) / det
    m2 = -(a * c + b * d) / det
    m3 = (a * (a + d) - b * c + b * b) / det
    l11 = math.sqrt(m1)
    l21 = m2 / l11
    l22 = math.sqrt(m3 - l21 * l21)
    return Chart(sub.Qu, sub.Au, np.array([[l11, l21], [0.0, l22]]),
                 np.array([[1.0 / l11, -l21 / (l11 * l22)], [0.0, 1.0 / l22]]))


def amplification(helix: Helix) -> float:
    """(delta/epsilon)^(r - 1) above T* (real rates rho1 < rho2, r = rho2/rho1), else 1.

    Along W^u the fast unstable component of an error grows by this factor more than the orbit
    itself between the start (distance epsilon) and the core (distance delta = |X+ - X-|), so the
    label, and with it F2 at the crossing, is resolved only to about 3e-14 times it: the reason
    shooting fails towards K^2/Gamma (NUMERICS.md), where collocation has no such limit."""
    if helix.spectrum != "real":
        return 1.0
    delta = float(np.linalg.norm(helix.state - helix.state_minus))
    return math.exp(min(700.0, (helix.rates[1] / helix.rates[0] - 1.0) * math.log(delta / START_DISTANCE)))


def _params(rod: Rod) -> NDArray:
    return np.array([rod.K, rod.Lambda, rod.Gamma])


def _initial_step(sub: Subspaces) -> float:
    return 0.1 / max(1.0, float(np.max(np.abs(sub.Au))))


# --------------------------------------------------------------------------------------------
# integration


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`integrate`: kernel ``status``, nodes ``s`` (n,) and ``Y`` (n, 6) of the
    deviation, the full end state ``W`` (with tangent vectors) and its derivative ``dW``."""

    status: int
    s: NDArray
    Y: NDArray
    W: NDArray
    dW: NDArray

    @property
    def found(self) -> bool:
        return self.status == kn.EVENT_FOUND


def integrate(rod: Rod, Xs: NDArray, W0: NDArray, *, s_max: float, rtol: float, n_tangent: int = 0,
              event: tuple[int, float, int, int] | None = (0, 0.0, -1, 1), h0: float = 0.05,
              h_max: float = 1.0, y_bound: float = 1e3, max_nodes: int = 50_000) -> Trajectory:
    """Integrate Y' = g(X* + Y), Y = X - X*, with ``n_tangent`` variational copies stacked in ``W0``,
    from s = 0 (compiled DOP853 with error control relative to |Y|).

    ``event`` = (index, level, direction, count): stop at the ``count``-th crossing of
    X[index] = level in ``direction`` (-1 down, +1 up, 0 both); the default is the first downward
    crossing of F1 = 0; None integrates to ``s_max``.
    """
    idx, lev, direction, count = event if event is not None else (0, 0.0, 0, 0)
    while True:
        S = np.empty(max_nodes)
        Yo = np.empty((max_nodes, 6))
        st, n, _, W, dW = kn.dop853(np.ascontiguousarray(W0, dtype=float), Xs, _params(rod), n_tangent,
                                    float(s_max), float(rtol), 1e-300, float(h0), float(h_max), int(idx),
                                    float(lev), int(direction), int(count), float(y_bound), S, Yo)
        if st != kn.EVENT_MAX_STEPS or max_nodes >= 5_000_000:
            break
        max_nodes *= 10
    return Trajectory(int(st), S[:n].copy(), Yo[:n].copy(), W, dW)


# --------------------------------------------------------------------------------------------
# the shooting residual and its solution


@dataclass(frozen=True)
class Shot:
    """One shot from the orbit ``label``: residual ``G`` = F2 at the crossing of F1 = 0, dG/dlabel
    ``dG``, the crossing state ``X``, kernel ``status`` and the nodes ``s``, ``Y`` (deviation)."""

    label: float
    G: float
    dG: float
    X: NDArray
    status: int
    s: NDArray
    Y: NDArray

    @property
    def ok(self) -> bool:
        return self.status == kn.EVENT_FOUND and math.isfinite(self.G)


def shoot(rod: Rod, sub: Subspaces, chart: Chart, label: float, *, rtol: float, crossing: int = 1,
          s_max: float | None = None, derivative: bool = True, max_nodes: int = 50_000) -> Shot:
    """Integrate from the start point of ``label`` (:meth:`Chart.start`) to the ``crossing``-th
    downward crossing of F1 = 0 and return F2 there (the reversibility condition, ERRATA 31) with
    its derivative: with F1(s*) = 0 fixing s*(label), dG/dlabel = Z2 - F2' Z1 / F1'.

    ``s_max`` defaults to 100 times the tail length ln(1/START_DISTANCE)/Re(lambda)."""
    if s_max is None:
        s_max = 100.0 * math.log(1.0 / START_DISTANCE) / (0.5 * float(np.trace(sub.Au)))
    while True:
        S = np.empty(max_nodes)
        Yo = np.empty((max_nodes, 6))
        st, n, G, dG, _, X = kn.shoot(chart.Qu, chart.Au, chart.LT, chart.LinvT, float(label), START_DISTANCE,
                                      sub.Xs, _params(rod), sub.Qc, float(rtol), _initial_step(sub),
                                      float(s_max), int(crossing), 1 if derivative else 0, S, Yo)
        if st != kn.EVENT_MAX_STEPS or max_nodes >= 5_000_000:
            break
        max_nodes *= 10
    return Shot(float(label), float(G), float(dG), X, int(st), S[:n].copy(), Yo[:n].copy())


def solve_label(rod: Rod, sub: Subspaces, chart: Chart, label: float, *, rtol: float, tol: float,
                bracket: tuple[float, float, float, float] | None = None, crossing: int = 1,
                max_iter: int = 30, max_step: float = 0.5) -> tuple[Shot, int]:
    """Newton's method on the label for F2 = 0 at a crossing with F3 > 0 (the physical perversion;
    the crossing with F3 = -T is another connection, ERRATA 31).

    Converged when |F2| <= 1e-2 tol (the orbit then differs from the connection by about as much,
    since dX/dlabel and dF2/dlabel are of the same size), or when |F2| <= 0.1 tol and the iteration
    has reached its noise floor (no tenfold decrease, or a step below the resolution of the label).  Near the solution the
    derivative is reused instead of integrated again.  ``bracket`` = (a, G(a), b, G(b)) with a sign
    change safeguards the iteration by bisection; without it steps are limited to ``max_step``.
    Returns the best shot (its nodes are the orbit) and the number of shots; raises
    :class:`ConvergenceError` with the history otherwise.
    """
    if bracket is not None:
        (lo, g_lo), (hi, _) = sorted([bracket[:2], bracket[2:]])
    x = label
    history: list[tuple[float, float]] = []
    best: Shot | None = None
    dG = math.nan
    why = f"no convergence in {max_iter} shots"
    for it in range(1, max_iter + 1):
        need_derivative = not (math.isfinite(dG) and history and abs(history[-1][1]) <= 1e-6)
        sh = shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=need_derivative)
        if not sh.ok:
            why = "the orbit lost its crossing of F1 = 0"
            break
        if need_derivative:
            dG = sh.dG
        if sh.X[2] > 0 and (best is None or abs(sh.G) < abs(best.G)):
            best = sh
        previous = history[-1][1] if history else math.inf
        history.append((x, sh.G))
        step = sh.G / dG if dG != 0 and math.isfinite(dG) else math.inf
        if abs(sh.G) <= 1e-2 * tol and sh.X[2] > 0:
            return sh, it
        floor = abs(sh.G) > 0.1 * abs(previous) or abs(step) <= 8e-16 * max(1.0, abs(x))
        if best is not None and abs(best.G) <= 0.1 * tol and floor:
            return best, it
        if abs(sh.G) <= 1e-2 * tol:
            why = f"converged to the connection with F3 = {sh.X[2]:.6g} (= -T), not the perversion"
            break
        if bracket is not None:
            if (sh.G > 0) == (g_lo > 0):
                lo, g_lo = x, sh.G
            else:
                hi = x
            xn = x - step
            if not (lo < xn < hi):
                xn = 0.5 * (lo + hi)
            if hi - lo <= 4e-16 * max(1.0, abs(x)):
                why = (f"the bracket shrank to a point with F2 = {sh.G:.3g}: a jump of the crossing map, "
                       "or a shooting function not resolved to the tolerance")
                break
        else:
            xn = x - max(-max_step, min(max_step, step))
        if xn == x:
            why = f"Newton stalled at F2 = {sh.G:.3g} (the shooting function is not resolved further)"
            break
        x = xn
    tail = ", ".join(f"({a:.12g}, {b:.3g})" for a, b in history[-3:])
    raise ConvergenceError(f"shooting failed after {len(history)} shots: {why}; last (label, F2) = {tail}")


#: Label counts of the successive scans of :func:`shoot_from_scratch`.
SCRATCH_SCANS = (12, 48, 192)


def find_brackets(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, center: float = math.pi,
                  half_width: float = math.pi, n: int = 12, depth: int = 12, rtol: float = 1e-7,
                  crossing: int = 1) -> list[tuple[float, float, float, float]]:
    """Brackets (a, G(a), b, G(b)) of sign changes of F2 at crossings with F3 near +T, scanning
    ``n`` labels over [center - half_width, center + half_width] and refining around jumps of the
    crossing map: the perversion typically sits beside a jump (NUMERICS.md: root finders hit such
    jumps often), in a window that a coarse scan misses.  Most promising (narrowest) first."""

    def valid(sh: Shot) -> bool:
        return sh.ok and sh.X[2] > 0.5 * tension

    def one(x: float) -> Shot:
        return shoot(rod, sub, chart, x, rtol=rtol, crossing=crossing, derivative=False)

    shots = [one(float(x)) for x in np.linspace(center - half_width, center + half_width, n + 1)]
    found = []
    for a, b in zip(shots[:-1], shots[1:], strict=True):
        if valid(a) != valid(b):
            # bisect to the jump; a sign change between the valid end and the point at the jump
            far, bad = (a, b) if valid(a) else (b, a)
            good = far
            for _ in range(depth):
                m = one(0.5 * (good.label + bad.label))
                good, bad = (m, bad) if valid(m) else (good, m)
            if (good.G > 0) != (far.G > 0):
                found.append((good.label, good.G, far.label, far.G))
        elif valid(a) and (a.G > 0) != (b.G > 0):
            found.append((a.label, a.G, b.label, b.G))
    return sorted(found, key=lambda br: abs(br[2] - br[0]))


def shoot_from_scratch(rod: Rod, sub: Subspaces, chart: Chart, tension: float, *, rtol: float, tol: float,
                       center: float = math.pi, half_width: float = math.pi,
                       scans: tuple[int, ...] = SCRATCH_SCANS) -> tuple[Shot, int]:
    """The perversion by shooting without a guess: :func:`find_brackets` (over the labels within
    ``half_width`` of ``center``), then :func:`solve_label` on each bracket until one converges
    (roots are verified, not trusted).  When a scan finds no root (the window beside a jump of the
    crossing map narrows, e.g. as Gamma -> 4/3), it is repeated with the next label count of
    ``scans`` (default 4 and 16 times more labels).  Returns (final shot, number of shots)."""
    errors: list[str] = []
    for n in scans:
        brackets = find_brackets(rod, sub, chart, tension, center=center, half_width=half_width, n=n)
        for br in brackets:
            try:
                guess = br[0] - br[1] * (br[2] - br[0]) / (br[3] - br[1])
                return solve_label(rod, sub, chart, guess, rtol=rtol, tol=tol, bracket=br)
            except ConvergenceError as e:
                errors.append(str(e))
        errors.append(f"{len(brackets)} brackets from {n} labels")
    raise ConvergenceError(f"no perversion found by shooting at T = {tension:.12g} (scans of "
                           f"{', '.join(map(str, scans))} labels; no verified sign change of F2 at a "
                           f"crossing with F3 > 0: {'; '.join(errors)}); try method='collocation' from a "
                           "neighbouring member (perversion_family) or find_connections, which scans finer")
