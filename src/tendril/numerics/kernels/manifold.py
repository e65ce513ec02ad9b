"""The unstable subspace and manifold of a helix X+ (section 7, docs/errata.md #9, 31): oriented bases,
the closed-form 2 x 2 linear flow, the Lyapunov chart and the start point of an orbit, and one
reversible shot, compiled (see :mod:`._jit`)."""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .integrator import EVENT_FAILED, EVENT_FOUND, EVENT_MAX_STEPS, dop853
from .system import level_set2

__all__ = ["jacobi_svd", "unstable_pair_svd", "fixed_point_bases", "expm2", "linear_flow", "flow_to_radius",
           "manifold_start", "shoot", "shoot_labels"]


@jit
def _normalize(v):
    nrm = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2 + v[3] ** 2 + v[4] ** 2 + v[5] ** 2)
    for i in range(6):
        v[i] /= nrm


@jit
def _orthonormal_pair(u1, u2):
    """Gram-Schmidt on two 6-vectors, in place: u1 normalised, u2 made orthogonal to it and
    normalised; returns them as the columns of a (6, 2) array."""
    _normalize(u1)
    d = 0.0
    for i in range(6):
        d += u2[i] * u1[i]
    for i in range(6):
        u2[i] -= d * u1[i]
    _normalize(u2)
    out = np.empty((6, 2))
    for i in range(6):
        out[i, 0] = u1[i]
        out[i, 1] = u2[i]
    return out


@jit
def jacobi_svd(M):
    """(singular values descending, V): the singular value decomposition M V = U diag(sv) of a
    square M by one-sided Jacobi rotations (Hestenes; Demmel & Veselic 1992: singular values to high
    relative accuracy, right singular vectors to rounding over the gaps).  Sweeps until no pair of
    columns of M V has a cosine above 1e-15 (quadratic convergence: a few sweeps for 6 x 6).
    Hand-written: NumPy's SVD costs ~30 us of Python per 6 x 6 call, and LAPACK is not reachable
    from an ahead-of-time kernel."""
    n = M.shape[0]
    A = M.copy()
    V = np.eye(n)
    for _ in range(60):
        rotated = False
        for a in range(n - 1):
            for b in range(a + 1, n):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(n):
                    alpha += A[i, a] * A[i, a]
                    beta += A[i, b] * A[i, b]
                    gamma += A[i, a] * A[i, b]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                for i in range(n):
                    x, y = A[i, a], A[i, b]
                    A[i, a], A[i, b] = c * x - sn * y, sn * x + c * y
                    x, y = V[i, a], V[i, b]
                    V[i, a], V[i, b] = c * x - sn * y, sn * x + c * y
        if not rotated:
            break
    sv = np.empty(n)
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += A[i, j] * A[i, j]
        sv[j] = math.sqrt(acc)
    order = np.argsort(-sv)
    return sv[order], np.ascontiguousarray(V[:, order])


@jit
def unstable_pair_svd(J, s, p):
    """:func:`jacobi_svd` of M = J^2 - s J + p I (6 x 6): the null space of M is E^u for the
    unstable pair with sum s and product p (:func:`tendril.numerics.manifold.fixed_point_subspaces`)."""
    M = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            acc = 0.0
            for k in range(6):
                acc += J[i, k] * J[k, j]
            M[i, j] = acc - s * J[i, j]
        M[i, i] += p
    return jacobi_svd(M)


@jit
def fixed_point_bases(Q, J, k, tau, K, G):
    """(Qu, Au, Qc) of :class:`tendril.shooting.Subspaces` from the leading Schur vectors ``Q`` (6, 2)
    of J = g'(X+) (any orthonormal basis of E^u): Qu oriented by the coordinate axes (first
    vector along the projection of the kappa3 axis, second with positive F2 component),
    Au = Qu^T J Qu, and Qc the orthonormalised tangent of the helix family (35)-(36) at curvature
    ``k``, torsion ``tau`` (K, G = Gamma)."""
    u1 = np.empty(6)
    u2 = np.empty(6)
    for i in range(6):
        u1[i] = Q[i, 0] * Q[5, 0] + Q[i, 1] * Q[5, 1]
        u2[i] = Q[i, 0] * Q[1, 0] + Q[i, 1] * Q[1, 1]
    Qu = _orthonormal_pair(u1, u2)
    Au = np.zeros((2, 2))
    for a in range(2):
        for b in range(2):
            acc = 0.0
            for i in range(6):
                row = 0.0
                for j in range(6):
                    row += J[i, j] * Qu[j, b]
                acc += Qu[i, a] * row
            Au[a, b] = acc
    g = K / k - 1.0 + G
    c1 = np.zeros(6)
    c2 = np.zeros(6)
    # d/dk of (g k tau, g tau^2) with dg/dk = -K/k^2: g + k dg = G - 1 exactly, and dg tau^2 formed
    # without k^2 (which underflows for a nearly straight helix, k < 1e-154)
    c1[0], c1[2], c1[3] = tau * (G - 1.0), -(K / k) * (tau / k) * tau, 1.0
    c2[0], c2[2], c2[5] = g * k, 2.0 * g * tau, 1.0
    return Qu, Au, _orthonormal_pair(c1, c2)


@jit
def expm2(A, t, E):
    """E = exp(A t) for a real 2 x 2 matrix A (closed form: A = a I + B with B^2 = d I)."""
    a = 0.5 * (A[0, 0] + A[1, 1])
    b00, b01, b10, b11 = A[0, 0] - a, A[0, 1], A[1, 0], A[1, 1] - a
    d = b00 * b00 + b01 * b10
    x = d * t * t
    if abs(x) < 1e-6:
        e = math.exp(a * t)
        C = e * (1.0 + 0.5 * x + x * x / 24.0)
        S = e * t * (1.0 + x / 6.0 + x * x / 120.0)
    elif d > 0:  # e^{at} cosh(qt) and e^{at} sinh(qt)/q without overflow for large |t|
        q = math.sqrt(d) if t < 0 else -math.sqrt(d)
        em = math.exp((a - q) * t)
        g = math.expm1(2.0 * q * t)
        C = em * (1.0 + 0.5 * g)
        S = em * g / (2.0 * q)
    else:
        q = math.sqrt(-d)
        e = math.exp(a * t)
        C = e * math.cos(q * t)
        S = e * math.sin(q * t) / q
    E[0, 0] = C + S * b00
    E[0, 1] = S * b01
    E[1, 0] = S * b10
    E[1, 1] = C + S * b11


@jit
def linear_flow(A, xi, t):
    """exp(A t_k) xi for an array t, shape (n, 2): the linear tails of a connection."""
    out = np.empty((t.shape[0], 2))
    E = np.empty((2, 2))
    for k in range(t.shape[0]):
        expm2(A, t[k], E)
        out[k, 0] = E[0, 0] * xi[0] + E[0, 1] * xi[1]
        out[k, 1] = E[1, 0] * xi[0] + E[1, 1] * xi[1]
    return out


@jit
def _log_radius(Au, LT, xi, t, E):
    """(ln|L^T x|, |L^T x|^2, |x|^2) at x = exp(Au t) xi; ln|L^T x| = -inf or +inf where |L^T x|^2
    underflows or overflows."""
    expm2(Au, t, E)
    x0 = E[0, 0] * xi[0] + E[0, 1] * xi[1]
    x1 = E[1, 0] * xi[0] + E[1, 1] * xi[1]
    z0 = LT[0, 0] * x0 + LT[0, 1] * x1
    z1 = LT[1, 0] * x0 + LT[1, 1] * x1
    zz = z0 * z0 + z1 * z1
    xx = x0 * x0 + x1 * x1
    if not zz > 0.0:
        return -math.inf, zz, xx
    if zz == math.inf or zz != zz:
        return math.inf, zz, xx
    return 0.5 * math.log(zz), zz, xx


@jit
def flow_to_radius(Au, LT, xi, radius, t0):
    """Time t with |L^T exp(Au t) xi| = radius for the linear flow xi' = Au xi, whose Lyapunov norm
    |L^T xi| (M = L L^T, Au^T M + M Au = 2 I) grows monotonically: f(t) = ln|L^T x(t)| - ln(radius)
    has f' = |x|^2/|L^T x|^2 >= 1/|L^T|_F^2 > 0.  For a strongly non-normal Au, f' varies by the
    condition number of M along the flow and plain Newton overshoots (into overflow of exp(Au t));
    so the root is bracketed first, from f(t0) and that slope bound, and Newton's steps are kept
    inside the bracket, which every evaluation shrinks (bisection where a step would leave it).
    Returns (t, exp(Au t) xi); (NaN, NaN, NaN) if xi = 0 or the radius is not positive."""
    E = np.empty((2, 2))
    if not radius > 0.0 or (xi[0] == 0.0 and xi[1] == 0.0):
        return math.nan, math.nan, math.nan
    lr = math.log(radius)
    slope_min = 1.0 / (LT[0, 0] ** 2 + LT[0, 1] ** 2 + LT[1, 0] ** 2 + LT[1, 1] ** 2)
    t = t0
    lz, zz, xx = _log_radius(Au, LT, xi, t, E)
    f = lz - lr
    if f != f:
        return math.nan, math.nan, math.nan
    if f < 0.0:
        lo, hi = t, t - f / slope_min
    else:
        lo, hi = t - f / slope_min, t
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.nan, math.nan, math.nan
    for _ in range(200):
        if f == 0.0:
            break
        if f < 0.0:
            lo = max(lo, t)
        else:
            hi = min(hi, t)
        dt = math.nan
        if math.isfinite(f) and xx > 0.0 and math.isfinite(zz) and math.isfinite(xx):
            dt = (lr - lz) * zz / xx  # the Newton step -f/f'
        tn = t + dt
        if not (lo <= tn <= hi):
            tn = 0.5 * (lo + hi)
            dt = tn - t
        t = tn
        if abs(dt) <= 1e-14 * max(1.0, abs(t)) or hi - lo <= 1e-15 * max(1.0, abs(t)):
            break
        lz, zz, xx = _log_radius(Au, LT, xi, t, E)
        f = lz - lr
    expm2(Au, t, E)
    return t, E[0, 0] * xi[0] + E[0, 1] * xi[1], E[1, 0] * xi[0] + E[1, 1] * xi[1]


@jit
def manifold_start(Qu, Au, LT, LinvT, label, eps, Xs, p, Qc, W0):
    """Start point on W^u(X+) of the orbit ``label`` (tendril.shooting.Chart) at distance <= eps,
    corrected along the centre directions ``Qc`` onto the level set I1 = I1(X+), I2 = I2(X+);
    writes Y0 to W0[:6] and dY0/dlabel (transverse to the flow) to W0[6:12]."""
    c, s_ = math.cos(label), math.sin(label)
    xi = np.empty(2)
    xi[0] = LinvT[0, 0] * c + LinvT[0, 1] * s_
    xi[1] = LinvT[1, 0] * c + LinvT[1, 1] * s_
    # radius in the Lyapunov norm that keeps |xi| <= eps: |xi| <= |L^T xi| |L^-T|
    nrm = math.sqrt(LinvT[0, 0] ** 2 + LinvT[0, 1] ** 2 + LinvT[1, 0] ** 2 + LinvT[1, 1] ** 2)
    t, e0, e1 = flow_to_radius(Au, LT, xi, eps / nrm, math.log(eps / nrm) / (0.5 * (Au[0, 0] + Au[1, 1])))
    E = np.empty((2, 2))
    expm2(Au, t, E)
    dx0 = -LinvT[0, 0] * s_ + LinvT[0, 1] * c
    dx1 = -LinvT[1, 0] * s_ + LinvT[1, 1] * c
    d0 = E[0, 0] * dx0 + E[0, 1] * dx1
    d1 = E[1, 0] * dx0 + E[1, 1] * dx1
    Y = np.empty(6)
    dY = np.empty(6)
    for i in range(6):
        Y[i] = Qu[i, 0] * e0 + Qu[i, 1] * e1
        dY[i] = Qu[i, 0] * d0 + Qu[i, 1] * d1
    r = np.empty(2)
    Gr = np.empty((2, 6))
    c0 = 0.0
    c1 = 0.0
    Yc = np.empty(6)
    if t != t:
        for i in range(12):
            W0[i] = math.nan
        return
    for _ in range(5):
        for i in range(6):
            Yc[i] = Y[i] + Qc[i, 0] * c0 + Qc[i, 1] * c1
        level_set2(Xs, p, Yc, r, Gr)
        m00 = m01 = m10 = m11 = 0.0
        for i in range(6):
            m00 += Gr[0, i] * Qc[i, 0]
            m01 += Gr[0, i] * Qc[i, 1]
            m10 += Gr[1, i] * Qc[i, 0]
            m11 += Gr[1, i] * Qc[i, 1]
        det = m00 * m11 - m01 * m10
        if det == 0.0 or det != det:  # the centre directions do not move the level set: no start point
            for i in range(12):
                W0[i] = math.nan
            return
        dc0 = (-r[0] * m11 + r[1] * m01) / det
        dc1 = (-r[1] * m00 + r[0] * m10) / det
        c0 += dc0
        c1 += dc1
        if abs(dc0) + abs(dc1) <= 1e-18 * eps:
            break
    for i in range(6):
        Yc[i] = Y[i] + Qc[i, 0] * c0 + Qc[i, 1] * c1
    level_set2(Xs, p, Yc, r, Gr)
    m00 = m01 = m10 = m11 = 0.0
    g0 = 0.0
    g1 = 0.0
    for i in range(6):
        m00 += Gr[0, i] * Qc[i, 0]
        m01 += Gr[0, i] * Qc[i, 1]
        m10 += Gr[1, i] * Qc[i, 0]
        m11 += Gr[1, i] * Qc[i, 1]
        g0 += Gr[0, i] * dY[i]
        g1 += Gr[1, i] * dY[i]
    det = m00 * m11 - m01 * m10
    if det == 0.0:
        det = math.nan
    dd0 = (-g0 * m11 + g1 * m01) / det
    dd1 = (-g1 * m00 + g0 * m10) / det
    for i in range(6):
        W0[i] = Yc[i]
        W0[6 + i] = dY[i] + Qc[i, 0] * dd0 + Qc[i, 1] * dd1


@jit
def shoot(Qu, Au, LT, LinvT, label, eps, Xs, p, Qc, rtol, h0, h_max, s_max, crossing, nv, S_out, Y_out):
    """One shot: start on W^u(X+) at ``label``, integrate (steps up to ``h_max``) to the
    ``crossing``-th downward crossing of F1 = 0 and return (status, n_nodes, G = F2 there,
    dG/dlabel, s*, X(s*)).  The kernel of both the Newton shots (called from Python, ``nv`` = 1)
    and the scan (:func:`shoot_labels`, ``nv`` = 0): one compiled specialisation for both, with
    the same argument types (a wrapper for each would compile and load the integrator once more).

    With s*(label) fixed by F1(s*) = 0: dG/dlabel = Z2 - F2' Z1 / F1' (Z = dY/dlabel)."""
    W0 = np.empty(12)
    manifold_start(Qu, Au, LT, LinvT, label, eps, Xs, p, Qc, W0)
    X = np.empty(6)
    for i in range(6):
        if not math.isfinite(W0[i]):  # no start point (see manifold_start): a failed shot
            for j in range(6):
                X[j] = math.nan
            S_out[0] = 0.0
            return EVENT_FAILED, 0, math.nan, math.nan, 0.0, X
    # the event F1 = 0 downward (index 0, direction -1) as run-time integers: literal ones would
    # compile a second dop853 beside the one tendril.shooting.integrate calls
    index = crossing - crossing
    st, n, s, W, dW = dop853(W0[: 6 * (1 + nv)], Xs, p, nv, s_max, rtol, 1e-300, h0, h_max, index, 0.0, index - 1,
                             crossing, 1e3, S_out, Y_out)
    for i in range(6):
        X[i] = Xs[i] + W[i]
    if st != EVENT_FOUND:
        return st, n, math.nan, math.nan, s, X
    # a tangential crossing (F1' = 0) has no derivative of the crossing time: NaN, a failed Newton step
    dG = W[7] - dW[1] * W[6] / dW[0] if nv > 0 and dW[0] != 0.0 else math.nan
    return st, n, W[1], dG, s, X


@jit
def shoot_labels(Qu, Au, LT, LinvT, labels, eps, Xs, p, Qc, rtol, h0, h_max, s_max, crossing, S_out, Y_out, out):
    """:func:`shoot` without the tangent, with steps up to ``h_max``, from every label of ``labels``
    (one call for a whole scan): out[k] = (status, G, F3 at the crossing); the nodes of the last
    shot are left in S_out, Y_out.
    If the first shot runs out of node storage (EVENT_MAX_STEPS: a long orbit, whose shots would all
    run out), the others are not shot: out[k, 0] = -1 for them (the caller sizes the storage and
    shoots them again)."""
    nv = crossing - crossing  # run-time 0: the signature of shoot called from Python
    for k in range(labels.shape[0]):
        st, n, G, dG, s, X = shoot(Qu, Au, LT, LinvT, labels[k], eps, Xs, p, Qc, rtol, h0, h_max, s_max, crossing,
                                   nv, S_out, Y_out)
        out[k, 0] = st
        out[k, 1] = G
        out[k, 2] = X[2]
        if k == 0 and st == EVENT_MAX_STEPS:
            for j in range(1, labels.shape[0]):
                out[j, 0] = -1.0
                out[j, 1] = math.nan
                out[j, 2] = math.nan
            return
