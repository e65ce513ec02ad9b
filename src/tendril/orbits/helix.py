"""The constant orbits X = X+ and X = X-: the asymptotic helices of a perversion drawn as rods."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import check_choice
from ..helices.equilibria import Helix, asymptotic_helix
from ..model.rod import Rod
from ..model.solution import arclength
from .base import RodOrbit

__all__ = ["HelixOrbit"]


class HelixOrbit(RodOrbit):
    """The constant orbit X(s) = X+ (or X-): an asymptotic helix of a perversion (section 3.2).

    Give one of ``tension``, ``kappa``, ``mu`` as for :func:`tendril.asymptotic_helix`;
    ``handedness`` 'right' gives X+ (torsion +tau), 'left' gives X- (eq. (145)).
    """

    def __init__(self, rod: Rod, tension: float | None = None, *, kappa: float | None = None,
                 mu: float | None = None, handedness: str = "right") -> None:
        check_choice("handedness", handedness, ("right", "left"))
        self.rod = rod
        self.helix: Helix = asymptotic_helix(rod, tension, kappa=kappa, mu=mu)
        self.handedness = handedness
        self.state = self.helix.state if handedness == "right" else self.helix.state_minus

    def evaluate(self, s: ArrayLike) -> NDArray:
        s = arclength(s)
        return np.broadcast_to(self.state, s.shape + (6,)).copy()

    def __repr__(self) -> str:
        return f"HelixOrbit(tension={self.helix.tension:.12g}, handedness={self.handedness!r}, rod={self.rod})"
