"""Finite rods clamped at both ends (issue 9; docs/architecture.md, "Adding a problem").

* :class:`ClampedRod` (:mod:`.problem`): a Rod of length L (or N natural turns) clamped at both ends.
* :func:`solve_clamped` (:mod:`.solve`): one equilibrium under displacement (``z``), force
  (``tension``) or rotation control, on the branch with ``perversions`` perversions or from a guess;
  :func:`branch_from_straight`: the branch from a bifurcation of the straight state.
* :class:`ClampedSolution` (:mod:`.solution`): the solution on [0, L] (a RodSolution) with its end
  reactions, energy, topology (:mod:`.topology`) and diagnostics.
* :class:`ClampedEquations` (:mod:`.equations`): the discretised equations F(u, p) = 0 for
  :mod:`tendril.continuation`.
* :func:`critical_tensions` (:mod:`.linear`): where the straight clamped rod bifurcates.
* :func:`stability` (:mod:`.stability`): the index of the second variation under displacement and
  under force control; :func:`force_extension` (:mod:`.branches`): the branches from the straight
  state with their stability, :func:`branches_through` the branches through given states;
  :func:`quasistatic` (:mod:`.quasistatic`): loading and unloading with jumps at folds and branch
  points (:class:`Jump`), landing where :func:`descend` (a descent of the discretised energy from
  the perturbed state, :class:`Descent`) takes it.
"""

from __future__ import annotations

from .branches import branches_through, force_extension
from .equations import ClampedEquations, default_mesh
from .linear import CriticalTension, critical_tensions, threshold_tension
from .problem import ClampedRod
from .quasistatic import Jump, Quasistatic, quasistatic, state_from_frames
from .solution import ClampedDiagnostics, ClampedSolution
from .solve import branch_from_straight, solve_clamped
from .stability import Descent, Stability, descend, stability

__all__ = [
    "ClampedRod",
    "ClampedEquations",
    "ClampedSolution",
    "ClampedDiagnostics",
    "CriticalTension",
    "branch_from_straight",
    "critical_tensions",
    "default_mesh",
    "solve_clamped",
    "threshold_tension",
    "force_extension",
    "quasistatic",
    "Quasistatic",
    "stability",
    "Stability",
    "branches_through",
    "Jump",
    "state_from_frames",
    "descend",
    "Descent",
]
