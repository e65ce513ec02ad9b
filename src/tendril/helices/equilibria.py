"""Helical equilibria (section 3.1, Appendix A) and the asymptotic helices of a perversion
(section 3.2, eqs. (47)-(57)), with their spectrum (docs/errata.md item 6, 9).

Every quantity is computed from the pair (kappa, u = K - kappa) so that no digits are lost as
T -> 0 (kappa -> K) or T -> K^2/Gamma (kappa -> 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._frozen import immutable
from .._validate import ParameterError, check_real
from ..model.rod import Rod, check_rod
from ._broadcast import broadcasting

__all__ = ["Helix", "helix_state", "asymptotic_helix", "T_star", "kappa_of_tension",
           "tension_of_kappa", "spectrum_coefficients", "ellipse_points", "SPECTRA", "SpectrumTransition",
           "SpectrumRange", "spectrum_transitions", "spectrum_ranges", "require_unstable_manifold"]


@broadcasting("kappa", "tau")
def helix_state(rod: Rod, kappa: float, tau: float) -> NDArray:
    """Fixed point of (22) for the twistless helix (kappa, tau), eqs. (35)-(36), (158)-(160).

    X = (gamma kappa tau, 0, gamma tau^2, kappa, 0, tau) with
    gamma = K/kappa - 1 + Gamma (1 - tau0/tau) (docs/errata.md item 6: an equilibrium for every kappa != 0).
    X+- of (145) are ``helix_state(rod, kappa, +-tau)``.
    """
    check_rod(rod)
    kappa = check_real("kappa", kappa, lo=0.0)
    tau = check_real("tau", tau)
    if tau == 0.0 and rod.tau0 != 0.0:
        raise ParameterError("tau = 0 is out of range when tau0 != 0; valid range: tau != 0")
    g = rod.K / kappa - 1.0 + (rod.Gamma * (1.0 - rod.tau0 / tau) if tau != 0.0 else rod.Gamma)
    return np.array([g * kappa * tau, 0.0, g * tau * tau, kappa, 0.0, tau])


def _solve52(rod: Rod, T: float, deficit: float) -> tuple[float, float, float]:
    """Root of (52), [K - kappa(1-Gamma)]^3 (K - kappa) = Gamma^2 T^2, as (kappa, u = K - kappa,
    v = sqrt(u)); ``deficit`` is K^2 - Gamma T, formed accurately by the caller.

    Near kappa = 0 the polynomial is written as (K^2 - G T)(K^2 + G T) + kappa q(kappa); near
    kappa = K as the square root of (52), (G K + (1-G) v^2)^{3/2} v = G T, so that no square of T
    is formed (it would underflow below T ~ 1e-154).  Both are solved by safeguarded Newton.
    """
    K, G = rod.K, rod.Gamma
    a = 1.0 - G
    if G * T >= 0.5 * K * K:
        c0 = deficit * (K * K + G * T)

        def p(k: float) -> tuple[float, float]:
            q = _q52(K, a, k)
            dq = 3 * K * K * a * (1 + a) + k * (-2 * K * a * a * (3 + a) + 3 * k * a**3)
            return c0 + k * q, q + k * dq

        k = _newton_bracketed(p, 0.0, K, c0 / (K**3 * (4 - 3 * G)))
        return k, K - k, math.sqrt(K - k)
    GT = G * T

    def f(v: float) -> tuple[float, float]:
        w = G * K + a * v * v
        sw = math.sqrt(w)
        return w * sw * v - GT, w * sw + 3 * a * v * v * sw

    v = _newton_bracketed(f, 0.0, math.sqrt(K), GT / (G * K) ** 1.5)
    u = v * v
    return K - u, u, v


def _q52(K: float, a: float, k: float) -> float:
    """q of (K - a k)^3 (K - k) = K^4 + k q(k), a = 1 - Gamma."""
    return -K**3 * (1 + 3 * a) + k * (3 * K * K * a * (1 + a) + k * (-K * a * a * (3 + a) + k * a**3))


def _two_product(a: float, b: float) -> tuple[float, float]:
    """Error-free product a*b = p + e (Dekker/Veltkamp)."""
    p = a * b
    c = 134217729.0  # 2^27 + 1
    ah = c * a
    ah -= ah - a
    bh = c * b
    bh -= bh - b
    al, bl = a - ah, b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _diff_of_products(a: float, b: float, c: float, d: float) -> float:
    """a*b - c*d to nearly full relative precision, even when the two products almost cancel."""
    p, e = _two_product(a, b)
    q, f = _two_product(c, d)
    return (p - q) + (e - f)


def _newton_bracketed(p: Callable[[float], tuple[float, float]], lo: float, hi: float, x: float) -> float:
    """Newton's method on a monotone function with sign change on [lo, hi], bisection fallback."""
    flo = p(lo)[0]
    x = min(max(x, lo), hi)
    for _ in range(100):
        f, df = p(x)
        if f == 0.0:
            return x
        if (f > 0) == (flo > 0):
            lo, flo = x, f
        else:
            hi = x
        step = f / df if df != 0.0 else math.inf
        xn = x - step
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 4e-16 * abs(xn) or hi - lo <= 4e-16 * max(abs(hi), 1e-300):
            return xn
        x = xn
    return x


def _check_tension(rod: Rod, tension: float) -> float:
    return check_real("tension", tension, lo=0.0, hi=rod.critical_tension,
                      why=" (0 < T < K^2/Gamma)")


@broadcasting('tension')
def kappa_of_tension(rod: Rod, tension: float) -> float:
    """Asymptotic curvature kappa(T): the root of (52) in (0, K) (needs Gamma < 4/3)."""
    check_rod(rod)
    rod.require_perversion_regime("the asymptotic helices (52)")
    T = _check_tension(rod, tension)
    return _solve52(rod, T, _diff_of_products(rod.K, rod.K, rod.Gamma, T))[0]


@broadcasting('kappa')
def tension_of_kappa(rod: Rod, kappa: float) -> float:
    """T(kappa) from (52): T = [K - kappa(1-Gamma)]^{3/2} (K - kappa)^{1/2} / Gamma."""
    check_rod(rod)
    kappa = check_real("kappa", kappa, lo=0.0, hi=rod.K)
    return (rod.K - kappa * (1 - rod.Gamma)) ** 1.5 * math.sqrt(rod.K - kappa) / rod.Gamma


def spectrum_coefficients(rod: Rod, kappa: float, u: float | None = None) -> tuple[float, float]:
    """(a, b) of the characteristic polynomial m^2 (m^4 + a m^2 + b) at X+- on the ellipse (50)
    (docs/errata.md item 9), from a symbolic elimination of tau^2 = kappa(K - kappa)/Gamma:

    a = [G^2 k u - 2 G K L k - G K k + 4 G L k^2 + G k^2 - K^2 L + 5 K L k - 4 L k^2]/(G L),
    b = k (K + (L-1) k)(K - (1-G) k)(K(4 - 3G) - 4 k (1-G)) / (G^2 L).
    """
    K, L, G = rod.K, rod.Lambda, rod.Gamma
    k = kappa
    u = K - k if u is None else u
    a = (G * G * k * u - 2 * G * K * L * k - G * K * k + 4 * G * L * k * k + G * k * k
         - K * K * L + 5 * K * L * k - 4 * L * k * k) / (G * L)
    b = k * (K + (L - 1) * k) * (K - (1 - G) * k) * (K * (4 - 3 * G) - 4 * k * (1 - G)) / (G * G * L)
    return a, b


def _discriminant(rod: Rod, k: float, u: float) -> float:
    """a^2 - 4b, factored as u * P(k) / (G^2 L^2) to keep digits near kappa = K."""
    return u * _discriminant_factor(rod, k)


def _discriminant_coefficients(rod: Rod) -> tuple[float, float, float, float]:
    """(c3, c2, c1, c0) of the cubic P(k) = c3 k^3 + c2 k^2 + c1 k + c0 of :func:`_discriminant`
    (a^2 - 4b = (K - k) P(k)/(G^2 L^2)), factored (SymPy) so that no term cancels:

    c3 = -(G - 1)^2 (G^2 - 8 G L + 16 L),
    c2 = K (G - 1)(G^3 - 4 G^2 L - G^2 + 4 G L^2 + 22 G L - 8 L^2 - 32 L),
    c1 = -K^2 L (2 G^2 - 4 G L - 14 G + 9 L + 16),  c0 = K^3 L^2.

    P(0) = K^3 L^2 > 0 and P(K) = 4 G K^3 L (G - 2)(G + L) < 0 for Gamma < 4/3: the spectrum is
    real just below K^2/Gamma and complex just above T = 0, with one or three sign changes between."""
    K, L, G = rod.K, rod.Lambda, rod.Gamma
    g1 = G - 1.0
    c3 = -g1 * g1 * (G * G - 8 * G * L + 16 * L)
    c2 = K * g1 * (G**3 - 4 * G * G * L - G * G + 4 * G * L * L + 22 * G * L - 8 * L * L - 32 * L)
    c1 = -K * K * L * (2 * G * G - 4 * G * L - 14 * G + 9 * L + 16)
    return c3, c2, c1, K**3 * L * L


def _discriminant_factor(rod: Rod, k: float) -> float:
    """P(k)/(G^2 L^2) of :func:`_discriminant` (Horner on :func:`_discriminant_coefficients`)."""
    c3, c2, c1, c0 = _discriminant_coefficients(rod)
    return (((c3 * k + c2) * k + c1) * k + c0) / (rod.Gamma * rod.Gamma * rod.Lambda * rod.Lambda)


@immutable
@dataclass(frozen=True)
class Helix:
    """An asymptotic helix of a perversion at tension T (section 3.2).

    ``state`` is X+ (torsion +tau, right-handed) and ``state_minus`` X- (eq. (145)); ``force``
    and ``moment`` are F and M at s -> +infinity in the director frame, eqs. (56)-(57);
    ``invariants`` = (I1, I2, I3) of (53)-(55).  ``eigenvalues`` are the six eigenvalues of the
    Jacobian at X+- (the same set at both): a double zero and either +-sigma +- i nu
    (``spectrum`` 'complex': T < T* at least just below T*), +-rho1, +-rho2 (``spectrum`` 'real':
    T > T*, and for some rods in a middle range below) or +-i omega1, +-i omega2 (``spectrum``
    'imaginary': a middle range of thin ribbons, where X+ has no unstable manifold and no perversion
    exists; see :func:`spectrum_transitions`); ``rates`` holds (sigma, nu), (rho1, rho2) with
    rho1 <= rho2, or (omega1, omega2) with omega1 <= omega2.  ``curvature_deficit`` is K - kappa,
    computed without cancellation (it is small as T -> 0).
    """

    tension: float
    curvature: float
    torsion: float
    gamma: float
    state: NDArray
    state_minus: NDArray
    force: NDArray
    moment: NDArray
    invariants: NDArray
    radius: float
    pitch: float
    handedness: str
    eigenvalues: NDArray
    spectrum: str
    rates: tuple[float, float]
    mu: float
    curvature_deficit: float

    @property
    def wavenumber(self) -> float:
        """lambda = sqrt(kappa^2 + tau^2), the angular rate along the helix (37) (an array for a
        broadcast Helix)."""
        return np.hypot(self.curvature, self.torsion)

    @property
    def axial_speed(self) -> float:
        """tau/lambda: axial advance per unit arclength (37)."""
        return self.torsion / self.wavenumber


@broadcasting('tension', 'kappa', 'mu')
def asymptotic_helix(rod: Rod, tension: float | None = None, *, kappa: float | None = None,
                     mu: float | None = None) -> Helix:
    """The asymptotic helices X+- of a perversion at tension T, eqs. (50)-(57).

    Give exactly one of ``tension`` (0 < T < K^2/Gamma), ``kappa`` (0 < kappa < K) or
    ``mu = sqrt(T) - K/sqrt(Gamma)`` (section 4; -K/sqrt(Gamma) < mu < 0).
    """
    check_rod(rod)
    rod.require_perversion_regime("the asymptotic helices (52)")
    given = [x is not None for x in (tension, kappa, mu)]
    if sum(given) != 1:
        raise ParameterError("give exactly one of tension, kappa, mu")
    K, G = rod.K, rod.Gamma
    phic = K / math.sqrt(G)
    if tension is not None:
        T = _check_tension(rod, tension)
        deficit = _diff_of_products(K, K, G, T)  # K^2 - G T
        k, u, v = _solve52(rod, T, deficit)
    elif mu is not None:
        m = check_real("mu", mu, lo=-phic, hi=0.0, why=" (mu = sqrt(T) - K/sqrt(Gamma))")
        T = (phic + m) ** 2
        deficit = -G * m * (2 * phic + m)  # K^2 - G (phic + mu)^2, exactly as a product
        k, u, v = _solve52(rod, T, deficit)
    else:
        k = check_real("kappa", kappa, lo=0.0, hi=K)
        u = K - k
        v = math.sqrt(u)
        T = (K - k * (1 - G)) ** 1.5 * v / G
        # K^2 - G T = (K^4 - G^2 T^2)/(K^2 + G T) with K^4 - G^2 T^2 = -k q(k) from (52)
        deficit = -k * _q52(K, 1 - G, k) / (K * K + G * T) if G * T >= 0.5 * K * K else _diff_of_products(K, K, G, T)
    tau = math.sqrt(k / G) * v
    gamma = u / k + G
    lam2 = k * k + tau * tau
    Xp = np.array([gamma * k * tau, 0.0, gamma * tau * tau, k, 0.0, tau])
    Xm = Xp * np.array([-1.0, 1, 1, 1, 1, -1])
    I1 = k * k + (G + 2 * gamma) * tau * tau
    eig, spec, rates = _eigen(rod, k, u, v)
    return Helix(
        tension=T, curvature=k, torsion=tau, gamma=gamma, state=Xp, state_minus=Xm,
        force=Xp[:3].copy(), moment=np.array([k - K, 0.0, G * tau]),
        invariants=np.array([I1, T * T, 0.0]), radius=k / lam2, pitch=2 * math.pi * tau / lam2,
        handedness="right", eigenvalues=eig, spectrum=spec, rates=rates,
        mu=m if mu is not None else -deficit / (G * (math.sqrt(T) + phic)), curvature_deficit=u,
    )


def _eigen(rod: Rod, k: float, u: float, v: float) -> tuple[NDArray, str, tuple[float, float]]:
    """Nonzero eigenvalues at X+- from (a, b) and disc = a^2 - 4b = u P(k) (v = sqrt(u)), roots
    m^2 = z of z^2 + a z + b (b > 0 on the ellipse (50) for Gamma < 4/3, docs/errata.md item 9): complex z
    (disc < 0) gives +-sigma +- i nu, real z < 0 (a < 0) +-rho1, +-rho2, real z > 0 (a > 0)
    +-i omega1, +-i omega2 (a = 0 forces disc = -4b < 0, so the sign of a is that of both z)."""
    a, b = spectrum_coefficients(rod, k, u)
    P = _discriminant_factor(rod, k)
    if P < 0.0:
        # sigma^2 = (sqrt(b) - a/2)/2, nu^2 = (sqrt(b) + a/2)/2; the one that would cancel is
        # formed from sigma nu = sqrt(-disc)/4 = v sqrt(-P)/4 instead (no underflow of u).
        sb, root_q = math.sqrt(b), 0.25 * v * math.sqrt(-P)
        if a >= 0.0:
            nu = math.sqrt(0.5 * (sb + 0.5 * a))
            sigma = root_q / nu
        else:
            sigma = math.sqrt(0.5 * (sb - 0.5 * a))
            nu = root_q / sigma
        ev = np.array([sigma + 1j * nu, sigma - 1j * nu, -sigma + 1j * nu, -sigma - 1j * nu, 0, 0])
        return ev, "complex", (sigma, nu)
    if a < 0.0:
        zbig = 0.5 * (-a + v * math.sqrt(P))
        r2, r1 = math.sqrt(zbig), math.sqrt(b / zbig)
        return np.array([r2, r1, -r1, -r2, 0, 0], dtype=complex), "real", (r1, r2)
    # both roots z = m^2 negative: m = +-i omega; the larger |z| without cancellation, the other as b/|z|
    w2 = math.sqrt(0.5 * (a + v * math.sqrt(P)))
    w1 = math.sqrt(b) / w2
    return np.array([1j * w2, 1j * w1, -1j * w1, -1j * w2, 0, 0]), "imaginary", (w1, w2)


#: The classes of the four nonzero eigenvalues at X+- (:attr:`Helix.spectrum`).
SPECTRA = ("real", "complex", "imaginary")


@dataclass(frozen=True)
class SpectrumTransition:
    """A tension where the nonzero eigenvalues at X+- change class (a root of the discriminant
    a^2 - 4b of m^4 + a m^2 + b, docs/errata.md item 9): ``tension`` and asymptotic ``curvature`` there, the
    ``above`` class (for tensions just above) and the ``below`` class (just below)."""

    tension: float
    curvature: float
    above: str
    below: str


@dataclass(frozen=True)
class SpectrumRange:
    """A range of tensions (``tension`` = (lo, hi)) and curvatures (``curvature`` = (lo, hi)) of the
    asymptotic helices over which the spectrum at X+- is of one class, ``spectrum``."""

    spectrum: str
    tension: tuple[float, float]
    curvature: tuple[float, float]

    @property
    def has_unstable_manifold(self) -> bool:
        """Whether X+ has the 2-D unstable manifold a perversion leaves along ('real', 'complex')."""
        return self.spectrum != "imaginary"


def _class_at(rod: Rod, k: float) -> str:
    u = rod.K - k
    return _eigen(rod, k, u, math.sqrt(u))[1]


def _discriminant_roots(rod: Rod) -> list[float]:
    """The roots of P (:func:`_discriminant_coefficients`) in (0, K) where P changes sign, increasing:
    P is split at its critical points into monotone pieces and each sign change is bracketed."""
    from scipy.optimize import brentq  # not at import time: keeps `import tendril` light

    K = rod.K
    c3, c2, c1, _ = _discriminant_coefficients(rod)
    qa, qb, qc = 3.0 * c3, 2.0 * c2, c1  # P'(k) = qa k^2 + qb k + qc
    crit: list[float] = []
    if qa == 0.0:
        if qb != 0.0:
            crit = [-qc / qb]
    else:
        d = qb * qb - 4.0 * qa * qc
        if d >= 0.0:
            q = -0.5 * (qb + math.copysign(math.sqrt(d), qb))
            crit = [q / qa] + ([qc / q] if q != 0.0 else [])
    pts = [0.0, *sorted(x for x in crit if 0.0 < x < K), K]
    roots = []
    for lo, hi in zip(pts[:-1], pts[1:], strict=True):
        flo, fhi = _discriminant_factor(rod, lo), _discriminant_factor(rod, hi)
        if flo != 0.0 and fhi != 0.0 and (flo > 0.0) != (fhi > 0.0):
            roots.append(float(brentq(lambda k: _discriminant_factor(rod, k), lo, hi, xtol=1e-300,
                                      rtol=8.9e-16, maxiter=400)))
    return roots


def spectrum_transitions(rod: Rod) -> tuple[SpectrumTransition, ...]:
    """Every tension in (0, K^2/Gamma) where the spectrum at X+- changes class (docs/errata.md item 9), from the
    highest tension down (increasing asymptotic curvature).

    The discriminant is (K - kappa) P(kappa)/(Gamma^2 Lambda^2) with P a cubic, positive at kappa = 0
    and negative at kappa = K (:func:`_discriminant_coefficients`), so there are one or three
    transitions: 'real' just below K^2/Gamma, then 'complex', and for three a middle range that is
    'real' again or 'imaginary' (thin ribbons, Lambda below about 0.02 with Gamma above about 1.14),
    then 'complex' down to T = 0.  The first is :func:`T_star`."""
    check_rod(rod)
    rod.require_perversion_regime("the spectrum transitions")
    ks = _discriminant_roots(rod)
    edges = [0.0, *ks, rod.K]
    classes = [_class_at(rod, 0.5 * (lo + hi)) for lo, hi in zip(edges[:-1], edges[1:], strict=True)]
    return tuple(SpectrumTransition(tension_of_kappa(rod, k), k, classes[i], classes[i + 1]) for i, k in enumerate(ks))


def spectrum_ranges(rod: Rod) -> tuple[SpectrumRange, ...]:
    """The tension ranges of one spectrum class each (see :func:`spectrum_transitions`), from the
    highest tension down; together they cover (0, K^2/Gamma)."""
    tr = spectrum_transitions(rod)
    Ts = [rod.critical_tension, *[t.tension for t in tr], 0.0]
    ks = [0.0, *[t.curvature for t in tr], rod.K]
    classes = [tr[0].above, *[t.below for t in tr]] if tr else [_class_at(rod, 0.5 * rod.K)]
    return tuple(SpectrumRange(c, (Ts[i + 1], Ts[i]), (ks[i], ks[i + 1])) for i, c in enumerate(classes))


def T_star(rod: Rod) -> float:
    """T*: the tension above which (up to K^2/Gamma) the four nonzero eigenvalues at X+- are real
    (docs/errata.md item 9), the highest of the :func:`spectrum_transitions` (real above, complex below).

    The spectrum is complex just below T*, but for some rods (three transitions, thin ribbons) not
    all the way down to T = 0: it can be real or purely imaginary again in a middle range, which
    :func:`spectrum_transitions` and :func:`spectrum_ranges` give.  kappa* is the smallest root of
    the discriminant of m^4 + a m^2 + b in (0, K); T* = T(kappa*) by (52).
    """
    check_rod(rod)
    rod.require_perversion_regime("T_star")
    return spectrum_transitions(rod)[0].tension


def unstable_ranges_text(rod: Rod) -> str:
    """The tension ranges where X+ has an unstable manifold (spectrum 'real' or 'complex'), as text."""
    spans: list[list[float]] = []
    for r in spectrum_ranges(rod):  # from the highest tension down: merge neighbouring real and complex ranges
        if r.has_unstable_manifold:
            if spans and spans[-1][0] == r.tension[1]:
                spans[-1][0] = r.tension[0]
            else:
                spans.append([r.tension[0], r.tension[1]])
    return " and ".join(f"({lo:.10g}, {hi:.10g})" for lo, hi in spans)


def require_unstable_manifold(rod: Rod, helix: Helix, what: str) -> None:
    """:class:`ParameterError` if the spectrum of ``helix`` is 'imaginary': X+ then has no unstable
    manifold, so no connection with exponential tails (a perversion, section 3.2) leaves it."""
    if helix.spectrum == "imaginary":
        w1, w2 = helix.rates
        raise ParameterError(
            f"tension = {helix.tension:.12g} (kappa = {helix.curvature:.10g}) is out of range for {what}: the four "
            f"nonzero eigenvalues at X+- are purely imaginary (+-{w1:.6g}i, +-{w2:.6g}i), so X+ has no unstable "
            f"manifold and no connection with exponential tails exists there; valid range (spectrum real or "
            f"complex) for {rod}: T in {unstable_ranges_text(rod)}")


def ellipse_points(rod: Rod, n: int = 400, *, upper_only: bool = False) -> tuple[NDArray, NDArray]:
    """``n`` points (kappa, tau) on the ellipse (50) of the asymptotic helices of a perversion,
    (kappa - K/2)^2 + Gamma tau^2 = K^2/4 (section 3.2, Fig. 8), parametrised by the angle t as
    kappa = K (1 + cos t)/2, tau = K sin t/(2 sqrt Gamma): t in [0, 2 pi] for the whole ellipse
    (X+ above the kappa axis, X- below it), t in [0, pi] (tau >= 0) with ``upper_only``."""
    check_rod(rod)
    t = np.linspace(0.0, math.pi if upper_only else 2.0 * math.pi, int(n))
    return 0.5 * rod.K * (1.0 + np.cos(t)), 0.5 * rod.K * np.sin(t) / math.sqrt(rod.Gamma)
