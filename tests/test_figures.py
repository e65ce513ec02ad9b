"""Figures (issue 5): every figure runs on a reduced grid and writes PNG, PDF and CSV; the CSV data
of Figs. 9, 13, 14 and 21 agree with the independent reference files, read back from the CSV."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from tendril import Rod  # noqa: E402
from tendril.cli import main  # noqa: E402
from tendril.contact import is_admissible  # noqa: E402
from tendril.figures import FIGURES, FigureUnavailable, make_figures  # noqa: E402


@pytest.fixture(scope="module")
def quick_figures(tmp_path_factory):
    """All figures in quick mode, made once for the module: number -> result or FigureUnavailable."""
    out = tmp_path_factory.mktemp("figures")
    return out, make_figures(out, quick=True)


def read_csv(path: Path) -> tuple[list[str], dict[str, dict[str, np.ndarray]]]:
    """An independent reader of the figure CSV: comment lines and series -> column arrays."""
    comments, rows = [], []
    with open(path, newline="") as f:
        for line in f:
            if line.startswith("#"):
                comments.append(line[1:].strip())
            else:
                rows.append(line)
    table = list(csv.reader(rows))
    header, body = table[0], table[1:]
    assert header[0] == "series"
    series: dict[str, dict[str, list]] = {}
    for r in body:
        cols = series.setdefault(r[0], {})
        for name, v in zip(header[1:], r[1:], strict=True):
            if v != "":
                cols.setdefault(name, []).append(v)

    def conv(vals):
        try:
            return np.array([float(v) for v in vals])
        except ValueError:
            return np.array(vals)

    return comments, {k: {c: conv(v) for c, v in cols.items()} for k, cols in series.items()}


def local_cubic(x: np.ndarray, y: np.ndarray, at: float) -> float:
    """Cubic through the four grid points nearest ``at`` (the data are smooth there)."""
    order = np.argsort(x)
    x, y = x[order], y[order]
    i = int(np.clip(np.searchsorted(x, at) - 2, 0, x.size - 4))
    c = np.polyfit(x[i:i + 4] - at, y[i:i + 4], 3)
    return float(c[-1])


def result(quick_figures, number):
    _, res = quick_figures
    r = res[number]
    assert not isinstance(r, FigureUnavailable), f"Fig. {number}: {r}"
    return r


@pytest.mark.parametrize("number", sorted(FIGURES))
def test_each_figure_writes_png_pdf_csv(quick_figures, number):
    r = result(quick_figures, number)
    assert r.png.name == f"fig{number:02d}.png"
    png, pdf = r.png.read_bytes(), r.pdf.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert pdf[:5] == b"%PDF-" and len(pdf) > 5000
    assert b"/Subtype /Image" not in pdf  # vector: no raster images
    comments, series = read_csv(r.csv)
    assert comments[0].startswith("tendril") and f"Fig. {number}." in comments[0]
    assert series and all(len(c) for c in series.values())
    leftovers = [p.name for p in r.png.parent.iterdir() if p.name.startswith(".")]
    assert not leftovers  # atomic writes leave no temporary files


def test_fig9_csv_matches_reference(quick_figures, statics_ref):
    _, series = read_csv(result(quick_figures, 9).csv)
    h = series["asymptotic helix"]
    for ref in statics_ref["asymptotic_helix"]:
        T = ref["tension"]
        assert local_cubic(h["T"], h["kappa"], T) == pytest.approx(ref["curvature"], rel=1e-6)
        assert local_cubic(h["T"], h["tau"], T) == pytest.approx(ref["torsion"], rel=1e-6)
    assert series["T*"]["T"][0] == pytest.approx(statics_ref["T_star_Lambda_1"]["value"], rel=1e-9)
    assert series["T_c = K^2/Gamma"]["T"][0] == pytest.approx(statics_ref["critical_tension"], rel=1e-9)


def test_fig13_csv_critical_diameter_and_limits(quick_figures, statics_ref):
    ref = statics_ref["self_contact"]
    _, series = read_csv(result(quick_figures, 13).csv)
    opt = series["optimal helix on the ellipse (D = D0)"]
    D0, k, t = opt["D"][0], opt["kappa"][0], opt["tau"][0]
    assert D0 == pytest.approx(ref["critical_diameter_D0"], rel=1e-9)
    assert 2 * math.pi * t / k == pytest.approx(ref["optimal_helix_pitch_over_radius"], rel=1e-9)
    assert k == pytest.approx(2 / D0, rel=1e-12)  # the corner on kappa = 2/D (72)
    assert (k - 0.5) ** 2 + 0.75 * t**2 == pytest.approx(0.25, rel=1e-9)  # on the ellipse (50)
    for lim in ref["limits"]:
        name = f"limit D = {lim['D']:g}"
        assert series[name]["kappa"][0] == pytest.approx(lim["kappa_max"], rel=1e-9)
    # every boundary ends on the ellipse at its limit point, and stays admissible just inside
    for name, cols in series.items():
        if name.startswith("boundary"):
            D = cols["D"][0]
            inner = 0.97 * cols["kappa"][5:-5:7]
            assert np.all(is_admissible(inner, cols["tau"][5:-5:7], D))


def test_fig14_csv_matches_reference(quick_figures, statics_ref):
    ref = statics_ref["self_contact"]
    _, series = read_csv(result(quick_figures, 14).csv)
    lim = series["limit"]
    for r in ref["limits"]:
        same_side = (lim["D"] < ref["critical_diameter_D0"]) == (r["D"] < ref["critical_diameter_D0"])
        D, km, Tm = lim["D"][same_side], lim["kappa_max"][same_side], lim["tension_min"][same_side]
        assert local_cubic(D, km, r["D"]) == pytest.approx(r["kappa_max"], rel=1e-6)
        assert local_cubic(D, Tm, r["D"]) == pytest.approx(r["tension_min"], rel=1e-6)
        active = lim["active"][np.argmin(np.abs(lim["D"] - r["D"]))]
        assert active == r["active"]
    assert series["D0 (optimal helix)"]["D"][0] == pytest.approx(ref["critical_diameter_D0"], rel=1e-9)
    bound = series["T(2/D)"]
    assert np.all(bound["D"] > 2.0)  # T(2/D) exists only where 2/D < K


def test_fig21_member_at_mu_minus_0p1_matches_reference(quick_figures, perversion_ref):
    _, series = read_csv(result(quick_figures, 21).csv)
    members = series["members"]
    i = int(np.argmin(np.abs(members["mu"] - perversion_ref["mu"])))
    assert members["mu"][i] == pytest.approx(perversion_ref["mu"], abs=1e-12)
    sp = perversion_ref["symmetry_point"]
    assert members["T"][i] == pytest.approx(perversion_ref["tension"], rel=1e-10)
    assert members["curvature_0"][i] == pytest.approx(sp["curvature"], abs=1e-8)
    assert members["kappa1_0"][i] == pytest.approx(sp["kappa1"], abs=1e-8)
    orbit = series[f"orbit mu = {members['mu'][i]:.6f}"]
    assert orbit["curvature"].min() == pytest.approx(perversion_ref["profile"]["min_curvature"], abs=1e-4)
    assert np.abs(orbit["twist_density"]).max() == pytest.approx(perversion_ref["profile"]["max_abs_kappa3"],
                                                                  abs=1e-4)
    helix = perversion_ref["helix"]
    assert orbit["curvature"][0] == pytest.approx(helix["curvature"], abs=1e-6)
    assert abs(orbit["twist_density"][0]) == pytest.approx(helix["torsion"], abs=1e-6)


def test_fig12_allowed_region_is_admissible(quick_figures):
    _, series = read_csv(result(quick_figures, 12).csv)
    b = series["allowed region boundary"]
    k, t = b["kappaD"], b["tauD"]
    inside = (k > 0) & (t > 0) & (t < t.max())
    assert np.all(is_admissible(0.98 * k[inside], t[inside] * 1.0, 1.0))
    assert not np.any(is_admissible(1.03 * k[inside], t[inside], 1.0))


def test_cli_figures_only_quick(tmp_path, capsys):
    rc = main(["figures", "--out", str(tmp_path), "--only", "8,12", "--quick"])
    out = capsys.readouterr()
    assert rc == 0
    assert "2/2" in out.err  # the progress bar (its last frame where stderr is not a terminal)
    assert "fig08.png" in out.out and "fig12.png" in out.out  # the table of written figures
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fig08.csv", "fig08.pdf", "fig08.png", "fig12.csv", "fig12.pdf", "fig12.png"]


@pytest.mark.parametrize("only", ["7", "8,x", ""])
def test_cli_figures_bad_only(tmp_path, capsys, only):
    rc = main(["figures", "--out", str(tmp_path), "--only", only])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert ("--only" in err) or ("figure 7" in err)


def test_plot_functions_return_given_axes():
    from matplotlib.figure import Figure

    from tendril.helices import asymptotic_helix
    from tendril.plotting import (
        plot_allowed_region,
        plot_contact_curve,
        plot_ellipse,
        plot_helices_vs_tension,
    )

    ax = Figure().add_subplot()
    rod = Rod()
    assert plot_ellipse(rod, ax) is ax
    assert plot_helices_vs_tension([asymptotic_helix(rod, T) for T in (0.2, 0.5)], "torsion", ax) is ax
    assert plot_contact_curve(1.0, ax) is ax
    assert plot_allowed_region(1.0, ax, tau_max=1.0) is ax


def test_tube_renderer_two_colours_and_equal_aspect():
    from matplotlib.colors import to_rgb
    from matplotlib.figure import Figure

    from tendril.frame import HelixOrbit, rod_shape
    from tendril.plotting import LEFT_COLOR, RIGHT_COLOR, finish_rod_axes, plot_rods

    rod = Rod()
    s = np.linspace(0.0, 12.0, 241)
    right = rod_shape(HelixOrbit(rod, 0.5), s)
    left = rod_shape(HelixOrbit(rod, 0.5, handedness="left"), s - 12.0)
    fig = Figure(figsize=(6, 2))
    ax = fig.add_subplot(projection="3d")
    plot_rods([right, left], 0.3, ax)
    finish_rod_axes(ax, scale_bar=2.0)
    coll = ax.collections[0]
    fc = coll.get_facecolors()[:, :3]
    # each face is a shade of one of the two colours: its hue direction matches one of them
    dirs = np.array([to_rgb(RIGHT_COLOR), to_rgb(LEFT_COLOR)])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    lit = fc[np.linalg.norm(fc, axis=1) > 0.2]
    cos = (lit / np.linalg.norm(lit, axis=1, keepdims=True)) @ dirs.T
    assert np.all(cos.max(axis=1) > 0.9)
    assert np.sum(cos[:, 0] > cos[:, 1]) > 0.3 * len(lit) and np.sum(cos[:, 1] > cos[:, 0]) > 0.3 * len(lit)
    box = np.array(ax.get_box_aspect())
    lims = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
    assert np.allclose(box / box[0], lims / lims[0], rtol=1e-9)  # equal aspect: box follows the data


def test_import_stays_light():
    import subprocess
    import sys

    code = ("import sys, tendril, tendril.figures, tendril.plotting; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('matplotlib', 'numba', 'sympy', 'meshio')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_orbit_and_limit_plots_draw_the_data():
    from matplotlib.figure import Figure

    from tendril.contact import self_contact_limit
    from tendril.frame import HelixOrbit
    from tendril.plotting import plot_contact_limits, plot_orbit_projection

    rod = Rod()
    ax = Figure().add_subplot()
    lims = [self_contact_limit(rod, D) for D in (1.0, 3.0)]
    assert plot_contact_limits(lims, "kappa", ax) is ax
    assert np.allclose(ax.lines[-1].get_ydata(), [lim.kappa_max for lim in lims])
    h = HelixOrbit(rod, 0.5)
    assert plot_orbit_projection(h, np.linspace(0, 1, 5), ax) is ax
    x, y = ax.lines[-1].get_data()
    assert np.allclose(x, h.helix.curvature) and np.allclose(y, h.helix.torsion)  # a helix is a point
    with pytest.raises(ValueError, match="quantity"):
        plot_contact_limits(lims, "torsion", ax)
