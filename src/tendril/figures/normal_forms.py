"""Sections 4-6, normal forms: the centre-manifold reduction near T_c = K^2/Gamma against the exact
helices and orbits (Figs. 15-17, 20; sections 4-5: the symmetric normal form (109)-(112), its
filaments, the asymmetric case (115)-(117), and the computed perversion against its normal-form
approximation) and the zeta^3 normal form (Figs. 18-19; section 6: its dynamics on the level sets
S_C and a pair of homoclinic orbits mapped back to the rod)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..geometry.frame import rod_shape
from ..helices.equilibria import ellipse_points
from ..model.rod import Rod
from ._common import (
    _UNITS,
    ONE_COL,
    PAPER_ROD,
    ROD_DIAMETER,
    TWO_COL,
    FigureData,
    _figure,
    _handedness_key,
    _need,
    _new_figure,
    _orbit_data,
    _orbit_grid,
    _panel_label,
    _ring_grid,
    _rod_params,
    _shape_series,
    _stacked_rods,
)
from .plotting import finish_rod_axes, label_3d, plot_rods

# --- normal forms against exact helices and orbits (Figs. 15-17, 20) ----------------------------------

NF_ROD = Rod(K=2.0, Lambda=1.0, Gamma=0.75)  # Figs. 15-16
NF_ROD_ASYM = Rod(K=2.0, Lambda=0.5, Gamma=0.75)  # Fig. 17
FIG15_MUS = (-0.1, -0.05, -0.01)
_NF_STYLES = ("-", "--", ":")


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
    Gamma = 3/4). (a) The heteroclinic orbits (109)-(112) (docs/errata.md item 22) mapped back to curvature and
    twist density for mu = -0.1, -0.05, -0.01, exact helices (stars), normal-form fixed points
    mapped back (circles), the ellipse (50) dashed; (b) the curve of mapped-back normal-form fixed
    points (solid) against the ellipse of exact helices (dashed), mu in [-0.4, 0)."""
    nf = _need("normal_form", ["approximate_perversion"], 15)
    rod = NF_ROD
    data = FigureData(15, "Normal form against exact fixed points, symmetric case", _rod_params(rod), [
        "scaled units with K = 2 (length L, curvature 1/L)", "orbits: docs/numerics.md steps 1-5 (docs/errata.md item 20, 22)"])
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
    # (b): the markers join the legend, placed in the empty right half at mid height (the curve ends
    # lower right, where the legend used to cover it)
    axb.plot([], [], "*", color="k", ms=6, label="exact helices")
    axb.plot([], [], "o", mfc="none", mec="k", ms=4.5, label="normal-form fixed points")
    axb.legend(loc="center right", fontsize=6.5)
    fig.suptitle(r"Centre-manifold orbits and exact helices, $K=2,\ \Lambda=1,\ \Gamma=3/4$", fontsize=9)
    return fig, data


@_figure
def figure_16(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 16: the filaments of the normal-form orbits of Fig. 15 (K = 2, Lambda = 1,
    Gamma = 3/4; mu = -0.1, -0.05, -0.01), drawn over the same arclength window, D = 0.25 L."""
    nf = _need("normal_form", ["approximate_perversion"], 16)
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
    rod = NF_ROD_ASYM
    mu = -0.1
    a = nf.approximate_perversion(rod, mu=mu, method="normal-form")
    data = FigureData(17, "A heteroclinic orbit of the normal form, asymmetric case",
                      _rod_params(rod) | {"mu": mu},
                      ["scaled units with K = 2", "orbit (117) mapped back (docs/numerics.md steps 1-5)"])
    fig = _new_figure(ONE_COL + 0.3, 2.9, layout="constrained")
    ax = fig.add_subplot()
    ek, et = ellipse_points(rod, 2000)
    data.add("ellipse (50)", curvature=ek, twist_density=et)
    ax.plot(ek, et, color="0.45", ls="--", lw=0.9, label="ellipse (50) of helices")
    curv, tw = _orbit_data(data, a, _nf_grid(a, quick), "normal-form orbit", mu=a.mu)
    ax.plot(curv, tw, color="k", lw=1.2, label=r"orbit (117), $\mu=-0.1$")
    _fixed_points(ax, data, a, label=True)
    ax.set_ylim(-0.85, 0.85)
    ax.set_xlabel(r"curvature $\sqrt{\kappa_1^2+\kappa_2^2}$ [$1/L$]")
    ax.set_ylabel(r"twist density $\kappa_3$ [$1/L$]")
    ax.set_xlim(0.0, 0.36)  # room right of the orbit for the legend, off the data
    ax.legend(loc="center right", fontsize=6.5)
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
    level C = C~ of (143)-(144) (docs/errata.md item 29), projected on the (x, y = x') plane; psi~ from (132),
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
        "normal-form variables (x, y, z) of (133)-(137), dimensionless",
        "series: orbits and fixed points per C"])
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
    rod = PAPER_ROD
    pair = z3.homoclinic_pair(rod, NF6_MU)
    data = FigureData(19, "A pair of homoclinic orbits of the normal form and their filaments",
                      _rod_params(rod) | {"mu": NF6_MU, "D": ROD_DIAMETER}, [
                          _UNITS, "orbits mapped back by (133)-(134), (125), (123) and S (docs/errata.md item 24)",
                          "filaments: rotated rigidly so that the chord between their ends is the e3 axis "
                          "(the approximate orbit's force is not exactly constant, so its own axis bends "
                          "slightly)"])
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
    axa.plot([], [], "o", color="k", ms=4, label="end helix (each orbit runs\nout and back along its curve)")
    axa.legend(loc="center right", fontsize=6)  # the empty middle right, off the ellipse and the orbits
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

