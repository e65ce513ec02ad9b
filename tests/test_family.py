"""The family of perversions by continuation (issue 3): members are the same orbits a solve from
scratch gives, vary continuously in T, and reproduce the shape facts of NUMERICS.md."""

import json

import numpy as np
import pytest

from tendril import ParameterError, Rod, perversion_family, solve_perversion
from tendril.cli import main
from tendril.family import FAMILY_COLUMNS, continue_family
from tendril.helices import asymptotic_helix, tension_of_kappa

ROD = Rod()


@pytest.fixture(scope="module")
def family():
    return perversion_family(ROD, n=50)


def test_table_layout_and_spacing(family):
    tb = family.table
    assert family.parameter == "tension" and len(family) == 50
    assert set(tb) == set(FAMILY_COLUMNS)
    assert all(len(tb[c]) == 50 for c in FAMILY_COLUMNS)
    assert np.allclose(tb["kappa"], np.linspace(0.02, 0.98, 50), atol=1e-12)
    assert np.allclose(tb["T"], [tension_of_kappa(ROD, k) for k in np.linspace(0.02, 0.98, 50)], rtol=1e-13)
    assert set(tb["method"]) <= {"shooting", "collocation"}


def test_every_member_certified(family):
    tb = family.table
    assert np.max(tb["drift"]) <= 1e-10
    assert np.max(tb["end_distance"]) <= 1e-8
    assert np.max(tb["connection_residual"]) <= 1e-10
    assert np.max(np.abs(tb["total_twist"])) <= 1e-10
    err = tb["error_estimate"][tb["method"] == "collocation"]
    assert np.all(err <= 1e-10)


def test_members_are_the_orbits_found_from_scratch(family):
    for i in (0, 7, 25, 49):
        pv, ref = family[i], solve_perversion(ROD, family.table["T"][i])
        s = np.linspace(-pv.s_core, pv.s_core, 1001)
        assert np.max(np.abs(pv.evaluate(s) - ref.evaluate(s))) <= 1e-8


def test_members_continuous_in_tension():
    """On a fine grid of tensions the symmetry point and the width are smooth functions of T:
    their third differences are small compared with the second (no jump to another connection)."""
    T = np.linspace(0.6, 0.62, 11)
    fam = perversion_family(ROD, T)
    for col in ("kappa1_0", "kappa2_0", "width", "length_excess"):
        v = fam.table[col]
        d1, d3 = np.diff(v), np.diff(v, 3)
        assert np.all(np.sign(d1) == np.sign(d1[0]))
        assert np.max(np.abs(d3)) <= 1e-3 * np.max(np.abs(d1))


def test_shape_facts_of_numerics_notes(family):
    """NUMERICS.md: width smallest (~11.4) near kappa = 0.22; twist density max ~0.68 near 0.66;
    axial length excess positive up to kappa ~ 0.84, largest ~0.575 near 0.51."""
    tb = family.table
    k = tb["kappa"]
    i = np.argmin(tb["width"])
    assert tb["width"][i] == pytest.approx(11.4, abs=0.1) and k[i] == pytest.approx(0.22, abs=0.03)
    j = np.argmax(tb["max_kappa3"])
    assert tb["max_kappa3"][j] == pytest.approx(0.68, abs=0.01) and k[j] == pytest.approx(0.66, abs=0.03)
    m = np.argmax(tb["length_excess"])
    assert tb["length_excess"][m] == pytest.approx(0.575, abs=0.005) and k[m] == pytest.approx(0.51, abs=0.03)
    change = k[np.nonzero(np.diff(np.sign(tb["length_excess"])))[0]]
    assert change.size == 1 and change[0] == pytest.approx(0.84, abs=0.02)


def test_dense_and_compact_members_agree():
    T = [0.5, 0.9, 1.25]
    dense = perversion_family(ROD, T, dense=True)
    compact = perversion_family(ROD, T)
    s = np.linspace(-30, 30, 301)
    for i in range(3):
        assert np.array_equal(dense[i].evaluate(s), compact[i].evaluate(s))
    assert len(compact.members) == 3


def test_given_tensions_keep_their_order_and_progress_is_reported():
    calls = []
    T = [1.2, 0.3, 0.8, 0.3]
    fam = perversion_family(ROD, T, progress=lambda done, total: calls.append((done, total)))
    assert np.array_equal(fam.table["T"], T)
    assert fam.table["width"][1] == fam.table["width"][3]  # a repeated tension is the same member
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_continuation_takes_a_parameter_function():
    """The loop is parameter-agnostic: here the parameter is the asymptotic curvature."""
    ks = [0.3, 0.32, 0.34]
    members = continue_family(np.array(ks), lambda k: (ROD, asymptotic_helix(ROD, kappa=k)))
    assert [m.helix.curvature for m in members] == pytest.approx(ks, abs=1e-14)


def test_save_csv_and_json(tmp_path):
    fam = perversion_family(ROD, n=3)
    assert fam.save(tmp_path / "f.csv") == "csv"
    rows = (tmp_path / "f.csv").read_text().splitlines()
    assert rows[0].split(",") == list(FAMILY_COLUMNS) and len(rows) == 4
    assert fam.save(tmp_path / "f.json") == "json"
    doc = json.loads((tmp_path / "f.json").read_text())
    assert doc["parameter"] == "tension" and doc["table"]["T"] == pytest.approx(fam.table["T"].tolist())
    with pytest.raises(ParameterError, match="extension"):
        fam.save(tmp_path / "f.txt")


@pytest.mark.parametrize("kwargs,name", [
    ({"parameter": "Gamma"}, "parameter"), ({"tensions": [0.5], "n": 3}, "tensions"),
    ({"tensions": [0.5, 2.0]}, "tension"), ({"tensions": []}, "tensions"), ({"n": 1}, "n"), ({"n": 2.5}, "n"),
    ({"method": "bisection"}, "method"),
])
def test_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        perversion_family(ROD, **kwargs)


def test_gamma_outside_perversion_regime():
    with pytest.raises(ParameterError, match="Gamma"):
        perversion_family(Rod(Gamma=1.4), n=3)


def test_cli_family(tmp_path, capsys):
    out = tmp_path / "fam.json"
    assert main(["family", "--n", "4", "--out", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    printed, saved = json.loads(cap.out), json.loads(out.read_text())
    assert printed.keys() == saved.keys() and printed["table"].keys() == saved["table"].keys()  # --json = the file
    assert len(saved["table"]["width"]) == 4 and "4/4" in cap.err  # the progress bar's last frame
    assert main(["family", "--n", "4", "--out", str(tmp_path / "x.txt")]) == 2
    assert ".csv or .json" in capsys.readouterr().err


@pytest.mark.parametrize("parameter,values", [("Gamma", [0.6, 0.7, 0.8, 0.9, 1.0]), ("Lambda", [0.5, 1.0, 1.5, 2.0])])
def test_continuation_in_a_rod_parameter_matches_solutions_from_scratch(parameter, values):
    # second method: each member again from scratch by collocation on the rod with that value
    fam = perversion_family(Rod(), parameter=parameter, values=values, tension=0.5)
    assert fam.parameter == parameter and fam.table[parameter].tolist() == values
    for i, v in enumerate(values):
        ref = solve_perversion(Rod(**{parameter: v}), 0.5, method="collocation")
        assert fam.table["kappa1_0"][i] == pytest.approx(ref.symmetry_point[3], abs=1e-9)
        assert fam.table["width"][i] == pytest.approx(ref.width, rel=1e-8)
        assert fam[i].rod == Rod(**{parameter: v})


@pytest.mark.parametrize("kwargs,name", [
    ({"parameter": "Gamma", "values": [0.6, 1.4], "tension": 0.5}, "Gamma"),
    ({"parameter": "Gamma", "values": [0.6, 0.8]}, "tension"),
    ({"parameter": "Gamma", "values": [0.6, 0.8], "tension": 1.3}, "tension"),
    ({"parameter": "Lambda", "values": [0.5, -1.0], "tension": 0.5}, "Lambda"),
    ({"values": [0.5], "tension": 0.5}, "values"),
])
def test_rod_parameter_family_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        perversion_family(Rod(), **kwargs)
