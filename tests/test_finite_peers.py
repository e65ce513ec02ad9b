"""PyElastica as a peer (issue 9, item 7; /work/shared/NUMERICS.md "PyElastica as a peer").

A damped Cosserat rod (PyElastica; tests/_finite_elastica.py: clamped on its end elements, shear
and stretch stiffness S far above bending), started from the one-perversion state at z/L = 0.857
(solve_bvp) and brought to z/L = 0.8 by a moving clamp, relaxes to the state that solve_clamped
computes there.  PyElastica's values follow v(h, S) = v0 + a h^2 + b/S (second-order scheme,
strains T/S); three runs (h = L/40 and L/80 at S = 1e4, h = L/40 at S = 4e4) give v0, the
inextensible, unshearable, continuous rod's value, which must be ours.

Tolerance, from benchmarks/finite_pyelastica.py (which adds h = L/160: observed order 2.00 in T,
2.11 in curvature): the two-mesh extrapolation used here is -1.9e-6 (T) and +3.0e-5 (curvature)
from ours, the three-mesh one -6e-7 and -2.2e-6, and the difference of the two, the error estimate
of the two-mesh value, is 1.3e-6 and 3.2e-5; runs that stop at the same residual (1e-7) with other
damping differ by up to 2e-6 in T.  The check allows TOL_T = 2e-5 and TOL_K = 1e-4, 3x the larger
of estimate and difference plus the relaxation's spread, rounded up.  For scale, the raw runs differ
from ours by -4.8e-3, -1.4e-3 (T) and -1.5e-3, -1.8e-4 (curvature), and the stiffness offset at
S = 1e4 is -3.0e-4 (T), +2.4e-4 (curvature): the check resolves all of them.
"""

from __future__ import annotations

import numpy as np
import pytest

import _finite_bvp as ref

pytest.importorskip("elastica")

import _finite_elastica as peer  # noqa: E402
from tendril import Rod  # noqa: E402
from tendril.finite import ClampedRod, solve_clamped  # noqa: E402

K, LAM, GAM = 1.0, 1.0, 0.75
TOL_T, TOL_K = 2e-5, 1e-4  # from the measured errors, see the module docstring
RUNS = [(41, 1e4), (81, 1e4), (41, 4e4)]  # (elements, S): h = L/(elements - 1)


def extrapolated(v: dict[tuple[int, float], float]) -> float:
    """v0 of v(h, S) = v0 + a h^2 + b/S from the three RUNS (h halves, S quadruples)."""
    b = (v[RUNS[0]] - v[RUNS[2]]) / (1 / RUNS[0][1] - 1 / RUNS[2][1])
    coarse, fine = v[RUNS[0]] - b / RUNS[0][1], v[RUNS[1]] - b / RUNS[1][1]
    return fine + (fine - coarse) / 3


@pytest.mark.slow
def test_pyelastica_relaxes_to_the_static_state() -> None:
    L, start, end = peer.bvp_states(K, LAM, GAM, 2, 0.857, 0.8)
    ours = solve_clamped(ClampedRod(Rod(K, LAM, GAM), turns=2), z=end.z, guess=ref.as_state(end))
    got = {run: peer.relax(K, LAM, GAM, L, start=peer.shape(start), z0=start.z, z1=end.z, elements=run[0],
                           stiffness=run[1]) for run in RUNS}
    for g in got.values():  # each at rest (relax raises otherwise), with the clamps' transverse force
        assert peer.at_rest(g.residual, g.drift, 1e-7)
        assert g.force[:2] == pytest.approx(ours.end_reactions()["force_L"][:2], abs=1e-6 * ours.tension)
    assert extrapolated({k: g.tension for k, g in got.items()}) == pytest.approx(ours.tension, rel=TOL_T)
    kmax = extrapolated({k: g.max_curvature for k, g in got.items()})
    assert kmax == pytest.approx(ours.max_curvature, rel=TOL_K)


def test_extrapolation_recovers_a_known_limit() -> None:
    """The fit is exact for v0 + a h^2 + b/S (h from the RUNS' element counts)."""
    v0, a, b = 0.7, -3.0, 2.5
    v = {(e, s): v0 + a * (4 * np.pi / (e - 1)) ** 2 + b / s for e, s in RUNS}
    assert extrapolated(v) == pytest.approx(v0, rel=1e-12)
