"""Periodic chains of perversions: R1- and R2-reversible periodic orbits of (26)-(31) with two
perversions of alternating handedness per period, converging to the perversion as the period
grows (section 3.2: "a family of periodic orbits with arbitrary period converging to the
heteroclinic orbit"; docs/errata.md item 31).

Symmetry.  If X(-s) = R1 X(s) (centre of a perversion at s = 0, on Fix(R1) = {F1 = F2 = kappa3 = 0})
and X(2q - s) = R2 X(s) (middle of a helical segment at s = q, on Fix(R2) = {F2 = kappa2 = 0}), then
X(s + 2q) = R1R2 X(s) and X(s + 4q) = X(s): the orbit has period P = 4q, with perversions at s = 0
(right- to left-handed) and s = 2q (the R1R2 image, left to right).  A chain is computed on one
quarter period by shooting from X(0) = (0, 0, T, kappa1, kappa2, 0) (|F| = T, I3 = 0 there) to the
two conditions F2(q) = kappa2(q) = 0, with the variational equations for Newton's method; the rest
of the orbit follows from the symmetries.

The family.  At fixed tension T = |F| the chains form one branch, parametrised by the quarter
period q: it starts at the straight rod (0, 0, T, 0, 0, 0) with P = 2 pi/omega,
omega^2 = (K^2/Gamma - T)/Lambda (docs/errata.md item 10: the imaginary pair of the straight rod), and tends to
the perversion as P -> infinity, where the distance of X(0) from the perversion's symmetry point
decays like exp(-sigma P/2) (sigma +- i nu the eigenvalues at X+-) and I1 oscillates about I1(X+)
with a period 2 pi/nu in P.  Discrete members are picked from the branch by one more condition:

* ``fix="I1"`` (default): I1 = I1(X+), the level set of the perversion's first integrals (23)-(25):
  the chains that join the same helices.  K = Lambda = 1, Gamma = 0.75, mu = -0.1: P = 18.8253,
  31.8095, 45.0353, ...
* ``fix="kappa1"``: kappa1(0) equal to that of the perversion's symmetry point.  This is the reading
  that reproduces the periods 19.78, 32.91, 46.13 of docs/numerics.md (mu = -0.1), presumably a
  continuation that kept kappa1(0) fixed.

In both readings consecutive members are spaced by 2 pi/nu in P (pi/(2 nu) in the quarter period),
the phase condition on the oscillation about the perversion.  With ``period`` given instead, the
branch member of that period is returned (I1 then differs from I1(X+)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, check_choice, check_real
from ..continuation import ContinuationProblem, NaturalSettings, natural
from ..helices.equilibria import Helix, asymptotic_helix, require_unstable_manifold
from ..model.kirchhoff import R1R2, R2, first_integrals
from ..model.rod import Rod, check_rod
from ..model.solution import arclength
from ..numerics.dense import Dense
from ..numerics.shooting import Trajectory, integrate
from .base import RodOrbit, check_count
from .connections import DENSE_STEP
from .perversion import _rtol
from .vocabulary import json_safe, scalar_rows

__all__ = ["FIXES", "PeriodicChain", "ChainDiagnostics", "ChainBranch", "periodic_chain", "periodic_chains",
           "chain_branch"]

FIXES = ("I1", "kappa1")

#: an extra condition on z = (kappa1(0), kappa2(0), q): its value and gradient
_Condition = Callable[[NDArray], tuple[float, NDArray]]

#: Branch members are resolved while the distance from the perversion, ~exp(-2 sigma q), is above this.
BRANCH_FLOOR = 1e-9


@immutable
@dataclass(frozen=True)
class ChainDiagnostics:
    """``residual``: max(|F2|, |kappa2|) at s = P/4 (the Fix(R2) conditions); ``first_integral_drift``:
    max over the quarter period of |I(X(s)) - I(X(0))|; ``level_set_offset``: I1(X(0)) - I1(X+)
    (0 for ``fix="I1"``); ``iterations`` of Newton's method; ``rtol`` of the integration."""

    residual: float
    first_integral_drift: float
    level_set_offset: float
    iterations: int
    rtol: float


class PeriodicChain(RodOrbit):
    """A periodic chain of perversions at tension T (module docstring).

    Fields: ``tension``, ``period`` P, ``quarter_period``, ``fix`` ('I1', 'kappa1' or 'period'),
    ``index`` (0 for the shortest member of its kind, None for a prescribed period), ``centre``
    X(0) on Fix(R1), ``midpoint`` X(P/4) on Fix(R2), ``invariants`` (I1, I2, I3), ``helix`` (the
    asymptotic helix of the perversion at the same tension), ``perversion_distance`` (max-norm
    distance of X(0) from the perversion's symmetry point) and ``diagnostics``.
    :meth:`evaluate` is periodic in s with period P.
    """

    def __init__(self, rod: Rod, helix: Helix, *, q: float, s: NDArray, Y: NDArray, fix: str,
                 index: int | None, centre_ref: NDArray, residual: float, iterations: int, rtol: float) -> None:
        self.rod = rod
        self.helix = helix
        self.fix = fix
        self.index = index
        self.quarter_period = float(q)
        self._dense = Dense(rod, helix.state, s, Y)
        X = helix.state + self._dense.Y
        self.centre = X[0].copy()
        self.midpoint = X[-1].copy()
        I = first_integrals(X, rod)
        self.invariants = I[0].copy()
        self.perversion_distance = float(np.max(np.abs(self.centre - centre_ref)))
        self.diagnostics = ChainDiagnostics(
            residual=float(residual), first_integral_drift=float(np.max(np.abs(I - I[0]))),
            level_set_offset=float(I[0, 0] - helix.invariants[0]), iterations=int(iterations), rtol=float(rtol))

    @property
    def period(self) -> float:
        return 4.0 * self.quarter_period

    def evaluate(self, s: ArrayLike) -> NDArray:
        """State at ``s`` (any real s): (6,) for a scalar, else s.shape + (6,)."""
        s = arclength(s)
        x = np.mod(s.ravel(), self.period)
        q = self.quarter_period
        half = x >= 2 * q  # X(s + 2q) = R1R2 X(s)
        x = np.where(half, x - 2 * q, x)
        second = x > q  # X(2q - s) = R2 X(s)
        x = np.where(second, 2 * q - x, x)
        X = self.helix.state + self._dense(x)
        X[second] = R2(X[second])
        X[half] = R1R2(X[half])
        return X[0] if s.ndim == 0 else X.reshape(s.shape + (6,))

    def to_dict(self) -> dict[str, Any]:
        """Fields as JSON values in the keys of :mod:`tendril.orbits.vocabulary`."""
        diag = asdict(self.diagnostics)
        diag["drift"] = diag.pop("first_integral_drift")
        return json_safe({"T": self.tension, "period": self.period, "quarter_period": self.quarter_period,
                          "fix": self.fix, "index": self.index, "centre": self.centre,
                          "midpoint": self.midpoint, "invariants": self.invariants,
                          "perversion_distance": self.perversion_distance, "diagnostics": diag})

    def summary(self) -> list[tuple[str, Any]]:
        """The rows a CLI prints: the scalar entries of :meth:`to_dict`, labelled."""
        return scalar_rows(self.to_dict())

    def __repr__(self) -> str:
        return (f"PeriodicChain(T={self.tension:.10g}, P={self.period:.10g}, fix={self.fix!r}, index={self.index}, "
                f"distance={self.perversion_distance:.3g})")


# --------------------------------------------------------------------------------------------
# shooting on the quarter period


class _Quarter:
    """Shooting from X(0) = (0, 0, T, kappa1, kappa2, 0) to Fix(R2) at s = q."""

    def __init__(self, rod: Rod, helix: Helix, rtol: float) -> None:
        self.rod, self.helix, self.rtol = rod, helix, rtol
        self.Xs = helix.state
        self.T = helix.tension

    def x0(self, k: NDArray) -> NDArray:
        return np.array([0.0, 0.0, self.T, k[0], k[1], 0.0])

    def shoot(self, z: NDArray, h_max: float = 1.0) -> tuple[NDArray, NDArray, Trajectory]:
        """(F2(q), kappa2(q)) for z = (kappa1(0), kappa2(0), q), its 2 x 3 Jacobian and the trajectory."""
        e = np.eye(6)
        W0 = np.concatenate([self.x0(z[:2]) - self.Xs, e[3], e[4]])
        tr = integrate(self.rod, self.Xs, W0, s_max=float(z[2]), rtol=self.rtol, n_tangent=2, event=None,
                       h_max=h_max)
        if not tr.spanned:
            raise ConvergenceError(f"the quarter-period integration failed (status {tr.status}) at "
                                   f"kappa(0) = ({z[0]:.10g}, {z[1]:.10g}), q = {z[2]:.10g}")
        W, dW = tr.W, tr.dW
        G = np.array([W[1], W[4]])
        J = np.array([[W[7], W[13], dW[1]], [W[10], W[16], dW[4]]])
        return G, J, tr

    def solve(self, z: NDArray, cond: _Condition, tol: float, *, dense: bool = False,
              max_iter: int = 30) -> tuple[NDArray, float, int, tuple[NDArray, NDArray]]:
        """Newton's method on (F2(q), kappa2(q), cond(z)) = 0; ``cond`` returns (value, gradient).

        Returns (z, residual, iterations, nodes) where, with ``dense``, the iteration is repeated
        after convergence with steps <= DENSE_STEP; ``nodes`` = (s, Y) of the last integration
        (the stored orbit is then exactly the verified one)."""
        prev = math.inf
        h_max = 1.0
        for it in range(1, max_iter + 1):
            G, J, tr = self.shoot(z, h_max)
            c, dc = cond(z)
            F = np.append(G, c)
            res = float(np.max(np.abs(F)))
            if res <= tol and (res <= 1e-3 * tol or res >= 0.25 * prev):
                if not dense or h_max == DENSE_STEP:
                    return z, res, it, (tr.s, tr.Y)
                h_max, prev = DENSE_STEP, math.inf
                continue
            prev = res
            try:
                step = np.linalg.solve(np.vstack([J, dc]), -F)
            except np.linalg.LinAlgError:
                break
            scale = max(1.0, float(np.max(np.abs(step[:2]))) / 0.05, abs(step[2]) / 0.5)
            z = z + step / scale
        raise ConvergenceError(f"no periodic chain: Newton's method stalled at kappa(0) = ({z[0]:.10g}, "
                               f"{z[1]:.10g}), q = {z[2]:.10g} with residual {prev:.3g} (tol {tol:.3g})")


@immutable
@dataclass(frozen=True)
class ChainBranch:
    """The branch of chains at one tension, continued in the quarter period from the perversion
    (large q) down to the straight rod: ``q`` (m,), the centre curvatures ``kappa`` (m, 2) and
    ``I1`` (m,) of each computed member; ``perversion_centre`` X_h(0) of the perversion."""

    q: NDArray
    kappa: NDArray
    I1: NDArray
    perversion_centre: NDArray


def chain_branch(rod: Rod, tension: float | None = None, *, mu: float | None = None, kappa: float | None = None,
                 q_max: float | None = None, step: float = 0.1, tol: float = 1e-11) -> ChainBranch:
    """Continue the chains from q_max (default: where the branch is within BRANCH_FLOOR of the
    perversion) down in steps of ``step`` until they shrink to the straight rod."""
    check_rod(rod)
    tol = check_real("tol", tol, lo=1e-13, hi=1e-6, lo_closed=True, hi_closed=True)
    helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
    require_unstable_manifold(rod, helix, "periodic chains of perversions")
    return _branch(rod, helix, _perversion_centre(rod, helix), q_max, step, tol)


def _perversion_centre(rod: Rod, helix: Helix) -> NDArray:
    from .perversion import solve_perversion

    return solve_perversion(rod, helix.tension).symmetry_point


def _q_limit(helix: Helix) -> float:
    """Quarter period beyond which the chain is within BRANCH_FLOOR of the perversion."""
    return math.log(1.0 / BRANCH_FLOOR) / (2.0 * helix.rates[0])


def _final_rtol(tol: float) -> float:
    """Integration tolerance of a chain's final Newton solve: that of a perversion's shots
    (:func:`tendril.orbits.perversion._rtol`, 1e-2 ``tol`` from 2e-14), at most 1e-12.  The
    residual of a quarter period is only resolved to ~10 rtol (F2(q) and kappa2(q) after growth
    along q): at rtol 1e-12 Newton's iterates at the default tol = 1e-11 sat at 1.0-1.5e-11, and
    whether one of them fell below tol was a matter of rounding."""
    return min(1e-12, _rtol(tol))


def _branch(rod: Rod, helix: Helix, Xh: NDArray, q_max: float | None, step: float, tol: float) -> ChainBranch:
    """The chain branch F(kappa(0), q) = (F2(q), kappa2(q)) = 0 (:meth:`_Quarter.shoot`) followed by
    natural continuation in q (:func:`tendril.continuation.natural`, linear predictor, steps of at
    most ``step`` halved down to step/1000) from the perversion's centre at q_max down towards the
    straight rod at q_end = (pi/2)/omega (docs/errata.md item 10), where it meets the trivial branch kappa = 0 at
    a pitchfork with kappa(0) ~ sqrt(q - q_end).  The straight rod solves the conditions for every
    q, and the mirror branch (-kappa2) bifurcates there too: a step that lands on either is rejected
    (and halved)."""
    step = check_real("step", step, lo=0.0, hi=1.0, hi_closed=True)
    q_top = _q_limit(helix) if q_max is None else check_real("q_max", q_max, lo=0.0, hi=1e6, hi_closed=True)
    sh = _Quarter(rod, helix, rtol=1e-12)
    T = helix.tension
    omega2 = (rod.K**2 / rod.Gamma - T) / rod.Lambda
    q_end = 0.5 * math.pi / math.sqrt(omega2)  # the branch starts at the straight rod there
    k_h = math.hypot(Xh[3], Xh[4])

    def derivatives(k: NDArray, q: float) -> tuple[NDArray, NDArray]:
        J = sh.shoot(np.array([k[0], k[1], q]))[1]
        return J[:, :2], J[:, 2]

    def on_this_branch(k: NDArray, q: float, k_last: NDArray) -> bool:
        return bool(math.hypot(k[0], k[1]) >= 1e-3 * k_h and k[1] * k_last[1] > 0)

    problem = ContinuationProblem(residual=lambda k, q: sh.shoot(np.array([k[0], k[1], q]))[0],
                                  jacobian=derivatives, parameter="q")
    settings = NaturalSettings(dp=step, dp_max=step, dp_min=1e-3 * step, tol=tol, order=2, max_steps=1_000_000)
    br = natural(problem, Xh[3:5], q_top, q_end, settings=settings, accept=on_this_branch, throw=False)
    ok = np.array([s.ok for s in br.status])
    if br.states is None or not ok.any():
        raise ConvergenceError(f"no periodic chain near the perversion at q = {q_top:.6g}: {br.reasons[0]}",
                               br.status[0])
    q, K = br.table["q"][ok], br.states[ok]
    I1 = K[:, 0] ** 2 + rod.Lambda * K[:, 1] ** 2 + 2.0 * T
    return ChainBranch(q=q, kappa=K, I1=I1, perversion_centre=Xh)


def _period(q: float) -> _Condition:
    """The condition that fixes the quarter period at ``q``."""
    return lambda z: (float(z[2] - q), np.array([0.0, 0.0, 1.0]))


def _condition(rod: Rod, helix: Helix, fix: str, Xh: NDArray) -> _Condition:
    if fix == "I1":
        I1s = float(helix.invariants[0])
        return lambda z: (z[0] ** 2 + rod.Lambda * z[1] ** 2 + 2.0 * helix.tension - I1s,
                          np.array([2.0 * z[0], 2.0 * rod.Lambda * z[1], 0.0]))
    return lambda z: (z[0] - Xh[3], np.array([1.0, 0.0, 0.0]))


def periodic_chains(rod: Rod, tension: float | None = None, n: int = 3, *, mu: float | None = None,
                    kappa: float | None = None, fix: str = "I1", tol: float = 1e-11) -> list[PeriodicChain]:
    """The ``n`` shortest chains of the branch at tension T (or ``mu``, ``kappa``) selected by ``fix``
    ('I1': on the level set I1 = I1(X+); 'kappa1': kappa1(0) of the perversion), in increasing period.

    Raises :class:`ConvergenceError` when fewer than ``n`` members are resolved (their distance
    from the perversion, ~exp(-sigma P/2), falls below ~1e-9 beyond some period).
    """
    check_rod(rod)
    fix = check_choice("fix", fix, FIXES)
    n = check_count("n", n, 1, 50)
    tol = check_real("tol", tol, lo=1e-13, hi=1e-6, lo_closed=True, hi_closed=True)
    helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
    require_unstable_manifold(rod, helix, "periodic chains of perversions")
    Xh = _perversion_centre(rod, helix)
    br = _branch(rod, helix, Xh, None, 0.1, tol)
    cond = _condition(rod, helix, fix, Xh)
    vals = np.array([cond(np.append(k, q))[0] for k, q in zip(br.kappa, br.q, strict=True)])
    # branch points are ordered by decreasing q; members between sign changes, shortest first
    idx = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][::-1]
    sh = _Quarter(rod, helix, rtol=_final_rtol(tol))
    out: list[PeriodicChain] = []
    for i in idx:
        if len(out) == n:
            break
        w = vals[i] / (vals[i] - vals[i + 1])
        z0 = np.append((1 - w) * br.kappa[i] + w * br.kappa[i + 1], (1 - w) * br.q[i] + w * br.q[i + 1])
        z, res, its, (s, Y) = sh.solve(z0, cond, tol, dense=True)
        out.append(PeriodicChain(rod, helix, q=z[2], s=s, Y=Y, fix=fix, index=len(out), centre_ref=Xh,
                                 residual=res, iterations=its, rtol=sh.rtol))
    if len(out) < n:
        raise ConvergenceError(
            f"only {len(out)} chains with fix={fix!r} resolved at T = {helix.tension:.10g} (the branch was "
            f"followed from q = {br.q[0]:.4g} down to {br.q[-1]:.4g}); longer ones are within ~{BRANCH_FLOOR:g} "
            "of the perversion: ask for fewer, or for a given period with periodic_chain(..., period=P)")
    return out


def periodic_chain(rod: Rod, tension: float | None = None, period: float | None = None, *,
                   mu: float | None = None, kappa: float | None = None, index: int = 0, fix: str = "I1",
                   tol: float = 1e-11) -> PeriodicChain:
    """One chain at tension T (or ``mu``, ``kappa``): the member ``index`` (0 = shortest) selected by
    ``fix`` (see :func:`periodic_chains`), or, with ``period`` given, the branch member of that period
    (``fix`` and ``index`` are then ignored; I1 is free)."""
    check_rod(rod)
    index = check_count("index", index, 0, 49)
    if period is None:
        return periodic_chains(rod, tension, index + 1, mu=mu, kappa=kappa, fix=fix, tol=tol)[index]
    tol = check_real("tol", tol, lo=1e-13, hi=1e-6, lo_closed=True, hi_closed=True)
    helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
    require_unstable_manifold(rod, helix, "periodic chains of perversions")
    T = helix.tension
    q_end = 0.5 * math.pi / math.sqrt((rod.K**2 / rod.Gamma - T) / rod.Lambda)
    P = check_real("period", period, lo=4.0 * q_end, why=" (the chains start at the straight rod, P = 2 pi/omega)")
    q = 0.25 * P
    Xh = _perversion_centre(rod, helix)
    q_top = _q_limit(helix)
    if q >= q_top:
        z0 = np.array([Xh[3], Xh[4], q])
    else:
        br = _branch(rod, helix, Xh, None, 0.1, tol)
        if q < br.q[-1]:
            raise ConvergenceError(f"the branch of chains was followed only down to P = {4 * br.q[-1]:.6g}; "
                                   f"P = {P:.6g} is too close to its start at the straight rod (P = {4 * q_end:.6g})")
        j = int(np.searchsorted(-br.q, -q))
        j = min(max(j, 1), len(br.q) - 1)
        w = (br.q[j - 1] - q) / (br.q[j - 1] - br.q[j])
        z0 = np.append((1 - w) * br.kappa[j - 1] + w * br.kappa[j], q)
    sh = _Quarter(rod, helix, rtol=_final_rtol(tol))
    z, res, its, (s, Y) = sh.solve(z0, _period(q), tol, dense=True)
    return PeriodicChain(rod, helix, q=z[2], s=s, Y=Y, fix="period", index=None, centre_ref=Xh, residual=res,
                         iterations=its, rtol=sh.rtol)
