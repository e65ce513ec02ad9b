"""One vocabulary: a perversion's keys are the same in to_dict(), the family table and its CSV
header, the CLI --json and the saved JSON; JSON has no NaN/Infinity tokens; results are immutable."""

import csv
import json
import math

import numpy as np
import pytest

from tendril import Rod, asymptotic_helix, perversion_family, solve_perversion
from tendril.cli import main
from tendril.orbits.vocabulary import LABELS, TABLE_COLUMNS

ROD = Rod()


def _leaves(doc: dict) -> dict:
    return {k: v for sec in ("parameters", "helix", "summary", "diagnostics") for k, v in doc[sec].items()}


@pytest.fixture(scope="module")
def pv():
    return solve_perversion(ROD, mu=-0.1, method="shooting")


def test_to_dict_table_csv_and_cli_share_the_keys(pv, tmp_path, capsys):
    doc = pv.to_dict()
    leaves = _leaves(doc)
    assert set(TABLE_COLUMNS) <= set(leaves) and set(leaves) <= set(LABELS)
    text = json.dumps(doc, allow_nan=False)  # no NaN/Infinity tokens
    assert leaves["error_estimate"] is None and "error_estimate" in doc["null_reasons"]
    fam = perversion_family(ROD, [pv.tension])
    row = {k: fam.table[k][0] for k in TABLE_COLUMNS}
    for k in TABLE_COLUMNS:  # same quantity, same name, same value (time and iterations are per solve)
        if k not in ("time_s", "iterations", "error_estimate", "method"):
            assert row[k] == pytest.approx(leaves[k], rel=1e-9, abs=1e-12), k
    fam.save(tmp_path / "f.csv")
    with open(tmp_path / "f.csv") as f:
        assert tuple(next(csv.reader(f))) == TABLE_COLUMNS
    assert main(["perversion", "--mu", "-0.1", "--method", "shooting", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    saved = json.loads((tmp_path / "perversion.json").read_text())
    assert set(_leaves(out)) == set(leaves) == set(_leaves(saved))
    assert _leaves(out)["kappa1_0"] == pytest.approx(leaves["kappa1_0"], abs=1e-12)
    assert "NaN" not in text and "Infinity" not in (tmp_path / "perversion.json").read_text()


def test_summary_rows_are_the_labels(pv, capsys):
    rows = dict(pv.summary())
    assert rows["kappa1(0)"] == pytest.approx(pv.symmetry_point[3]) and rows["error estimate"] == "n/a (shooting)"
    assert main(["perversion", "--mu", "-0.1", "--method", "shooting"]) == 0
    printed = capsys.readouterr().out
    assert all(label in printed for label in rows)


def test_results_are_immutable_and_compare_by_value(pv):
    h1, h2 = asymptotic_helix(ROD, 0.5), asymptotic_helix(ROD, 0.5)
    assert h1 == h2 and h1 != asymptotic_helix(ROD, 0.6)
    for a in (h1.state, h1.eigenvalues, h1.force, pv.nodes[0]):  # stored arrays are read-only
        with pytest.raises(ValueError):
            a[0] = 0.0
    assert math.isfinite(pv.width) and "Perversion(T=" in repr(pv)
    np.testing.assert_allclose(pv.evaluate(0.0), pv.symmetry_point, rtol=0, atol=1e-13)
