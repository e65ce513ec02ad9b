"""The scaled rod parameters (section 2.3-2.4) and their construction from material data.

Scaled units (eqs. (14)-(16)): moments in EI1/L, forces in EI1/L^2, lengths and arclength in L.
``Rod.from_material`` chooses L = 1/K~ (the radius of the unstressed ring, docs/errata.md item 11), so that
K = 1 and the numbers stay well scaled; the scales are kept so that every result can be given in
SI units as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validate import ParameterError, check_choice, check_real

__all__ = ["Rod", "Scales", "CrossSection", "check_rod", "K_RANGE", "RATIO_RANGE", "SI_UNITS", "SCALED_UNITS"]

GAMMA_SUPERCRITICAL = 4.0 / 3.0

#: Valid range of K (in the user's length unit): the results scale as F ~ K^2, kappa ~ K and the
#: first integral I2 = T^2 ~ K^4 (docs/errata.md item 2), which stays a normal double for these K
#: (with Gamma in RATIO_RANGE, T^2 <= K^4/Gamma^2 <= 1e224, K^4 >= 1e-200).
K_RANGE = (1e-50, 1e50)
#: Valid range of the stiffness ratios Lambda = I2/I1 and Gamma = muJ/(EI1) (and of |tau0|/K): the
#: equations (26)-(31) divide by Lambda and Gamma and the spectrum at the helices (docs/errata.md item 9) holds
#: Lambda^2 Gamma^4 and 1/(Gamma^2 Lambda^2), which overflow or lose every digit for ratios near
#: 1e+-300.  1e12 is a ribbon of aspect ratio 1e6 (a 1 um thick, 1 m wide strip), far beyond the
#: Kirchhoff rod (unshearable, inextensible, thin) that the model is.
RATIO_RANGE = (1e-12, 1e12)


@dataclass(frozen=True)
class CrossSection:
    """Cross-section geometry (SI, metres): area and the three geometric constants.

    ``I1`` is the second moment about the d1 axis (bending kappa1), ``I2`` about d2, ``J`` the
    torsion constant (Saint-Venant).  Use :meth:`circle`, :meth:`ellipse`, :meth:`rectangle`.
    """

    kind: str
    width1: float
    width2: float
    area: float
    I1: float
    I2: float
    J: float

    @property
    def diameter(self) -> float:
        """Largest width (m): the rod diameter that enters self-contact."""
        return max(self.width1, self.width2)

    @classmethod
    def circle(cls, diameter: float) -> CrossSection:
        """Solid circle: I1 = I2 = pi d^4/64, J = pi d^4/32."""
        d = check_real("diameter", diameter, lo=0.0)
        i = math.pi * d**4 / 64.0
        return cls("circle", d, d, math.pi * d * d / 4.0, i, i, 2.0 * i)

    @classmethod
    def ellipse(cls, width1: float, width2: float) -> CrossSection:
        """Solid ellipse with full widths ``width1`` along d1 and ``width2`` along d2.

        With semi-axes a = width1/2, b = width2/2: I1 = pi a b^3/4, I2 = pi a^3 b/4,
        J = pi a^3 b^3/(a^2 + b^2).
        """
        a = check_real("width1", width1, lo=0.0) / 2.0
        b = check_real("width2", width2, lo=0.0) / 2.0
        return cls(
            "ellipse", 2 * a, 2 * b, math.pi * a * b, math.pi * a * b**3 / 4.0,
            math.pi * a**3 * b / 4.0, math.pi * a**3 * b**3 / (a * a + b * b),
        )

    @classmethod
    def rectangle(cls, width1: float, width2: float) -> CrossSection:
        """Solid rectangle, ``width1`` along d1 and ``width2`` along d2.

        I1 = w1 w2^3/12, I2 = w1^3 w2/12; J by the Saint-Venant series
        J = (a b^3/3)[1 - (192/pi^5)(b/a) sum_{n odd} tanh(n pi a/(2b))/n^5], a >= b.
        """
        w1 = check_real("width1", width1, lo=0.0)
        w2 = check_real("width2", width2, lo=0.0)
        a, b = max(w1, w2), min(w1, w2)
        series = sum(math.tanh(n * math.pi * a / (2 * b)) / n**5 for n in range(1, 60, 2))
        J = a * b**3 / 3.0 * (1.0 - 192.0 / math.pi**5 * (b / a) * series)
        return cls("rectangle", w1, w2, w1 * w2, w1 * w2**3 / 12.0, w1**3 * w2 / 12.0, J)


@dataclass(frozen=True)
class Scales:
    """Unit scales of a rod built from material data (SI).

    ``length_m`` is L, ``EI1`` the bending stiffness about d1 (N m^2); forces scale with
    EI1/L^2 and moments with EI1/L (eq. (15)).  This is the whole unit layer (no pint): every kind
    of quantity the results hold is one power of L times one of EI1, so a conversion is one
    multiplication (:meth:`to_si`, :data:`SI_UNITS`), tested in tests/test_units.py and
    tests/test_broadcast.py against values formed by hand.
    """

    length_m: float
    EI1: float
    E: float
    poisson: float
    section: CrossSection

    @property
    def force_N(self) -> float:
        return self.EI1 / self.length_m**2

    @property
    def moment_Nm(self) -> float:
        return self.EI1 / self.length_m

    def to_si(self, value: ArrayLike, kind: str) -> Any:
        """Convert a scaled ``value`` of ``kind`` (one of :data:`SI_UNITS`: 'length', 'force',
        'moment', 'curvature', 'stiffness' (force per length), 'energy') to SI (the unit
        ``SI_UNITS[kind]``).  Broadcasts like a NumPy ufunc: an array in gives an array out."""
        check_choice("kind", kind, tuple(SI_UNITS))
        return _finite("value", value) * self._factor(kind)

    def from_si(self, value: ArrayLike, kind: str) -> Any:
        """Inverse of :meth:`to_si` (broadcasts too)."""
        check_choice("kind", kind, tuple(SI_UNITS))
        return _finite("value", value) / self._factor(kind)

    def _factor(self, kind: str) -> float:
        L = self.length_m
        return {
            "length": L, "force": self.force_N, "moment": self.moment_Nm,
            "curvature": 1.0 / L, "stiffness": self.force_N / L, "energy": self.moment_Nm,
        }[kind]


#: the SI unit of each kind of quantity that :meth:`Scales.to_si` converts
SI_UNITS = {"length": "m", "force": "N", "moment": "N m", "curvature": "1/m", "stiffness": "N/m", "energy": "J"}
#: the scaled unit of each kind (eqs. (14)-(16)): L is the length unit in which K is given (1/K of the
#: unstressed ring for a rod from :meth:`Rod.from_material`), EI1 = 1
SCALED_UNITS = {"length": "L", "force": "EI1/L^2", "moment": "EI1/L", "curvature": "1/L", "stiffness": "EI1/L^3",
                "energy": "EI1/L"}


def _finite(name: str, value: ArrayLike) -> Any:
    """``value`` as a float (a scalar in) or a float array (an array in), all finite."""
    if np.ndim(value) == 0:
        return check_real(name, value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number or an array of numbers") from None
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise ParameterError(f"{name} = {bad} (in an array) is out of range; valid: finite numbers")
    return arr


@dataclass(frozen=True)
class Rod:
    """Scaled parameters of an intrinsically curved Kirchhoff rod (eqs. (19)-(21)).

    Parameters
    ----------
    K : intrinsic curvature kappa^(u) = (K, 0, tau0), in the user's length unit;
        1e-50 <= K <= 1e50 (:data:`K_RANGE`).
    Lambda : I2/I1, ratio of bending stiffnesses; 1e-12 <= Lambda <= 1e12 (:data:`RATIO_RANGE`;
        1 for a circle, << 1 or >> 1 for a thin ribbon).
    Gamma : muJ/(EI1), torsional over bending stiffness; 1e-12 <= Gamma <= 1e12 (1/(1+sigma) for a
        circle, docs/errata.md item 3).  The perversion analysis needs Gamma < 4/3 (docs/errata.md item 8).
    tau0 : intrinsic twist (0 for the paper's perversion; used by the helical spring (66));
        |tau0| <= 1e12 K.
    scales : SI scales when built by :meth:`from_material`, else None.
    """

    K: float = 1.0
    Lambda: float = 1.0
    Gamma: float = 0.75
    tau0: float = 0.0
    scales: Scales | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        why = " (stiffness ratios beyond 1e+-12 are outside the thin-rod model and the double range of the "\
              "spectrum, see tendril.model.rod.RATIO_RANGE)"
        K = check_real("K", self.K, lo=K_RANGE[0], hi=K_RANGE[1], lo_closed=True, hi_closed=True,
                       why=" (K^4 must be a normal double, see tendril.model.rod.K_RANGE; choose the length unit)")
        object.__setattr__(self, "K", K)
        for name in ("Lambda", "Gamma"):
            object.__setattr__(self, name, check_real(name, getattr(self, name), lo=RATIO_RANGE[0], hi=RATIO_RANGE[1],
                                                      lo_closed=True, hi_closed=True, why=why))
        object.__setattr__(self, "tau0", check_real("tau0", self.tau0, lo=-RATIO_RANGE[1] * K, hi=RATIO_RANGE[1] * K,
                                                    lo_closed=True, hi_closed=True, why=" (|tau0| <= 1e12 K)"))

    @property
    def critical_tension(self) -> float:
        """T_c = K^2/Gamma, where the straight rod loses stability (section 4, eq. (84))."""
        return self.K**2 / self.Gamma

    def require_perversion_regime(self, what: str) -> None:
        """Raise unless Gamma < 4/3 and tau0 = 0, the hypotheses of sections 3.2 and 4-7."""
        if not self.Gamma < GAMMA_SUPERCRITICAL:
            raise ParameterError(
                f"Gamma = {self.Gamma:.12g} is out of range for {what}; valid range: (0, 4/3) "
                "(for Gamma >= 4/3 the bifurcation is subcritical and (52) has two roots, docs/errata.md item 8)"
            )
        if self.tau0 != 0.0:
            raise ParameterError(
                f"tau0 = {self.tau0:.12g} is out of range for {what}; valid value: 0 "
                "(perversions join helices of opposite torsion, which needs no intrinsic twist)"
            )

    @classmethod
    def from_material(
        cls,
        *,
        E: float,
        poisson: float,
        section: CrossSection,
        curvature: float,
        twist: float = 0.0,
    ) -> Rod:
        """Rod from Young's modulus ``E`` (Pa), Poisson ratio, cross-section and intrinsic
        ``curvature`` (1/m; ``twist`` 1/m).

        Shear modulus mu = E/(2(1+poisson)); Lambda = I2/I1; Gamma = mu J/(E I1).  The length
        unit is L = 1/curvature, so the returned rod has K = 1 and ``scales`` set.
        """
        if not isinstance(section, CrossSection):
            raise ParameterError(f"section = {section!r} is not a CrossSection; use CrossSection.circle(d), "
                                 ".ellipse(w1, w2) or .rectangle(w1, w2)")
        E = check_real("E", E, lo=0.0)
        nu = check_real("poisson", poisson, lo=-1.0, hi=0.5, hi_closed=True)
        K_si = check_real("curvature", curvature, lo=0.0)
        tw = check_real("twist", twist)
        mu = E / (2.0 * (1.0 + nu))
        L = 1.0 / K_si
        scales = Scales(length_m=L, EI1=E * section.I1, E=E, poisson=nu, section=section)
        return cls(K=1.0, Lambda=section.I2 / section.I1, Gamma=mu * section.J / (E * section.I1),
                   tau0=tw * L, scales=scales)

    def si(self, value: ArrayLike, kind: str) -> Any:
        """A scaled value (or array, broadcast) in SI units (:data:`SI_UNITS`); needs a rod built
        by :meth:`from_material`."""
        if self.scales is None:
            raise ParameterError("this Rod has no SI scales; build it with Rod.from_material(...)")
        return self.scales.to_si(value, kind)


def check_rod(rod: object) -> Rod:
    """``rod`` if it is a :class:`Rod`, else :class:`ParameterError` saying how to make one."""
    if not isinstance(rod, Rod):
        raise ParameterError(f"rod = {rod!r} is not a tendril.Rod; make one with Rod(K=1, Lambda=1, Gamma=0.75) "
                             "or Rod.from_material(...)")
    return rod
