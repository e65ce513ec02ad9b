"""Input validation with messages that name the parameter, the value and the valid range, and the
outcome of a solver: :class:`Status` (diffrax's ``RESULTS``: an enumeration of sentences that say
what to do), raised as :class:`ConvergenceError` with ``throw=True``, recorded with ``throw=False``."""

from __future__ import annotations

import enum
import math
from typing import Any

import numpy as np

__all__ = ["ParameterError", "ConvergenceError", "Status", "check_real", "check_int", "check_choice", "check_size"]


class ParameterError(ValueError):
    """A parameter is not a finite number in its valid range, or an option is unknown."""


class Status(enum.Enum):
    """Outcome of one solve or one continuation point; ``message`` says what happened and what to try."""

    SUCCESS = "converged to the tolerance"
    MAX_ITERATIONS = "Newton's method did not converge in the allowed iterations; try a closer initial guess "                      "(a smaller continuation step) or raise max_iter"
    DIVERGED = "Newton's method diverged or stalled; try a smaller continuation step or a closer initial guess"
    TOLERANCE_NOT_MET = "the result misses its tolerance (residual, first-integral drift or error estimate); "                         "try a finer mesh, another method or a looser tol"
    SINGULAR = "the linear system is singular (a fold or branch point without a pseudo-arclength "                "parametrisation?); try palc() instead of natural continuation"
    STEP_TOO_SMALL = "the continuation step fell below ds_min; the branch may end here or turn sharply: "                      "try a smaller ds_min or start again from the last point"
    MAX_STEPS = "the continuation stopped after max_steps points; raise max_steps to go further"
    OUT_OF_RANGE = "the continuation left the parameter range it was given"
    NOT_COMPUTED = "not computed: an earlier failure left no neighbour to predict this point from"
    REJECTED = "the corrected point was rejected by the caller's accept() (it landed on another branch); " \
               "smaller steps were tried"

    @property
    def message(self) -> str:
        return self.value

    @property
    def ok(self) -> bool:
        return self is Status.SUCCESS


class ConvergenceError(RuntimeError):
    """A solver could not meet its tolerance; the message says what failed and what to try.

    ``status`` is the :class:`Status` of the failure (``TOLERANCE_NOT_MET`` unless the solver says more)."""

    def __init__(self, message: str, status: Status = Status.TOLERANCE_NOT_MET) -> None:
        super().__init__(message)
        self.status = status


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

    ``lo``/``hi`` bound the valid range (open unless ``lo_closed``/``hi_closed``).  Accepted: Python
    and NumPy integers and floats (and anything else ``float()`` takes that is not text); rejected:
    booleans (``True`` is not the number 1 here) and strings, even numeric ones (the command line
    parses its text to numbers before validating), so every entry point follows one rule.
    """
    def invalid(what: str) -> ParameterError:  # the range text only for an error (a hot path's floats)
        return ParameterError(f"{name} = {what}; valid range: {_range_text(lo, hi, lo_closed, hi_closed)}{why}")

    if isinstance(value, (bool, np.bool_)):
        raise invalid(f"{value!r} is a boolean, not a number")
    if isinstance(value, (str, bytes)):
        raise invalid(f"{value!r} is text, not a number")
    if isinstance(value, np.ndarray) and value.ndim > 0:
        raise invalid(f"{_short(value)} is an array, not a number")
    try:
        x = float(value)
    except OverflowError:
        raise invalid(f"{_short(value)} is not finite as a float") from None
    except (TypeError, ValueError):
        raise invalid(f"{_short(value)} is not a number") from None
    if not math.isfinite(x):
        raise invalid(f"{x} is not finite")
    bad_lo = lo is not None and (x < lo or (x == lo and not lo_closed))
    bad_hi = hi is not None and (x > hi or (x == hi and not hi_closed))
    if bad_lo or bad_hi:
        raise invalid(f"{x:.12g} is out of range")
    return x


def check_int(name: str, value: Any, *, lo: int | None = None, hi: int | None = None, why: str = "") -> int:
    """Return ``value`` as an int in ``[lo, hi]`` (closed), or raise :class:`ParameterError` naming ``name``.

    Accepted: Python and NumPy integers; rejected: booleans, floats (also integral ones such as
    16.0) and strings."""
    rng = ("any integer" if lo is None and hi is None else
           f"integers >= {lo}" if hi is None else
           f"integers <= {hi}" if lo is None else f"integers in [{lo}, {hi}]")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} = {_short(value)} is not an integer; valid range: {rng}{why}")
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        shown = f"{n}" if abs(n) < 10**15 else f"{float(n):.3g}"
        raise ParameterError(f"{name} = {shown} is out of range; valid range: {rng}{why}")
    return n


def check_size(what: str, n: float, limit: float, advice: str = "") -> None:
    """Raise :class:`ParameterError` if a request for ``n`` points (array rows, mesh vertices, ...)
    exceeds ``limit``: called before anything of that size is allocated or computed.  ``what``
    names the parameters that set ``n``; ``advice`` (e.g. "a larger ds") says how to ask for less."""
    if not n <= limit:  # also NaN
        raise ParameterError(f"{what} asks for {n:.3g} points; valid: at most {limit:.3g}"
                             + (f" ({advice})" if advice else ""))


def check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`ParameterError`."""
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(f"{name} = {_short(value)} is not a known option; choose one of "
                             f"{', '.join(map(repr, choices))}")
    return value


def _short(value: Any) -> str:
    """``repr(value)``, cut to one short line (an array or a long string is shown by its start)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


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
