"""The 3-D rod: directors and centerline of a rod solution, placed on the helix axis.

Given the body curvature kappa(s) = (kappa1, kappa2, kappa3) of an orbit (components of the twist
vector in the director frame, eqs. (3), (6)), the directors obey d_i' = kappa x d_i (3); with
R(s) the matrix whose columns are d_1, d_2, d_3 this is R' = R [kappa]_x, and the centerline
obeys x' = d_3 (2).

Integration (both ways outward from s = 0, on a grid that contains the requested points):

* frame: the sixth-order Magnus method on the rotation group (Blanes, Casas and Ros 2000), with
  kappa at the three Gauss-Legendre nodes of each step and the commutators of so(3) written as
  cross products; each step's exponential exp([Omega]_x) is taken as a unit quaternion (the
  Rodrigues rotation).  The step rotations are multiplied by a parallel prefix product
  (vectorised, log2 n rounds, renormalised each round), so the directors stay orthonormal to
  rounding whatever the length (measured: ``Shape.orthonormality_error``, about 2e-15);
* centerline: the two-point quintic Hermite (Obreshkov) rule
  x_{n+1} = x_n + h/2 (t_n + t_{n+1}) + h^2/10 (t'_n - t'_{n+1}) + h^3/120 (t''_n + t''_{n+1})
  with t = d3, t' = kappa x t and t'' = kappa' x t + kappa x t' (eq. (3); kappa' from the quartic
  through the step's five kappa values), also sixth order.

Placement (section 3.1): F is constant in space (17) and the tension acts along the axis of the
asymptotic helices, so e3 = F/|F|, i.e. d_i . e3 = F_i(s)/|F|.  The line of action of F is the
central axis of the conserved wrench (F, m), m = M + x x F (from (18)); it is the common axis of
both asymptotic helices.  The shape is placed with that axis on the e3 axis through the origin,
x(0) at z = 0 and, when x(0) is off the axis, on the positive e1 half-plane, so that a helix is
exactly eq. (37): x = (kappa/lambda^2 cos(lambda s), kappa/lambda^2 sin(lambda s), tau s/lambda).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ParameterError, check_real, check_size
from ..model.kirchhoff import moment, rhs
from ..model.rod import Rod
from ..model.solution import RodSolution

__all__ = ["Shape", "rod_shape", "default_half_length", "arclength_grid", "MAX_STEPS", "MAX_TURNS"]

_GAUSS3 = (0.5 - math.sqrt(15.0) / 10.0, 0.5, 0.5 + math.sqrt(15.0) / 10.0)  # Gauss-Legendre nodes


def _diff_weights(at: float) -> NDArray:
    """Weights of the derivative at ``at`` of the quartic through theta = 0, Gauss nodes, 1."""
    th = np.array([0.0, *_GAUSS3, 1.0])
    V = np.vander(th, 5, increasing=True)  # V[j, p] = th_j^p
    dp = np.array([p * at ** (p - 1) if p else 0.0 for p in range(5)])
    return np.linalg.solve(V.T, dp)


_DIFF5 = (_diff_weights(0.0), _diff_weights(1.0))
DEFAULT_MAX_STEP = 0.05
#: Largest number of integration steps of one :func:`rod_shape`, requested points included (memory:
#: ~0.5 kB a step), and of the points of one :func:`arclength_grid`.
MAX_STEPS = 4e6
#: Largest number of helix turns beyond the core in a default window (:func:`default_half_length`).
MAX_TURNS = 1e5


def _arclengths(name: str, s: ArrayLike) -> NDArray:
    """``s`` as a float array (at least 1-D); booleans, text and complex numbers are refused."""
    try:
        a = np.asarray(s)
    except (TypeError, ValueError) as e:  # ragged nested sequences
        raise ParameterError(f"{name} must be an array of arclengths ({e})") from None
    if a.dtype.kind not in "iuf":
        try:
            if a.dtype.kind in "bUSVcmM":
                raise TypeError(a.dtype)
            a = a.astype(float)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} = {_short(s)} is not an array of real numbers (dtype {a.dtype}); "
                                 "valid: finite floats") from None
    return np.atleast_1d(a.astype(float, copy=False))


def _short(x: object) -> str:
    text = " ".join(repr(x).split())
    return text if len(text) <= 60 else text[:57] + "..."


@immutable
@dataclass(frozen=True)
class Shape:
    """Centerline and directors of a rod solution on an arclength grid, placed on the helix axis.

    Fields
    ------
    s : (n,) the requested arclengths (increasing).
    x : (n, 3) centerline in the fixed basis (e1, e2, e3), e3 along the helix axis.
    d : (n, 3, 3) directors, row i = d_{i+1} in the fixed basis (d[:, 2] is the tangent).
    states : (n, 6) the orbit X(s) = (F1, F2, F3, kappa1, kappa2, kappa3).
    torsion : (n,) Frenet torsion of the centerline, kappa3 + (kappa1 kappa2' - kappa2 kappa1')/kappa^2
        from (6) with kappa' from (26)-(31) (kappa3 where the curvature vanishes).
    force, moment : (3,) the spatial force F = |F| e3 and the moment m = M + x x F about the origin
        (constant along the rod, (17)-(18)).
    rotation : (3, 3) the rotation applied to the integrated frame (which started as d_i(0) = e_i).
    axis_point : (3,) the point of the line of action that was moved to the origin (integration
        coordinates, where x(0) = 0).
    orthonormality_error : max over s of |D D^T - I| (D = d[k]).
    force_drift : max over s of |R(s) F(s) - F_space|/|F|: how well d_i . e3 = F_i/|F| holds.
    moment_drift : max over s of |m(s) - m(0)|: conservation of the spatial moment (18), a check of
        the orbit and of the integration together.
    max_step, n_steps : integration step bound and number of steps taken (both sides).
    placed : whether the shape was placed on the helix axis (``rod_shape(..., place=True)``).
    """

    s: NDArray
    x: NDArray
    d: NDArray
    states: NDArray
    torsion: NDArray
    force: NDArray
    moment: NDArray
    rotation: NDArray
    axis_point: NDArray
    orthonormality_error: float
    force_drift: float
    moment_drift: float
    max_step: float
    n_steps: int
    placed: bool = True
    orbit: RodSolution | None = field(default=None, compare=False, repr=False)

    @property
    def tangent(self) -> NDArray:
        """d3 = x', shape (n, 3)."""
        return self.d[:, 2, :]

    @property
    def kappa(self) -> NDArray:
        """Body curvature (kappa1, kappa2, kappa3), shape (n, 3)."""
        return self.states[:, 3:6]

    @property
    def curvature(self) -> NDArray:
        """sqrt(kappa1^2 + kappa2^2) (6)."""
        return np.hypot(self.states[:, 3], self.states[:, 4])

    @property
    def twist_density(self) -> NDArray:
        """kappa3 (6)."""
        return self.states[:, 5]

    @property
    def handedness(self) -> NDArray:
        """+1 where the centerline is locally right-handed (torsion >= 0), -1 where left-handed."""
        return np.where(self.torsion >= 0.0, 1, -1).astype(np.int8)

    @property
    def axial_length(self) -> float:
        """z(s_max) - z(s_min): the length of the rod measured along the helix axis."""
        return float(self.x[-1, 2] - self.x[0, 2])

    @property
    def axis_distance(self) -> NDArray:
        """Distance of the centerline from the helix axis (the e3 axis), shape (n,)."""
        return np.hypot(self.x[:, 0], self.x[:, 1])

    def spatial_curvature(self) -> NDArray:
        """The twist vector kappa = kappa_i d_i in the fixed basis, shape (n, 3)."""
        return np.einsum("ni,nij->nj", self.kappa, self.d)

    def interpolate(self, s: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """Centerline x, x' and x'' at arbitrary ``s`` inside the grid, by quintic Hermite
        interpolation of x, x' = d3 and x'' = kappa x d3 (error O(h^6) in x)."""
        s = _arclengths("s", s)
        if not np.all(np.isfinite(s)):
            raise ParameterError("s must be finite")
        if s.size and (s.min() < self.s[0] or s.max() > self.s[-1]):
            raise ParameterError(f"s must lie in [{self.s[0]:.12g}, {self.s[-1]:.12g}] to interpolate; "
                                 "use Shape.resample or rod_shape for a wider range")
        t = self.tangent
        dt = np.cross(self.spatial_curvature(), t)
        return _hermite5(self.s, self.x, t, dt, s)

    def resample(self, s: ArrayLike) -> Shape:
        """The same rod at other arclengths, integrated again from the orbit (same placement)."""
        if self.orbit is None:
            raise ParameterError("this Shape has no orbit attached; build it with rod_shape(orbit, s)")
        return rod_shape(self.orbit, s, max_step=self.max_step, place=self.placed)


def default_half_length(orbit: RodSolution, turns: float = 3.0) -> float:
    """Half-length S of a window [-S, S] that holds the orbit's core (half its ``width``, 0 for
    a helix) plus ``turns`` turns of the asymptotic helix (turn arclength 2 pi/lambda, (37))."""
    _check_orbit(orbit)
    turns = check_real("turns", turns, lo=0.0, hi=MAX_TURNS, hi_closed=True)
    return orbit.core_half_length + turns * orbit.turn_length


def _check_orbit(orbit: object) -> None:
    if not isinstance(orbit, RodSolution):
        raise ParameterError(f"orbit must be a RodSolution (a perversion, a HelixOrbit, ...), got "
                             f"{type(orbit).__name__}")


def arclength_grid(orbit: RodSolution, *, half_length: float | None = None, ds: float = 0.05,
                   turns: float = 3.0) -> NDArray:
    """Uniform grid on [c - S, c + S] cut to the orbit's domain, with spacing at most ``ds``
    (0 < ds <= 10): c = 0 on an infinite rod and the mid-point of a finite one (a clamped rod on
    [0, L]), S = ``half_length`` or :func:`default_half_length` (core plus ``turns`` helix turns);
    at most :data:`MAX_STEPS` points."""
    ds = check_real("ds", ds, lo=0.0, hi=10.0, hi_closed=True)
    S = default_half_length(orbit, turns) if half_length is None else check_real("half_length", half_length, lo=0.0)
    a, b = orbit.domain
    c = 0.5 * (a + b) if math.isfinite(a) and math.isfinite(b) else 0.0
    lo, hi = max(c - S, a), min(c + S, b)
    n = max(math.ceil((hi - lo) / ds), 1) if math.isfinite((hi - lo) / ds) else math.inf
    check_size(f"arclength_grid with half-length {S:.6g} and ds = {ds:.6g}", n + 1, MAX_STEPS,
               "a larger ds or a shorter half_length")
    return np.linspace(lo, hi, int(n) + 1)


def rod_shape(orbit: RodSolution, s: ArrayLike, *, max_step: float = DEFAULT_MAX_STEP, place: bool = True) -> Shape:
    """Directors and centerline of ``orbit`` at the arclengths ``s``, placed on the helix axis.

    Parameters
    ----------
    orbit : a :class:`tendril.model.solution.RodSolution` (a perversion, a :class:`HelixOrbit`, ...).
    s : increasing arclengths (a scalar or 1-D array; negative values allowed).
    max_step : largest integration step; the grid between requested points is refined to it.
        The method is sixth order: halving it divides the frame and position errors by ~64
        (about 1e-11 per unit length at the default 0.05 for curvatures of order 1).  A solution
        with a method ``frames_at(s)`` -> (quaternions (n, 4), centerline (n, 3), states (n, 6))
        (:class:`tendril.finite.ClampedSolution`, whose state holds its frame and centerline) is
        read there instead of integrated (``n_steps`` 0).
    place : put the line of action of F on the e3 axis as described in the module docstring; with
        False the frame starts at d_i(0) = e_i, x(0) = 0.
    """
    _check_orbit(orbit)
    s = _arclengths("s", s)
    if s.ndim != 1 or s.size == 0:
        raise ParameterError(f"s must be a non-empty 1-D array of arclengths, got shape {s.shape}")
    if not np.all(np.isfinite(s)):
        raise ParameterError("s must be finite")
    if s.size > 1 and not np.all(np.diff(s) > 0):
        raise ParameterError("s must be strictly increasing")
    max_step = check_real("max_step", max_step, lo=0.0, hi=1.0, hi_closed=True)
    if not isinstance(place, (bool, np.bool_)):
        raise ParameterError(f"place = {_short(place)} is not a boolean; valid: True or False")
    steps = (max(float(s.max()), 0.0) - min(float(s.min()), 0.0)) / max_step
    if steps > MAX_STEPS:
        raise ParameterError(f"s spans {steps * max_step:.4g} in steps <= {max_step:g}: {steps:.3g} steps; valid: at "
                             f"most {MAX_STEPS:g} (|s| up to ~{0.5 * MAX_STEPS * max_step:.3g}; evaluate() has no limit)")
    check_size(f"rod_shape of {s.size} arclengths spanning {steps * max_step:.4g} in steps <= {max_step:g}",
               steps + s.size, MAX_STEPS, "fewer arclengths or a larger max_step")

    own = getattr(orbit, "frames_at", None)
    if callable(own):  # a solution that carries its frame and centerline (a clamped rod): read, not integrated
        q, x, X = own(s)
        Rall, Xall, xall, n_steps = _quat_to_matrix(q), X, x, 0
        F = Rall[0] @ X[0, :3]  # the spatial force, from the first point
        m0 = Rall[0] @ moment(X[0], orbit.rod) + np.cross(x[0], F)
    else:
        pos, ipos = _outward_grid(s[s > 0], max_step)
        neg, ineg = _outward_grid(-s[s < 0][::-1], max_step)
        neg = -neg
        q_pos, x_pos, X_pos = _integrate(orbit, pos)
        q_neg, x_neg, X_neg = _integrate(orbit, neg)

        # the requested points, in increasing s: negative side, s = 0 if asked for, positive side
        take_neg = ineg[::-1]
        has0 = bool(np.any(s == 0))

        def pick(a_neg: NDArray, a_pos: NDArray) -> NDArray:
            return np.concatenate([a_neg[take_neg]] + ([a_pos[:1]] if has0 else []) + [a_pos[ipos]])

        q, x, X = pick(q_neg, q_pos), pick(x_neg, x_pos), pick(X_neg, X_pos)

        # diagnostics on the whole integration grid
        Rall = _quat_to_matrix(np.concatenate([q_neg, q_pos]))  # columns d_i
        Xall = np.concatenate([X_neg, X_pos])
        xall = np.concatenate([x_neg, x_pos])
        n_steps = pos.size + neg.size - 2
        F = X_pos[0][:3].copy()  # R(0) = I: the spatial force in integration coordinates
        m0 = moment(X_pos[0], orbit.rod)  # m = M + x x F at s = 0, where x = 0
    Fn = float(np.linalg.norm(F))
    Fs = np.einsum("nij,nj->ni", Rall, Xall[:, :3])
    ms = np.einsum("nij,nj->ni", Rall, moment(Xall, orbit.rod)) + np.cross(xall, F)
    ortho = float(np.max(np.abs(np.einsum("nji,njk->nik", Rall, Rall) - np.eye(3))))
    force_drift = float(np.max(np.linalg.norm(Fs - F, axis=1)) / Fn) if Fn > 0 else 0.0
    moment_drift = float(np.max(np.linalg.norm(ms - m0, axis=1)))

    if place:
        if not Fn > 0.0:
            raise ParameterError("place=True needs an orbit with a nonzero force F (the helix axis is "
                                 "the line of action of F); use place=False")
        Q, p0 = _placement(F / Fn, m0, Fn)
    else:
        Q, p0 = np.eye(3), np.zeros(3)
    # p0 is normal to F, so the foot of x(0) = 0 on the axis is p0 itself: x(0) lands at z = 0
    d = np.einsum("ij,njk->nki", Q, _quat_to_matrix(q))  # d[n, k] = Q (column k of R[n])
    return Shape(s=s.copy(), x=(x - p0) @ Q.T, d=d, states=X, torsion=_frenet_torsion(X, orbit.rod),
                 force=Q @ F, moment=Q @ (m0 - np.cross(p0, F)), rotation=Q, axis_point=p0,
                 orthonormality_error=ortho, force_drift=force_drift, moment_drift=moment_drift,
                 max_step=max_step, n_steps=n_steps, placed=place, orbit=orbit)


def _outward_grid(targets: NDArray, h: float) -> tuple[NDArray, NDArray]:
    """Grid 0 = g_0 < g_1 < ... containing the increasing positive ``targets`` with steps <= h;
    returns the grid and the indices of the targets in it."""
    nodes = np.concatenate([[0.0], targets])
    if targets.size == 0:
        return nodes, np.zeros(0, dtype=int)
    a, b = nodes[:-1], nodes[1:]
    m = np.maximum(np.ceil((b - a) / h).astype(np.int64), 1)
    ends = np.cumsum(m)
    idx = np.repeat(np.arange(a.size), m)
    local = np.arange(ends[-1]) - np.repeat(ends - m, m) + 1
    grid = a[idx] + local * ((b - a) / m)[idx]
    grid[ends - 1] = b  # hit the targets exactly
    return np.concatenate([[0.0], grid]), ends


def _integrate(orbit: RodSolution, g: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Quaternions, positions and states at the grid ``g`` (g[0] = 0, monotone), from d_i(0) = e_i,
    x(0) = 0."""
    X = _evaluate(orbit, g)
    n = g.size - 1
    q = np.zeros((n + 1, 4))
    q[:, 0] = 1.0
    x = np.zeros((n + 1, 3))
    if n == 0:
        return q, x, X
    h = np.diff(g)
    nodes = np.concatenate([g[:-1] + c * h for c in _GAUSS3])
    k = _evaluate(orbit, nodes)[:, 3:6].reshape(3, n, 3)
    q[1:] = _prefix_product(_quat_exp(_magnus6(k, h)))
    R = _quat_to_matrix(q)
    # x' = t = d3, t' = kappa x t, t'' = kappa' x t + kappa x t' (spatial kappa = R kappa_body,
    # kappa' = R kappa_body'); kappa_body' at the grid from the quartic through the step's 5 values
    kb = X[:, 3:6]
    dkb = np.empty_like(kb)
    dkb[:-1] = np.einsum("j,jni->ni", _DIFF5[0], np.concatenate([kb[None, :-1], k, kb[None, 1:]])) / h[:, None]
    dkb[-1] = np.einsum("j,ji->i", _DIFF5[1], np.concatenate([kb[-2:-1], k[:, -1], kb[-1:]])) / h[-1]
    t = R[:, :, 2]
    ks = np.einsum("nij,nj->ni", R, kb)
    dt = np.cross(ks, t)
    d2t = np.cross(np.einsum("nij,nj->ni", R, dkb), t) + np.cross(ks, dt)
    hh = h[:, None]
    inc = 0.5 * hh * (t[:-1] + t[1:]) + hh**2 / 10.0 * (dt[:-1] - dt[1:]) + hh**3 / 120.0 * (d2t[:-1] + d2t[1:])
    x[1:] = np.cumsum(inc, axis=0)
    return q, x, X


def _magnus6(k: NDArray, h: NDArray) -> NDArray:
    """Rotation vectors of the sixth-order Magnus step for R' = R [kappa]_x from kappa at the three
    Gauss-Legendre nodes ``k`` (3, n, 3).  The scheme (Blanes, Casas, Ros 2000) is written for
    Y' = B Y; here Y = R^T and B = -[kappa]_x, so Omega_R = -Omega_Y ([a]_x, [b]_x] = [a x b]_x)."""
    hh = h[:, None]
    b1, b2, b3 = -k[0], -k[1], -k[2]
    a1 = hh * b2
    a2 = (math.sqrt(15.0) / 3.0) * hh * (b3 - b1)
    a3 = (10.0 / 3.0) * hh * (b3 - 2.0 * b2 + b1)
    c1 = np.cross(a1, a2)
    c2 = -np.cross(a1, 2.0 * a3 + c1) / 60.0
    om = a1 + a3 / 12.0 + np.cross(-20.0 * a1 - a3 + c1, a2 + c2) / 240.0
    return -om


def _evaluate(orbit: RodSolution, s: NDArray) -> NDArray:
    X = np.asarray(orbit.evaluate(s), dtype=float)
    if X.shape != s.shape + (6,):
        raise ParameterError(f"orbit.evaluate returned shape {X.shape} for {s.size} arclengths; expected {(s.size, 6)}")
    if not np.all(np.isfinite(X)):
        raise ParameterError("orbit.evaluate returned non-finite states")
    return X


def _quat_exp(omega: NDArray) -> NDArray:
    """Unit quaternions (w, v) of the rotations exp([omega]_x) (Rodrigues): angle |omega|."""
    th = np.linalg.norm(omega, axis=1)
    out = np.empty((omega.shape[0], 4))
    out[:, 0] = np.cos(0.5 * th)
    out[:, 1:] = (0.5 * np.sinc(th / (2.0 * math.pi)))[:, None] * omega  # sin(th/2)/th
    return out


def _quat_mul(a: NDArray, b: NDArray) -> NDArray:
    """Hamilton product a b, row-wise; R(a b) = R(a) R(b)."""
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    v = aw * bv + bw * av + np.cross(av, bv)
    return np.concatenate([w, v], axis=-1)


def _prefix_product(e: NDArray) -> NDArray:
    """Ordered prefix products e_0, e_0 e_1, e_0 e_1 e_2, ... (Hillis-Steele scan, renormalised)."""
    p = e.copy()
    k = 1
    while k < p.shape[0]:
        p[k:] = _quat_mul(p[:-k], p[k:])
        p[k:] /= np.linalg.norm(p[k:], axis=1, keepdims=True)
        k *= 2
    return p


def _quat_to_matrix(q: NDArray) -> NDArray:
    """Rotation matrices of unit quaternions, shape (n, 3, 3)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, a, b, c = q.T
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (b * b + c * c)
    R[:, 0, 1] = 2 * (a * b - w * c)
    R[:, 0, 2] = 2 * (a * c + w * b)
    R[:, 1, 0] = 2 * (a * b + w * c)
    R[:, 1, 1] = 1 - 2 * (a * a + c * c)
    R[:, 1, 2] = 2 * (b * c - w * a)
    R[:, 2, 0] = 2 * (a * c - w * b)
    R[:, 2, 1] = 2 * (b * c + w * a)
    R[:, 2, 2] = 1 - 2 * (a * a + b * b)
    return R


def _placement(f: NDArray, m: NDArray, Fn: float) -> tuple[NDArray, NDArray]:
    """Rotation Q (rows: new e1, e2, e3 in integration coordinates) with Q f = e3, and the point
    p0 = F x m/|F|^2 of the central axis of the wrench (F, m) closest to x(0) = 0."""
    p0 = np.cross(f, m) / Fn
    radial = -p0 - np.dot(-p0, f) * f  # x(0) - p0 projected normal to the axis
    if np.linalg.norm(radial) <= 1e-12 * max(1.0, float(np.linalg.norm(m)) / Fn):
        radial = np.eye(3)[int(np.argmin(np.abs(f)))]  # x(0) on the axis: any normal direction
        radial = radial - np.dot(radial, f) * f
    u1 = radial / np.linalg.norm(radial)
    return np.array([u1, np.cross(f, u1), f]), p0


def _frenet_torsion(X: NDArray, rod: Rod) -> NDArray:
    k1, k2, k3 = X[:, 3], X[:, 4], X[:, 5]
    dk = rhs(X, rod)
    c2 = k1 * k1 + k2 * k2
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = k3 + (k1 * dk[:, 4] - k2 * dk[:, 3]) / c2
    return np.where(c2 > 1e-300, tau, k3)


def _hermite5(g: NDArray, y: NDArray, dy: NDArray, d2y: NDArray, s: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Quintic Hermite interpolation of y (n, k) with first and second derivatives on the grid g,
    at the points s; returns y, y', y'' there."""
    i = np.clip(np.searchsorted(g, s, side="right") - 1, 0, g.size - 2)
    h = (g[i + 1] - g[i])[:, None]
    t = ((s - g[i])[:, None]) / h
    y0, y1 = y[i], y[i + 1]
    v0, v1 = dy[i] * h, dy[i + 1] * h
    a0, a1 = d2y[i] * h * h, d2y[i + 1] * h * h
    t2, t3, t4, t5 = t * t, t**3, t**4, t**5
    H = [1 - 10 * t3 + 15 * t4 - 6 * t5, t - 6 * t3 + 8 * t4 - 3 * t5, 0.5 * (t2 - 3 * t3 + 3 * t4 - t5),
         10 * t3 - 15 * t4 + 6 * t5, -4 * t3 + 7 * t4 - 3 * t5, 0.5 * (t3 - 2 * t4 + t5)]
    dH = [-30 * t2 + 60 * t3 - 30 * t4, 1 - 18 * t2 + 32 * t3 - 15 * t4, 0.5 * (2 * t - 9 * t2 + 12 * t3 - 5 * t4),
          30 * t2 - 60 * t3 + 30 * t4, -12 * t2 + 28 * t3 - 15 * t4, 0.5 * (3 * t2 - 8 * t3 + 5 * t4)]
    d2H = [-60 * t + 180 * t2 - 120 * t3, -36 * t + 96 * t2 - 60 * t3, 0.5 * (2 - 18 * t + 36 * t2 - 20 * t3),
           60 * t - 180 * t2 + 120 * t3, -24 * t + 84 * t2 - 60 * t3, 0.5 * (6 * t - 24 * t2 + 20 * t3)]
    basis = (y0, v0, a0, y1, v1, a1)
    val = sum(b * c for b, c in zip(H, basis, strict=True))
    der = sum(b * c for b, c in zip(dH, basis, strict=True)) / h
    der2 = sum(b * c for b, c in zip(d2H, basis, strict=True)) / (h * h)
    return val, der, der2
