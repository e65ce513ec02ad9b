"""Common interface of rod solutions given as a state X(s) along arclength.

Exact perversions (:class:`tendril.Perversion`) and their normal-form approximations share it, so
that both can be evaluated, compared and drawn alike.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import ParameterError
from .helices import Helix
from .rod import Rod

__all__ = ["RodOrbit", "arclength"]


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


class RodOrbit(ABC):
    """A solution X(s) = (F1, F2, F3, kappa1, kappa2, kappa3) of (22) on the whole line.

    Subclasses provide ``rod``, ``helix`` (the asymptotic helix) and :meth:`evaluate`.
    """

    rod: Rod
    helix: Helix

    @abstractmethod
    def evaluate(self, s: ArrayLike) -> NDArray:
        """State at arclength ``s``: shape (6,) for a scalar, (n, 6) for an array of n values."""

    def curvature(self, s: ArrayLike) -> NDArray:
        """Curvature sqrt(kappa1^2 + kappa2^2) at ``s`` (eq. (6))."""
        X = self.evaluate(s)
        return np.hypot(X[..., 3], X[..., 4])

    def twist_density(self, s: ArrayLike) -> NDArray:
        """Twist density kappa3 at ``s`` (eq. (6))."""
        return self.evaluate(s)[..., 5]

    def centerline(self, s: ArrayLike) -> NDArray:
        """Centerline x(s), shape (n, 3), asymptotic helix axis along e3 (see :mod:`tendril.frame`)."""
        from .frame import rod_shape

        return rod_shape(self, s).x

    @functools.cached_property
    def self_intersection(self) -> Any:
        """Where the centerline passes through itself, a :class:`tendril.rod_contact.SelfIntersection`
        (arclengths s1, s2 and the point), searched over the computed core (``s_core``, if the orbit
        has one) plus two helix turns each side; None if it does not.  Computed on first access."""
        from .rod_contact import first_self_intersection

        S = getattr(self, "s_core", 0.0) + 2.0 * 2.0 * math.pi / self.helix.wavenumber
        return first_self_intersection(self, (-S, S))

    @property
    def self_intersecting(self) -> bool:
        """Whether the centerline passes through itself (see :attr:`self_intersection`)."""
        return self.self_intersection is not None

    def frame(self, s: ArrayLike) -> NDArray:
        """Directors at ``s``: shape (n, 3, 3), row i is d_i in the fixed basis (e1, e2, e3)."""
        from .frame import rod_shape

        return rod_shape(self, s).d
