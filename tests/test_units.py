"""SI units on the command line (issue 12, items 1, 5, 6): every command that takes a rod takes the
material, prints lengths in mm or m, forces in N, stiffness in N/m with a units column, rounds the
table and keeps full precision in --json; exports in mm; the one default tension; exports refuse an
impossible diameter.  Expected numbers come from closed forms solved here in SI units."""

import argparse
import json
import math

import meshio
import numpy as np
import pytest
from scipy.optimize import brentq

from tendril import CrossSection, Rod
from tendril._cli.common import DEFAULT_MU, Q, display, keyed_json, rod_from_args
from tendril.cli import main

E, NU, WIRE, CURV = 2e11, 0.3, 5e-4, 200.0  # a steel wire, 0.5 mm, coiled to a 5 mm radius
SI = ["--E", str(E), "--poisson", str(NU), "--wire-diameter", str(WIRE), "--curvature", str(CURV)]
EI1 = E * math.pi * WIRE**4 / 64
GAMMA = 1 / (1 + NU)  # a round wire: mu J/(E I1) = 1/(1 + poisson)


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def helix_si(T):
    """(kappa, tau) in 1/m of the asymptotic helix at T newtons: (52) with T/EI1 and K in 1/m."""
    k = brentq(lambda k: (CURV - k * (1 - GAMMA)) ** 3 * (CURV - k) - (GAMMA * T / EI1) ** 2, 0, CURV, xtol=1e-12)
    return k, math.sqrt(k * (CURV - k) / GAMMA)


def test_display_and_the_json_of_rows():
    rod = Rod.from_material(E=E, poisson=NU, section=CrossSection.circle(WIRE), curvature=CURV)
    assert display(0.5, "length", rod) == (pytest.approx(0.5 / CURV * 1e3), "mm")  # 2.5 mm
    assert display(500.0, "length", rod) == (pytest.approx(2.5), "m")  # 1 m and more: metres
    assert display(1.0, "force", rod) == (pytest.approx(EI1 * CURV**2), "N")
    assert display(1.0, "stiffness", rod) == (pytest.approx(EI1 * CURV**3), "N/m")
    assert display(1.0, "force", Rod()) == (1.0, "EI1/L^2") and display("x", "force", rod) == ("x", "")
    doc = keyed_json([Q("T", 2.0), Q("radius", 0.5), Q("spectrum", "complex")], rod)
    assert doc["T"] == 2.0 and doc["si"]["T"] == pytest.approx(2 * EI1 * CURV**2) and doc["units"]["radius"] == "m"
    assert "spectrum" not in doc["si"] and keyed_json([Q("T", 2.0)], Rod()) == {"T": 2.0}


def test_section_option():
    args = argparse.Namespace(E=E, poisson=NU, wire_diameter=None, section="rectangle:0.004,0.001", curvature=CURV)
    rod = rod_from_args(args)
    assert rod.Lambda == pytest.approx(16.0)  # I2/I1 = (w1/w2)^2 for a rectangle
    assert rod.scales.EI1 == pytest.approx(E * 0.004 * 0.001**3 / 12)
    for bad in ("square:1", "ellipse:0.1", "circle:-1"):
        with pytest.raises(Exception, match="--section"):
            rod_from_args(argparse.Namespace(**{**vars(args), "section": bad}))


def test_helix_table_in_mm_and_newtons(capsys):
    rc, out, _ = run(capsys, "helix", "--tension", "2", *SI)
    k, t = helix_si(2.0)
    assert rc == 0 and "unit" in out.splitlines()[2]
    row = next(ln for ln in out.splitlines() if "helix radius" in ln)
    assert f"{k / (k * k + t * t) * 1e3:.6g}" in row and row.split()[-1] == "mm"  # 6 digits, in mm
    assert next(ln for ln in out.splitlines() if "tension T" in ln).split()[-1] == "N"


def test_spring_constant_in_newtons_per_metre(capsys):
    rc, out, _ = run(capsys, "spring", "--tension", "0.5", *SI, "--json")
    d = json.loads(out)
    # dT/dd of (60) at d = 0, in SI: Gamma EI1 K^3/(2 pi) (T in N, d in m)
    assert rc == 0 and d["si"]["stiffness"] == pytest.approx(GAMMA * EI1 * CURV**3 / (2 * math.pi), rel=1e-12)
    assert d["units"]["stiffness"] == "N/m" and d["units"]["hooke_h"] == "N"
    k, t = helix_si(0.5)
    assert d["si"]["extension"] == pytest.approx(2 * math.pi * t / (math.hypot(k, t) * CURV), rel=1e-9)  # (59)
    rc, out, _ = run(capsys, "spring", "--tension", "0.5", *SI)
    assert "N/m" in next(ln for ln in out.splitlines() if "spring constant" in ln)


def test_one_default_tension_everywhere(capsys):
    T0 = (1 / math.sqrt(0.75) + DEFAULT_MU) ** 2  # mu = sqrt(T) - K/sqrt(Gamma) = -0.1 at K = 1
    rc, out, _ = run(capsys, "helix", "--json")
    assert rc == 0 and json.loads(out)["T"] == pytest.approx(T0, rel=1e-13)
    rc, out, _ = run(capsys, "helix")
    assert "default mu = -0.1 K" in out.splitlines()[0]
    rc, out, _ = run(capsys, "helix", "--K", "2", "--json")  # scaled with K: the same shape
    assert json.loads(out)["T"] == pytest.approx(4 * T0, rel=1e-13)
    rc, out, _ = run(capsys, "export", "--helix", "--diameter", "0.1", "--out", "/dev/null", "--format", "vtp",
                     "--json")
    assert rc == 0 and json.loads(out)["T"] == pytest.approx(T0, rel=1e-13)


def test_export_in_millimetres_vtu_read_by_meshio(tmp_path, capsys):
    D = 4e-4
    k, t = helix_si(5.0)
    R = k / (k * k + t * t)  # helix radius, m
    rc, _, _ = run(capsys, "export", "--helix", "--tension", "5", "--diameter", str(D), *SI, "--units", "mm",
                   "--out", str(tmp_path / "h.vtu"))
    assert rc == 0
    m = meshio.read(tmp_path / "h.vtu")
    assert m.cells_dict["line"].shape == (m.points.shape[0] - 1, 2)
    np.testing.assert_allclose(m.point_data["radius"], D / 2 * 1e3, rtol=1e-14)  # mm
    x = m.points - 0.5 * (m.points.max(axis=0) + m.points.min(axis=0))  # axis e3 = z (several turns): radius R
    np.testing.assert_allclose(np.hypot(x[:, 0], x[:, 1]), R * 1e3, rtol=1e-3)
    np.testing.assert_allclose(m.point_data["curvature"], k / 1e3, rtol=1e-10)  # 1/mm
    rc, _, _ = run(capsys, "export", "--helix", "--tension", "5", "--diameter", str(D), *SI, "--units", "m",
                   "--out", str(tmp_path / "h_m.vtu"))
    np.testing.assert_allclose(meshio.read(tmp_path / "h_m.vtu").points * 1e3, m.points, rtol=1e-12)
    rc, _, err = run(capsys, "export", "--helix", "--diameter", "0.1", "--units", "mm", "--out", str(tmp_path / "x.stl"))
    assert rc == 2 and "SI material" in err and not (tmp_path / "x.stl").exists()


def test_obj_is_watertight_for_trimesh(tmp_path, capsys):
    trimesh = pytest.importorskip("trimesh")
    rc, _, _ = run(capsys, "export", "--helix", "--diameter", "0.3", "--out", str(tmp_path / "h.obj"), "--length", "20")
    mesh = trimesh.load(tmp_path / "h.obj", process=False, force="mesh")  # as written: no vertex merging
    assert rc == 0 and mesh.is_watertight and mesh.volume > 0
    # a capped tube of 20 units of arclength: volume close to pi (D/2)^2 x 20 (16-gon cross-section)
    assert mesh.volume == pytest.approx(0.5 * 16 * 0.15**2 * math.sin(2 * math.pi / 16) * 20, rel=2e-3)


def test_impossible_diameter_needs_force(tmp_path, capsys):
    out = tmp_path / "p.stl"
    # at the default mu = -0.1 the helix has kappa = 0.1928: D = 20 > 2/kappa overlaps (72)
    rc, _, err = run(capsys, "export", "--helix", "--diameter", "20", "--out", str(out))
    assert rc == 2 and "largest admissible diameter" in err and "--force" in err and err.count("\n") == 1
    assert not out.exists()
    rc, stdout, _ = run(capsys, "export", "--helix", "--diameter", "20", "--out", str(out), "--force")
    assert rc == 0 and out.stat().st_size > 0 and "written with --force" in stdout


def test_family_in_si_and_the_gamma_header(capsys):
    rc, out, _ = run(capsys, "family", "--tensions", "5,20", *SI, "--quiet", "--json")
    d = json.loads(out)
    assert rc == 0 and d["units"]["T"] == "N" and d["units"]["width"] == "m"
    np.testing.assert_allclose(d["si"]["T"], [5.0, 20.0], rtol=1e-12)
    np.testing.assert_allclose(d["si"]["kappa"], [helix_si(5.0)[0], helix_si(20.0)[0]], rtol=1e-9)
    assert d["table"]["self_intersecting"] == [0.0, 0.0]
    rc, out, _ = run(capsys, "family", "--parameter", "Gamma", "--values", "0.6,0.7", "--tension", "0.5", "--quiet")
    head = out.splitlines()[0]
    assert rc == 0 and "Gamma = 0.6 ... 0.7 (2 values)" in head and "0.75" not in head
    assert "self-int." in out


def test_perversion_json_keys_are_the_saved_keys_and_si(tmp_path, capsys):
    rc, out, _ = run(capsys, "perversion", "--tension", "5", *SI, "--out", str(tmp_path), "--no-picture", "--json")
    printed = json.loads(out)
    saved = json.loads((tmp_path / "perversion.json").read_text())
    assert rc == 0 and set(printed) - {"written"} == set(saved)
    k, t = helix_si(5.0)
    assert saved["si"]["kappa"] == pytest.approx(k, rel=1e-9) and saved["units"]["width"] == "m"
    assert saved["si"]["radius"] == pytest.approx(k / (k * k + t * t), rel=1e-9)


def test_figures_of_a_material_rod_in_si(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    rc, out, _ = run(capsys, "figures", "--out", str(tmp_path), *SI, "--tension", "10", "--quick", "--quiet")
    assert rc == 0 and "T = 10 N" in out
    assert {p.name for p in tmp_path.iterdir()} == {"rod.png", "rod.pdf", "rod.csv", "perversion.png", "perversion.pdf"}
    lines = (tmp_path / "rod.csv").read_text().splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("series,"))
    cols = lines[head].split(",")
    rows = [dict(zip(cols, ln.split(","), strict=True)) for ln in lines[head + 1:]]
    spring = [r for r in rows if r["series"] == "spring"]
    for r in spring[:: max(1, len(spring) // 5)]:  # (60) in SI: T = G EI1 K^3 d/(2 pi) / (1 - x^2 (1 - G))^2
        d, x = float(r["extension"]) * 1e-3, float(r["extension"]) * 1e-3 * CURV / (2 * math.pi)
        T = GAMMA * EI1 * CURV**3 * d / (2 * math.pi) / (1 - x * x * (1 - GAMMA)) ** 2
        assert float(r["T"]) == pytest.approx(T, rel=1e-9)
    rc, _, err = run(capsys, "figures", "--out", str(tmp_path), "--tension", "3")
    assert rc == 2 and "material" in err
