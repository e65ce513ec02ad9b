"""The whole-line orbit with its asymptotic helix: the result base of perversions, connections,
periodic chains and their normal-form approximations, with its 3-D shape reached through
:mod:`tendril.geometry` (which reads any :class:`tendril.model.solution.RodSolution`).
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import ConvergenceError, ParameterError
from ..geometry.frame import rod_shape
from ..helices.equilibria import Helix
from ..model.solution import RodSolution, arclength

if TYPE_CHECKING:  # the self-contact search (SciPy's optimize, sparse, spatial) loads when it is used
    from ..geometry.thickness import SelfIntersection

__all__ = ["RodOrbit", "arclength", "check_count"]


def check_count(name: str, value: object, lo: int, hi: int) -> int:
    """``value`` as an int if it is an integer (not a bool) with lo <= value <= hi, else
    :class:`ParameterError` naming it with the valid range."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok and isinstance(value, (float, np.floating)) and float(value).is_integer():
        ok = True
    if not ok:
        raise ParameterError(f"{name} = {value!r} is not an integer; valid range: {lo} <= {name} <= {hi}")
    v = int(value)  # type: ignore[call-overload]
    if not lo <= v <= hi:
        raise ParameterError(f"{name} = {v} is out of range; valid range: {lo} <= {name} <= {hi}")
    return v


class RodOrbit(RodSolution):
    """A solution X(s) of (22) on the whole line, asymptotic to ``helix`` (X+) as s -> -infinity.

    Subclasses provide ``rod``, ``helix`` and :meth:`evaluate`, and where they have one the
    ``width`` of the non-helical core and the half-length ``s_core`` of the computed part.
    """

    helix: Helix

    @property
    def tension(self) -> float:
        """|F|, the tension of the asymptotic helix."""
        return self.helix.tension

    @property
    def width(self) -> float:
        """Arclength of the non-helical core (0 for a helix)."""
        return 0.0

    @property
    def s_core(self) -> float:
        """Half-length of the computed core, beyond which the orbit is its linear tail (0 for a helix)."""
        return 0.0

    @property
    def turn_length(self) -> float:
        """Arclength of one turn of the asymptotic helix, 2 pi/lambda (37)."""
        return 2.0 * math.pi / self.helix.wavenumber

    @property
    def core_half_length(self) -> float:
        return 0.5 * float(self.width)

    def centerline(self, s: ArrayLike) -> NDArray:
        """Centerline x(s), shape (n, 3), asymptotic helix axis along e3 (see :mod:`tendril.geometry.frame`)."""
        return rod_shape(self, s).x

    def frame(self, s: ArrayLike) -> NDArray:
        """Directors at ``s``: shape (n, 3, 3), row i is d_i in the fixed basis (e1, e2, e3)."""
        return rod_shape(self, s).d

    @functools.cached_property
    def self_intersection(self) -> SelfIntersection | None:
        """Where the centerline passes through itself, a :class:`tendril.geometry.thickness.SelfIntersection`
        (arclengths s1, s2 and the point), searched over the computed core (``s_core``, if the orbit
        has one) plus two helix turns each side; None if it does not.  Computed on first access;
        :class:`ConvergenceError` if that window is longer than the frame integration allows (orbits
        with cores of ~1e5, towards T = 0)."""
        from ..geometry.thickness import first_self_intersection

        S = self.s_core + 2.0 * self.turn_length
        try:
            return first_self_intersection(self, (-S, S))
        except ParameterError as e:  # the window is the orbit's own, not the caller's: say what failed
            raise ConvergenceError(
                f"the self-intersection search was not done: it integrates the centerline over s in [-{S:.6g}, "
                f"{S:.6g}] (the computed core, s_core = {self.s_core:.6g}, plus two helix turns), and the frame "
                f"integration refuses that window ({e}); search a shorter window with "
                "tendril.geometry.thickness.first_self_intersection(orbit, (s1, s2))") from None

    @property
    def self_intersecting(self) -> bool:
        """Whether the centerline passes through itself (see :attr:`self_intersection`)."""
        return self.self_intersection is not None


