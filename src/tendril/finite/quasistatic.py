"""Quasi-static loading and unloading of the clamped rod (issue 9, item 4): :func:`quasistatic`.

The end distance follows ``z_path`` (loading and unloading: any sequence in (0, L]) with the end
clamp rotated by a fixed ``rotation`` n (turns; the rod's link, held while z varies).  The rod stays
on the stable branch it is on: each step is pseudo-arclength continuation in z
(:func:`tendril.continuation.palc`) from the current state towards the next z, with the
displacement-control index (:mod:`tendril.finite.stability`) of every point.  Where that branch stops
being stable before the next z (a fold, where z turns back and the index goes 0 -> 1, or a branch
point passed), the rod jumps there.  It lands on the state found by a descent of the energy
(``landing="descent"``, the default): the state at the loss of stability, perturbed along the
unstable eigenvector of the second variation just past it (:func:`~tendril.finite.stability.
unstable_direction`), at an end distance just beyond it (``JUMP_OFFSET`` L), is carried down the
discretised energy to a stable equilibrium (:func:`~tendril.finite.stability.descend`), polished by
:func:`~tendril.finite.solve_clamped` from that guess, checked stable (else descended again) and
followed back to the z of the jump.  ``landing="lowest"`` instead takes the stable state of lowest
energy among the branches from the first ``perversions`` bifurcations of the straight rod at that z
(a cross-check: a loop whose jumps land in the global minimum).

The result records each point's state, whether it was reached by a jump, its branch label and
index, and every jump (:class:`Jump`: where, from and to how many perversions, the energy drop and
the force jump at the same z), so that the force-extension loop with its hysteresis comes out of
one call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, Status, check_int, check_real
from .problem import ClampedRod
from .solution import ClampedSolution

__all__ = ["Quasistatic", "Jump", "quasistatic", "JUMP_OFFSET", "state_from_frames"]

#: the landing state of a jump is sought this far (a fraction of L) beyond the loss of stability,
#: where the branch left no longer exists (or is unstable); further (``_OFFSETS``) where that fails
JUMP_OFFSET = 1e-3
_OFFSETS = (JUMP_OFFSET, 10 * JUMP_OFFSET, 30 * JUMP_OFFSET)
#: jumps at most in one step of the path (a guard against landing and leaving in turn)
_MAX_JUMPS = 4
#: points per palc run while following a branch towards the next z (the run stops soon after a fold)
_CHUNK = 12
#: the largest palc step while following a branch: larger steps near a fold can land on the
#: unstable half past it (seen on a 3-turn rod at n = -1.5 with 0.5)
_DS_MAX = 0.15
#: palc's step where a fold or branch point it only bracketed is located again
_RELOCATE_DS = 0.02
#: palc points by which the discretised index may lag behind a located fold or branch point
_LAG = 3


@dataclass(frozen=True)
class Jump:
    """One jump of a quasi-static path at end distance ``z``: ``kind`` ("fold" or "branch_point":
    what palc located where the branch left stopped being stable; "unstable": bracketed only),
    ``from_perversions`` / ``to_perversions`` (counts of the state left and of the landing),
    ``energy_before`` / ``energy_after`` and ``tension_before`` / ``tension_after`` at that z, and
    ``index_after`` (displacement-control index of the landing: 0)."""

    z: float
    kind: str
    from_perversions: int
    to_perversions: int
    energy_before: float
    energy_after: float
    tension_before: float
    tension_after: float
    index_after: int

    @property
    def energy_drop(self) -> float:
        """E(before) - E(after) at the same z (positive: the jump releases energy)."""
        return self.energy_before - self.energy_after

    @property
    def force_jump(self) -> float:
        """T(after) - T(before)."""
        return self.tension_after - self.tension_before

    def to_dict(self) -> dict[str, Any]:
        return {"z": self.z, "kind": self.kind, "from_perversions": self.from_perversions,
                "to_perversions": self.to_perversions, "energy_drop": self.energy_drop,
                "force_jump": self.force_jump, "tension_before": self.tension_before,
                "tension_after": self.tension_after}


@immutable
@dataclass(frozen=True)
class Quasistatic:
    """The states along a quasi-static path: ``z`` (the path), ``tension``, ``energy``, ``torque``,
    ``perversions``, ``mode`` (the branch: for the start and after a descent landing the perversion
    count of the state at that moment; after a "lowest" landing the bifurcation of the straight rod
    its branch comes from), ``jump`` (True where the rod jumped to reach this point), ``index``
    (stability index under displacement control, 0 everywhere the path is stable), ``solutions``
    (the :class:`ClampedSolution` of each point), ``transitions`` (the :class:`Jump` records, in
    order; the k-th belongs to the k-th point with ``jump`` True) and ``rotation`` (the end rotation
    n held fixed, turns)."""

    z: NDArray
    tension: NDArray
    energy: NDArray
    torque: NDArray
    perversions: NDArray
    mode: NDArray
    jump: NDArray
    index: NDArray
    solutions: tuple[Any, ...]
    transitions: tuple[Jump, ...] = ()
    rotation: float = 0.0

    @property
    def jumps(self) -> NDArray:
        """Indices of the points reached by a jump."""
        return np.flatnonzero(self.jump)

    def to_dict(self) -> dict[str, Any]:
        return {k: [float(v) for v in getattr(self, k)] for k in ("z", "tension", "energy", "torque", "perversions",
                                                                   "mode", "index")} | \
            {"jump": [bool(v) for v in self.jump], "rotation": self.rotation,
             "transitions": [j.to_dict() for j in self.transitions]}


def state_from_frames(frames: NDArray, length: float, force: NDArray) -> Callable[[NDArray], NDArray]:
    """A guess s -> X(s) (len(s), 13) for :func:`~tendril.finite.solve_clamped` from the node frames
    of the discretised energy (:mod:`tendril.finite.stability`) and the spatial end force n (the
    multiplier): x by the trapezoidal rule of d3 (x' = d3, eq. (2)), q continuous from q(0) = 1
    (so the end quaternion carries the link), kappa = the rotation vector of D_j^T D_j+1 over h at
    the segment midpoints, F = D^T n (n constant, eq. (17)); a cubic spline between the nodes."""
    from scipy.interpolate import CubicSpline
    from scipy.spatial.transform import Rotation

    from .stability import _logv

    N = frames.shape[0] - 1
    h = length / N
    s = np.linspace(0.0, length, N + 1)
    q = Rotation.from_matrix(frames).as_quat()[:, [3, 0, 1, 2]]
    flips = np.concatenate([[q[0, 0] < 0], np.einsum("ij,ij->i", q[1:], q[:-1]) < 0])
    q = q * np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)[:, None]
    d3 = frames[:, :, 2]
    x = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * h * (d3[1:] + d3[:-1]), axis=0)])
    k = _logv(np.swapaxes(frames[:-1], -1, -2) @ frames[1:]) / h
    mid = 0.5 * (s[1:] + s[:-1])
    kappa = np.stack([np.interp(s, mid, k[:, i]) for i in range(3)], axis=1)
    F = np.einsum("nji,j->ni", frames, np.asarray(force, dtype=float))
    return CubicSpline(s, np.concatenate([x, q, F, kappa], axis=1), axis=0)


# -- following a branch ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Loss:
    """Where the branch followed stops being stable: the state there (the located special point or
    the last stable point), the first unstable point after it, and what palc located."""

    state: ClampedSolution
    past: ClampedSolution
    kind: str


class _Mark:
    """A fold or branch point palc found between points k and k + 1 of a run; :meth:`solution` is
    the state there, located again by a run with small steps (``_RELOCATE_DS``) from point k where
    palc only bracketed it (its bisection stalls with large steps: a branch point of a 3-turn rod
    bracketed 2e-6 L away)."""

    def __init__(self, sp: Any, br: Any, eq: Any) -> None:
        self.kind, self.sp, self.eq = sp.kind, sp, eq
        k = sp.index
        self.start = (np.asarray(br.states[k]), float(br.values[k]))
        self.after = float(br.values[min(k + 1, len(br) - 1)])

    def solution(self) -> ClampedSolution:
        from ..continuation import PALCSettings, palc

        sp = self.sp
        if not sp.located:
            u0, p0 = self.start
            lo, hi = sorted((p0, self.after))
            pad = 0.5 * (hi - lo) + 1e-9 * self.eq.problem.L
            st = PALCSettings(ds=_RELOCATE_DS, ds_max=_RELOCATE_DS, tol=1e-10, max_steps=400,
                              p_min=lo - pad, p_max=hi + pad)
            sense = 1 if sp.tangent is not None or self.after >= p0 else -1
            br = palc(self.eq.problem_for_continuation(), u0, p0, settings=st, tangent=sp.tangent,
                      direction=sense, throw=False)
            again = [m for m in br.points(self.kind) if m.located]
            if again:
                sp = min(again, key=lambda m: abs(m.parameter - self.sp.parameter))
        return self.eq.unpack(np.asarray(sp.u), sp.parameter)


def _advance(eq: Any, u: NDArray, z_old: float, z_new: float) -> tuple[NDArray, ClampedSolution | None, _Loss | None]:
    """Follow the branch through (u, z_old) towards z_new by palc runs of ``_CHUNK`` points:
    (u at the end, the solution at z_new or None, the loss of stability or None).

    A point is unstable where its discretised index (:func:`~tendril.finite.stability.stability`)
    is positive.  The continuous loss is where palc located a fold or branch point (a zero
    eigenvalue of the second variation makes the collocation Jacobian singular there); the
    discretised index changes O(h^2) later (a soft mode: on a 3-turn rod with 32 segments per turn
    0.003 L after a branch point), so a mark up to ``_LAG`` points before the first unstable point
    is taken as the place of the loss."""
    from ..continuation import PALCSettings, palc
    from .stability import stability

    L = eq.problem.L
    down = z_new < z_old
    lo, hi = (z_new, math.inf) if down else (-math.inf, z_new)
    settings = PALCSettings(ds=0.05, ds_max=_DS_MAX, tol=1e-10, max_steps=_CHUNK, p_min=lo, p_max=hi)
    tangent, p, direction = None, z_old, -1 if down else 1
    marks: list[tuple[int, Any]] = []  # (point count, special point) of the folds and branch points
    count = 0
    for _ in range(400 // _CHUNK):
        br = palc(eq.problem_for_continuation(), u, p, settings=settings, direction=direction, tangent=tangent,
                  throw=False)
        marks += [(count + sp.index, _Mark(sp, br, eq)) for sp in br.special_points
                  if sp.kind in ("fold", "branch_point")]
        for i in range(1, len(br)):
            if not br.status[i].ok:
                raise ConvergenceError(f"quasistatic: the branch could not be followed from z = {z_old:.10g} towards "
                                       f"{z_new:.10g} ({br.reasons[i]})", br.status[i])
            sol = eq.unpack(br.states[i], float(br.values[i]))  # type: ignore[index]
            if stability(sol).index_displacement > 0:
                near = [m for k, m in marks if count + i - 1 - _LAG <= k <= count + i]
                if near:  # the first of them: the marks after it are on the unstable part
                    return u, None, _Loss(near[0].solution(), sol, near[0].kind)
                return u, None, _Loss(eq.unpack(br.states[i - 1], float(br.values[i - 1])), sol,  # type: ignore[index]
                                      "unstable")
        count += len(br) - 1
        u, p = np.asarray(br.states[-1]), float(br.values[-1])  # type: ignore[index]
        if math.isclose(p, z_new, rel_tol=1e-12, abs_tol=1e-12 * L):
            return u, eq.unpack(u, z_new), None
        end = br.points("end")
        if not end or end[-1].tangent is None:
            raise ConvergenceError(f"quasistatic: the continuation from z = {z_old:.10g} stopped at z = {p:.10g} "
                                   f"({br.stop.message})", br.stop)
        tangent, direction = end[-1].tangent, 1
    raise ConvergenceError(f"quasistatic: the branch did not reach z = {z_new:.10g} from {z_old:.10g} in 400 points; "
                           "give a finer z_path", Status.MAX_STEPS)


# -- landing by descent ------------------------------------------------------------------------------------
def _polish(problem: ClampedRod, frames: NDArray, force: NDArray, z: float, rotation: float) -> ClampedSolution:
    from .solve import solve_clamped

    guess = state_from_frames(frames, problem.L, force)
    return solve_clamped(problem, z=z, rotation=rotation if rotation else None, guess=guess)


def _descend_to(problem: ClampedRod, sol: ClampedSolution, direction_from: ClampedSolution, z: float,
                rotation: float) -> ClampedSolution:
    """Descend from ``sol`` (kicked along the unstable eigenvector of ``direction_from``) at end
    distance z, polish, and descend again from the polished state while it is unstable (at most
    three times)."""
    from .stability import default_segments, descend, end_position, stability, unstable_direction

    L, rod = problem.L, problem.rod
    M = default_segments(sol)
    sg = np.linspace(0.0, L, M + 1)
    start, source = sol, direction_from
    for _ in range(3):
        frames = start.frame(sg)
        # the target in the discretisation's own z: its end position differs from the state's by O(h^2)
        z_d = end_position(frames, L / M)[2] + (z - start.z)
        direction = unstable_direction(source.frame(sg), L, rod)[1]
        d = descend(frames, L, rod, z=z_d, direction=direction)
        land = _polish(problem, d.frames, d.multiplier, z, rotation)
        if stability(land).index_displacement == 0:
            return land
        start = source = land
    raise ConvergenceError(f"quasistatic: the descent from the fold at z = {sol.z:.10g} polished to unstable states "
                           "three times", Status.DIVERGED)


def _land_by_descent(problem: ClampedRod, eq: Any, loss: _Loss, sgn: float) -> tuple[NDArray, ClampedSolution, float]:
    """(u, landing state, z) of the jump at ``loss``: descent at z_loss + sgn offset L for the offsets
    ``_OFFSETS``, the landing followed back to z_loss.  A landing that comes back to the state left
    (the discretised energy, whose index lags the continuous one by O(h^2), still holds the branch
    there) is refused and the next offset tried."""
    L, z0 = problem.L, float(loss.state.z)
    why = "no offset tried"
    for offset in _OFFSETS:
        z = float(np.clip(z0 + sgn * offset * L, 1e-9 * L, L * (1 - 1e-9)))
        try:
            land = _descend_to(problem, loss.state, loss.past, z, eq.rotation)
        except ConvergenceError as e:
            why = str(e)
            continue
        u = eq.pack(land.state)
        try:
            u_back, back, lost = _advance(eq, u, z, z0)
        except ConvergenceError:
            return u, land, z  # the landing branch cannot be followed back: the jump is recorded at z
        if back is None or lost is not None:
            return u, land, z
        if _same_state(back, loss.state):
            why = f"the descent at offset {offset:g} L came back to the branch left"
            continue
        return u_back, back, z0
    raise ConvergenceError(f"quasistatic: no landing found for the jump at z = {z0:.10g} ({why})", Status.DIVERGED)


def _same_state(a: ClampedSolution, b: ClampedSolution) -> bool:
    """a and b (at the same z) are one equilibrium: energy to 1e-8 and end force to 1e-6, relative."""
    return abs(a.energy - b.energy) <= 1e-8 * (1.0 + abs(b.energy)) and \
        abs(a.tension - b.tension) <= 1e-6 * (1.0 + abs(b.tension))


def _candidates(problem: ClampedRod, z: float, modes: int, rotation: float) -> list[tuple[int, ClampedSolution]]:
    from .solve import solve_clamped

    out = []
    for j in range(1, modes + 1):
        try:
            out.append((j, solve_clamped(problem, z=z, rotation=rotation if rotation else None, perversions=j)))
        except ConvergenceError:
            continue
    return out


def _land_lowest(problem: ClampedRod, z: float, modes: int, rotation: float) -> tuple[int, ClampedSolution]:
    from .stability import stability

    stable = [(c.energy, j, c) for j, c in _candidates(problem, z, modes, rotation)
              if stability(c).index_displacement == 0]
    if not stable:
        raise ConvergenceError(f"quasistatic: no stable state found at z = {z:.10g} on the branches of 1 to {modes} "
                               "perversions; try more perversions (candidates) or landing='descent'", Status.SINGULAR)
    _, j, c = min(stable, key=lambda t: t[0])
    return j, c


def _check_path(problem: ClampedRod, z_path: ArrayLike, rotation: float) -> NDArray:
    zs = np.asarray(z_path, dtype=float).ravel()
    L = problem.L
    if zs.size < 2 or not np.all(np.isfinite(zs)) or np.any((zs <= 0) | (zs > L)):
        raise ParameterError(f"z_path must hold at least two end distances in (0, L = {L:.12g}]; got {zs.size} values"
                             + (f" in [{zs.min():.6g}, {zs.max():.6g}]" if zs.size else ""))
    if rotation != 0.0 and np.any(zs >= L):
        raise ParameterError(f"z_path reaches z = L = {L:.12g} with rotation = {rotation:.12g}: a twisted curved rod "
                             "cannot be straight; keep z_path below L")
    return zs


def quasistatic(problem: ClampedRod, z_path: ArrayLike, *, perversions: int = 3, start: ClampedSolution | None = None,
                rotation: float = 0.0, landing: str = "descent") -> Quasistatic:
    """Load and unload the clamped rod ``problem`` along the end distances ``z_path`` (module
    docstring).

    Main arguments: ``rotation`` (the end rotation n in turns, held fixed; z_path then stays below
    L), ``start`` (the state at z_path[0]; default: the one-perversion branch there, rotated to n at
    that z), ``landing`` ("descent" or "lowest", module docstring).  Other arguments:
    ``perversions`` (how many branches from the straight rod are candidates for a "lowest" landing).
    Raises :class:`ConvergenceError` where a branch cannot be followed or no stable landing is found."""
    from .equations import ClampedEquations
    from .stability import stability

    if not isinstance(problem, ClampedRod):
        raise ParameterError(f"problem = {problem!r} is not a ClampedRod")
    rotation = check_real("rotation", rotation, lo=-1e3, hi=1e3, lo_closed=True, hi_closed=True,
                          why=" (end rotation in turns, |n| <= 1000)")
    zs = _check_path(problem, z_path, rotation)
    perversions = check_int("perversions", perversions, lo=1, hi=20)
    if landing not in ("descent", "lowest"):
        raise ParameterError(f"landing = {landing!r} is not a landing rule; choose 'descent' or 'lowest'")
    if start is not None and not math.isclose(start.rotation, rotation, abs_tol=1e-9):
        raise ParameterError(f"start has rotation {start.rotation:.12g}, inconsistent with rotation = {rotation:.12g}")
    eq = ClampedEquations(problem, "z", rotation=rotation)
    sol = start if start is not None else _start_state(problem, float(zs[0]), rotation)
    mode = sol.perversions if start is not None or rotation else 1
    out: list[tuple[ClampedSolution, int, bool, int]] = [(sol, mode, False, stability(sol).index_displacement)]
    records: list[Jump] = []
    u = eq.pack(sol.state)
    for z_new in (float(v) for v in zs[1:]):
        cur = out[-1][0]
        jumped = False
        z_cur = float(cur.z)
        for _ in range(_MAX_JUMPS + 1):
            if z_cur == z_new:
                break
            loss: _Loss | None
            if out[-1][3] > 0 and not jumped:  # an unstable start: it leaves at once
                new, loss = None, _Loss(cur, cur, "unstable")
            else:
                u, new, loss = _advance(eq, u, z_cur, z_new)
            if new is not None:
                cur, z_cur = new, z_new
                break
            assert loss is not None
            sgn = 1.0 if z_new > z_cur else -1.0
            if landing == "descent":
                u, land, z_cur = _land_by_descent(problem, eq, loss, sgn)
                mode = land.perversions
            else:
                z_cur = float(np.clip(loss.state.z + sgn * JUMP_OFFSET * problem.L, 1e-9 * problem.L,
                                      problem.L * (1 - 1e-9)))
                mode, land = _land_lowest(problem, z_cur, perversions, rotation)
                u = eq.pack(land.state)
            records.append(_record(loss, land))
            cur, jumped = land, True
        else:
            raise ConvergenceError(f"quasistatic: more than {_MAX_JUMPS} jumps between z = {out[-1][0].z:.10g} and "
                                   f"{z_new:.10g}; give a finer z_path", Status.MAX_STEPS)
        out.append((cur, mode, jumped, stability(cur).index_displacement))
        u = eq.pack(cur.state)
    sols = tuple(o[0] for o in out)
    return Quasistatic(np.array([s.z for s in sols]), np.array([s.tension for s in sols]),
                       np.array([s.energy for s in sols]), np.array([s.torque for s in sols]),
                       np.array([s.perversions for s in sols], dtype=float), np.array([o[1] for o in out], dtype=float),
                       np.array([o[2] for o in out], dtype=bool), np.array([o[3] for o in out], dtype=float), sols,
                       tuple(records), rotation)


def _start_state(problem: ClampedRod, z: float, rotation: float) -> ClampedSolution:
    """The default start: the one-perversion state at z, its end clamp then turned to ``rotation``
    by palc in n at that z (whatever perversion count it ends with)."""
    from ..continuation import PALCSettings, palc
    from .equations import ClampedEquations
    from .solve import solve_clamped

    sol = solve_clamped(problem, z=z)
    if rotation == 0.0:
        return sol
    req = ClampedEquations(problem, "rotation", z=z)
    lim = (-math.inf, rotation) if rotation > 0 else (rotation, math.inf)
    br = palc(req.problem_for_continuation(), req.pack(sol.state), 0.0, throw=False, direction=1 if rotation > 0 else -1,
              settings=PALCSettings(ds=0.02, ds_max=0.1, tol=1e-10, max_steps=4000, p_min=lim[0], p_max=lim[1]))
    if not br.status[-1].ok or not math.isclose(float(br.values[-1]), rotation, abs_tol=1e-9):
        raise ConvergenceError(f"quasistatic: turning the end clamp to n = {rotation:.10g} at z = {z:.10g} stopped at "
                               f"n = {float(br.values[-1]):.10g} ({br.reasons[-1] or br.stop.message}); give start",
                               br.stop if not br.stop.ok else Status.OUT_OF_RANGE)
    return solve_clamped(problem, z=z, rotation=rotation, guess=req.unpack(br.states[-1], rotation))  # type: ignore[index]


def _record(loss: _Loss, land: ClampedSolution) -> Jump:
    """The :class:`Jump` from the state at ``loss`` to ``land`` (the energies compared at the same z:
    the state left is extrapolated by dE/dz = T where the landing is not at its z)."""
    from .stability import stability

    before = loss.state
    dz = float(land.z - before.z)
    return Jump(float(land.z), loss.kind, int(before.perversions), int(land.perversions),
                float(before.energy + before.tension * dz), float(land.energy), float(before.tension),
                float(land.tension), int(stability(land).index_displacement))
