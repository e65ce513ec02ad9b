"""CLI of the clamped rod (issue 9, item 8): ``tendril clamped`` and ``tendril force-extension``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import _finite_bvp as ref
from tendril import CrossSection, Rod
from tendril.cli import main


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_clamped_json_and_files(capsys, tmp_path) -> None:
    rc, out, _ = run(capsys, "clamped", "--turns", "2", "--z", "0.7", "--json", "--out", str(tmp_path), "--no-picture")
    assert rc == 0
    doc = json.loads(out)
    L = 4 * math.pi
    assert doc["z"] == pytest.approx(0.7 * L, abs=1e-9) and doc["perversions"] == 1
    assert doc["index_displacement"] == 0
    # the state solves the independent solve_bvp equations at that z (handed to it as a guess)
    from tendril.finite import ClampedRod, solve_clamped

    m = solve_clamped(ClampedRod(Rod(), turns=2), z=0.7 * L)
    s = np.linspace(0.0, L, 300)
    D, X = m.frame(s), m.state(s)
    mom = np.einsum("nij,nj->ni", D, np.stack([X[:, 10] - 1.0, X[:, 11], 0.75 * X[:, 12]], axis=1))
    y = np.concatenate([X[:, 0:3].T, D[:, :, 0].T, D[:, :, 1].T, D[:, :, 2].T, mom.T])
    sol = ref.solve(1.0, 1.0, 0.75, L, z=0.7 * L, guess=(s, y, m.end_reactions()["force_L"]), tol=1e-9)
    assert doc["T"] == pytest.approx(sol.tension, abs=1e-7)
    data = np.loadtxt(tmp_path / "clamped_state.csv", delimiter=",", skiprows=1)
    assert data[0, 1:4] == pytest.approx([0, 0, 0], abs=1e-12) and data[-1, 3] == pytest.approx(0.7 * L, abs=1e-9)
    assert json.loads((tmp_path / "clamped.json").read_text())["T"] == doc["T"]


def test_clamped_si_input(capsys) -> None:
    """SI: a steel wire of 1 mm diameter and ring radius 1 cm, 0.1 m long; the tension comes in N."""
    E, nu, d, c, length = 2e11, 0.3, 1e-3, 100.0, 0.1
    rc, out, _ = run(capsys, "clamped", "--E", str(E), "--poisson", str(nu), "--wire-diameter", str(d),
                     "--curvature", str(c), "--length", str(length), "--z", "0.8", "--json")
    assert rc == 0
    doc = json.loads(out)
    rod = Rod.from_material(E=E, poisson=nu, section=CrossSection.circle(d), curvature=c)
    assert doc["L"] == pytest.approx(rod.scales.from_si(length, "length"), rel=1e-12)
    assert doc["turns"] == pytest.approx(length * c / (2 * math.pi), rel=1e-12)
    EI = E * math.pi * d**4 / 64
    assert doc["si"]["T"] == pytest.approx(doc["T"] * EI * c**2, rel=1e-9)  # force unit EI1 K^2


@pytest.mark.parametrize("argv", [
    ["clamped", "--turns", "2", "--z", "1.5"],
    ["clamped", "--turns", "-1"],
    ["clamped", "--turns", "2", "--z", "0.5", "--z-abs", "3"],
    ["clamped", "--length", "0"],
    ["force-extension", "--turns", "2", "--rotation", "0.2", "--out", "x"],
    ["force-extension", "--turns", "2", "--z-min", "1.2", "--out", "x"],
    ["force-extension", "--turns", "2", "--loop", "--rotation", "0.1", "--z", "0.5", "--out", "x"],
    ["force-extension", "--turns", "3", "--end-rotation", "-1.5", "--out", "x"],
    ["force-extension", "--turns", "3", "--loop", "--end-rotation", "-1.5", "--out", "x"],
    ["force-extension", "--turns", "3", "--loop", "--loop-range", "0.9", "0.6", "--out", "x"],
    ["force-extension", "--turns", "3", "--loop", "--end-rotation", "-1.5", "--loop-range", "0.6", "1.0", "--out", "x"],
    ["force-extension", "--turns", "3", "--loop-range", "0.6", "0.9", "--out", "x"],
    ["force-extension", "--turns", "3", "--loop", "--loop-steps", "1", "--out", "x"],
    ["force-extension", "--turns", "3", "--rotation", "0.2", "--z", "0.5", "--end-rotation", "1", "--out", "x"],
])
def test_bad_input_exit_2_one_line(capsys, argv) -> None:
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "error" in err


@pytest.mark.slow
def test_force_extension_files(capsys, tmp_path) -> None:
    rc, out, _ = run(capsys, "force-extension", "--turns", "2", "--perversions", "1", "--z-min", "0.6",
                     "--out", str(tmp_path), "--json")
    assert rc == 0
    doc = json.loads(out)
    t = doc["branch"]["table"]
    assert {"z", "tension", "torque", "energy", "perversions", "index_displacement", "index_force"} <= set(t)
    lines = (tmp_path / "force_extension.csv").read_text().splitlines()
    assert lines[0].startswith("z,tension") and lines[0].endswith(",status") and len(lines) == len(t["z"]) + 1
    assert (tmp_path / "force_extension.png").stat().st_size > 10_000
    Tc = ref.critical_tensions(1.0, 1.0, 0.75, 4 * math.pi, 1)[0][0]
    bp = [sp for sp in doc["branch"]["special_points"] if sp["kind"] == "branch_point"]
    assert bp[0]["test_value"] == pytest.approx(Tc, abs=1e-8)


@pytest.mark.slow
def test_force_extension_twisted_loop(capsys, tmp_path) -> None:
    """``--loop --end-rotation -1.5 --loop-range 0.6 0.9`` on a 3-turn rod: the loop has the two jumps
    of tests/test_finite_hysteresis.py, one each way, at the fold z/L = 0.80266 (checked there
    against the independent solver's z(T)) and the branch point z/L = 0.73339; the branches drawn
    cover the loop."""
    rc, out, _ = run(capsys, "force-extension", "--turns", "3", "--loop", "--end-rotation", "-1.5", "--loop-range",
                     "0.6", "0.9", "--loop-steps", "4", "--out", str(tmp_path), "--json")
    assert rc == 0
    doc = json.loads(out)
    L = 6 * math.pi
    jumps = doc["loop"]["transitions"]
    assert [(j["from_perversions"], j["to_perversions"]) for j in jumps] == [(1, 0), (0, 1)]
    assert [j["z"] / L for j in jumps] == pytest.approx([0.80266, 0.73339], abs=1e-5)
    assert all(j["energy_drop"] > 0 for j in jumps) and doc["loop"]["rotation"] == doc["end_rotation"] == -1.5
    assert (tmp_path / "force_extension.png").stat().st_size > 20_000
    t = doc["branch"]["table"]
    assert min(t["z"]) < 0.6 * L and max(t["z"]) > 0.9 * L
    folds = [sp["parameter"] / L for sp in doc["branch"]["special_points"] if sp["kind"] == "fold"]
    assert min(abs(f - 0.80266) for f in folds) < 1e-5  # the loading jump is at a fold of the branches drawn
