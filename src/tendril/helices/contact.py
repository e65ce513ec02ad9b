"""Self-contact limits of helices (section 3.4, corrected by docs/errata.md item 16).

Two constraints for a rod of diameter D: consecutive cross-sections do not overlap,
kappa <= 2/D (72), and consecutive turns do not intersect.  A point and its closest point on the
next turn satisfy (80)-(81) with xi' = lambda xi; only the branch xi' in (xi'_c, 2 pi),
tan xi'_c = xi'_c, consists of distance minima (docs/errata.md item 16); on it (82)-(83) give the helices whose
turns touch.  The optimal helix is the corner where that branch meets kappa = 2/D; the critical
diameter D0 = (4 + Gamma tau_o^2)/(2K), tau_o = D tau at the corner, separates turn contact
(D < D0) from the curvature bound (D > D0) for the asymptotic helices of a perversion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from .._frozen import immutable
from .._validate import ParameterError, check_real
from ..model.rod import Rod, check_rod
from ._broadcast import broadcasting
from .equilibria import _newton_bracketed, tension_of_kappa

__all__ = ["XI_C", "contact_curve", "turn_contact_distance", "is_admissible", "OptimalHelix",
           "optimal_helix", "critical_diameter", "ContactLimit", "self_contact_limit", "contact_branches",
           "allowed_region_polygon"]

XI_C = 4.493409457909064  # root of tan x = x in (pi, 3 pi/2)
_RATIO_MAX = -math.sin(XI_C) / XI_C  # largest tau^2/kappa^2 with a distance minimum on the next turn


def contact_curve(D: float, xi: ArrayLike) -> tuple[NDArray, NDArray]:
    """(kappa, tau >= 0) of helices with touching turns, eqs. (82)-(83).

    The valid branch is xi' in (xi'_c, 2 pi) (docs/errata.md item 16); (pi, xi'_c) is the branch of distance
    maxima.  Written in eps = 2 pi - xi' (sin xi' = -sin eps, 1 - cos xi' = 2 sin^2(eps/2)) so that
    nothing cancels as xi' -> 2 pi, the loose coils of very thin rods.
    """
    x = np.asarray(xi, dtype=float)
    if not np.all(np.isfinite(x)) or np.any(x <= math.pi) or np.any(x > 2 * math.pi):
        bad = x[~(np.isfinite(x) & (x > math.pi) & (x <= 2 * math.pi))].ravel()[0]
        raise ParameterError(f"xi = {bad:.12g} is out of range; valid range: (pi, 2 pi] "
                             f"(the valid branch is (xi_c, 2 pi), xi_c = {XI_C:.10g})")
    return _curve(2 * math.pi - x, D)


def _curve(eps: ArrayLike, D: float = 1.0) -> tuple[NDArray, NDArray]:
    """(82)-(83) at xi' = 2 pi - eps, eps in [0, pi)."""
    D = check_real("D", D, lo=0.0)
    e = np.asarray(eps, dtype=float)
    x = 2 * math.pi - e
    se = np.sin(e)
    core = 4 * np.sin(0.5 * e) ** 2 + x * se  # 2(1 - cos xi') - xi' sin xi' >= 0
    den = x + se  # xi' - sin xi'; divided by D last, so that a huge D does not overflow the product
    sc = np.sqrt(core)
    return x * sc / den / D, np.sqrt(x * se) * sc / den / D  # two roots: x se core would underflow


def _next_turn_minimum(kappa: float, tau: float) -> float | None:
    """eps = 2 pi - xi' with xi' in (xi'_c, 2 pi) where the distance to the next turn is minimal:
    the root of (81), kappa^2 sin xi' + tau^2 xi' = 0, i.e. sin eps = (tau/kappa)^2 (2 pi - eps);
    None when there is no minimum (the distance then grows monotonically)."""
    if kappa == 0.0:
        return None
    q = tau / kappa
    if q * q >= _RATIO_MAX or not math.isfinite(q):  # (tau/kappa)^2 without an OverflowError
        return None
    r = q * q
    if r == 0.0:
        return 0.0
    # safeguarded Newton from eps ~ 2 pi r/(1 + r) (sin eps ~ eps): full relative precision even
    # for the tiny eps of loose coils of thin rods
    return _newton_bracketed(lambda e: (math.sin(e) - r * (2 * math.pi - e), math.cos(e) + r),
                             0.0, 2 * math.pi - XI_C, 2 * math.pi * r / (1 + r))


@broadcasting('kappa', 'tau')
def turn_contact_distance(kappa: float, tau: float) -> float:
    """Smallest distance from a point of the helix (kappa, tau) to the next turn (79)-(81):
    sqrt(2 kappa^2 (1 - cos xi') + tau^2 xi'^2)/lambda^2; infinity when there is no minimum."""
    kappa = check_real("kappa", kappa, lo=0.0, lo_closed=True)
    tau = abs(check_real("tau", tau))
    e = _next_turn_minimum(kappa, tau)
    if e is None:
        return math.inf
    x = 2 * math.pi - e
    lam2 = kappa * kappa + tau * tau
    return kappa * math.sqrt(4 * math.sin(0.5 * e) ** 2 + (tau / kappa) ** 2 * x * x) / lam2


def is_admissible(kappa: ArrayLike, tau: ArrayLike, D: float) -> NDArray | bool:
    """True where the helix (kappa, tau) fits a rod of diameter D: kappa <= 2/D (72) and the next
    turn is at least D away (80)-(81).  Vectorised over kappa and tau."""
    D = check_real("D", D, lo=0.0)
    try:
        k, t = np.broadcast_arrays(np.asarray(kappa, float), np.asarray(tau, float))
    except (TypeError, ValueError):
        raise ParameterError(f"kappa = {kappa!r}, tau = {tau!r} are not numbers or arrays of numbers of one shape; "
                             "valid: kappa >= 0, tau finite") from None
    for name, arr in (("kappa", k), ("tau", t)):
        if not np.all(np.isfinite(arr)) or (name == "kappa" and np.any(arr < 0)):
            bad = arr[~np.isfinite(arr) | ((arr < 0) if name == "kappa" else False)].ravel()[0]
            raise ParameterError(f"{name} = {bad} is out of range; valid range: "
                                 f"{'>= 0' if name == 'kappa' else 'any finite number'}")
    out = np.array([kk * D <= 2.0 and turn_contact_distance(kk, tt) >= D for kk, tt in zip(k.ravel(), t.ravel(), strict=True)])
    out = out.reshape(k.shape)
    return bool(out) if out.ndim == 0 else out


@immutable
@dataclass(frozen=True)
class OptimalHelix:
    """The optimal (closely packed) helix for diameter D: the corner of the allowed region."""

    D: float
    kappa: float
    tau: float
    xi: float

    @property
    def pitch_over_radius(self) -> float:
        """2 pi tau/kappa (Maritan et al.: 2.512047...), from xi' alone (82)-(83): tau/kappa =
        sqrt(-xi' sin xi')/xi', independent of D (so also where kappa and tau underflow)."""
        return 2 * math.pi * np.sqrt(-self.xi * np.sin(self.xi)) / self.xi


@cache
def _corner_xi() -> float:
    return brentq(lambda x: float(contact_curve(1.0, x)[0]) - 2.0, XI_C + 1e-12, 2 * math.pi - 1e-12,
                  xtol=1e-15, rtol=1e-15)


#: Smallest diameter (in units 1/K) whose turn-contact limit is resolved in double precision:
#: the contact point then sits eps ~ (D K)^2/(2 pi) below xi' = 2 pi, and eps >= 1e-300.
D_MIN = 1e-145


@broadcasting('D')
def optimal_helix(D: float = 1.0) -> OptimalHelix:
    """Corner where the contact branch (82)-(83) meets kappa = 2/D (docs/errata.md item 16)."""
    D = check_real("D", D, lo=0.0)
    xi = _corner_xi()
    k, t = contact_curve(D, xi)
    return OptimalHelix(D=D, kappa=float(k), tau=float(t), xi=xi)


def critical_diameter(rod: Rod) -> float:
    """D0 = (4 + Gamma tau_o^2)/(2K), tau_o = D tau at the optimal-helix corner (docs/errata.md item 16):
    the diameter at which the optimal helix lies on the ellipse (50)."""
    check_rod(rod)
    rod.require_perversion_regime("critical_diameter")
    to = float(contact_curve(1.0, _corner_xi())[1])
    return (4.0 + rod.Gamma * to * to) / (2.0 * rod.K)


@immutable
@dataclass(frozen=True)
class ContactLimit:
    """Limit of the asymptotic helices of a perversion for a rod of diameter D (Figs. 13-14).

    ``kappa_max``/``tau`` is the tightest admissible asymptotic helix, ``tension_min`` its tension,
    ``active`` is 'turn contact' or 'kappa <= 2/D'.
    """

    D: float
    kappa_max: float
    tau: float
    tension_min: float
    active: str


@broadcasting('D')
def self_contact_limit(rod: Rod, D: float) -> ContactLimit:
    """Largest asymptotic curvature (smallest tension) before self-contact, for diameter D.

    For D < D0 the ellipse (50) meets the contact branch: on it kappa = a(xi)/D, tau = b(xi)/D, so
    the ellipse condition kappa^2 - K kappa + Gamma tau^2 = 0 becomes D = (a^2 + Gamma b^2)/(K a),
    solved for xi between the corner and 2 pi.  For D >= D0 the bound kappa = 2/D is active.
    """
    check_rod(rod)
    rod.require_perversion_regime("self_contact_limit")
    D = check_real("D", D, lo=0.0)
    K, G = rod.K, rod.Gamma
    D0 = critical_diameter(rod)
    if D * K < D_MIN:
        raise ParameterError(f"D = {D:.6g} is out of range for self_contact_limit; valid range: D >= "
                             f"{D_MIN:g}/K (thinner rods touch at kappa = K to double precision)")
    if D >= D0:
        k = 2.0 / D
        active = "kappa <= 2/D"
    else:  # turn contact
        def g(log_eps: float) -> float:
            a, b = (float(v) for v in _curve(math.exp(log_eps)))
            return (a * a + G * b * b) / (K * a) - D

        lo, hi = math.log(1e-300), math.log(2 * math.pi - _corner_xi())
        eps = math.exp(brentq(g, lo, hi, xtol=1e-14, rtol=1e-15))
        tau = float(_curve(eps, D)[1])
        # kappa on the ellipse (50) from tau, u = K - kappa = 2 G tau^2/(K + sqrt(K^2 - 4 G tau^2)),
        # then T from (52): no cancellation as kappa -> K
        u = 2 * G * tau * tau / (K + math.sqrt(K * K - 4 * G * tau * tau))
        k = K - u
        T = (K - (1 - G) * k) ** 1.5 * tau * math.sqrt(G / k) / G
        return ContactLimit(D=D, kappa_max=k, tau=tau, tension_min=T, active="turn contact")
    tau = math.sqrt(k * (K - k) / G)
    return ContactLimit(D=D, kappa_max=k, tau=tau, tension_min=tension_of_kappa(rod, k), active=active)


def contact_branches(D: float, n: int = 400) -> dict[str, tuple[NDArray, NDArray, NDArray]]:
    """The contact curve (82)-(83) for diameter D as two branches of ``n`` points each, each
    (xi', kappa, tau >= 0), with xi' clustered at both ends of its range (section 3.4, Fig. 12a):
    'valid' for xi' in (xi'_c, 2 pi), the distance minima on which the turns touch (docs/errata.md item 16),
    and 'maxima' for xi' in (pi, xi'_c), the distance maxima (no contact condition)."""
    D = check_real("D", D, lo=0.0)
    eps = 1e-9
    u = 0.5 * (1.0 - np.cos(np.linspace(0.0, math.pi, int(n))))  # clustered at both ends
    out = {}
    for name, a, b in (("valid", XI_C, 2.0 * math.pi - 1e-4), ("maxima", math.pi + eps, XI_C)):
        xi = a + (b - a) * u
        k, t = contact_curve(D, xi)
        out[name] = (xi, k, t)
    return out


def allowed_region_polygon(D: float, tau_max: float, n: int = 400) -> tuple[NDArray, NDArray]:
    """Closed boundary (kappa, tau) of the helices allowed for a rod of diameter D with
    0 <= tau <= tau_max (section 3.4, Fig. 12b): kappa <= 2/D (72) above the optimal helix, and
    left of the valid contact branch xi' in (xi'_o, 2 pi) of (82)-(83) below it (docs/errata.md item 16),
    ``n`` points on the branch, which ends at the origin (xi' = 2 pi)."""
    D = check_real("D", D, lo=0.0)
    tau_max = check_real("tau_max", tau_max, lo=0.0)
    opt = optimal_helix(D)
    k, t = contact_curve(D, np.linspace(opt.xi, 2.0 * math.pi, int(n)))
    k[-1] = t[-1] = 0.0
    if opt.tau <= tau_max:
        k = np.concatenate([[0.0, 2.0 / D], k])
        t = np.concatenate([[tau_max, tau_max], t])
    else:  # the corner lies above the window: start where the branch crosses tau = tau_max
        j = int(np.argmax(t <= tau_max))
        kc = float(np.interp(tau_max, [t[j], t[j - 1]], [k[j], k[j - 1]]))
        k = np.concatenate([[0.0, kc], k[j:]])
        t = np.concatenate([[tau_max, tau_max], t[j:]])
    return np.append(k, 0.0), np.append(t, tau_max)
