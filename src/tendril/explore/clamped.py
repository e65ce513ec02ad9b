"""The explorer's finite rod: N natural turns (length L = 2 pi N/K) clamped at both ends at the end
distance z (issue 9, :mod:`tendril.finite`), computed by :func:`tendril.finite.solve_clamped`
warm-started from the nearest recent solution of the same problem (``guess=``; from the straight
state by continuation on the one-perversion branch otherwise), drawn like the perversion: the tube,
self-contact, the orbit (curvature, twist) in the plane of the ellipse (50), the profiles along s and
the point (z/L, T) beside the perversion spring (60) of the infinite rod.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .._validate import ConvergenceError, ParameterError
from .._version import __version__
from ..finite import ClampedRod, ClampedSolution, solve_clamped
from ..geometry.frame import Shape, rod_shape
from ..helices.equilibria import asymptotic_helix
from ..orbits.vocabulary import json_safe
from .compute import (
    contact_points,
    file_data,
    plane_data,
    profile_data,
    ring_count,
    spring_data,
    tube_data,
)
from .params import ClampedView

__all__ = ["ClampedExplorer", "python_call"]

#: Recent solutions kept for warm starts.
RECENT = 8


class ClampedExplorer:
    """The finite-rod computations of the page, with the recent solutions for warm starts."""

    def __init__(self) -> None:
        self._recent: list[ClampedSolution] = []

    def solution(self, view: ClampedView) -> tuple[ClampedSolution, bool]:
        """(the clamped solution of ``view``, whether it was warm-started from a recent one)."""
        problem = ClampedRod(view.rod, turns=view.N)
        z = view.z * problem.L
        prev = min((s for s in self._recent if s.problem == problem), default=None, key=lambda s: abs(s.z - z))
        if prev is not None and prev.z == z:
            return prev, True
        sol: ClampedSolution | None = None
        if prev is not None:
            try:
                sol = solve_clamped(problem, z=z, guess=prev)
            except ConvergenceError:
                sol = None
        warm = sol is not None
        if sol is None:
            sol = solve_clamped(problem, z=z)
        self._recent = [s for s in self._recent if s is not sol][-(RECENT - 1):] + [sol]
        return sol, warm

    @staticmethod
    def shape(sol: ClampedSolution) -> Shape:
        L = sol.problem.L
        return rod_shape(sol, np.linspace(0.0, L, ring_count(L)), max_step=0.1)

    def view(self, view: ClampedView) -> dict[str, Any]:
        """Everything the page draws, as JSON values."""
        t0 = time.perf_counter()
        sol, warm = self.solution(view)
        t_solve = time.perf_counter() - t0
        shape = self.shape(sol)
        rod, d, T = view.rod, sol.diagnostics, sol.tension
        doc = sol.to_dict()
        contacts = contact_points(shape, view.D)
        numbers: dict[str, Any] = {
            "finite": True, "T": T, "z": sol.z, "L": sol.problem.L, "N": view.N, "z_fraction": view.z,
            "perversions": sol.perversions, "torque": sol.torque, "energy": sol.energy, "Lk": doc["Lk"],
            "Tw": doc["Tw"], "Wr": doc["Wr"], "max_curvature": sol.max_curvature, "bc_residual": d.bc_residual,
            "collocation_residual": d.collocation_residual, "drift": d.drift, "wrench_drift": d.wrench_drift,
            "error_estimate": d.error_estimate, "intervals": d.intervals, "iterations": d.iterations,
            "method": "clamped collocation", "warm_start": warm, "K": rod.K, "Lambda": rod.Lambda,
            "Gamma": rod.Gamma, "D": view.D, "contact_points": len(contacts["x"]) // 2, "solve_ms": 1e3 * t_solve,
        }
        plane = plane_data(rod, view.D)
        try:  # the helices of the infinite rod at this tension, for comparison
            h = asymptotic_helix(rod, T)
            plane = plane | {"helices": {"kappa": [h.curvature] * 2, "tau": [h.torsion, -h.torsion]}}
        except ParameterError:  # T <= 0 or beyond K^2/Gamma
            plane = plane | {"helices": {"kappa": [], "tau": []}}
        out = {"query": view.query, "tube": tube_data(shape, view.D), "contacts": contacts, "plane": plane,
               "spring": {**spring_data(rod), "point": [view.z, T]}, "python": python_call(view),
               "profiles": profile_data(shape)}
        numbers["compute_ms"] = 1e3 * (time.perf_counter() - t0)
        out["numbers"] = json_safe(numbers)
        return out

    def download(self, view: ClampedView, fmt: str) -> bytes:
        """The file ``fmt`` of ``view`` (as :func:`tendril.explore.compute.file_data`; JSON: ``to_dict()``)."""
        sol, _ = self.solution(view)
        doc = {"tendril_version": __version__, "view": view.query, **sol.to_dict()}
        return file_data(self.shape(sol), fmt, doc, view.D)


def python_call(view: ClampedView) -> str:
    """The ``tendril`` calls that reproduce ``view``."""
    q = view.query
    rod = (f"tendril.Rod(Lambda=1.0, Gamma=1 / (1 + {q['nu']!r}))" if "nu" in q
           else f"tendril.Rod(Lambda={q['Lambda']!r}, Gamma={q['Gamma']!r})")
    return ("import numpy as np\n\nimport tendril\nfrom tendril.finite import ClampedRod, solve_clamped\n\n"
            f"problem = ClampedRod({rod}, turns={view.N!r})\n"
            f"sol = solve_clamped(problem, z={view.z!r} * problem.L)  # the end distance, a fraction of L\n"
            "shape = tendril.rod_shape(sol, np.linspace(0, problem.L, 801))\n"
            f"mesh = tendril.tube_mesh(shape, {view.D!r})\n"
            "print(sol.tension, sol.perversions, sol.energy)\n")
