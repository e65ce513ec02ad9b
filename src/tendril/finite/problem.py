"""The finite clamped rod: a :class:`~tendril.Rod` of natural length L held at both ends (issue 9).

``ClampedRod(rod, length=L)`` or ``ClampedRod(rod, turns=N)`` with L = 2 pi N / K (N natural
turns of the unstressed ring of curvature K, section 2.3).  The clamps are those of
:class:`tendril.numerics.bc.ClampedEnds`: s = 0 at the origin with the identity frame, s = L on the
e3 axis with the frame rotated by 2 pi n about e3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validate import ParameterError, check_real
from ..model.rod import Rod, check_rod

__all__ = ["ClampedRod", "MAX_TURNS"]

#: the most natural turns a clamped rod may have (the mesh grows with L; 50 is the issue's range)
MAX_TURNS = 200.0


@dataclass(frozen=True)
class ClampedRod:
    """A rod of natural length ``length`` (or ``turns`` natural turns, L = 2 pi turns / K) clamped at
    both ends.  Give exactly one of ``length`` and ``turns``; both are set on the object."""

    rod: Rod
    #: given as None when the other is given; always a float on the object
    length: float = None  # type: ignore[assignment]
    turns: float = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        rod = check_rod(self.rod)
        if (self.length is None) == (self.turns is None):
            raise ParameterError(f"give exactly one of length and turns (got length = {self.length!r}, turns = "
                                 f"{self.turns!r}); L = 2 pi turns / K")
        hi = 2.0 * math.pi * MAX_TURNS / rod.K
        if self.turns is None:
            L = check_real("length", self.length, lo=0.0, hi=hi, hi_closed=True,
                           why=f" (at most {MAX_TURNS:g} natural turns, 2 pi {MAX_TURNS:g} / K)")
            object.__setattr__(self, "length", L)
            object.__setattr__(self, "turns", L * rod.K / (2.0 * math.pi))
        else:
            N = check_real("turns", self.turns, lo=0.0, hi=MAX_TURNS, hi_closed=True)
            object.__setattr__(self, "turns", N)
            object.__setattr__(self, "length", 2.0 * math.pi * N / rod.K)

    @property
    def L(self) -> float:
        """The natural length (the arclength of the rod, inextensible)."""
        return self.length

    @property
    def turn_length(self) -> float:
        """2 pi / K, the arclength of one natural turn."""
        return 2.0 * math.pi / self.rod.K
