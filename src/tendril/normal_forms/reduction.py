"""Numbers of the centre-manifold reduction and normal forms (sections 4-6) and the approximate
perversions they give near the critical tension K^2/Gamma (sections 5.1-5.2).

The coefficients are plain NumPy functions generated from the SymPy derivation
(:mod:`tendril.normal_forms.symbolic`, committed as ``_generated``); this module never imports
SymPy.  An approximate perversion is the heteroclinic orbit of the reduced system, mapped back to
the Kirchhoff variables as in docs/numerics.md ("Normal form back to physical variables"):

1. the normal-form solution C = (mu, x, y); for the general orbit (117) W = C + P(C) with P of
   (114) (for the symmetric orbit (109)-(112) of the centre-manifold equations, W = C);
2. (y4, y5) = H(W) of (97); 3. X = S Y of (93): kappa3 = x, kappa2 = -(Gamma/K) y,
   kappa1 = y4 + y5, F2 = (K/sqrt(Gamma)) (y5 - y4);
4. F3 and F1 from the first integrals with the exact I1 (53) of the helices and I3 = 0:
   F3 = (I1 - kappa1^2 - Lambda kappa2^2 - Gamma kappa3^2)/2, F1 = -(Lambda F2 kappa2 + Gamma F3 kappa3)/(kappa1 - K).

The orbit runs from X+ (torsion +tau) at s -> -infinity to X- at s -> +infinity, symmetric
point at s = 0, as the exact :class:`tendril.perversion.Perversion`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, cast

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, check_choice, check_real
from ..helices.equilibria import Helix, asymptotic_helix
from ..model.kirchhoff import first_integrals, rhs
from ..model.rod import Rod, check_rod
from ..model.solution import arclength
from ..orbits.base import RodOrbit
from . import _generated as _gen

__all__ = ["NormalFormCoefficients", "normal_form_coefficients", "ApproximatePerversion",
           "NormalFormDiagnostics", "approximate_perversion", "ConvergenceStudy", "convergence_study",
           "ORDERS"]

ORDERS = _gen.SECTION4_ORDERS
METHODS = ("auto", "symmetric", "normal-form")
_SIGMA_MAX = 19.0  # tanh(19) = 1 - 6e-17: beyond it the orbit is its fixed point to rounding


class _TerminalEvent(Protocol):
    """An event function of scipy.integrate.solve_ivp that ends the integration (``terminal``)."""

    terminal: bool

    def __call__(self, t: float, y: NDArray, /) -> float: ...


def _terminal(event: Callable[[float, NDArray], float]) -> _TerminalEvent:
    """Decorator: mark ``event`` terminal, the function attribute solve_ivp reads."""
    ev = cast(_TerminalEvent, event)
    ev.terminal = True
    return ev


def _peval(poly: dict, *v: float | NDArray) -> NDArray:
    """Evaluate a generated polynomial {exponents: coefficient} at the variables v."""
    out = np.zeros(np.broadcast(*v).shape)
    for exps, c in poly.items():
        term = np.full(out.shape, float(c))
        for vi, e in zip(v, exps, strict=True):
            if e:
                term = term * vi**e
        out = out + term
    return out


@immutable
@dataclass(frozen=True)
class NormalFormCoefficients:
    """The normal-form numbers of a rod (sections 4 and 6), from the generated SymPy results.

    Section 4: ``i1``, ``i2`` of (91) (docs/errata.md #18: 4K/sqrt(Gamma), 2(4 - Gamma)/(4 - 3 Gamma)) and
    the next terms ``i3``, ``i4``; ``alpha1``, ``beta1``, ``alpha2``, ``beta2`` of (100)-(104)
    (docs/errata.md #21: they need not be positive).  Section 6: ``alpha`` (130), ``beta`` (131,
    docs/errata.md #26).  ``psi_mu``, ``psi_mu2`` are the coefficients of psi (102) and ``psi6_mu``,
    ``psi6_mu2``, ``psi6_c5`` those of psi (132), as derived; the psi's are methods of mu.
    """

    K: float
    Lambda: float
    Gamma: float
    i1: float
    i2: float
    i3: float
    i4: float
    alpha1: float
    beta1: float
    alpha2: float
    beta2: float
    alpha: float
    beta: float
    psi_mu: float
    psi_mu2: float
    psi6_mu: float
    psi6_mu2: float
    psi6_c5: float

    def psi(self, mu: ArrayLike) -> NDArray | float:
        """psi of (102) with docs/errata.md #20: -(i1 mu + i2 mu^2)/(2 Lambda) (finite mu, else ParameterError)."""
        m = _finite("mu", mu)
        return _scalar(self.psi_mu * m + self.psi_mu2 * m * m)

    def psi6(self, mu: ArrayLike, c5: ArrayLike) -> NDArray | float:
        """psi of (132) with docs/errata.md #27: (2 mu K/sqrt(Gamma) + mu^2 + c5)/Lambda = (phi^2 - phi_c^2 + c5)/Lambda."""
        m, c = _finite("mu", mu), _finite("c5", c5)
        return _scalar(self.psi6_mu * m + self.psi6_mu2 * m * m + self.psi6_c5 * c)

    def psi_tilde(self, mu: ArrayLike, c5: ArrayLike = 0.0) -> NDArray | float:
        """psi~ of (134): psi = (alpha/beta) psi~, so psi~ = beta psi6(mu, c5)/alpha."""
        return _scalar(self.beta / self.alpha * np.asarray(self.psi6(mu, c5)))


def _scalar(a: NDArray) -> NDArray | float:
    return float(a) if np.ndim(a) == 0 else a


def _finite(name: str, x: ArrayLike) -> NDArray:
    """``x`` as a float array of finite numbers, else :class:`ParameterError` naming it."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {x!r} is not a number or an array of numbers; valid: finite numbers") from None
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} = {a[~np.isfinite(a)].ravel()[0]} is not finite; valid range: any finite number")
    return a


def normal_form_coefficients(rod: Rod) -> NormalFormCoefficients:
    """The coefficients of sections 4 and 6 for ``rod`` (needs Gamma < 4/3, tau0 = 0)."""
    check_rod(rod)
    rod.require_perversion_regime("the normal forms of sections 4-6")
    return _coefficients(rod.K, rod.Lambda, rod.Gamma)


@functools.lru_cache(maxsize=256)
def _coefficients(K: float, L: float, G: float) -> NormalFormCoefficients:
    c4 = _gen.section4_coefficients(K, L, G)
    c6 = _gen.section6_coefficients(K, L, G)
    f = {k: float(v) + 0.0 for k, v in c4.items()}  # + 0.0: no -0.0 at Lambda = 1
    return NormalFormCoefficients(
        K=K, Lambda=L, Gamma=G, i1=f["i1"], i2=f["i2"], i3=f["i3"], i4=f["i4"], alpha1=f["alpha1"],
        beta1=f["beta1"], alpha2=f["alpha2"], beta2=f["beta2"], alpha=float(c6["alpha"]),
        beta=float(c6["beta"]), psi_mu=f["psi_mu"], psi_mu2=f["psi_mu2"], psi6_mu=float(c6["psi6_mu"]),
        psi6_mu2=float(c6["psi6_mu2"]), psi6_c5=float(c6["psi6_c5"]),
    )


@functools.lru_cache(maxsize=64)
def _section4(order: int, K: float, L: float, G: float) -> tuple[dict, NDArray]:
    polys = getattr(_gen, f"section4_order{order}")(K, L, G)
    S = np.array(_gen.section4_basis(K, L, G), dtype=float)
    return polys, S


@immutable
@dataclass(frozen=True)
class NormalFormDiagnostics:
    """How well an approximate perversion solves the exact problem.

    ``torsion_error`` = |kappa3 - tau| and ``curvature_error`` = |curvature - kappa| of the
    normal-form fixed point mapped back against the exact helix X+; ``fixed_point_distance`` =
    |X_fp - X+|; ``residual`` = max |X' - g(X)| of (22) and ``I2_error`` = max |I2 - T^2| over the
    core |s| <= ``s_core`` (I1 and I3 hold exactly by construction, step 4).
    """

    torsion_error: float
    curvature_error: float
    fixed_point_distance: float
    residual: float
    I2_error: float
    s_core: float


class ApproximatePerversion(RodOrbit):
    """A normal-form approximation of the perversion at tension T, mapped back to X(s).

    Attributes: ``rod``, ``helix`` (the exact asymptotic helix X+- at this tension, for
    comparison), ``tension``, ``mu``, ``method`` ('symmetric' (109)-(112) or 'normal-form' (117)),
    ``order``, ``coefficients``, ``psi`` (of the normal form at this mu), ``x_star`` (its fixed
    point x = kappa3 ~ sqrt(psi/alpha) (108)), ``fixed_point`` / ``fixed_point_minus`` (the
    normal-form fixed points mapped back: the approximate X+, X-), ``decay_length`` (1/rate of
    approach to the helices; sqrt(2/psi) for (117)), ``s_core`` and ``diagnostics``.
    """

    def __init__(self, rod: Rod, mu: float, method: str, order: int) -> None:
        self.rod = rod
        self.helix: Helix = asymptotic_helix(rod, mu=mu)
        self.mu = mu
        self.method = method
        self.order = order
        self.coefficients = normal_form_coefficients(rod)
        self._polys, self._S = _section4(order, rod.K, rod.Lambda, rod.Gamma)
        self._I1 = float(self.helix.invariants[0])
        self.psi, self.x_star, self._r = self._reduced_orbit()
        self.decay_length = 1.0 / (self.x_star * float(self._r(self.x_star**2)))
        self._sigma = self._integrate_sigma()
        self.fixed_point = self._map_back(np.array(self.x_star), np.array(0.0))
        self.fixed_point_minus = self._map_back(np.array(-self.x_star), np.array(0.0))
        self.diagnostics = self._diagnose()

    # ------------------------------------------------------------------ the reduced orbit
    def _reduced_orbit(self) -> tuple[float, float, Callable[[ArrayLike], NDArray]]:
        """psi, x* and r(u) with dx/ds = (x^2 - x*^2) r(x^2) on the heteroclinic (x decreasing)."""
        mu, nf = self.mu, self._polys["nf"]
        if self.method == "symmetric":
            a, b = self.coefficients.alpha2, self.coefficients.beta2
            psi = float(self.coefficients.psi(mu))
            if not psi > 0:
                raise self._no_helix(psi)
            u_star = psi / a

            def r_sym(u: ArrayLike) -> NDArray:  # (112), docs/errata.md #22: y^2 = alpha (e^{bv} - 1 - bv)/b^2, v = u - u*
                return np.sqrt(a * _phi2(b * (np.asarray(u) - u_star)))

            return psi, math.sqrt(u_star), r_sym
        if set(nf[0]) != {(0, 0, 1)} or any(e[2] for e in nf[1]):
            raise RuntimeError("generated normal form is not x' = y, y' = x q(mu, x^2)")
        q = np.zeros(self.order)
        for (a_mu, bx, _), c in nf[1].items():
            q[(bx - 1) // 2] += float(c) * mu**a_mu
        psi = -q[0]
        qp = Polynomial(q)
        roots = [float(z.real) for z in np.asarray(qp.roots(), dtype=complex)
                 if abs(z.imag) <= 1e-12 * abs(z) and z.real > 0]
        if not psi > 0 or not roots:
            raise self._no_helix(psi)
        u_star = min(roots, key=lambda z: abs(z - psi / q[1]))  # the branch of (108)
        # y^2 = int_{u*}^{u} q(v) dv has a double root at u*: y^2 = (u - u*)^2 w(u)
        w_poly, _ = divmod(qp.integ(lbnd=u_star), Polynomial([-u_star, 1.0]) ** 2)
        if np.any(w_poly(np.linspace(0.0, u_star, 65)) <= 0):
            raise ParameterError(f"mu = {mu:.6g} is out of range for the order-{self.order} normal form: it has "
                                 "no heteroclinic orbit there; valid range: mu closer to 0 (T near K^2/Gamma)")

        def r_nf(u: ArrayLike) -> NDArray:
            return np.sqrt(w_poly(np.asarray(u)))

        return psi, math.sqrt(u_star), r_nf

    def _no_helix(self, psi: float) -> ParameterError:
        return ParameterError(
            f"mu = {self.mu:.6g} is out of range for the normal form: psi = {psi:.6g} <= 0, so it has no "
            f"helices; valid range: mu < 0 close to 0 (T close to K^2/Gamma = {self.rod.critical_tension:.6g})")

    def _integrate_sigma(self) -> Callable[[ArrayLike], NDArray]:
        """sigma(s) for x = -x* tanh(sigma): d sigma/ds = x* r(x*^2 tanh^2 sigma), sigma(0) = 0."""
        xs = self.x_star

        def f(_s: float, sig: NDArray) -> NDArray:
            t = np.tanh(np.minimum(sig, _SIGMA_MAX))
            return xs * self._r(xs * xs * t * t)

        @_terminal
        def stop(_s: float, sig: NDArray) -> float:
            return sig[0] - _SIGMA_MAX

        span = 10.0 * _SIGMA_MAX * self.decay_length
        sol = solve_ivp(f, (0.0, span), [0.0], method="DOP853", rtol=1e-13, atol=1e-15, events=stop,
                        dense_output=True)
        if sol.status != 1:
            raise ConvergenceError(f"the orbit integration did not reach sigma = {_SIGMA_MAX} by s = {span:.3g} "
                                   f"({sol.message}); the normal form is not valid at mu = {self.mu:.6g}, try mu "
                                   "closer to 0")
        self._s_core = float(sol.t_events[0][0])
        return sol.sol

    def _sigma_of(self, s: NDArray) -> NDArray:
        a = np.abs(s)
        inside = a < self.s_core
        sig = np.where(inside, 0.0, _SIGMA_MAX + (a - self.s_core) / self.decay_length)
        if np.any(inside):
            sig[inside] = self._sigma(a[inside])[0]
        return np.sign(s) * sig

    # -------------------------------------------------------------------------- the orbit
    def normal_form_state(self, s: ArrayLike) -> NDArray:
        """(x, y) = (C2, C3) of the normal-form heteroclinic at ``s``: shape (2,) or (n, 2)."""
        s_arr = np.asarray(s, dtype=float)
        sig = self._sigma_of(np.atleast_1d(s_arr))
        xs = self.x_star
        t = np.tanh(sig)
        sech2 = 1.0 / np.cosh(np.minimum(np.abs(sig), 350.0)) ** 2
        x = -xs * t
        y = -xs * xs * sech2 * self._r((xs * t) ** 2)
        out = np.stack([x, y], axis=-1)
        return out[0] if s_arr.ndim == 0 else out

    def _map_back(self, x: NDArray, y: NDArray) -> NDArray:
        """Steps 1-4 of the module docstring: X (..., 6) from the normal-form (x, y)."""
        rod, mu = self.rod, self.mu
        if self.method == "normal-form":
            Px, Py = self._polys["P"]
            x, y = x + _peval(Px, mu, x, y), y + _peval(Py, mu, x, y)
        H4, H5 = self._polys["H"]
        Y = np.stack([np.full(np.shape(x), mu), x, y, _peval(H4, mu, x, y), _peval(H5, mu, x, y)], axis=-1)
        F2, k1, k2, k3, _ = np.moveaxis(Y @ self._S.T, -1, 0)
        F3 = 0.5 * (self._I1 - k1 * k1 - rod.Lambda * k2 * k2 - rod.Gamma * k3 * k3)
        F1 = -(rod.Lambda * F2 * k2 + rod.Gamma * F3 * k3) / (k1 - rod.K)
        return np.stack([F1, F2, F3, k1, k2, k3], axis=-1)

    @property
    def s_core(self) -> float:
        """Where the approximate orbit is handed over to its exponential tail (the event of (117))."""
        return self._s_core

    def evaluate(self, s: ArrayLike) -> NDArray:
        """Approximate state X(s): shape (6,) for a scalar, (n, 6) for n values (any s)."""
        xy = self.normal_form_state(arclength(s))
        return self._map_back(xy[..., 0], xy[..., 1])

    def initial_guess(self, s: ArrayLike) -> NDArray:
        """X on the grid ``s`` as shape (6, n), the layout of scipy.integrate.solve_bvp: a start for
        the exact solver near K^2/Gamma."""
        return np.atleast_2d(self.evaluate(np.atleast_1d(np.asarray(s, dtype=float)))).T

    def derivative(self, s: ArrayLike) -> NDArray:
        """dX/ds by the chain rule through the normal form (x' = y, y' from the reduced ODE)."""
        xy = np.atleast_2d(self.normal_form_state(s))
        x, y = xy[:, 0], xy[:, 1]
        yp = self._y_prime(x, y)
        h = 1e-6 * max(self.x_star, 1e-12)
        dx = (self._map_back(x + h, y) - self._map_back(x - h, y)) / (2 * h)
        dy = (self._map_back(x, y + h) - self._map_back(x, y - h)) / (2 * h)
        out = dx * y[:, None] + dy * yp[:, None]
        return out[0] if np.ndim(s) == 0 else out

    def _y_prime(self, x: NDArray, y: NDArray) -> NDArray:
        if self.method == "symmetric":
            c = self.coefficients
            return x * (-self.psi + c.alpha2 * x * x + c.beta2 * y * y)
        return _peval(self._polys["nf"][1], self.mu, x, y)

    def _diagnose(self) -> NormalFormDiagnostics:
        h = self.helix
        fp = self.fixed_point
        s = np.linspace(-self.s_core, self.s_core, 801)
        X = self.evaluate(s)
        res = float(np.max(np.abs(self.derivative(s) - rhs(X, self.rod))))
        I2 = first_integrals(X, self.rod)[:, 1]
        return NormalFormDiagnostics(
            torsion_error=abs(float(fp[5]) - h.torsion),
            curvature_error=abs(math.hypot(fp[3], fp[4]) - h.curvature),
            fixed_point_distance=float(np.linalg.norm(fp - h.state)),
            residual=res, I2_error=float(np.max(np.abs(I2 - h.tension**2))), s_core=self.s_core,
        )

    def __repr__(self) -> str:
        return (f"ApproximatePerversion(mu={self.mu:.6g}, T={self.tension:.9g}, method={self.method!r}, "
                f"order={self.order}, x_star={self.x_star:.6g})")


def _phi2(z: NDArray) -> NDArray:
    """(e^z - 1 - z)/z^2 without cancellation (its series below |z| = 1e-3)."""
    z = np.asarray(z, dtype=float)
    small = np.abs(z) < 1e-3
    zs = np.where(small, 1.0, z)
    return np.where(small, 0.5 + z / 6.0 + z * z / 24.0 + z**3 / 120.0, (np.expm1(zs) - zs) / (zs * zs))


def approximate_perversion(rod: Rod, tension: float | None = None, *, mu: float | None = None,
                           method: str = "auto", order: int = 3) -> ApproximatePerversion:
    """The normal-form approximation of the perversion at ``tension`` (or ``mu``).

    ``method``: 'symmetric' is the heteroclinic of the centre-manifold equations (105)-(106) for
    Lambda = 1, through the first integral (109)-(111) and (112) (docs/errata.md #22), order 3 only;
    'normal-form' is the tanh/sech^2 orbit (117) of the normal form (115)-(116) for any Lambda
    (order 3), or of the higher-order normal form x'' = x q(mu, x^2) (order 4, 5); 'auto' picks
    'symmetric' for Lambda = 1 at order 3, else 'normal-form'.  ``order`` is the expansion order
    (3 as in the paper; 5 raises the convergence rates by one power of mu, 4 does not).
    Valid near the bifurcation, mu = sqrt(T) - K/sqrt(Gamma) < 0 small.
    """
    check_rod(rod)
    rod.require_perversion_regime("the normal forms of sections 4-6")
    check_choice("method", method, METHODS)
    if order not in ORDERS:
        raise ParameterError(f"order = {order!r} is not available; choose one of {', '.join(map(str, ORDERS))}")
    if (tension is None) == (mu is None):
        raise ParameterError("give exactly one of tension, mu")
    phic = rod.K / math.sqrt(rod.Gamma)
    if tension is not None:
        T = check_real("tension", tension, lo=0.0, hi=rod.critical_tension,
                       why=f" (0 < T < K^2/Gamma = {rod.critical_tension:.12g})")
        mu = math.sqrt(T) - phic
    else:
        mu = check_real("mu", mu, lo=-phic, hi=0.0, why=" (mu = sqrt(T) - K/sqrt(Gamma))")
    if method == "auto":
        method = "symmetric" if rod.Lambda == 1.0 and order == 3 else "normal-form"
    if method == "symmetric" and (rod.Lambda != 1.0 or order != 3):
        raise ParameterError(f"method 'symmetric' needs Lambda = 1 and order 3 (got Lambda = {rod.Lambda:.6g}, "
                             f"order {order}); use method='normal-form'")
    return ApproximatePerversion(rod, float(mu), method, order)


# ------------------------------------------------------------------------ convergence study


@immutable
@dataclass(frozen=True)
class ConvergenceStudy:
    """Errors of the normal-form approximation as mu -> 0, with fitted log-log slopes.

    ``torsion_error``/``curvature_error``: the mapped-back fixed points against the exact helices
    (expected slopes 1.5 and 2 at order 3, docs/numerics.md; 2.5 and 3 at order 5).  ``profile_*``:
    max over s of |kappa3 - kappa3_exact| and |curvature - curvature_exact| against the exact
    perversion, None when no exact solver was available (``profile_note`` says why).
    """

    mu: NDArray
    order: int
    method: str
    torsion_error: NDArray
    curvature_error: NDArray
    torsion_slope: float
    curvature_slope: float
    profile_twist_error: NDArray | None = None
    profile_curvature_error: NDArray | None = None
    profile_twist_slope: float | None = None
    profile_curvature_slope: float | None = None
    profile_note: str = ""


def _slope(mu: NDArray, err: NDArray) -> float:
    from scipy.stats import linregress

    return float(linregress(np.log(np.abs(mu)), np.log(err)).slope)


def convergence_study(rod: Rod, mus: ArrayLike | None = None, *, order: int = 3, method: str = "auto",
                      profile: bool | str = "auto",
                      solver: Callable[[Rod, float], RodOrbit] | None = None) -> ConvergenceStudy:
    """Errors of :func:`approximate_perversion` against the exact solutions for each mu in ``mus``
    (default: 8 values from -0.04 to -0.002, geometric).

    ``profile``: True compares whole orbits with ``solver(rod, mu)`` (default
    tendril.perversion.solve_perversion), False does not, 'auto' does when the solver imports.
    """
    check_rod(rod)
    mu_arr = -np.abs(np.geomspace(0.04, 0.002, 8) if mus is None else np.asarray(mus, dtype=float))
    if mu_arr.size < 2:
        raise ParameterError(f"mus has {mu_arr.size} value(s); valid: at least 2 for a slope")
    approx = [approximate_perversion(rod, mu=float(m), method=method, order=order) for m in mu_arr]
    terr = np.array([a.diagnostics.torsion_error for a in approx])
    cerr = np.array([a.diagnostics.curvature_error for a in approx])
    out = dict(mu=mu_arr, order=order, method=approx[0].method, torsion_error=terr, curvature_error=cerr,
               torsion_slope=_slope(mu_arr, terr), curvature_slope=_slope(mu_arr, cerr))
    if profile not in (True, False, "auto"):
        raise ParameterError(f"profile = {profile!r} is not a known option; choose True, False or 'auto'")
    if profile is not False:
        if solver is None:
            try:
                from ..orbits.perversion import solve_perversion
            except ImportError as e:
                if profile is True:
                    raise ParameterError(f"profile=True needs tendril.perversion ({e}); pass solver=") from None
                return ConvergenceStudy(**out, profile_note=f"no exact solver: {e}")

            def solver(r: Rod, m: float) -> RodOrbit:
                return solve_perversion(r, mu=m)

        tw, cu = [], []
        for a, m in zip(approx, mu_arr, strict=True):
            exact = solver(rod, float(m))
            s = np.linspace(-12 * a.decay_length, 12 * a.decay_length, 2001)
            Xa, Xe = a.evaluate(s), exact.evaluate(s)
            tw.append(np.max(np.abs(Xa[:, 5] - Xe[:, 5])))
            cu.append(np.max(np.abs(np.hypot(Xa[:, 3], Xa[:, 4]) - np.hypot(Xe[:, 3], Xe[:, 4]))))
        tw_a, cu_a = np.array(tw), np.array(cu)
        out.update(profile_twist_error=tw_a, profile_curvature_error=cu_a,
                   profile_twist_slope=_slope(mu_arr, tw_a), profile_curvature_slope=_slope(mu_arr, cu_a),
                   profile_note="against the exact perversion")
    return ConvergenceStudy(**out)
