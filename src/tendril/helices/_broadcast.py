"""Arrays in, arrays out: :func:`broadcasting` lets a closed-form helper of scalars take NumPy arrays
for its named arguments and broadcast them like a ufunc.

The helpers of section 3 solve (52) and the contact conditions (80)-(83) by safeguarded scalar
Newton iterations written for full relative precision at the ends of their ranges (T -> 0,
T -> K^2/Gamma, D -> 0); rather than a second, vectorised copy of each of them, the decorated
function is applied at every point of the broadcast shape (``np.ndindex``), so that an array result
is exactly the loop of scalar results.  A float result becomes an array of that shape; a result
dataclass (:class:`tendril.Helix`, :class:`tendril.helices.contact.ContactLimit`, ...) becomes one
instance whose fields are arrays of that shape (a vector field gets trailing axes: ``state`` of
shape ``shape + (6,)``; strings an array of strings).  Scalars in give exactly the scalar function.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np

from .._validate import ParameterError

__all__ = ["broadcasting"]

F = TypeVar("F", bound=Callable[..., Any])


def broadcasting(*names: str) -> Callable[[F], F]:
    """Decorator: the arguments ``names`` of the function may be arrays (broadcast together)."""

    def decorate(fn: F) -> F:
        sig = inspect.signature(fn)
        missing = [n for n in names if n not in sig.parameters]
        if missing:
            raise TypeError(f"{fn.__name__} has no argument {missing[0]!r}")

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if all(np.ndim(a) == 0 for a in args) and all(np.ndim(v) == 0 for v in kwargs.values()):
                return fn(*args, **kwargs)
            bound = sig.bind(*args, **kwargs)
            arrays = {n: bound.arguments[n] for n in names if n in bound.arguments and np.ndim(bound.arguments[n]) > 0}
            if not arrays:
                return fn(*args, **kwargs)
            try:
                grid = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in arrays.values()))
            except (TypeError, ValueError):
                shapes = ", ".join(f"{n}: {np.shape(v)}" for n, v in arrays.items())
                raise ParameterError(f"{', '.join(arrays)} are not numbers or arrays of numbers that broadcast "
                                     f"together ({shapes})") from None
            shape = grid[0].shape
            if grid[0].size == 0:
                raise ParameterError(f"{', '.join(arrays)}: empty arrays (shape {shape}); give at least one value")
            results = []
            for idx in np.ndindex(shape):
                for n, a in zip(arrays, grid, strict=True):
                    bound.arguments[n] = float(a[idx])
                try:
                    results.append(fn(*bound.args, **bound.kwargs))
                except ParameterError as e:
                    raise ParameterError(f"{e} (at index {idx} of the broadcast shape {shape})") from None
            return _stack(results, shape)

        return cast(F, wrapper)

    return decorate


def _stack(results: list[Any], shape: tuple[int, ...]) -> Any:
    first = results[0]
    if dataclasses.is_dataclass(first) and not isinstance(first, type):
        fields = {f.name: _stack([getattr(r, f.name) for r in results], shape)
                  for f in dataclasses.fields(first) if f.init}
        return type(first)(**fields)
    arr = np.array(results)
    return arr.reshape(shape + arr.shape[1:])
