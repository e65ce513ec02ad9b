"""Bad input anywhere gets a ParameterError naming the parameter (API), or exit code 2 and one line
(CLI); found by a review sweep over the public entry points."""

import math

import pytest

import tendril as t
from tendril.cli import main


@pytest.fixture(scope="module")
def pv():
    return t.solve_perversion(t.Rod(), 0.5)


@pytest.mark.parametrize("call,name", [
    (lambda pv: pv.evaluate(math.nan), "s = nan"),
    (lambda pv: pv.evaluate("a"), "s = 'a'"),
    (lambda pv: pv.centerline(1e7), "steps"),
    (lambda pv: t.solve_perversion(None, 0.5), "rod = None"),
    (lambda pv: t.asymptotic_helix("rod", 0.5), "rod = 'rod'"),
    (lambda pv: t.contact.critical_diameter(None), "rod = None"),
    (lambda pv: t.Rod.from_material(E=1, poisson=0.3, section="circle", curvature=1), "section"),
    (lambda pv: t.find_connections(t.Rod(), 0.5, max_crossings=2.5), "max_crossings"),
    (lambda pv: t.make_figures("unused", only=[]), "only"),
    (lambda pv: t.make_figures("unused", only="x"), "only"),
    (lambda pv: t.contact.is_admissible(math.inf, 0.1, 0.5), "kappa = inf"),
])
def test_api_bad_input(pv, call, name):
    with pytest.raises(t.ParameterError, match=name):
        call(pv)


@pytest.mark.parametrize("argv,name", [
    (["perversion", "--ds", "0"], "--ds"),
    (["perversion", "--half-length", "-5", "--out", "unused"], "--half-length"),
    (["family", "--tol", "nan", "--quiet"], "--tol"),
    (["spring", "--fraction", "nan"], "--fraction"),
    (["export", "--diameter", "0.1", "--out", "a.vtp", "--sides", "0"], "sides"),
    (["export", "--diameter", "0.1", "--out", "a.vtp", "--length", "1e9"], "length"),
    (["export", "--diameter", "0.1", "--out", "a.vtp", "--format", "stl"], "--format"),
    (["helix", "--tension", "-inf"], "tension"),
    (["helix", "--mu", "-1e3"], "mu"),
    (["contact", "--diameter", "1e-300"], "D = 1e-300"),
])
def test_cli_bad_input_one_line(capsys, argv, name):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err and "Traceback" not in err


def test_cli_negative_numbers_in_scientific_notation(capsys):
    # argparse would take "-1e-10" for an option; tendril reads it as the value of --mu
    assert main(["helix", "--mu", "-1e-10", "--json"]) == 0
    assert '"mu": -1e-10' in capsys.readouterr().out


def test_cli_unwritable_output_is_one_line(capsys):
    assert main(["perversion", "--no-picture", "--out", "/proc/tendril-cannot-write"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write" in err


@pytest.mark.parametrize("call,name", [
    (lambda: t.springs.perversion_spring_fraction_series(math.nan, 0.75), "delta"),
    (lambda: t.springs.perversion_spring_fraction_series(5, 0.75), "delta"),
    (lambda: t.Rod.from_material(E=1, poisson=0.3, section=t.CrossSection.circle(1), curvature=1).si(math.nan, "force"),
     "value"),
    (lambda: t.convergence_study(t.Rod(), [-0.01, -0.02], profile="bogus"), "profile"),
    (lambda: t.periodic_chain(t.Rod(), 0.5, period=50, index=-1), "index"),
])
def test_more_api_bad_input(call, name):
    with pytest.raises(t.ParameterError, match=name):
        call()
