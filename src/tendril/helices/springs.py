"""Spring laws of perverted and helical rods (section 3.3, with docs/errata.md item 11-14).

Perversion spring: two material points one unstressed turn apart (arclength 2 pi/K, the ring
circumference, docs/errata.md item 11) separate along the axis by d, eqs. (59)-(60); in fractional form
delta = d K/(2 pi) in [0, 1), eqs. (63)-(64), T = h delta/(1 - delta^2 (1 - Gamma))^2, delta in [0, 1], with
h = Gamma EI1 K~^2 (docs/errata.md item 12).

Helical spring: a rod with intrinsic helix (K, tau0) held against end rotation keeps tau = tau0
(65); with lambda = sqrt(kappa^2 + tau0^2), T = (K/kappa - 1) tau0 lambda (66, docs/errata.md item 13), and the
fraction delta = tau0/lambda of arclength that becomes axial advance (67) gives
T = K tau0/sqrt(1 - delta^2) - tau0^2/delta (69, scaled by EI1), delta in [delta0, 1),
delta0 = tau0/lambda0, Hooke constant dT/d delta = (K^2 + tau0^2)^2/K^2 (docs/errata.md item 14).

All functions work in scaled units (EI1 = 1, lengths in the rod's unit); multiply by the rod's
scales for SI (see :func:`perversion_hooke_constant_si`).
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

from .._validate import ParameterError, check_real
from ..model.rod import Rod, Scales, check_rod
from ._broadcast import broadcasting
from .equilibria import asymptotic_helix

__all__ = [
    "perversion_spring_tension", "perversion_spring_extension", "perversion_spring_fraction",
    "perversion_spring_fraction_series", "perversion_hooke_constant", "perversion_hooke_constant_si",
    "helical_spring_tension", "helical_spring_extension", "helical_hooke_constant",
    "helical_hooke_constant_si", "helical_rest_fraction",
]


@broadcasting('tension')
def perversion_spring_extension(rod: Rod, tension: float) -> float:
    """Axial separation d(T) of points one unstressed turn apart, eq. (59) with kappa from (52).

    d = (2 pi/K) sqrt((K - kappa)/(K - kappa(1 - Gamma))) = 2 pi tau/(lambda K) on the ellipse (50).
    """
    check_rod(rod)
    h = asymptotic_helix(rod, tension)  # validates tension and Gamma
    return 2 * math.pi * h.torsion / (h.wavenumber * rod.K)  # = (59); tau keeps its digits as T -> 0


@broadcasting('d')
def perversion_spring_tension(rod: Rod, d: float) -> float:
    """Tension T(d) of the perversion spring, eq. (60):
    T = (K^3 Gamma/2 pi) d / (1 - d^2 K^2 (1 - Gamma)/(4 pi^2))^2, 0 <= d <= 2 pi/K."""
    check_rod(rod)
    rod.require_perversion_regime("the perversion spring (60)")
    dmax = 2 * math.pi / rod.K
    d = check_real("d", d, lo=0.0, hi=dmax, lo_closed=True, hi_closed=True, why=" (2 pi/K: straight)")
    x = d * rod.K / (2 * math.pi)
    return rod.K**2 * rod.Gamma * x / (1 - x * x * (1 - rod.Gamma)) ** 2


@broadcasting('delta', 'Gamma')
def perversion_spring_fraction(delta: float, Gamma: float) -> float:
    """T/h of the fractional perversion spring, eq. (63): delta/(1 - delta^2(1 - Gamma))^2,
    0 <= delta <= 1 the axial length over the fully stretched length (T/h = 1/Gamma^2 at 1)."""
    delta = check_real("delta", delta, lo=0.0, hi=1.0, lo_closed=True, hi_closed=True)
    G = check_real("Gamma", Gamma, lo=0.0, hi=4 / 3)
    return delta / (1 - delta * delta * (1 - G)) ** 2


@broadcasting('delta', 'Gamma')
def perversion_spring_fraction_series(delta: float, Gamma: float) -> float:
    """Third-order expansion (64) of (63): T/h = delta + 2 delta^3 (1 - Gamma)."""
    delta = check_real("delta", delta, lo=0.0, hi=1.0, lo_closed=True, hi_closed=True)
    Gamma = check_real("Gamma", Gamma, lo=0.0, hi=4 / 3)
    return delta + 2 * delta**3 * (1 - Gamma)


def perversion_hooke_constant(rod: Rod) -> float:
    """dT/dd at d = 0 of (60): K^3 Gamma/(2 pi) (scaled)."""
    check_rod(rod)
    rod.require_perversion_regime("the perversion spring (60)")
    return rod.K**3 * rod.Gamma / (2 * math.pi)


def perversion_hooke_constant_si(rod: Rod) -> float:
    """h = Gamma EI1 K~^2 in newtons per unit fractional extension (63), docs/errata.md item 12."""
    s = _scales(rod)
    return rod.Gamma * s.EI1 * (rod.K / s.length_m) ** 2


def _require_helical(rod: Rod) -> float:
    if not rod.tau0 > 0.0:
        raise ParameterError(f"tau0 = {rod.tau0:.12g} is out of range for the helical spring (66); "
                             "valid range: tau0 > 0 (an intrinsically helical rod)")
    return rod.tau0


def helical_rest_fraction(rod: Rod) -> float:
    """delta0 = tau0/lambda0 = tau0/sqrt(K^2 + tau0^2), the unstressed fraction (67)."""
    check_rod(rod)
    t0 = _require_helical(rod)
    return t0 / math.hypot(rod.K, t0)


@broadcasting('delta')
def helical_spring_tension(rod: Rod, delta: float) -> float:
    """T(delta) = K tau0/sqrt(1 - delta^2) - tau0^2/delta, eq. (69) (scaled by EI1), for
    delta0 <= delta < 1."""
    check_rod(rod)
    t0 = _require_helical(rod)
    d0 = helical_rest_fraction(rod)
    delta = check_real("delta", delta, lo=d0, hi=1.0, lo_closed=True, why=" (delta0 = tau0/lambda0)")
    return rod.K * t0 / math.sqrt((1 - delta) * (1 + delta)) - t0 * t0 / delta


@broadcasting('tension')
def helical_spring_extension(rod: Rod, tension: float) -> float:
    """Inverse of :func:`helical_spring_tension`: delta(T) for T >= 0 (T(delta) is increasing)."""
    check_rod(rod)
    _require_helical(rod)
    T = check_real("tension", tension, lo=0.0, lo_closed=True)
    d0 = helical_rest_fraction(rod)
    if T == 0.0:
        return d0
    hi = 1.0 - 1e-15
    if helical_spring_tension(rod, hi) < T:
        raise ParameterError(f"tension = {T:.12g} is out of range; valid range: "
                             f"[0, {helical_spring_tension(rod, hi):.6g}] (delta < 1 - 1e-15)")
    return brentq(lambda x: helical_spring_tension(rod, x) - T, d0, hi, xtol=1e-15, rtol=1e-15)


def helical_hooke_constant(rod: Rod) -> float:
    """dT/d delta at delta0: (K^2 + tau0^2)^2/K^2 (scaled; docs/errata.md item 14)."""
    check_rod(rod)
    t0 = _require_helical(rod)
    return (rod.K**2 + t0**2) ** 2 / rod.K**2


def helical_hooke_constant_si(rod: Rod) -> float:
    """Hooke constant in newtons per unit fractional extension: EI1 (K~^2 + tau0~^2)^2 / K~^2."""
    s = _scales(rod)
    return s.EI1 * helical_hooke_constant(rod) / s.length_m**2


def _scales(rod: Rod) -> Scales:
    if rod.scales is None:
        raise ParameterError("this Rod has no SI scales; build it with Rod.from_material(...)")
    return rod.scales
