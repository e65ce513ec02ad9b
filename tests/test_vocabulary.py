"""One vocabulary: a perversion's keys are the same in to_dict(), the family table and its CSV
header, the CLI --json and the saved JSON; JSON has no NaN/Infinity tokens; results are immutable."""

import csv
import json
import math

import numpy as np
import pytest

from tendril import Rod, asymptotic_helix, perversion_family, solve_perversion
from tendril.cli import main
from tendril.orbits.vocabulary import FAMILY_COLUMNS, LABELS

ROD = Rod()


def _leaves(doc: dict) -> dict:
    return {k: v for sec in ("parameters", "helix", "summary", "diagnostics") for k, v in doc[sec].items()}


@pytest.fixture(scope="module")
def pv():
    return solve_perversion(ROD, mu=-0.1, method="shooting")


def test_to_dict_table_csv_and_cli_share_the_keys(pv, tmp_path, capsys):
    doc = pv.to_dict()
    leaves = _leaves(doc)
    assert set(FAMILY_COLUMNS) <= set(leaves) and set(leaves) <= set(LABELS)
    text = json.dumps(doc, allow_nan=False)  # no NaN/Infinity tokens
    assert leaves["error_estimate"] is None and "error_estimate" in doc["null_reasons"]
    fam = perversion_family(ROD, [pv.tension])
    row = {k: fam.table[k][0] for k in FAMILY_COLUMNS}
    for k in FAMILY_COLUMNS:  # same quantity, same name, same value (time and iterations are per solve)
        if k not in ("time_s", "iterations", "error_estimate", "method"):
            assert row[k] == pytest.approx(float(leaves[k]), rel=1e-9, abs=1e-12), k  # bool flags: 0/1
    fam.save(tmp_path / "f.csv")
    with open(tmp_path / "f.csv") as f:
        assert tuple(next(csv.reader(f))) == FAMILY_COLUMNS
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


def test_solve_perversion_throw_false_returns_the_failure():
    from tendril import ConvergenceError, Status
    from tendril.continuation import Failure

    with pytest.raises(ConvergenceError) as err:  # shooting cannot resolve the label far above T*
        solve_perversion(ROD, kappa=0.03, method="shooting")
    got = solve_perversion(ROD, kappa=0.03, method="shooting", throw=False)
    assert isinstance(got, Failure) and got.status is err.value.status is Status.TOLERANCE_NOT_MET
    assert "collocation" in got.reason and got.value == pytest.approx(asymptotic_helix(ROD, kappa=0.03).tension)


def test_connection_and_chain_summaries_use_the_vocabulary():
    from tendril.connections import find_connections
    from tendril.periodic import periodic_chain

    c = find_connections(ROD, mu=-0.1, max_crossings=1)[0]
    rows = dict(c.summary())
    assert rows["tension T"] == pytest.approx(c.tension) and "first-integral drift" in rows
    ch = periodic_chain(ROD, mu=-0.1, period=30.0)
    assert dict(ch.summary())["tension T"] == pytest.approx(ch.tension)
    json.dumps(c.to_dict(contact=True), allow_nan=False)
    json.dumps(ch.to_dict(), allow_nan=False)
