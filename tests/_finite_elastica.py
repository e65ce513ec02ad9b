"""PyElastica as a peer for the clamped rod (issue 9, item 7; /work/shared/NUMERICS.md).

A Cosserat rod (PyElastica, extensible and shearable, discretised by elements) with the same
stiffnesses (EI1 = 1, EI2 = Lambda, muJ = Gamma through its bend matrix) and rest curvature (K, 0,
tau0), clamped at s = 0 (position and the first element's directors) and at s = L by a clamp that
moves along e3 from z0 to z1 over ``ramp`` time units, then holds; linear damping relaxes it to
rest.  The start is a given shape (from the independent solve_bvp solver, at another end distance),
so the dynamics must travel to the new equilibrium.  Used by tests/test_finite_peers.py and
benchmarks/finite.py only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Relaxed:
    tension: float  # the axial force on the rod at the moving clamp
    force: np.ndarray
    max_curvature: float  # max over the Voronoi points of sqrt(kappa1^2 + kappa2^2)
    kinetic: float  # kinetic energy at the end (how well it has settled)
    wall: float  # seconds
    steps: int


def relax(K: float, Lambda: float, Gamma: float, L: float, *, start, z0: float, z1: float, elements: int = 40,
          radius: float | None = None, ramp: float = 20.0, hold: float = 40.0, damping: float = 2.0,
          cfl: float = 0.2) -> Relaxed:
    """Relax the clamped rod with PyElastica from the shape ``start(s) -> (x (m, 3), D (m, 3, 3))`` at
    end distance z0 to z1 (see the module docstring); scaled units EI1 = 1, rho A = 1."""
    import time as clock

    import elastica as ea
    from elastica.timestepper import integrate
    from elastica.timestepper.symplectic_steppers import PositionVerlet

    r = radius if radius is not None else 0.008 * L
    I = np.pi * r**4 / 4
    E = 1.0 / I
    A = np.pi * r**2
    rho = 1.0 / A
    nu = 1.0 / Gamma - 1.0 if Gamma < 1.0 else 0.3
    G = E / (2 * (1 + nu))

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Damping):
        pass

    sim = Sim()
    rod = ea.CosseratRod.straight_rod(elements, np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]),
                                      L, r, rho, youngs_modulus=E, shear_modulus=G)
    s_nodes = np.linspace(0.0, L, elements + 1)
    s_mid = 0.5 * (s_nodes[1:] + s_nodes[:-1])
    x, _ = start(s_nodes)
    _, D = start(s_mid)
    rod.position_collection[:] = x.T
    rod.director_collection[:] = np.transpose(D, (2, 1, 0))  # Q = D^T, rows d1, d2, d3: (3, 3, n)
    rod.rest_kappa[0, :] = K
    rod.bend_matrix[:] = np.diag([1.0, Lambda, Gamma])[:, :, None]
    sim.append(rod)

    class MovingClamp(ea.ConstraintBase):
        def constrain_values(self, system, time):  # type: ignore[no-untyped-def]
            f = min(time / ramp, 1.0)
            system.position_collection[:, -1] = (0.0, 0.0, z0 + (z1 - z0) * f)
            system.director_collection[..., -1] = np.eye(3)

        def constrain_rates(self, system, time):  # type: ignore[no-untyped-def]
            system.velocity_collection[:, -1] = (0.0, 0.0, (z1 - z0) / ramp if time < ramp else 0.0)
            system.omega_collection[..., -1] = 0.0

    sim.constrain(rod).using(ea.FixedConstraint, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.constrain(rod).using(MovingClamp, constrained_position_idx=(-1,), constrained_director_idx=(-1,))
    dx = L / elements
    dt = cfl * dx / np.sqrt(E / rho)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, damping_constant=damping, time_step=dt)
    sim.finalize()
    steps = int(np.ceil((ramp + hold) / dt))
    t0 = clock.perf_counter()
    integrate(PositionVerlet(), sim, ramp + hold, steps, progress_bar=False)
    wall = clock.perf_counter() - t0
    Q = rod.director_collection
    n_all = np.einsum("jik,jk->ik", Q, rod.internal_stress) / rod.dilatation  # Q^T sigma / e per element
    n_lab = n_all.mean(axis=1)  # constant along the rod at rest (no body loads)
    kappa = rod.kappa
    kin = 0.5 * float(np.sum(rod.mass * np.sum(rod.velocity_collection**2, axis=0)))
    return Relaxed(float(n_lab[2]), n_lab.copy(), float(np.max(np.hypot(kappa[0], kappa[1]))), kin, wall, steps)
