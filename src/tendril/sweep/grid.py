"""Grids of a sweep: parsing (``start:stop:count`` and comma lists), validation against the ranges of
the model, and the split into blocks (the chunks of the store that are computed and written whole).

An axis is a strictly increasing tuple of finite floats.  Its valid range is that of the rod
parameter or the quantity it stands for: ``Gamma`` in (0, 4/3) (the perversion regime, docs/errata.md #8),
``Lambda`` > 0, ``T`` > 0 (the tension) and ``D`` > 0 (the rod diameter); a kind may bound them
further (the family's tensions below K^2/Gamma, the diameters of the helix kind above ``D_MIN``/K).
"""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import ParameterError, check_real
from .._version import __version__
from ..model.rod import GAMMA_SUPERCRITICAL

__all__ = ["Axis", "AXIS_RANGES", "parse_axis", "check_axis", "Block", "SweepSpec", "blocks", "check_chunks"]

Axis = tuple[float, ...]

#: axis -> (lower bound, upper bound or None, text of the valid range); bounds are open
AXIS_RANGES: dict[str, tuple[float, float | None, str]] = {
    "Gamma": (0.0, GAMMA_SUPERCRITICAL, "(0, 4/3) (the perversion regime, docs/errata.md #8)"),
    "Lambda": (0.0, None, "> 0 (I2/I1)"),
    "T": (0.0, None, "> 0 (tension, EI1 K^2)"),
    "D": (0.0, None, "> 0 (rod diameter, 1/K)"),
}

_RANGE = re.compile(r"^\s*([^:]+):([^:]+):([^:]+)\s*$")


def parse_axis(name: str, value: str | float | Sequence[float] | np.ndarray) -> Axis:
    """The values of axis ``name`` from ``"start:stop:count"`` (``count`` evenly spaced values,
    both ends included, as ``numpy.linspace``), a comma list ``"a,b,c"``, a number or a sequence of
    numbers; checked by :func:`check_axis`."""
    if isinstance(value, str):
        m = _RANGE.match(value)
        if m:
            start, stop = (_number(name, value, t) for t in m.groups()[:2])
            count = _number(name, value, m.group(3))
            if count != int(count) or count < 1:
                raise ParameterError(f"{name} = {value!r}: count = {m.group(3).strip()} is not a whole number >= 1 "
                                     "(grid syntax start:stop:count)")
            if int(count) > 1 and not start < stop:
                raise ParameterError(f"{name} = {value!r} is reversed or empty: start = {start:.12g} must be < "
                                     f"stop = {stop:.12g} (grid syntax start:stop:count)")
            values: list[float] = [float(x) for x in np.linspace(start, stop, int(count))]
        else:
            values = [_number(name, value, t) for t in value.split(",") if t.strip()]
    elif isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        values = [float(value)]
    else:
        try:
            values = [float(x) for x in np.asarray(value, dtype=float).ravel()]
        except (TypeError, ValueError):
            raise ParameterError(f"{name} = {value!r} is not a grid: give 'start:stop:count', 'a,b,c' "
                                 "or a sequence of numbers") from None
    return check_axis(name, values)


def _number(name: str, text: str, token: str) -> float:
    try:
        return float(token)
    except ValueError:
        raise ParameterError(f"{name} = {text!r}: {token.strip()!r} is not a number (grid syntax start:stop:count "
                             "or a comma list)") from None


def check_axis(name: str, values: Sequence[float]) -> Axis:
    """``values`` as an axis: not empty, finite, strictly increasing, inside :data:`AXIS_RANGES`."""
    if len(values) == 0:
        raise ParameterError(f"{name} is empty; give at least one value (start:stop:count or a comma list)")
    lo, hi, text = AXIS_RANGES.get(name, (None, None, "any finite number"))
    for x in values:
        check_real(name, x)
        if (lo is not None and not x > lo) or (hi is not None and not x < hi):
            raise ParameterError(f"{name} = {x:.12g} in the grid is out of range; valid range: {text}")
    steps = np.diff(np.asarray(values, dtype=float))
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise ParameterError(f"{name} is not strictly increasing ({values[i]:.12g} then {values[i + 1]:.12g}); "
                             "give increasing values without repeats")
    return tuple(float(x) for x in values)


@dataclass(frozen=True)
class Block:
    """One chunk of the store: ``index`` (its position in the chunk grid) and the slice of each
    chunked axis it covers.  ``key`` (``"i.j"``) names its done flag."""

    index: tuple[int, ...]
    slices: tuple[tuple[str, slice], ...]

    @property
    def key(self) -> str:
        return ".".join(map(str, self.index))

    def region(self, dims: Sequence[str]) -> tuple[slice, ...]:
        """The index of this block into a variable with dimensions ``dims`` (whole along the others)."""
        s = dict(self.slices)
        return tuple(s.get(d, slice(None)) for d in dims)

    def values(self, axes: Mapping[str, Axis], name: str) -> Axis:
        """The values of axis ``name`` inside the block."""
        return axes[name][dict(self.slices).get(name, slice(None))]


@dataclass(frozen=True)
class SweepSpec:
    """Everything that determines the result of a sweep: the kind, the grid axes (in dataset order),
    the kind's options (JSON values) and the chunk sizes along the chunked axes.  Two runs with equal
    :meth:`manifest` compute the same dataset; a store is resumed only with an equal manifest."""

    kind: str
    axes: tuple[tuple[str, Axis], ...]
    options: tuple[tuple[str, Any], ...]
    chunks: tuple[tuple[str, int], ...]

    @property
    def grid(self) -> dict[str, Axis]:
        return dict(self.axes)

    @property
    def opts(self) -> dict[str, Any]:
        return dict(self.options)

    def manifest(self) -> dict[str, Any]:
        """JSON values of the spec and the tendril version (results may change between versions)."""
        return json.loads(json.dumps({"format": 1, "kind": self.kind, "grid": {k: list(v) for k, v in self.axes},
                                      "options": dict(self.options), "chunks": dict(self.chunks),
                                      "tendril_version": __version__}))


def blocks(spec: SweepSpec) -> list[Block]:
    """The blocks of ``spec`` in C order of the chunk grid (the order a serial sweep computes them)."""
    grid = spec.grid
    ranges = []
    for name, size in spec.chunks:
        n = len(grid[name])
        ranges.append([(name, slice(a, min(a + size, n))) for a in range(0, n, size)])
    return [Block(tuple(a.start // dict(spec.chunks)[name] for name, a in combo), tuple(combo))
            for combo in itertools.product(*ranges)]


def check_chunks(chunks: int | Mapping[str, int] | None, chunked: Sequence[str],
                 default: Mapping[str, int]) -> tuple[tuple[str, int], ...]:
    """Chunk sizes along the ``chunked`` axes: one int for all, a mapping for some (the rest from
    ``default``), or None for ``default``; each a whole number >= 1."""
    if chunks is None:
        chosen = dict(default)
    elif isinstance(chunks, Mapping):
        unknown = sorted(set(chunks) - set(chunked))
        if unknown:
            raise ParameterError(f"chunks names {unknown[0]!r}, which is not chunked; chunked axes: "
                                 f"{', '.join(chunked)}")
        chosen = {**default, **chunks}
    else:
        chosen = dict.fromkeys(chunked, chunks)
    out = []
    for name in chunked:
        size = chosen[name]
        if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
            raise ParameterError(f"chunks[{name!r}] = {size!r} is out of range; valid range: a whole number >= 1")
        out.append((name, int(size)))
    return tuple(out)
