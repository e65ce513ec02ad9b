"""Following solutions of F(u, p) = 0 in a parameter p: the one place that does continuation.

Modelled on BifurcationKit.jl (a problem, settings for the method, a :class:`Branch` with a
status per point and its special points) and on diffrax for failures (``throw=True`` raises
:class:`~tendril._validate.ConvergenceError` with the numbers and the
:class:`~tendril._validate.Status`; ``throw=False`` records the failed point and returns what was
found).  It knows nothing of rods: a problem is a residual, optionally its derivatives, a monitor
of the quantities to record and a builder of the caller's solution objects.

Which to use:

* :func:`palc` (pseudo-arclength continuation, Keller 1977; Allgower & Georg 2003): the general
  method.  It passes folds (turning points), locates folds and branch points on the way, and
  :func:`switch_branch` continues the other branch through a simple branch point.
* :func:`natural` (steps in the parameter with a polynomial predictor): simpler and exactly on the
  parameter values you want, but it cannot pass a fold; it stops there with ``Status.SINGULAR``.
* :func:`follow`: natural continuation over given values with a black-box solver (shooting,
  collocation) that predicts from the neighbours it is handed, with step halving on failure; for
  families computed by solvers that are not of the form F(u, p) = 0 with a Jacobian.

Submodules: :mod:`.problem` (the problem and the settings), :mod:`.newton` (the corrector),
:mod:`.palc`, :mod:`.natural`, :mod:`.branch` (the results).  SciPy is imported only when a solve
runs.
"""

from __future__ import annotations

from .branch import Branch, SpecialPoint
from .natural import Failure, FollowResult, follow, natural
from .palc import palc, switch_branch
from .problem import ContinuationProblem, NaturalSettings, PALCSettings

__all__ = [
    "Branch",
    "SpecialPoint",
    "ContinuationProblem",
    "PALCSettings",
    "NaturalSettings",
    "palc",
    "switch_branch",
    "natural",
    "follow",
    "Failure",
    "FollowResult",
]
