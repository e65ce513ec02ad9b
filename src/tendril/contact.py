"""Self-contact limits of helices (section 3.4, corrected by ERRATA 16).

Two constraints for a rod of diameter D: consecutive cross-sections do not overlap,
kappa <= 2/D (72), and consecutive turns do not intersect.  A point and its closest point on the
next turn satisfy (80)-(81) with xi' = lambda xi; only the branch xi' in (xi'_c, 2 pi),
tan xi'_c = xi'_c, consists of distance minima (ERRATA 16); on it (82)-(83) give the helices whose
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

from ._validate import check_real
from .helices import tension_of_kappa
from .rod import Rod

__all__ = ["XI_C", "contact_curve", "turn_contact_distance", "is_admissible", "OptimalHelix",
           "optimal_helix", "critical_diameter", "ContactLimit", "self_contact_limit"]

XI_C = 4.493409457909064  # root of tan x = x in (pi, 3 pi/2)
_RATIO_MAX = -math.sin(XI_C) / XI_C  # largest tau^2/kappa^2 with a distance minimum on the next turn


def contact_curve(D: float, xi: ArrayLike) -> tuple[NDArray, NDArray]:
    """(kappa, tau >= 0) of helices with touching turns, eqs. (82)-(83), for xi' in (xi'_c, 2 pi)."""
    D = check_real("D", D, lo=0.0)
    x = np.asarray(xi, dtype=float)
    s, c = np.sin(x), np.cos(x)
    den = D * (x - s)
    kappa = np.sqrt(x * x * (2 * (1 - c) - x * s)) / den
    tau = np.sqrt(np.maximum(x * s * (2 * (c - 1) + x * s), 0.0)) / den
    return kappa, tau


def _next_turn_minimum(kappa: float, tau: float) -> float | None:
    """xi' in (xi'_c, 2 pi) where the distance to the next turn is minimal, root of (81)."""
    if kappa == 0.0 or tau * tau >= _RATIO_MAX * kappa * kappa:
        return None  # the distance grows monotonically: no contact with the next turn
    k2, t2 = kappa * kappa, tau * tau
    return brentq(lambda x: k2 * math.sin(x) + t2 * x, XI_C, 2 * math.pi, xtol=1e-15, rtol=1e-15)


def turn_contact_distance(kappa: float, tau: float) -> float:
    """Smallest distance from a point of the helix (kappa, tau) to the next turn (79)-(81):
    sqrt(2 kappa^2 (1 - cos xi') + tau^2 xi'^2)/lambda^2; infinity when there is no minimum."""
    kappa = check_real("kappa", kappa, lo=0.0, lo_closed=True)
    tau = abs(check_real("tau", tau))
    x = _next_turn_minimum(kappa, tau)
    if x is None:
        return math.inf
    lam2 = kappa * kappa + tau * tau
    return math.sqrt(2 * kappa * kappa * (1 - math.cos(x)) + tau * tau * x * x) / lam2


def is_admissible(kappa: ArrayLike, tau: ArrayLike, D: float) -> NDArray | bool:
    """True where the helix (kappa, tau) fits a rod of diameter D: kappa <= 2/D (72) and the next
    turn is at least D away (80)-(81).  Vectorised over kappa and tau."""
    D = check_real("D", D, lo=0.0)
    k, t = np.broadcast_arrays(np.asarray(kappa, float), np.asarray(tau, float))
    out = np.array([kk * D <= 2.0 and turn_contact_distance(kk, tt) >= D for kk, tt in zip(k.ravel(), t.ravel(), strict=True)])
    out = out.reshape(k.shape)
    return bool(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class OptimalHelix:
    """The optimal (closely packed) helix for diameter D: the corner of the allowed region."""

    D: float
    kappa: float
    tau: float
    xi: float

    @property
    def pitch_over_radius(self) -> float:
        """2 pi tau/kappa (Maritan et al.: 2.512047...)."""
        return 2 * math.pi * self.tau / self.kappa


@cache
def _corner_xi() -> float:
    return brentq(lambda x: float(contact_curve(1.0, x)[0]) - 2.0, XI_C + 1e-12, 2 * math.pi - 1e-12,
                  xtol=1e-15, rtol=1e-15)


def optimal_helix(D: float = 1.0) -> OptimalHelix:
    """Corner where the contact branch (82)-(83) meets kappa = 2/D (ERRATA 16)."""
    D = check_real("D", D, lo=0.0)
    xi = _corner_xi()
    k, t = contact_curve(D, xi)
    return OptimalHelix(D=D, kappa=float(k), tau=float(t), xi=xi)


def critical_diameter(rod: Rod) -> float:
    """D0 = (4 + Gamma tau_o^2)/(2K), tau_o = D tau at the optimal-helix corner (ERRATA 16):
    the diameter at which the optimal helix lies on the ellipse (50)."""
    rod.require_perversion_regime("critical_diameter")
    to = float(contact_curve(1.0, _corner_xi())[1])
    return (4.0 + rod.Gamma * to * to) / (2.0 * rod.K)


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


def self_contact_limit(rod: Rod, D: float) -> ContactLimit:
    """Largest asymptotic curvature (smallest tension) before self-contact, for diameter D.

    For D < D0 the ellipse (50) meets the contact branch: on it kappa = a(xi)/D, tau = b(xi)/D, so
    the ellipse condition kappa^2 - K kappa + Gamma tau^2 = 0 becomes D = (a^2 + Gamma b^2)/(K a),
    solved for xi between the corner and 2 pi.  For D >= D0 the bound kappa = 2/D is active.
    """
    rod.require_perversion_regime("self_contact_limit")
    D = check_real("D", D, lo=0.0)
    K, G = rod.K, rod.Gamma
    D0 = critical_diameter(rod)
    if D >= D0:
        k = 2.0 / D
        active = "kappa <= 2/D"
    else:
        def g(x: float) -> float:
            a, b = (float(v) for v in contact_curve(1.0, x))
            return (a * a + G * b * b) / (K * a) - D

        x = brentq(g, _corner_xi(), 2 * math.pi - 1e-9, xtol=1e-15, rtol=1e-15)
        k = float(contact_curve(D, x)[0])
        active = "turn contact"
    tau = math.sqrt(k * (K - k) / G)
    return ContactLimit(D=D, kappa_max=k, tau=tau, tension_min=tension_of_kappa(rod, k), active=active)
