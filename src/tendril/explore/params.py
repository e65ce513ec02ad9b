"""The state of one explorer view: parameters read from a query string, checked by the API's own
validators (:func:`tendril._validate.check_real`, :class:`tendril.Rod`, :func:`tendril.asymptotic_helix`),
with every size bounded, and the presets.

A view is one rod and one load (section 3.2):

* scaled units (section 2.3): ``Lambda`` and ``Gamma`` (or ``nu``, the Poisson ratio of a circular
  section: Lambda = 1, Gamma = 1/(1 + nu), docs/errata.md #3), one of ``T`` (tension, 0 < T < K^2/Gamma),
  ``mu`` (= sqrt(T) - K/sqrt(Gamma), (88)) or ``ext`` (the fractional extension delta of the
  perversion spring (63), 0 < delta < 1), and the rod diameter ``D`` (in 1/K);
* a finite rod clamped at both ends (issue 9, :mod:`tendril.finite`): the rod as above, ``N``
  natural turns (length L = 2 pi N/K) and the end distance ``z`` as a fraction of L (instead of the
  load), and ``D``;
* SI units (``units=si``): Young's modulus ``E`` (Pa), ``nu``, the wire diameter ``wire`` (m), the
  radius of the unstressed coil ``R`` (m, K = 1/R) and the force ``F`` (N); the rod diameter is the
  wire's.

``turns`` (helix turns shown beyond the core on each side, 0.5 to 10) is the only size the page
chooses; the number of rings, points and integration steps follows from it and is capped
(:data:`MAX_RINGS`, :data:`MAX_STEPS`), so no request can ask for more.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .._validate import ParameterError, check_choice, check_real
from ..helices.equilibria import Helix, asymptotic_helix
from ..helices.springs import perversion_spring_tension
from ..model.rod import RATIO_RANGE, CrossSection, Rod

__all__ = ["View", "ClampedView", "parse_view", "N_RANGE", "PRESETS", "MAX_RINGS", "MAX_STEPS", "KEYS", "SI_RANGE", "D_RANGE",
           "TURNS_RANGE"]

#: Largest number of rings of the drawn tube (and of points of the profiles and of the orbit).
MAX_RINGS = 1500
#: Largest number of integration steps of the drawn centerline (:func:`tendril.rod_shape`).
MAX_STEPS = 40_000
#: Range of the SI inputs E (Pa), wire diameter and coil radius (m): the section's d^4 and E I K^2 must
#: stay normal doubles (the same range as the command line's --E, --wire-diameter, --curvature).
SI_RANGE = (1e-30, 1e30)
#: Range of the rod diameter D in units of 1/K: beyond 10/K the rod is thicker than ten coil radii.
D_RANGE = (0.0, 10.0)
#: Range of ``turns``.
TURNS_RANGE = (0.5, 10.0)
#: Range of the natural turns N of a clamped rod (a solve from the straight state takes ~1 s up to
#: N = 4, ~7 s at N = 6 and ~15 s at N = 8; warm-started, a few ms).
N_RANGE = (1.0, 4.0)
#: Every key a view's query string may hold.
KEYS = ("units", "Lambda", "Gamma", "nu", "T", "mu", "ext", "D", "E", "wire", "R", "F", "turns", "N", "z")
_LOADS = ("T", "mu", "ext")


@dataclass(frozen=True)
class View:
    """One validated view: the ``rod``, its asymptotic ``helix`` at the load, the diameter ``D`` (units
    1/K), ``turns``, whether the input was SI (``si``), and ``query``: the canonical state (the keys
    that were given, as numbers), from which the same view is parsed again."""

    rod: Rod
    helix: Helix
    D: float
    turns: float
    si: bool
    query: dict[str, float | str]

    @property
    def tension(self) -> float:
        return self.helix.tension


@dataclass(frozen=True)
class ClampedView:
    """One validated view of a finite rod clamped at both ends: the ``rod``, ``N`` natural turns, the end
    distance as the fraction ``z`` of the length, the diameter ``D`` and the canonical ``query``."""

    rod: Rod
    N: float
    z: float
    D: float
    query: dict[str, float | str]

    @property
    def length(self) -> float:
        """L = 2 pi N/K."""
        return 2.0 * math.pi * self.N / self.rod.K


def _number(q: Mapping[str, str], name: str, **bounds: float | bool | str) -> float:
    """``q[name]`` as a float checked by :func:`check_real` (text that is no number is refused by it too,
    with the valid range)."""
    text = q[name].strip()
    try:
        value: object = float(text)
    except ValueError:
        value = text
    return check_real(name, value, **bounds)  # type: ignore[arg-type]


def parse_view(q: Mapping[str, str]) -> View | ClampedView:
    """The :class:`View` (or, with ``N`` or ``z``, the :class:`ClampedView`) of the query ``q`` (text
    values); :class:`ParameterError` naming the first bad parameter, its value and its valid range."""
    unknown = sorted(set(q) - set(KEYS))
    if unknown:
        raise ParameterError(f"unknown parameter {unknown[0]!r}; valid: {', '.join(KEYS)}")
    units = check_choice("units", q.get("units", "scaled"), ("scaled", "si"))
    if units == "scaled" and ("N" in q or "z" in q):
        return _clamped(q)
    turns = _number(q, "turns", lo=TURNS_RANGE[0], hi=TURNS_RANGE[1], lo_closed=True,
                    hi_closed=True) if "turns" in q else 3.0
    query: dict[str, float | str] = {}
    if units == "si":
        query, rod, helix, D = _si(q)
    else:
        query, rod, helix, D = _scaled(q)
    if "turns" in q:
        query["turns"] = turns
    return View(rod=rod, helix=helix, D=D, turns=turns, si=units == "si", query=query)


def _only(q: Mapping[str, str], allowed: tuple[str, ...], what: str) -> None:
    extra = sorted(set(q) - set(allowed) - {"units", "turns"})
    if extra:
        raise ParameterError(f"{extra[0]} is not a parameter of {what}; valid: {', '.join(allowed)}")


def _scaled_rod(q: Mapping[str, str], query: dict[str, float | str]) -> Rod:
    """The rod of ``Lambda`` and ``Gamma`` or of ``nu`` (recorded in ``query``)."""
    if "nu" in q:
        if "Gamma" in q or "Lambda" in q:
            raise ParameterError("give Gamma (and Lambda) or nu, the Poisson ratio of a circular section "
                                 "(Lambda = 1, Gamma = 1/(1 + nu)), not both")
        nu = _number(q, "nu", lo=-1.0, hi=0.5, hi_closed=True, why=" (Poisson ratio)")
        rod = Rod(Lambda=1.0, Gamma=1.0 / (1.0 + nu))
        query["nu"] = nu
    else:
        Lambda, Gamma = (_number(q, k, lo=RATIO_RANGE[0], hi=RATIO_RANGE[1], lo_closed=True, hi_closed=True)
                         if k in q else default for k, default in (("Lambda", 1.0), ("Gamma", 0.75)))
        rod = Rod(Lambda=Lambda, Gamma=Gamma)  # the Rod's validators: ranges of Lambda and Gamma
        query |= {"Lambda": Lambda, "Gamma": Gamma}
    return rod


def _diameter(q: Mapping[str, str], query: dict[str, float | str]) -> float:
    D = _number(q, "D", lo=D_RANGE[0], hi=D_RANGE[1], hi_closed=True, why=" (rod diameter, units 1/K)") \
        if "D" in q else 0.5
    query["D"] = D
    return D


def _clamped(q: Mapping[str, str]) -> ClampedView:
    _only(q, ("Lambda", "Gamma", "nu", "N", "z", "D"), "a finite rod")
    if "turns" in q:
        raise ParameterError("turns is not a parameter of a finite rod (it is drawn whole); valid: Lambda, Gamma, "
                             "nu, N, z, D")
    query: dict[str, float | str] = {}
    rod = _scaled_rod(q, query)
    rod.require_perversion_regime("the explorer's finite rod")
    N = _number(q, "N", lo=N_RANGE[0], hi=N_RANGE[1], lo_closed=True, hi_closed=True,
                why=" (natural turns of the clamped rod)") if "N" in q else 2.0
    z = _number(q, "z", lo=0.0, hi=1.0, why=" (end distance as a fraction of the length L = 2 pi N/K)") \
        if "z" in q else 0.8
    query |= {"N": N, "z": z}
    return ClampedView(rod=rod, N=N, z=z, D=_diameter(q, query), query=query)


def _scaled(q: Mapping[str, str]) -> tuple[dict[str, float | str], Rod, Helix, float]:
    _only(q, ("Lambda", "Gamma", "nu", *_LOADS, "D"), "scaled units")
    query: dict[str, float | str] = {}
    rod = _scaled_rod(q, query)
    given = [k for k in _LOADS if k in q]
    if len(given) > 1:
        raise ParameterError(f"give one of T, mu, ext, not {' and '.join(given)}")
    load = given[0] if given else "mu"
    if load == "ext":
        delta = _number(q, "ext", lo=0.0, hi=1.0, why=" (fractional extension of the perversion spring (63))")
        helix = asymptotic_helix(rod, perversion_spring_tension(rod, 2.0 * math.pi * delta / rod.K))
        query["ext"] = delta
    else:
        if load == "T":  # the ranges of asymptotic_helix (52), here also for text that is no number
            value = _number(q, "T", lo=0.0, hi=rod.critical_tension, why=" (0 < T < K^2/Gamma)")
            helix = asymptotic_helix(rod, value)
        else:
            phic = rod.K / math.sqrt(rod.Gamma)
            value = _number(q, "mu", lo=-phic, hi=0.0, why=" (mu = sqrt(T) - K/sqrt(Gamma))") if given else -0.1
            helix = asymptotic_helix(rod, mu=value)
        query[load] = value
    return query, rod, helix, _diameter(q, query)


def _si(q: Mapping[str, str]) -> tuple[dict[str, float | str], Rod, Helix, float]:
    _only(q, ("E", "nu", "wire", "R", "F"), "SI units")
    missing = [k for k in ("E", "nu", "wire", "R", "F") if k not in q]
    if missing:
        raise ParameterError(f"SI units need E, nu, wire, R and F; missing: {', '.join(missing)}")
    why = " (SI units; the section's d^4 and E I K^2 must be normal doubles)"
    E, wire, R = (_number(q, k, lo=SI_RANGE[0], hi=SI_RANGE[1], lo_closed=True, hi_closed=True, why=why)
                  for k in ("E", "wire", "R"))
    nu = _number(q, "nu", lo=-1.0, hi=0.5, hi_closed=True, why=" (Poisson ratio)")
    F = _number(q, "F", lo=0.0, why=" (force in N)")
    rod = Rod.from_material(E=E, poisson=nu, section=CrossSection.circle(wire), curvature=1.0 / R)
    assert rod.scales is not None
    Fmax = rod.critical_tension * rod.scales.force_N
    if not F < Fmax:
        raise ParameterError(f"F = {F:.6g} is out of range; valid range: (0, {Fmax:.6g}) N (K^2/Gamma in units "
                             f"of EI1 K^2 = {rod.scales.force_N:.6g} N)")
    helix = asymptotic_helix(rod, F / rod.scales.force_N)
    D = check_real("D", wire / R, lo=D_RANGE[0], hi=D_RANGE[1], hi_closed=True,
                   why=" (wire diameter over coil radius)")
    return {"units": "si", "E": E, "nu": nu, "wire": wire, "R": R, "F": F}, rod, helix, D


#: name -> (label, query): starting points the page offers (scaled units).
PRESETS: dict[str, tuple[str, dict[str, str]]] = {
    "paper": ("the paper's defaults (K = 1, Lambda = 1, Gamma = 3/4, mu = -0.1)",
              {"Lambda": "1", "Gamma": "0.75", "mu": "-0.1", "D": "0.5"}),
    "telephone": ("telephone cord (round PVC, nu = 0.45, thick coils: D = 0.8/K)",
                  {"nu": "0.45", "T": "0.6", "D": "0.8"}),
    # a flat ribbon 3:1 (bending about its thin direction: Lambda = 9; Gamma = mu J/(E I1) for nu = 0.5)
    "cucumber": ("cucumber tendril ribbon (3:1 section, nu = 0.5: Lambda = 9, Gamma = 1.05)",
                 {"Lambda": "9", "Gamma": "1.05", "T": "0.5", "D": "0.4"}),
    "dna": ("DNA-like (isotropic, Gamma = 0.7, thin: D = 0.1/K)",
            {"Lambda": "1", "Gamma": "0.7", "T": "1.0", "D": "0.1"}),
}
