"""What every figure module shares: the plotted data and the files written, the figure
decorator, the paper's rod and the page sizes, and the helpers that sample orbits and draw rods.

``@_figure`` turns ``make(quick=...) -> (Figure, FigureData)`` into ``figure_N(out_dir, *,
quick=False)``, which draws in the paper style and writes ``figNN.png``, ``figNN.pdf`` (vector) and
``figNN.csv`` (the plotted data, :class:`FigureData`) atomically.  :func:`_need` imports the part
of tendril a figure needs or raises :class:`FigureUnavailable`.  matplotlib is imported inside the
functions only.
"""

from __future__ import annotations

import csv
import functools
import importlib
import io
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import atomic_path, write_text_atomic
from .._version import __version__
from ..geometry.frame import default_half_length
from ..model.rod import Rod
from .plotting import (
    _POINTS_ATTR,
    LEFT_COLOR,
    PAPER_RC,
    RIGHT_COLOR,
    finish_rod_axes,
    label_3d,
    orbit_projection,
    plot_rods,
)

PAPER_ROD = Rod(K=1.0, Lambda=1.0, Gamma=0.75)  # Figs. 9, 11-14, 20-22 and the 3-D rods
ONE_COL, TWO_COL = 3.4, 7.0  # figure widths in inches
ROD_DIAMETER = 0.4  # diameter of the drawn rods of Figs. 1, 19, 22 and perversion_picture (units L = 1/K)
_UNITS = "scaled units: length L = 1/K, curvature 1/L, force EI1/L^2 (section 2.3)"


class FigureUnavailable(ImportError):
    """A figure needs a part of tendril that is not installed or not written yet."""


def _need(module: str, names: Sequence[str], figure: int) -> Any:
    """Import ``tendril.<module>`` and check it has ``names``, or raise :class:`FigureUnavailable`."""
    try:
        mod = importlib.import_module(f"tendril.{module}")
    except ImportError as e:
        raise FigureUnavailable(f"Fig. {figure} needs tendril.{module} ({', '.join(names)}), which cannot "
                                f"be imported: {e}") from e
    missing = [n for n in names if not hasattr(mod, n)]
    if missing:
        raise FigureUnavailable(f"Fig. {figure} needs tendril.{module}.{', '.join(missing)}, "
                                "which does not exist")
    return mod


# --- the plotted data -----------------------------------------------------------------------------

@dataclass
class FigureData:
    """What a figure plots: named series of columns, plus the header of its CSV file."""

    number: int
    title: str
    parameters: dict[str, float]
    notes: list[str] = field(default_factory=list)
    blocks: list[tuple[str, dict[str, np.ndarray]]] = field(default_factory=list)

    def add(self, series: str, **columns: ArrayLike) -> None:
        """Add a series; scalars broadcast to the length of the longest column."""
        arrs = {k: np.atleast_1d(np.asarray(v)) for k, v in columns.items()}
        n = max(a.size for a in arrs.values())
        self.blocks.append((series, {k: np.broadcast_to(a.ravel(), (n,)) if a.size == 1 else a.ravel()
                                     for k, a in arrs.items()}))

    def series(self, name: str) -> dict[str, np.ndarray]:
        """The columns of the (first) series called ``name``."""
        for n, cols in self.blocks:
            if n == name:
                return cols
        raise KeyError(name)

    def to_csv(self) -> str:
        cols: list[str] = []
        for _, c in self.blocks:
            cols += [k for k in c if k not in cols]
        buf = io.StringIO()
        buf.write(f"# tendril {__version__}: Fig. {self.number}. {self.title}\n")
        buf.write("# parameters: " + ", ".join(f"{k} = {v:.12g}" for k, v in self.parameters.items()) + "\n")
        for line in self.notes:
            buf.write(f"# {line}\n")
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["series", *cols])
        for name, c in self.blocks:
            n = len(next(iter(c.values())))
            for i in range(n):
                w.writerow([name] + [_fmt(c[k][i]) if k in c else "" for k in cols])
        return buf.getvalue()


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return "nan" if not math.isfinite(v) else f"{float(v):.12g}"
    return str(v)


@dataclass(frozen=True)
class FigureResult:
    """Paths written for one figure and the time it took."""

    number: int
    png: Path
    pdf: Path
    csv: Path
    seconds: float
    data: FigureData = field(repr=False)


def _save(fig: Any, png: Path, pdf: Path) -> None:
    """Write ``fig`` as PNG and as vector PDF, each atomically, stamped with the tendril version."""
    with atomic_path(png) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": f"tendril {__version__}"})
    with atomic_path(pdf) as tmp:
        fig.savefig(tmp, format="pdf", metadata={"Creator": f"tendril {__version__}", "CreationDate": None})


def _finish(fig: Any, data: FigureData, out_dir: str | Path, t0: float) -> FigureResult:
    """Write PNG, PDF and CSV atomically."""
    out = Path(out_dir)
    stem = f"fig{data.number:02d}"
    paths = {ext: out / f"{stem}.{ext}" for ext in ("png", "pdf", "csv")}
    _save(fig, paths["png"], paths["pdf"])
    write_text_atomic(paths["csv"], data.to_csv())
    return FigureResult(data.number, paths["png"], paths["pdf"], paths["csv"], time.perf_counter() - t0, data)


def _new_figure(width: float, height: float, **kw: Any) -> Any:
    """A matplotlib Figure not registered with pyplot (no global state; Agg canvas on save)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), **kw)


def _figure(make: Callable[..., tuple[Any, FigureData]]) -> Callable[..., FigureResult]:
    """Turn ``make(quick=...) -> (Figure, FigureData)`` into ``figure_N(out_dir, *, quick=False)``,
    which draws in the paper style (:data:`tendril.plotting.PAPER_RC`) and writes PNG, PDF, CSV."""

    @functools.wraps(make)
    def figure(out_dir: str | Path, *, quick: bool = False) -> FigureResult:
        import matplotlib

        t0 = time.perf_counter()
        with matplotlib.rc_context(PAPER_RC):
            fig, data = make(quick=quick)
            return _finish(fig, data, out_dir, t0)

    return figure


def _rod_params(rod: Rod) -> dict[str, float]:
    return {"K": rod.K, "Lambda": rod.Lambda, "Gamma": rod.Gamma}


def _panel_label(ax: Any, text: str) -> None:
    ax.set_title(text, loc="left", fontweight="bold")


# --- orbits sampled and rods drawn (Figs. 1, 2, 15-17, 19-22 and perversion_picture) ----------------

def _orbit_grid(orbit: Any) -> np.ndarray:
    """Arclengths showing an orbit from near X+ to near X-: uniform (step 0.05) over the core (half
    the width plus two helix turns), then steps growing to 0.5 out to where the slowest tail has
    decayed by e^-12."""
    h = orbit.helix
    slow = min(h.rates) if h.spectrum == "real" else h.rates[0]
    core = default_half_length(orbit, 2.0)
    S = max(core, orbit.core_half_length + 12.0 / slow)
    ds = 0.05
    inner = np.linspace(0.0, core, int(math.ceil(core / ds)) + 1)
    tail = [core]
    while tail[-1] < S:
        tail.append(tail[-1] + min(0.5, ds + 0.05 * (tail[-1] - core)))
    half = np.concatenate([inner, tail[1:]])
    return np.concatenate([-half[:0:-1], half])


def _ring_grid(orbit: Any, S: float, quick: bool, diameter: float = 0.0) -> np.ndarray:
    """Arclengths of the tube rings on [-S, S]: the tangent turns by at most 0.15 rad (0.3 with
    ``quick``) between rings, the outer side of a tube of ``diameter`` advances by at most that
    much in units of the curvature radius, and rings are at most 0.5 apart."""
    probe = np.linspace(-S, S, 2001)
    kmax = float(np.max(orbit.curvature(probe)))
    step = 0.3 if quick else 0.15
    ds = min(0.5, step / (kmax * (1.0 + 0.5 * diameter * kmax))) if kmax > 0 else 0.5
    return np.linspace(-S, S, int(math.ceil(2 * S / ds)) + 1)


def _shape_series(data: FigureData, name: str, shape: Any, **extra: float) -> None:
    data.add(name, s=shape.s, x=shape.x[:, 0], y=shape.x[:, 1], z=shape.x[:, 2],
             curvature=shape.curvature, twist_density=shape.twist_density,
             handedness=shape.handedness.astype(float), **extra)


def _handedness_key(fig: Any, x: float = 0.99, y: float = 0.02) -> None:
    """'right-handed' above 'left-handed', in the two rod colours, right-aligned at (x, y)."""
    fig.text(x, y, "right-handed\n", color=RIGHT_COLOR, ha="right", va="bottom", fontsize=7, linespacing=1.3)
    fig.text(x, y, "left-handed", color=LEFT_COLOR, ha="right", va="bottom", fontsize=7, linespacing=1.3)


def _key_beside_rods(ax: Any, *, gap: float = 8.0) -> None:
    """The handedness key next to the rods drawn in the 3-D axes ``ax`` (call after
    :func:`finish_rod_axes`): right of the drawing, vertically centred on it, or left of it when
    the drawing reaches the figure's right edge."""
    from mpl_toolkits.mplot3d import proj3d

    fig = ax.get_figure(root=True)
    pts = getattr(ax, _POINTS_ATTR)
    fig.draw_without_rendering()
    xs, ys, _ = proj3d.proj_transform(pts[:, 0], pts[:, 1], pts[:, 2], ax.get_proj())
    box = fig.transFigure.inverted().transform(ax.transData.transform(np.column_stack([xs, ys])))
    (x0, y0), (x1, y1) = box.min(axis=0), box.max(axis=0)
    dx = gap / 72.0 / fig.get_size_inches()[0]
    right = x1 + dx < 0.86
    x, ha = (x1 + dx, "left") if right else (x0 - dx, "right")
    y = 0.5 * (y0 + y1)
    fig.text(x, y, "right-handed\n", color=RIGHT_COLOR, ha=ha, va="center", fontsize=7, linespacing=1.3)
    fig.text(x, y, "\nleft-handed", color=LEFT_COLOR, ha=ha, va="center", fontsize=7, linespacing=1.3)


def _stacked_rods(fig: Any, shapes: Sequence[Any], labels: Sequence[str], *, diameter: float, gap: float,
                  scale_bar: float, rods_width: float = 0.8) -> Any:
    """Rods stacked top to bottom, axes horizontal, in one 3-D axes (one scale) spanning the left
    ``rods_width`` of the figure, whose height is set to the drawing; labels to the right of each
    rod and the colour key under them."""
    rect = [0.0, 0.0, rods_width, 1.0]
    ax = fig.add_axes(rect, projection="3d")
    offsets = [np.array([0.0, 0.0, -gap * i]) for i in range(len(shapes))]
    plot_rods(shapes, diameter, ax, offsets=offsets)
    finish_rod_axes(ax, rect=rect, scale_bar=scale_bar, scale_label=f"{scale_bar:g} L", figure_height=True)
    zmax = max(float(np.max(np.abs(sh.x[:, 2]))) for sh in shapes)
    pts = [np.array([zmax, 0.0, -gap * i]) for i in range(len(shapes))]
    label_3d(ax, pts, labels, dx=8, ha="left", va="center")
    _handedness_key(fig, x=0.99, y=0.03)
    return ax


def _orbit_data(data: FigureData, orbit: Any, s: np.ndarray, name: str, **extra: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Curvature and twist density of ``orbit`` along ``s``, recorded as the series ``name``."""
    curv, tw = orbit_projection(orbit, s)
    data.add(name, **extra, s=s, curvature=curv, twist_density=tw)
    return curv, tw
