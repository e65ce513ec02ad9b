"""Section 3, statics: the helices and asymptotic helices of a perversion (Figs. 8, 9; sections
3.1-3.2), the spring laws (Fig. 11; section 3.3) and the self-contact of helices (Figs. 12-14;
section 3.4 and Appendix A, with docs/errata.md item 16)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..helices.contact import (
    ContactLimit,
    allowed_region_polygon,
    contact_branches,
    critical_diameter,
    optimal_helix,
    self_contact_limit,
)
from ..helices.equilibria import T_star, asymptotic_helix, ellipse_points, tension_of_kappa
from ..helices.springs import (
    helical_hooke_constant,
    helical_rest_fraction,
    helical_spring_tension,
    perversion_spring_fraction,
)
from ..model.rod import Rod
from ._common import (
    _UNITS,
    ONE_COL,
    PAPER_ROD,
    TWO_COL,
    FigureData,
    _figure,
    _new_figure,
    _panel_label,
    _rod_params,
)
from .plotting import plot_allowed_region, plot_contact_curve, plot_contact_limits

# --- Fig. 8: the ellipse of asymptotic helices ------------------------------------------------------

@_figure
def figure_8(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 8: the ellipse (50) of helices that connect to a helix of opposite torsion, with the
    pair X+- of a perversion at T = 0.5 and tension marks along it (K = 1, Lambda = 1, Gamma = 3/4)."""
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
    with T* (docs/errata.md item 9) and T_c = K^2/Gamma marked (K = 1, Lambda = 1, Gamma = 3/4)."""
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
                                         "(docs/errata.md item 9); T >= T_c: straight rod"])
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
    law (dashed), each tension over its small-load Hooke constant h (docs/errata.md item 12: h = Gamma EI1 K^2;
    docs/errata.md item 14: h = EI1 (K^2 + tau0^2)^2/K^2), against the fractional extension."""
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
        ["T/h: tension over the spring's Hooke constant (docs/errata.md item 12, 14); d: fractional extension "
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
    branch of distance maxima (docs/errata.md item 16), and kappa = 2/D (72); (b) the allowed helices shaded.
    Axes in kappa D and tau D (the curve scales with 1/D)."""
    D = 1.0
    n = 150 if quick else 600
    tau_top = 1.3
    br = contact_branches(D, n)
    opt = optimal_helix(D)
    data = FigureData(12, "Allowed curvature and torsion of a helical rod of diameter D", {"D": D}, [
        "axes kappa D and tau D (dimensionless); valid branch xi' in (xi'_c, 2 pi), docs/errata.md item 16",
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
    k, t = allowed_region_polygon(D, tau_top, n)
    return k[1:-1], t[1:-1]


@_figure
def figure_13(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 13: the boundary of the allowed helices for four diameters with the ellipse (50); the
    tightest admissible asymptotic helix of each diameter marked on the ellipse, and the optimal
    helix lying on it at the critical diameter D0 ~ 2.24 (K = 1, Lambda = 1, Gamma = 3/4)."""
    rod = PAPER_ROD
    D0 = critical_diameter(rod)
    n = 150 if quick else 600
    tau_top = 0.7
    data = FigureData(13, "Allowed region for four diameters and the ellipse of asymptotic helices",
                      _rod_params(rod) | {"D0": D0}, [_UNITS, "D0 = (4 + Gamma tau_o^2)/(2K), docs/errata.md item 16"])
    ek, et = ellipse_points(rod, n, upper_only=True)
    data.add("ellipse (50)", kappa=ek, tau=et)
    fig = _new_figure(ONE_COL + 1.2, 2.8, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(ek, et, color="k", lw=1.4)
    ax.text(0.22, 0.52, "ellipse (50)", fontsize=7, ha="right")
    styles = ["-", "--", "-", ":"]
    for D_given, ls in zip(FIG13_DIAMETERS, styles, strict=True):
        is0 = D_given is None
        D = D0 if D_given is None else D_given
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

