"""The clamped rod's Gauss stage equations linearised many intervals at a time
(numerics.kernels.batched.linearise_clamped, the interval as the vector axis) against the scalar
elimination of one interval (collocation._interval_clamped, a second implementation), the step
derivatives against central differences of the step maps, and the two users: the collocation Newton
system (against the scalar pieces) and the shooting derivatives (against the scalar step maps and
central differences of the residual-only shoot)."""

import numpy as np
import pytest

from tendril import Rod
from tendril.model import clamped as cm
from tendril.numerics import kernels as kn
from tendril.numerics.collocation import ClampedSystem, GaussShooting
from tendril.numerics.kernels import collocation as kc
from tendril.numerics.system import kernel_params

M_ST, N_DIM = kn.GAUSS_C.size, 13
RODS = {"paper": Rod(1.0, 1.0, 0.75), "stiff-twist": Rod(K=1.3, Lambda=1.7, Gamma=0.5, tau0=-0.7),
        "ribbon": Rod(K=0.8, Lambda=0.6, Gamma=0.05, tau0=0.4)}


def _outputs(N: int) -> tuple[np.ndarray, ...]:
    """S, t, res, pmin and the kept factors Fw, Fq, Pw, Pq, Cqw, Cxq for N intervals."""
    return (np.empty((N, N_DIM * M_ST, N_DIM)), np.empty((N, N_DIM * M_ST)), np.empty(N), np.empty(N),
            np.empty((N, 24, 24)), np.empty((N, 16, 16)), np.empty((N, 24), dtype=np.int64),
            np.empty((N, 16), dtype=np.int64), np.empty((N, M_ST, 4, 6)), np.empty((N, M_ST, 3, 4)))


def _batched(Y, K, hs, p):
    out = _outputs(hs.size)
    kn.linearise_clamped(Y, K, hs, np.zeros(N_DIM), p, kn.GAUSS_A, *out[:4], True, *out[4:])
    return out


def _scalar(Y, K, hs, p):
    """The same outputs interval by interval by the scalar kernel, the kept factors from what it
    leaves in its work arrays (the factored stage matrices and pivots) and its Jacobians."""
    N = hs.size
    out = _outputs(N)
    R, J = np.empty((N_DIM * M_ST, N_DIM + 1)), np.empty((M_ST, N_DIM, N_DIM))
    ys, gv, work = np.empty(N_DIM), np.empty(N_DIM), kc._clamped_work(M_ST)
    for i in range(N):
        out[2][i], out[3][i] = kc._interval_clamped(Y[i], K[i], hs[i], np.zeros(N_DIM), p, kn.GAUSS_A, R, J, ys, gv,
                                                    work)
        out[4][i], out[5][i], out[6][i], out[7][i] = work[0], work[2], work[6], work[7]
        out[8][i], out[9][i] = J[:, 3:7, 7:13], J[:, 0:3, 3:7]
        out[0][i], out[1][i] = R[:, :N_DIM], R[:, N_DIM]
    return out


def _random_intervals(N: int, hmax: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.normal(scale=0.5, size=(N + 1, N_DIM)), rng.normal(scale=0.5, size=(N, M_ST, N_DIM)),
            rng.uniform(0.2, 1.0, N) * hmax)


@pytest.mark.parametrize("rod", RODS.values(), ids=RODS.keys())
@pytest.mark.parametrize("hmax", [0.02, 0.4, 4.0])
def test_batched_linearisation_is_the_scalar_one(rod, hmax):
    """Every output of the batched kernel is the scalar kernel's, to rounding, on more intervals than
    one chunk holds (a full chunk and a partial one), for small and large steps."""
    N = kn.LANES + 7
    Y, K, hs = _random_intervals(N, hmax, seed=11)
    p = kernel_params(rod)
    new, old = _batched(Y, K, hs, p), _scalar(Y, K, hs, p)
    for i in range(N):
        scale = max(1.0, float(np.max(np.abs(old[0][i]))), float(np.max(np.abs(old[1][i]))))
        assert np.max(np.abs(new[0][i] - old[0][i])) <= 1e-13 * scale
        assert np.max(np.abs(new[1][i] - old[1][i])) <= 1e-13 * scale
    np.testing.assert_allclose(new[2], old[2], rtol=1e-13, atol=0)  # stage residuals
    np.testing.assert_allclose(new[3], old[3], rtol=1e-13, atol=0)  # smallest pivots
    np.testing.assert_array_equal(new[6], old[6])  # the pivot rows of the kept factors
    np.testing.assert_array_equal(new[7], old[7])
    for a, b in zip(new[4:6] + new[8:], old[4:6] + old[8:], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13 * float(np.max(np.abs(b))))


def test_rows_are_swapped_per_interval():
    """At h |J| of order one and more, partial pivoting swaps rows in some intervals of a chunk and
    not in others: each lane's own swaps give that interval's factors and solution."""
    N = kn.LANES
    Y, K, hs = _random_intervals(N, 6.0, seed=5)
    hs[::2] = 1e-3  # every other interval: I - h A (x) J near the identity, no swap
    p = kernel_params(RODS["paper"])
    new, old = _batched(Y, K, hs, p), _scalar(Y, K, hs, p)
    ident_w, ident_q = np.arange(24), np.arange(16)
    swapped = np.any(old[6] != ident_w, axis=1) | np.any(old[7] != ident_q, axis=1)
    assert swapped[1::2].any() and not swapped[::2].any()
    np.testing.assert_array_equal(new[6], old[6])
    np.testing.assert_array_equal(new[7], old[7])
    scale = float(np.max(np.abs(old[0])))
    assert np.max(np.abs(new[0] - old[0])) <= 1e-13 * scale
    np.testing.assert_allclose(new[4], old[4], rtol=0, atol=1e-13 * float(np.max(np.abs(old[4]))))


def _step_maps(y, K, hs, p):
    """Phi_i(y_i) and G_i by gauss_step_maps (stages solved to 1e-15 from K, updated)."""
    N = hs.size
    Phi, G = np.empty((N, N_DIM)), np.empty((N, N_DIM, N_DIM))
    worst = kn.gauss_step_maps(kn.CLAMPED, y, K, hs, np.zeros(N_DIM), p, kn.GAUSS_A, kn.GAUSS_B, 1e-15, 20, Phi, G)
    assert worst <= 1e-12
    return Phi, G


def _step_derivatives(S, hs):
    """G_i = I + h sum_j b_j S_ij from the stage sensitivities."""
    Sj = S.reshape(hs.size, M_ST, N_DIM, N_DIM)
    return np.eye(N_DIM) + hs[:, None, None] * np.einsum("j,ijqr->iqr", kn.GAUSS_B, Sj)


@pytest.mark.parametrize("rod", RODS.values(), ids=RODS.keys())
def test_step_derivatives_are_central_differences_of_the_step_map(rod):
    """G_i from the batched S at converged stages is dPhi_i/dy (central differences, step 1e-5,
    of the step map whose stages are solved anew at every y)."""
    N = 9
    rng = np.random.default_rng(2)
    y = np.ascontiguousarray(rng.normal(scale=0.3, size=(N + 1, N_DIM)) + cm.straight_state(0.0, 0.8))
    hs = rng.uniform(0.05, 0.3, N)
    p = kernel_params(rod)
    K = np.zeros((N, M_ST, N_DIM))
    _step_maps(y, K, hs, p)  # K: the converged stages at y
    G = _step_derivatives(_batched(y, K, hs, p)[0], hs)
    eps = 1e-5
    for r in range(N_DIM):
        yp, ym = y.copy(), y.copy()
        yp[:, r] += eps
        ym[:, r] -= eps
        fd = (_step_maps(yp, K.copy(), hs, p)[0] - _step_maps(ym, K.copy(), hs, p)[0]) / (2 * eps)
        assert np.max(np.abs(G[:, :, r] - fd)) <= 1e-7 * max(1.0, float(np.max(np.abs(fd))))


@pytest.mark.parametrize("rod", RODS.values(), ids=RODS.keys())
def test_collocation_newton_system_is_the_scalar_one(rod):
    """gauss_newton_system (kind CLAMPED, batched) gives the G, c, S, t, residual and pivot of the
    scalar interval kernel with the mesh equations condensed here (y_{i+1} = y_i + h sum_j b_j K_ij)."""
    N = kn.LANES + 3
    Y, K, hs = _random_intervals(N, 0.3, seed=4)
    p = kernel_params(rod)
    G, c = np.empty((N, N_DIM, N_DIM)), np.empty((N, N_DIM))
    S, t = np.empty((N, N_DIM * M_ST, N_DIM)), np.empty((N, N_DIM * M_ST))
    res, pmin = kn.gauss_newton_system(kn.CLAMPED, Y, K, hs, np.zeros(N_DIM), p, kn.GAUSS_A, kn.GAUSS_B, G, c, S, t)
    S0, t0, res0, pm0 = _scalar(Y, K, hs, p)[:4]
    bsum = lambda Z: np.einsum("j,ijq->iq", kn.GAUSS_B, Z.reshape(N, M_ST, N_DIM))  # noqa: E731
    rmesh = Y[:-1] + hs[:, None] * bsum(K) - Y[1:]
    scale = float(np.max(np.abs(S0)))
    assert np.max(np.abs(S - S0)) <= 1e-13 * scale and np.max(np.abs(t - t0)) <= 1e-13 * scale
    np.testing.assert_allclose(G, _step_derivatives(S0, hs), rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(c, rmesh + hs[:, None] * bsum(t0), rtol=0, atol=1e-13 * scale)
    assert res == pytest.approx(max(float(np.max(res0)), float(np.max(np.abs(rmesh)))), rel=1e-13)
    assert pmin == pytest.approx(float(np.min(pm0)), rel=1e-13)


def test_generic_newton_system_is_the_fixed_size_kirchhoff_one():
    """The n-generic gauss_newton_system of the 6-D system (its scalar branch) against the
    separately written gauss_newton_kirchhoff."""
    rng = np.random.default_rng(8)
    N = 12
    Y, K, hs = rng.normal(scale=0.1, size=(N + 1, 6)), rng.normal(scale=0.1, size=(N, M_ST, 6)), np.full(N, 0.3)
    Xs = np.array([0.3, -0.2, 0.9, 0.1, 0.0, 0.2])
    p = kernel_params(RODS["stiff-twist"])
    outs = [(np.empty((N, 6, 6)), np.empty((N, 6)), np.empty((N, 24, 6)), np.empty((N, 24))) for _ in range(2)]
    r1 = kn.gauss_newton_system(kn.KIRCHHOFF, Y, K, hs, Xs, p, kn.GAUSS_A, kn.GAUSS_B, *outs[0])
    r2 = kn.gauss_newton_kirchhoff(Y, K, hs, Xs, p, kn.GAUSS_A, kn.GAUSS_B, *outs[1])
    np.testing.assert_allclose(r1, r2, rtol=1e-13)
    for a, b in zip(*outs, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(scope="module")
def shooter():
    """A shooter of the paper's rod on 48 intervals (4 segments) at smooth node states, after one
    derivative shoot at other nodes (so that the predictor and the kept factors are in use)."""
    rod = RODS["paper"]
    s = np.linspace(0.0, 6.0, 49)
    first = np.array([0, 12, 24, 36, 48])
    rng = np.random.default_rng(6)
    nodes = cm.straight_state(s[first], 0.9)
    nodes[:, 3:7] += rng.normal(scale=0.05, size=(5, 4))
    nodes[:, 7:] += rng.normal(scale=0.1, size=(5, 6))
    sh = GaussShooting(ClampedSystem(rod), s, first)
    sh.shoot(nodes + 1e-3, True)
    return sh, nodes


def test_shooting_derivatives_are_those_of_the_scalar_step_maps(shooter):
    """After shoot(nodes, True): the kept sensitivities and factors are the scalar kernel's at the
    returned stages and mesh values, and the segment derivatives the products of the step
    derivatives of gauss_step_maps (the scalar elimination, at stages re-solved to 1e-15)."""
    sh, nodes = shooter
    Y, _, Gseg = sh.shoot(nodes, True)
    p = sh.system.params
    K = sh.Kst.copy()
    old = _scalar(np.ascontiguousarray(Y), K, sh.hs, p)
    scale = float(np.max(np.abs(old[0])))
    assert np.max(np.abs(sh._Sst - old[0])) <= 1e-13 * scale
    np.testing.assert_array_equal(sh._Pw, old[6])
    np.testing.assert_array_equal(sh._Pq, old[7])
    np.testing.assert_allclose(sh._Fw, old[4], rtol=0, atol=1e-13 * float(np.max(np.abs(old[4]))))
    np.testing.assert_allclose(sh._Fq, old[5], rtol=0, atol=1e-13 * float(np.max(np.abs(old[5]))))
    np.testing.assert_allclose(sh._Cqw, old[8], rtol=0, atol=1e-13)
    np.testing.assert_allclose(sh._Cxq, old[9], rtol=0, atol=1e-13)
    _, G = _step_maps(np.ascontiguousarray(Y), K, sh.hs, p)
    for k in range(sh.first.size - 1):
        prod = np.eye(N_DIM)
        for i in range(sh.first[k], sh.first[k + 1]):
            prod = G[i] @ prod
        assert np.max(np.abs(Gseg[k] - prod)) <= 1e-10 * float(np.max(np.abs(prod)))


def test_segment_derivatives_are_central_differences_of_the_shoot(shooter):
    """The segment derivatives are d(segment end)/d(segment start) of the residual-only shoot
    (central differences, step 1e-5; its stages solved to 1e-13), and both shoots give the same
    mesh values."""
    sh, nodes = shooter
    Y, ends, Gseg = sh.shoot(nodes, True)
    Y2, ends2, nan = sh.shoot(nodes, False)
    assert np.isnan(nan).all()
    assert np.max(np.abs(Y2 - Y)) <= 1e-12 * max(1.0, float(np.max(np.abs(Y))))
    eps = 1e-5
    for r in range(N_DIM):
        up, dn = nodes.copy(), nodes.copy()
        up[:, r] += eps
        dn[:, r] -= eps
        fd = (sh.shoot(up, False)[1] - sh.shoot(dn, False)[1]) / (2 * eps)
        assert np.max(np.abs(Gseg[:, :, r] - fd)) <= 1e-6 * max(1.0, float(np.max(np.abs(fd))))
