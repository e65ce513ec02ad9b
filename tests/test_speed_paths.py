"""The paths that make the solver fast (issue 10): what they do, not how fast they are (speed is
measured in benchmarks/perversion.py).  The DOP853 tableau the kernels carry, the steering shots of
Newton's method, the batched label scan (against single shots at a finer tolerance, and when its
first shot runs out of node storage), the progress line before a long solve, the compiled-kernel
cache in the user's cache folder for a read-only installation, the compile message, the
pure-Python fallback, and the memory a family keeps with dense=False."""

from __future__ import annotations

import gc
import json
import math
import os
import shutil
import stat
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import tendril as t
from _permissions import obeys_permissions
from tendril.numerics import shooting as sh
from tendril.numerics.kernels import _dop853_tableau, _jit
from tendril.orbits import perversion as P

SRC = Path(t.__file__).resolve().parent
ROD = t.Rod()


def test_the_tableau_is_scipys():
    from scipy.integrate._ivp import dop853_coefficients as ref

    assert _dop853_tableau.N_STAGES == ref.N_STAGES
    for name in ("A", "B", "C", "E3", "E5", "D"):
        assert np.array_equal(getattr(_dop853_tableau, name), getattr(ref, name)), name


def test_the_returned_shot_is_at_the_requested_tolerance():
    # the steering shots (coarser tolerance) only move the label: the shot returned, whose nodes
    # are the orbit, is the one at rtol (a new shot from its label gives the same nodes)
    helix = t.asymptotic_helix(ROD, mu=-0.1)
    sub = sh.fixed_point_subspaces(ROD, helix)
    chart = sh.make_chart(sub)
    guess = P.solve_perversion(ROD, mu=-0.1)._label + 1e-3
    shot, shots = sh.solve_label(ROD, sub, chart, guess, rtol=1e-12, tol=1e-10, steer=True)
    again = sh.shoot(ROD, sub, chart, shot.label, rtol=1e-12, derivative=False)
    assert np.array_equal(again.s, shot.s) and np.array_equal(again.Y, shot.Y)
    assert abs(shot.G) <= 1e-12 and shots >= 2


@pytest.mark.parametrize("mu", [-0.9, -0.5, -0.1])
def test_the_slope_carried_from_the_steering_shots_is_the_tangent_at_the_root(mu):
    # when steering stops early, the first shot at rtol integrates no tangent: its Newton step uses
    # dF2/dlabel extrapolated from the last two steering tangents (rtol 1e-8), which must match the
    # tangent a shot at the root integrates at rtol 1e-12 (better than the last steering tangent)
    pv = P.solve_perversion(ROD, mu=mu)
    sub = sh.fixed_point_subspaces(ROD, pv.helix)
    chart = sh.make_chart(sub)
    root = pv._label
    a, b = (sh.shoot(ROD, sub, chart, root + d, rtol=1e-8) for d in (2e-2, 2e-4))
    slope, ok = sh._extrapolated_slope((a.label, a.G, a.dG), (b.label, b.G, b.dG), root)
    exact = sh.shoot(ROD, sub, chart, root, rtol=1e-12).dG
    assert ok and abs(slope / exact - 1) <= 1e-4 and abs(slope - exact) < abs(b.dG - exact)


@pytest.mark.parametrize("mu", [-0.9, -0.5, -0.1])
def test_a_scan_agrees_with_single_fine_shots_and_shoots_each_orbit_once(mu):
    # the batched scan (scan tolerance, steps up to SCAN_STEP) against one shot per label at rtol
    # 1e-10 (steps up to 1): the same outcome and side of the crossing (F3 near +T), F2 to the
    # ~1e-4 the scan tolerance leaves (it needs only the sign away from the roots); the label
    # 2 pi is the orbit of label 0, shot once
    helix = t.asymptotic_helix(ROD, mu=mu)
    sub = sh.fixed_point_subspaces(ROD, helix)
    chart = sh.make_chart(sub)
    labels = np.linspace(0.0, 2 * math.pi, 13)
    st, G, F3 = sh._scan_shots(ROD, sub, chart, labels, rtol=sh.scan_rtol(sub), crossing=1)
    fine = [sh.shoot(ROD, sub, chart, x, rtol=1e-10, derivative=False) for x in labels]
    assert st[-1] == st[0] and G[-1] == G[0] and F3[-1] == F3[0]
    assert st.tolist() == [f.status for f in fine]
    assert ((F3 > 0.5 * helix.tension) == np.array([f.X[2] > 0.5 * helix.tension for f in fine])).all()
    assert np.max(np.abs(G - [f.G for f in fine])) <= 1e-4


def test_a_scan_whose_first_shot_runs_out_of_storage_shoots_each_label_alone(monkeypatch):
    # the kernel stops the batch after a first shot that runs out of node storage (status -1 for the
    # labels it left out); the scan then shoots every label on its own, exactly as shoot() does
    helix = t.asymptotic_helix(ROD, mu=-0.5)
    sub = sh.fixed_point_subspaces(ROD, helix)
    chart = sh.make_chart(sub)
    labels = np.linspace(0.5, 2.5, 5)
    out = np.empty((labels.size, 3))
    p = np.array([ROD.K, ROD.Lambda, ROD.Gamma, ROD.tau0])
    sh.kn.shoot_labels(chart.Qu, chart.Au, chart.LT, chart.LinvT, labels, sh.START_DISTANCE, sub.Xs, p, sub.Qc,
                       1e-6, sub.initial_step, sh.SCAN_STEP, 1e4, 1, np.empty(10), np.empty((10, 6)), out)
    assert out[0, 0] == sh.kn.EVENT_MAX_STEPS and (out[1:, 0] == -1).all() and np.isnan(out[1:, 1:]).all()

    class Short(sh._NodeBuffers):  # the default storage holds only 10 nodes (an orbit of ~70 needs more)
        def get(self, n):
            return super().get(10 if n == 50_000 else n)

    monkeypatch.setattr(sh, "_BUFFERS", Short())
    st, G, F3 = sh._scan_shots(ROD, sub, chart, labels, rtol=1e-6, crossing=1)
    single = [sh.shoot(ROD, sub, chart, x, rtol=1e-6, derivative=False) for x in labels]
    assert st.tolist() == [s.status for s in single] == [sh.kn.EVENT_FOUND] * labels.size
    assert G.tolist() == [s.G for s in single] and F3.tolist() == [s.X[2] for s in single]


def test_a_long_solve_says_why_once_before_it_starts(capsys):
    # the half orbit is ln(1/START_DISTANCE)/sigma long, sigma the real part of the unstable pair
    helix = t.asymptotic_helix(ROD, 1e-4)
    sub = sh.fixed_point_subspaces(ROD, helix)
    P._announce_long_solve(helix, sub)
    err = capsys.readouterr().err
    length = math.log(1e9) / helix.rates[0]
    assert err.count("\n") == 1 and err.startswith("tendril: ") and f"~{length:.2g} long" in err
    assert "T = 0.0001" in err


def test_a_short_solve_says_nothing(capsys):
    P.solve_perversion(ROD, mu=-0.1)
    P.solve_perversion(ROD, 0.05)
    assert capsys.readouterr().err == ""


def test_the_compile_message_waits_for_a_long_compilation(monkeypatch, capsys):
    monkeypatch.setattr(_jit, "_COMPILE_NOTE_AFTER_S", 0.05)
    monkeypatch.setattr(_jit, "_NOTED", set())
    note = _jit._CompileNote()
    note.begin("/somewhere")  # a quick compilation: saved before the timer
    note.end()
    note.begin("/somewhere")  # a nested pair still running when the timer goes off
    note.begin("/somewhere")
    note.end()
    assert note.timer is not None
    note.timer.join(5.0)
    note.end()
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"compiling the solver kernels once, ~{_jit.COMPILE_ESTIMATE_S[0]} s" in err and "/somewhere" in err


def test_user_cache_root_follows_xdg(monkeypatch, tmp_path):
    if os.name != "posix" or sys.platform == "darwin":
        pytest.skip("the XDG rule is for Linux and the other Unixes")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert _jit.user_cache_root() == str(tmp_path / "tendril" / "numba")
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/is/ignored")
    assert _jit.user_cache_root() == os.path.join(os.path.expanduser("~"), ".cache", "tendril", "numba")


# ------------------------------------------------------------------ the installed package, in a child

PROBE = """
import json, sys
if sys.argv[1] == "no-numba":
    sys.modules["numba"] = None
if sys.argv[1] == "note-at-once":  # the compile message for this small kernel, at once
    from tendril.numerics.kernels import _jit
    _jit._COMPILE_NOTE_AFTER_S = 0.0
    _jit.ANNOUNCED.add("jac_dev")
import numpy as np
import tendril
from tendril.numerics import kernels as k
assert tendril.__file__.startswith(sys.argv[2]), tendril.__file__
J = np.zeros((6, 6))
res = {}
for _ in range(2):
    k.jac_dev(np.zeros(6), np.zeros(6), np.array([1.0, 1, 0.75, 0]), J)
    out = np.zeros(6)
    k.dev_rhs(np.array([1.0, 2, 3, 0, 0, 0]), np.zeros(6), np.array([1.0, 1, 0.75, 0]), 0, out)
res["jac"] = [J[3, 1], J[4, 0], J[4, 5], J[5, 4]]
res["dev_rhs"] = out.tolist()
if hasattr(k.jac_dev, "stats"):
    st = k.jac_dev.stats
    res["hits"], res["misses"] = sum(st.cache_hits.values()), sum(st.cache_misses.values())
print(json.dumps(res))
"""
# jac_dev at X = 0 by hand from (26)-(31): d kappa1'/d F2 = 1, d kappa2'/d F1 = -1/Lambda,
# d kappa2'/d kappa3 = K/Lambda, d kappa3'/d kappa2 = -K/Gamma; dev_rhs at W = (1, 2, 3, 0, 0, 0):
# kappa1' = F2 = 2, kappa2' = -F1/Lambda = -1
JAC = [1.0, -1.0, 1.0, -1.0 / 0.75]
DEV_RHS = [0.0, 0.0, 0.0, 2.0, -1.0, 0.0]


def _install(root: Path) -> Path:
    site = root / "site"
    shutil.copytree(SRC, site / "tendril", ignore=shutil.ignore_patterns("__pycache__"))
    (root / "probe.py").write_text(PROBE)
    return site


def _run(root: Path, site: Path, mode: str, xdg: Path, prefix: list[str]) -> tuple[int, dict, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env |= {"PYTHONPATH": str(site), "HOME": "/nonexistent", "XDG_CACHE_HOME": str(xdg),
            "PYTHONDONTWRITEBYTECODE": "1"}
    r = subprocess.run([*prefix, sys.executable, str(root / "probe.py"), mode, str(site / "tendril")],
                       capture_output=True, text=True, env=env, timeout=300)
    out = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else {}
    return r.returncode, out, r.stderr


def _read_only(path: Path, on: bool) -> None:
    for p in [path, *path.rglob("*")]:
        mode = p.stat().st_mode
        p.chmod(mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH) if on else mode | stat.S_IWUSR)


def test_read_only_installation_caches_in_the_user_cache_folder(tmp_path):
    prefix = obeys_permissions()
    if prefix is None:
        pytest.skip("cannot run a child that obeys file permissions here (root without setpriv)")
    tmp_path.chmod(0o755)
    site = _install(tmp_path)
    xdg = tmp_path / "xdg"
    xdg.mkdir()
    _read_only(site, True)
    try:
        runs = [_run(tmp_path, site, "note-at-once", xdg, prefix) for _ in range(2)]
    finally:
        _read_only(site, False)
    (rc1, first, err1), (rc2, second, err2) = runs
    assert rc1 == 0 and rc2 == 0, err1 + err2
    assert first["jac"] == pytest.approx(JAC, rel=1e-15) and first["dev_rhs"] == DEV_RHS
    saved = [p.name for p in (xdg / "tendril" / "numba").rglob("*.nbi")]
    assert any(n.startswith("system.jac_dev-") for n in saved), saved
    assert not any((site / "tendril").rglob("*.nbi"))  # nothing beside the read-only sources
    # the first run compiled, and said so in one line naming the folder; the second loads, silently
    assert first["misses"] == 1 and err1.count("\n") == 1 and "compiling the solver kernels once" in err1
    assert str(xdg / "tendril" / "numba") in err1
    assert (second["hits"], second["misses"]) == (1, 0) and err2 == ""


def test_without_numba_the_kernels_run_as_python_and_say_so_once(tmp_path):
    site = _install(tmp_path)
    rc, out, err = _run(tmp_path, site, "no-numba", tmp_path / "xdg", [])
    assert rc == 0, err
    assert out["jac"] == pytest.approx(JAC, rel=1e-15) and out["dev_rhs"] == DEV_RHS
    assert err.count("\n") == 1 and "plain Python" in err and "pip install numba" in err


# ------------------------------------------------------------------ memory


def test_a_family_without_dense_output_keeps_little_more_than_its_table():
    n = 200
    t.perversion_family(ROD, n=20)  # compiled, imported
    gc.collect()
    tracemalloc.start()
    try:
        fam = t.perversion_family(ROD, n=n)
        gc.collect()
        kept = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    assert fam.ok and len(fam) == n
    assert kept / n <= 5e3  # bytes per member: the table row and how to recompute the orbit
    assert fam[n // 2].width == pytest.approx(fam.table["width"][n // 2], rel=1e-12)  # recomputed on demand
