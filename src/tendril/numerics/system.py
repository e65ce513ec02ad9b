"""The system handed to the numerical methods: the Kirchhoff equations (26)-(31) in deviation form
about a reference state X* (:class:`KirchhoffSystem`), with the parameters packed for the compiled
kernels in one place (:func:`kernel_params`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..model.rod import Rod
from . import kernels as kn

__all__ = ["kernel_params", "KirchhoffSystem", "NUMERICAL_ERRORS"]

#: Floating-point exceptions that a shot or a Newton step can raise on extreme data (a division by
#: an exact zero in a compiled kernel, an overflow in a Python math function, a singular matrix):
#: the methods turn them into a failed shot or step with the reason, they never escape as such.
NUMERICAL_ERRORS: tuple[type[BaseException], ...] = (ZeroDivisionError, FloatingPointError, OverflowError,
                                                      np.linalg.LinAlgError)


def kernel_params(rod: Rod) -> NDArray:
    """(K, Lambda, Gamma, tau0): the parameter vector ``p`` of every compiled kernel."""
    return np.array([rod.K, rod.Lambda, rod.Gamma, rod.tau0])


@dataclass(frozen=True, eq=False)
class KirchhoffSystem:
    """Y' = g(X* + Y) for the deviation Y = X - X* from ``reference`` X*, a fixed point of (22) (a
    helix state: the kernels never form the constant g(X*) = 0), eqs. (26)-(31) with tau0.

    ``dimension`` is 6; ``params`` the kernel parameter vector."""

    rod: Rod
    reference: NDArray
    params: NDArray = field(init=False)
    dimension: int = 6

    def __post_init__(self) -> None:
        ref = np.array(self.reference, dtype=float)
        ref.setflags(write=False)
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "params", kernel_params(self.rod))

    def rhs(self, Y: NDArray) -> NDArray:
        """g(X* + Y) for Y of shape (6,) or (n, 6), by the compiled kernel (deviation form)."""
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        out = np.empty_like(Y)
        for i in range(Y.shape[0]):
            kn.dev_rhs(np.ascontiguousarray(Y[i]), self.reference, self.params, 0, out[i])
        return out
