"""The README's main job: the perversion at the paper's defaults, its summary, picture and data."""

import csv
import json

import pytest

from tendril.cli import main


def test_main_job_writes_summary_picture_and_data(tmp_path, capsys, perversion_ref):
    pytest.importorskip("matplotlib")
    assert main(["perversion", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Perversion at T = 1.11239322566" in out
    for name in ("perversion.png", "perversion.pdf", "perversion_orbit.csv", "perversion_centerline.csv"):
        assert (tmp_path / name).stat().st_size > 1000, name
    assert (tmp_path / "perversion.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "perversion.pdf").read_bytes()[:5] == b"%PDF-"
    doc = json.loads((tmp_path / "perversion.json").read_text())
    assert doc["tendril_version"]
    with open(tmp_path / "perversion_orbit.csv") as f:
        rows = list(csv.DictReader(f))
    mid = min(rows, key=lambda r: abs(float(r["s"])))  # the symmetry point s = 0 is on the grid
    assert float(mid["s"]) == pytest.approx(0.0, abs=1e-12)
    assert float(mid["kappa1"]) == pytest.approx(perversion_ref["symmetry_point"]["kappa1"], abs=1e-8)
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind
