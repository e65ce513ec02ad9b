"""A solution of the clamped rod on [0, L] (issue 9, item 1): :class:`ClampedSolution`, a
:class:`~tendril.model.solution.RodSolution`, so that frames, contact, meshes and export read it
(``evaluate`` gives the 6-component (F, kappa) of (22); :meth:`ClampedSolution.state` the full
(x, q, F, kappa)).

Between mesh points the state is one Gauss step (4 stages, order 8, as the mesh) from the mesh
point on the left, so it has the mesh's accuracy everywhere.  Quantities (paper notation):

* ``tension`` = n3(L), the axial force on the rod at the clamp s = L (n = R F, eq. (17)); ``z`` = x3(L);
  ``torque`` = m3(L), the axial moment there (m = R M, eq. (19));
* :meth:`~ClampedSolution.end_reactions`: force and moment that each clamp exerts on the rod
  (at s = L: n(L), m(L); at s = 0: -n(0), -m(0));
* ``energy`` = 1/2 int (kappa1 - K)^2 + Lambda kappa2^2 + Gamma (kappa3 - tau0)^2 ds (eq. (20)), by
  5-point Gauss-Legendre quadrature on every mesh interval;
* topology (:mod:`tendril.finite.topology`): twist Tw, writhe Wr (Fuller's formula against the
  straight rod along e3: the closure of both ends by straight half-lines along e3 to infinity), link
  Lk = Tw + Wr (= the end rotation n for every state joined to the straight one without the
  tangent passing through -e3), the perversion count and the turns of each helical segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import ConvergenceError, ParameterError, Status
from ..model import clamped as cm
from ..model.kirchhoff import moment
from ..model.rod import Rod
from ..model.solution import RodSolution, arclength
from ..numerics import kernels as kn
from ..numerics.bc import ClampedEnds
from ..numerics.collocation import ClampedSystem
from . import topology
from .problem import ClampedRod

if TYPE_CHECKING:
    from ..geometry.thickness import SelfIntersection, Thickness
    from ..numerics.series import CollocationSeries

__all__ = ["ClampedSolution", "ClampedDiagnostics", "ClampedTangent", "make_solution", "SOLUTION_KEYS"]

#: the keys of :meth:`ClampedSolution.to_dict` (scalars), in order
#: the relative stage residual of the Gauss steps that evaluate a solution between its mesh points
#: (:meth:`ClampedSolution.state`): the state is then exact to about h times this
STAGE_TOL = 1e-14

SOLUTION_KEYS = ("K", "Lambda", "Gamma", "tau0", "L", "turns", "z", "T", "rotation", "torque", "perversions",
                 "max_curvature", "energy", "Tw", "Wr", "Lk", "bc_residual", "norm_drift", "wrench_drift",
                 "drift", "error_estimate", "intervals")

_GL5 = np.polynomial.legendre.leggauss(5)
#: samples per mesh interval of the perversion count, the turns and the maximum-curvature bracket
DENSE_STEPS = 16


@dataclass(frozen=True)
class ClampedDiagnostics:
    """How well a clamped solution is certified: ``bc_residual`` (max over the 13 end conditions),
    ``collocation_residual`` (max over the discrete equations, the last Newton residual),
    ``norm_drift`` (max | |q| - 1 |: the frame's orthonormality), ``wrench_drift`` (spread of n and
    m + x x n along the mesh, conserved by (17)-(18)), ``drift`` (spread of |F|^2 and F.M, (24)-(25)),
    ``error_estimate`` (max state difference from the solution on every other mesh point / 255,
    the order-8 estimate; NaN when not computed), ``intervals`` of the mesh, Newton ``iterations``."""

    bc_residual: float
    collocation_residual: float
    norm_drift: float
    wrench_drift: float
    drift: float
    error_estimate: float
    intervals: int
    iterations: int


@dataclass(frozen=True, eq=False)
class ClampedTangent:
    """The derivative of a collocation solution with respect to its control parameter (the implicit
    function theorem on the discrete equations, from the factored Jacobian of the last Newton step:
    :meth:`tendril.numerics.collocation.BandLinearisation.sensitivity`): the clamps ``ends`` it was
    solved for (their ``control`` and ``value``), the Gauss stage derivatives ``stages`` (N, 4, 13)
    of the solution, and dY/dp (N+1, 13) and dK/dp (N, 4, 13).  Read-only arrays.  Under
    displacement control also the Taylor ``series`` of the discrete solution in z about the
    solution Newton's method last converged to (:class:`tendril.numerics.series.CollocationSeries`,
    shared by the solutions corrected from it, whose tangent is the series' derivative), from which
    :func:`~tendril.finite.solve_clamped` predicts and corrects a neighbour without a new
    linearisation."""

    ends: ClampedEnds
    stages: NDArray
    dY: NDArray
    dstages: NDArray
    series: CollocationSeries | None = None

    def __post_init__(self) -> None:
        for name in ("stages", "dY", "dstages"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def predict(self, Y: NDArray, ends: ClampedEnds) -> tuple[NDArray, NDArray] | None:
        """The first-order prediction (Y + dp dY/dp, K + dp dK/dp) of the solution for the clamps
        ``ends``, dp = ends.value - self.ends.value, when only the control parameter differs (else None)."""
        mine = (self.ends.control, self.ends.z, self.ends.tension, self.ends.rotation)
        theirs = (ends.control, ends.z, ends.tension, ends.rotation)
        k = ("z", "tension", "rotation").index(ends.control) + 1
        if mine[0] != theirs[0] or mine[1:k] + mine[k + 1:] != theirs[1:k] + theirs[k + 1:]:
            return None
        dp = ends.value - self.ends.value
        return np.asarray(Y) + dp * self.dY, self.stages + dp * self.dstages


@dataclass(frozen=True, eq=False)
class ClampedSolution(RodSolution):
    """An equilibrium of the clamped rod ``problem`` with the end frame rotated by 2 pi ``rotation``
    about e3: mesh ``s`` of [0, L] and the 13-component state ``Y`` on it (read-only), and where the
    solver had its factored Jacobian, the ``tangent`` dY/dp (the first-order predictor of
    :func:`~tendril.finite.solve_clamped` from this solution as a guess; None otherwise)."""

    problem: ClampedRod
    s: NDArray
    Y: NDArray
    rotation: float
    diagnostics: ClampedDiagnostics
    _stage_cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)
    tangent: ClampedTangent | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("s", "Y"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    # -- the RodSolution interface ---------------------------------------------------------------
    @property
    def rod(self) -> Rod:  # type: ignore[override]
        return self.problem.rod

    @property
    def domain(self) -> tuple[float, float]:  # type: ignore[override]
        return (0.0, self.problem.L)

    @property
    def turn_length(self) -> float:
        return self.problem.turn_length

    @property
    def core_half_length(self) -> float:
        return 0.5 * self.problem.L

    def state(self, s: ArrayLike) -> NDArray:
        """(x, q, F, kappa) at arclength ``s`` in [0, L]: shape (13,) or s.shape + (13,)."""
        x = arclength(s)
        L = self.problem.L
        if np.any((x < 0.0) | (x > L)):
            bad = x[(x < 0.0) | (x > L)].ravel()[0]
            raise ParameterError(f"s = {bad:.12g} is out of range; valid range: [0, {L:.12g}] (the rod)")
        flat = x.ravel()
        i = np.clip(np.searchsorted(self.s, flat, side="right") - 1, 0, self.s.size - 2)
        h = flat - self.s[i]
        y0 = np.ascontiguousarray(np.vstack([self.Y[i], self.Y[-1:]]))
        system = ClampedSystem(self.rod)
        # first stages: g at the stage points of the quintic spline through the mesh values (within
        # O(h^6) of the stages: two Newton iterations where the constant g(Y_i) takes five or more)
        c = self.s[i][:, None] + h[:, None] * kn.GAUSS_C[None, :]
        K0 = system.rhs(self._spline()(c.ravel())).reshape(flat.size, kn.GAUSS_C.size, 13)
        K0 = np.ascontiguousarray(K0)
        out = np.empty((flat.size, 13))
        worst = kn.gauss_partial_steps(y0, K0, np.ascontiguousarray(h), system.reference, system.params,
                                       kn.GAUSS_A, kn.GAUSS_B, STAGE_TOL, 12, out)
        if not worst <= STAGE_TOL:
            raise ConvergenceError(f"evaluating the clamped rod between mesh points: the Gauss stage equations "
                                   f"did not converge (relative residual {worst:.3g} > {STAGE_TOL:g}); the "
                                   "solution's mesh is too coarse for its curvature: solve again with more "
                                   "intervals", Status.DIVERGED)
        return out.reshape(x.shape + (13,))

    def _spline(self) -> Any:
        """The quintic interpolating spline of the mesh values (cubic Hermite on short meshes; cached)."""
        if "spline" not in self._stage_cache:
            if self.s.size < 8:
                from ..numerics.collocation import cubic_hermite

                self._stage_cache["spline"] = cubic_hermite(ClampedSystem(self.rod), self.s, np.asarray(self.Y))
            else:
                from scipy.interpolate import make_interp_spline

                self._stage_cache["spline"] = make_interp_spline(self.s, self.Y, k=5)
        return self._stage_cache["spline"]

    def _dense(self) -> tuple[NDArray, NDArray]:
        """Samples on :data:`DENSE_STEPS` equal steps per mesh interval (cached) of the quintic
        spline of the mesh values, for the perversion count, the turns and the bracket of the
        maximum curvature: within O(h^6) of the solution (2e-6 on the benchmark's 10-turn rod, the
        turns to 1e-6) for a twentieth of the cost of :meth:`state` (1.1 ms against 26 ms for
        the 4865 samples of that rod)."""
        if "dense" not in self._stage_cache:
            s = np.linspace(0.0, self.problem.L, DENSE_STEPS * (self.s.size - 1) + 1)
            self._stage_cache["dense"] = (s, np.asarray(self._spline()(s)))
        return self._stage_cache["dense"]

    def evaluate(self, s: ArrayLike) -> NDArray:
        """(F1, F2, F3, kappa1, kappa2, kappa3) at ``s`` (the RodSolution interface)."""
        return self.state(s)[..., 7:13]

    def centerline(self, s: ArrayLike) -> NDArray:
        """x(s), shape (3,) or s.shape + (3,)."""
        return self.state(s)[..., 0:3]

    def frames_at(self, s: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """(unit quaternions (n, 4), centerline (n, 3), (F, kappa) (n, 6)) at the arclengths ``s``:
        what :func:`tendril.geometry.rod_shape` reads instead of integrating the frame again."""
        X = self.state(np.atleast_1d(np.asarray(s, dtype=float)))
        q = X[:, 3:7] / np.linalg.norm(X[:, 3:7], axis=1, keepdims=True)
        return q, X[:, 0:3], X[:, 7:13]

    def frame(self, s: ArrayLike) -> NDArray:
        """The directors as the columns of R(s) = (d1, d2, d3), shape (..., 3, 3)."""
        return cm.rotation_matrix(self.state(s)[..., 3:7])

    # -- end quantities --------------------------------------------------------------------------
    @property
    def z(self) -> float:
        """x3(L), the end distance."""
        return float(self.Y[-1, 2])

    @property
    def tension(self) -> float:
        """n3(L): the axial force on the rod at s = L (positive: the rod is pulled)."""
        return float(cm.spatial_force(self.Y[-1])[2])

    @property
    def torque(self) -> float:
        """m3(L): the axial moment on the rod at s = L."""
        return float(cm.spatial_moment(self.Y[-1], self.rod)[2])

    def end_reactions(self) -> dict[str, NDArray]:
        """Force and moment that the clamps exert on the rod (fixed frame): "force_0", "moment_0" at
        s = 0 (-n(0), -m(0)) and "force_L", "moment_L" at s = L (n(L), m(L))."""
        a, b = self.Y[0], self.Y[-1]
        return {"force_0": -cm.spatial_force(a), "moment_0": -cm.spatial_moment(a, self.rod),
                "force_L": cm.spatial_force(b), "moment_L": cm.spatial_moment(b, self.rod)}

    # -- along the rod ---------------------------------------------------------------------------
    def _quadrature(self) -> tuple[NDArray, NDArray, NDArray]:
        """5-point Gauss-Legendre nodes, weights and states on every mesh interval (cached)."""
        if "quad" not in self._stage_cache:
            x, w = _GL5
            a, b = self.s[:-1, None], self.s[1:, None]
            nodes = (0.5 * (a + b) + 0.5 * (b - a) * x[None, :]).ravel()
            weights = (0.5 * (b - a) * w[None, :]).ravel()
            self._stage_cache["quad"] = (nodes, weights, self.state(nodes))
        return self._stage_cache["quad"]

    @cached_property
    def energy(self) -> float:
        """Elastic energy 1/2 int (kappa1 - K)^2 + Lambda kappa2^2 + Gamma (kappa3 - tau0)^2 ds (eq. (20))."""
        _, w, X = self._quadrature()
        r = self.rod
        k = X[:, 10:13]
        dens = (k[:, 0] - r.K) ** 2 + r.Lambda * k[:, 1] ** 2 + r.Gamma * (k[:, 2] - r.tau0) ** 2
        return float(0.5 * np.sum(w * dens))

    @cached_property
    def max_curvature(self) -> float:
        """max over [0, L] of sqrt(kappa1^2 + kappa2^2): the largest dense sample, refined to the
        zero of its derivative kappa1 kappa1' + kappa2 kappa2' (kappa' from (29)-(31)) between the
        neighbouring samples by Brent's method (to 1e-13 in s), where they bracket it."""
        s, X = self._dense()
        c = np.hypot(X[:, 10], X[:, 11])
        i = int(np.argmax(c))
        best = float(c[i])
        if not 0 < i < s.size - 1:
            return best

        def slope(x: float) -> float:
            st = self.state(x)
            dk = cm.rhs(st, self.rod)[10:12]
            return float(st[10] * dk[0] + st[11] * dk[1])

        a, b = float(s[i - 1]), float(s[i + 1])
        if slope(a) > 0.0 > slope(b):
            from scipy.optimize import brentq  # not at import time

            st = self.state(brentq(slope, a, b, xtol=1e-13))
            best = max(best, math.hypot(st[10], st[11]))
        return best

    @cached_property
    def perversions(self) -> int:
        """The number of perversions: sign changes of the local handedness along the rod
        (:func:`tendril.finite.topology.handedness_segments`)."""
        return len(self.segments) - 1

    @cached_property
    def segments(self) -> tuple[topology.Segment, ...]:
        """The helical segments between perversions (and the clamps), with their handedness and turns."""
        s, X = self._dense()
        return topology.handedness_segments(s, X, self.rod, self.turn_length)

    @property
    def helix_turns(self) -> tuple[float, ...]:
        """Signed turns of each helical segment (positive: right-handed)."""
        return tuple(seg.turns for seg in self.segments)

    @cached_property
    def twist(self) -> float:
        """Tw = (1/2 pi) int kappa3 ds."""
        _, w, X = self._quadrature()
        return float(np.sum(w * X[:, 12]) / (2 * math.pi))

    @cached_property
    def writhe(self) -> float:
        """Wr by Fuller's formula against the straight rod along e3 (module docstring)."""
        nodes, w, X = self._quadrature()
        return topology.fuller_writhe(w, X)

    @property
    def link(self) -> float:
        """Lk = Tw + Wr (Calugareanu-White-Fuller, closure along e3)."""
        return self.twist + self.writhe

    def self_intersection(self, *, ds: float = 0.05) -> SelfIntersection | None:
        """Where the centerline passes through itself (:func:`tendril.geometry.first_self_intersection`)."""
        from ..geometry.thickness import first_self_intersection

        return first_self_intersection(self, (0.0, self.problem.L), ds=ds)

    def max_diameter(self, *, ds: float = 0.05) -> Thickness:
        """The largest admissible rod diameter D (:func:`tendril.geometry.max_diameter`: curvature and
        inter-coil contact, as for the infinite rod)."""
        from ..geometry.thickness import max_diameter

        return max_diameter(self, (0.0, self.problem.L), ds=ds)

    # -- output ----------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The scalars of :data:`SOLUTION_KEYS` and "helix_turns", JSON-safe (NaN as null with its
        reason under "null_reasons")."""
        d, r, p = self.diagnostics, self.rod, self.problem
        vals: dict[str, Any] = {
            "K": r.K, "Lambda": r.Lambda, "Gamma": r.Gamma, "tau0": r.tau0, "L": p.L, "turns": p.turns,
            "z": self.z, "T": self.tension, "rotation": self.rotation, "torque": self.torque,
            "perversions": self.perversions, "max_curvature": self.max_curvature, "energy": self.energy,
            "Tw": self.twist, "Wr": self.writhe, "Lk": self.link, "bc_residual": d.bc_residual,
            "norm_drift": d.norm_drift, "wrench_drift": d.wrench_drift, "drift": d.drift,
            "error_estimate": d.error_estimate, "intervals": d.intervals,
        }
        out: dict[str, Any] = {}
        reasons = {}
        for k in SOLUTION_KEYS:
            v = vals[k]
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
                reasons[k] = "not computed (no second mesh)" if k == "error_estimate" else "not finite"
            else:
                out[k] = v
        out["helix_turns"] = list(self.helix_turns)
        if reasons:
            out["null_reasons"] = reasons
        return out

    def summary(self) -> list[tuple[str, Any]]:
        """(label, value) rows for printing, labels from :data:`tendril.orbits.vocabulary.LABELS`."""
        from ..orbits.vocabulary import LABELS

        return [(LABELS.get(k, k), v) for k, v in self.to_dict().items() if k != "null_reasons"]

    def __repr__(self) -> str:
        return (f"ClampedSolution(L={self.problem.L:.6g}, z={self.z:.10g}, T={self.tension:.10g}, "
                f"rotation={self.rotation:g}, intervals={self.s.size - 1})")


def make_solution(problem: ClampedRod, s: NDArray, Y: NDArray, *, rotation: float = 0.0,
                  error_estimate: float = math.nan, collocation_residual: float = math.nan,
                  iterations: int = 0, tangent: ClampedTangent | None = None) -> ClampedSolution:
    """A :class:`ClampedSolution` from mesh values, with its diagnostics computed."""
    Y = np.asarray(Y, dtype=float)
    rod = problem.rod
    bc = ClampedEnds("z", z=float(Y[-1, 2]), rotation=rotation)
    rl = bc.left(Y[0])[0]
    rr = bc.right(Y[-1])[0]
    bc_res = float(max(np.max(np.abs(rl)), np.max(np.abs(rr[[0, 1, 3, 4, 5]]))))
    norm_drift = float(np.max(np.abs(np.linalg.norm(Y[:, 3:7], axis=1) - 1.0)))
    W = cm.wrench_drift(Y, rod)
    wrench = float(np.max(np.ptp(W, axis=0)))
    FM = np.stack([np.sum(Y[:, 7:10] ** 2, axis=1),
                   np.sum(Y[:, 7:10] * moment(Y[:, 7:13], rod), axis=1)], axis=1)
    drift = float(np.max(np.ptp(FM, axis=0)))
    diag = ClampedDiagnostics(bc_res, float(collocation_residual), norm_drift, wrench, drift, float(error_estimate),
                              int(s.size - 1), int(iterations))
    return ClampedSolution(problem, s, Y, float(rotation), diag, tangent=tangent)
