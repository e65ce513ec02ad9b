"""Force-extension branches of the clamped rod (issue 9, item 3) and the independent oracle.

Oracles: tests/_finite_bvp.py (solve_bvp in directors, natural continuation; its own closed forms
are tested first), the closed-form critical tensions of the clamped linear problem, and the
identities dE/dz = T (displacement control) and dE/dn = 2 pi M3 (rotation control)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import _finite_bvp as ref
from tendril import ParameterError, Rod, Status
from tendril.continuation import PALCSettings
from tendril.finite import ClampedRod
from tendril.finite.branches import BRANCH_COLUMNS, force_extension

K, LAM, GAM = 1.0, 1.0, 0.75
ROD = Rod(K, LAM, GAM)


# -- the oracle itself -----------------------------------------------------------------------------
def test_oracle_straight_state() -> None:
    L = 2 * np.pi * 2
    sol = ref.solve(K, LAM, GAM, L, tension=1.5, guess=ref.straight_guess(K, LAM, GAM, L, 1.5), tol=1e-10)
    s = np.linspace(0, L, 50)
    assert np.max(np.abs(sol.centerline(s) - np.outer(s, [0, 0, 1]))) < 1e-10
    assert np.max(np.abs(sol.moment(s) - [-K, 0, 0])) < 1e-10  # the clamps hold the rod straight
    assert sol.energy == pytest.approx(0.5 * K**2 * L, rel=1e-10)


@pytest.mark.parametrize("mode", [1, 2])
def test_oracle_bifurcation_at_closed_form_tension(mode: int) -> None:
    """Near z = L the branch from the j-th mode has T -> T_c,j (clamped-column closed form), linearly in L - z."""
    L = 2 * np.pi * 2
    Tc = ref.critical_tensions(K, LAM, GAM, L, mode)[mode - 1][0]
    T = []
    for d in (1e-4, 2e-4):
        sol = ref.solve(K, LAM, GAM, L, z=L * (1 - d), guess=ref.mode_guess(K, LAM, GAM, L, L * (1 - d), mode=mode),
                        tol=1e-9)
        T.append(sol.tension)
    assert 2 * T[0] - T[1] == pytest.approx(Tc, abs=2e-6)  # linear extrapolation to d = 0


def test_oracle_energy_derivative_is_tension() -> None:
    L = 2 * np.pi * 2
    zs = L * (1 - np.linspace(0.001**0.5, 0.1**0.5, 15) ** 2)
    br = ref.natural_branch(K, LAM, GAM, L, zs)
    a, b, c = (ref.refine(x, 1e-9) for x in br[-3:])
    assert (c.energy - a.energy) / (c.z - a.z) == pytest.approx(b.tension, rel=2e-3)


# -- force_extension ---------------------------------------------------------------------------------
PROBLEM = ClampedRod(ROD, turns=3)
L2 = PROBLEM.L


@pytest.fixture(scope="module")
def diagram():
    return force_extension(PROBLEM, perversions=(1, 2), z_min=0.5)


def _piece(b, mode: int) -> np.ndarray:
    return np.flatnonzero(np.asarray(b.table["mode"]) == mode)


@pytest.mark.slow
def test_table_and_special_points(diagram) -> None:
    b = diagram
    assert b.parameter == "z"
    for k in BRANCH_COLUMNS:
        assert k in b.table
    assert b.ok and len(b) > 30
    Tc = [t for t, _ in ref.critical_tensions(K, LAM, GAM, L2, 2)]
    starts = [int(_piece(b, j)[0]) for j in (1, 2)]
    bps = [sp for sp in b.points("branch_point") if sp.index in starts]
    assert [sp.test_value for sp in bps] == pytest.approx(Tc, abs=1e-8)
    assert [b.table["mode"][sp.index] for sp in bps] == [1, 2]
    ends = b.points("end")
    assert [b.table["z"][sp.index] / L2 for sp in ends] == pytest.approx([0.5, 0.5], abs=1e-9)
    for j in (1, 2):
        i = _piece(b, j)
        assert np.all(np.diff(b.table["z"][i]) < 0)  # no fold on these pieces: z decreases
        assert np.all(b.table["perversions"][i[1:]] == j)


@pytest.mark.slow
def test_straight_rows_index_counts_critical_tensions(diagram) -> None:
    b = diagram
    Tc = [t for t, _ in ref.critical_tensions(K, LAM, GAM, L2, 6)]
    for i in _piece(b, 0):
        T = b.table["tension"][i]
        if min(abs(T - t) for t in Tc) < 1e-9:
            continue  # exactly at a bifurcation
        assert b.table["index_force"][i] == sum(t > T for t in Tc)
        assert b.table["z"][i] == L2 and b.table["index_displacement"][i] == 0


def _guess_from(member, n: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A solve_bvp guess (x, d1, d2, d3, m; n) from a package solution's geometry and end force."""
    s = np.linspace(0.0, L2, n)
    D = member.frame(s)
    X = member.state(s)
    M = np.stack([X[:, 10] - K, LAM * X[:, 11], GAM * X[:, 12]], axis=1)
    m = np.einsum("nij,nj->ni", D, M)
    y = np.concatenate([member.centerline(s).T, D[:, :, 0].T, D[:, :, 1].T, D[:, :, 2].T, m.T])
    return s, y, member.end_reactions()["force_L"]


@pytest.mark.slow
def test_points_solve_the_independent_equations(diagram) -> None:
    """Branch points, handed to solve_bvp (directors, tol 1e-9) as guesses, are its solutions: same
    tension, end force and curvature to 1e-7 (the oracle solves its own equations)."""
    b = diagram
    for j in (1, 2):
        i = _piece(b, j)
        for k in (int(i[len(i) // 3]), int(i[-1])):
            m = b[k]
            direct = ref.solve(K, LAM, GAM, L2, z=m.z, guess=_guess_from(m), tol=1e-9)
            assert m.tension == pytest.approx(direct.tension, abs=1e-7)
            assert m.end_reactions()["force_L"] == pytest.approx(direct.force, abs=1e-7)
            assert m.max_curvature == pytest.approx(direct.max_curvature, abs=1e-6)
            assert m.energy == pytest.approx(direct.energy, rel=1e-7)


@pytest.mark.slow
def test_energy_derivative_is_tension_along_branch(diagram) -> None:
    b = diagram
    for j in (1, 2):
        i = _piece(b, j)[2:]
        z, E, T = (np.asarray(b.table[k])[i] for k in ("z", "energy", "tension"))
        mid = 0.5 * (T[1:] + T[:-1])
        assert np.diff(E) / np.diff(z) == pytest.approx(mid, rel=2e-2, abs=2e-3)


@pytest.mark.slow
def test_stability_changes_only_at_special_points(diagram) -> None:
    """Along the two-perversion branch the displacement-control index changes where palc found a
    branch point or a fold, and nowhere else; the one-perversion branch is stable."""
    b = diagram
    i1 = _piece(b, 1)
    assert np.all(b.table["index_displacement"][i1] == 0)
    i = _piece(b, 2)
    idx = b.table["index_displacement"][i]
    assert idx[0] == 1
    changes = i[1:][np.diff(idx) != 0]
    marks = [sp.index for sp in b.special_points if sp.kind in ("fold", "branch_point")]
    for c in changes:
        assert any(c - 2 <= m <= c + 1 for m in marks)


@pytest.mark.slow
def test_rotation_control_torque_is_energy_derivative() -> None:
    b = force_extension(PROBLEM, perversions=1, control="rotation", z=0.6 * L2, rotation_max=0.3)
    assert b.parameter == "rotation" and b.ok
    n, E, M = (np.asarray(b.table[k]) for k in ("rotation", "energy", "torque"))
    assert n[0] == 0.0 and n[-1] == pytest.approx(0.3)
    # the work of the torque, 2 pi integral of M dn (cubic spline of M through the branch points,
    # fourth order in the step), is the energy difference between neighbouring points
    from scipy.interpolate import CubicSpline

    work = CubicSpline(n, 2 * np.pi * M)
    assert np.diff(E) == pytest.approx([float(work.integrate(a, c)) for a, c in zip(n[:-1], n[1:], strict=True)],
                                       rel=1e-3, abs=1e-6)
    assert np.allclose(b.table["z"], 0.6 * L2, atol=1e-9)


@pytest.mark.slow
def test_failed_point_is_recorded_not_silent() -> None:
    """A Newton failure ends its piece with the Status and the reason; the next piece still runs."""
    bad = PALCSettings(ds=0.05, ds_max=5.0, tol=1e-10, max_iter=1, max_steps=50, p_min=0.5 * L2, ds_min=1e-3)
    b = force_extension(PROBLEM, perversions=(1, 2), z_min=0.5, settings=bad, straight_points=0,
                        stability=False)
    assert not b.ok
    bad_rows = [k for k, s in enumerate(b.status) if not s.ok]
    assert bad_rows and all(b.reasons[k] for k in bad_rows)
    assert all(math.isnan(b.table["tension"][k]) for k in bad_rows)
    assert set(np.asarray(b.table["mode"]).astype(int)) == {1, 2}
    assert b.stop != Status.SUCCESS


def test_bad_input() -> None:
    with pytest.raises(ParameterError, match="control"):
        force_extension(PROBLEM, control="tension")
    with pytest.raises(ParameterError, match="z_min"):
        force_extension(PROBLEM, z_min=1.5)
    with pytest.raises(ParameterError, match="needs z"):
        force_extension(PROBLEM, control="rotation")
    with pytest.raises(ParameterError, match="inconsistent"):
        force_extension(PROBLEM, z=3.0)
    with pytest.raises(ParameterError, match="perversions"):
        force_extension(PROBLEM, perversions=())
    with pytest.raises(ParameterError, match="ClampedRod"):
        force_extension(ROD)  # type: ignore[arg-type]


# -- quasistatic ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_quasistatic_load_unload_retraces_a_branch_without_folds() -> None:
    """The one-perversion branch of a 3-turn rod has no fold: loading and unloading give the same
    tensions, no jumps, every point stable; the tensions are those of the solve_bvp oracle."""
    from tendril.finite.quasistatic import quasistatic

    zp = L2 * np.concatenate([np.linspace(0.95, 0.6, 5), np.linspace(0.6, 0.95, 5)[1:]])
    q = quasistatic(PROBLEM, zp)
    assert not q.jump.any() and np.all(q.index == 0) and np.all(q.mode == 1)
    assert q.tension[:5] == pytest.approx(q.tension[4:][::-1], abs=1e-9)
    m = q.solutions[4]
    direct = ref.solve(K, LAM, GAM, L2, z=m.z, guess=_guess_from(m), tol=1e-9)
    assert q.tension[4] == pytest.approx(direct.tension, abs=1e-7)


@pytest.mark.slow
def test_quasistatic_jumps_from_an_unstable_state_to_a_stable_one() -> None:
    """Started on the two-perversion branch (unstable under displacement control near z = L), the
    rod jumps at the first step to the stable one-perversion state, of lower energy at that z."""
    from tendril.finite import solve_clamped
    from tendril.finite.quasistatic import quasistatic

    start = solve_clamped(PROBLEM, z=0.95 * L2, perversions=2)
    q = quasistatic(PROBLEM, [0.95 * L2, 0.9 * L2, 0.85 * L2], start=start, perversions=2)
    assert list(q.jump) == [False, True, False] and list(q.jumps) == [1]
    assert q.index[0] == 1 and np.all(q.index[1:] == 0)
    assert list(q.mode[1:]) == [1, 1] and q.perversions[1] == 1
    other = solve_clamped(PROBLEM, z=0.9 * L2, perversions=2)
    assert q.energy[1] < other.energy


def test_quasistatic_bad_input() -> None:
    from tendril.finite.quasistatic import quasistatic

    with pytest.raises(ParameterError, match="z_path"):
        quasistatic(PROBLEM, [0.5 * L2])
    with pytest.raises(ParameterError, match="z_path"):
        quasistatic(PROBLEM, [0.5 * L2, 2 * L2])


# -- how pieces end ----------------------------------------------------------------------------------
TWO = ClampedRod(ROD, turns=2)


def _own_min_distance(m, L: float, h: float = 0.005) -> float:
    """The least distance between centerline samples (step h) at least pi / (1.25 kappa_max) apart
    in arclength (a loop is at least that long, Fenchel): brute force, independent of the package's
    contact search."""
    s = np.arange(0.0, L + h / 2, h)
    x = m.centerline(s)
    sep = np.pi / (1.25 * m.max_curvature)
    return min(float(np.min(np.linalg.norm(x[np.abs(s - si) >= sep] - xi, axis=1)))
               for si, xi in zip(s, x, strict=True) if np.any(np.abs(s - si) >= sep))


@pytest.mark.slow
def test_piece_ends_at_first_contact_of_the_centerline() -> None:
    """With diameter=None the one-perversion piece of a 2-turn rod ends, regularly, at the first point
    where its centerline passes through itself: there the brute-force least distance is below the
    sampling step, at the point before it is three sampling steps or more."""
    b = force_extension(TWO, perversions=1, z_min=0.02, straight_points=0, stability=False)
    assert b.stop == Status.SUCCESS
    end = b.points("end")[-1]
    k = end.index
    assert end.test_value == 0.0 and b.table["contact"][k] == 1.0 and np.all(b.table["contact"][:k] == 0.0)
    assert b.table["z"][k] > 0.02 * TWO.L  # before z_min
    assert _own_min_distance(b[k], TWO.L, h=1e-3) < 1e-3 < 3e-3 < _own_min_distance(b[k - 1], TWO.L, h=1e-3)


@pytest.mark.slow
def test_tight_loop_piece_ends_at_the_tension_bound() -> None:
    """Past its fold the two-perversion piece of a 2-turn rod turns into a loop that tightens as the
    tension grows (z creeps towards a limit, the curvature grows, the centerline never crosses
    itself): it ends, regularly, at its first point above the tension bound (here 2 K^2/Gamma; by
    default 4 K^2/Gamma) instead of running to the 400-point cap."""
    bound = 2.0 * K**2 / GAM
    b = force_extension(TWO, perversions=2, z_min=0.2, straight_points=0, stability=False, tension_max=bound)
    assert b.stop == Status.SUCCESS and len(b) < 400
    end = b.points("end")[-1]
    T = np.asarray(b.table["tension"])
    assert end.test_value == pytest.approx(bound) and T[end.index] > bound >= np.max(T[:end.index])
    assert b.points("fold") and b.table["contact"][end.index] == 0.0
    kappa = np.asarray(b.table["max_curvature"])
    assert kappa[end.index] > 2 * kappa[b.points("fold")[0].index]


@pytest.mark.slow
def test_rotation_control_newton_failure_is_recorded() -> None:
    """Under rotation control a point where Newton's method fails (one iteration allowed, steps too
    large) is the last of the piece, with its Status, its reason and NaN in the table; the branch's
    stop says so."""
    bad = PALCSettings(ds=0.5, ds_max=2.0, tol=1e-10, max_iter=1, max_steps=20, ds_min=0.1, p_max=1.0)
    b = force_extension(PROBLEM, perversions=1, control="rotation", z=0.6 * L2, rotation_max=1.0, settings=bad,
                        stability=False)
    assert not b.ok and b.stop != Status.SUCCESS
    bad_rows = [k for k, s in enumerate(b.status) if not s.ok]
    assert bad_rows == [len(b) - 1] and b.reasons[-1]
    assert math.isnan(b.table["torque"][-1]) and math.isnan(b.table["energy"][-1])
    assert b.status[0].ok and b.table["rotation"][0] == 0.0  # the start at n = 0 converged


def test_bad_tension_bound() -> None:
    with pytest.raises(ParameterError, match="tension_max"):
        force_extension(PROBLEM, tension_max=-1.0)


def test_branches_through_bad_input() -> None:
    from tendril.finite.branches import branches_through

    with pytest.raises(ParameterError, match="states"):
        branches_through(PROBLEM, [], z_min=0.5, z_max=0.9)
    with pytest.raises(ParameterError, match="z_max"):
        branches_through(PROBLEM, [object()], z_min=0.5, z_max=0.4)  # type: ignore[list-item]
    with pytest.raises(ParameterError, match="ClampedRod"):
        branches_through(ROD, [], z_min=0.5, z_max=0.9)  # type: ignore[arg-type]
