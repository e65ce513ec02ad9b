import json
import subprocess
import sys

import pytest

from tendril.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_helix_json_matches_reference(capsys, statics_ref):
    rc, out, _ = run(capsys, "helix", "--tension", "0.5", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["kappa"] == pytest.approx(statics_ref["asymptotic_helix"][0]["curvature"], rel=1e-9)


def test_table_output(capsys):
    rc, out, _ = run(capsys, "spring", "--extension", "0.5")
    # rounded to 6 digits in the table, with its unit (scaled force EI1/L^2)
    assert rc == 0 and "tension T" in out and "0.0598725" in out and "EI1/L^2" in out


def test_contact_si(capsys):
    rc, out, _ = run(capsys, "contact", "--E", "2e11", "--poisson", "0.3", "--wire-diameter", "1e-3",
                     "--curvature", "10", "--json")
    d = json.loads(out)
    assert rc == 0 and d["active"] == "turn contact" and d["D"] == pytest.approx(0.01)
    assert d["si"]["D"] == pytest.approx(1e-3) and d["units"]["D"] == "m"


@pytest.mark.parametrize("argv,name", [
    (["helix", "--tension", "nan"], "tension"),
    (["helix", "--tension", "inf"], "tension"),
    (["helix", "--tension", "-1"], "tension"),
    (["helix", "--tension", "1.5"], "tension"),
    (["helix", "--K", "-1"], "K"),
    (["helix", "--Gamma", "1.5"], "Gamma"),
    (["spring", "--extension", "7"], "d"),
    (["contact", "--diameter", "0"], "D"),
    (["contact"], "diameter"),
    (["spring", "--fraction", "0.5", "--E", "1e9"], "material"),
])
def test_bad_input_exit_2_one_line(capsys, argv, name):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert err.count("\n") == 1, err
    assert name in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [["helix", "--bogus"], ["nosuchcommand"], ["helix", "--tension", "abc"]])
def test_argparse_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_help_everywhere_and_module_entry():
    for cmd in ([], ["helix"], ["spring"], ["contact"]):
        r = subprocess.run([sys.executable, "-m", "tendril", *cmd, "--help"], capture_output=True, text=True)
        assert r.returncode == 0 and "usage" in r.stdout


def test_import_is_light():
    code = ("import sys, tendril; bad = [m for m in ('matplotlib', 'sympy', 'numba', 'meshio', 'trimesh', 'scipy.integrate', 'scipy.optimize') if m in sys.modules];"
            "print(','.join(bad))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == ""


def test_helix_si_input_against_52_in_si_units(capsys):
    # (52) holds in SI units with T/EI1 (scale invariance with K scaled too, ERRATA 2)
    import math

    from scipy.optimize import brentq

    E, nu, d, K = 2e11, 0.3, 1e-3, 10.0
    EI1, G, T = E * math.pi * d**4 / 64, 1 / 1.3, 0.5
    k = brentq(lambda k: (K - k * (1 - G)) ** 3 * (K - k) - (G * T / EI1) ** 2, 0, K, xtol=1e-14)
    tau = math.sqrt(k * (K - k) / G)
    rc, out, _ = run(capsys, "helix", "--E", str(E), "--poisson", str(nu), "--wire-diameter", str(d),
                     "--curvature", str(K), "--tension", str(T), "--json")
    res = json.loads(out)
    assert rc == 0
    assert res["si"]["radius"] == pytest.approx(k / (k * k + tau * tau), rel=1e-10)
    assert res["si"]["pitch"] == pytest.approx(2 * math.pi * tau / (k * k + tau * tau), rel=1e-10)
    assert res["si"]["T"] == pytest.approx(T, rel=1e-12) and res["units"]["pitch"] == "m"
