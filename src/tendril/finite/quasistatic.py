"""Quasi-static loading and unloading of the clamped rod (issue 9, item 4): :func:`quasistatic`.

The end distance follows ``z_path`` (loading and unloading: any sequence in (0, L]).  The rod stays
on the stable branch it is on: each step is pseudo-arclength continuation in z
(:func:`tendril.continuation.palc`) from the current state to the next z.  Where the branch folds
back before reaching it (a fold: the state there has lost its stability under displacement control)
or where the state reached is unstable (index > 0, :mod:`tendril.finite.stability`; a branch point
passed), the rod jumps: it lands on the stable equilibrium at that z of lowest energy among the
branches from the first ``perversions`` bifurcations of the straight rod
(the "continuation to the nearest stable branch" of the issue).  The result records each point's
state, whether it is a jump, and the branch (mode) it is on, so that the force-extension loop with
its hysteresis comes out of one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, Status, check_int
from .problem import ClampedRod
from .solution import ClampedSolution

__all__ = ["Quasistatic", "quasistatic"]


@immutable
@dataclass(frozen=True)
class Quasistatic:
    """The states along a quasi-static path: ``z`` (the path), ``tension``, ``energy``, ``torque``,
    ``perversions``, ``mode`` (the branch: its bifurcation from the straight rod), ``jump`` (True
    where the rod jumped to reach this point), ``index`` (stability index under displacement control,
    0 everywhere the path is stable) and ``solutions`` (the :class:`ClampedSolution` of each point)."""

    z: NDArray
    tension: NDArray
    energy: NDArray
    torque: NDArray
    perversions: NDArray
    mode: NDArray
    jump: NDArray
    index: NDArray
    solutions: tuple[Any, ...]

    @property
    def jumps(self) -> NDArray:
        """Indices of the points reached by a jump."""
        return np.flatnonzero(self.jump)

    def to_dict(self) -> dict[str, Any]:
        return {k: [float(v) for v in getattr(self, k)] for k in ("z", "tension", "energy", "torque", "perversions",
                                                                   "mode", "index")} | \
            {"jump": [bool(v) for v in self.jump]}


def _candidates(problem: ClampedRod, z: float, modes: int) -> list[tuple[int, ClampedSolution]]:
    from .solve import solve_clamped

    out = []
    for j in range(1, modes + 1):
        try:
            out.append((j, solve_clamped(problem, z=z, perversions=j)))
        except ConvergenceError:
            continue
    return out


def quasistatic(problem: ClampedRod, z_path: ArrayLike, *, perversions: int = 3, start: ClampedSolution | None = None
                ) -> Quasistatic:
    """Load and unload the clamped rod ``problem`` along the end distances ``z_path`` (module
    docstring).  ``start``: the state at z_path[0] (default: the one-perversion branch there);
    ``perversions``: how many branches from the straight rod are candidates for a jump."""
    from ..continuation import PALCSettings, palc
    from .equations import ClampedEquations
    from .solve import solve_clamped
    from .stability import stability

    if not isinstance(problem, ClampedRod):
        raise ParameterError(f"problem = {problem!r} is not a ClampedRod")
    zs = np.asarray(z_path, dtype=float).ravel()
    L = problem.L
    if zs.size < 2 or not np.all(np.isfinite(zs)) or np.any((zs <= 0) | (zs > L)):
        raise ParameterError(f"z_path must hold at least two end distances in (0, L = {L:.12g}]; got {zs.size} values"
                             + (f" in [{zs.min():.6g}, {zs.max():.6g}]" if zs.size else ""))
    perversions = check_int("perversions", perversions, lo=1, hi=20)
    eq = ClampedEquations(problem, "z")
    sol = start if start is not None else solve_clamped(problem, z=float(zs[0]), perversions=1)
    mode = 1
    out: list[tuple[ClampedSolution, int, bool, int]] = [(sol, mode, False, stability(sol).index_displacement)]
    u = eq.pack(sol.state)
    for z_new in zs[1:]:
        z_old = float(out[-1][0].z)
        jumped = False
        new: ClampedSolution | None = None
        if z_new != z_old:
            down = z_new < z_old
            lo, hi = (float(z_new), math.inf) if down else (-math.inf, float(z_new))
            st = PALCSettings(ds=0.05, ds_max=max(0.5, 0.02 * L), tol=1e-10, max_steps=400, p_min=lo, p_max=hi)
            br = palc(eq.problem_for_continuation(), u, z_old, settings=st, direction=-1 if down else 1, throw=False)
            reached = br.status[-1].ok and math.isclose(float(br.values[-1]), z_new, rel_tol=1e-9, abs_tol=1e-12)
            folded = any(sp.kind == "fold" for sp in br.points("fold"))
            if reached and not folded:
                new = eq.unpack(br.states[-1], float(z_new))  # type: ignore[index]
        else:
            new = out[-1][0]
        idx = stability(new).index_displacement if new is not None else 1
        if new is None or idx > 0:
            stable = [(c.energy, j, c) for j, c in _candidates(problem, float(z_new), perversions)
                      if stability(c).index_displacement == 0]
            if not stable:
                raise ConvergenceError(f"quasistatic: no stable state found at z = {z_new:.10g} after the rod left its "
                                       f"branch (mode {mode}); try more perversions (candidates) or a finer z_path",
                                       Status.SINGULAR)
            _, mode, new = min(stable, key=lambda t: t[0])
            jumped, idx = True, 0
        assert new is not None
        out.append((new, mode, jumped, idx))
        u = eq.pack(new.state)
    sols = tuple(o[0] for o in out)
    return Quasistatic(np.array([s.z for s in sols]), np.array([s.tension for s in sols]),
                       np.array([s.energy for s in sols]), np.array([s.torque for s in sols]),
                       np.array([s.perversions for s in sols], dtype=float), np.array([o[1] for o in out], dtype=float),
                       np.array([o[2] for o in out], dtype=bool), np.array([o[3] for o in out], dtype=float), sols)
