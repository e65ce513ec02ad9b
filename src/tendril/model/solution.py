"""What every rod solution is, knowing only the model (section 2): a state X(s) along arclength.

:class:`RodSolution` is the one interface through which geometry (frames, centerlines, contact,
meshes, export; :mod:`tendril.geometry`) reads a solution: ``rod``, ``tension`` (|F|), ``domain``,
:meth:`~RodSolution.evaluate`, and two length scales that size the windows drawn or searched.
Solutions on the whole line with an asymptotic helix (perversions, connections, chains) refine it
as :class:`tendril.RodOrbit`; finite clamped rods will be solutions on [0, L].
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import ParameterError
from .rod import Rod

__all__ = ["RodSolution", "arclength"]


def arclength(s: ArrayLike) -> NDArray:
    """``s`` as a float array, or :class:`ParameterError` if it is not finite numbers."""
    try:
        x = np.asarray(s, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"s = {s!r} is not a number or an array of numbers; valid: finite arclengths") from None
    if not np.all(np.isfinite(x)):
        bad = x[~np.isfinite(x)].ravel()[0]
        raise ParameterError(f"s = {bad} is not finite; valid range: any finite arclength")
    return x


class RodSolution(ABC):
    """A solution X(s) = (F1, F2, F3, kappa1, kappa2, kappa3) of (22) on ``domain`` = (a, b).

    Subclasses provide ``rod``, ``tension`` (|F|, constant by (24)), :meth:`evaluate` and
    :attr:`turn_length`; ``domain`` defaults to the whole line and :attr:`core_half_length` to 0.
    """

    rod: Rod
    domain: tuple[float, float] = (-math.inf, math.inf)

    if TYPE_CHECKING:  # for type checkers only (a read-only property or an attribute in subclasses)

        @property
        @abstractmethod
        def tension(self) -> float:
            """|F|, constant along the solution by (24)."""

    @abstractmethod
    def evaluate(self, s: ArrayLike) -> NDArray:
        """State at arclength ``s``: shape (6,) for a scalar, s.shape + (6,) for an array."""

    @property
    @abstractmethod
    def turn_length(self) -> float:
        """Arclength of one turn of the rod's coils (2 pi/lambda for a helix, (37)): the unit in which
        windows around the solution are sized."""

    @property
    def core_half_length(self) -> float:
        """Half the arclength of the part that is not a plain helix (0 when there is none)."""
        return 0.0

    def curvature(self, s: ArrayLike) -> NDArray:
        """Curvature sqrt(kappa1^2 + kappa2^2) at ``s`` (eq. (6))."""
        X = self.evaluate(s)
        return np.hypot(X[..., 3], X[..., 4])

    def twist_density(self, s: ArrayLike) -> NDArray:
        """Twist density kappa3 at ``s`` (eq. (6))."""
        return self.evaluate(s)[..., 5]
