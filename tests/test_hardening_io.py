"""Issue 11, input/output hardening: the numba cache when it is read-only or corrupt, numba missing,
size caps before any work, ranges of every numeric knob, standard JSON, interrupts, hangs,
booleans and strings refused, empty output paths.

The numba tests run a copy of the package in a subprocess.  Read-only folders only stop a process
that obeys file permissions: run as root, the child drops every capability first
(``setpriv --bounding-set=-all --inh-caps=-all``: uid 0 without CAP_DAC_OVERRIDE is refused
writes to a 0555 folder), as an ordinary user it runs as is.  With HOME=/nonexistent,
XDG_CACHE_HOME and Python's temporary folder pointed at read-only folders, nothing is writable.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import tendril as t
from _permissions import obeys_permissions
from tendril import ParameterError
from tendril._validate import check_choice, check_int, check_real
from tendril.cli import main
from tendril.geometry import export as gexport
from tendril.geometry import frame, mesh, thickness
from tendril.normal_forms import zeta3 as Z3

SRC = Path(t.__file__).resolve().parent
HAVE_NUMBA = importlib.util.find_spec("numba") is not None

# A kernel call with a hand-computed result: dev_rhs at X* = 0, W = (F, kappa) = (1, 2, 3, 0, 0, 0),
# p = (K, Lambda, Gamma, tau0) = (1, 1, 0.75, 0): with kappa = 0 eqs. (26)-(31) leave
# kappa1' = F2 = 2 and kappa2' = -F1/Lambda = -1.  jac_dev at X = 0: d kappa1'/d F2 = 1,
# d kappa2'/d F1 = -1/Lambda, d kappa2'/d kappa3 = K/Lambda, d kappa3'/d kappa2 = -K/Gamma.
PROBE = """
import json, sys, tempfile
if sys.argv[1] != "-":
    tempfile.tempdir = sys.argv[1]
if sys.argv[2] == "no-numba":
    sys.modules["numba"] = None
import numpy as np
import tendril
from tendril.numerics import kernels as k
if sys.argv[2] == "off":
    k.HAVE_NUMBA = False
assert tendril.__file__.startswith(sys.argv[3]), tendril.__file__
out = np.zeros(6)
k.dev_rhs(np.array([1.0, 2, 3, 0, 0, 0]), np.zeros(6), np.array([1.0, 1, 0.75, 0]), 0, out)
res = {"dev_rhs": out.tolist()}
if "jac" in sys.argv[4:]:
    J = np.zeros((6, 6))
    k.jac_dev(np.zeros(6), np.zeros(6), np.array([1.0, 1, 0.75, 0]), J)
    res["jac"] = [J[3, 1], J[4, 0], J[4, 5], J[5, 4]]
if hasattr(k.dev_rhs, "stats"):
    st = k.dev_rhs.stats
    res["hits"], res["misses"] = sum(st.cache_hits.values()), sum(st.cache_misses.values())
print(json.dumps(res))
"""
DEV_RHS = [0.0, 0.0, 0.0, 2.0, -1.0, 0.0]
JAC = [1.0, -1.0, 1.0, -1.0 / 0.75]


def _copy_package(root: Path) -> Path:
    site = root / "site"
    shutil.copytree(SRC, site / "tendril", ignore=shutil.ignore_patterns("__pycache__"))
    (root / "probe.py").write_text(PROBE)
    return site


def _run(root: Path, site: Path, tempdir: str, mode: str = "numba", *extra: str,
         prefix: list[str] | None = None, env: dict[str, str] | None = None) -> tuple[int, dict, str]:
    e = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    e |= {"PYTHONPATH": str(site), "HOME": "/nonexistent", "XDG_CACHE_HOME": str(root / "ro"),
          "PYTHONDONTWRITEBYTECODE": "1"} | (env or {})
    r = subprocess.run([*(prefix or []), sys.executable, str(root / "probe.py"), tempdir, mode,
                        str(site / "tendril"), *extra], capture_output=True, text=True, env=e, timeout=300)
    out = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else {}
    return r.returncode, out, r.stderr


def _set_writable(path: Path, writable: bool) -> None:
    for p in [path, *path.rglob("*")]:
        mode = p.stat().st_mode
        p.chmod(mode | stat.S_IWUSR if writable else mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")


@pytest.fixture(scope="module")
def read_only_install(tmp_path_factory):
    """A copy of the package with a pre-built cache for dev_rhs only, then made read-only."""
    prefix = obeys_permissions()
    if prefix is None:
        pytest.skip("cannot run a child that obeys file permissions here (root without setpriv)")
    root = tmp_path_factory.mktemp("ro-install")
    root.chmod(0o755)
    site = _copy_package(root)
    rc, out, err = _run(root, site, "-", env={"XDG_CACHE_HOME": str(root / "user-cache")})
    assert rc == 0, err
    assert any(site.glob("tendril/numerics/kernels/__pycache__/system.dev_rhs-*.nbi"))
    (root / "ro").mkdir()
    _set_writable(site, False)
    (root / "ro").chmod(0o555)
    yield root, site, prefix
    _set_writable(site, True)
    (root / "ro").chmod(0o755)


@needs_numba
def test_read_only_install_uses_its_prebuilt_cache(read_only_install):
    # before: RuntimeError: cannot cache function 'dev_rhs': no locator available
    root, site, prefix = read_only_install
    rc, out, err = _run(root, site, str(root / "ro"), prefix=prefix)
    assert rc == 0, err
    assert out["dev_rhs"] == DEV_RHS
    assert (out["hits"], out["misses"]) == (1, 0)  # loaded, not compiled
    assert err == ""


@needs_numba
def test_read_only_install_compiles_what_it_lacks_in_memory_with_one_line(read_only_install):
    root, site, prefix = read_only_install
    rc, out, err = _run(root, site, str(root / "ro"), "numba", "jac", prefix=prefix)
    assert rc == 0, err
    assert out["dev_rhs"] == DEV_RHS and out["jac"] == pytest.approx(JAC, rel=1e-15)
    assert err.count("\n") == 1 and "in memory" in err and "NUMBA_CACHE_DIR" in err


@needs_numba
def test_read_only_install_without_any_cache_compiles_in_memory(tmp_path):
    prefix = obeys_permissions()
    if prefix is None:
        pytest.skip("cannot run a child that obeys file permissions here")
    tmp_path.chmod(0o755)
    site = _copy_package(tmp_path)
    (tmp_path / "ro").mkdir()
    _set_writable(site, False)
    (tmp_path / "ro").chmod(0o555)
    try:
        rc, out, err = _run(tmp_path, site, str(tmp_path / "ro"), prefix=prefix)
    finally:
        _set_writable(site, True)
        (tmp_path / "ro").chmod(0o755)
    assert rc == 0, err
    assert out["dev_rhs"] == DEV_RHS
    assert err.count("\n") == 1 and "in memory" in err


@needs_numba
def test_read_only_install_falls_back_to_a_private_writable_cache(read_only_install, tmp_path):
    root, site, prefix = read_only_install
    tmp_path.chmod(0o755)
    for _ in range(2):
        rc, out, err = _run(root, site, str(tmp_path), "numba", "jac", prefix=prefix)
        assert rc == 0, err
        assert out["jac"] == pytest.approx(JAC, rel=1e-15) and (out["hits"], out["misses"]) == (1, 0)
        assert err == ""
    private = tmp_path / f"tendril-numba-{os.getuid()}"
    assert stat.S_IMODE(private.stat().st_mode) == 0o700
    saved = [p.name for p in private.rglob("*.nbi")]
    assert any(n.startswith("system.jac_dev-") for n in saved)
    assert not any(n.startswith("system.dev_rhs-") for n in saved)  # served by the read-only cache


@needs_numba
def test_private_cache_folder_of_another_owner_is_not_used(read_only_install, tmp_path):
    # a folder someone else could write may hold foreign machine code: it is not trusted
    root, site, prefix = read_only_install
    tmp_path.chmod(0o755)
    private = tmp_path / f"tendril-numba-{os.getuid()}"
    private.mkdir()
    private.chmod(0o777)
    rc, out, err = _run(root, site, str(tmp_path), "numba", "jac", prefix=prefix)
    assert rc == 0, err
    assert out["jac"] == pytest.approx(JAC, rel=1e-15)
    assert "in memory" in err and not list(private.iterdir())


@needs_numba
@pytest.mark.parametrize("damage", ["nbi truncated", "nbi empty", "nbc truncated", "nbc garbage"])
def test_corrupt_cache_is_recompiled_with_one_line(tmp_path, damage):
    site = _copy_package(tmp_path)
    rc, _, err = _run(tmp_path, site, "-")
    assert rc == 0, err
    cache = site / "tendril" / "numerics" / "kernels" / "__pycache__"
    kind = damage[:3]
    (victim,) = cache.glob(f"system.dev_rhs-*.{'nbi' if kind == 'nbi' else '1.nbc'}")
    data = victim.read_bytes()
    victim.write_bytes({"nbi truncated": data[: len(data) // 2], "nbi empty": b"",
                        "nbc truncated": data[: len(data) // 2], "nbc garbage": b"garbage\n" * 8}[damage])
    rc, out, err = _run(tmp_path, site, "-")  # before: EOFError / UnpicklingError in every run
    assert rc == 0, err
    assert out["dev_rhs"] == DEV_RHS and out["misses"] == 1
    assert err.count("\n") == 1 and "could not be read" in err and "recompiling" in err
    rc, out, err = _run(tmp_path, site, "-")  # repaired: loaded, silent
    assert rc == 0 and (out["hits"], out["misses"]) == (1, 0) and err == ""


def test_without_numba_one_line_says_so(tmp_path):
    site = _copy_package(tmp_path)
    rc, out, err = _run(tmp_path, site, "-", "no-numba", "jac")
    assert rc == 0, err
    assert out["dev_rhs"] == DEV_RHS and out["jac"] == pytest.approx(JAC, rel=1e-15)
    assert err.count("\n") == 1 and "numba is not installed" in err and "plain Python" in err


def test_numba_switched_off_deliberately_is_silent(tmp_path):
    site = _copy_package(tmp_path)
    rc, out, err = _run(tmp_path, site, "-", "off")
    assert rc == 0 and out["dev_rhs"] == DEV_RHS and err == ""


# ---------------------------------------------------------------------------------- size caps


@pytest.fixture(scope="module")
def helix():
    return t.HelixOrbit(t.Rod(), tension=0.5)


def _fast(call, name: str, limit_s: float = 5.0) -> None:
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=name):
        call()
    assert time.perf_counter() - t0 < limit_s


@pytest.mark.parametrize("call,name", [
    (lambda h: mesh.tube_mesh(h, 0.1, sides=10**6), r"sides = 1000000 .*\[3, 1024\]"),
    (lambda h: mesh.tube_mesh(h, 0.1, rings_per_length=1e6), r"rings_per_length .*10000"),
    (lambda h: mesh.tube_mesh(h, 0.1, s=np.linspace(-10, 10, 200_000), sides=64), "at most 5e"),
    (lambda h: frame.arclength_grid(h, ds=1e-12), r"ds = 1e-12 asks .* at most 4e\+06"),
    (lambda h: frame.arclength_grid(h, half_length=1e300), "at most 4e"),
    (lambda h: frame.rod_shape(h, np.linspace(-1, 1, 5_000_000)), "5000000 arclengths"),
    (lambda h: thickness.max_diameter(h, ds=1e-9), r"ds = 1e-09 asks .* at most 4e\+06"),
    (lambda h: thickness.max_diameter(h, (-1e300, 1e300)), "at most 4e"),
    (lambda h: gexport.export_vtp(h, "unused.vtp", diameter=0.1, points_per_length=1e9),
     "points_per_length"),
    (lambda h: gexport.export_vtp(h, "unused.vtp", diameter=0.1, s=np.linspace(-9, 9, 5_000_000)),
     "5000000 arclengths"),
])
def test_api_size_caps_before_any_work(helix, call, name):
    _fast(lambda: call(helix), name)


def test_cli_export_checks_its_size_before_solving(capsys):
    t0 = time.perf_counter()  # before: 70-97 s of solving and contact search first
    assert main(["export", "--diameter", "0.1", "--out", "unused.stl", "--length", "1e5",
                 "--rings-per-length", "1000", "--sides", "64"]) == 2
    assert time.perf_counter() - t0 < 2.0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--sides asks for" in err and "at most 5e+06" in err


def test_cli_perversion_checks_its_points_before_solving(capsys):
    t0 = time.perf_counter()
    assert main(["perversion", "--out", "unused", "--half-length", "1e5", "--ds", "1e-4", "--no-picture"]) == 2
    assert time.perf_counter() - t0 < 2.0
    assert "--half-length / --ds" in capsys.readouterr().err


# ------------------------------------------------------------------------ ranges of the knobs


@pytest.mark.parametrize("call,name", [
    (lambda h: mesh.tube_mesh(h, 0.1, caps="yes"), "caps"),
    (lambda h: mesh.tube_mesh(h, 0.1, sides=16.0), "sides = 16.0 is not an integer"),
    (lambda h: mesh.tube_mesh(h, 0.1, sides=True), "sides = True"),
    (lambda h: mesh.tube_mesh(h, 0.1, frame=["rmf"]), "frame"),
    (lambda h: mesh.shape_of(h, rings_per_length=0), "rings_per_length = 0"),
    (lambda h: frame.default_half_length(h, turns=1e9), r"turns .*100000"),
    (lambda h: frame.arclength_grid(h, ds=0), "ds = 0"),
    (lambda h: frame.rod_shape(h, [0, 1], max_step=2), "max_step = 2"),
    (lambda h: frame.rod_shape(h, [0, 1], place=1), "place = 1"),
    (lambda h: frame.rod_shape(h, ["0", "1"]), "s = "),
    (lambda h: frame.rod_shape(h, [True, False]), "s = "),
    (lambda h: thickness.max_diameter(h, search_factor=0.5), "search_factor = 0.5"),
    (lambda h: thickness.max_diameter(h, ds=2), "ds = 2"),
    (lambda h: thickness.max_diameter(h, ("0", 5)), r"s_range\[0\] = '0' is text"),
    (lambda h: thickness.first_self_intersection(h, tol=-1), "tol = -1"),
    (lambda h: thickness.double_critical_pairs(frame.rod_shape(h, np.linspace(0, 9, 99)),
                                                          1.0, max_refine=0), "max_refine = 0"),
    (lambda h: gexport.export_obj(h, "unused.obj", diameter=0.1, bogus=1), "bogus"),
    (lambda h: frame.rod_shape(h, [0, 1]).interpolate("a"), "s = 'a'"),
])
def test_geometry_knobs_have_ranges(helix, call, name):
    _fast(lambda: call(helix), name)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("call,name", [
    (lambda: Z3.integrate(-0.2, [0.1, 0, 0], [0, math.nan]), "t must be finite"),  # before: never returned
    (lambda: Z3.integrate(-0.2, [0.1, 0, 0], [0, 1], rtol=0), r"rtol = 0 .*\[1e-13, 0.001\]"),  # hang too
    (lambda: Z3.integrate(-0.2, [0.1, 0, 0], [0, 1e9]), "t spans 1e"),
    (lambda: Z3.integrate(-0.2, [0.1, 0, 0], [1, 1]), "strictly"),
    (lambda: Z3.integrate(-0.2, [0.1, 0], [0, 1]), "state0 has shape"),
    (lambda: Z3.integrate(-0.2, [1e200, 0, 0], [0, 1]), "state0"),
    (lambda: Z3.integrate(math.nan, [0.1, 0, 0], [0, 1]), "psi_tilde = nan"),
    (lambda: Z3.orbits_from(-0.2, 1.0, t_max=1e9), "t_max"),
    (lambda: Z3.orbits_from(-0.2, 1.0, delta=0), "delta = 0"),
    (lambda: Z3.orbits_from(-0.2, math.nan), "x_f = nan"),
    (lambda: Z3.orbits_from(-0.2, 1e300), "x_f"),
    (lambda: Z3.heteroclinic_orbit(-0.1, t_max=-1), "t_max = -1"),
    (lambda: Z3.periodic_orbit(-0.1, (0.9, 0.1), -0.5, 0.5, n=2), "n = 2"),
    (lambda: Z3.periodic_orbit(-0.1, "ab", -0.5, 0.5), "m1 = 'a'"),
    (lambda: Z3.phase_portrait(-0.1, 0.001, n_phi=10**6), "n_phi"),
    (lambda: Z3.phase_portrait(-0.1, 0.001, n_phi=5000, n_x=5000), "n_phi x n_x"),
    (lambda: Z3.phase_portrait(-0.1, 0.001, n_periodic=-1), "n_periodic = -1"),
    (lambda: Z3.classify_level(-0.1, 0.001, rtol=-1), "rtol = -1"),
    (lambda: Z3.to_physical(t.Rod(), math.nan, [0.0], [[0.0, 0, 0]]), "mu = nan"),
    (lambda: Z3.homoclinic_pair(t.Rod(), 0.1), "mu = 0.1"),
])
def test_zeta3_knobs_have_ranges_and_never_hang(call, name):
    _fast(call, name)


@pytest.mark.timeout(60)
def test_zeta3_unbounded_orbit_stops_with_convergence_error():
    t0 = time.perf_counter()  # (0.5, 0.1, 0.5) creeps off to infinity: before, hours of tiny steps
    with pytest.raises(t.ConvergenceError, match="unbounded"):
        Z3.integrate(-0.2, [0.5, 0.1, 0.5], np.linspace(0, 1000, 11))
    assert time.perf_counter() - t0 < 20


def test_zeta3_integrate_follows_a_periodic_orbit():
    # a periodic orbit from the explicit curve (140)-(141), its period by quadrature (not by ODE
    # steps): integrating from its start keeps (m1, m2) and I and returns to the start after one period
    p = -0.1
    orb = Z3.phase_portrait(p, 0.5 * Z3.heteroclinic_level(p)[1], n_periodic=2).periodic[0]
    tr = Z3.integrate(p, orb.xyz[0], np.linspace(0.0, orb.period, 51))
    assert tr.m_drift < 1e-9 and tr.level_drift < 1e-9
    assert np.allclose(tr.xyz[-1], orb.xyz[0], atol=1e-8)
    back = Z3.integrate(p, tr.xyz[-1], np.linspace(orb.period, 0.0, 11))  # decreasing times
    assert np.allclose(back.xyz[-1], orb.xyz[0], atol=1e-8)


def test_symbolic_order_is_capped():
    sym = pytest.importorskip("tendril.normal_forms.symbolic")
    _fast(lambda: sym.derive_section4(40), r"order = 40 .*\[2, 6\]")
    _fast(lambda: sym.derive_section6(6), r"order = 6 .*\[2, 5\]")
    _fast(lambda: sym.derive_section6(3.0), "order = 3.0 is not an integer")


@pytest.mark.timeout(30)
def test_cli_latex_order_is_capped(capsys):
    t0 = time.perf_counter()  # before: order 40 silent for more than 120 s
    assert main(["normal-form", "--latex", "--order", "40"]) == 2
    assert time.perf_counter() - t0 < 5
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--order = 40" in err and "[2, 4]" in err


# ------------------------------------------------------------------ one rule: bool, str refused


@pytest.mark.parametrize("value,text", [(True, "boolean"), (np.bool_(False), "boolean"), ("0.5", "text"),
                                        (b"1", "text"), ([0.5], "not a number"), (np.array([0.5]), "array"),
                                        (10**400, "not finite"), (1 + 2j, "not a number")])
def test_check_real_refuses_bools_and_strings(value, text):
    with pytest.raises(ParameterError, match=f"x = .*{text}"):
        check_real("x", value)


@pytest.mark.parametrize("value", [0.5, 2, np.float32(0.5), np.float64(0.25), np.int64(3), np.array(0.5)])
def test_check_real_accepts_numbers(value):
    assert check_real("x", value) == float(value)


def test_check_int_and_choice():
    assert check_int("n", np.int32(5), lo=1, hi=9) == 5
    for bad in (True, 5.0, "5", None):
        with pytest.raises(ParameterError, match="n = .* not an integer"):
            check_int("n", bad)
    with pytest.raises(ParameterError, match=r"n = 10 is out of range; valid range: integers in \[1, 9\]"):
        check_int("n", 10, lo=1, hi=9)
    with pytest.raises(ParameterError, match="method"):
        check_choice("method", np.array(["auto"]), ("auto",))


def test_api_entry_points_refuse_bools_and_numeric_strings():
    rod = t.Rod()
    for call in (lambda: t.asymptotic_helix(rod, tension=True), lambda: t.asymptotic_helix(rod, tension="0.5"),
                 lambda: t.Rod(K="1"), lambda: t.Rod(Gamma=True)):
        with pytest.raises(ParameterError):
            call()


# --------------------------------------------------------------------------- standard JSON


def _strict(text: str):
    def bad(token):
        raise AssertionError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=bad)


def test_json_text_nulls_non_finite_numbers_with_reasons():
    from tendril._cli.common import json_text

    doc = _strict(json_text({"a": math.nan, "b": [1.0, -math.inf], "c": {"d": np.float64("inf")},
                             "e": complex(1, math.nan), "null_reasons": {"a": "given by the result"}}))
    assert doc["a"] is None and doc["b"] == [1.0, None] and doc["c"] == {"d": None} and doc["e"]["im"] is None
    assert doc["null_reasons"]["a"] == "given by the result"  # a result's own reason wins
    assert set(doc["null_reasons"]) == {"a", "b[1]", "c.d", "e.im"}


def test_every_cli_json_writer_is_strict():
    # a regression (a json.dump(s) without allow_nan=False, i.e. not through json_text) is caught here
    for path in [*sorted((SRC / "_cli").glob("*.py")), SRC / "_io.py", SRC / "cli.py"]:
        text = path.read_text()
        for i in range(text.count("json.dump")):
            call = text.split("json.dump")[i + 1].split("\n\n")[0]
            assert "allow_nan=False" in call, f"{path.name}: json.dump without allow_nan=False"


def test_cli_family_json_file_is_standard(tmp_path, capsys, monkeypatch):
    from tendril.orbits import family

    real = family.Family.to_dict

    def with_nan(self):  # as if to_dict let a NaN through
        return real(self) | {"probe": math.nan}

    monkeypatch.setattr(family.Family, "to_dict", with_nan)
    out = tmp_path / "f.json"
    assert main(["family", "--tensions", "0.4,0.5", "--quiet", "--out", str(out)]) == 0
    doc = _strict(out.read_text())
    assert doc["probe"] is None and "NaN" in doc["null_reasons"]["probe"]


@pytest.mark.parametrize("argv", [["helix", "--json"], ["contact", "--diameter", "0.1", "--json"],
                                  ["normal-form", "--json", "--mu", "-0.05"]])
def test_cli_json_output_is_standard(capsys, argv):
    assert main(argv) == 0
    _strict(capsys.readouterr().out)


# ------------------------------------------------------------------------------- empty paths


@pytest.mark.parametrize("argv", [["perversion", "--out", "", "--no-picture"], ["family", "--n", "3", "--out", ""],
                                  ["export", "--diameter", "0.1", "--format", "vtp", "--helix", "--out", ""],
                                  ["figures", "--out", " ", "--only", "13"]])
def test_cli_empty_out_is_refused(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)  # before: perversion and figures wrote into the current folder
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err and "empty" in err
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_refuses_a_path_without_a_name(tmp_path, monkeypatch):
    from tendril._io import atomic_path

    monkeypatch.chdir(tmp_path)
    with pytest.raises(IsADirectoryError), atomic_path(""):
        pass
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------- interrupts


@pytest.mark.timeout(120)
@pytest.mark.parametrize("sig,code,word", [(signal.SIGTERM, 143, "SIGTERM"), (signal.SIGINT, 130, "SIGINT")])
def test_signal_while_writing_leaves_no_temporary(tmp_path, sig, code, word):
    # a .vtp export streams ~1 s into its hidden temporary .rod.vtp.XXXX.vtp: signal it then
    out = tmp_path / "out"
    out.mkdir()
    p = subprocess.Popen([sys.executable, "-m", "tendril", "export", "--helix", "--diameter", "0.1",
                          "--out", str(out / "rod.vtp"), "--length", "100", "--rings-per-length", "100"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # as in a terminal
    deadline = time.monotonic() + 100
    while p.poll() is None and not any(out.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.002)
    assert p.poll() is None, "the export ended before its temporary file was seen"
    assert [x.name.startswith(".rod.vtp.") for x in out.iterdir()] == [True]
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == code, stderr
    assert stderr.count("\n") == 1 and word in stderr and "Traceback" not in stderr
    assert list(out.iterdir()) == []  # before (SIGTERM): the hidden partial temporary stayed


def test_interrupt_in_process_is_one_line_and_restores_sigterm(capsys, monkeypatch):
    from tendril._cli import helix

    def interrupted(args):
        raise KeyboardInterrupt

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(helix, "run", interrupted)
    assert main(["helix"]) == 130
    assert capsys.readouterr().err.count("\n") == 1
    assert signal.getsignal(signal.SIGTERM) is before


def test_sigterm_in_process_raises_through_the_atomic_writer(tmp_path, capsys, monkeypatch):
    from tendril._cli import helix
    from tendril._io import atomic_path

    def terminated(args):
        with atomic_path(tmp_path / "x.txt") as tmp:
            tmp.write_text("partial")
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler raises before this ends
        return 0

    monkeypatch.setattr(helix, "run", terminated)
    assert main(["helix"]) == 143
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "SIGTERM" in err
    assert list(tmp_path.iterdir()) == []


def test_warnings_are_one_line_on_the_cli(capsys, monkeypatch):
    import warnings

    from tendril._cli import helix

    def warns(args):
        warnings.warn("something to know\nover two lines", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(helix, "run", warns)
    assert main(["helix"]) == 0
    err = capsys.readouterr().err
    assert err == "tendril helix: warning: something to know over two lines\n"
