"""Solving the clamped rod (issue 9, item 1): :func:`solve_clamped` and the branches that bifurcate
from the straight state, :func:`branch_from_straight`.

Without a guess, :func:`solve_clamped` follows the branch that leaves the straight state at the
critical tension of the mode with the requested number of perversions
(:func:`~tendril.finite.critical_tensions`; the j-th critical tension, counted from the largest,
gives the branch with j perversions: its mode's twist kappa3 changes sign j times; measured on
rods of 1-10 turns.  Along a branch the count can change, when a perversion leaves through a
clamp (seen on the second branch of a 5-turn rod near z = 0.92 L): the result is checked) by
pseudo-arclength continuation (:func:`tendril.continuation.palc`, started on the bifurcating
direction) to the requested end distance, tension or end rotation, then corrects the end point by
Newton's method on the full collocation system and estimates the discretisation error from the
solution on every other mesh point (refining the mesh until the estimate is below tol / 4, with
the local error equidistributed over the new mesh: :func:`equidistributed_mesh`).  With
a guess it does the last step only, from the guess.

Every solution carries its tangent dY/dp, p its control parameter (:class:`ClampedTangent`: the
implicit function theorem on the discrete equations, one back substitution with the band factors
of the last Newton step).  From a guess on the same problem and mesh that differs only in the
value of the same control, Newton starts from the first-order prediction Y + (p - p0) dY/dp with
the predicted Gauss stages (on a 10-turn rod from z = 0.61 L to 0.6 L: 0.018 from the solution
where the neighbour itself is 0.63 away, three Newton steps instead of four), and from the guess
itself if that fails (near a fold in p).  The second mesh starts from the fine solution, within
the coarse discretisation error, and stops after one step when the quadratic bound
NEWTON_MARGIN max(C, 1) step^2 (C the constant observed on the fine mesh) is below 1e-3 tol
(:func:`tendril.numerics.collocation.solve_coarse`).

Under displacement control a solution also carries the Taylor series of the discrete solution in z
(:mod:`tendril.numerics.series`: the collocation equations are quadratic, so each coefficient is one
solve with one factored Jacobian).  From the second neighbour of a solution on (the first takes
Newton's method: a series costs about one Newton solve to build), a neighbour is the series'
prediction (4e-12 from the solution on the 10-turn rod above with 8 terms) corrected by simplified
Newton steps with the series' factors, on both meshes, without a new linearisation: 2 ms against
10 ms; the solutions so found share the series, and where its steps contract too slowly Newton's
method makes a new one.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError, ParameterError, Status, check_int, check_real
from ..model import clamped as cm
from ..numerics.bc import ClampedEnds
from ..numerics.collocation import (
    NEWTON_MARGIN,
    SAFETY,
    BVPSolution,
    ClampedSystem,
    cubic_hermite,
    solve_coarse,
    solve_collocation,
)
from ..numerics.series import CollocationSeries, chord_solve
from .equations import ClampedEquations, default_mesh
from .linear import TRANSVERSE, critical_tensions
from .problem import ClampedRod
from .solution import ClampedSolution, ClampedTangent, make_solution

if TYPE_CHECKING:
    from ..continuation import Branch, PALCSettings

__all__ = ["solve_clamped", "branch_from_straight", "newton_clamped", "controls", "equidistributed_mesh", "CHORD_START"]

#: the largest last term of a Taylor prediction that the simplified Newton method starts from (the
#: steps contract by 0.02-0.1 near the factored point: from 1e-6 some 6 steps); from a worse one,
#: Newton's method
CHORD_START = 1e-6


def controls(problem: ClampedRod, z: float | None, tension: float | None, rotation: float | None
             ) -> tuple[str, float, float, float | None]:
    """Check the controls: (control, target value, rotation, z) for ``z`` alone (displacement
    control), ``tension`` (force control, with an optional end ``rotation``) or ``rotation`` with
    ``z`` (rotation control at fixed z).  Raises :class:`ParameterError` naming what is wrong."""
    L = problem.L
    if z is not None:
        z = check_real("z", z, lo=0.0, hi=L, hi_closed=True, why=f" (0 < z <= L = {L:.12g})")
    if tension is not None:
        tension = check_real("tension", tension, lo=-1e6 * max(1.0, problem.rod.K**2 / problem.rod.Gamma),
                             hi=1e6 * max(1.0, problem.rod.K**2 / problem.rod.Gamma),
                             why=" (|T| <= 1e6 max(1, K^2/Gamma))")
    if rotation is not None:
        rotation = check_real("rotation", rotation, lo=-1e3, hi=1e3, hi_closed=True, lo_closed=True,
                              why=" (end rotation in turns, |n| <= 1000)")
    if tension is not None and z is not None:
        raise ParameterError(f"z = {z:.12g} and tension = {tension:.12g} together are inconsistent: give one "
                             "control (z for displacement control, tension for force control, rotation with z)")
    if tension is not None:
        return "tension", tension, 0.0 if rotation is None else rotation, None
    if z is not None and rotation is not None:
        if z == L and rotation != 0.0:
            raise ParameterError(f"rotation = {rotation:.12g} at z = L is inconsistent: the rod is straight there, "
                                 "and a twisted straight curved rod is no equilibrium; give z < L")
        return "rotation", rotation, rotation, z
    if z is not None:
        return "z", z, 0.0, None
    if rotation is not None:
        raise ParameterError(f"rotation = {rotation:.12g} alone is not a control: give the end distance z with it "
                             "(rotation control at fixed z < L; at z = L only the straight, untwisted rod is an "
                             "equilibrium of a curved rod) or the tension")
    raise ParameterError("give one of z, tension or rotation with z (none was given)")


def _mode_on(problem: ClampedRod, mode: int, s: NDArray) -> tuple[float, NDArray]:
    """(critical tension, the mode as 13 components on the points s, max |kappa| = 1)."""
    ct = critical_tensions(problem, mode)[mode - 1]
    Z = np.array([np.interp(s, ct.s, ct.mode[:, j]) for j in range(TRANSVERSE.size)]).T
    out = np.zeros((s.size, 13))
    out[:, TRANSVERSE] = Z
    return ct.tension, out


def branch_from_straight(problem: ClampedRod, mode: int = 1, control: str = "z", *, target: float | None = None,
                         rotation: float = 0.0, z: float | None = None, settings: PALCSettings | None = None,
                         amplitude: float = 1e-3, direction: int = 1, equations: ClampedEquations | None = None,
                         throw: bool = True) -> tuple[Branch, ClampedEquations]:
    """The branch that bifurcates from the straight state at the ``mode``-th critical tension
    (largest first), followed by :func:`tendril.continuation.palc` in ``control`` ("z" or "tension")
    from the bifurcation (at amplitude ``amplitude`` of the mode, on the side ``direction``) down to
    ``target`` (z) or up/down to ``target`` (tension).  Returns (branch, equations): the branch's
    states are u of ``equations`` (``equations.unpack(u, p)`` gives a ClampedSolution; branch members
    are built that way).  ``settings`` default: ds = 0.05, ds_max = max(0.5, L/50), tol = 1e-10, max_steps 500
    (under force control also p_max just above the critical tension)."""
    from ..continuation import PALCSettings, palc

    mode = check_int("mode", mode, lo=1, hi=20)
    if control not in ("z", "tension"):
        raise ParameterError(f"control = {control!r} is not a branch control; choose 'z' or 'tension'")
    eq = equations if equations is not None else ClampedEquations(problem, control, rotation=rotation, z=z)
    T_c, phi = _mode_on(problem, mode, eq.s[eq.first])
    u_bp = eq.straight(T_c)
    p0 = problem.L if control == "z" else T_c
    dphi = phi.ravel()
    amp = check_real("amplitude", amplitude, lo=0.0, hi=1.0, hi_closed=True)
    if settings is None:
        p_min, p_max = -math.inf, math.inf
        if control == "tension":  # the branch bifurcates downwards in T; stop if it comes back above T_c
            p_max = T_c + 1e-3 * (1.0 + abs(T_c))
        if target is not None:
            if control == "z" or target < T_c:
                p_min = float(target)
            else:
                p_max = float(target)
        settings = PALCSettings(ds=0.05, ds_max=max(0.5, 0.02 * problem.L), tol=1e-10, max_steps=500,
                                p_min=p_min, p_max=p_max)
    tangent = np.append(dphi, 0.0)
    branch = palc(eq.problem_for_continuation(), u_bp + direction * amp * dphi, p0, settings=settings,
                  tangent=tangent, direction=1 if direction >= 0 else -1, throw=throw)
    return branch, eq


def newton_clamped(problem: ClampedRod, bc: ClampedEnds, s: NDArray, guess: Callable[[NDArray], NDArray], *,
                   tol: float, throw: bool = True) -> tuple[NDArray, NDArray, int, float, Status, str]:
    """Newton's method on the full Gauss collocation system (mesh and stages,
    :func:`tendril.numerics.collocation.solve_collocation`) of the clamped rod: (s, Y, iterations,
    residual, status, message)."""
    sol = solve_collocation(ClampedSystem(problem.rod), bc, s, guess, tol=tol, throw=throw)
    return sol.s, sol.Y, sol.iterations, sol.residual, sol.status, sol.message


def _hermite(problem: ClampedRod, s: NDArray, Y: NDArray) -> Callable[[NDArray], NDArray]:
    """Cubic Hermite interpolant of mesh values (slopes from the ODE), as a Newton guess: the
    values themselves at the mesh ``s``, the interpolant (built on first use, 0.2 ms on 300
    intervals) elsewhere.  A guess that is only asked at its own mesh (Newton from given stages)
    or not at all (the fallback of a prediction that converged) never builds it."""
    system, Y = ClampedSystem(problem.rod), np.asarray(Y)
    built: list[Callable[[NDArray], NDArray]] = []

    def guess(x: NDArray) -> NDArray:
        if x is s or (np.shape(x) == s.shape and np.array_equal(x, s)):
            return Y.copy()
        if not built:
            built.append(cubic_hermite(system, s, Y))
        return built[0](x)

    return guess


def _guess_function(problem: ClampedRod, guess: Any) -> Callable[[NDArray], NDArray]:
    if isinstance(guess, ClampedSolution):
        if guess.problem == problem:  # the mesh values, interpolated (cheaper than the dense output)
            return _hermite(problem, guess.s, np.asarray(guess.Y))
        # another length: map the guess onto [0, L] by the fraction of arclength
        f = guess.problem.L / problem.L
        return lambda x: guess.state(np.clip(np.asarray(x) * f, 0.0, guess.problem.L))
    if callable(guess):
        def g(x: NDArray) -> NDArray:
            v = np.asarray(guess(x), dtype=float)
            if v.shape != (np.size(x), 13) or not np.all(np.isfinite(v)):
                raise ParameterError(f"guess(s) must return finite states of shape (len(s), 13), got {v.shape}")
            return v
        return g
    raise ParameterError(f"guess = {guess!r} is neither a ClampedSolution nor a function s -> X(s) (len(s), 13)")


def solve_clamped(problem: ClampedRod, *, z: float | None = None, tension: float | None = None,
                  rotation: float | None = None, perversions: int = 1, guess: Any = None, tol: float = 1e-10,
                  intervals: int | None = None, max_refine: int = 3, estimate: bool = True) -> ClampedSolution:
    """An equilibrium of the clamped rod ``problem`` (module docstring).

    Main arguments: one control, ``z`` (end distance, 0 < z <= L; at z = L the straight rod, whose
    tension is indeterminate under displacement control: the branch's limit, the critical tension,
    is returned), ``tension`` (axial force at the end) or ``rotation`` (end rotation n in turns,
    with ``z``: rotation control at that z; with ``tension``: force control with the end rotated);
    ``perversions`` (the branch, when there is no guess; the result is checked to have that many);
    ``guess`` (a ClampedSolution, or a function s -> X(s) of shape (len(s), 13)).
    Other arguments: ``tol`` (Newton and error-estimate tolerance), ``intervals`` (the first mesh,
    even), ``max_refine`` (mesh refinements for the error estimate), ``estimate`` (False: Newton on
    the first mesh only, no second mesh, ``error_estimate`` NaN; about half the time, for stepping
    along a branch whose mesh was certified once).  A ClampedSolution guess with a ``tangent`` for
    the same control (module docstring) starts Newton from its first-order prediction.

    Raises :class:`ParameterError` for bad input and :class:`ConvergenceError` (with its
    :class:`~tendril.Status`) when Newton's method or the error estimate fails.
    """
    if not isinstance(problem, ClampedRod):
        raise ParameterError(f"problem = {problem!r} is not a ClampedRod; make one with ClampedRod(rod, turns=N)")
    control, value, rot, z_fixed = controls(problem, z, tension, rotation)
    tol = check_real("tol", tol, lo=0.0, hi=1e-2, hi_closed=True)
    perversions = check_int("perversions", perversions, lo=1, hi=20)
    max_refine = check_int("max_refine", max_refine, lo=0, hi=10)
    if not isinstance(estimate, bool):
        raise ParameterError(f"estimate = {estimate!r} must be True or False")
    if intervals is not None:
        intervals = check_int("intervals", intervals, lo=4, hi=10**6)
        if intervals % 2:
            raise ParameterError(f"intervals = {intervals} must be even (the error estimate uses every other point)")
    if intervals is None and isinstance(guess, ClampedSolution) and guess.problem == problem:
        s = guess.s  # the guess's mesh, refined already
    else:
        s, _ = default_mesh(problem, intervals=intervals)
    if control == "z" and value == problem.L:
        # the straight rod: under displacement control its tension is indeterminate (any T); this
        # is the limit z -> L of the branch, at the critical tension where it bifurcates
        T_c = critical_tensions(problem, perversions)[perversions - 1].tension
        return make_solution(problem, s, cm.straight_state(s, T_c), rotation=0.0, error_estimate=0.0,
                             collocation_residual=0.0)
    if guess is None:
        f = _from_straight(problem, control, value, rot, z_fixed, perversions)
    else:
        f = _guess_function(problem, guess)
    bc = ClampedEnds(control, z=value if control == "z" else (z_fixed or 0.0),
                     tension=value if control == "tension" else 0.0, rotation=rot)
    series = _series_of(problem, guess, bc, s) if intervals is None else None
    start = _prediction(problem, guess, bc, s) if intervals is None else None
    if estimate:
        sol = _solve_refined(problem, bc, s, f, rot, tol, max_refine, start, series)
    else:
        fine, tangent = _fine_solve(problem, bc, s, f, tol, start, series)
        sol = make_solution(problem, fine.s, fine.Y, rotation=rot, collocation_residual=fine.residual,
                            iterations=fine.iterations, tangent=tangent)
    if guess is None and sol.perversions != perversions:
        raise ConvergenceError(
            f"the branch of {perversions} perversion(s) from the straight rod does not reach {control} = "
            f"{value:.10g} with that count: the continuation ended on a state with {sol.perversions} (along a "
            "branch a perversion can leave through a clamp); give another value or a guess", Status.OUT_OF_RANGE)
    return sol


def _from_straight(problem: ClampedRod, control: str, value: float, rot: float, z_fixed: float | None,
                   perversions: int) -> Callable[[NDArray], NDArray]:
    """Mesh-value guess from continuation along the branch of ``perversions`` perversions."""
    from ..continuation import palc

    branch_control = "tension" if control == "tension" else "z"
    target = value if control != "rotation" else z_fixed
    if control == "tension":
        T_c = critical_tensions(problem, perversions)[perversions - 1].tension
        if value >= T_c:
            raise ConvergenceError(
                f"the branch of {perversions} perversion(s) from the straight rod does not reach tension = "
                f"{value:.10g}: it bifurcates at the critical tension {T_c:.10g} towards lower tension; give a "
                "tension below it, z, or a guess", Status.OUT_OF_RANGE)
    branch, eq = branch_from_straight(problem, perversions, branch_control, target=target, throw=False)
    _check_reached(branch, branch_control, target, problem.L)
    assert branch.states is not None
    u = branch.states[-1]
    if control == "rotation" and value != 0.0:
        from ..continuation import PALCSettings

        req = ClampedEquations(problem, "rotation", z=target, s=eq.s, first=eq.first)
        lim = (-math.inf, value) if value > 0 else (value, math.inf)
        rb = palc(req.problem_for_continuation(), u, 0.0, settings=PALCSettings(
            ds=0.02, ds_max=0.1, tol=1e-10, max_steps=4000, p_min=lim[0], p_max=lim[1]))
        _check_reached(rb, "rotation", value)
        assert rb.states is not None
        u = rb.states[-1]
        eq = req
    Y = eq.mesh_values(u)
    return _hermite(problem, eq.s, Y)


def _check_reached(branch: Branch, name: str, target: float | None, length: float | None = None) -> None:
    """Raise unless the branch ended at ``target``: at a fold of the branch that turned it back
    before the target (a twisted rod's branch folds back into a tightening loop) the message says
    where, for there is no state on the branch beyond it; else with the reason the run stopped."""
    if target is None:
        return
    got = float(branch.table[name][-1])
    if math.isclose(got, target, rel_tol=1e-9, abs_tol=1e-9):
        return
    start = float(branch.table[name][0])
    folds = [sp for sp in branch.special_points if sp.kind == "fold"
             and min(start, target) < sp.parameter < max(start, target)]
    if folds:
        fold = min(folds, key=lambda sp: abs(sp.parameter - target))
        T = float(branch.table["tension"][fold.index]) if name != "tension" else fold.parameter
        where = f"z/L = {fold.parameter / length:.6g}, " if name == "z" and length else ""
        raise ConvergenceError(
            f"the branch from the straight rod turns back at a fold at {name} = {fold.parameter:.10g} ({where}T = "
            f"{T:.6g}) before reaching {target:.10g}: it has no state there; give a value between the fold and "
            f"{start:.6g}, or a guess on another branch (force_extension draws the diagram)", Status.OUT_OF_RANGE)
    why = next((r for r in reversed(branch.reasons) if r), branch.stop.message)
    raise ConvergenceError(f"the continuation stopped at {name} = {got:.10g} before reaching {target:.10g} "
                           f"({why})", branch.stop)


def equidistributed_mesh(s: NDArray, local_error: NDArray, intervals: int) -> NDArray:
    """A mesh of [s[0], s[-1]] with ``intervals`` (even) intervals on which the local error of the
    order-8 scheme is equidistributed: with ``local_error`` e_k ~ C_k h_k^9 on the intervals of ``s``,
    the new step is h ~ C^(-1/9), i.e. the point density rho_k ~ e_k^(1/9) / h_k (limited to a
    factor 2 between neighbouring intervals and to at least a tenth of its largest value)."""
    h = np.diff(s)
    rho = np.maximum(local_error, 1e-300) ** (1.0 / 9.0) / h
    rho = np.maximum(rho, 0.1 * float(np.max(rho)))
    for _ in range(2):  # at most a factor 2 between neighbours, both ways
        for k in range(1, rho.size):
            rho[k] = max(rho[k], 0.5 * rho[k - 1])
        for k in range(rho.size - 2, -1, -1):
            rho[k] = max(rho[k], 0.5 * rho[k + 1])
    cum = np.concatenate([[0.0], np.cumsum(rho * h)])
    return np.interp(np.linspace(0.0, cum[-1], intervals + 1), cum, s)


def _prediction(problem: ClampedRod, guess: Any, bc: ClampedEnds, s: NDArray
                ) -> tuple[Callable[[NDArray], NDArray], NDArray] | None:
    """The first-order predictor from a guess that carries its tangent on the same mesh
    (:meth:`ClampedTangent.predict`): (mesh-value guess, first stages), or None."""
    if not (isinstance(guess, ClampedSolution) and guess.tangent is not None and guess.problem == problem
            and guess.s is s):
        return None
    pred = guess.tangent.predict(guess.Y, bc)
    if pred is None or not (np.all(np.isfinite(pred[0])) and np.all(np.isfinite(pred[1]))):
        return None
    return _hermite(problem, s, pred[0]), pred[1]


def _series_of(problem: ClampedRod, guess: Any, bc: ClampedEnds, s: NDArray) -> CollocationSeries | None:
    """The Taylor series in z that a guess on this problem and mesh carries
    (:attr:`ClampedTangent.series`), when these clamps differ from its own in z alone; else None."""
    if not (isinstance(guess, ClampedSolution) and guess.problem == problem and guess.s is s
            and guess.tangent is not None and guess.tangent.series is not None):
        return None
    series = guess.tangent.series
    return series if bc.control == "z" and series.ends.rotation == bc.rotation else None


def _fine_solve(problem: ClampedRod, bc: ClampedEnds, s: NDArray, guess: Callable[[NDArray], NDArray],
                tol: float, start: tuple[Callable[[NDArray], NDArray], NDArray] | None,
                series: CollocationSeries | None = None) -> tuple[BVPSolution, ClampedTangent | None]:
    """(solution on the mesh s, its tangent).

    From the Taylor series of the guess when it serves (:func:`tendril.numerics.series.chord_solve`
    with the series' factors; the tangent is the series' derivative): when it has served a
    neighbour before, or its solution came from a neighbour solve (:attr:`CollocationSeries.demand`;
    building a series costs more than Newton's method, so the first neighbour of a solution that
    nobody continued from takes Newton's method and marks the series).  Else, or if the simplified
    Newton method gives up, Newton's method: from the series' prediction when there is one (with
    the one-step rule of an accurate start), else from the first-order prediction ``start``, and
    from ``guess`` if there is none or Newton fails from it (near a fold in the control the tangent
    is large and the prediction can be worse than the neighbour itself).  Newton from a series'
    prediction keeps the stage factors of its last step, a small one, for the series of its result
    (a chain of neighbours factors once per series)."""
    system = ClampedSystem(problem.rod)
    bound = None
    if series is not None and series.uses == 0 and series.demand == 0:
        series.uses += 1  # the first neighbour of this solution: Newton's method, and the series is in demand
    elif series is not None:
        try:
            Y, K, dY, dK, last = series.predict(bc.value, tol)
        except ConvergenceError:  # the Jacobian at the series' point is singular: Newton from the guess
            return _fine_solve(problem, bc, s, guess, tol, start)
        C = series.newton_constant
        if last <= CHORD_START:
            chord = chord_solve(system, bc, s, Y, K, series.lin, tol=tol, newton_constant=C)
            if chord is not None:
                assert chord.stages is not None
                return chord, ClampedTangent(bc, chord.stages, dY, dK, series=series)
        start = (_hermite(problem, s, Y), K)
        bound = NEWTON_MARGIN * max(C, 1.0) if math.isfinite(C) else None  # the one-step rule of an accurate start
    demand = 0 if series is None else series.demand + 1
    carried = math.nan if series is None else series.newton_constant
    if start is not None:
        try:
            fine = solve_collocation(system, bc, s, start[0], tol=tol, stages=start[1], newton_constant=bound,
                                     keep=bound is not None)
        except ConvergenceError:
            fine = solve_collocation(system, bc, s, guess, tol=tol)
    else:
        fine = solve_collocation(system, bc, s, guess, tol=tol)
    fine = _carry(fine, carried)
    return fine, _tangent(system, bc, fine, demand)


def _carry(sol: BVPSolution, newton_constant: float) -> BVPSolution:
    """The solution with the quadratic convergence constant of its predecessor when its own Newton
    solve took too few steps to observe one (the one-step rule of the coarse solve needs it)."""
    if math.isfinite(sol.newton_constant) or not math.isfinite(newton_constant):
        return sol
    return dataclasses.replace(sol, newton_constant=newton_constant)


def _tangent(system: ClampedSystem, bc: ClampedEnds, sol: BVPSolution, demand: int = 0) -> ClampedTangent | None:
    """dY/dp of a converged collocation solution for its clamps' control parameter (None without
    the factored Jacobian), with its Taylor series in z under displacement control (made when first
    used: :class:`~tendril.numerics.series.CollocationSeries`)."""
    if sol.linearisation is None or sol.stages is None:
        return None
    dY, dK = sol.linearisation.sensitivity(bc.right_dp(np.asarray(sol.Y[-1])))
    series = None
    if bc.control == "z":
        factored = sol.linearisation if sol.linearisation.factors is not None else None
        series = CollocationSeries(system, bc, sol.s, sol.Y, sol.stages, newton_constant=sol.newton_constant,
                                   factored=factored, demand=demand)
    return ClampedTangent(bc, sol.stages, dY, dK, series=series)


def _coarse_solve(problem: ClampedRod, bc: ClampedEnds, fine: BVPSolution, tol: float,
                  series: CollocationSeries | None = None) -> BVPSolution:
    """The second-mesh solve of the error estimate: predicted and corrected from the coarse series
    that the fine solution's series keeps (:attr:`CollocationSeries.coarse`) when the fine series
    serves its second neighbour or more (the coarse series' factorisation and coefficients cost
    more than the one-step solve: they pay from their second use on), else (or if that does not
    converge) :func:`tendril.numerics.collocation.solve_coarse`, whose solution's series the fine
    series then keeps."""
    system = ClampedSystem(problem.rod)
    coarse_series = None if series is None or series.uses < 2 else series.coarse
    if coarse_series is not None:
        try:
            Y, K, _, _, _ = coarse_series.predict(bc.value, tol)
            chord = chord_solve(system, bc, coarse_series.s, Y, K, coarse_series.lin, tol=tol)
        except ConvergenceError:  # its Jacobian is singular
            chord = None
        if chord is not None:
            return chord
    coarse = solve_coarse(system, bc, fine, tol=tol)
    if series is not None and coarse.stages is not None and (series.coarse is None or coarse_series is not None):
        series.coarse = CollocationSeries(system, bc, coarse.s, coarse.Y, coarse.stages)
    return coarse


def _solve_refined(problem: ClampedRod, bc: ClampedEnds, s: NDArray, guess: Callable[[NDArray], NDArray],
                   rotation: float, tol: float, max_refine: int,
                   start: tuple[Callable[[NDArray], NDArray], NDArray] | None = None,
                   series: CollocationSeries | None = None) -> ClampedSolution:
    """The solution on the mesh s (:func:`_fine_solve`: from the guess's ``series`` or the
    first-order prediction ``start`` if given) and on every other point of it; while the error
    estimate misses SAFETY tol, a new mesh with more intervals and the local error equidistributed
    (:func:`equidistributed_mesh`)."""
    goal = SAFETY * tol
    est = math.inf
    N = s.size - 1
    for _ in range(max_refine + 1):
        fine, tangent = _fine_solve(problem, bc, s, guess, tol, start, series)
        s1, Y1 = np.asarray(fine.s), np.asarray(fine.Y)
        coarse = _coarse_solve(problem, bc, fine, tol, None if tangent is None else tangent.series)
        diff = np.max(np.abs(coarse.Y - Y1[::2]), axis=1) / 255.0
        est = float(np.max(diff))
        if est <= goal:
            return make_solution(problem, s1, Y1, rotation=rotation, error_estimate=est,
                                 collocation_residual=fine.residual, iterations=fine.iterations + coarse.iterations,
                                 tangent=tangent)
        N = 2 * math.ceil(N * max(1.25, 1.1 * (est / goal) ** 0.125) / 2)
        # the local error of each interval of the coarse mesh: the growth of the difference over it
        local = np.abs(np.diff(diff)) + 1e-3 * est
        s = equidistributed_mesh(s1[::2], local, N)
        guess, start, series = _hermite(problem, s1, Y1), None, None
    raise ConvergenceError(f"clamped rod: error estimate {est:.3g} above {goal:.3g} = {SAFETY:g} tol after "
                           f"{max_refine} mesh refinements ({N} intervals); loosen tol or raise max_refine",
                           Status.TOLERANCE_NOT_MET)
