"""Figures of finite clamped rods (issue 9): force-extension diagrams and shapes along a branch.

* :func:`force_extension_axes`: tension against end distance z/L for a
  :func:`~tendril.finite.force_extension` branch, coloured by the number of perversions of each
  piece, stable parts (index 0 under displacement control) solid and unstable ones dashed, folds
  (x) and bifurcations (o) marked, and optionally a :func:`~tendril.finite.quasistatic` loop with
  arrows (loading and unloading, jumps dotted).  Under rotation control: the axial torque against
  the end rotation n (the Dilly experiment).
* :func:`turns_axes`: the turns of each helical segment against z/L (overwinding).
* :func:`clamped_shapes_axes`: 3-D shapes along a branch as tubes in the handedness colours.
* :func:`force_extension_picture`: the three in one picture, written atomically as PNG and PDF.

matplotlib loads only inside these functions.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import ParameterError
from ._common import TWO_COL, _new_figure, _save

if TYPE_CHECKING:
    from ..continuation import Branch
    from ..finite.quasistatic import Quasistatic
    from ..finite.solution import ClampedSolution

__all__ = ["force_extension_axes", "turns_axes", "clamped_shapes_axes", "force_extension_picture", "clamped_picture",
           "MODE_COLORS"]

#: colours of the pieces by number of perversions (0: the straight rod)
MODE_COLORS = ("0.35", "#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e")


#: colour of a piece without perversions that is not the straight rod (a twisted rod's helix)
UNPERVERTED_COLOR = "#a6761d"


def _mode_color(j: int, straight: bool = True) -> str:
    return MODE_COLORS[min(int(j), len(MODE_COLORS) - 1)] if j or straight else UNPERVERTED_COLOR


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of the runs of equal values of ``mask`` (stop exclusive, runs share their end)."""
    out, a = [], 0
    for i in range(1, mask.size + 1):
        if i == mask.size or mask[i] != mask[a]:
            out.append((a, min(i + 1, mask.size)))
            a = i
    return out


def _length(branch: Branch) -> float:
    """The rod's natural length L: the z of the straight rows (z = L), else from a member."""
    t = branch.table
    straight = [i for i, m in enumerate(t["mode"]) if m == 0 and t["max_curvature"][i] == 0]
    if straight:
        return float(t["z"][straight[0]])
    for i, st in enumerate(branch.status):
        if st.ok and branch[i] is not None:
            return float(branch[i].problem.L)
    return float(np.nanmax(t["z"]))


def _loop_arrows(ax: Any, loop: Quasistatic, L: float) -> None:
    """The path of ``loop`` as arrows: along the branch solid, each jump dotted and vertical at the
    z where it happened (its :class:`~tendril.finite.quasistatic.Jump` record), from the tension
    of the state left to that of the landing."""
    lx, ly = np.asarray(loop.z) / L, np.asarray(loop.tension)
    records = iter(loop.transitions)
    style = {"arrowstyle": "->", "color": "k", "lw": 0.8, "ls": "-"}
    for i in range(1, lx.size):
        a, b = (lx[i - 1], ly[i - 1]), (lx[i], ly[i])
        jump = next(records, None) if loop.jump[i] else None
        if jump is None:
            ax.annotate("", xy=b, xytext=a, arrowprops=style | {"ls": ":" if loop.jump[i] else "-"})
            continue
        zj = jump.z / L
        ax.annotate("", xy=(zj, jump.tension_before), xytext=a, arrowprops=style)
        ax.annotate("", xy=(zj, jump.tension_after), xytext=(zj, jump.tension_before), arrowprops=style | {"ls": ":"})
        ax.annotate("", xy=b, xytext=(zj, jump.tension_after), arrowprops=style)


def force_extension_axes(branch: Branch, ax: Any = None, *, loop: Quasistatic | None = None) -> Any:
    """Tension against z/L (or torque against rotation) of ``branch``; returns the Axes (module docstring)."""
    if ax is None:
        ax = _new_figure(TWO_COL / 2, 2.8).add_subplot()
    t = branch.table
    rotation = branch.parameter == "rotation"
    L = _length(branch)
    first = [i for i, m in enumerate(t["mode"]) if m == 0 and t["max_curvature"][i] == 0]  # the straight rod
    x = np.asarray(t["rotation"]) if rotation else np.asarray(t["z"]) / L
    y = np.asarray(t["torque"] if rotation else t["tension"])
    idx = np.asarray(t["index_displacement"])
    modes = np.asarray(t["mode"])
    straight = np.zeros(modes.size, dtype=bool)
    straight[first] = True
    seen: set[tuple[int, bool]] = set()
    for j in np.unique(modes[np.isfinite(modes)]).astype(int):
        for is_straight in (True, False):
            rows = np.flatnonzero((modes == j) & (straight == is_straight))
            ok = rows[np.isfinite(y[rows])]
            if ok.size == 0:
                continue
            stable = (np.asarray(t["index_force"])[ok] == 0) if is_straight else (idx[ok] == 0)
            for a, b in _runs(stable):
                seg = ok[a:b]
                ax.plot(x[seg], y[seg], color=_mode_color(j, is_straight), lw=1.3, ls="-" if stable[a] else "--")
            seen.add((j, is_straight))
    for sp in branch.special_points:
        if sp.kind == "end" or not np.isfinite(y[sp.index]):
            continue
        mk = "x" if sp.kind == "fold" else "o"
        ax.plot([x[sp.index]], [y[sp.index]], mk, color="k", ms=4, mfc="none" if mk == "o" else "k")
    if loop is not None and not rotation:
        _loop_arrows(ax, loop, L)
    if not rotation and first:  # keep the diagram readable: up to a little above the straight rows
        top = float(np.nanmax(y[first]))
        lo = float(np.nanmin(y[np.isfinite(y)]))
        ax.set_ylim(min(0.0, lo), 1.25 * top)
    ax.set_xlabel("rotation n (turns)" if rotation else "end distance z/L")
    ax.set_ylabel("axial torque M3" if rotation else "tension T")
    if loop is not None and loop.rotation:
        ax.set_title(f"end rotation n = {loop.rotation:g} turns held", fontsize=7)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=_mode_color(j, st), lw=1.3,
                      label="straight" if st else f"{j} perversion" + ("" if j == 1 else "s"))
               for j, st in sorted(seen, key=lambda k: (k[0], not k[1]))]
    handles.append(Line2D([], [], color="0.5", lw=1.3, ls="--", label="unstable"))
    ax.legend(handles=handles, fontsize=6, frameon=False)
    return ax


def turns_axes(branch: Branch, ax: Any = None) -> Any:
    """The signed turns of each helical segment (positive right-handed) against z/L, per piece."""
    if ax is None:
        ax = _new_figure(TWO_COL / 2, 2.8).add_subplot()
    t = branch.table
    L = _length(branch)
    for j in sorted({int(m) for m in t["mode"] if np.isfinite(m) and m > 0}):
        rows = [i for i in np.flatnonzero(np.asarray(t["mode"]) == j) if branch.status[i].ok]
        pts = [(t["z"][i] / L, seg) for i in rows[:: max(1, len(rows) // 30)] for seg in branch[int(i)].helix_turns]
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], ".", ms=2.5, color=_mode_color(j), label=f"{j}")
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("end distance z/L")
    ax.set_ylabel("turns of each helix (+ right-handed)")
    ax.legend(title="perversions", fontsize=6, title_fontsize=6, frameon=False)
    return ax


def clamped_shapes_axes(solutions: Sequence[ClampedSolution], ax: Any = None, *, diameter: float | None = None) -> Any:
    """3-D shapes of clamped solutions side by side as tubes in the handedness colours."""
    from ..geometry.frame import rod_shape
    from .plotting import finish_rod_axes, plot_rods

    if not solutions:
        raise ParameterError("solutions is empty; give at least one ClampedSolution to draw")
    if ax is None:
        ax = _new_figure(TWO_COL, 2.4).add_subplot(projection="3d")
    shapes, offsets, shift = [], [], 0.0
    for sol in solutions:  # side by side along the drawn horizontal (the axis e3)
        L = sol.problem.L
        sh = rod_shape(sol, np.linspace(0.0, L, max(200, int(40 * sol.problem.turns))), place=False)
        shapes.append(sh)
        offsets.append([shift, 0.0, 0.0])
        shift += float(np.ptp(sh.x[:, 2])) + 3.0 / sol.rod.K
    d = diameter if diameter is not None else 0.15 / solutions[0].rod.K
    plot_rods(shapes, d, ax, offsets=offsets)
    finish_rod_axes(ax)
    return ax


def force_extension_picture(branch: Branch, out_dir: str | Path, *, loop: Quasistatic | None = None,
                            stem: str = "force_extension", shapes: int = 3) -> tuple[Path, Path]:
    """Force-extension diagram, helix turns and ``shapes`` 3-D shapes along the first piece; writes
    ``stem``.png and ``stem``.pdf atomically into ``out_dir`` and returns their paths."""
    import matplotlib

    from .plotting import PAPER_RC

    out = Path(out_dir)
    with matplotlib.rc_context(PAPER_RC):
        fig = _new_figure(TWO_COL, 5.0)
        a = fig.add_axes([0.08, 0.50, 0.38, 0.44])
        force_extension_axes(branch, a, loop=loop)
        if branch.parameter == "z":
            turns_axes(branch, fig.add_axes([0.58, 0.50, 0.38, 0.44]))
        modes = np.asarray(branch.table["mode"])
        rows = [i for i in np.flatnonzero(modes == (modes[modes > 0].min() if np.any(modes > 0) else 0))
                if branch.status[i].ok]
        if rows and shapes:
            pick = [int(rows[int(k)]) for k in np.linspace(0, len(rows) - 1, shapes + 1)[1:].round()]
            sols = [branch[int(i)] for i in pick]
            if all(s is not None for s in sols):
                clamped_shapes_axes(sols, fig.add_axes([0.02, 0.0, 0.96, 0.38], projection="3d"))
        png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
        _save(fig, png, pdf)
    return png, pdf


def clamped_picture(solution: ClampedSolution, out_dir: str | Path, *, stem: str = "clamped") -> tuple[Path, Path]:
    """One clamped solution drawn as a tube (handedness colours); ``stem``.png/.pdf, atomically."""
    import matplotlib

    from .plotting import PAPER_RC

    out = Path(out_dir)
    with matplotlib.rc_context(PAPER_RC):
        fig = _new_figure(TWO_COL, 2.2)
        clamped_shapes_axes([solution], fig.add_axes([0.02, 0.02, 0.96, 0.9], projection="3d"))
        fig.text(0.02, 0.95, f"z/L = {solution.z / solution.problem.L:.4g}, T = {solution.tension:.6g}, "
                 f"{solution.perversions} perversion(s)", fontsize=7, va="top")
        png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
        _save(fig, png, pdf)
    return png, pdf
