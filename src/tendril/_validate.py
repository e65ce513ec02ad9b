"""Input validation with messages that name the parameter, the value and the valid range."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["ParameterError", "ConvergenceError", "check_real", "check_choice"]


class ParameterError(ValueError):
    """A parameter is not a finite number in its valid range, or an option is unknown."""


class ConvergenceError(RuntimeError):
    """A solver could not meet its tolerance; the message says what failed and what to try."""


def check_real(
    name: str,
    value: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_closed: bool = False,
    hi_closed: bool = False,
    why: str = "",
) -> float:
    """Return ``value`` as a float, or raise :class:`ParameterError` naming ``name``.

    ``lo``/``hi`` bound the valid range (open unless ``lo_closed``/``hi_closed``).
    """
    rng = _range_text(lo, hi, lo_closed, hi_closed)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number; valid range: {rng}{why}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} = {x} is not finite; valid range: {rng}{why}")
    bad_lo = lo is not None and (x < lo or (x == lo and not lo_closed))
    bad_hi = hi is not None and (x > hi or (x == hi and not hi_closed))
    if bad_lo or bad_hi:
        raise ParameterError(f"{name} = {x:.12g} is out of range; valid range: {rng}{why}")
    return x


def check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`ParameterError`."""
    if value not in choices:
        raise ParameterError(f"{name} = {value!r} is not a known option; choose one of {', '.join(map(repr, choices))}")
    return value


def _range_text(lo: float | None, hi: float | None, lo_closed: bool, hi_closed: bool) -> str:
    if lo is None and hi is None:
        return "any finite number"
    if hi is None:
        return f"{_op(lo_closed, '>')} {lo:.12g}"
    if lo is None:
        return f"{_op(hi_closed, '<')} {hi:.12g}"
    return f"{'[' if lo_closed else '('}{lo:.12g}, {hi:.12g}{']' if hi_closed else ')'}"


def _op(closed: bool, op: str) -> str:
    return op + ("=" if closed else "")
