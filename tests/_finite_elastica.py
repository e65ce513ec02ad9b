"""PyElastica as a peer for the clamped rod (issue 9, item 7; /work/shared/NUMERICS.md).

A Cosserat rod (PyElastica 1.0: extensible, shearable, ``elements`` straight elements) with the
bending and twist stiffnesses of our rod (bend matrix diag(EI1, EI2, muJ) = diag(1, Lambda, Gamma))
and rest curvature (K, 0, 0) on its Voronoi points, relaxed by uniform linear damping while a clamp
moves its last node along e3 from z0 to z1 over ``ramp`` time units, then holds.  The start is a
given shape at another end distance (the independent solve_bvp solver's, :func:`bvp_states`), so the
dynamics must travel to the new equilibrium.  Used by tests/test_finite_peers.py and
benchmarks/finite_pyelastica.py.

How PyElastica's rod is made to be our rod (paper eq. (19): inextensible, unshearable, clamped):

* **Clamps.** A PyElastica clamp fixes a node and the director of the adjacent element, so the
  clamped element is a rigid straight piece: curvature lives on the n - 1 Voronoi points between
  elements, and the frames it joins are those of the element midpoints.  The curved rod therefore
  runs from the first element's midpoint to the last one's, a length (n - 1) h.  We take h = L/(n - 1)
  (PyElastica length L + h) and put the moving node at z + h: the first midpoint, at h/2 e3 with the
  identity frame, is our s = 0, the last, at (z + h/2) e3 with the identity frame, is our s = L, and
  element j is our s = j h.  (Clamping a length-L rod at z instead compares a rod of length L - h
  at end distance z - h: an O(h) error, which an extrapolation in h^2 does not remove.)
* **Stretch and shear.** The shear/stretch matrix is set to ``stiffness`` times the identity (force
  units, with EI1 = 1 in the units of length of L), far above the bending stiffness: the strains are
  about T/stiffness and shift end force and curvature by a relative O(1/stiffness) (benchmarks/
  finite_pyelastica.py measures the slope and extrapolates to an inextensible, unshearable rod).
* **Inertia.** Only the rest state matters: mass per length rho A = 1 and rotational inertia
  J = rho A h^2/4 per length, for which the fastest shear-rotation and stretch waves have the same
  frequency, 2 sqrt(stiffness)/h, so dt = cfl h / sqrt(stiffness) (Verlet needs cfl < 1; 0.5 works,
  0.6 too, 0.5 with J = rho A h^2/12 blows up).

The rest state is certified, not assumed: every ``check`` time units after the ramp the run
measures the force balance at the free nodes and the moment balance of the free elements (relative
to |T| and |T| h) and stops when they are below ``tol`` (1e-7), or, where round-off noise keeps them
above that (it grows with the stiffness and the number of steps: a floor of 1.8e-7 for 5 turns,
h = L/200, S = 4e4; 4e-7 for 2 turns, h = L/80, S = 1.6e5), below 1e3 ``tol`` with the end force
and maximum curvature unchanged to 1e-9 over two checks (they relax at a rate of about 0.1 per time
unit, 40 % per check, so that leaves about 2e-9); it raises if neither happens by ``max_time``.
"""

from __future__ import annotations

import time as clock
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Shape = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
DRIFT = 1e-9  # see at_rest


@dataclass(frozen=True)
class Relaxed:
    """PyElastica's rest state and how well it is at rest."""

    tension: float  # e3 . the internal force (the force the moving clamp exerts), mean over elements
    force: np.ndarray  # the internal force in the lab frame, mean over elements
    max_curvature: float  # max of sqrt(kappa1^2 + kappa2^2) per current length, parabola through the peak
    residual: float  # max(force balance / |T|, moment balance / (|T| h)) over the free nodes and elements
    drift: float  # largest relative change of T and max curvature over the last two checks
    kinetic: float  # kinetic energy at the end
    h: float  # element length (= L/(elements - 1))
    time: float  # simulated time
    wall: float  # seconds
    steps: int


def bvp_states(K: float, Lambda: float, Gamma: float, turns: float, z0: float,
               z1: float) -> tuple[float, Any, Any]:
    """(L, start, end): the one-perversion solve_bvp states (tests/_finite_bvp.py) at z0 L and z1 L
    (z1 < z0), by natural continuation in z from the bifurcation of the straight rod."""
    import _finite_bvp as ref

    L = 2 * np.pi * turns / K
    gaps = np.concatenate([np.linspace(0.001**0.5, 0.05**0.5, 12) ** 2, np.arange(0.06, 1 - z1 - 1e-9, 0.01)])
    zs = np.unique(np.concatenate([1 - gaps, [z0, z1]]))[::-1] * L
    branch = ref.natural_branch(K, Lambda, Gamma, L, zs)
    at = np.array([b.z for b in branch])
    return L, branch[int(np.argmin(abs(at - z0 * L)))], branch[int(np.argmin(abs(at - z1 * L)))]


def shape(sol: Any) -> Shape:
    """A solve_bvp solution as the ``start`` argument of :func:`relax`."""
    return lambda s: (sol.centerline(s), sol.frames(s))


def _start_state(start: Shape, L: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Node positions (3, n + 1) and directors (3, 3, n) of PyElastica's rod for our shape ``start``
    (element j at our s = j h, node i at our s = (i - 1/2) h, the end nodes on the clamps' e3 axes)."""
    h = L / (n - 1)
    s_nodes = np.clip((np.arange(n + 1) - 0.5) * h, 0.0, L)
    x, _ = start(s_nodes)
    x = x + np.array([0.0, 0.0, 0.5 * h])
    x[0] = 0.0
    x[-1] = x[-1] + np.array([0.0, 0.0, 0.5 * h])
    _, D = start(np.arange(n) * h)
    return x.T.copy(), np.transpose(D, (2, 1, 0)).copy()  # Q = D^T per element: rows d1, d2, d3


def _peak(values: np.ndarray) -> float:
    """The maximum of a sampled smooth function: the parabola through the largest sample and its
    neighbours (the sample itself at an end)."""
    k = int(np.argmax(values))
    if k == 0 or k == values.size - 1:
        return float(values[k])
    a, b, c = values[k - 1], values[k], values[k + 1]
    bend = 2.0 * b - a - c
    return float(b + (c - a) ** 2 / (8.0 * bend)) if bend > 0 else float(b)


def _rest_measures(rod: Any, h: float) -> tuple[np.ndarray, float, float]:
    """Mean internal force (lab frame), max curvature and the equilibrium residual of the current state."""
    rod.compute_internal_forces_and_torques(0.0)
    n_all = np.einsum("jik,jk->ik", rod.director_collection, rod.internal_stress) / rod.dilatation
    n_lab = n_all.mean(axis=1)
    scale = max(float(np.linalg.norm(n_lab)), 1e-300)
    force_res = float(np.max(np.abs(rod.internal_forces[:, 1:-1]))) / scale
    torque_res = float(np.max(np.abs(rod.internal_torques[:, 1:-1]))) / (scale * h)
    kappa = rod.kappa / rod.voronoi_dilatation
    return n_lab, _peak(np.hypot(kappa[0], kappa[1])), max(force_res, torque_res)


def _rod(K: float, Lambda: float, Gamma: float, L: float, n: int, stiffness: float, start: Shape) -> Any:
    """PyElastica's rod (module docstring): n elements of h = L/(n - 1) in the shape ``start``."""
    import elastica as ea

    h = L / (n - 1)
    radius = 0.01 * L  # enters only through the mass (rho A = 1); the stiffnesses are set below
    e1, e3 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    rod = ea.CosseratRod.straight_rod(n, np.zeros(3), e3, e1, L + h, radius, 1.0 / (np.pi * radius**2),
                                      youngs_modulus=1.0, shear_modulus=1.0)
    rod.position_collection[:], rod.director_collection[:] = _start_state(start, L, n)
    rod.rest_kappa[:] = np.array([K, 0.0, 0.0])[:, None]
    rod.bend_matrix[:] = np.diag([1.0, Lambda, Gamma])[:, :, None]
    rod.shear_matrix[:] = (stiffness * np.eye(3))[:, :, None]
    J = h**2 / 4.0 * h  # rho A h^2/4 per length, times the element length
    rod.mass_second_moment_of_inertia[:] = (J * np.eye(3))[:, :, None]
    rod.inv_mass_second_moment_of_inertia[:] = (np.eye(3) / J)[:, :, None]
    return rod


def _simulation(rod: Any, z0: float, z1: float, h: float, ramp: float, damping: float, dt: float) -> Any:
    """The rod with its clamps (the moving one from z0 + h to z1 + h over ``ramp``) and damping."""
    import elastica as ea

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Damping):
        pass

    class MovingClamp(ea.ConstraintBase):
        def constrain_values(self, system: Any, time: float) -> None:
            f = min(time / ramp, 1.0)
            system.position_collection[:, -1] = (0.0, 0.0, z0 + h + (z1 - z0) * f)
            system.director_collection[..., -1] = np.eye(3)

        def constrain_rates(self, system: Any, time: float) -> None:
            system.velocity_collection[:, -1] = (0.0, 0.0, (z1 - z0) / ramp if time < ramp else 0.0)
            system.omega_collection[..., -1] = 0.0

    sim = Sim()
    sim.append(rod)
    sim.constrain(rod).using(ea.FixedConstraint, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.constrain(rod).using(MovingClamp, constrained_position_idx=(-1,), constrained_director_idx=(-1,))
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=damping, time_step=dt)
    sim.finalize()
    return sim


def at_rest(residual: float, drift: float, tol: float) -> bool:
    """At rest: the equilibrium residual below tol, or (where round-off noise, which grows with the
    stiffness and the number of steps, keeps it above) below 1e3 tol with T and the max curvature
    unchanged to ``DRIFT`` over the last two checks."""
    return residual <= tol or (residual <= 1e3 * tol and drift <= DRIFT)


def relax(K: float, Lambda: float, Gamma: float, L: float, *, start: Shape, z0: float, z1: float,
          elements: int = 41, stiffness: float = 1e4, ramp: float = 10.0, damping: float = 0.25,
          cfl: float = 0.5, tol: float = 1e-7, check: float = 5.0, max_time: float = 2000.0) -> Relaxed:
    """Relax the clamped rod with PyElastica from the shape ``start(s) -> (x (m, 3), D (m, 3, 3))``
    (D: columns d1, d2, d3) at end distance z0 to its rest state at z1 (module docstring); EI1 = 1,
    rho A = 1, rod length L (our s in [0, L]).  Raises RuntimeError if it is not at rest
    (:func:`at_rest`) by ``max_time``."""
    from elastica.timestepper.symplectic_steppers import PositionVerlet

    n = int(elements)
    h = L / (n - 1)
    dt = cfl * h / np.sqrt(stiffness)
    rod = _rod(K, Lambda, Gamma, L, n, stiffness, start)
    sim = _simulation(rod, z0, z1, h, ramp, damping, dt)
    stepper = PositionVerlet()
    chunk = max(1, int(round(check / dt)))
    t, steps, residual, drift, last = 0.0, 0, np.inf, np.inf, [np.full(2, np.nan)] * 2
    wall0 = clock.perf_counter()
    while not at_rest(residual, drift, tol):
        if t > max_time or np.isnan(residual):
            raise RuntimeError(f"PyElastica not at rest at t = {t:.0f}: equilibrium residual {residual:.2e} "
                               f"> tol = {tol:.1e}, drift {drift:.1e} (elements = {n}, damping = {damping}); "
                               "raise max_time or adjust damping (or lower cfl if it diverged)")
        for _ in range(chunk):
            t = stepper.step(sim, np.float64(t), np.float64(dt))
        steps += chunk
        if t >= ramp:
            n_lab, kmax, residual = _rest_measures(rod, h)
            now = np.array([n_lab[2], kmax])
            drift = float(np.max(np.abs(now - np.array(last)) / np.abs(now)))  # over the last two checks
            last = [last[1], now]
    wall = clock.perf_counter() - wall0
    n_lab, kmax, residual = _rest_measures(rod, h)
    kin = 0.5 * float(np.sum(rod.mass * np.sum(rod.velocity_collection**2, axis=0)))
    return Relaxed(float(n_lab[2]), n_lab.copy(), kmax, residual, drift, kin, h, float(t), wall, steps)
