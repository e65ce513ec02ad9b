"""The third-order normal form of section 6.3 and its orbits, mapped back to the rod.

The zeta^3 normal form (135)-(137), x' = y, y' = z, z' = y (psi~ + x^2 - y^2) (docs/errata.md #28), has
the first integrals m1, m2 of (139) and the level function I = m1^2 + m2^2 - (1 - psi~)^2 of
(142).  On S_C = {I = C} every orbit has (m1, m2) = r (cos phi, sin phi) with
r = sqrt(C + (1 - psi~)^2), and by (140)-(141) (psi there means psi~, docs/errata.md #28)

    y^2 = Q(x) = x^2 + Theta(x),  z = x + Theta'(x)/2,
    Theta(x) = psi~ - 1 + m1 cos(sqrt2 x) + m2 sin(sqrt2 x) = psi~ - 1 + r cos(sqrt2 x - phi),

so each orbit is an interval of {Q >= 0}: between two simple zeros a periodic orbit, between a
double zero (a fixed point on the x-axis, a saddle when x^2 + psi~ > 0) and a simple zero a
homoclinic orbit, between two double zeros a heteroclinic orbit.  The fixed points on S_C solve
x^4 + 2 psi~ x^2 = C.  The heteroclinic level C~ and its x1 come from (143)-(144) (docs/errata.md #29).

:func:`to_physical` maps (x, y, z)(t) back to the Kirchhoff state through (133)-(134), the
transform (125), H2 (123) and S (docs/errata.md #24), using the generated section-6 polynomials.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import DOP853, solve_ivp
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, check_choice, check_int, check_real, check_size
from ..helices.equilibria import asymptotic_helix
from ..model.kirchhoff import rhs as kirchhoff_rhs
from ..model.rod import Rod
from ..orbits.base import RodOrbit
from . import _generated as _gen
from .reduction import _peval, _terminal, normal_form_coefficients

__all__ = ["rhs", "m_integrals", "level", "theta", "explicit_orbit", "fixed_points", "LevelSet",
           "classify_level", "heteroclinic_level", "Zeta3Orbit", "orbits_from", "periodic_orbit",
           "heteroclinic_orbit", "PhasePortrait", "phase_portrait", "integrate", "Trajectory",
           "to_physical", "NormalFormOrbit", "homoclinic_pair", "PSI_TILDE_MIN"]

SQ2 = math.sqrt(2.0)
PSI_TILDE_MIN = 1.0 - math.pi**2 / 8.0  # docs/errata.md #30: the small connection needs psi~ in (this, 0)
#: Largest time span of one orbit computation (t_max) and of :func:`integrate`'s times.
MAX_TIME = 1e4
#: Largest number of steps of :func:`integrate` (~0.2 ms each: ~20 s).
MAX_INTEGRATE_STEPS = 100_000
#: :func:`integrate` stops with ConvergenceError when |(x, y, z)| exceeds this: the orbit is unbounded
#: (the bounded orbits of section 6.3 stay within |x| < 3).
UNBOUNDED = 1e3
#: Largest number of points of one orbit, time grid or phase-portrait surface.
MAX_POINTS = 10_000_000
CASES = ("no fixed points", "saddle-node", "four fixed points", "C = 0", "two fixed points",
         "heteroclinic", "above heteroclinic")


#: |psi~| beyond this is far outside the unfolding of section 6 (and its squares overflow sooner or later).
PSI_TILDE_BOUND = 1e3


def _check_psi(psi_tilde: float) -> float:
    return check_real("psi_tilde", psi_tilde, lo=-PSI_TILDE_BOUND, hi=0.0, lo_closed=True,
                      why=" (the helices of section 6.3 need psi~ < 0, i.e. mu < 0)")


def _states(name: str, value: ArrayLike) -> NDArray:
    """``value`` as a float array of shape (..., 3) (NaN allowed), else ParameterError."""
    try:
        X = np.asarray(value)
        if X.dtype.kind not in "iuf":
            raise TypeError(X.dtype)
        X = X.astype(float, copy=False)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not an array of real numbers") from None
    if X.ndim == 0 or X.shape[-1] != 3:
        raise ParameterError(f"{name} has shape {X.shape}; valid: (..., 3), points (x, y, z)")
    return X


def rhs(state: ArrayLike, psi_tilde: float) -> NDArray:
    """(135)-(137): (y, z, y (psi~ + x^2 - y^2)) for states of shape (..., 3)."""
    X = _states("state", state)
    x, y, z = X[..., 0], X[..., 1], X[..., 2]
    return np.stack([y, z, y * (psi_tilde + x * x - y * y)], axis=-1)


def m_integrals(state: ArrayLike, psi_tilde: float) -> NDArray:
    """(m1, m2) of (139): the rotation by sqrt2 x of (y^2 - x^2 + 1 - psi~, sqrt2 (z - x)); shape (..., 2)."""
    X = _states("state", state)
    x, y, z = X[..., 0], X[..., 1], X[..., 2]
    a, b = y * y - x * x + 1.0 - psi_tilde, SQ2 * (z - x)
    c, s = np.cos(SQ2 * x), np.sin(SQ2 * x)
    return np.stack([c * a - s * b, s * a + c * b], axis=-1)


def level(state: ArrayLike, psi_tilde: float) -> NDArray:
    """I of (142): -4xz + y^4 + 2z^2 + y^2 [2(1 - psi~) - 2x^2] + x^2 (2 psi~ + x^2)."""
    X = _states("state", state)
    x, y, z = X[..., 0], X[..., 1], X[..., 2]
    y2 = y * y
    return -4 * x * z + y2 * y2 + 2 * z * z + y2 * (2 * (1 - psi_tilde) - 2 * x * x) + x * x * (2 * psi_tilde + x * x)


def theta(x: ArrayLike, psi_tilde: float, m1: float, m2: float) -> tuple[NDArray, NDArray]:
    """Theta(x) of (140) and Theta'(x)."""
    xa = np.asarray(x, dtype=float)
    c, s = np.cos(SQ2 * xa), np.sin(SQ2 * xa)
    return psi_tilde - 1.0 + m1 * c + m2 * s, SQ2 * (m2 * c - m1 * s)


def explicit_orbit(x: ArrayLike, psi_tilde: float, m1: float, m2: float, sign: int = 1) -> NDArray:
    """Points (x, y, z) of the orbit with integrals (m1, m2), by (140)-(141); y = sign sqrt(Q(x)).

    Q(x) < 0 (no orbit at that x) gives NaN.
    """
    xa = np.asarray(x, dtype=float)
    th, dth = theta(xa, psi_tilde, m1, m2)
    Q = xa * xa + th
    y = sign * np.sqrt(np.where(Q >= 0, Q, np.nan))
    return np.stack([xa, y, xa + 0.5 * dth], axis=-1)


def fixed_points(psi_tilde: float, C: float) -> NDArray:
    """The fixed points (x, 0, 0) on S_C: the real roots of x^4 + 2 psi~ x^2 = C, ascending."""
    p = _check_psi(psi_tilde)
    C = check_real("C", C)
    d = p * p + C
    if d < 0:
        return np.zeros(0)
    u = sorted({-p + math.sqrt(d), -p - math.sqrt(d)})
    xs = [v for uu in u if uu >= 0 for v in ((-math.sqrt(uu), math.sqrt(uu)) if uu > 0 else (0.0,))]
    return np.array(sorted(set(xs)))


def _m_at_fixed_point(xf: float, psi_tilde: float) -> tuple[float, float]:
    m = m_integrals(np.array([xf, 0.0, 0.0]), psi_tilde)
    return float(m[0]), float(m[1])


@immutable
@dataclass(frozen=True)
class LevelSet:
    """The dynamics on S_C for one psi~ < 0 (the five cases of section 6.3, plus the borders).

    ``case`` is one of CASES; ``fixed_points`` (x on S_C), of which ``saddles`` have
    x^2 + psi~ > 0 (a homoclinic or heteroclinic orbit leaves them) and ``centres``
    x^2 + psi~ < 0 (surrounded by periodic orbits); ``C_tilde`` is the heteroclinic level (144)
    (NaN for psi~ <= 1 - pi^2/8, where there is none, docs/errata.md #30).
    """

    psi_tilde: float
    C: float
    case: str
    fixed_points: NDArray
    saddles: NDArray
    centres: NDArray
    C_tilde: float
    description: str


_DESCRIPTION = {
    "no fixed points": "C < -psi~^2: S_C misses the x-axis, no localised solution",
    "saddle-node": "C = -psi~^2: two degenerate fixed points x^2 = -psi~",
    "four fixed points": "-psi~^2 < C < 0: four fixed points, a pair of homoclinic orbits surrounding periodic orbits",
    "C = 0": "C = 0: two fixed points coalesce at x = 0; a pair of homoclinic orbits and two periodic families",
    "two fixed points": "0 < C < C~: two homoclinic orbits to the two fixed points and periodic orbits",
    "heteroclinic": "C = C~: the homoclinic orbits collapse to a pair of heteroclinic orbits, no periodic orbit",
    "above heteroclinic": "C > C~: two fixed points, their orbits are unbounded on one side",
}


def classify_level(psi_tilde: float, C: float, *, rtol: float = 1e-10) -> LevelSet:
    """Which of the cases of section 6.3 S_C is in (psi~ in (1 - pi^2/8, 0), docs/errata.md #30)."""
    p = _check_psi(psi_tilde)
    C = check_real("C", C)
    rtol = check_real("rtol", rtol, lo=0.0, hi=0.1, lo_closed=True, hi_closed=True)
    Ct = heteroclinic_level(p)[1] if p > PSI_TILDE_MIN else math.nan  # no connection below (docs/errata.md #30)
    scale = max(p * p, abs(Ct)) if math.isfinite(Ct) else p * p
    if C < -p * p * (1 + rtol):
        case = "no fixed points"
    elif abs(C + p * p) <= rtol * scale:
        case = "saddle-node"
    elif C < -rtol * scale:
        case = "four fixed points"
    elif abs(C) <= rtol * scale:
        case = "C = 0"
    elif not math.isfinite(Ct) or C < Ct * (1 - rtol):
        case = "two fixed points"
    elif abs(C - Ct) <= rtol * scale:
        case = "heteroclinic"
    else:
        case = "above heteroclinic"
    fp = fixed_points(p, C)
    q = fp * fp + p
    return LevelSet(psi_tilde=p, C=C, case=case, fixed_points=fp, saddles=fp[q > 0], centres=fp[q < 0],
                    C_tilde=Ct, description=_DESCRIPTION[case])


def heteroclinic_level(psi_tilde: float, branch: str = "small") -> tuple[float, float]:
    """(x1, C~) of the heteroclinic pair: x1 solves (144), x1^2 + psi~ - 1 + sqrt2 x1 cot(sqrt2 x1) = 0,
    and C~ = 2 x1^2/sin^2(sqrt2 x1) - (1 - psi~)^2 = x1^4 + 2 psi~ x1^2 ((143), docs/errata.md #29).

    The left side of (144) rises on (0, pi/(2 sqrt2)) from psi~ to pi^2/8 + psi~ - 1 and then falls to
    -infinity at pi/sqrt2; ``branch`` 'small' is the root below pi/(2 sqrt2) (the perversion's
    connection), 'large' the one above (docs/errata.md #30).  Both need 1 - pi^2/8 < psi~ < 0.
    """
    p = check_real("psi_tilde", psi_tilde, lo=PSI_TILDE_MIN, hi=0.0,
                   why=" (1 - pi^2/8 < psi~ < 0: where the connection exists, docs/errata.md #30)")
    check_choice("branch", branch, ("small", "large"))

    def f(x: float) -> float:
        t = SQ2 * x
        return x * x + p - 1.0 + t * math.cos(t) / math.sin(t)

    mid = math.pi / (2 * SQ2)
    lo, hi = (1e-12, mid) if branch == "small" else (mid, math.pi / SQ2 * (1 - 1e-12))
    x1 = brentq(f, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)
    return x1, x1**4 + 2 * p * x1 * x1


# ------------------------------------------------------------------------------------ orbits


@immutable
@dataclass(frozen=True)
class Zeta3Orbit:
    """One orbit of (135)-(137) on S_C with its time parameterisation.

    ``kind``: 'homoclinic', 'heteroclinic', 'periodic' or 'unbounded'; ``m`` = (m1, m2);
    ``t`` (n,) and ``xyz`` (n, 3) along the orbit (t = 0 at its symmetry point y = 0 for
    homoclinic and periodic orbits, at x = 0 for heteroclinic ones); ``x_range`` the x-interval
    it sweeps; ``period`` for periodic orbits (else None); ``level_drift`` the largest
    |m - m(start)| along the computed points (exact orbits have 0).
    """

    kind: str
    psi_tilde: float
    C: float
    m: tuple[float, float]
    t: NDArray
    xyz: NDArray
    x_range: tuple[float, float]
    period: float | None
    level_drift: float


def _Q(x: NDArray, p: float, m: tuple[float, float]) -> NDArray:
    th, _ = theta(x, p, *m)
    return np.asarray(x) ** 2 + th


def _x_bound(p: float, m: tuple[float, float]) -> float:
    return math.sqrt(max(1.0 - p + math.hypot(*m), 0.0)) + 1.0


def _next_zero(x0: float, d: int, p: float, m: tuple[float, float], skip: float) -> float | None:
    """First x beyond x0 + d*skip (direction d) where Q < 0 (a simple zero), or None if Q stays >= 0."""
    xmax = _x_bound(p, m)
    n = int(4000 * (xmax + abs(x0))) + 100
    xs = x0 + d * np.linspace(skip, xmax + abs(x0), n)
    Qs = _Q(xs, p, m)
    neg = np.nonzero(Qs < 0)[0]
    if neg.size == 0:
        return None
    k = int(neg[0])
    a, b = (xs[k - 1], xs[k]) if k > 0 else (x0 + d * skip * 0.5, xs[0])
    return brentq(lambda u: float(_Q(np.array(u), p, m)), min(a, b), max(a, b), xtol=1e-15, rtol=1e-15)


def _check_t_max(t_max: float) -> float:
    return check_real("t_max", t_max, lo=0.0, hi=MAX_TIME, hi_closed=True)


def _flow(p: float, start: NDArray, t_max: float, stop_y: bool) -> tuple[NDArray, NDArray]:
    def f(_t: float, X: NDArray) -> NDArray:
        return rhs(X, p)

    @_terminal
    def ev(_t: float, X: NDArray) -> float:
        return X[1]

    sol = solve_ivp(f, (0.0, t_max), start, method="DOP853", rtol=1e-12, atol=1e-14,
                    events=ev if stop_y else None, dense_output=True, max_step=0.05)
    if not sol.success:
        raise ConvergenceError(f"integration of (135)-(137) failed: {sol.message}; try a smaller t_max")
    t_end = float(sol.t_events[0][0]) if stop_y and sol.t_events[0].size else float(sol.t[-1])
    t = np.linspace(0.0, t_end, 801)
    return t, sol.sol(t).T


def _leaving(xs: NDArray, x_f: float, p: float, m: tuple[float, float], d: int) -> NDArray:
    """explicit_orbit next to the saddle x_f, where Q has a double zero and is lost in rounding (even
    below 0): where Q < 1e-12, y = d sqrt(Q) is taken from the expansion
    Q = (x_f^2 + psi~)(x - x_f)^2 (1 + O(x - x_f)), whose relative error there is below 1e-5."""
    pts = explicit_orbit(xs, p, *m, sign=d)
    Q2 = (x_f * x_f + p) * (xs - x_f) ** 2
    bad = ~np.isfinite(pts[:, 1]) | (Q2 < 1e-12)
    pts[bad, 1] = d * math.sqrt(x_f * x_f + p) * np.abs(xs[bad] - x_f)
    return pts


def orbits_from(psi_tilde: float, x_f: float, *, delta: float = 1e-7, t_max: float = 400.0) -> list[Zeta3Orbit]:
    """The orbits leaving the saddle (x_f, 0, 0) on its level set, one per side of x_f.

    Each is homoclinic (it turns at a simple zero of Q and comes back, by the reversibility
    (x, y, z, t) -> (x, -y, z, -t)) or unbounded.  The time parameterisation starts ``delta`` from
    the fixed point on the explicit curve (140)-(141) and integrates (135)-(137) to the turning
    point, then reflects.
    """
    p = _check_psi(psi_tilde)
    x_f = check_real("x_f", x_f, lo=-100.0, hi=100.0, lo_closed=True, hi_closed=True)
    delta = check_real("delta", delta, lo=0.0, hi=1e-2, hi_closed=True)
    t_max = _check_t_max(t_max)
    if not x_f * x_f + p > 0:
        raise ParameterError(f"x_f = {x_f:.6g} is not a saddle: x_f^2 + psi~ = {x_f * x_f + p:.3g}; valid: > 0")
    m = _m_at_fixed_point(x_f, p)
    C = float(level(np.array([x_f, 0.0, 0.0]), p))
    out = []
    for d in (-1, 1):
        xt = _next_zero(x_f, d, p, m, skip=1e-6)
        if xt is None:
            xs = x_f + d * np.geomspace(delta, abs(d * _x_bound(p, m) - x_f), 400)
            pts = _leaving(xs, x_f, p, m, d)
            out.append(Zeta3Orbit("unbounded", p, C, m, np.full(xs.size, np.nan), pts,
                                  (min(x_f, xs[-1]), max(x_f, xs[-1])), None, 0.0))
            continue
        start = _leaving(np.array([x_f + d * delta]), x_f, p, m, d)[0]
        t, pts = _flow(p, start, t_max, stop_y=True)
        t = t - t[-1]
        full_t = np.concatenate([t, -t[-2::-1]])
        full = np.concatenate([pts, pts[-2::-1] * np.array([1.0, -1.0, 1.0])])
        drift = float(np.max(np.abs(m_integrals(full, p) - np.array(m))))
        out.append(Zeta3Orbit("homoclinic", p, C, m, full_t, full, (min(x_f, xt), max(x_f, xt)), None, drift))
    return out


def periodic_orbit(psi_tilde: float, m: tuple[float, float], a: float, b: float, n: int = 401) -> Zeta3Orbit:
    """The periodic orbit between two simple zeros a < b of Q, parameterised by time (t = 0 at x = a).

    x = (a+b)/2 - (b-a)/2 cos(theta) turns dt = dx/sqrt(Q) into the smooth
    dt/dtheta = sqrt((x-a)(b-x)/Q(x)), integrated by Gauss-Legendre on ``n`` - 1 panels; the
    lower half follows by the reversibility (x, y, z, t) -> (x, -y, z, -t).
    """
    p = _check_psi(psi_tilde)
    m = _check_m(m)
    a, b = check_real("a", a), check_real("b", b)
    n = check_int("n", n, lo=3, hi=1_000_000)
    if not a < b:
        raise ParameterError(f"a = {a:.6g}, b = {b:.6g}; valid: a < b, two simple zeros of Q")
    c, h = 0.5 * (a + b), 0.5 * (b - a)
    th = np.linspace(0.0, math.pi, n)
    tt = _cumulative(th, lambda u: _dtdtheta(u, c, h, a, b, p, m))
    up = explicit_orbit(c - h * np.cos(th), p, *m, sign=1)
    up[0, 1] = up[-1, 1] = 0.0
    T = 2.0 * tt[-1]
    t = np.concatenate([tt, T - tt[-2::-1]])
    pts = np.concatenate([up, up[-2::-1] * np.array([1.0, -1.0, 1.0])])
    C = float(level(up[n // 2], p))
    drift = float(np.max(np.abs(m_integrals(pts, p) - np.array(m))))
    return Zeta3Orbit("periodic", p, C, m, t, pts, (a, b), T, drift)


def _check_m(m: tuple[float, float]) -> tuple[float, float]:
    try:
        m1, m2 = m
    except (TypeError, ValueError):
        raise ParameterError(f"m = {m!r} must be a pair (m1, m2)") from None
    return check_real("m1", m1), check_real("m2", m2)


def _dtdtheta(tt: NDArray, c: float, h: float, a: float, b: float, p: float, m: tuple[float, float]) -> NDArray:
    """dt/dtheta = h sin(theta)/sqrt(Q(x)) = sqrt((x-a)(b-x)/Q(x)): smooth at the simple zeros a, b."""
    xx = c - h * np.cos(tt)
    Qv = _Q(xx, p, m)
    w = (xx - a) * (b - xx)
    near = w <= 1e-14 * h * h
    out = np.sqrt(np.where(near, 1.0, w) / np.where(Qv > 0, Qv, 1.0))
    if np.any(near):  # at the zeros: Q ~ Q'(a)(x - a), so the limit is sqrt((b-a)/|Q'|)
        _, dth = theta(xx[near], p, *m)
        dQ = np.abs(2 * xx[near] + dth)
        out[near] = np.sqrt((b - a) / dQ)
    return out


def _cumulative(th: NDArray, f: Callable[[NDArray], NDArray]) -> NDArray:
    gx, gw = np.polynomial.legendre.leggauss(16)
    t0, t1 = th[:-1], th[1:]
    mids, half = 0.5 * (t0 + t1), 0.5 * (t1 - t0)
    vals = f((mids[:, None] + half[:, None] * gx[None, :]).ravel()).reshape(-1, gx.size)
    return np.concatenate([[0.0], np.cumsum(half * (vals @ gw))])


def heteroclinic_orbit(psi_tilde: float, branch: str = "small", *, delta: float = 1e-7,
                       t_max: float = 400.0) -> Zeta3Orbit:
    """The heteroclinic orbit from (-x1, 0, 0) to (x1, 0, 0) on S_C~ (y > 0), t = 0 at x = 0.

    Its partner (y < 0, from x1 to -x1) is its image under (x, y, z, t) -> (x, -y, z, -t).
    """
    x1, Ct = heteroclinic_level(psi_tilde, branch)
    delta = check_real("delta", delta, lo=0.0, hi=1e-2, hi_closed=True)
    t_max = _check_t_max(t_max)
    p = float(psi_tilde)
    m = _m_at_fixed_point(-x1, p)
    start = explicit_orbit(np.array([-x1 + delta]), p, *m, sign=1)[0]

    def f(_t: float, X: NDArray) -> NDArray:
        return rhs(X, p)

    @_terminal
    def at0(_t: float, X: NDArray) -> float:
        return X[0]

    sol = solve_ivp(f, (0.0, t_max), start, method="DOP853", rtol=1e-12, atol=1e-14, events=at0, dense_output=True)
    if not sol.t_events[0].size:
        raise ConvergenceError(f"the heteroclinic orbit did not reach x = 0 by t = {t_max}; try a larger t_max")
    t0 = float(sol.t_events[0][0])
    t = np.linspace(0.0, t0, 801)
    half = sol.sol(t).T
    # (x, y, z, t) -> (-x, y, -z, -t) maps the orbit to itself
    full = np.concatenate([half, half[-2::-1] * np.array([-1.0, 1.0, -1.0])])
    tt = np.concatenate([t - t0, t0 - t[-2::-1]])
    drift = float(np.max(np.abs(m_integrals(full, p) - np.array(m))))
    return Zeta3Orbit("heteroclinic", p, Ct, m, tt, full, (-x1, x1), None, drift)


@immutable
@dataclass(frozen=True)
class PhasePortrait:
    """Data for a phase portrait on S_C (Fig. 18): the level set, its surface and its orbits.

    ``surface`` has shape (2, n_phi, n_x, 3): the two sheets y = +-sqrt(Q) of S_C parameterised by
    the angle phi of (m1, m2) and x (NaN where Q < 0); ``homoclinic``/``heteroclinic``/``periodic``
    are lists of :class:`Zeta3Orbit`.
    """

    level: LevelSet
    surface: NDArray
    homoclinic: list[Zeta3Orbit]
    heteroclinic: list[Zeta3Orbit]
    periodic: list[Zeta3Orbit]


def phase_portrait(psi_tilde: float, C: float, *, n_periodic: int = 8, n_phi: int = 73, n_x: int = 201) -> PhasePortrait:
    """The orbits of (135)-(137) on S_C: homoclinic orbits from every saddle, the heteroclinic orbit
    at C = C~ (its partner is its reflection y -> -y), and up to ``n_periodic`` periodic orbits
    (bounded components of {Q > 0}, for angles phi of (m1, m2) between the fixed points')."""
    n_periodic = check_int("n_periodic", n_periodic, lo=0, hi=1000)
    n_phi = check_int("n_phi", n_phi, lo=2, hi=100_000)
    n_x = check_int("n_x", n_x, lo=2, hi=100_000)
    check_size("n_phi x n_x (x 6, the surface)", 6 * n_phi * n_x, MAX_POINTS, "a smaller n_phi or n_x")
    lev = classify_level(psi_tilde, C)
    p = lev.psi_tilde
    r = math.sqrt(max(C + (1 - p) ** 2, 0.0))
    phis = np.linspace(0.0, 2 * math.pi, n_phi)
    xmax = _x_bound(p, (r, 0.0))
    xs = np.linspace(-xmax, xmax, n_x)
    surf = np.full((2, n_phi, n_x, 3), np.nan)
    for i, ph in enumerate(phis):
        for j, sgn in enumerate((1, -1)):
            surf[j, i] = explicit_orbit(xs, p, r * math.cos(ph), r * math.sin(ph), sign=sgn)
    homo, het = [], []
    if lev.case == "heteroclinic":
        het.append(heteroclinic_orbit(p))
    else:
        for xf in lev.saddles:
            homo += [o for o in orbits_from(p, float(xf)) if o.kind == "homoclinic"]
    periodic = []
    for ph in _gap_angles(p, lev.fixed_points, n_periodic):
        m = (r * math.cos(ph), r * math.sin(ph))
        periodic += [periodic_orbit(p, m, a, b) for a, b in _bounded_intervals(p, m, xmax)]
    if len(periodic) > n_periodic:
        periodic = [periodic[i] for i in np.linspace(0, len(periodic) - 1, n_periodic).round().astype(int)]
    return PhasePortrait(level=lev, surface=surf, homoclinic=homo, heteroclinic=het, periodic=periodic)


def _gap_angles(p: float, fps: NDArray, n: int) -> NDArray:
    """Angles phi of (m1, m2) strictly between those of consecutive fixed points on S_C: where
    the periodic families are (they fill narrow bands next to the fixed points)."""
    if fps.size == 0:
        return np.zeros(0)
    ang = np.array([math.atan2(*_m_at_fixed_point(float(xf), p)[::-1]) for xf in fps])
    rel = np.sort((ang - ang[0] + math.pi) % (2 * math.pi) - math.pi) + ang[0]
    per_gap = max(2, 2 * n // max(rel.size - 1, 1))
    out = [np.linspace(a, b, per_gap + 2)[1:-1] for a, b in zip(rel[:-1], rel[1:], strict=True) if b - a > 1e-9]
    return np.concatenate(out) if out else np.zeros(0)


def _bounded_intervals(p: float, m: tuple[float, float], xmax: float) -> list[tuple[float, float]]:
    """The intervals [a, b] between simple zeros of Q with Q > 0 inside (periodic orbits)."""
    fine = np.linspace(-xmax, xmax, 20001)
    Qs = _Q(fine, p, m)
    ks = np.nonzero(np.diff(np.sign(Qs)) != 0)[0]
    roots = [brentq(lambda u: float(_Q(np.array(u), p, m)), fine[k], fine[k + 1], xtol=1e-15) for k in ks]
    return [(a, b) for a, b in zip(roots[:-1], roots[1:], strict=True)
            if b - a > 1e-6 and _Q(np.array(0.5 * (a + b)), p, m) > 0]


@immutable
@dataclass(frozen=True)
class Trajectory:
    """A numerical solution of (135)-(137): ``t``, ``xyz`` and the drifts of m1, m2 and I."""

    t: NDArray
    xyz: NDArray
    m_drift: float
    level_drift: float


def integrate(psi_tilde: float, state0: ArrayLike, t: ArrayLike, *, rtol: float = 1e-12) -> Trajectory:
    """Integrate (135)-(137) from ``state0`` (x, y, z) at ``t[0]`` and report the drift of the first
    integrals (139), (142).

    ``t``: the output times, strictly monotone (increasing or decreasing), finite, spanning at most
    :data:`MAX_TIME`; ``rtol`` in [1e-13, 1e-3] (DOP853, atol = rtol/100).  An orbit that leaves
    |(x, y, z)| <= :data:`UNBOUNDED` (most orbits off the bounded level sets do, some only slowly)
    or needs more than :data:`MAX_INTEGRATE_STEPS` steps raises :class:`ConvergenceError`.
    """
    p = check_real("psi_tilde", psi_tilde, lo=-PSI_TILDE_BOUND, hi=PSI_TILDE_BOUND, lo_closed=True, hi_closed=True)
    rtol = check_real("rtol", rtol, lo=1e-13, hi=1e-3, lo_closed=True, hi_closed=True)
    X0 = _finite_array("state0", state0)
    if X0.shape != (3,):
        raise ParameterError(f"state0 has shape {X0.shape}; valid: (3,), the point (x, y, z)")
    if not float(np.max(np.abs(X0))) <= UNBOUNDED:
        raise ParameterError(f"state0 = {X0.tolist()} is out of range; valid: |x|, |y|, |z| <= {UNBOUNDED:g}")
    t_arr = _finite_array("t", t)
    if t_arr.ndim != 1 or t_arr.size < 2:
        raise ParameterError(f"t has shape {t_arr.shape}; valid: a 1-D array of at least 2 times")
    check_size("t", t_arr.size, MAX_POINTS, "fewer output times")
    dt = np.diff(t_arr)
    if not (np.all(dt > 0) or np.all(dt < 0)):
        raise ParameterError("t must be strictly increasing or strictly decreasing")
    span = abs(float(t_arr[-1] - t_arr[0]))
    if not span <= MAX_TIME:
        raise ParameterError(f"t spans {span:.6g}; valid: at most {MAX_TIME:g}")
    xyz = _dop853(p, X0, t_arr, rtol)
    m, I0 = m_integrals(X0, p), level(X0, p)
    return Trajectory(t=t_arr, xyz=xyz, m_drift=float(np.max(np.abs(m_integrals(xyz, p) - m))),
                      level_drift=float(np.max(np.abs(level(xyz, p) - I0))))


def _finite_array(name: str, value: ArrayLike) -> NDArray:
    try:
        a = np.asarray(value)
        if a.dtype.kind not in "iuf":
            raise TypeError(a.dtype)
        a = a.astype(float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not an array of real numbers") from None
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be finite")
    return a


def _dop853(p: float, X0: NDArray, t: NDArray, rtol: float) -> NDArray:
    """(135)-(137) from X0 at t[0], evaluated at the monotone times t by each step's dense output;
    at most MAX_INTEGRATE_STEPS steps, inside |X| <= UNBOUNDED."""
    solver = DOP853(lambda _t, X: rhs(X, p), float(t[0]), X0, float(t[-1]), rtol=rtol, atol=rtol * 1e-2)
    sign = 1.0 if t[-1] > t[0] else -1.0
    out = np.empty((t.size, 3))
    out[0] = X0
    k, steps = 1, 0
    while k < t.size:
        message = solver.step()
        if solver.status == "failed":
            raise ConvergenceError(f"integration of (135)-(137) failed at t = {solver.t:.6g}: {message}")
        steps += 1
        if not (np.all(np.isfinite(solver.y)) and float(np.max(np.abs(solver.y))) <= UNBOUNDED):
            raise ConvergenceError(f"the orbit of (135)-(137) from {X0.tolist()} is unbounded: |(x, y, z)| exceeds "
                                   f"{UNBOUNDED:g} at t = {solver.t:.6g}; valid: a start on a bounded level set")
        if steps > MAX_INTEGRATE_STEPS and solver.status == "running":
            raise ConvergenceError(f"integration of (135)-(137) needed more than {MAX_INTEGRATE_STEPS} steps by "
                                   f"t = {solver.t:.6g}; try a shorter time span or a larger rtol")
        dense = solver.dense_output()
        done = k + int(np.searchsorted(sign * t[k:], sign * solver.t, side="right"))
        if solver.status == "finished":
            done = t.size
        if done > k:
            out[k:done] = dense(t[k:done]).T
            k = done
    return out


# ------------------------------------------------------------------------ back to the rod


def to_physical(rod: Rod, mu: float, t: ArrayLike, xyz: ArrayLike, c5: float = 0.0) -> tuple[NDArray, NDArray]:
    """(s, X) of the rod for a zeta^3 orbit (t, (x, y, z)) at mu (and C5 = c5).

    (133)-(134): C2 = x/sqrt(beta), C3 = sqrt(alpha) y/beta, C4 = alpha z/beta^(3/2),
    s = sqrt(beta/alpha) t; then W = C + P(C) (125), (y6, y7) = H2(W) (123), X~ = S Y (docs/errata.md #24)
    and F3 = F~3 + phi^2 with phi = K/sqrt(Gamma) + mu.  Returns s (n,) and X (n, 6).
    """
    mu = check_real("mu", mu, hi=0.0)
    c5 = check_real("c5", c5)
    c = normal_form_coefficients(rod)
    a, b = c.alpha, c.beta
    P = _finite_array("xyz", xyz)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ParameterError(f"xyz has shape {P.shape}; valid: (n, 3), points (x, y, z)")
    C = [np.full(P.shape[0], mu), P[:, 0] / math.sqrt(b), math.sqrt(a) * P[:, 1] / b, a * P[:, 2] / b**1.5,
         np.full(P.shape[0], c5)]
    polys = _gen.section6_order3(rod.K, rod.Lambda, rod.Gamma)
    W = [C[0]] + [C[i + 1] + _peval(polys["P"][i], *C) for i in range(4)]
    Y = np.stack(W + [_peval(h, *W) for h in polys["H"]], axis=-1)
    S = np.array(_gen.section6_basis(rod.K, rod.Lambda, rod.Gamma), dtype=float)
    Xt = Y @ S.T
    phi = rod.K / math.sqrt(rod.Gamma) + mu
    X = Xt[:, :6].copy()
    X[:, 2] += phi * phi
    return math.sqrt(b / a) * np.asarray(t, dtype=float), X


class NormalFormOrbit(RodOrbit):
    """A zeta^3 orbit mapped back to the rod (:func:`to_physical`), as a :class:`RodOrbit`.

    ``s`` and ``X`` are the mapped arclengths and states (a cubic spline interpolates between them).

    ``helix`` is the perversion's asymptotic helix at this tension (for scale and comparison: a
    homoclinic orbit ends on another helix, ``end_state``); beyond the computed arclengths the
    state is continued by the end states.  ``residual`` = max |X' - g(X)| of (22) along the orbit.
    """

    def __init__(self, rod: Rod, mu: float, orbit: Zeta3Orbit, c5: float = 0.0) -> None:
        if not isinstance(orbit, Zeta3Orbit):
            raise ParameterError(f"orbit must be a Zeta3Orbit (orbits_from, periodic_orbit, heteroclinic_orbit), "
                                 f"got {type(orbit).__name__}")
        if orbit.kind == "unbounded":
            raise ParameterError("orbit.kind = 'unbounded' cannot be mapped to a rod; valid: a bounded orbit")
        self.rod, self.mu, self.orbit, self.c5 = rod, mu, orbit, c5
        self.helix = asymptotic_helix(rod, mu=mu)
        s, X = to_physical(rod, mu, orbit.t, orbit.xyz, c5)
        keep = np.concatenate([[True], np.diff(s) > 1e-12 * max(1.0, float(np.ptp(s)))])
        self.s, self.X = s[keep], X[keep]
        self._spline = CubicSpline(self.s, self.X, axis=0)
        self.residual = float(np.max(np.abs(self._spline(self.s, 1) - kirchhoff_rhs(self.X, rod))))
        self.end_state = self.X[-1]

    def evaluate(self, s: ArrayLike) -> NDArray:
        """State at ``s`` (clamped to the computed arclengths): (6,) or (n, 6)."""
        return self._spline(np.clip(np.asarray(s, dtype=float), self.s[0], self.s[-1]))


def homoclinic_pair(rod: Rod, mu: float, C: float | None = None, c5: float = 0.0) -> list[NormalFormOrbit]:
    """The pair of homoclinic orbits of Fig. 19 at mu on S_C (default C = C~/2), mapped to the rod.

    They connect a helix to itself (same handedness, nonzero total twist): not perversions.
    """
    mu = check_real("mu", mu, hi=0.0, why=" (the perversions' side of the bifurcation)")
    c5 = check_real("c5", c5)
    c = normal_form_coefficients(rod)
    p = float(c.psi_tilde(mu, c5))
    Ct = heteroclinic_level(p)[1]
    C = 0.5 * Ct if C is None else check_real("C", C, lo=0.0, hi=Ct, why=" (0 < C < C~: two saddles with homoclinic orbits)")
    lev = classify_level(p, C)
    out = []
    for xf in lev.saddles:
        homo = [o for o in orbits_from(p, float(xf)) if o.kind == "homoclinic"]
        out += [NormalFormOrbit(rod, mu, o, c5) for o in homo]
    return out
