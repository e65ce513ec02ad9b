"""Truly immutable result dataclasses: :func:`immutable` makes every NumPy array a frozen dataclass
holds read-only (:func:`read_only`: in place, or a copy of a view) and gives it an ``==`` that compares
arrays as values (frozen dataclasses compare fields with ``==``, which raises on arrays).
Hand-written: dataclasses know nothing of arrays and NumPy has no frozen-array type."""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, TypeVar

import numpy as np

__all__ = ["immutable", "read_only"]

C = TypeVar("C", bound=type)


def read_only(a: Any) -> np.ndarray:
    """``a`` as a read-only array: frozen in place when it owns its data (the result takes the array:
    pass a copy to keep writing to yours), else a read-only copy (a view of a writeable array)."""
    arr = np.asarray(a)
    if arr.flags.writeable:
        if arr.flags.owndata and arr.base is None:
            arr.setflags(write=False)
        else:
            arr = np.array(arr)
            arr.setflags(write=False)
    return arr


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def immutable(cls: C) -> C:
    """Class decorator for a frozen dataclass (put it above ``@dataclass(frozen=True)``)."""
    fields = dataclasses.fields(cls)
    names = tuple(f.name for f in fields)
    init: Any = vars(cls)["__init__"]

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        init(self, *args, **kwargs)
        state = self.__dict__
        for name in names:
            v = state[name]
            if type(v) is np.ndarray and v.flags.writeable:
                state[name] = read_only(v)

    def __eq__(self: Any, other: Any) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields if f.compare)

    setattr(cls, "__init__", __init__)  # noqa: B010  (mypy rejects assigning to a method)
    setattr(cls, "__eq__", __eq__)  # noqa: B010
    setattr(cls, "__hash__", None)  # noqa: B010  (holds arrays: not hashable, like a list)
    return cls
