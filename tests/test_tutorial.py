"""The tutorial (docs/tutorial.md) runs as written, its blocks in order in one namespace, in a scratch
folder, and so do its command lines; the quantities it reports are checked against closed forms in
SI units and against independent computations (the smooth width against the orbit's own tail, the
cheap self-intersection flag against the full search)."""

import math
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from tendril import Rod, solve_perversion
from tendril.cli import main
from tendril.geometry.thickness import core_self_intersects, first_self_intersection

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
TEXT = TUTORIAL.read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", TEXT, flags=re.S)
COMMANDS = [ln for b in re.findall(r"```sh\n(.*?)```", TEXT, flags=re.S) for ln in b.splitlines() if ln.strip()]

E, NU, WIRE, CURV = 200e9, 0.3, 0.5e-3, 200.0


@pytest.fixture(scope="module")
def tutorial(tmp_path_factory):
    pytest.importorskip("matplotlib")
    import os

    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("tutorial"))
    try:
        ns: dict = {}
        for code in BLOCKS:
            exec(compile(code, str(TUTORIAL), "exec"), ns)
        ns["_files"] = sorted(p.name for p in Path("cord").iterdir())
    finally:
        os.chdir(here)
    return ns


@pytest.mark.slow
def test_tutorial_runs_and_makes_its_figures(tutorial):
    assert len(BLOCKS) >= 6
    assert tutorial["_files"] == ["perversion.pdf", "perversion.png", "width.png"]
    for name in ("tutorial_perversion.png", "tutorial_width.png"):  # the pictures it shows are in the gallery
        assert (TUTORIAL.parent / "gallery" / name).stat().st_size > 10_000


@pytest.mark.slow
def test_tutorial_numbers_against_closed_forms_in_si(tutorial):
    EI1, G = E * math.pi * WIRE**4 / 64, 1 / (1 + NU)
    for T, R, P in zip(tutorial["T"], tutorial["rod"].si(tutorial["h"].radius, "length"),
                       tutorial["rod"].si(tutorial["h"].pitch, "length"), strict=True):
        # (52) in SI: [K - kappa(1 - G)]^3 (K - kappa) = (G T/EI1)^2 with K in 1/m
        k = brentq(lambda k, T=T: (CURV - k * (1 - G)) ** 3 * (CURV - k) - (G * T / EI1) ** 2, 0, CURV, xtol=1e-12)
        tau = math.sqrt(k * (CURV - k) / G)
        assert R == pytest.approx(k / (k * k + tau * tau), rel=1e-9)
        assert P == pytest.approx(2 * math.pi * tau / (k * k + tau * tau), rel=1e-9)
    assert tutorial["k_turn"] == pytest.approx(G * EI1 * CURV**3 / (2 * math.pi), rel=1e-12)  # dT/dd of (60)
    assert tutorial["rod"].si(tutorial["rod"].critical_tension, "force") == pytest.approx(EI1 * CURV**2 / G)
    assert 4.5 < tutorial["touch"] < 5.0  # between the bracket's ends: the wire fits at 5 N, not at 4.5 N


@pytest.mark.slow
@pytest.mark.parametrize("line", COMMANDS, ids=[ln.split()[1] for ln in COMMANDS])
def test_tutorial_commands_run(line, tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(line)
    assert argv[0] == "tendril" and main(argv[1:] + (["--quiet"] if argv[1] in ("family", "figures") else [])) == 0
    out = capsys.readouterr().out
    assert ("unit" in out or "[s]" in out) and re.search(r"\b(N|mm)\b", out)  # SI units printed


@pytest.mark.parametrize("kappa", [0.1, 0.19, 0.5])
def test_width_smooth_is_the_envelope_of_the_tail(kappa):
    """The decay-rate width: beyond the core the deviation |X(u) - X+| stays under the envelope
    thr exp(sigma (u + width_smooth/2)) (thr = 1 % of |X+ - X-|) and touches it once per half
    oscillation; evaluated on the orbit (its linear tail), not from the eigen-decomposition."""
    pv = solve_perversion(Rod(), kappa=kappa)
    h = pv.helix
    assert h.spectrum == "complex"
    sigma, nu = h.rates
    thr = 0.01 * np.linalg.norm(h.state - h.state_minus)
    u = np.linspace(-pv.s_core - 3 * 2 * math.pi / nu, -pv.s_core, 6001)
    ratio = np.linalg.norm(pv.deviation(u), axis=1) / (thr * np.exp(sigma * (u + 0.5 * pv.width_smooth)))
    assert ratio.max() <= 1 + 1e-7 and ratio.max() >= 0.999
    assert pv.width_smooth == pytest.approx(pv.width, rel=0.15)  # the same 1 % level, without the steps


def test_width_smooth_has_no_steps():
    ks = np.linspace(0.15, 0.6, 46)
    w = np.array([solve_perversion(Rod(), kappa=k).width_smooth for k in ks])
    d2 = np.abs(np.diff(w, 2))  # a smooth curve on a uniform grid: second differences O(h^2)
    assert d2.max() < 0.05, d2.max()


@pytest.mark.parametrize("rod", [Rod(), Rod(Lambda=0.5, Gamma=0.6), Rod(Lambda=2.0, Gamma=1.2)], ids=str)
def test_cheap_self_intersection_flag_matches_the_full_search(rod):
    for k in np.linspace(0.9, 0.99, 10):
        pv = solve_perversion(rod, kappa=k)
        assert core_self_intersects(pv) == (pv.self_intersection is not None), k
        if core_self_intersects(pv):  # the crossing is at a symmetric pair (mirror symmetry, docs/numerics.md)
            si = first_self_intersection(pv)
            assert si.s1 == pytest.approx(-si.s2, abs=1e-6)
