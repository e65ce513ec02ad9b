"""The perversion: the heteroclinic orbit X+ -> X- of (26)-(31) joining the two asymptotic helices
of opposite handedness (sections 3.2 and 7; docs/errata.md #9, 31, 32).

:func:`solve_perversion` computes the half orbit from X+ to the symmetry point s = 0, where
F = (0, 0, +T) (docs/errata.md #31: the crossing with F3 = -T is a different connection and is rejected);
the other half follows from the reversibility R1 (32): X(s) = R1 X(-s).

Methods (``method=``):

* ``"shooting"``: reversible shooting from the 2-D unstable manifold of X+ to Fix(R1)
  (:mod:`tendril.shooting`): fast, but above T* the unstable rates are real and the label of the
  orbit is resolved only to about 3e-14 (delta/epsilon)^(rho2/rho1 - 1), which exceeds the
  tolerance as T -> K^2/Gamma (docs/numerics.md).  It then raises :class:`ConvergenceError` at once.
* ``"collocation"``: Gauss collocation of the half-orbit boundary value problem with projection
  and level-set conditions (:mod:`tendril.collocation`); no conditioning limit, but it needs an
  initial orbit, taken from shooting where shooting works and otherwise by continuation from there.
* ``"auto"`` (default): shooting where its resolution bound is below tol/100 (everywhere below T*
  and a little above it), collocation elsewhere; if the first choice fails the other is tried, so
  ``auto`` fails only where both do.

Units.  The problem is scale-invariant (docs/errata.md #2: {lambda^2 F(lambda s), lambda kappa(lambda s)} solves it
for the intrinsic curvature lambda K), so every orbit is computed for the rod with K = 1 at the tension
T/K^2 and mapped back (s -> s/K, F -> K^2 F, kappa -> K kappa): success, cost and accuracy do not
depend on K.  ``tol``, the diagnostics and the state distance of the width are in these scale-free
units (F/K^2, kappa/K), which are the scaled state itself for the paper's K = 1.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, check_choice, check_real
from ..helices.equilibria import (
    Helix,
    SpectrumRange,
    asymptotic_helix,
    require_unstable_manifold,
    spectrum_ranges,
)
from ..model.kirchhoff import R1
from ..model.rod import Rod, check_rod
from ..model.solution import arclength
from ..numerics import shooting as _shooting
from ..numerics.collocation import SAFETY, collocate_half_orbit, mesh_step
from ..numerics.dense import HalfOrbit, linear_tail
from ..numerics.shooting import (
    NUMERICAL_ERRORS,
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
from .vocabulary import FAMILY_COLUMNS, json_safe, labelled

if TYPE_CHECKING:  # the continuation layer loads where a solve continues (0.025 s of a first solve)
    from ..continuation import Failure

__all__ = ["Perversion", "PerversionDiagnostics", "solve_perversion", "continue_perversion", "METHODS",
           "WIDTH_FRACTION", "TOL_RANGE", "check_tol"]

METHODS = ("auto", "shooting", "collocation")

#: The width counts the arclength where |X(s) - X+-| exceeds this fraction of |X+ - X-|, the state
#: distance taken in the scale-free units (F/K^2, kappa/K) (module docstring).
WIDTH_FRACTION = 0.01

#: Valid range of ``tol``: below 1e-13 the orbit is not resolved in double precision (Newton's
#: corrections and the shooting residual stall at a few 1e-16 times the condition of the problem);
#: above 1e-4 the linearised tails (start distance 1e-9) and the predictors are no longer the
#: accuracy-limiting parts, so the result would not be as accurate as claimed.
TOL_RANGE = (1e-13, 1e-4)

#: Shooting tolerance of an anchor orbit when tol is below it: near T* the shooting residual F2 has
#: a floor of a few 1e-13 (the unstable pair is nearly real); the anchor then only starts the
#: continuation, whose members are computed by collocation to tol.
ANCHOR_TOL = 1e-11

#: Longest linear tail ln(1e-2 |X+ - X-| / 1e-9)/rho1 (in units where K = 1) of a half orbit that
#: collocation is asked for.  Towards K^2/Gamma rho1 -> 0 and the orbit grows like 1/rho1; the
#: Newton corrections of the collocation then stagnate at a noise floor (rounding amplified along
#: the orbit) that grows with its length and passes 1e-2 tol = 1e-12 at a tail of ~4.5e4 (K = 1,
#: Lambda = 1, Gamma = 0.75: kappa ~ 1.4e-8, 1 - T Gamma/K^2 ~ 1e-8); the continuation there from
#: the anchor takes a minute before it fails.  Beyond this the solve fails at once.
MAX_TAIL = 3e4

#: Smallest |X+ - X-| (units K = 1) for which an orbit is computed: 1e3 times the start distance
#: START_DISTANCE, so that the core (|X - X+| > 1e-3 |X+ - X-|) is separated from the linear tails
#: (for K = 1, Lambda = 1, Gamma = 0.75 this is kappa < 1e-12 near K^2/Gamma, T < 4e-7 towards 0).
MIN_DELTA = 1e-6


def check_tol(tol: Any) -> float:
    """``tol`` as a float if 1e-13 <= tol <= 1e-4 (:data:`TOL_RANGE`), else :class:`ParameterError`."""
    return check_real("tol", tol, lo=TOL_RANGE[0], hi=TOL_RANGE[1], lo_closed=True, hi_closed=True,
                      why=" (the target accuracy of the orbit in the scale-free state (F/K^2, kappa/K); below "
                          "1e-13 double precision does not resolve it)")


@immutable
@dataclass(frozen=True)
class PerversionDiagnostics:
    """How the orbit was computed and how good it is, in the scale-free units (F/K^2, kappa/K) of
    ``tol`` (the values of the same orbit for K = 1, module docstring).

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

    ``rod`` and ``helix`` are those the half orbit (``sub``, ``s``, ``Y``) was computed for; the
    solvers compute it for the rod with K = 1 and give the result for the user's rod by
    :meth:`_rescaled` (module docstring), which maps every output: arclengths by 1/K, forces by K^2,
    curvatures by K.
    """

    def __init__(self, rod: Rod, helix: Helix, sub: Subspaces, s: NDArray, Y: NDArray, *, method: str,
                 iterations: int, time_s: float, tol: float, error_estimate: float = math.nan,
                 label: float | None = None, rtol: float | None = None) -> None:
        self.rod = rod
        self._shot_label = label
        self._shot_rtol = rtol  # the integration tolerance of the shot, when the nodes are a shot's
        self.helix = helix
        # the computed (unit) orbit and the scale K of this result relative to it
        self._urod, self._uhelix, self._k = rod, helix, 1.0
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

    def _rescaled(self, rod: Rod, helix: Helix, time_s: float | None = None) -> Perversion:
        """This orbit for ``rod`` with the same Lambda, Gamma and K = k K_unit, ``helix`` its asymptotic
        helix at the tension k^2 T (docs/errata.md #2): the stored unit orbit is shared, outputs are mapped."""
        out = object.__new__(Perversion)
        out.__dict__.update({k: v for k, v in self.__dict__.items() if k in _SHARED})
        out.rod, out.helix, out._k = rod, helix, rod.K / self._urod.K
        out.diagnostics = self.diagnostics if time_s is None else replace(self.diagnostics, time_s=float(time_s))
        return out

    def _to_user(self, Yu: NDArray) -> NDArray:
        """Deviations of the unit orbit in this rod's units: F by k^2, kappa by k."""
        k = self._k
        return Yu if k == 1.0 else Yu * np.array([k * k, k * k, k * k, k, k, k])

    # -- basic data -------------------------------------------------------------------------

    @property
    def s_core(self) -> float:
        """Half-length of the computed core [-s_core, s_core]; beyond it the tails are linear."""
        return -float(self._s[0]) / self._k

    @property
    def symmetry_point(self) -> NDArray:
        """X(0) = (0, 0, T, kappa1(0), kappa2(0), 0), on Fix(R1) (docs/errata.md #31)."""
        return self.helix.state + self._to_user(self._Y[-1])

    @property
    def nodes(self) -> tuple[NDArray, NDArray]:
        """(s, X) at the computed nodes of the half orbit s in [-s_core, 0]."""
        if self._k == 1.0:
            return self._s, self.helix.state + self._Y
        s, X = self._s / self._k, self.helix.state + self._to_user(self._Y)
        s.setflags(write=False)
        X.setflags(write=False)
        return s, X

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
        out[left] = self.helix.state + self._deviation(x[left])
        out[~left] = R1(self.helix.state + self._deviation(-x[~left]))
        return out[0] if s.ndim == 0 else out.reshape(s.shape + (6,))

    def deviation(self, u: ArrayLike) -> NDArray:
        """X(u) - X+ for u <= 0, shape (n, 6), with full relative precision in the tail
        (:class:`ParameterError` for u > 0 or not finite)."""
        return self._deviation(np.atleast_1d(np.asarray(u, dtype=float)))

    def _deviation(self, u: NDArray) -> NDArray:
        return self._to_user(self._half(u if self._k == 1.0 else self._k * u))

    # -- summary quantities -----------------------------------------------------------------

    @functools.cached_property
    def _summary(self) -> tuple[float, float, NDArray, NDArray]:
        """(u_cross, top, exact, gauss) of :func:`tendril._kernels.hermite_summary` for the core
        polynomials of the unit orbit (width threshold WIDTH_FRACTION |X+ - X-| in the scale-free
        units; :meth:`tendril.numerics.dense.Dense.summary`)."""
        h = self._uhelix
        thr = WIDTH_FRACTION * float(np.linalg.norm(h.state - h.state_minus))
        return self._half.core.summary(thr)

    @property
    def width(self) -> float:
        """Arclength over which |X(s) - X+-| > WIDTH_FRACTION |X+ - X-| (X+ for s < 0, X- for
        s > 0): the "1 % state-distance measure" of docs/numerics.md, with the state distance in the
        scale-free units (F/K^2, kappa/K) so that width K does not depend on K (for K = 1 the scaled
        state itself); twice the outermost such s (the crossing bracketed on the nodes and interval
        midpoints, then located on the interpolant)."""
        return -2.0 * float(self._summary[0]) / self._k

    @functools.cached_property
    def width_smooth(self) -> float:
        """Width from the decay rate: twice the |s| at which the envelope A exp(sigma (s - s0)) of the
        linearised tail X - X+ = Qu exp(Au (s - s0)) xi (its slowest mode: sigma the real part of
        the slowest unstable eigenvalue, A the largest singular value of its real and imaginary
        parts) reaches WIDTH_FRACTION |X+ - X-|, in the scale-free units of :attr:`width`.  It
        varies smoothly with the tension where :attr:`width` jumps by whole turns of the tail's
        oscillation; it is not defined at T* itself (the two modes merge there: NaN).

        In closed form for the 2 x 2 matrix Au (Qu is orthonormal, so A is that of the mode in E^u
        coordinates): for a complex pair sigma +- i b, exp(Au t) xi = e^(sigma t) (xi cos bt +
        (Au - sigma) xi sin(bt)/b), A = the largest singular value of [xi, (Au - sigma) xi / b]; for
        real rates sigma < sigma', the mode is the spectral projection (Au - sigma') xi / (sigma - sigma')."""
        (a, b), (c, d) = self._half.sub.Au.tolist()
        xi = self._half.xi
        half = 0.5 * (a + d)
        disc = 0.25 * (a - d) ** 2 + b * c  # (difference of the eigenvalues / 2)^2
        if disc == 0.0:
            return math.nan
        if disc < 0.0:
            sigma, om = half, math.sqrt(-disc)
            y0, y1 = ((a - half) * xi[0] + b * xi[1]) / om, (c * xi[0] + (d - half) * xi[1]) / om
            fro = xi[0] ** 2 + xi[1] ** 2 + y0 ** 2 + y1 ** 2
            det = xi[0] * y1 - xi[1] * y0
            A = math.sqrt(0.5 * (fro + math.sqrt(max(fro * fro - 4.0 * det * det, 0.0))))
        else:
            r = math.sqrt(disc)
            sigma, other = half - r, half + r
            A = math.hypot((a - other) * xi[0] + b * xi[1], c * xi[0] + (d - other) * xi[1]) / (2.0 * r)
        h = self._uhelix
        thr = WIDTH_FRACTION * float(np.linalg.norm(h.state - h.state_minus))
        u = self._half.s0 + math.log(thr / A) / sigma
        return -2.0 * u / self._k

    def _axial_returns(self, s: NDArray) -> bool:
        """Whether z(s) - z(0) (:meth:`_axial_advance`) is <= 0 at a point of the ascending grid
        ``s`` >= 0 from s[2] on, or at a node of the core in (0, s[-1]] (where z is exact: a stricter
        test), for :func:`tendril.geometry.thickness.core_self_intersects`.  Between the nodes z is
        evaluated only where it can decrease: not on a core interval where the lower bound
        F3(X+) + c0 - sum_r>0 |c_r| of the F3 polynomial (over t in [0, 1]) is positive, since there z
        increases with s and its least value is at the interval's node nearer s = 0, which is tested
        (the core in one compiled pass, :meth:`tendril.numerics.dense.Dense.axial_returns`)."""
        s = np.asarray(s, dtype=float)[2:]
        if s.size == 0:
            return False
        core = self._half.core
        u = -self._k * s
        h3 = self._uhelix
        hit, unsafe0 = core.axial_returns(float(h3.state[2]), u)
        if hit:
            return True
        # the linear tail, where F3 >= F3(X+) - sup |Y|: z increases if that is positive (and the
        # first core interval, whose polynomial the grid below the core would otherwise be tested on)
        tail = u < core.s[0]
        if not np.any(tail) or not (unsafe0 or h3.state[2] <= self._tail_bound()):
            return False
        return bool(np.any(self._axial_advance(s[tail]) <= 0.0))

    def _tail_bound(self) -> float:
        """An upper bound of |X - X+| = |exp(Au t) xi| over the linear tail t <= 0 (Qu orthonormal), in
        closed form for the 2 x 2 Au: |xi| + |(Au - sigma) xi| / b for a complex pair sigma +- i b
        (see :attr:`width_smooth`), |P xi| + |P' xi| for real rates (P, P' the spectral projections);
        inf where the two rates coincide."""
        (a, b), (c, d) = self._half.sub.Au.tolist()
        x0, x1 = self._half.xi.tolist()
        half = 0.5 * (a + d)
        disc = 0.25 * (a - d) ** 2 + b * c
        if disc == 0.0:
            return math.inf
        r = math.sqrt(abs(disc))
        y0, y1 = (a - half) * x0 + b * x1, c * x0 + (d - half) * x1  # (Au - half) xi
        if disc < 0.0:
            return math.hypot(x0, x1) + math.hypot(y0, y1) / r
        # P = (Au - sigma') / (sigma - sigma'), P' = I - P, with sigma, sigma' = half -+ r
        p0, p1 = 0.5 * (x0 - y0 / r), 0.5 * (x1 - y1 / r)
        return math.hypot(p0, p1) + math.hypot(x0 - p0, x1 - p1)

    def _axial_parts(self) -> tuple[NDArray, NDArray]:
        """(a, R): the coefficients a[i, r] = c[i, r]/(r + 1) over t of the antiderivative of the core's
        F3 polynomials (component 2 of the deviation), and R[j] = int_{s_j}^0 Y2 at the nodes."""
        core = self._half.core
        m = core.coef.shape[1]
        a = core.coef[:, :, 2] / np.arange(1, m + 1)
        return a, np.append(np.cumsum((np.diff(core.s) * a.sum(axis=1))[::-1])[::-1], 0.0)

    def _axial_advance(self, s: NDArray) -> NDArray:
        """z(s) - z(0) = int_0^s F3/T for s >= 0 (d3.e3 = F3/T, e3 = F/|F|; F3 is even in s), by exact
        integration of the core's interpolating polynomials (component F3) and, beyond the core, of
        its linear tail (int_u^s0 Qu exp(Au (x - s0)) xi dx = Qu Au^-1 (xi - exp(Au (u - s0)) xi))."""
        core, k, half = self._half.core, self._k, self._half
        u = -k * np.asarray(s, dtype=float)  # unit arclengths on the left half
        c = core.s
        h = np.diff(c)
        a, R = self._axial_parts()
        i = np.minimum(np.maximum(np.searchsorted(c, u, side="right") - 1, 0), c.size - 2)
        t = (u - c[i]) / h[i]
        ai = a[i]
        v = ai[:, -1]
        for r in range(a.shape[1] - 2, -1, -1):
            v = v * t + ai[:, r]
        Y2 = R[i] - h[i] * v * t  # int_u^0 Y2 on the core
        out = u < c[0]
        if np.any(out):
            eta = half.tail_moment()
            Y2[out] = R[0] + float(half.sub.Qu[2] @ eta) - linear_tail(half.sub, eta, u[out] - c[0])[:, 2]
        h3 = self._uhelix
        return (h3.state[2] * -u + Y2) / (h3.tension * k)

    @functools.cached_property
    def _self_intersecting(self) -> bool:
        """Whether the centerline passes through itself (:func:`tendril.geometry.thickness.core_self_intersects`)."""
        from ..geometry.thickness import core_self_intersects  # scipy.spatial: on first use

        return core_self_intersects(self)

    @property
    def max_twist_density(self) -> float:
        """Supremum of kappa3 along the orbit (the overshoot of the twist density beyond tau where there
        is one): the largest of the maximum over the core, the supremum over its linear tail and the
        asymptotic value tau, which is approached but not attained when kappa3 stays below tau (above
        T*, where the tails are monotone)."""
        core = float(self._summary[1])
        top = max(core, self._half.tail_sup(5, above=core), 0.0)
        return float(self.helix.state[5] + self._k * top)

    @functools.cached_property
    def max_curvature(self) -> float:
        """Supremum of the curvature sqrt(kappa1^2 + kappa2^2) along the orbit (6): the largest of its
        maximum over the core (on the interpolant), over the linear tail, and the asymptotic kappa
        (approached, not attained, where the curvature stays below it)."""
        from scipy.optimize import minimize_scalar  # not at import time

        h, core = self._uhelix, self._half.core
        m = 8
        u = (core.s[:-1, None] + (core.s[1:] - core.s[:-1])[:, None] * np.arange(m)[None, :] / m).ravel()
        u = np.append(u, core.s[-1])

        def curv(x: NDArray) -> NDArray:
            X = h.state + core(x)
            return np.hypot(X[:, 3], X[:, 4])

        c = curv(u)
        i = int(np.argmax(c))
        best = float(c[i])
        lo, hi = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
        if hi > lo:
            r = minimize_scalar(lambda x: -float(curv(np.array([x]))[0]), bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-10 * max(1.0, abs(lo))})
            best = max(best, -float(r.fun))
        # in the tail |Y| <= 1e-9: the curvature is kappa + Y3 to first order (Y4 enters squared, ~1e-18)
        tail = h.curvature + self._half.tail_sup(3, above=best - h.curvature)
        return self._k * max(best, tail, h.curvature)

    @functools.cached_property
    def _half_integrals(self) -> tuple[NDArray, NDArray]:
        """(int_{-inf}^0 (X - X+) ds, int_0^inf (X - X-) ds) of the unit orbit: the left half by exact
        integration of the interpolating polynomials, the right half, X(s) = R1 X(-s), by Gauss
        quadrature of them (5 points per interval, exact for them), each plus the exact integral of
        its linear tail."""
        _, _, exact, gauss = self._summary
        tail = self._half.tail_integral()
        h = self._uhelix
        shift = -float(self._s[0]) * (R1(h.state) - h.state_minus)  # 0: R1 X+ = X-
        return exact + tail, R1(gauss + tail) + shift

    @property
    def total_twist(self) -> float:
        """Integral of kappa3 over the whole line, net of the helices' +-tau (over any symmetric
        interval beyond the core the helix parts cancel): 0 by the R1 symmetry; computed, not assumed,
        as the sum of both half-line quadratures (dimensionless: the same for every K)."""
        left, right = self._half_integrals
        return float(left[5] + right[5])

    @property
    def length_excess(self) -> float:
        """Axial length of the perverted rod minus that of a plain helix of the same arclength:
        the integral of d3.e3 - tau/lambda = (F3 - F3(X+-))/T over the whole line (e3 = F/|F|,
        so d3.e3 = F3/T; F3 = T tau/lambda on the helices, eq. (51))."""
        left, right = self._half_integrals
        return float((left[2] + right[2]) / self._uhelix.tension) / self._k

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
                        "width_smooth": self.width_smooth, "total_twist": self.total_twist, "length_excess": self.length_excess,
                        "max_kappa3": self.max_twist_density, "s_core": self.s_core,
                        "self_intersecting": self._self_intersecting},
            "diagnostics": {"method": d.method, "iterations": d.iterations, "time_s": d.time_s, "tol": d.tol,
                            "drift": d.first_integral_drift, "end_distance": d.end_distance,
                            "connection_residual": d.connection_residual, "error_estimate": d.error_estimate},
        }

    def record(self) -> dict[str, Any]:
        """The flat row of this perversion in the family table (:data:`FAMILY_COLUMNS`)."""
        flat = {k: v for sec in self.sections().values() for k, v in sec.items()}
        return {k: flat[k] for k in FAMILY_COLUMNS}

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


#: attributes of a Perversion shared by its rescaled copies (:meth:`Perversion._rescaled`)
_SHARED = ("_shot_label", "_shot_rtol", "_urod", "_uhelix", "_sub", "_half", "_s", "_Y", "_label", "_summary",
           "_half_integrals")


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
    ``tol``: target accuracy of the orbit (absolute, in the scale-free state (F/K^2, kappa/K), which is
    the scaled state for K = 1), 1e-13 <= tol <= 1e-4 (:data:`TOL_RANGE`).

    Raises :class:`ParameterError` for T outside (0, K^2/Gamma), Gamma >= 4/3 or tau0 != 0, or where
    the spectrum at the asymptotic helix is 'imaginary' (X+ has no unstable manifold, so no
    connection with exponential tails exists; the message gives the tensions where one can), and
    :class:`ConvergenceError` (with the numbers and its :class:`tendril.Status`) when the tolerance
    cannot be met; with ``throw=False`` that failure is returned instead, as a
    :class:`tendril.continuation.Failure` (the tension, the Status and the reason).
    """
    check_rod(rod)
    method = check_choice("method", method, METHODS)
    tol = check_tol(tol)
    helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
    try:
        return continue_perversion(rod, helix, [], method=method, tol=tol)
    except ConvergenceError as e:
        if throw:
            raise
        from ..continuation import Failure

        return Failure(helix.tension, e.status, str(e))


def continue_perversion(rod: Rod, helix: Helix, previous: Sequence[tuple[float, Perversion]], *,
                        parameter: float | None = None, method: str = "auto", tol: float = 1e-10) -> Perversion:
    """The perversion at ``helix`` predicted from ``previous`` = [(parameter value, Perversion), ...]
    (neighbouring solutions along a continuation, most recent last; empty: from scratch).

    ``parameter`` is this member's value of the continued parameter (the predictor extrapolates in
    it); the default is the asymptotic curvature.  ``method`` and ``tol`` as for
    :func:`solve_perversion`.  The orbit is computed for the rod with K = 1 (module docstring).

    Raises :class:`ParameterError` where X+ has no unstable manifold (the spectrum at the helix is
    'imaginary': no connection with exponential tails exists there) and :class:`ConvergenceError`
    when no orbit meets ``tol``."""
    check_rod(rod)
    if not isinstance(helix, Helix):
        raise ParameterError(f"helix = {helix!r} is not a tendril.Helix; make one with asymptotic_helix(rod, T)")
    method = check_choice("method", method, METHODS)
    tol = check_tol(tol)
    rod.require_perversion_regime("a perversion")
    require_unstable_manifold(rod, helix, "a perversion")
    p = helix.curvature if parameter is None else check_real("parameter", parameter)
    t0 = time.perf_counter()
    urod, uhelix = _unit(rod, helix)
    pv = _continue(urod, uhelix, previous, p, method, tol, t0)
    return pv if urod is rod else pv._rescaled(rod, helix)


@functools.lru_cache(maxsize=32)
def _unit_rod(rod: Rod) -> Rod:
    """``rod`` in units where K = 1 (lengths times K, docs/errata.md #2)."""
    return Rod(K=1.0, Lambda=rod.Lambda, Gamma=rod.Gamma, tau0=rod.tau0 / rod.K)


def _unit(rod: Rod, helix: Helix) -> tuple[Rod, Helix]:
    """(rod, helix) in units where K = 1: the rod of :func:`_unit_rod` and its helix at the curvature
    kappa/K where kappa <= K/2, else at the tension T/K^2 (each well conditioned there: kappa near
    K^2/Gamma, where T loses its digits, T towards T = 0, where kappa does)."""
    K = rod.K
    if K == 1.0:
        return rod, helix
    urod = _unit_rod(rod)
    try:
        if helix.curvature <= 0.5 * K:
            return urod, asymptotic_helix(urod, kappa=helix.curvature / K)
        return urod, asymptotic_helix(urod, helix.tension / (K * K))
    except ParameterError as e:
        raise ParameterError(f"tension = {helix.tension:.12g} (kappa = {helix.curvature:.12g}) is out of range for "
                             f"K = {K:.6g}: in units where K = 1 it is T/K^2 = {helix.tension / (K * K):.6g}, "
                             f"kappa/K = {helix.curvature / K:.6g} ({e})") from None


def _continue(rod: Rod, helix: Helix, previous: Sequence[tuple[float, Perversion]], p: float, method: str,
              tol: float, t0: float) -> Perversion:
    """:func:`continue_perversion` for a rod with K = 1 (``previous`` are of any K: their unit orbits
    are used)."""
    delta = float(np.linalg.norm(helix.state - helix.state_minus))
    if not delta > MIN_DELTA:
        raise ConvergenceError(
            f"no perversion at T = {helix.tension:.12g} (kappa = {helix.curvature:.6g}, units K = 1): the helices X+ "
            f"and X- are only |X+ - X-| = {delta:.3g} apart, not large against the start distance "
            f"{_shooting.START_DISTANCE:g} of the computed orbit from X+ (valid: above {MIN_DELTA:g}); the tails' "
            "linearisation would not be accurate to tol. "
            + ("Near K^2/Gamma use tendril.approximate_perversion (sections 4-6)" if helix.curvature < 0.5 * rod.K
               else "Towards T = 0 the core also grows like 1/T: use a larger tension"))
    try:
        sub = fixed_point_subspaces(rod, helix)
    except NUMERICAL_ERRORS as e:
        raise ConvergenceError(f"no perversion at T = {helix.tension:.12g} (kappa = {helix.curvature:.6g}): the "
                               f"unstable subspace of X+ could not be formed ({type(e).__name__}: {e})") from None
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
        except NUMERICAL_ERRORS as e:  # a floating-point failure is a failed solve, with its reason
            errors.append(f"{m}: {type(e).__name__} ({e}) in a shot or a Newton step")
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
        # the finest rescan and the fine scan of find_connections (~1500 shots) only where orbits are
        # short: as T -> 0 a shot integrates ~1e5 steps and more
        short = _slow_rate(helix) > 0.05
        if not anchored:
            _announce_long_solve(helix, sub)
        try:
            shot, it = shoot_from_scratch(rod, sub, chart, helix.tension, rtol=rtol, tol=tol,
                                          scans=SCRATCH_SCANS if short else SCRATCH_SCANS[:2])
        except ConvergenceError as scratch_error:
            found = _by_connection_scan(rod, helix, sub, chart, rtol, tol) if short else None
            if found is not None:
                shot, it = found
            elif anchored:
                raise scratch_error
            else:
                return _from_anchor(rod, helix, "shooting", tol, t0)
    return Perversion(rod, helix, sub, shot.s - shot.s[-1], shot.Y, method="shooting", iterations=it,
                      time_s=time.perf_counter() - t0, tol=tol, label=shot.label, rtol=rtol)


#: Half orbits longer than this (units K = 1) make a solve from scratch take seconds: it says so
#: (:func:`_announce_long_solve`).  Measured (benchmarks/perversion.py, 2-core machine): ~0.3 s at
#: a length of 2e4 (T = 1e-3), ~5 s at 2e5 (T = 1e-4), the cost growing like length^1.1.
LONG_ORBIT = 8e4


def _announce_long_solve(helix: Helix, sub: Subspaces) -> None:
    """One stderr line before a solve from scratch that will take more than ~2 s, saying why: the
    length of the half orbit ln(1/START_DISTANCE)/a (a the mean unstable rate at X+), which grows
    like 1/T as T -> 0."""
    a = 0.5 * float(sub.Au[0, 0] + sub.Au[1, 1])
    length = math.log(1.0 / _shooting.START_DISTANCE) / a if a > 0 else math.inf
    if not length > LONG_ORBIT:
        return
    seconds = 0.3 * (length / 2e4) ** 1.1
    try:
        sys.stderr.write(f"tendril: the perversion at T = {helix.tension:.6g} takes ~{seconds:.2g} s to solve from "
                         f"scratch: its half orbit is ~{length:.2g} long (the tail grows at the rate {a:.3g}, "
                         "like T), and each shot integrates all of it\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # stderr closed: nothing to tell
        pass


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
        ys = [pv._half(np.minimum(s * omega / _slow_rate(pv._uhelix), 0.0)) for _, pv in pts]
        return _extrapolate(ps, ys, p)

    # the core of the last orbit (beyond 1e-3 delta from X+) scaled to this tail rate, plus the
    # linear tail down to START_DISTANCE and a factor 10 of margin
    last = pts[-1][1]
    delta = float(np.linalg.norm(helix.state - helix.state_minus))
    core = -last._s[int(np.argmax(np.linalg.norm(last._Y, axis=1) >= 1e-3 * delta))]
    length = core * _slow_rate(last._uhelix) / omega + math.log(1e-2 * delta / _shooting.START_DISTANCE) / omega
    step = mesh_step(helix.rates, helix.spectrum) * _mesh_ratio(last, tol)
    _check_reach(helix)
    for _ in range(3):
        sol = collocate_half_orbit(rod, sub, guess, length=length, step=step, tol=tol)
        norms = np.linalg.norm(sol.Y, axis=1)
        if norms[0] <= _shooting.START_DISTANCE:
            break
        length += math.log(10 * norms[0] / _shooting.START_DISTANCE) / omega  # too short: extend the tail
    else:
        raise ConvergenceError(f"collocation: the orbit is still {norms[0]:.3g} from X+ at s = -{length:.6g}")
    j = int(np.argmax(norms > _shooting.START_DISTANCE)) - 1  # trim to the last node within START_DISTANCE
    return Perversion(rod, helix, sub, sol.s[j:], sol.Y[j:], method="collocation", iterations=sol.iterations,
                      time_s=time.perf_counter() - t0, tol=tol, error_estimate=sol.error_estimate)


def _mesh_ratio(last: Perversion, tol: float) -> float:
    """Mesh step of a collocation member relative to :func:`mesh_step`, carried over from the last
    collocation member (and made finer where its error estimate was near SAFETY tol), so that along
    a family the mesh refinement of :func:`collocate` is not repeated member after member."""
    d = last.diagnostics
    if d.method != "collocation" or last._s.size < 3:
        return 1.0
    ratio = float(last._s[-1] - last._s[-2]) / mesh_step(last._uhelix.rates, last._uhelix.spectrum)
    goal = SAFETY * tol
    if d.error_estimate > 0.5 * goal:
        ratio *= (0.5 * goal / d.error_estimate) ** 0.125
    return min(1.0, ratio)


def _check_reach(helix: Helix) -> None:
    """:class:`ConvergenceError` at once when the linear tail of the half orbit at ``helix`` (units
    K = 1) is longer than :data:`MAX_TAIL` (towards K^2/Gamma, where rho1 -> 0)."""
    tail = _tail_length(helix)
    if not tail <= MAX_TAIL:
        raise ConvergenceError(
            f"the half orbit at T = {helix.tension:.12g} (kappa = {helix.curvature:.6g}, in units where "
            f"K = 1) has a linear tail of ~{tail:.3g} (the slow unstable rate is rho1 = {_slow_rate(helix):.3g}), "
            f"longer than the {MAX_TAIL:g} within which the collocation's Newton corrections stay below the "
            "rounding noise that grows along the orbit (and shooting cannot resolve it above T*); this close to "
            "K^2/Gamma use the normal form (tendril.approximate_perversion, sections 4-6), whose error vanishes as "
            "mu -> 0, or a larger tol")


def _tail_length(helix: Helix) -> float:
    """ln(1e-2 |X+ - X-| / START_DISTANCE) / rho_slow: the linear tail of a half orbit at ``helix``."""
    delta = float(np.linalg.norm(helix.state - helix.state_minus))
    return math.log(1e-2 * delta / _shooting.START_DISTANCE) / _slow_rate(helix)


def _complex_range_text(rod: Rod, kappa: float) -> str:
    r = next(r for r in _ranges(rod) if r.curvature[0] <= kappa <= r.curvature[1])
    return f"T in ({r.tension[0]:.6g}, {r.tension[1]:.6g})"


@functools.lru_cache(maxsize=32)
def _ranges(rod: Rod) -> tuple[SpectrumRange, ...]:
    return spectrum_ranges(rod)


def _anchor_kappa(rod: Rod, kappa: float) -> float:
    """Asymptotic curvature, in the complex-spectrum range of ``kappa`` or the one next to it, from
    which the perversion at ``kappa`` is found by shooting without a guess: 1.5 times the range's
    lower end where that is comfortably inside it (for the paper's rods, complex from T* down to
    T = 0: 1.5 kappa(T*), at most K/2), else its middle."""
    ranges = _ranges(rod)
    i = next((j for j, r in enumerate(ranges) if r.curvature[0] <= kappa <= r.curvature[1]), len(ranges) - 1)
    if ranges[i].spectrum != "complex":  # a real range: its neighbours are complex (docs/errata.md #9)
        near = [j for j in (i - 1, i + 1) if 0 <= j < len(ranges) and ranges[j].spectrum == "complex"]
        i = min(near, key=lambda j: abs(math.log(kappa / math.sqrt(ranges[j].curvature[0] * ranges[j].curvature[1]))))
    lo, hi = ranges[i].curvature
    k = min(0.5 * rod.K, 1.5 * lo)
    return k if lo < k < hi else 0.5 * (lo + hi)


#: Ratio of the asymptotic curvatures of successive members on the path from the anchor (a failed
#: step is halved).
_ANCHOR_RATIO = 0.5


def _from_anchor(rod: Rod, helix: Helix, method: str, tol: float, t0: float) -> Perversion:
    """Continuation in kappa from the anchor (:func:`_anchor_kappa`) to ``helix``: geometric steps
    (ratio :data:`_ANCHOR_RATIO`), shooting while it resolves the connection, then ``method``; a
    failed step is halved (:func:`tendril.continuation.follow`).  Where
    shooting cannot meet ``tol`` at the anchor (tol < ANCHOR_TOL near T*), the anchor is shot to
    ANCHOR_TOL and the continuation goes on by collocation."""
    if method == "collocation" or helix.spectrum == "real":
        _check_reach(helix)  # before the path, which would take minutes to fail
    k_a, k_t = _anchor_kappa(rod, helix.curvature), helix.curvature
    n = max(2, math.ceil(abs(math.log(k_t / k_a)) / -math.log(_ANCHOR_RATIO)))
    h_a = asymptotic_helix(rod, kappa=k_a)
    tail_a = _tail_length(h_a)
    if not tail_a <= MAX_TAIL:
        raise ConvergenceError(
            f"no anchor within reach for T = {helix.tension:.12g} (kappa = {helix.curvature:.6g}, units K = 1): the "
            f"nearest tensions with a complex spectrum, where a perversion is found without a guess, lie in "
            f"{_complex_range_text(rod, k_a)}, and there (kappa = {k_a:.10g}) its tail is ~{tail_a:.3g} long "
            f"(rate {_slow_rate(h_a):.3g}), beyond the {MAX_TAIL:g} that shooting and the continuation from it "
            "handle in reasonable time")
    sub_a = fixed_point_subspaces(rod, h_a)
    path_method = "auto"
    try:
        anchor = _by_shooting(rod, h_a, sub_a, [], k_a, tol, t0, anchored=True)
    except ConvergenceError:
        if tol >= ANCHOR_TOL:
            raise
        anchor = _by_shooting(rod, h_a, sub_a, [], k_a, ANCHOR_TOL, t0, anchored=True)
        path_method = "collocation"
    # natural continuation (tendril.continuation.follow: a failed step is halved) in log(kappa), the
    # variable of the geometric path, in which both the labels and the orbits (their tails scaled by
    # the slow rate) change smoothly
    x_a, x_t = math.log(k_a), math.log(k_t)
    xs = np.linspace(x_a, x_t, n + 1)
    its = anchor.diagnostics.iterations

    def solve(x: float, previous: list[tuple[float, Perversion]]) -> Perversion:
        nonlocal its
        if x == x_a:
            return anchor
        final = x == x_t
        hk = helix if final else asymptotic_helix(rod, kappa=math.exp(x))
        m = (path_method if method == "auto" else method) if final else path_method
        member = _continue(rod, hk, previous[-4:], x, m, tol, t0)
        its += member.diagnostics.iterations
        return member

    from ..continuation import follow

    members = follow(xs, solve, start=0 if x_a < x_t else n, chain=4, max_halvings=12)
    pv = members[-1]
    if not isinstance(pv, Perversion):  # pragma: no cover - follow raises with throw=True
        raise ConvergenceError(f"the continuation from the anchor failed: {pv}")
    d = pv.diagnostics
    return Perversion(rod, helix, pv._sub, pv._s, pv._Y, method=d.method, iterations=its,
                      time_s=time.perf_counter() - t0, tol=tol, error_estimate=d.error_estimate,
                      label=pv._shot_label, rtol=pv._shot_rtol)
