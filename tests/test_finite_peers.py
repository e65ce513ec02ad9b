"""PyElastica as a peer (issue 9, item 7; /work/shared/NUMERICS.md "PyElastica as a peer").

A damped Cosserat rod (PyElastica: extensible, shearable, 40 elements) clamped at both ends, started
from the one-perversion state at z/L = 0.857 (solve_bvp) and brought to z/L = 0.8 by a moving clamp,
relaxes to the state that solve_clamped computes there: end force and maximum curvature agree to
the 1e-2 level of so coarse a mesh (measured: -2.1 % and +1.6 %; 80 elements -1.3 % and +1.4 %; the
1e-3 comparison, with its wall times, is in benchmarks/finite.py)."""

from __future__ import annotations

import numpy as np
import pytest

import _finite_bvp as ref

pytest.importorskip("elastica")

import _finite_elastica as peer  # noqa: E402
from tendril import Rod  # noqa: E402
from tendril.finite import ClampedRod, solve_clamped  # noqa: E402

K, LAM, GAM = 1.0, 1.0, 0.75


@pytest.mark.slow
def test_pyelastica_relaxes_to_the_static_state() -> None:
    L = 2 * np.pi * 2
    zs = L * (1 - np.concatenate([np.linspace(0.001**0.5, 0.05**0.5, 12) ** 2, np.linspace(0.06, 0.2, 18)]))
    br = ref.natural_branch(K, LAM, GAM, L, zs)
    start, end = br[-8], br[-1]
    ours = solve_clamped(ClampedRod(Rod(K, LAM, GAM), turns=2), z=end.z, guess=ref.as_state(end))
    got = peer.relax(K, LAM, GAM, L, start=lambda s: (start.centerline(s), start.frames(s)), z0=start.z, z1=end.z,
                     elements=40, ramp=10.0, hold=300.0, damping=0.5)
    assert got.kinetic < 1e-9  # at rest
    assert got.tension == pytest.approx(ours.tension, rel=3e-2)
    assert got.max_curvature == pytest.approx(ours.max_curvature, rel=3e-2)
    assert got.force[:2] == pytest.approx([0.0, 0.0], abs=3e-2 * ours.tension)
