"""The one dense output of stored orbits (section 7): every result that keeps an orbit as nodes
(Perversion, Connection, PeriodicChain, the members of a Family) evaluates it here.

* :class:`Dense` -- two-point Hermite interpolation of degree 9 of a deviation Y(s) = X(s) - X*
  stored at increasing nodes, with four derivatives at each node from the ODE (26)-(31) (compiled:
  :mod:`.kernels.dense`); error ~ h^10 |Y^(10)| / (10! 2^10).
* :class:`HalfOrbit` -- a half orbit leaving the helix X+: :class:`Dense` on the computed core
  [s0, 0] and, below s0, the linear flow on the unstable subspace of X+ fitted to the core end,
  so the deviation keeps full relative precision down the tail.
* :func:`quintic_hermite` -- the vectorised quintic Hermite step interpolant (values, first and
  second derivatives at both ends) used to locate section crossings between integration steps.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import ParameterError
from ..model.rod import Rod
from . import kernels as kn
from .manifold import Subspaces
from .system import kernel_params

__all__ = ["Dense", "HalfOrbit", "quintic_hermite", "linear_tail"]


def _gauss_moments(n_points: int, degree: int) -> NDArray:
    """sum_j w_j t_j^k, k < degree, for the n-point Gauss-Legendre rule on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n_points)
    t = 0.5 + 0.5 * x
    return np.array([0.5 * w @ t**k for k in range(degree)])


#: The 5-point Gauss rule (exact to degree 9, the interpolants' degree) applied to t^k.
_GAUSS_MOMENTS = _gauss_moments(kn.HERMITE_DERIVATIVES, 2 * kn.HERMITE_DERIVATIVES)


def _frozen(a: ArrayLike) -> NDArray:
    out = np.array(a, dtype=float, order="C")
    out.setflags(write=False)
    return out


class Dense:
    """Y(u) for u in [s[0], s[-1]] from nodes ``s`` (increasing, at least 2) and deviations ``Y``
    (n, 6) about the fixed point ``Xs`` of ``rod`` (tau0 = 0: the derivative recursion of the
    kernel is written for the untwisted rod)."""

    def __init__(self, rod: Rod, Xs: NDArray, s: ArrayLike, Y: ArrayLike) -> None:
        if rod.tau0 != 0.0:
            raise ParameterError(f"tau0 = {rod.tau0:.12g} is out of range for the dense output of an orbit; "
                                 "valid: tau0 = 0 (the orbits of section 7)")
        self.s, self.Y, self.Xs = _frozen(s), _frozen(Y), _frozen(Xs)
        if self.s.ndim != 1 or self.s.size < 2 or self.Y.shape != (self.s.size, 6):
            raise ParameterError(f"dense output needs >= 2 nodes and Y of shape (n, 6); got s {self.s.shape}, "
                                 f"Y {self.Y.shape}")
        self.coef = kn.hermite_coefficients(self.s, self.Y, self.Xs, kernel_params(rod))

    @property
    def span(self) -> tuple[float, float]:
        return float(self.s[0]), float(self.s[-1])

    def __call__(self, u: ArrayLike) -> NDArray:
        """Y at the arclengths ``u`` (1-D, inside :attr:`span`), shape (n, 6)."""
        u = np.ascontiguousarray(np.atleast_1d(np.asarray(u, dtype=float)))
        out = np.empty((u.size, 6))
        kn.hermite_eval(self.s, self.coef, u, out)
        return out

    def summary(self, threshold: float) -> tuple[float, float, NDArray, NDArray]:
        """(u_cross, top, exact, gauss) of :func:`tendril.numerics.kernels.dense.hermite_summary`: the
        outermost crossing of |Y| = ``threshold``, the largest kappa3 deviation, and the integral of Y
        over the nodes exactly and by the 5-point Gauss rule (exact for the degree-9 pieces)."""
        return kn.hermite_summary(self.s, self.coef, self.Y, threshold, _GAUSS_MOMENTS)

    def axial_returns(self, F3p: float, u: NDArray) -> tuple[bool, bool]:
        """For a half orbit of a perversion (nodes ascending to 0): whether F3p (-u) + int_u^0 Y2 <= 0
        (the axial advance times T, F3p = F3 at X+) at a node in [min u, 0) or at a point of ``u``
        <= 0 in the core on an interval where the F3 polynomial can be negative, and whether the
        first interval is such one (:func:`tendril.numerics.kernels.axial_core_returns`)."""
        hit, unsafe0 = kn.axial_core_returns(self.s, self.coef, float(F3p), np.ascontiguousarray(u, dtype=float))
        return bool(hit), bool(unsafe0)


def linear_tail(sub: Subspaces, xi: NDArray, t: NDArray) -> NDArray:
    """Qu exp(Au t) xi, shape (n, 6): the linear flow on the unstable subspace of X+."""
    return kn.linear_flow(sub.Au, xi, np.ascontiguousarray(t, dtype=float)) @ sub.Qu.T


class HalfOrbit:
    """X(u) - X+ for u <= 0 of a half orbit leaving X+: :class:`Dense` on the core [s0, 0], the
    linear flow on E^u(X+) (:func:`linear_tail`) below s0, fitted to the core's first node."""

    def __init__(self, rod: Rod, sub: Subspaces, s: ArrayLike, Y: ArrayLike) -> None:
        self.sub = sub
        self.core = Dense(rod, sub.Xs, s, Y)
        self.xi = _frozen(sub.Qu.T @ self.core.Y[0])

    @property
    def s0(self) -> float:
        return float(self.core.s[0])

    def __call__(self, u: ArrayLike) -> NDArray:
        """The deviation at ``u`` (all <= 0), shape (n, 6), with full relative precision in the tail."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if not np.all(np.isfinite(u)):
            bad = u[~np.isfinite(u)].ravel()[0]
            raise ParameterError(f"u = {bad} is not finite; valid range: u <= 0, finite (the half orbit leaving X+)")
        if np.any(u > 0):
            raise ParameterError("deviation(u) needs u <= 0 (the half orbit leaving X+)")
        out = np.empty((u.size, 6))
        core = u >= self.s0
        if np.any(core):
            out[core] = self.core(u[core])
        if not np.all(core):
            out[~core] = linear_tail(self.sub, self.xi, u[~core] - self.s0)
        return out

    def tail_sup(self, q: int, above: float = -math.inf) -> float:
        """Supremum over u < s0 of component ``q`` of the linear tail Qu exp(Au (u - s0)) xi: its
        largest value, or 0 (its limit as u -> -infinity) if it stays below.  Returns -inf without
        computing when ``above`` >= 1e6 |Y(s0)|, which the tail cannot reach: along it (backwards)
        the Lyapunov norm |L^T xi| of :class:`tendril.numerics.manifold.Chart` decreases, so there
        |Y| <= |L^T| |L^-T| |Y(s0)|, and |L^T| |L^-T| stayed below 2.3e3 over 3000 random helices of the
        whole valid parameter range (stiffness ratios 1e-6 to 1e6, kappa from 1e-8 K).

        In closed form (Au = a I + B with B^2 = d I, as :func:`tendril.numerics.kernels.expm2`):
        y(t) = e^{at} (p C(t) + q S(t)), p = c.xi, q = c.B xi; for d < 0 the last maximum before t = 0
        of R e^{at} cos(w t - phi), for d > 0 the one critical point of a sum of two exponentials;
        sampled and refined where d is too small to tell the two apart."""
        Y0 = self.core.Y[0]
        y0 = math.sqrt(float(Y0 @ Y0))
        if above >= 1e6 * y0:  # the usual overshoot of a perversion
            return -math.inf
        A, c, xi = self.sub.Au, self.sub.Qu[q], self.xi
        a = 0.5 * float(A[0, 0] + A[1, 1])
        B = A - a * np.eye(2)
        d = float(B[0, 0] ** 2 + B[0, 1] * B[1, 0])
        p, qq = float(c @ xi), float(c @ (B @ xi))
        if d < -1e-10 * a * a:  # y = R e^{at} cos(w t - phi): maxima at w t - phi = atan(a/w) + 2 m pi
            w = math.sqrt(-d)
            R, phi = math.hypot(p, qq / w), math.atan2(qq / w, p)
            th0 = math.atan(a / w)
            m = math.floor((-phi - th0) / (2 * math.pi))
            t = (th0 + 2 * m * math.pi + phi) / w
            best = R * math.exp(a * t) * math.cos(th0)
        elif d > 1e-10 * a * a:  # y = al e^{l1 t} + be e^{l2 t}, l1 > l2 > 0
            r = math.sqrt(d)
            al, be, l1, l2 = 0.5 * (p + qq / r), 0.5 * (p - qq / r), a + r, a - r
            z = -be * l2 / (al * l1) if al != 0.0 else -1.0
            best = -math.inf
            if z > 0.0:
                t = math.log(z) / (l1 - l2)
                if t <= 0.0:
                    best = al * math.exp(l1 * t) + be * math.exp(l2 * t)
        else:
            best = self._tail_sup_sampled(c)
        return max(best, p, 0.0)

    def _tail_sup_sampled(self, c: NDArray) -> float:
        """max over t <= 0 of c . exp(Au t) xi, sampled on [-40/Re(lambda_slow), 0] (uniformly over the
        last four periods of the fastest rate, geometrically beyond) and refined at the best sample."""
        from scipy.optimize import minimize_scalar  # not at import time: keeps `import tendril` light

        A = self.sub.Au
        ev = np.linalg.eigvals(A)
        slow, fast = float(np.min(ev.real)), float(np.max(np.abs(ev)))
        span = 40.0 / slow
        near = min(span, 8.0 * math.pi / fast)
        t = np.unique(np.concatenate([np.linspace(-near, 0.0, 257), -np.geomspace(near, max(span, near), 257)]))

        def y(x: NDArray) -> NDArray:
            return kn.linear_flow(A, self.xi, np.ascontiguousarray(x, dtype=float)) @ c

        v = y(t)
        i = int(np.argmax(v))
        best = float(v[i])
        if 0 < i < t.size - 1:
            r = minimize_scalar(lambda x: -float(y(np.array([x]))[0]), bounds=(t[i - 1], t[i + 1]), method="bounded",
                                options={"xatol": 1e-12 * max(1.0, abs(t[i]))})
            best = max(best, -float(r.fun))
        return best

    def tail_integral(self) -> NDArray:
        """int_{-inf}^{s0} (X - X+) du = Qu Au^{-1} xi: the exact integral of the linear tail."""
        return self.sub.Qu @ self.tail_moment()

    def tail_moment(self) -> NDArray:
        """Au^{-1} xi (E^u coordinates of the tail's integral), by Cramer's rule for the 2 x 2 Au
        (anti-stable: det Au > 0, :func:`tendril.numerics.manifold.make_chart`)."""
        (a, b), (c, d) = self.sub.Au.tolist()
        x0, x1 = self.xi.tolist()
        det = a * d - b * c
        return np.array([(d * x0 - b * x1) / det, (a * x1 - c * x0) / det])


def quintic_hermite(y0: NDArray, d0: NDArray, e0: NDArray, y1: NDArray, d1: NDArray, e1: NDArray,
                    h: NDArray, t: NDArray) -> NDArray:
    """Quintic Hermite interpolant with values y, first d and second e derivatives at both ends of
    steps of length h, at fractions t in [0, 1] (arrays broadcast over the last axis)."""
    t = t[..., None]
    h = h[..., None]
    t2, t3 = t * t, t * t * t
    t4, t5 = t3 * t, t3 * t2
    H0 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    H1 = t - 6 * t3 + 8 * t4 - 3 * t5
    H2 = 0.5 * (t2 - 3 * t3 + 3 * t4 - t5)
    H3 = 10 * t3 - 15 * t4 + 6 * t5
    H4 = -4 * t3 + 7 * t4 - 3 * t5
    H5 = 0.5 * (t3 - 2 * t4 + t5)
    return H0 * y0 + h * H1 * d0 + h * h * H2 * e0 + H3 * y1 + h * H4 * d1 + h * h * H5 * e1
