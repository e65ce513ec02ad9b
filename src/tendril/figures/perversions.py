"""Section 7, perversions: computed perversions drawn as rods (Fig. 1, the curvature-to-writhe
instability; Fig. 2, a telephone cord; Fig. 22, the family for several tensions), the family of
perversions in the curvature-twist plane (Fig. 21), and :func:`perversion_picture`, one computed
perversion drawn for ``tendril perversion --out``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._io import write_text_atomic
from .._validate import ParameterError
from ..geometry.frame import default_half_length, rod_shape
from ..geometry.thickness import max_diameter
from ..helices.equilibria import T_star, asymptotic_helix, ellipse_points, tension_of_kappa
from ..model.rod import Rod
from ..model.solution import RodSolution
from ..orbits.base import RodOrbit
from ._common import (
    _UNITS,
    ONE_COL,
    PAPER_ROD,
    ROD_DIAMETER,
    TWO_COL,
    FigureData,
    _figure,
    _handedness_key,
    _key_beside_rods,
    _need,
    _new_figure,
    _orbit_data,
    _orbit_grid,
    _ring_grid,
    _rod_params,
    _save,
    _shape_series,
    _stacked_rods,
)
from .plotting import PAPER_RC, finish_rod_axes, orbit_projection, plot_rods


class _StraightOrbit(RodSolution):
    """The straight untwisted rod under tension T, X = (0, 0, T, 0, 0, 0) (section 4), the top rod
    of Fig. 1.  It has no coils and no asymptotic helix; the windows around it are sized in turns
    of the stress-free ring, 2 pi/K."""

    tension: float  # a plain attribute (set in __init__) providing RodSolution's abstract ``tension``

    def __init__(self, rod: Rod, tension: float) -> None:
        self.rod = rod
        self.tension = tension
        self.state = np.array([0.0, 0.0, tension, 0.0, 0.0, 0.0])

    @property
    def turn_length(self) -> float:
        return 2.0 * math.pi / self.rod.K

    def evaluate(self, s: ArrayLike) -> NDArray:
        s = np.asarray(s, dtype=float)
        return np.broadcast_to(self.state, s.shape + (6,)).copy()


@_figure
def figure_1(*, quick: bool = False) -> tuple[Any, FigureData]:
    """Fig. 1: the curvature-to-writhe instability as computed rods of equal arclength: the straight
    rod at T_c = K^2/Gamma, and perversions at mu = -0.1 (T = 1.112) and T = 0.5; right-handed
    parts red, left-handed blue (K = 1, Lambda = 1, Gamma = 3/4, D = 0.4)."""
    pv = _need("perversion", ["solve_perversion"], 1)
    rod = PAPER_ROD
    S = 36.0
    orbits = [_StraightOrbit(rod, rod.critical_tension), pv.solve_perversion(rod, mu=-0.1),
              pv.solve_perversion(rod, 0.5)]
    shapes = [rod_shape(o, _ring_grid(o, S, quick)) for o in orbits]
    data = FigureData(1, "Curvature-to-writhe instability: straight rod, perversions at lower tension",
                      _rod_params(rod) | {"D": ROD_DIAMETER, "arclength": 2 * S}, [
                          _UNITS, "centerline x, y, z (helix axis e3); "
                          "handedness: sign of the Frenet torsion"])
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
    rod = PAPER_ROD
    T = 0.3
    orbit = pv.solve_perversion(rod, T)
    thick = max_diameter(orbit, ds=0.1 if quick else 0.05)
    D = 0.9 * thick.diameter
    S = default_half_length(orbit, 4.0)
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
    rod = PAPER_ROD
    T_ref = asymptotic_helix(rod, mu=-0.1).tension
    tensions = np.sort(np.concatenate([[tension_of_kappa(rod, k) for k in _family_kappas(quick)], [T_ref]]))
    fam = fam_mod.perversion_family(rod, tensions)
    data = FigureData(21, "Family of perversions in the curvature-twist plane", _rod_params(rod), [
        _UNITS, "series 'members': one row per member (the table of tendril.family; _0: at the symmetry "
        "point s = 0); series 'orbit ...': curvature sqrt(kappa1^2 + kappa2^2) and twist density kappa3 "
        "along s"])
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


# --- one perversion, for `tendril perversion --out` and the README's main job -----------------------

def perversion_picture(orbit: RodOrbit, out_dir: str | Path, *, stem: str = "perversion",
                       diameter: float = ROD_DIAMETER) -> tuple[Path, Path]:
    """Draw one computed perversion: the rod as a shaded tube (right-handed part red, left-handed
    blue) in an oblique view and along its axis, with the colour key beside it; its orbit in the
    curvature-twist plane with the ellipse (50) and the helices X+-; and curvature and twist density
    against arclength (legends above the panels).  ``diameter`` is the drawn rod's, in the rod's
    length unit.  A rod with SI scales (:meth:`tendril.Rod.from_material`) is labelled in mm, 1/m
    and N.  Writes ``stem``.png and ``stem``.pdf atomically into ``out_dir`` and returns their paths."""
    import matplotlib

    h = orbit.helix
    r = orbit.rod
    s_orbit = _orbit_grid(orbit)
    S = default_half_length(orbit, 3.0)
    out = Path(out_dir)
    # the printed units: the rod's own (L, 1/L) or, with SI scales, mm and 1/m
    mm = None if r.scales is None else 1e3 * r.scales.length_m
    ln, cu = ("L", "1/L") if mm is None else ("mm", "1/m")
    to_len = 1.0 if mm is None else mm
    to_curv = 1.0 if mm is None else 1e3 / mm
    bar = 5.0 if mm is None else float(10.0 ** round(math.log10(5.0 * mm))) / mm
    with matplotlib.rc_context(PAPER_RC):
        fig = _new_figure(TWO_COL, 3.8)
        rect = [0.0, 0.63, 0.72, 0.31]
        shape = rod_shape(orbit, _ring_grid(orbit, S, False, diameter))
        ax3 = fig.add_axes(rect, projection="3d")
        plot_rods([shape], diameter, ax3)
        finish_rod_axes(ax3, rect=rect, scale_bar=bar, scale_label=f"{bar * to_len:g} {ln}")
        _key_beside_rods(ax3)
        # second view, along the helix axis: the coils as circles, also where the pitch is many radii
        end = [0.86, 0.66, 0.13, 0.27]
        ax_end = fig.add_axes(end, projection="3d")
        plot_rods([shape], diameter, ax_end, horizontal=False, elev=90.0, azim=-90.0)
        finish_rod_axes(ax_end, rect=end, pad=2.0)
        fig.text(end[0] + 0.5 * end[2], end[1] - 0.01, "along the axis", ha="center", va="top", fontsize=7)
        curv, tw = orbit_projection(orbit, s_orbit)
        a = fig.add_axes([0.08, 0.11, 0.38, 0.40])
        ek, et = ellipse_points(r, 400)
        a.plot(ek * to_curv, et * to_curv, color="0.5", ls="--", lw=0.8, label="ellipse (50)")
        a.plot(curv * to_curv, tw * to_curv, color="k", lw=1.1, label="perversion")
        a.plot([h.curvature * to_curv] * 2, [h.torsion * to_curv, -h.torsion * to_curv], "*", color="k", ms=7,
               label=r"helices $X_\pm$")
        a.set_xlabel(rf"curvature $\sqrt{{\kappa_1^2+\kappa_2^2}}$ [${cu}$]")
        a.set_ylabel(rf"twist density $\kappa_3$ [${cu}$]")
        # legends above the panels, never on the data (whatever the tension)
        a.legend(fontsize=6, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, frameon=False, borderaxespad=0.2)
        b = fig.add_axes([0.58, 0.11, 0.39, 0.40])
        win = np.abs(s_orbit) <= S
        b.plot(s_orbit[win] * to_len, curv[win] * to_curv, color="k", lw=1.0, label="curvature")
        b.plot(s_orbit[win] * to_len, tw[win] * to_curv, color="0.45", lw=1.0, ls="-.",
               label=r"twist density $\kappa_3$")
        b.axhline(0.0, color="0.8", lw=0.5)
        b.set_xlabel(rf"arclength $s$ [{ln}]")
        b.set_ylabel(f"[{cu}]")
        b.legend(fontsize=6, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, borderaxespad=0.2)
        if mm is None:
            head = (rf"Perversion at $T={h.tension:.4g}$ ($\mu={h.mu:.3g}$), $K={r.K:g}$, $\Lambda={r.Lambda:g}$, "
                    rf"$\Gamma={r.Gamma:g}$; rod diameter {diameter:g} L")
        else:
            head = (rf"Perversion at $T={r.si(h.tension, 'force'):.4g}$ N, ring radius {mm:.4g} mm, "
                    rf"$\Lambda={r.Lambda:.3g}$, $\Gamma={r.Gamma:.3g}$; rod drawn {diameter * mm:.3g} mm thick")
        fig.text(0.5, 0.995, head, ha="center", va="top", fontsize=8)
        png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
        _save(fig, png, pdf)
    return png, pdf


# --- one rod from material data, for `tendril figures --E ... --curvature ...` ----------------------

def rod_figure(rod: Rod, out_dir: str | Path, *, diameter: float | None = None, quick: bool = False) -> Any:
    """Four panels for one rod built by :meth:`tendril.Rod.from_material`, in SI units: (a) the
    asymptotic helices' curvature and torsion against the tension (50)-(52), with T* and Tc;
    (b) the perversion spring (59)-(60), tension against the extension of one unstressed turn, and
    its Hooke line; (c) the smallest tension before the helices of a rod of diameter D touch
    (section 3.4), the wire's ``diameter`` (default its section's) marked; (d) the width of the
    perversions of the family against the tension, both measures, self-intersecting members
    marked.  Writes ``rod.png``, ``rod.pdf`` and ``rod.csv`` atomically; returns the
    :class:`FigureResult` (number 0)."""
    import time

    import matplotlib

    from ..helices import contact, springs
    from ..orbits.family import perversion_family
    from ._common import FigureResult

    sc = rod.scales
    if sc is None:
        raise ParameterError("rod_figure needs a rod with SI scales; build it with Rod.from_material(...)")
    t0 = time.perf_counter()
    mm, N, per_m = 1e3 * sc.length_m, sc.force_N, 1.0 / sc.length_m
    wire = sc.from_si(sc.section.diameter, "length") if diameter is None else diameter
    data = FigureData(0, "One rod from material data (SI units)", _rod_params(rod) | {
        "E": sc.E, "poisson": sc.poisson, "ring radius m": sc.length_m, "EI1": sc.EI1, "wire diameter m": wire * sc.length_m},
        ["lengths in mm, curvatures in 1/m, forces in N", "extension d: axial separation of points one unstressed "
         "turn (arclength 2 pi L) apart"])
    Tc, Ts = rod.critical_tension, T_star(rod)
    # the helpers broadcast (tendril.helices._broadcast); their annotations name the scalar case
    T: Any = rod.critical_tension * np.linspace(0.002, 0.998, 60 if quick else 300)
    h = asymptotic_helix(rod, T)
    data.add("helices", T=T * N, kappa=h.curvature * per_m, tau=h.torsion * per_m)
    d = springs.perversion_spring_extension(rod, T)
    k = springs.perversion_hooke_constant(rod)
    data.add("spring", T=T * N, extension=d * mm)
    D: Any = np.geomspace(0.02, 3.0, 40 if quick else 160) * contact.critical_diameter(rod)
    lim = contact.self_contact_limit(rod, D)
    data.add("self-contact", D=D * mm, tension_min=lim.tension_min * N)
    fam = perversion_family(rod, n=24 if quick else 80)
    tb = fam.table
    cross = tb["self_intersecting"] == 1.0
    data.add("family", T=tb["T"] * N, width=tb["width"] * mm, width_smooth=tb["width_smooth"] * mm,
             self_intersecting=tb["self_intersecting"])
    with matplotlib.rc_context(PAPER_RC):
        fig = _new_figure(TWO_COL, 4.8, layout="constrained")
        (a, b), (c, e) = fig.subplots(2, 2)
        a.plot(T * N, h.curvature * per_m, color="k", label=r"curvature $\kappa$")
        a.plot(T * N, h.torsion * per_m, color="k", ls="--", label=r"torsion $\tau$")
        for x, name, ls, side in ((Ts, "$T^*$", ":", -1), (Tc, "$T_c$", "--", 1)):
            a.axvline(x * N, color="0.5", ls=ls, lw=0.8)
            a.annotate(name, (x * N, 1.0), xycoords=("data", "axes fraction"), xytext=(2 * side, -2),
                       textcoords="offset points", ha="left" if side > 0 else "right", va="top", fontsize=7)
        a.set(xlabel="tension $T$ [N]", ylabel="[1/m]", xlim=(0.0, 1.12 * Tc * N))
        b.plot(d * mm, T * N, color="k", label="perversion spring (60)")
        b.plot(d * mm, k * d * N, color="0.5", ls="--",
               label=f"Hooke: {rod.si(k, 'stiffness'):.4g} N/m per turn")
        b.set(xlabel="extension $d$ of one turn [mm]", ylabel="tension $T$ [N]")
        c.plot(D * mm, lim.tension_min * N, color="k", label="helices touch below")
        c.axvline(wire * mm, color="C3", lw=0.9, label=f"this wire, {wire * mm:.3g} mm")
        c.set(xlabel="rod diameter $D$ [mm]", ylabel="smallest tension [N]", xscale="log")
        e.plot(tb["T"] * N, tb["width"] * mm, "k.", ms=3, label="1 % state distance")
        e.plot(tb["T"] * N, tb["width_smooth"] * mm, color="C3", lw=1.1, label="from the decay rate")
        e.plot(tb["T"][cross] * N, tb["width"][cross] * mm, "x", color="C0", ms=5,
               label="centerline meets itself")
        e.set(xlabel="tension $T$ [N]", ylabel="perversion width [mm]", yscale="log")
        for ax, lab in ((a, "(a)"), (b, "(b)"), (c, "(c)"), (e, "(d)")):
            ax.legend(fontsize=6, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False,
                      borderaxespad=0.2, title=lab, title_fontproperties={"weight": "bold", "size": 8},
                      alignment="left")
        fig.suptitle(f"E = {sc.E:.3g} Pa, poisson {sc.poisson:g}, ring radius {mm:.4g} mm, Lambda = {rod.Lambda:.3g}, "
                     f"Gamma = {rod.Gamma:.3g}", fontsize=8)
        out = Path(out_dir)
        png, pdf, csv = out / "rod.png", out / "rod.pdf", out / "rod.csv"
        _save(fig, png, pdf)
    write_text_atomic(csv, data.to_csv())
    return FigureResult(0, png, pdf, csv, time.perf_counter() - t0, data)
