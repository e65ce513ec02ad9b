"""Issue 11 leftovers: the spectrum classification at the top level, and ``tendril perversion``
when the self-intersection search cannot be done."""

import json

import pytest

import tendril
from tendril import ConvergenceError, Status
from tendril.cli import main
from tendril.helices import equilibria
from tendril.orbits.perversion import Perversion


@pytest.mark.parametrize("name", ["spectrum_transitions", "spectrum_ranges"])
def test_spectrum_names_at_top_level(name):
    assert name in tendril.__all__
    assert name in dir(tendril)
    assert getattr(tendril, name) is getattr(equilibria, name)


def test_top_level_spectrum_ranges_cover_the_transitions():
    # docs/errata.md item 9: one or three transitions in (0, K^2/Gamma), 'real' just below K^2/Gamma;
    # the ranges between them cover (0, K^2/Gamma) without gaps
    rod = tendril.Rod(K=1.0, Lambda=1.0, Gamma=0.75)
    transitions = tendril.spectrum_transitions(rod)
    ranges = tendril.spectrum_ranges(rod)
    assert len(transitions) in (1, 3)
    assert len(ranges) == len(transitions) + 1
    assert ranges[0].spectrum == "real"
    assert ranges[0].tension[1] == pytest.approx(rod.K**2 / rod.Gamma, rel=1e-14)
    assert ranges[-1].tension[0] == 0.0
    for hi, lo in zip(ranges[:-1], ranges[1:], strict=True):
        assert hi.tension[0] == lo.tension[1]


@pytest.fixture
def no_self_intersection(monkeypatch):
    """Make the self-intersection search fail as it does for a core too long to integrate over."""
    why = "the self-intersection search was not done: the window is too long (test)"

    def fail(self):
        raise ConvergenceError(why, Status.TOLERANCE_NOT_MET)

    monkeypatch.setattr(Perversion, "self_intersection", property(fail))
    return why


def test_perversion_cli_prints_not_computed(capsys, no_self_intersection):
    rc = main(["perversion", "--tension", "0.5"])
    out = capsys.readouterr().out
    assert rc == 0
    line = next(ln for ln in out.splitlines() if "self-intersection" in ln)
    assert f"not computed ({no_self_intersection})" in line
    assert "curvature" in out  # the rest of the summary is there


def test_perversion_cli_json_gives_null_with_reason(capsys, no_self_intersection):
    rc = main(["perversion", "--tension", "0.5", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert doc["self_intersection"] is None
    assert doc["null_reasons"]["self_intersection"] == f"not computed ({no_self_intersection})"
