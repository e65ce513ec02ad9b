"""The unstable subspace E^u at X+ (numerics.manifold.fixed_point_subspaces): the null space of
(J - lambda1)(J - lambda2) it is computed from, against SciPy's ordered real Schur form (a second
method) over random rods and tensions from 1e-5 to 0.9999 K^2/Gamma, and the Schur fallback; the
compiled Jacobi SVD behind it against matrices of known singular values and NumPy's SVD."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import tendril as t
from tendril.numerics import manifold as mf
from tendril.numerics.kernels import fixed_point_jacobian, jacobi_svd, unstable_pair_svd
from tendril.numerics.system import kernel_params


def _cases():
    rng = np.random.default_rng(7)
    out = [(t.Rod(), T) for T in (1e-5, 1e-3, 0.1, 0.9, 1.2, 1.33, 1.3333)]
    while len(out) < 60:
        rod = t.Rod(1.0, 10 ** rng.uniform(-2, 2), 10 ** rng.uniform(-2, 0.1))
        out.append((rod, rod.critical_tension * rng.uniform(1e-3, 0.9999)))
    return out


def _schur_projector(J, sigma):
    T, Z, n = sla.schur(J, output="real", sort=lambda re, im: re > 0.5 * sigma)
    assert n == 2
    return Z[:, :2] @ Z[:, :2].T


@pytest.mark.parametrize("rod, T", _cases())
def test_the_unstable_subspace_is_the_ordered_schur_one(rod, T):
    h = t.asymptotic_helix(rod, T)
    try:
        mf.require_unstable_manifold(rod, h, "E^u")
    except t.ParameterError:
        pytest.skip("no unstable manifold at this tension (imaginary spectrum)")
    sub = mf.fixed_point_subspaces(rod, h)
    J = fixed_point_jacobian(h.state, kernel_params(rod))
    P = sub.Qu @ sub.Qu.T
    # forward error of either basis ~ eps / (gap to E^s = 2 sigma): 3e-11 at sigma = 1e-5
    assert np.linalg.norm(P - _schur_projector(J, h.rates[0]), 2) <= 1e-15 / h.rates[0] + 1e-13
    assert np.linalg.norm(J @ sub.Qu - sub.Qu @ sub.Au) <= 1e-15 / h.rates[0] + 1e-13
    assert np.abs(sub.Qu.T @ sub.Qu - np.eye(2)).max() <= 1e-15 / h.rates[0] + 1e-14


@pytest.mark.parametrize("seed", range(8))
def test_the_jacobi_svd_recovers_known_singular_values_and_null_spaces(seed):
    rng = np.random.default_rng(seed)
    U = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    W = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    known = np.sort(10.0 ** rng.uniform(-3, 3, 6))[::-1]
    if seed % 2:  # half of them with a 2-D null space, as E^u's M
        known[4:] = 0.0
    sv, V = jacobi_svd(np.ascontiguousarray(U @ np.diag(known) @ W.T))
    assert np.allclose(sv, known, rtol=1e-13, atol=1e-13 * known[0])
    assert np.abs(V.T @ V - np.eye(6)).max() <= 1e-14
    # the right singular vectors of distinct singular values are W's columns (each up to sign),
    # to rounding over the gap; a null space of dimension 2 only as a subspace
    k = 4 if seed % 2 else 6
    gap = min(np.diff(-known[:k]).min(), known[k - 1] if k == 4 else np.inf)
    assert np.allclose(np.abs(np.sum(V[:, :k] * W[:, :k], axis=0)), 1.0, atol=1e-13 * known[0] / gap)
    if seed % 2:
        assert np.linalg.norm(V[:, 4:] @ V[:, 4:].T - W[:, 4:] @ W[:, 4:].T, 2) <= 1e-13 * known[0] / known[3]


@pytest.mark.parametrize("rod, T", _cases()[:20])
def test_the_null_space_of_the_unstable_pair_is_numpys(rod, T):
    h = t.asymptotic_helix(rod, T)
    J = fixed_point_jacobian(h.state, kernel_params(rod))
    l1, l2 = h.eigenvalues[0], h.eigenvalues[1]
    s, p = float((l1 + l2).real), float((l1 * l2).real)
    sv, V = unstable_pair_svd(J, s, p)
    _, ref_sv, ref_Vt = np.linalg.svd(J @ J - s * J + p * np.eye(6))
    assert np.allclose(sv, ref_sv, rtol=1e-12, atol=1e-14 * ref_sv[0])
    gap = ref_sv[3] / ref_sv[0]
    P, R = V[:, 4:] @ V[:, 4:].T, ref_Vt[4:].T @ ref_Vt[4:]
    assert np.linalg.norm(P - R, 2) <= 1e-14 / gap + 1e-14


def test_the_null_space_serves_the_middle_of_the_range_and_schur_the_ends():
    rod = t.Rod()
    mid, low, high = (fixed_point_jacobian(t.asymptotic_helix(rod, T).state, kernel_params(rod))
                      for T in (t.asymptotic_helix(rod, mu=-0.1).tension, 1e-4, 1.3333))
    assert mf._unstable_null_space(mid, t.asymptotic_helix(rod, mu=-0.1)) is not None
    assert mf._unstable_null_space(low, t.asymptotic_helix(rod, 1e-4)) is None
    assert mf._unstable_null_space(high, t.asymptotic_helix(rod, 1.3333)) is None


def test_without_a_clear_null_space_the_schur_form_gives_the_same_basis(monkeypatch):
    h = t.asymptotic_helix(t.Rod(), mu=-0.1)
    ref = mf.fixed_point_subspaces(t.Rod(), h)
    monkeypatch.setattr(mf, "NULL_SPACE_MIN_GAP", 2.0)  # every null space rejected: dgees
    schur = mf.fixed_point_subspaces(t.Rod(), h)
    assert np.allclose(schur.Qu, ref.Qu, atol=1e-13) and np.allclose(schur.Au, ref.Au, atol=1e-13)
