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
"""

from __future__ import annotations

import csv
import functools
import importlib
import io
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import atomic_path, write_text_atomic
from .._validate import ParameterError
from .._version import __version__
from ..helices.contact import ContactLimit, critical_diameter, optimal_helix, self_contact_limit
from ..helices.equilibria import T_star, asymptotic_helix, tension_of_kappa
from ..helices.springs import (
    helical_hooke_constant,
    helical_rest_fraction,
    helical_spring_tension,
    perversion_spring_fraction,
)
from ..model.rod import Rod
from ..orbits.base import RodOrbit

__all__ = ["FigureUnavailable", "FigureData", "FigureResult", "FIGURES", "make_figures"] + [
    f"figure_{n}" for n in (1, 2, 8, 9, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22)]

PAPER_ROD = Rod(K=1.0, Lambda=1.0, Gamma=0.75)  # Figs. 9, 11-14, 20-22 and the 3-D rods
ONE_COL, TWO_COL = 3.4, 7.0  # figure widths in inches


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
        raise FigureUnavailable(f"Fig. {figure} needs tendril.{module}.{', '.join(missing)}, which does not exist")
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


def _finish(fig: Any, data: FigureData, out_dir: str | Path, t0: float) -> FigureResult:
    """Write PNG, PDF and CSV atomically."""
    out = Path(out_dir)
    stem = f"fig{data.number:02d}"
    paths = {ext: out / f"{stem}.{ext}" for ext in ("png", "pdf", "csv")}
    with atomic_path(paths["png"]) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": f"tendril {__version__}"})
    with atomic_path(paths["pdf"]) as tmp:
        fig.savefig(tmp, format="pdf", metadata={"Creator": f"tendril {__version__}", "CreationDate": None})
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

        from .plotting import PAPER_RC

        t0 = time.perf_counter()
        with matplotlib.rc_context(PAPER_RC):
            fig, data = make(quick=quick)
            return _finish(fig, data, out_dir, t0)

    return figure


def _rod_params(rod: Rod) -> dict[str, float]:
    return {"K": rod.K, "Lambda": rod.Lambda, "Gamma": rod.Gamma}


def _panel_label(ax: Any, text: str) -> None:
    ax.set_title(text, loc="left", fontweight="bold")


_UNITS = "scaled units: length L = 1/K, curvature 1/L, force EI1/L^2 (section 2.3)"


# --- Fig. 8: the ellipse of asymptotic helices ------------------------------------------------------

@_figure
def figure_8(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 8: the ellipse (50) of helices that connect to a helix of opposite torsion, with the
    pair X+- of a perversion at T = 0.5 and tension marks along it (K = 1, Lambda = 1, Gamma = 3/4)."""
    from .plotting import ellipse_points

    rod = PAPER_ROD
    data = FigureData(8, "The ellipse (50) of asymptotic helices in the curvature-torsion plane",
                      _rod_params(rod), [_UNITS, "ellipse: (kappa - K/2)^2 + Gamma tau^2 = K^2/4"])
    k, t = ellipse_points(rod, 100 if quick else 400)
    data.add("ellipse (50)", kappa=k, tau=t)
    fig = _new_figure(ONE_COL, 2.9, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(k, t, color="k", lw=1.3)
    ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
    marks = [0.25, 1.0, T_star(rod)]
    for T in marks:
        h = asymptotic_helix(rod, T)
        data.add("tension mark", T=T, kappa=h.curvature, tau=h.torsion)
        ax.plot([h.curvature], [h.torsion], "o", color="k", ms=2.5)
        name = r"$T^*$" if T == marks[-1] else f"$T={T:g}$"
        ax.annotate(name, (h.curvature, h.torsion), xytext=(0, 5), textcoords="offset points",
                    ha="center", fontsize=7)
    h = asymptotic_helix(rod, 0.5)
    data.add("X+ (T = 0.5)", T=0.5, kappa=h.curvature, tau=h.torsion)
    data.add("X- (T = 0.5)", T=0.5, kappa=h.curvature, tau=-h.torsion)
    ax.plot([h.curvature], [h.torsion], "o", color="#c0392b", ms=5, zorder=3)
    ax.plot([h.curvature], [-h.torsion], "o", color="#2166ac", ms=5, zorder=3)
    ax.annotate("", (h.curvature, -h.torsion + 0.03), (h.curvature, h.torsion - 0.03),
                arrowprops={"arrowstyle": "->", "color": "0.3", "lw": 0.8, "ls": "--"})
    ax.text(h.curvature - 0.03, 0.1, "perversion\n" + r"$X^+\to X^-$", fontsize=7, ha="right")
    ax.text(h.curvature + 0.04, h.torsion + 0.005, r"$X^+$ ($T=0.5$)", color="#c0392b", fontsize=7.5)
    ax.text(h.curvature + 0.04, -h.torsion - 0.005, r"$X^-$", color="#2166ac", fontsize=7.5, va="top")
    ax.plot([0.0, rod.K], [0.0, 0.0], "s", color="k", ms=3)
    ax.annotate("straight rod\n" + r"$T\geq K^2/\Gamma$", (0.0, 0.0), xytext=(4, -20),
                textcoords="offset points", fontsize=6.5)
    ax.annotate("ring\n" + r"$T=0$", (rod.K, 0.0), xytext=(-4, -20), textcoords="offset points",
                fontsize=6.5, ha="right")
    data.add("straight rod (T >= K^2/Gamma)", kappa=0.0, tau=0.0)
    data.add("ring (T = 0)", kappa=rod.K, tau=0.0)
    ax.set_xlabel(r"curvature $\kappa$ [$1/L$]")
    ax.set_ylabel(r"torsion $\tau$ [$1/L$]")
    ax.set_xlim(-0.05, 1.1)
    ax.set_ylim(-0.68, 0.68)
    ax.set_title(r"$K=1,\ \Lambda=1,\ \Gamma=3/4$", fontsize=8)
    return fig, data


# --- Fig. 9: curvature and torsion against tension ---------------------------------------------------

@_figure
def figure_9(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 9: (a) curvature and (b) torsion of the asymptotic helices against T, from (50)-(52),
    with T* (ERRATA 9) and T_c = K^2/Gamma marked (K = 1, Lambda = 1, Gamma = 3/4)."""
    rod = PAPER_ROD
    Tc, Ts = rod.critical_tension, T_star(rod)
    n = 120 if quick else 600
    u = np.linspace(0.0, 1.0, n + 2)[1:-1]
    T = Tc * (1.0 - (1.0 - u) ** 2) ** 1.0  # denser towards T_c, where tau ~ sqrt(T_c - T)
    T = np.unique(np.concatenate([T, [Ts]]))
    hs = [asymptotic_helix(rod, x) for x in T]
    kap, tau = np.array([h.curvature for h in hs]), np.array([h.torsion for h in hs])
    data = FigureData(9, "Curvature and torsion of the asymptotic helices against the tension",
                      _rod_params(rod), [_UNITS, "from (50)-(52); T* from the discriminant of the spectrum "
                                         "(ERRATA 9); T >= T_c: straight rod"])
    data.add("asymptotic helix", T=T, kappa=kap, tau=tau)
    data.add("T_c = K^2/Gamma", T=Tc, kappa=0.0, tau=0.0)
    hs_star = asymptotic_helix(rod, Ts)
    data.add("T*", T=Ts, kappa=hs_star.curvature, tau=hs_star.torsion)
    Tst = np.array([Tc, 1.6])
    data.add("straight rod", T=Tst, kappa=np.zeros(2), tau=np.zeros(2))
    fig = _new_figure(TWO_COL, 2.5, layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, y, ys, name, lab in ((axes[0], kap, hs_star.curvature, r"curvature $\kappa$ [$1/L$]", "(a)"),
                                 (axes[1], tau, hs_star.torsion, r"torsion $\tau$ [$1/L$]", "(b)")):
        ax.plot(np.concatenate([[0.0], T, [Tc]]),
                np.concatenate([[rod.K if lab == "(a)" else 0.0], y, [0.0]]), color="k")
        ax.plot(Tst, [0, 0], color="k", lw=0.8, ls="-")
        ax.axvline(Ts, color="0.45", ls=":", lw=0.9)
        ax.axvline(Tc, color="0.45", ls="--", lw=0.9)
        ax.plot([Ts], [ys], "o", color="k", ms=3.5)
        top = 1.08 if lab == "(a)" else 0.62
        ax.text(Ts - 0.015, 0.97 * top, r"$T^*$", ha="right", va="top", fontsize=8)
        ax.text(Tc + 0.015, 0.97 * top, r"$T_c=K^2/\Gamma$", ha="left", va="top", fontsize=8, rotation=90)
        ax.text(1.48, 0.03 * top, "straight\nrod", ha="center", va="bottom", fontsize=7)
        ax.set_xlim(0.0, 1.6)
        ax.set_ylim(0.0, top)
        ax.set_xlabel(r"tension $T$ [$EI_1/L^2$]")
        ax.set_ylabel(name)
        _panel_label(ax, lab)
    axes[1].text(0.2, 0.04, r"spectrum at $X^\pm$: $\pm\sigma\pm i\nu$ for $T<T^*$," + "\n"
                 + r"real $\pm\rho_1,\pm\rho_2$ for $T^*<T<T_c$", fontsize=7)
    fig.suptitle(r"Asymptotic helices of a perversion, $K=1,\ \Lambda=1,\ \Gamma=3/4$", fontsize=9)
    return fig, data


# --- Fig. 11: spring laws ---------------------------------------------------------------------------

HELICAL_TAU0 = 0.25  # intrinsic twist of the helical spring of Fig. 11 (units of K)


@_figure
def figure_11(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 11: the perversion spring (63) (dash-dot), the helical spring (69) (solid) and Hooke's
    law (dashed), each tension over its small-load Hooke constant h (ERRATA 12: h = Gamma EI1 K^2;
    ERRATA 14: h = EI1 (K^2 + tau0^2)^2/K^2), against the fractional extension."""
    rod = PAPER_ROD
    hrod = Rod(K=1.0, Lambda=1.0, Gamma=0.75, tau0=HELICAL_TAU0)
    n = 80 if quick else 400
    d = np.linspace(0.0, 1.0, n)
    tp = np.array([perversion_spring_fraction(x, rod.Gamma) for x in d])
    d0 = helical_rest_fraction(hrod)
    hh = helical_hooke_constant(hrod)
    hp = rod.Gamma * rod.K**2
    dmax = 1.0 - d0
    dh = dmax * (1.0 - np.geomspace(1.0, 1e-4, n))  # clustered where T -> infinity
    th = np.array([helical_spring_tension(hrod, d0 + x) for x in dh]) / hh
    data = FigureData(11, "Spring laws: perversion (63), helical spring (69), Hooke's law", {
        "K": 1.0, "Gamma": rod.Gamma, "tau0 (helical spring)": HELICAL_TAU0, "h perversion": hp,
        "h helical": hh, "d0 helical": d0},
        ["T/h: tension over the spring's Hooke constant (ERRATA 12, 14); d: fractional extension "
         "(axial length over fully stretched length), helical spring d_hat = d - d0"])
    data.add("perversion (63)", d=d, T_over_h=tp)
    data.add("helical (69)", d=dh, T_over_h=th)
    data.add("Hooke's law", d=np.array([0.0, 1.0]), T_over_h=np.array([0.0, 1.0]))
    fig = _new_figure(ONE_COL, 3.5, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(d, tp, "k-.", label=rf"perversion (63): $h=\Gamma EI_1K^2={hp:.3g}\,EI_1K^2$")
    ax.plot(dh, th, "k-", label=rf"helical (69), $\tau_0={HELICAL_TAU0:g}K$, against $\hat d=d-d_0$:"
            + "\n" + rf"$h=EI_1(K^2+\tau_0^2)^2/K^2={hh:.3g}\,EI_1K^2$")
    ax.plot([0, 1], [0, 1], "k--", lw=1.0, label=r"Hooke's law $T=h\,d$")
    ax.axvline(dmax, color="0.6", lw=0.7, ls=":")
    ax.plot([1.0], [1 / rod.Gamma**2], "o", color="k", ms=3)
    ax.annotate(r"$T=h/\Gamma^2$", (1.0, 1 / rod.Gamma**2), xytext=(-8, 6),
                textcoords="offset points", fontsize=7, ha="right")
    ax.text(dmax - 0.01, 0.25, r"$\hat d = 1-d_0$", rotation=90, ha="right", fontsize=7, color="0.35")
    ax.set_xlim(0.0, 1.05)
    ax.set_ylim(0.0, 2.4)
    ax.set_xlabel(r"fractional extension $d$ (helical: $\hat d$)")
    ax.set_ylabel(r"$T\,/\,h$")
    ax.legend(loc="upper center", bbox_to_anchor=(0.45, -0.2), handlelength=2.6)
    return fig, data


# --- Figs. 12-14: self-contact ------------------------------------------------------------------------

@_figure
def figure_12(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 12: (a) the contact curve (82)-(83) with its valid branch xi' in (xi'_c, 2 pi) and the
    branch of distance maxima (ERRATA 16), and kappa = 2/D (72); (b) the allowed helices shaded.
    Axes in kappa D and tau D (the curve scales with 1/D)."""
    from .plotting import allowed_region_polygon, contact_branches, plot_allowed_region, plot_contact_curve

    D = 1.0
    n = 150 if quick else 600
    tau_top = 1.3
    br = contact_branches(D, n)
    opt = optimal_helix(D)
    data = FigureData(12, "Allowed curvature and torsion of a helical rod of diameter D", {"D": D}, [
        "axes kappa D and tau D (dimensionless); valid branch xi' in (xi'_c, 2 pi), ERRATA 16",
        f"xi'_c = 4.493409458 (tan xi' = xi'); optimal helix at xi' = {opt.xi:.10g}"])
    for name, (xi, k, t) in br.items():
        data.add(f"contact curve, {name} branch", xi=xi, kappaD=k * D, tauD=t * D)
    data.add("kappa = 2/D", kappaD=np.array([2.0, 2.0]), tauD=np.array([0.0, tau_top]))
    data.add("optimal helix", xi=opt.xi, kappaD=opt.kappa * D, tauD=opt.tau * D)
    pk, pt = allowed_region_polygon(D, tau_top, n)
    data.add("allowed region boundary", kappaD=pk * D, tauD=pt * D)
    fig = _new_figure(TWO_COL, 2.7, layout="constrained")
    axa, axb = fig.subplots(1, 2, sharey=True)
    plot_contact_curve(D, axa, n=n, tau_max=tau_top)
    axa.legend(loc="upper left", fontsize=6.5)
    plot_allowed_region(D, axb, tau_max=tau_top, edgecolor="none")
    axb.plot(pk[1:-1], pt[1:-1], color="k")
    axb.plot([opt.kappa], [opt.tau], "o", color="k", ms=4.5)
    axb.annotate("optimal helix\n" + rf"$2\pi\tau/\kappa={opt.pitch_over_radius:.4f}$",
                 (opt.kappa, opt.tau), xytext=(-80, 18), textcoords="offset points", fontsize=7,
                 arrowprops={"arrowstyle": "-", "lw": 0.6})
    axb.text(0.45, 0.95, "allowed", fontsize=8)
    axb.text(2.06, 0.62, "cross-sections overlap (72)", fontsize=7, rotation=90, va="center")
    axb.text(1.55, 0.08, "turns\noverlap", fontsize=7, ha="center")
    for ax, lab in ((axa, "(a)"), (axb, "(b)")):
        ax.set_xlim(0.0, 2.35)
        ax.set_ylim(0.0, tau_top)
        ax.set_xlabel(r"$\kappa D$")
        ax.text(0.98, 0.97, lab, transform=ax.transAxes, ha="right", va="top", fontweight="bold")
    axa.set_ylabel(r"$\tau D$")
    return fig, data


FIG13_DIAMETERS = (1.0, 1.6, None, 3.0)  # None: the critical diameter D0


def _boundary(D: float, tau_top: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The allowed-region boundary for diameter D without the closing edges (a curve)."""
    from .plotting import allowed_region_polygon

    k, t = allowed_region_polygon(D, tau_top, n)
    return k[1:-1], t[1:-1]


@_figure
def figure_13(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 13: the boundary of the allowed helices for four diameters with the ellipse (50); the
    tightest admissible asymptotic helix of each diameter marked on the ellipse, and the optimal
    helix lying on it at the critical diameter D0 ~ 2.24 (K = 1, Lambda = 1, Gamma = 3/4)."""
    from .plotting import ellipse_points

    rod = PAPER_ROD
    D0 = critical_diameter(rod)
    n = 150 if quick else 600
    tau_top = 0.7
    data = FigureData(13, "Allowed region for four diameters and the ellipse of asymptotic helices",
                      _rod_params(rod) | {"D0": D0}, [_UNITS, "D0 = (4 + Gamma tau_o^2)/(2K), ERRATA 16"])
    ek, et = ellipse_points(rod, n, upper_only=True)
    data.add("ellipse (50)", kappa=ek, tau=et)
    fig = _new_figure(ONE_COL + 1.2, 2.8, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(ek, et, color="k", lw=1.4)
    ax.text(0.22, 0.52, "ellipse (50)", fontsize=7, ha="right")
    styles = ["-", "--", "-", ":"]
    for D, ls in zip(FIG13_DIAMETERS, styles, strict=True):
        is0 = D is None
        D = D0 if is0 else D
        k, t = _boundary(D, tau_top, n)
        name = f"D = D0 = {D0:.6f}" if is0 else f"D = {D:g}"
        data.add(f"boundary {name}", D=D, kappa=k, tau=t)
        lim = self_contact_limit(rod, D)
        data.add(f"limit {name}", D=D, kappa=lim.kappa_max, tau=lim.tau)
        color = "#b03a2e" if is0 else "0.3"
        lab = rf"$D=D_0\approx{D0:.2f}$" if is0 else rf"$D={D:g}$"
        ax.plot(k, t, color=color, ls=ls, lw=1.0 if not is0 else 1.3, label=lab)
        ax.plot([lim.kappa_max], [lim.tau], "o", color=color, ms=3.5 if not is0 else 5, zorder=4)
    opt = optimal_helix(D0)
    data.add("optimal helix on the ellipse (D = D0)", D=D0, kappa=opt.kappa, tau=opt.tau)
    ax.annotate("optimal helix\non the ellipse\n" + r"($D=D_0$)", (opt.kappa, opt.tau), xytext=(0.91, 0.43),
                ha="left", fontsize=6.5, arrowprops={"arrowstyle": "-", "lw": 0.6})
    ax.set_xlim(0.0, 1.2)
    ax.set_ylim(0.0, tau_top)
    ax.set_xlabel(r"curvature $\kappa$ [$1/L$]")
    ax.set_ylabel(r"torsion $\tau$ [$1/L$]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, title="boundary for",
              title_fontsize=7)
    ax.text(1.03, 0.05, "dots: tightest\nadmissible\nasymptotic helix\nfor each $D$", transform=ax.transAxes,
            fontsize=6.5, va="bottom")
    ax.set_title(r"$K=1,\ \Lambda=1,\ \Gamma=3/4$; allowed: left of each boundary", fontsize=8)
    return fig, data


@_figure
def figure_14(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 14: (a) the largest curvature and (b) the smallest tension of the asymptotic helices
    before self-contact, against D; cusps at D0 (optimal helices); dashed: 2/D and T(2/D) from
    (52) (K = 1, Lambda = 1, Gamma = 3/4)."""
    from .plotting import plot_contact_limits

    rod = PAPER_ROD
    D0 = critical_diameter(rod)
    n = 100 if quick else 400
    Dmax = 5.0
    Ds = np.unique(np.concatenate([np.linspace(0.02, Dmax, n), [D0]]))  # D0: the cusp
    lims: list[ContactLimit] = [self_contact_limit(rod, D) for D in Ds]
    km = np.array([lim.kappa_max for lim in lims])
    Tm = np.array([lim.tension_min for lim in lims])
    Db = Ds[Ds > 2.0 / rod.K]
    Tb = np.array([tension_of_kappa(rod, 2.0 / D) for D in Db])
    lim0 = self_contact_limit(rod, D0)
    data = FigureData(14, "Largest curvature and smallest tension of the asymptotic helices before "
                      "self-contact", _rod_params(rod) | {"D0": D0}, [
                          _UNITS, "active: which constraint sets the limit (turn contact for D < D0, "
                          "kappa <= 2/D for D > D0)"])
    data.add("limit", D=Ds, kappa_max=km, tension_min=Tm, active=np.array([lim.active for lim in lims]))
    data.add("2/D", D=Ds, kappa_max=2.0 / Ds)
    data.add("T(2/D)", D=Db, tension_min=Tb)
    data.add("D0 (optimal helix)", D=D0, kappa_max=lim0.kappa_max, tension_min=lim0.tension_min)
    fig = _new_figure(TWO_COL, 2.5, layout="constrained")
    axa, axb = fig.subplots(1, 2)
    plot_contact_limits(lims, "kappa", axa, label=r"$\kappa_{\max}$")
    axa.plot(Ds, 2.0 / Ds, "k--", lw=1.0, label=r"$2/D$")
    plot_contact_limits(lims, "tension", axb, label=r"$T_{\min}$")
    axb.plot(Db, Tb, "k--", lw=1.0, label=r"$T(\kappa=2/D)$")
    for ax, y, lab in ((axa, lim0.kappa_max, "(a)"), (axb, lim0.tension_min, "(b)")):
        ax.axvline(D0, color="0.55", ls=":", lw=0.8)
        ax.plot([D0], [y], "o", color="k", ms=3.5)
        ax.set_xlim(0.0, Dmax)
        ax.set_xlabel(r"rod diameter $D$ [$L$]")
        _panel_label(ax, lab)
        ax.legend(loc="upper right")
    axa.text(D0 + 0.06, 0.06, rf"$D_0\approx{D0:.2f}$", fontsize=7.5)
    axb.text(D0 + 0.06, 0.06, rf"$D_0\approx{D0:.2f}$", fontsize=7.5)
    axa.set_ylim(0.0, 1.2)
    axb.set_ylim(0.0, rod.critical_tension)
    axa.set_ylabel(r"largest curvature $\kappa_{\max}$ [$1/L$]")
    axb.set_ylabel(r"smallest tension $T_{\min}$ [$EI_1/L^2$]")
    fig.suptitle(r"Self-contact limits of the asymptotic helices, $K=1,\ \Lambda=1,\ \Gamma=3/4$", fontsize=9)
    return fig, data


# --- perversions drawn as rods (Figs. 1, 2, 22) and the family (Fig. 21) ------------------------------

ROD_DIAMETER = 0.4  # diameter of the drawn rods of Figs. 1, 16, 22 (units L = 1/K)


class _StraightOrbit(RodOrbit):
    """The straight untwisted rod under tension T, X = (0, 0, T, 0, 0, 0) (section 4)."""

    def __init__(self, rod: Rod, tension: float) -> None:
        self.rod = rod
        self.state = np.array([0.0, 0.0, tension, 0.0, 0.0, 0.0])

    def evaluate(self, s: ArrayLike) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        return np.broadcast_to(self.state, s.shape + (6,)).copy()


def _orbit_grid(orbit: Any) -> np.ndarray:
    """Arclengths showing an orbit from near X+ to near X-: uniform (step 0.05) over the core (half
    the width plus two helix turns), then steps growing to 0.5 out to where the slowest tail has
    decayed by e^-12."""
    h = orbit.helix
    slow = min(h.rates) if h.spectrum == "real" else h.rates[0]
    core = 0.5 * float(orbit.width) + 2 * 2 * math.pi / h.wavenumber
    S = max(core, 0.5 * float(orbit.width) + 12.0 / slow)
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
    kmax = float(np.max(orbit.curvature(probe))) if not isinstance(orbit, _StraightOrbit) else 0.0
    step = 0.3 if quick else 0.15
    ds = min(0.5, step / (kmax * (1.0 + 0.5 * diameter * kmax))) if kmax > 0 else 0.5
    return np.linspace(-S, S, int(math.ceil(2 * S / ds)) + 1)


def _shape_series(data: FigureData, name: str, shape: Any, **extra: float) -> None:
    data.add(name, s=shape.s, x=shape.x[:, 0], y=shape.x[:, 1], z=shape.x[:, 2],
             curvature=shape.curvature, twist_density=shape.twist_density,
             handedness=shape.handedness.astype(float), **extra)


def _handedness_key(fig: Any, x: float = 0.99, y: float = 0.02) -> None:
    """'right-handed' above 'left-handed', in the two rod colours, right-aligned at (x, y)."""
    from .plotting import LEFT_COLOR, RIGHT_COLOR

    fig.text(x, y, "right-handed\n", color=RIGHT_COLOR, ha="right", va="bottom", fontsize=7, linespacing=1.3)
    fig.text(x, y, "left-handed", color=LEFT_COLOR, ha="right", va="bottom", fontsize=7, linespacing=1.3)


def _stacked_rods(fig: Any, shapes: Sequence[Any], labels: Sequence[str], *, diameter: float, gap: float,
                  scale_bar: float, rods_width: float = 0.8) -> Any:
    """Rods stacked top to bottom, axes horizontal, in one 3-D axes (one scale) spanning the left
    ``rods_width`` of the figure, whose height is set to the drawing; labels to the right of each
    rod and the colour key under them."""
    from .plotting import finish_rod_axes, label_3d, plot_rods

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


@_figure
def figure_1(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 1: the curvature-to-writhe instability as computed rods of equal arclength: the straight
    rod at T_c = K^2/Gamma, and perversions at mu = -0.1 (T = 1.112) and T = 0.5; right-handed
    parts red, left-handed blue (K = 1, Lambda = 1, Gamma = 3/4, D = 0.4)."""
    pv = _need("perversion", ["solve_perversion"], 1)
    from ..geometry.frame import rod_shape

    rod = PAPER_ROD
    S = 36.0
    orbits = [_StraightOrbit(rod, rod.critical_tension), pv.solve_perversion(rod, mu=-0.1),
              pv.solve_perversion(rod, 0.5)]
    shapes = [rod_shape(o, _ring_grid(o, S, quick)) for o in orbits]
    data = FigureData(1, "Curvature-to-writhe instability: straight rod, perversions at lower tension",
                      _rod_params(rod) | {"D": ROD_DIAMETER, "arclength": 2 * S}, [
                          _UNITS, "centerline x, y, z (helix axis e3); handedness: sign of the Frenet torsion"])
    labels = []
    for name, sh in zip(("straight rod", "perversion mu = -0.1", "perversion T = 0.5"), shapes, strict=True):
        T = float(sh.force[2])
        _shape_series(data, name, sh, T=T)
        labels.append(rf"$T=T_c={T:.3g}$ (straight)" if name == "straight rod" else rf"$T={T:.3g}$")
    fig = _new_figure(TWO_COL, 2.0)
    _stacked_rods(fig, shapes, labels, diameter=ROD_DIAMETER, gap=4.0, scale_bar=5.0, rods_width=0.76)
    fig.text(0.975, 0.62, "decreasing $T$", rotation=-90, ha="center", va="center", fontsize=7)
    fig.patches.append(_arrow(fig, (0.95, 0.92), (0.95, 0.32)))
    return fig, data


def _arrow(fig: Any, start: tuple[float, float], end: tuple[float, float]) -> Any:
    from matplotlib.patches import FancyArrowPatch

    return FancyArrowPatch(start, end, transform=fig.transFigure, arrowstyle="-|>", mutation_scale=9,
                           lw=0.8, color="0.3")


@_figure
def figure_2(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 2 (a photograph of a telephone cord in the paper): a computed perversion at low tension
    T = 0.3 drawn with 90 % of the largest diameter that does not touch itself
    (:func:`tendril.rod_contact.max_diameter`), K = 1, Lambda = 1, Gamma = 3/4."""
    pv = _need("perversion", ["solve_perversion"], 2)
    from ..geometry.frame import rod_shape
    from ..geometry.thickness import max_diameter
    from .plotting import finish_rod_axes, plot_rods

    rod = PAPER_ROD
    T = 0.3
    orbit = pv.solve_perversion(rod, T)
    thick = max_diameter(orbit, ds=0.1 if quick else 0.05)
    D = 0.9 * thick.diameter
    S = 0.5 * float(orbit.width) + 4 * 2 * math.pi / orbit.helix.wavenumber
    shape = rod_shape(orbit, _ring_grid(orbit, S, quick, D))
    data = FigureData(2, "A perversion at low tension drawn as a telephone cord",
                      _rod_params(rod) | {"T": T, "D": D, "largest admissible D": thick.diameter}, [
                          _UNITS, f"largest admissible diameter set by {thick.active} "
                          f"(s1 = {thick.s1:.6g}, s2 = {thick.s2:.6g})"])
    _shape_series(data, "centerline", shape)
    fig = _new_figure(TWO_COL, 1.6)
    ax = fig.add_axes([0, 0, 1, 1], projection="3d")
    plot_rods([shape], D, ax, sides=16 if quick else 28)
    finish_rod_axes(ax, rect=[0.0, 0.0, 1.0, 1.0], scale_bar=5.0, scale_label="5 L", figure_height=True)
    fig.text(0.5, 0.02, rf"$T={T:g}$, $D={D:.2f}\,L$ (90 % of the largest diameter without self-contact)",
             ha="center", va="bottom", fontsize=7)
    _handedness_key(fig, y=0.02)
    return fig, data


def _family_kappas(quick: bool) -> np.ndarray:
    return np.linspace(0.1, 0.9, 5 if quick else 13)


@_figure
def figure_21(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 21: the family of perversions projected on the curvature-twist plane, with the ellipse
    (50) of their asymptotic helices; the member at mu = -0.1 (Fig. 20) drawn thick
    (K = 1, Lambda = 1, Gamma = 3/4)."""
    fam_mod = _need("family", ["perversion_family"], 21)
    from .plotting import ellipse_points

    rod = PAPER_ROD
    T_ref = asymptotic_helix(rod, mu=-0.1).tension
    tensions = np.sort(np.concatenate([[tension_of_kappa(rod, k) for k in _family_kappas(quick)], [T_ref]]))
    fam = fam_mod.perversion_family(rod, tensions)
    data = FigureData(21, "Family of perversions in the curvature-twist plane", _rod_params(rod), [
        _UNITS, "series 'members': one row per member (the table of tendril.family; _0: at the symmetry "
        "point s = 0); series 'orbit ...': curvature sqrt(kappa1^2 + kappa2^2) and twist density kappa3 along s"])
    fig = _new_figure(ONE_COL + 0.8, 3.2, layout="constrained")
    ax = fig.add_subplot()
    ek, et = ellipse_points(rod, 400)
    ax.plot(ek, et, color="0.55", ls="--", lw=0.9, label="ellipse (50)")
    cmap = _cmap("viridis")
    for i in range(len(fam)):
        m = fam[i]
        h = m.helix
        curv, tw = _orbit_data(data, m, _orbit_grid(m), f"orbit mu = {h.mu:.6f}")
        thick = abs(h.tension - T_ref) <= 1e-9 * T_ref
        color = "k" if thick else cmap(h.curvature / rod.K)
        ax.plot(curv, tw, color=color, lw=1.6 if thick else 0.7, zorder=3 if thick else 2,
                label=r"$\mu=-0.1$ (Fig. 20)" if thick else None)
        ax.plot([h.curvature] * 2, [h.torsion, -h.torsion], "o", color=color, ms=2.2)
    data.add("members", **{k: fam.table[k] for k in ("T", "mu", "kappa", "tau", "kappa1_0", "kappa2_0",
                                                        "curvature_0", "width", "drift", "method")})
    ax.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
    ax.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
    ax.set_xlim(0.0, 1.2)
    ax.set_ylim(-0.8, 0.8)
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, fontsize=7, frameon=False)
    sm = _scalar_mappable(cmap, 0.0, rod.K)
    cb = fig.colorbar(sm, ax=ax, label=r"asymptotic curvature $\kappa$ of the member [$1/L$]", shrink=0.8)
    cb.solids.set_rasterized(False)  # keep the PDF all vector
    ax.text(0.86, 0.0, f"{len(fam)} members\n" + r"$K=1,\ \Lambda=1$" + "\n" + r"$\Gamma=3/4$", ha="center",
            va="center", fontsize=7)
    return fig, data


def _cmap(name: str) -> Any:
    import matplotlib

    return matplotlib.colormaps[name].resampled(256)


def _scalar_mappable(cmap: Any, lo: float, hi: float) -> Any:
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    return ScalarMappable(norm=Normalize(lo, hi), cmap=cmap)


@_figure
def figure_22(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 22: perversions of the family for several tensions drawn as rods of equal arclength
    (K = 1, Lambda = 1, Gamma = 3/4, D = 0.4); right-handed parts red, left-handed blue."""
    pv = _need("perversion", ["solve_perversion"], 22)
    from ..geometry.frame import rod_shape

    rod = PAPER_ROD
    kappas = (0.2, 0.5, 0.8) if quick else (0.15, 0.3, 0.45, 0.6, 0.75, 0.9)
    S = 40.0
    data = FigureData(22, "Family of perversions for varying tension", _rod_params(rod) | {
        "D": ROD_DIAMETER, "arclength": 2 * S}, [_UNITS, "centerline x, y, z (helix axis e3)"])
    shapes, labels = [], []
    for k in kappas:
        T = tension_of_kappa(rod, k)
        orbit = pv.solve_perversion(rod, T)
        sh = rod_shape(orbit, _ring_grid(orbit, S, quick))
        shapes.append(sh)
        _shape_series(data, f"perversion T = {T:.6f}", sh, T=T, kappa=k)
        labels.append(rf"$T={T:.3f}$ ($\kappa={k:g}$)")
    fig = _new_figure(TWO_COL, 3.0)
    _stacked_rods(fig, shapes, labels, diameter=ROD_DIAMETER, gap=3.6, scale_bar=5.0, rods_width=0.82)
    return fig, data


# --- normal forms against exact helices and orbits (Figs. 15-17, 20) ----------------------------------

NF_ROD = Rod(K=2.0, Lambda=1.0, Gamma=0.75)  # Figs. 15-16
NF_ROD_ASYM = Rod(K=2.0, Lambda=0.5, Gamma=0.75)  # Fig. 17
FIG15_MUS = (-0.1, -0.05, -0.01)
_NF_STYLES = ("-", "--", ":")


def _orbit_data(data: FigureData, orbit: Any, s: np.ndarray, name: str, **extra: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Curvature and twist density of ``orbit`` along ``s``, recorded as the series ``name``."""
    from .plotting import orbit_projection

    curv, tw = orbit_projection(orbit, s)
    data.add(name, **extra, s=s, curvature=curv, twist_density=tw)
    return curv, tw


def _fixed_points(ax: Any, data: FigureData, approx: Any, label: bool, *, nf_marker: str = "o") -> None:
    """Stars: the exact helices X+- (50)-(52); circles: the normal-form fixed points mapped back."""
    h = approx.helix
    fp, fm = approx.fixed_point, approx.fixed_point_minus
    ax.plot([h.curvature] * 2, [h.torsion, -h.torsion], "*", color="k", ms=7, zorder=4,
            label=r"exact helices $X^\pm$" if label else None)
    ax.plot([math.hypot(fp[3], fp[4]), math.hypot(fm[3], fm[4])], [fp[5], fm[5]], nf_marker, mfc="none",
            mec="k", ms=5.5, mew=0.9, zorder=4, label="normal-form fixed points" if label else None)
    data.add(f"exact helices mu = {approx.mu:g}", mu=approx.mu, curvature=np.array([h.curvature] * 2),
             twist_density=np.array([h.torsion, -h.torsion]))
    data.add(f"normal-form fixed points mu = {approx.mu:g}", mu=approx.mu,
             curvature=np.array([math.hypot(fp[3], fp[4]), math.hypot(fm[3], fm[4])]),
             twist_density=np.array([fp[5], fm[5]]))


def _nf_grid(approx: Any, quick: bool) -> np.ndarray:
    S = 12.0 * approx.decay_length
    return np.linspace(-S, S, 401 if quick else 1601)


@_figure
def figure_15(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 15: the symmetric normal form against the exact helices (K = 2, Lambda = 1,
    Gamma = 3/4). (a) The heteroclinic orbits (109)-(112) (ERRATA 22) mapped back to curvature and
    twist density for mu = -0.1, -0.05, -0.01, exact helices (stars), normal-form fixed points
    mapped back (circles), the ellipse (50) dashed; (b) the curve of mapped-back normal-form fixed
    points (solid) against the ellipse of exact helices (dashed), mu in [-0.4, 0)."""
    nf = _need("normal_form", ["approximate_perversion"], 15)
    from .plotting import ellipse_points

    rod = NF_ROD
    data = FigureData(15, "Normal form against exact fixed points, symmetric case", _rod_params(rod), [
        "scaled units with K = 2 (length L, curvature 1/L)", "orbits: NUMERICS.md steps 1-5 (ERRATA 20, 22)"])
    fig = _new_figure(TWO_COL, 2.9, layout="constrained")
    axa, axb = fig.subplots(1, 2)
    ek, et = ellipse_points(rod, 2000)
    data.add("ellipse (50)", curvature=ek, twist_density=et)
    for ax in (axa, axb):
        ax.plot(ek, et, color="0.45", ls="--", lw=0.9, label="ellipse (50) of exact helices")
    approx = [nf.approximate_perversion(rod, mu=mu) for mu in FIG15_MUS]
    for a, ls in zip(approx, _NF_STYLES, strict=True):
        curv, tw = _orbit_data(data, a, _nf_grid(a, quick), f"normal-form orbit mu = {a.mu:g}", mu=a.mu)
        axa.plot(curv, tw, color="k", ls=ls, lw=1.1, label=rf"$\mu={a.mu:g}$")
    for i, a in enumerate(approx):
        _fixed_points(axa, data, a, label=i == 0)
    mus = -np.geomspace(0.4, 1e-3, 25 if quick else 80)
    fps = [nf.approximate_perversion(rod, mu=m) for m in mus]
    fk = np.array([math.hypot(a.fixed_point[3], a.fixed_point[4]) for a in fps])
    ft = np.array([a.fixed_point[5] for a in fps])
    data.add("normal-form fixed points (b)", mu=mus, curvature=fk, twist_density=ft)
    axb.plot(np.concatenate([fk, [0.0], fk[::-1]]), np.concatenate([ft, [0.0], -ft[::-1]]), color="k",
             label="normal-form fixed points, mapped back")
    for m in (-0.4, -0.2, -0.1):
        j = int(np.argmin(np.abs(mus - m)))
        axb.plot([fk[j]], [ft[j]], "o", mfc="none", mec="k", ms=4.5)
        h = fps[j].helix
        axb.plot([h.curvature], [h.torsion], "*", color="k", ms=6)
        axb.annotate(rf"$\mu={m:g}$", (fk[j], ft[j]), xytext=(-6, 6), textcoords="offset points", ha="right",
                     fontsize=7)
    axa.set_xlim(0.0, 0.36)
    axa.set_ylim(-0.85, 0.85)
    axb.set_xlim(0.0, 1.0)
    axb.set_ylim(-1.75, 1.75)
    for ax, lab in ((axa, "(a)"), (axb, "(b)")):
        ax.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
        ax.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
        _panel_label(ax, lab)
    axa.legend(loc="center right", fontsize=6.5)
    axb.legend(loc="lower right", fontsize=6.5)
    axb.text(0.97, 0.5, "stars: exact helices\ncircles: normal form", transform=axb.transAxes, ha="right",
             va="center", fontsize=6.5)
    fig.suptitle(r"Centre-manifold orbits and exact helices, $K=2,\ \Lambda=1,\ \Gamma=3/4$", fontsize=9)
    return fig, data


@_figure
def figure_16(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 16: the filaments of the normal-form orbits of Fig. 15 (K = 2, Lambda = 1,
    Gamma = 3/4; mu = -0.1, -0.05, -0.01), drawn over the same arclength window, D = 0.25 L."""
    nf = _need("normal_form", ["approximate_perversion"], 16)
    from ..geometry.frame import rod_shape

    rod = NF_ROD
    S, D = 24.0, 0.25
    data = FigureData(16, "Filaments of the normal-form orbits of Fig. 15", _rod_params(rod) | {
        "D": D, "arclength": 2 * S}, ["scaled units with K = 2", "centerline x, y, z (helix axis e3)"])
    shapes, labels = [], []
    for mu in FIG15_MUS:
        a = nf.approximate_perversion(rod, mu=mu)
        sh = rod_shape(a, _ring_grid(a, S, quick))
        shapes.append(sh)
        _shape_series(data, f"filament mu = {mu:g}", sh, mu=mu)
        labels.append(rf"$\mu={mu:g}$, $T={a.tension:.3f}$")
    fig = _new_figure(TWO_COL, 2.0)
    _stacked_rods(fig, shapes, labels, diameter=D, gap=2.4, scale_bar=5.0, rods_width=0.82)
    return fig, data


@_figure
def figure_17(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 17: the heteroclinic orbit (117) of the normal form (115)-(116) in the asymmetric case,
    mapped back through P (114), H2 (97) and S (93): Lambda = 0.5, Gamma = 0.75, K = 2,
    mu = -0.1; dashed the ellipse (50) of helices, stars the exact helices."""
    nf = _need("normal_form", ["approximate_perversion"], 17)
    from .plotting import ellipse_points

    rod = NF_ROD_ASYM
    mu = -0.1
    a = nf.approximate_perversion(rod, mu=mu, method="normal-form")
    data = FigureData(17, "A heteroclinic orbit of the normal form, asymmetric case", _rod_params(rod) | {"mu": mu},
                      ["scaled units with K = 2", "orbit (117) mapped back (NUMERICS.md steps 1-5)"])
    fig = _new_figure(ONE_COL + 0.3, 2.9, layout="constrained")
    ax = fig.add_subplot()
    ek, et = ellipse_points(rod, 2000)
    data.add("ellipse (50)", curvature=ek, twist_density=et)
    ax.plot(ek, et, color="0.45", ls="--", lw=0.9, label="ellipse (50) of helices")
    curv, tw = _orbit_data(data, a, _nf_grid(a, quick), "normal-form orbit", mu=a.mu)
    ax.plot(curv, tw, color="k", lw=1.2, label=r"orbit (117), $\mu=-0.1$")
    _fixed_points(ax, data, a, label=True)
    ax.set_xlim(0.0, 0.26)
    ax.set_ylim(-0.85, 0.85)
    ax.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
    ax.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
    ax.legend(loc="center left", fontsize=6.5)
    ax.set_title(r"$K=2,\ \Lambda=0.5,\ \Gamma=0.75,\ \mu=-0.1$", fontsize=8)
    return fig, data


@_figure
def figure_20(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 20: the computed perversion (solid) against the normal-form approximation (dashed) in
    the curvature-twist plane, K = 1, Lambda = 1, Gamma = 0.75, mu = -0.1; stars: the exact
    helices X+-, black dots: the normal-form fixed points mapped back."""
    pv = _need("perversion", ["solve_perversion"], 20)
    nf = _need("normal_form", ["approximate_perversion"], 20)

    rod = PAPER_ROD
    mu = -0.1
    exact = pv.solve_perversion(rod, mu=mu)
    a = nf.approximate_perversion(rod, mu=mu)
    data = FigureData(20, "Numerical against normal-form perversion", _rod_params(rod) | {"mu": mu}, [_UNITS])
    fig = _new_figure(ONE_COL + 0.3, 2.9, layout="constrained")
    ax = fig.add_subplot()
    curv, tw = _orbit_data(data, exact, _orbit_grid(exact), "computed perversion")
    ax.plot(curv, tw, color="k", lw=1.2, label="computed perversion")
    ac, at = _orbit_data(data, a, _nf_grid(a, quick), "normal-form approximation", mu=a.mu)
    ax.plot(ac, at, color="k", ls="--", lw=1.0, label="normal form (109)-(112)")
    _fixed_points(ax, data, a, label=True, nf_marker="o")
    ax.lines[-1].set_mfc("k")
    ax.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
    ax.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
    ax.legend(loc="center right", fontsize=6.5)
    ax.set_title(r"$K=1,\ \Lambda=1,\ \Gamma=0.75,\ \mu=-0.1$", fontsize=8)
    return fig, data


# --- the zeta^3 normal form of section 6 (Figs. 18-19) ---------------------------------------------

NF6_MU = -0.1  # mu of Figs. 18-19, on the paper's rod K = 1, Lambda = 1, Gamma = 3/4


def _psi_tilde(rod: Rod, mu: float) -> float:
    from ..normal_forms.reduction import normal_form_coefficients

    return float(normal_form_coefficients(rod).psi_tilde(mu))


@_figure
def figure_18(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 18: dynamics of the normal form (135)-(137) on the level sets S_C of (142) for four C:
    -psi~^2 < C < 0 (four fixed points), C = 0, 0 < C < C~ (two fixed points) and the heteroclinic
    level C = C~ of (143)-(144) (ERRATA 29), projected on the (x, y = x') plane; psi~ from (132),
    (134) at mu = -0.1, K = 1, Lambda = 1, Gamma = 3/4.  Bold: homoclinic and heteroclinic
    orbits; thin: periodic orbits; filled dots: saddles; open circles: centres."""
    z3 = _need("zeta3", ["phase_portrait", "heteroclinic_level"], 18)
    rod = PAPER_ROD
    p = _psi_tilde(rod, NF6_MU)
    _, Ct = z3.heteroclinic_level(p)
    levels = [(-0.5 * p * p, r"$C=-\tilde\psi^2/2$"), (0.0, r"$C=0$"), (0.5 * Ct, r"$C=\tilde C/2$"),
              (Ct, r"$C=\tilde C$ (heteroclinic)")]
    data = FigureData(18, "Normal-form dynamics for various C", _rod_params(rod) | {
        "mu": NF6_MU, "psi_tilde": p, "C_tilde": Ct}, [
        "normal-form variables (x, y, z) of (133)-(137), dimensionless", "series: orbits and fixed points per C"])
    fig = _new_figure(TWO_COL, 2.3, layout="constrained")
    axes = fig.subplots(1, 4, sharex=True, sharey=True)
    n_per = 4 if quick else 8
    for ax, (C, title), lab in zip(axes, levels, "abcd", strict=True):
        pp = z3.phase_portrait(p, C, n_periodic=n_per)
        for j, o in enumerate(pp.periodic):
            xyz = o.xyz[::4]
            ax.plot(xyz[:, 0], xyz[:, 1], color="0.6", lw=0.6)
            data.add(f"C = {C:.6g} periodic {j}", C=C, x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2])
        for j, o in enumerate(pp.homoclinic + pp.heteroclinic):
            xyz = o.xyz[::2]
            ax.plot(xyz[:, 0], xyz[:, 1], color="k", lw=1.3)
            if o.kind == "heteroclinic":  # and its partner (x, y, z, t) -> (x, -y, z, -t)
                ax.plot(xyz[:, 0], -xyz[:, 1], color="k", lw=1.3)
            data.add(f"C = {C:.6g} {o.kind} {j}", C=C, x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2])
        lev = pp.level
        ax.plot(lev.saddles, np.zeros(lev.saddles.size), "o", color="k", ms=3.5, zorder=4)
        ax.plot(lev.centres, np.zeros(lev.centres.size), "o", mfc="white", mec="k", ms=3.5, zorder=4)
        data.add(f"C = {C:.6g} saddles", C=C, x=lev.saddles, y=0.0, z=0.0)
        if lev.centres.size:
            data.add(f"C = {C:.6g} centres", C=C, x=lev.centres, y=0.0, z=0.0)
        ax.axhline(0.0, color="0.85", lw=0.5, zorder=0)
        ax.set_title(f"({lab}) " + title, fontsize=8)
        ax.set_xlabel("$x$")
    axes[0].set_ylabel(r"$y=x'$")
    axes[0].set_xlim(-0.95, 0.95)
    fig.suptitle(rf"Normal form (135)-(137) on $S_C$, $\tilde\psi={p:.4f}$ ($\mu=-0.1$, $K=1$, $\Lambda=1$, "
                 r"$\Gamma=3/4$), $\tilde C=" + f"{Ct:.4f}$", fontsize=8.5)
    return fig, data


def _align_chord(shape: Any) -> Any:
    """The shape rotated about its midpoint chord so that x(end) - x(start) points along e3."""
    import dataclasses

    c = shape.x[-1] - shape.x[0]
    c = c / np.linalg.norm(c)
    e3 = np.array([0.0, 0.0, 1.0])
    v, cos = np.cross(c, e3), float(c @ e3)
    V = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    Q = np.eye(3) + V + V @ V / (1.0 + cos)  # rotation taking c to e3 (Rodrigues)
    mid = 0.5 * (shape.x[0] + shape.x[-1])
    return dataclasses.replace(shape, x=(shape.x - mid) @ Q.T, d=shape.d @ Q.T)


@_figure
def figure_19(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 19: the pair of homoclinic orbits of the normal form at mu = -0.1 (on S_C, C = C~/2),
    mapped back to the rod (K = 1, Lambda = 1, Gamma = 3/4): (a) in the curvature-twist plane, with
    the ellipse (50) dashed and their end helices (same handedness at both ends: not
    perversions); (b) their filaments, D = 0.4 L."""
    z3 = _need("zeta3", ["homoclinic_pair"], 19)
    from ..geometry.frame import rod_shape
    from .plotting import ellipse_points, finish_rod_axes, label_3d, plot_rods

    rod = PAPER_ROD
    pair = z3.homoclinic_pair(rod, NF6_MU)
    data = FigureData(19, "A pair of homoclinic orbits of the normal form and their filaments",
                      _rod_params(rod) | {"mu": NF6_MU, "D": ROD_DIAMETER}, [
                          _UNITS, "orbits mapped back by (133)-(134), (125), (123) and S (ERRATA 24)",
                          "filaments: rotated rigidly so that the chord between their ends is the e3 axis (the "
                          "approximate orbit's force is not exactly constant, so its own axis bends slightly)"])
    fig = _new_figure(TWO_COL, 2.9)
    axa = fig.add_axes([0.08, 0.24, 0.3, 0.66])
    ek, et = ellipse_points(rod, 600)
    axa.plot(ek, et, color="0.45", ls="--", lw=0.9, label="ellipse (50)")
    shapes, labels = [], []
    for i, (o, ls) in enumerate(zip(pair, ("-", "--"), strict=True)):
        s = np.linspace(o.s[0], o.s[-1], 801 if quick else 2001)
        curv, tw = _orbit_data(data, o, s, f"homoclinic orbit {i + 1}")
        axa.plot(curv, tw, color="k", ls=ls, lw=1.2, label=f"homoclinic orbit {i + 1}")
        e = o.end_state
        axa.plot([math.hypot(e[3], e[4])], [e[5]], "o", color="k", ms=4)
        data.add(f"end helix {i + 1}", curvature=math.hypot(e[3], e[4]), twist_density=e[5])
        ring = np.linspace(o.s[0], o.s[-1], int(np.ptp(o.s) / (0.3 if quick else 0.12)) + 1)
        sh = _align_chord(rod_shape(o, ring))
        shapes.append(sh)
        _shape_series(data, f"filament {i + 1}", sh)
        labels.append(f"orbit {i + 1}")
    axa.set_xlim(0.0, 0.6)
    axa.set_ylim(-0.75, 0.75)
    axa.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
    axa.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
    axa.legend(loc="upper right", fontsize=6.5)
    axa.text(0.24, -0.05, "dots: end helices;\neach orbit runs out\nand back along\nits curve", fontsize=6.5,
             va="center")
    _panel_label(axa, "(a)")
    rect = [0.44, 0.05, 0.5, 0.85]
    ax3 = fig.add_axes(rect, projection="3d")
    plot_rods(shapes, ROD_DIAMETER, ax3, offsets=[[0, 0, 0], [0, 0, -6.0]])
    finish_rod_axes(ax3, rect=rect, scale_bar=5.0, scale_label="5 L")
    zmax = max(float(np.max(np.abs(sh.x[:, 2]))) for sh in shapes)
    label_3d(ax3, [[zmax, 0, 0], [zmax, 0, -6.0]], labels, dx=5, ha="left", va="center")
    fig.text(rect[0], 0.93, "(b) filaments", fontweight="bold", fontsize=9)
    _handedness_key(fig, y=0.12)
    fig.text(0.5, 0.01, rf"$\mu={NF6_MU:g}$, $K=1,\ \Lambda=1,\ \Gamma=3/4$: both ends on the same helix "
             "(same handedness, nonzero twist) - not perversions", ha="center", fontsize=7.5)
    return fig, data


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


# --- one perversion, for `tendril perversion --out` and the README's main job -----------------------

def perversion_picture(orbit: RodOrbit, out_dir: str | Path, *, stem: str = "perversion",
                       diameter: float = ROD_DIAMETER) -> tuple[Path, Path]:
    """Draw one computed perversion: the rod as a shaded tube (right-handed part red, left-handed
    blue), its orbit in the curvature-twist plane with the ellipse (50) and the helices X+-, and
    curvature and twist density against arclength.  Writes ``stem``.png and ``stem``.pdf
    atomically into ``out_dir`` and returns their paths."""
    import matplotlib

    from ..geometry.frame import rod_shape
    from .plotting import PAPER_RC, finish_rod_axes, plot_ellipse, plot_rods

    h = orbit.helix
    s_orbit = _orbit_grid(orbit)
    S = 0.5 * float(orbit.width) + 3 * 2 * math.pi / h.wavenumber
    out = Path(out_dir)
    with matplotlib.rc_context(PAPER_RC):
        fig = _new_figure(TWO_COL, 3.6)
        ax3 = fig.add_axes([0.0, 0.62, 1.0, 0.32], projection="3d")
        plot_rods([rod_shape(orbit, _ring_grid(orbit, S, False, diameter))], diameter, ax3)
        finish_rod_axes(ax3, rect=[0.0, 0.62, 1.0, 0.32], scale_bar=5.0, scale_label="5 L")
        _handedness_key(fig, x=0.99, y=0.60)
        X = orbit.evaluate(s_orbit)
        curv, tw = np.hypot(X[:, 3], X[:, 4]), X[:, 5]
        a = fig.add_axes([0.08, 0.12, 0.38, 0.44])
        plot_ellipse(orbit.rod, a, color="0.5", ls="--", lw=0.8, label="ellipse (50)")
        a.plot(curv, tw, color="k", lw=1.1, label="perversion")
        a.plot([h.curvature] * 2, [h.torsion, -h.torsion], "*", color="k", ms=7, label=r"helices $X_\pm$")
        a.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
        a.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
        a.legend(fontsize=6, loc="center right")
        b = fig.add_axes([0.58, 0.12, 0.39, 0.44])
        win = np.abs(s_orbit) <= S
        b.plot(s_orbit[win], curv[win], color="k", lw=1.0, label="curvature")
        b.plot(s_orbit[win], tw[win], color="0.45", lw=1.0, ls="-.", label=r"twist density $\kappa_3$")
        b.axhline(0.0, color="0.8", lw=0.5)
        b.set_xlabel(r"arclength $s$ [$L$]")
        b.legend(fontsize=6, loc="center right")
        r = orbit.rod
        fig.text(0.5, 0.995, rf"Perversion at $T={h.tension:.4g}$ ($\mu={h.mu:.3g}$), $K={r.K:g}$, "
                 rf"$\Lambda={r.Lambda:g}$, $\Gamma={r.Gamma:g}$; rod diameter {diameter:g} L",
                 ha="center", va="top", fontsize=8)
        png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
        with atomic_path(png) as tmp:
            fig.savefig(tmp, format="png", metadata={"Software": f"tendril {__version__}"})
        with atomic_path(pdf) as tmp:
            fig.savefig(tmp, format="pdf", metadata={"Creator": f"tendril {__version__}", "CreationDate": None})
    return png, pdf
