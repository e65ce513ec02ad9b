"""Fuzz sweep over the public API and every CLI command: random, extreme and wrong values (NaN,
inf, 1e308, -1, 0, huge integers, booleans, strings, empty) give a result, or a ParameterError /
ConvergenceError (API), or exit code 2 / 3 with exactly one stderr line (CLI): never another
exception, never a traceback, never a hang.

Examples are kept cheap: inputs that legitimately take long (long families, fine meshes, large
--latex orders, the perversion at the ends of the tension range) are left out; CI runs the
derandomised "ci" profile (tests/conftest.py).
"""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tendril as t
from tendril import ConvergenceError, ParameterError
from tendril.cli import COMMANDS, main
from tendril.geometry import frame, mesh, thickness
from tendril.helices import contact, springs
from tendril.normal_forms import zeta3

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: values that are wrong, extreme, or of the wrong type, and a few good ones
ODD = [math.nan, math.inf, -math.inf, 1e308, -1e308, -1, 0, 1e-300, -1e-300, 10**30, 2**63, True, False,
       "0.5", "", "abc", None, [0.5], np.float64("nan"), np.int64(-3), 0.5, 2, 3]
odd = st.one_of(st.sampled_from(ODD), st.floats(allow_nan=True, allow_infinity=True),
                st.integers(-(10**20), 10**20), st.floats(1e-3, 10.0))

#: their command-line spellings, and text argparse must refuse
ODD_TEXT = ["nan", "inf", "-inf", "1e308", "-1e308", "1e400", "-1", "0", "-0", "1e-300", "-1e-300",
            str(10**30), str(2**63), "True", "", " ", "abc", "1,2", "-", "--", "0x10", "0.5", "2", "3"]
text = st.one_of(st.sampled_from(ODD_TEXT), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                 st.integers(-(10**20), 10**20).map(str), st.floats(1e-3, 10.0).map(repr))
#: only wrong or extreme spellings (for options whose good values start long computations)
bad_text = st.sampled_from([v for v in ODD_TEXT if v not in ("0.5", "2", "3")])


def _not_huge(v: str) -> bool:
    try:
        return not 1e250 < float(v) < math.inf
    except ValueError:
        return True


#: without finite values above 1e250 (helices.contact has a known failure there: test_known_bugs_elsewhere)
text_contact = text.filter(_not_huge)


@pytest.fixture(scope="module")
def helix():
    return t.HelixOrbit(t.Rod(), tension=0.5)


def api_ok(call) -> None:
    """``call()`` returns, or raises ParameterError / ConvergenceError; anything else fails."""
    try:
        call()
    except (ParameterError, ConvergenceError):
        pass


def cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse: exit code 2, one line
            code = e.code if isinstance(e.code, int) else 1
    return code, out.getvalue(), err.getvalue()


def cli_ok(argv: list[str]) -> None:
    code, _, err = cli(argv)
    assert "Traceback" not in err, (argv, err)
    assert code in (0, 2, 3), (argv, code, err)
    if code:
        assert err.count("\n") == 1 and err.endswith("\n"), (argv, err)


# ----------------------------------------------------------------------------------------- API


@pytest.mark.timeout(60)
@FAST
@given(v=odd, which=st.sampled_from(["tension", "mu", "kappa", "K", "Lambda", "Gamma", "tau0"]))
def test_api_rod_and_helices(v, which):
    if which in ("tension", "mu", "kappa"):
        api_ok(lambda: t.asymptotic_helix(t.Rod(), **{which: v}))
        api_ok(lambda: t.HelixOrbit(t.Rod(), **{which: v}))
    else:
        api_ok(lambda: t.Rod(**{which: v}))


@pytest.mark.timeout(60)
@FAST
@given(v=odd, which=st.integers(0, 5))
def test_api_springs_and_contact(v, which):
    rod = t.Rod()
    api_ok([lambda: springs.perversion_spring_tension(rod, v), lambda: springs.perversion_spring_extension(rod, v),
            lambda: contact.self_contact_limit(rod, v), lambda: contact.optimal_helix(v),
            lambda: contact.is_admissible(_not_tiny(v), 0.1, 0.5),
            lambda: contact.critical_diameter(t.Rod(Gamma=v))][which])


def _not_tiny(v):
    """``v``, but 0.5 for text and for a positive number below 1e-150 (known failures elsewhere:
    test_known_bugs_elsewhere)."""
    return 0.5 if isinstance(v, str) or (isinstance(v, float) and 0 < v < 1e-150) else v


@pytest.mark.timeout(90)
@FAST
@given(v=odd, which=st.integers(0, 9))
def test_api_geometry(helix, v, which):
    api_ok([lambda: mesh.tube_mesh(helix, v), lambda: mesh.tube_mesh(helix, 0.1, sides=v, rings_per_length=1),
            lambda: mesh.tube_mesh(helix, 0.1, rings_per_length=v if not isinstance(v, (int, float)) or
                                   abs(v) < 50 else 1e9),
            lambda: mesh.tube_mesh(helix, 0.1, caps=v, rings_per_length=1),
            lambda: frame.arclength_grid(helix, ds=v), lambda: frame.arclength_grid(helix, half_length=v),
            lambda: frame.default_half_length(helix, turns=v), lambda: frame.rod_shape(helix, [0.0, v]),
            lambda: thickness.max_diameter(helix, ds=v if not isinstance(v, (int, float)) or abs(v) > 0.02 else 0),
            lambda: frame.rod_shape(helix, [0.0, 1.0], max_step=v)][which])


@pytest.mark.timeout(90)
@FAST
@given(v=odd, which=st.integers(0, 9))
def test_api_zeta3(v, which):
    api_ok([lambda: zeta3.integrate(v, [0.1, 0.0, 0.0], [0.0, 1.0]),
            lambda: zeta3.integrate(-0.1, [0.1, 0.0, 0.0], [0.0, 1.0], rtol=v),
            lambda: zeta3.integrate(-0.1, [0.1, 0.0, 0.0], [0.0, v]),
            lambda: zeta3.integrate(-0.1, [v, 0.1, 0.0], [0.0, 1.0]),
            lambda: zeta3.classify_level(-0.1, v), lambda: zeta3.heteroclinic_level(v),
            lambda: zeta3.fixed_points(v, 0.001), lambda: zeta3.orbits_from(-0.1, v),
            lambda: zeta3.heteroclinic_orbit(-0.1, t_max=v), lambda: zeta3.phase_portrait(-0.1, 0.001, n_phi=v)][which])


# ----------------------------------------------------------------------------------------- CLI


@pytest.mark.timeout(60)
@FAST
@given(v=text, opt=st.sampled_from(["--tension", "--mu", "--kappa", "--K", "--Lambda", "--Gamma", "--E",
                                    "--poisson", "--wire-diameter", "--curvature"]), json=st.booleans())
def test_cli_helix(v, opt, json):
    material = ["--E", "2e11", "--poisson", "0.3", "--wire-diameter", "1e-3", "--curvature", "10"]
    if opt in material:
        i = material.index(opt)
        argv = ["helix", *material[:i + 1], v, *material[i + 2:]]
    else:
        argv = ["helix", opt, v]
    cli_ok(argv + (["--json"] if json else []))


@pytest.mark.timeout(60)
@FAST
@given(v=text, form=st.integers(0, 4))
def test_cli_spring(v, form):
    cli_ok([["spring", "--extension", v], ["spring", "--fraction", v], ["spring", "--tension", v],
            ["spring", "--fraction", "0.5", "--tau0", v], ["spring", "--tension", "0.1", "--Gamma", v]][form])


@pytest.mark.timeout(60)
@FAST
@given(v=text_contact, form=st.integers(0, 2))
def test_cli_contact(v, form):
    cli_ok([["contact", "--diameter", v], ["contact", "--diameter", "0.1", "--Lambda", v],
            ["contact", "--E", "2e11", "--poisson", v, "--wire-diameter", "1e-3", "--curvature", "10"]][form])


@pytest.mark.timeout(90)
@FAST
@given(v=text, form=st.integers(0, 6))
def test_cli_export(tmp_path_factory, v, form):
    out = str(tmp_path_factory.mktemp("export") / "rod")
    base = ["export", "--helix", "--length", "3"]
    cli_ok([[*base, "--diameter", v, "--out", out + ".vtp"],
            [*base, "--diameter", "0.1", "--out", out + ".obj", "--rings-per-length", "2", "--sides", v],
            [*base, "--diameter", "0.1", "--out", out + ".vtp", "--rings-per-length", v],
            ["export", "--helix", "--diameter", "0.1", "--out", out + ".vtp", "--rings-per-length", "1",
             "--length", v if v in ODD_TEXT and v not in ("0.5", "2", "3") else "4"],  # long ones take minutes
            [*base, "--diameter", "0.1", "--out", v],
            [*base, "--diameter", "0.1", "--out", out + ".stl", "--format", v],
            [*base, "--diameter", "0.1", "--out", out + ".stl", "--tension", v, "--rings-per-length", "2"]][form])


@pytest.mark.timeout(120)
@FAST
@given(v=text, form=st.integers(0, 2))
def test_cli_normal_form(v, form):
    cli_ok([["normal-form", "--order", v], ["normal-form", "--mu", v, "--json"],
            ["normal-form", "--latex", "--order", v if v not in ("3",) else "40"]][form])


@pytest.mark.timeout(120)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v=bad_text, form=st.integers(0, 6))
def test_cli_perversion(tmp_path_factory, v, form):
    out = str(tmp_path_factory.mktemp("pv"))
    cli_ok([["perversion", "--tension", v], ["perversion", "--mu", v], ["perversion", "--kappa", v],
            ["perversion", "--tol", v], ["perversion", "--ds", v, "--out", out, "--no-picture", "--half-length", "2"],
            ["perversion", "--half-length", v, "--out", out, "--no-picture"],
            ["perversion", "--method", v]][form])


@pytest.mark.timeout(120)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v=bad_text, form=st.integers(0, 4))
def test_cli_family(tmp_path_factory, v, form):
    out = str(tmp_path_factory.mktemp("fam") / "f.json")
    cli_ok([["family", "--quiet", "--n", v], ["family", "--quiet", "--tensions", v],
            ["family", "--quiet", "--n", "2", "--tol", v], ["family", "--quiet", "--n", "2", "--out", v],
            ["family", "--quiet", "--parameter", "Gamma", "--tension", "0.5", "--values", v, "--out", out]][form])


@pytest.mark.timeout(90)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v=bad_text, form=st.integers(0, 3))
def test_cli_connections(v, form):
    small = ["--n-labels", "16", "--max-crossings", "1", "--resolution", "0.1"]
    cli_ok([["connections", "--max-crossings", v], ["connections", "--n-labels", v],
            ["connections", "--resolution", v], ["connections", *small, "--kind", v]][form])


@pytest.mark.timeout(60)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v=st.sampled_from(["", " ", ",", "abc", "0", "-1", "99999", str(10**30), "13x", "1e3", "nan"]),
       form=st.integers(0, 1))
def test_cli_figures(tmp_path_factory, v, form):
    out = str(tmp_path_factory.mktemp("fig"))
    cli_ok([["figures", "--out", out, "--only", v], ["figures", "--out", v, "--only", "0"]][form])


@pytest.mark.timeout(60)
@pytest.mark.parametrize("command", COMMANDS)
@FAST
@given(v=text, where=st.sampled_from(["--no-such-option", "positional"]))
def test_cli_every_command_refuses_unknown_input(command, v, where):
    name = command.replace("_", "-")
    argv = [name, "--no-such-option", v] if where == "--no-such-option" else [name, "stray-word", v]
    code, _, err = cli(argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, (argv, err)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("case", ["is_admissible(1e-200)", "is_admissible('')", "contact --diameter 1e308"])
def test_found_by_this_sweep_in_contact(case):
    """Found by this sweep, now fixed in tendril.helices.contact: an OverflowError in
    _next_turn_minimum for kappa < 1e-154, a ValueError from is_admissible for text, a
    ZeroDivisionError in self_contact_limit for D = 1e308."""
    if case.startswith("contact"):
        cli_ok(case.split())
    else:
        api_ok(lambda: contact.is_admissible(1e-200 if "1e" in case else "", 0.1, 0.5))
