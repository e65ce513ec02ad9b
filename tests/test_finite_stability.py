"""Stability of clamped equilibria (issue 9, item 3): the index of the second variation.

Oracles: the closed-form critical tensions of the straight clamped rod (derived in
tests/_finite_bvp.py, independent of the package), equilibria from the independent solve_bvp
solver, and energy comparisons of nearby admissible states computed here from the frames."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import _finite_bvp as ref
from tendril import ParameterError, Rod
from tendril.finite.stability import constrained_hessian, stability, stability_of_frames

K, LAM, GAM = 1.0, 1.0, 0.75
TURNS = 3
L = 2 * np.pi * TURNS / K
ROD = Rod(K, LAM, GAM)
SEG = 96


@pytest.fixture(scope="module")
def branch1() -> list:
    """The one-perversion branch from the bifurcation to z/L = 0.9 (solve_bvp, natural continuation)."""
    zs = L * (1 - np.linspace(0.001**0.5, 0.1**0.5, 20) ** 2)
    return ref.natural_branch(K, LAM, GAM, L, zs)


@pytest.fixture(scope="module")
def branch2() -> list:
    """The two-perversion branch (second mode, antisymmetric) a little way from its bifurcation."""
    zs = L * (1 - np.linspace(0.001**0.5, 0.02**0.5, 12) ** 2)
    return ref.natural_branch(K, LAM, GAM, L, zs, mode=2)


def _frames(sol: ref.RefSolution, n: int = SEG) -> np.ndarray:
    return sol.frames(np.linspace(0.0, L, n + 1))


@pytest.mark.parametrize("T", [1.24, 1.2, 1.0, 0.85])
def test_straight_rod_index_counts_critical_tensions_above(T: float) -> None:
    """Under force control the straight rod is stable above the first critical tension and has one
    more unstable direction below each further one (closed form); under displacement control (z = L)
    it is the only admissible shape."""
    expected = sum(1 for Tc, _ in ref.critical_tensions(K, LAM, GAM, L, 6) if Tc > T)
    sol = ref.solve(K, LAM, GAM, L, tension=T, guess=ref.straight_guess(K, LAM, GAM, L, T), tol=1e-10)
    st = stability_of_frames(_frames(sol), L, ROD, tension=T)
    assert st.straight
    assert st.index_force == expected
    assert st.index_displacement == 0
    Hc, _, _ = constrained_hessian(_frames(sol), L, ROD, "tension", tension=T)
    assert int(np.sum(np.linalg.eigvalsh(Hc) < 0)) == expected


def test_multiplier_is_the_end_force(branch1: list) -> None:
    """The discrete Lagrange multiplier of the end constraint is the solver's end force (dE/dz = T),
    to the second order of the energy's discretisation."""
    sol = branch1[-1]
    errs, res = [], []
    for n in (SEG, 2 * SEG):
        st = stability_of_frames(_frames(sol, n), L, ROD)
        errs.append(float(np.max(np.abs(st.multiplier - sol.force))))
        res.append(st.gradient_residual)
    assert errs[0] < 1e-3 * abs(sol.tension)
    assert 3.0 < errs[0] / errs[1] < 5.0
    assert res[1] < res[0] < 1e-3


def _energy(frames: np.ndarray, h: float) -> tuple[float, np.ndarray]:
    """E and x(L) of a discrete rod, written out here (matrix logarithm by scipy's Rotation)."""
    rel = np.einsum("nji,njk->nik", frames[:-1], frames[1:])
    k = Rotation.from_matrix(rel).as_rotvec() / h
    E = 0.5 * h * np.sum((k[:, 0] - K) ** 2 + LAM * k[:, 1] ** 2 + GAM * k[:, 2] ** 2)
    d3 = frames[:, :, 2]
    x = h * (d3[1:-1].sum(axis=0) + 0.5 * (d3[0] + d3[-1]))
    return float(E), x


def _perturbed(frames: np.ndarray, theta: np.ndarray) -> np.ndarray:
    full = np.zeros((frames.shape[0], 3))
    full[1:-1] = theta.reshape(-1, 3)
    return Rotation.from_rotvec(full).as_matrix() @ frames


def _admissible_energy(frames: np.ndarray, theta: np.ndarray, control: str, T: float) -> float:
    """Energy (minus T x3 under force control) of the state perturbed by theta, moved back onto the
    constraints (x(L) or x1, x2 as for ``frames``) by a Newton correction in the constraint's range."""
    h = L / (frames.shape[0] - 1)
    m = 3 if control == "z" else 2
    _, x0 = _energy(frames, h)
    d3 = frames[1:-1, :, 2]
    # dx(L)/dtheta_j = -h [d3_j]x: its rows span the directions that move the end
    W = np.zeros((theta.size, m))
    for c in range(m):
        e = np.zeros(3)
        e[c] = 1.0
        W[:, c] = (h * np.cross(d3, e)).ravel()
    c = np.zeros(m)
    for _ in range(8):
        _, x = _energy(_perturbed(frames, theta + W @ c), h)
        r = (x - x0)[:m]
        if np.max(np.abs(r)) < 1e-15:
            break
        J = np.empty((m, m))
        for i in range(m):
            dc = np.zeros(m)
            dc[i] = 1e-7
            _, xi = _energy(_perturbed(frames, theta + W @ (c + dc)), h)
            J[:, i] = (xi - x)[:m] / 1e-7
        c -= np.linalg.solve(J, r)
    E, x = _energy(_perturbed(frames, theta + W @ c), h)
    return E - (T * x[2] if control == "tension" else 0.0)


@pytest.mark.parametrize("which", ["branch1", "branch2"])
@pytest.mark.parametrize("control", ["z", "tension"])
def test_index_matches_energy_comparisons(which: str, control: str, request: pytest.FixtureRequest) -> None:
    """Along each of the lowest eigenvectors of the constrained Hessian the energy of the nearby
    admissible state goes down exactly where the eigenvalue is negative, by 1/2 eps^2 mu; the number
    of such directions is the index."""
    sol = request.getfixturevalue(which)[-1]
    F = _frames(sol)
    st = stability_of_frames(F, L, ROD, tension=sol.tension)
    index = st.index_displacement if control == "z" else st.index_force
    Hc, Z, _ = constrained_hessian(F, L, ROD, control, tension=sol.tension)
    w, V = np.linalg.eigh(Hc)
    assert int(np.sum(w < 0)) == index
    eps = 3e-3
    E0 = _admissible_energy(F, np.zeros(Z.shape[0]), control, sol.tension)
    down = 0
    for j in range(index + 3):
        v = Z @ V[:, j]
        d2 = (_admissible_energy(F, eps * v, control, sol.tension) + _admissible_energy(F, -eps * v, control, sol.tension)
              - 2 * E0) / eps**2
        assert d2 == pytest.approx(w[j], rel=0.05, abs=1e-7)
        down += d2 < 0
    assert down == index


def test_one_perversion_branch_is_stable_two_perversion_branch_is_not(branch1: list, branch2: list) -> None:
    """Near the first bifurcation the bifurcated branch inherits the stability of the straight rod
    above T_c1 (supercritical pitchfork); the branch from the second bifurcation leaves a straight rod
    that is already unstable, so it carries one unstable direction."""
    for sol in branch1[::10]:
        st = stability_of_frames(_frames(sol), L, ROD, tension=sol.tension)
        assert (st.index_displacement, st.index_force) == (0, 0)
    st2 = stability_of_frames(_frames(branch2[-1]), L, ROD, tension=branch2[-1].tension)
    assert st2.index_displacement >= 1 and st2.index_force >= 1


def test_stability_of_a_clamped_solution(branch1: list) -> None:
    """The wrapper reads the frames of a ClampedSolution and agrees with the reference frames."""
    from tendril.finite import ClampedRod, solve_clamped

    sol_ref = branch1[-1]
    sol = solve_clamped(ClampedRod(ROD, turns=TURNS), z=sol_ref.z, guess=ref.as_state(sol_ref))
    st = stability(sol, segments=SEG)
    st_ref = stability_of_frames(_frames(sol_ref), L, ROD, tension=sol_ref.tension)
    assert (st.index_displacement, st.index_force) == (st_ref.index_displacement, st_ref.index_force)
    assert st.multiplier == pytest.approx(st_ref.multiplier, abs=1e-5)


def test_bad_input() -> None:
    with pytest.raises(ParameterError, match="frames"):
        stability_of_frames(np.zeros((2, 3, 3)), L, ROD)
    F = np.repeat(np.eye(3)[None], 11, axis=0)
    with pytest.raises(ParameterError, match="control"):
        constrained_hessian(F, L, ROD, "rotation", tension=1.0)
    with pytest.raises(ParameterError, match="tension"):
        stability_of_frames(F, L, ROD)


def test_unstable_direction_lowers_the_energy_at_its_eigenvalue(branch2: list) -> None:
    """The unstable eigenpair (lambda, v) of the two-perversion state (the independent solver's):
    rotating the frames by +-t v and moving them back onto the clamp constraint changes the
    discretised energy by lambda t^2 / 2 (the average of both sides cancels the first-order term
    left by the O(h^2) discrete gradient), to O(t) relative."""
    from tendril.finite.stability import _restore, _rotated, discrete_energy, end_position, unstable_direction

    frames = _frames(branch2[-1])
    h = L / SEG
    lam, v = unstable_direction(frames, L, ROD)
    assert lam < 0
    v = v / np.linalg.norm(v)
    target = end_position(frames, h)
    E0 = discrete_energy(frames, L, ROD)
    t = 3e-3
    side = [discrete_energy(_restore(_rotated(frames, sg * t * v), h, target), L, ROD) for sg in (1.0, -1.0)]
    assert 0.5 * (side[0] + side[1]) - E0 == pytest.approx(0.5 * lam * t**2, rel=5e-2)


def test_descent_from_the_unstable_state_reaches_a_stable_one(branch2: list) -> None:
    """Kicked along its unstable direction, the two-perversion state descends (energies strictly
    decreasing) to a discrete equilibrium of index 0 below it, with its end on the axis at the
    same z (the sampled frames' trapezoidal end is off the axis by O(h^2))."""
    from tendril.finite.stability import descend, discrete_energy, end_position, unstable_direction

    frames = _frames(branch2[-1])
    d = descend(frames, L, ROD, direction=unstable_direction(frames, L, ROD)[1])
    assert np.all(np.diff(d.energies) < 0) and d.index == 0 and d.gradient_residual < 1e-7
    assert d.energy < discrete_energy(frames, L, ROD)
    z = end_position(frames, L / SEG)[2]
    assert end_position(d.frames, L / SEG) == pytest.approx([0.0, 0.0, z], abs=1e-12)
    st = stability_of_frames(d.frames, L, ROD)
    assert st.index_displacement == 0 and st.multiplier[2] == pytest.approx(d.multiplier[2], abs=1e-8)


@pytest.mark.parametrize("angle", [1e-9, 1e-3, 0.3, 1.5, 2.9, 3.1])
def test_rotation_vector_of_segment_rotations(angle):
    """The rotation vector that gives the discrete curvatures inverts scipy's Rodrigues map
    (Rotation.from_rotvec) to rounding, for tiny angles, the segment sizes used and near pi."""
    from tendril.finite.stability import _logv

    rng = np.random.default_rng(int(1e3 * angle) + 1)
    axis = rng.standard_normal((200, 3))
    v = axis / np.linalg.norm(axis, axis=1)[:, None] * angle * rng.uniform(0.5, 1.0, (200, 1))
    np.testing.assert_allclose(_logv(Rotation.from_rotvec(v).as_matrix()), v, rtol=0, atol=4e-15)
