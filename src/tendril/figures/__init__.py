"""The paper's figures with computed content, one function per figure (Figs. 1-2, 8-9, 11-22).

``figure_N(out_dir, *, quick=False)`` computes what Fig. N of the paper shows, with the
parameters of its caption, and writes ``figNN.png``, ``figNN.pdf`` (vector) and ``figNN.csv`` (the
plotted data) into ``out_dir``, each atomically.  ``quick`` uses reduced grids (for tests).
:data:`FIGURES` lists them; :func:`make_figures` runs a selection.

The CSV files are long tables: a ``series`` column naming the curve or marked point and one
column per plotted variable (empty where a series lacks it), after ``#`` comment lines with the
figure, its parameters and the units.  Scaled units (section 2.3): length L, curvature 1/L,
force EI1/L^2; for K = 1, L = 1/K.

Figures that need a module another part of tendril provides (perversions, families, normal forms)
raise :class:`FigureUnavailable` naming it when it cannot be imported.

One module per part of the paper, and what they share:

=======================  ====================================================================
:mod:`.statics`          section 3: helices and asymptotic helices (Figs. 8, 9), spring laws
                         (Fig. 11), self-contact of helices (Figs. 12-14)
:mod:`.normal_forms`     sections 4-6: normal forms against exact helices and orbits
                         (Figs. 15-17, 20), the zeta^3 normal form (Figs. 18-19)
:mod:`.perversions`      section 7: perversions drawn as rods (Figs. 1, 2, 22), the family
                         (Fig. 21), :func:`perversion_picture`
:mod:`._common`          FigureData, FigureResult, the figure decorator, the paper's rod, helpers
:mod:`.plotting`         drawing only: Axes in, Axes out, and the 3-D tube renderer
=======================  ====================================================================
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

from .._validate import ParameterError

# ``X as X``: the constants of 0.1.0 kept at this path (tests/reference/api_v0.1.json)
from ._common import ONE_COL as ONE_COL
from ._common import ROD_DIAMETER as ROD_DIAMETER
from ._common import TWO_COL as TWO_COL
from ._common import FigureData, FigureResult, FigureUnavailable
from .normal_forms import FIG15_MUS as FIG15_MUS
from .normal_forms import NF6_MU as NF6_MU
from .normal_forms import figure_15, figure_16, figure_17, figure_18, figure_19, figure_20
from .perversions import figure_1, figure_2, figure_21, figure_22, perversion_picture
from .statics import FIG13_DIAMETERS as FIG13_DIAMETERS
from .statics import HELICAL_TAU0 as HELICAL_TAU0
from .statics import figure_8, figure_9, figure_11, figure_12, figure_13, figure_14

__all__ = ["FigureUnavailable", "FigureData", "FigureResult", "FIGURES", "make_figures",
           "perversion_picture"] + [
    f"figure_{n}" for n in (1, 2, 8, 9, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22)]


# --- registry -----------------------------------------------------------------------------------------

FIGURES: dict[int, Callable[..., FigureResult]] = {
    1: figure_1, 2: figure_2, 8: figure_8, 9: figure_9, 11: figure_11, 12: figure_12, 13: figure_13,
    14: figure_14, 15: figure_15, 16: figure_16, 17: figure_17, 18: figure_18, 19: figure_19, 20: figure_20,
    21: figure_21, 22: figure_22,
}


def make_figures(out_dir: str | Path, only: Iterable[int] | None = None, *, quick: bool = False,
                 progress: Callable[[int, int, int, FigureResult | Exception | None], None] | None = None
                 ) -> dict[int, FigureResult | FigureUnavailable]:
    """Make the figures ``only`` (default all of :data:`FIGURES`) in ``out_dir``.

    A figure whose module is missing is reported as its :class:`FigureUnavailable` in the result
    instead of stopping the others.  ``progress(i, n, number, result)`` is called before (result
    None) and after each figure.
    """
    if isinstance(only, str):
        try:
            only = [int(x) for x in only.split(",") if x.strip()]
        except ValueError:
            raise ParameterError(f"only = {only!r} is not a comma-separated list of figure numbers") from None
    nums = sorted(FIGURES) if only is None else list(only)
    if not nums:
        raise ParameterError("only is empty; give figure numbers, e.g. only=[13, 21], or None for all")
    unknown = [k for k in nums if k not in FIGURES]
    if unknown:
        raise ParameterError(f"figure {unknown[0]} is not one of the computed figures; choose from "
                             f"{', '.join(map(str, sorted(FIGURES)))}")
    out: dict[int, FigureResult | FigureUnavailable] = {}
    for i, k in enumerate(nums):
        if progress:
            progress(i, len(nums), k, None)
        try:
            out[k] = FIGURES[k](out_dir, quick=quick)
        except FigureUnavailable as e:
            out[k] = e
        if progress:
            progress(i + 1, len(nums), k, out[k])
    return out
