"""A hysteresis loop of a clamped rod under displacement control (issue 9, items 3-4).

The case: a 3-turn rod (K = 1, Lambda = 1, Gamma = 0.75) whose end clamp is turned by n = -1.5
turns and held there while z varies.  Loading (z up) it keeps its perversion until the branch folds
at z/L = 0.8027 (z turns back, the index goes 0 -> 1) and the rod snaps onto the branch without a
perversion (the twist goes into one helix); unloading, that branch stays stable down to a branch
point at z/L = 0.7334 and the rod snaps back onto a one-perversion state.

Oracles: tests/_finite_bvp.py (solve_bvp in directors, its own equations): the fold is the
largest z of its force-control solutions z(T) (a parabola through three of them), and the landing
states solve its equations; the branch point from a separate palc run with ten times smaller steps;
the lowest-energy stable state among the branches from the straight rod (where it can be computed,
n = 0) as a second landing rule; the energies of the states on both sides of each jump."""

from __future__ import annotations

import numpy as np
import pytest

import _finite_bvp as ref
from tendril import ParameterError, Rod
from tendril.continuation import PALCSettings, palc
from tendril.finite import ClampedEquations, ClampedRod, quasistatic, solve_clamped
from tendril.finite.quasistatic import state_from_frames
from tendril.finite.stability import default_segments, descend, stability

K, LAM, GAM = 1.0, 1.0, 0.75
PROBLEM = ClampedRod(Rod(K, LAM, GAM), turns=3)
L = PROBLEM.L
N_ROT = -1.5
UP = [0.60, 0.76, 0.80, 0.84, 0.86]
DOWN = [0.84, 0.80, 0.76, 0.72]


@pytest.fixture(scope="module")
def loop():
    return quasistatic(PROBLEM, np.array(UP + DOWN) * L, rotation=N_ROT)


def _oracle_guess(m, n: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A solve_bvp guess (x, d1, d2, d3, m; n) from a package solution's geometry and end force."""
    s = np.linspace(0.0, L, n)
    D, X = m.frame(s), m.state(s)
    M = np.stack([X[:, 10] - K, LAM * X[:, 11], GAM * X[:, 12]], axis=1)
    mom = np.einsum("nij,nj->ni", D, M)
    y = np.concatenate([m.centerline(s).T, D[:, :, 0].T, D[:, :, 1].T, D[:, :, 2].T, mom.T])
    return s, y, m.end_reactions()["force_L"]


def test_loop_has_hysteresis(loop) -> None:
    """Between the two jumps loading and unloading pass the same z in different states (one
    perversion up, none down); outside they coincide; one jump each way, at the ends of the window."""
    z = np.round(loop.z / L, 6)
    assert list(loop.jumps) == [3, 8]  # loading reaches 0.84 by a jump, unloading 0.72
    assert [(j.from_perversions, j.to_perversions) for j in loop.transitions] == [(1, 0), (0, 1)]
    z_up, z_down = (j.z / L for j in loop.transitions)
    assert 0.72 < z_down < 0.76 and 0.80 < z_up < 0.84
    for zz in (0.76, 0.80):  # inside the window
        i_up, i_down = np.flatnonzero(z == zz)
        assert loop.perversions[i_up] == 1 and loop.perversions[i_down] == 0
        assert loop.tension[i_up] - loop.tension[i_down] > 0.05
    i_up, i_down = np.flatnonzero(z == 0.84)
    assert loop.tension[i_up] == pytest.approx(loop.tension[i_down], abs=1e-9)
    assert np.all(loop.index == 0) and not loop.jump[0]


def test_loading_jump_is_at_the_fold_of_the_oracle(loop) -> None:
    """The loading jump is where z(T) of the independent solver's force-control solutions peaks."""
    jump = loop.transitions[0]
    assert jump.kind == "fold"
    before = loop.solutions[2]  # z/L = 0.80, on the branch that folds
    guess = _oracle_guess(before)
    dT = 2e-3
    Ts = jump.tension_before + dT * np.array([-1.0, 0.0, 1.0])
    zs = []
    for T in Ts:
        sol = ref.solve(K, LAM, GAM, L, tension=float(T), rotation=N_ROT, guess=guess, tol=1e-9)
        zs.append(sol.z)
        guess = (sol.s, sol.y(sol.s), sol.force)
    a, b, _ = np.polyfit(Ts - Ts[1], zs, 2)
    assert a < 0  # a maximum of z: the fold
    z_fold = zs[1] - b**2 / (4 * a)
    assert jump.z == pytest.approx(z_fold, abs=1e-6 * L)


def test_unloading_jump_is_at_the_branch_point(loop) -> None:
    """The unloading jump is at the branch point of the perversion-free branch, located again by a
    palc run with steps ten times smaller from the state at z/L = 0.76 of the unloading path."""
    jump = loop.transitions[1]
    assert jump.kind == "branch_point"
    eq = ClampedEquations(PROBLEM, "z", rotation=N_ROT)
    s0 = loop.solutions[7]
    assert s0.z / L == pytest.approx(0.76) and s0.perversions == 0
    br = palc(eq.problem_for_continuation(), eq.pack(s0.state), s0.z, direction=-1, throw=False,
              settings=PALCSettings(ds=0.005, ds_max=0.015, max_steps=200, p_min=0.725 * L))
    bps = [sp.parameter for sp in br.points("branch_point")]
    assert len(bps) == 1 and jump.z == pytest.approx(bps[0], abs=1e-7 * L)


def test_jumps_release_energy_and_land_on_stable_equilibria(loop) -> None:
    """Each jump lowers the energy at its z (by more than the descent's noise), changes the end
    force, lands on a state of index 0 that solves the independent equations; the state left was
    stable up to the jump (the last point before it)."""
    for k, j in zip(loop.jumps, loop.transitions, strict=True):
        assert j.energy_drop > 1e-3 and abs(j.force_jump) > 1e-2
        assert j.index_after == 0 and loop.index[k - 1] == 0 and loop.index[k] == 0
    for k in loop.jumps:
        m = loop.solutions[k]
        direct = ref.solve(K, LAM, GAM, L, z=m.z, rotation=N_ROT, guess=_oracle_guess(m), tol=1e-9)
        assert m.tension == pytest.approx(direct.tension, abs=1e-7)
        assert m.energy == pytest.approx(direct.energy, rel=1e-7)


def test_descent_landing_matches_lowest_energy_landing() -> None:
    """From the unstable two-perversion state of the untwisted rod the descent lands on the same
    state as the rule 'lowest-energy stable state of the branches from the straight rod'."""
    start = solve_clamped(PROBLEM, z=0.95 * L, perversions=2)
    path = [0.95 * L, 0.9 * L]
    a = quasistatic(PROBLEM, path, start=start, perversions=2)
    b = quasistatic(PROBLEM, path, start=start, perversions=2, landing="lowest")
    assert list(a.jump) == list(b.jump) == [False, True]
    assert a.tension[1] == pytest.approx(b.tension[1], abs=1e-8)
    assert a.energy[1] == pytest.approx(b.energy[1], rel=1e-10)
    assert a.transitions[0].energy_drop > 0 and a.perversions[1] == 1


def test_descent_from_an_equilibrium_stays_and_polishes_back(loop) -> None:
    """Started on a stable equilibrium, the descent moves only by the discretisation error
    (the discrete multiplier is the end force to O(h^2)), its energies never increase, and the
    guess built from its frames polishes back onto the same solution."""
    sol = loop.solutions[1]  # z/L = 0.76, one perversion
    M = default_segments(sol)
    d = descend(sol.frame(np.linspace(0.0, L, M + 1)), L, PROBLEM.rod)
    assert np.all(np.diff(d.energies) < 0) and d.index == 0 and d.gradient_residual < 1e-7
    assert d.multiplier[2] == pytest.approx(sol.tension, rel=1e-2)
    back = solve_clamped(PROBLEM, z=sol.z, rotation=N_ROT, guess=state_from_frames(d.frames, L, d.multiplier))
    assert back.tension == pytest.approx(sol.tension, abs=1e-9)
    assert stability(back).index_displacement == 0


def test_bad_input() -> None:
    with pytest.raises(ParameterError, match="landing"):
        quasistatic(PROBLEM, [0.7 * L, 0.8 * L], landing="nearest")
    with pytest.raises(ParameterError, match="z_path"):
        quasistatic(PROBLEM, [0.7 * L, L], rotation=N_ROT)
    with pytest.raises(ParameterError, match="rotation"):
        quasistatic(PROBLEM, [0.7 * L, 0.8 * L], rotation=float("nan"))
    with pytest.raises(ParameterError, match="frames"):
        descend(np.zeros((3, 3, 3)), L, PROBLEM.rod)
