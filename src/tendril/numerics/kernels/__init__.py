"""Compiled kernels of the perversion solvers (:mod:`tendril.shooting`, :mod:`tendril.collocation`,
:mod:`tendril.perversion`): the right-hand side (26)-(31) in deviation form and its variational
equation, an adaptive DOP853 integrator with event location, the start point on the unstable
manifold, the Gauss collocation equations and their band solver, and Hermite dense output.

They are plain Python over NumPy arrays.  Nothing is compiled at import (``import tendril`` stays
light); the first call of any kernel compiles all of them with ``numba.njit(cache=True)``, which
stores the machine code on disk (a few seconds once, then a fraction of a second per process).
Without numba the same functions run as Python, correct but some 400 times slower.

Integrating the deviation Y = X - X* instead of the state keeps full relative precision in the
tails, where |Y| is 1e-9 while |X*| is of order 1: the products are expanded as
Delta(UV) = u* dv + du (v* + dv), which has no cancellation.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import math

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dc

__all__ = ["HAVE_NUMBA", "jit", "dev_rhs", "dop853", "fixed_point_jacobian", "fixed_point_bases", "level_set_deviation", "expm2", "linear_flow", "flow_to_radius", "manifold_start",
           "shoot", "gauss_newton_system", "gauss_stage_guess", "gauss_update", "bvp_banded_solve",
           "hermite_coefficients", "hermite_eval", "hermite_component_max", "hermite_norm_crossing",
           "hermite_summary",
           "HERMITE_DERIVATIVES", "GAUSS_A", "GAUSS_B", "GAUSS_C", "EVENT_FOUND", "EVENT_SPAN_END",
           "EVENT_MAX_STEPS", "EVENT_FAILED"]

HAVE_NUMBA = importlib.util.find_spec("numba") is not None

_KERNELS: list[str] = []


def jit(f):
    """Register ``f`` as a kernel.  Nothing is imported or compiled until the first call of any
    kernel, so that importing tendril stays light; then every kernel is replaced in this module by
    ``numba.njit(cache=True)`` of itself (or left as Python without numba)."""
    _KERNELS.append(f.__name__)

    @functools.wraps(f)
    def first_call(*args):
        _compile_all()
        return globals()[f.__name__](*args)

    first_call.py_func = f
    return first_call


def _compile_all() -> None:
    if _STATE["compiled"]:
        return
    numba = importlib.import_module("numba") if HAVE_NUMBA else None
    for name in _KERNELS:
        f = getattr(globals()[name], "py_func", globals()[name])
        globals()[name] = numba.njit(cache=True, nogil=True)(f) if numba is not None else f
    _STATE["compiled"] = True


_STATE = {"compiled": False}


# DOP853 tableau (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5), as shipped with SciPy.
_NS = _dc.N_STAGES  # 12 stages of the 8th-order step; 3 more for the 7th-order dense output
_A = np.ascontiguousarray(_dc.A, dtype=np.float64)
_B = np.ascontiguousarray(_dc.B, dtype=np.float64)
_C = np.ascontiguousarray(_dc.C, dtype=np.float64)
_E3 = np.ascontiguousarray(_dc.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_dc.E5, dtype=np.float64)
_D = np.ascontiguousarray(_dc.D, dtype=np.float64)
assert _A.shape == (16, 16) and _D.shape == (4, 16) and _NS == 12
assert np.allclose(_A[: _NS, : _NS].sum(axis=1), _C[: _NS]) and abs(_B.sum() - 1.0) < 1e-14

EVENT_FOUND = 0       # stopped at the requested crossing
EVENT_SPAN_END = 1    # reached s_max without it
EVENT_MAX_STEPS = 2   # ran out of steps (storage) before either
EVENT_FAILED = 3      # non-finite values, step-size underflow, or |Y| beyond the divergence bound


@jit
def dev_rhs(W, Xs, p, nv, out):
    """Y' = g(X* + Y) for the deviation Y = W[:6] from the fixed point X* (eqs. (26)-(31), tau0 = 0),
    and for ``nv`` tangent vectors Z_k = W[6k:6k+6] the variational equation Z' = g'(X* + Y) Z.

    ``p`` = (K, Lambda, Gamma).  Exact for any X*: the constant g(X*) = 0 is never formed.
    """
    K = p[0]
    L = p[1]
    G = p[2]
    a0, a1, a2, a3, a4, a5 = Xs[0], Xs[1], Xs[2], Xs[3], Xs[4], Xs[5]
    y0, y1, y2, y3, y4, y5 = W[0], W[1], W[2], W[3], W[4], W[5]
    x0, x1, x2, x3, x4, x5 = a0 + y0, a1 + y1, a2 + y2, a3 + y3, a4 + y4, a5 + y5
    out[0] = (a1 * y5 + y1 * x5) - (a2 * y4 + y2 * x4)
    out[1] = (a2 * y3 + y2 * x3) - (a0 * y5 + y0 * x5)
    out[2] = (a0 * y4 + y0 * x4) - (a1 * y3 + y1 * x3)
    out[3] = y1 + (L - G) * (a5 * y4 + y5 * x4)
    out[4] = -(y0 + (1.0 - G) * (a5 * y3 + y5 * x3) - K * y5) / L
    out[5] = ((1.0 - L) * (a3 * y4 + y3 * x4) - K * y4) / G
    for k in range(1, nv + 1):
        j = 6 * k
        z0, z1, z2, z3, z4, z5 = W[j], W[j + 1], W[j + 2], W[j + 3], W[j + 4], W[j + 5]
        out[j] = z1 * x5 + x1 * z5 - z2 * x4 - x2 * z4
        out[j + 1] = z2 * x3 + x2 * z3 - z0 * x5 - x0 * z5
        out[j + 2] = z0 * x4 + x0 * z4 - z1 * x3 - x1 * z3
        out[j + 3] = z1 + (L - G) * (z5 * x4 + x5 * z4)
        out[j + 4] = -(z0 + (1.0 - G) * (z5 * x3 + x5 * z3) - K * z5) / L
        out[j + 5] = ((1.0 - L) * (z3 * x4 + x3 * z4) - K * z4) / G


@jit
def _stage_state(W, Kst, s, h, out):
    n = W.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(s):
            acc += _A[s, j] * Kst[j, i]
        out[i] = W[i] + h * acc


@jit
def _dense_coefficients(W, Wn, Kst, h, Xs, p, nv, Fc, tmp):
    """Coefficients of the 7th-order DOP853 interpolant of the step W -> Wn (Kst[12] = f(Wn))."""
    n = W.shape[0]
    for s in range(_NS + 1, 16):
        _stage_state(W, Kst, s, h, tmp)
        dev_rhs(tmp, Xs, p, nv, Kst[s])
    for i in range(n):
        dy = Wn[i] - W[i]
        Fc[0, i] = dy
        Fc[1, i] = h * Kst[0, i] - dy
        Fc[2, i] = 2.0 * dy - h * (Kst[_NS, i] + Kst[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(16):
                acc += _D[r, j] * Kst[j, i]
            Fc[3 + r, i] = h * acc


@jit
def _dense_eval(W, Fc, x, i):
    """Component i of the DOP853 interpolant at the fraction x of the step."""
    y = 0.0
    for r in range(6, -1, -1):
        y += Fc[r, i]
        if (6 - r) % 2 == 0:
            y *= x
        else:
            y *= 1.0 - x
    return W[i] + y


@jit
def dop853(W0, Xs, p, nv, s_max, rtol, atol, h0, h_max, ev_index, ev_level, ev_direction, ev_count,
           y_bound, S_out, Y_out):
    """Integrate the deviation system (with ``nv`` tangent vectors) from s = 0 to at most ``s_max``
    with the adaptive DOP853 pair, stopping at the ``ev_count``-th crossing of
    X*[ev_index] + Y[ev_index] = ev_level in direction ``ev_direction`` (-1 downward, +1 upward,
    0 either; ``ev_count`` = 0 disables the event).

    The error is controlled on Y only, against ``atol + rtol * max|Y|`` (relative to the size of the
    deviation, so that the tails keep their relative accuracy).  Accepted nodes (s, Y) are written
    to ``S_out``/``Y_out`` (their length bounds the number of steps); the last node is the event.

    Returns (status, n_nodes, s_end, W_end, dW_end) with dW_end the derivative at the end.
    """
    n = W0.shape[0]
    Kst = np.empty((16, n))
    Fc = np.empty((7, n))
    W = W0.copy()
    Wn = np.empty(n)
    tmp = np.empty(n)
    cap = S_out.shape[0]
    dev_rhs(W, Xs, p, nv, Kst[0])
    s = 0.0
    h = min(h0, h_max, s_max)
    S_out[0] = 0.0
    for i in range(6):
        Y_out[0, i] = W[i]
    nodes = 1
    crossings = 0
    fac_min, fac_max, safety = 0.2, 10.0, 0.9
    rejected = False
    while True:
        if nodes >= cap:
            return EVENT_MAX_STEPS, nodes, s, W, Kst[0].copy()
        if h < 1e-12 * max(1.0, abs(s)):
            return EVENT_FAILED, nodes, s, W, Kst[0].copy()
        for st in range(1, _NS):
            _stage_state(W, Kst, st, h, tmp)
            dev_rhs(tmp, Xs, p, nv, Kst[st])
        for i in range(n):
            acc = 0.0
            for j in range(_NS):
                acc += _B[j] * Kst[j, i]
            Wn[i] = W[i] + h * acc
        dev_rhs(Wn, Xs, p, nv, Kst[_NS])
        ymax = 0.0
        for i in range(6):
            ymax = max(ymax, abs(W[i]), abs(Wn[i]))
        scale = atol + rtol * ymax
        e5 = 0.0
        e3 = 0.0
        for i in range(6):
            a5 = 0.0
            a3 = 0.0
            for j in range(_NS + 1):
                a5 += _E5[j] * Kst[j, i]
                a3 += _E3[j] * Kst[j, i]
            e5 += (a5 / scale) ** 2
            e3 += (a3 / scale) ** 2
        if e5 == 0.0 and e3 == 0.0:
            err = 0.0
        else:
            err = h * e5 / math.sqrt((e5 + 0.01 * e3) * 6.0)
        if not math.isfinite(err):
            h *= fac_min
            rejected = True
            continue
        if err > 1.0:
            h *= max(fac_min, safety * err ** (-1.0 / 8.0))
            rejected = True
            continue
        # accepted step: look for the event in it
        if ev_count > 0:
            g0 = Xs[ev_index] + W[ev_index] - ev_level
            g1 = Xs[ev_index] + Wn[ev_index] - ev_level
            hit = (g0 > 0.0 and g1 <= 0.0 and ev_direction <= 0) or (g0 < 0.0 and g1 >= 0.0 and ev_direction >= 0)
            if hit:
                crossings += 1
            if hit and crossings == ev_count:
                _dense_coefficients(W, Wn, Kst, h, Xs, p, nv, Fc, tmp)
                lo, hi = 0.0, 1.0
                x = g0 / (g0 - g1)
                for _ in range(60):
                    gx = _dense_eval(W, Fc, x, ev_index) + Xs[ev_index] - ev_level
                    if (gx > 0.0) == (g0 > 0.0):
                        lo = x
                    else:
                        hi = x
                    # derivative of the interpolant by a centred difference of the polynomial
                    d = 1e-7
                    dg = (_dense_eval(W, Fc, min(x + d, 1.0), ev_index)
                          - _dense_eval(W, Fc, max(x - d, 0.0), ev_index)) / (min(x + d, 1.0) - max(x - d, 0.0))
                    xn = x - gx / dg if dg != 0.0 else 0.5 * (lo + hi)
                    if not (lo <= xn <= hi):
                        xn = 0.5 * (lo + hi)
                    if abs(xn - x) < 1e-16 or hi - lo < 1e-16:
                        x = xn
                        break
                    x = xn
                for i in range(n):
                    tmp[i] = _dense_eval(W, Fc, x, i)
                dW = np.empty(n)
                dev_rhs(tmp, Xs, p, nv, dW)
                s_ev = s + x * h
                S_out[nodes] = s_ev
                for i in range(6):
                    Y_out[nodes, i] = tmp[i]
                return EVENT_FOUND, nodes + 1, s_ev, tmp.copy(), dW
        s += h
        for i in range(n):
            W[i] = Wn[i]
            Kst[0, i] = Kst[_NS, i]
        S_out[nodes] = s
        ok = True
        for i in range(6):
            Y_out[nodes, i] = W[i]
            if not math.isfinite(W[i]) or abs(W[i]) > y_bound:
                ok = False
        nodes += 1
        if not ok:
            return EVENT_FAILED, nodes, s, W, Kst[0].copy()
        if s >= s_max * (1.0 - 1e-15):
            return EVENT_SPAN_END, nodes, s, W, Kst[0].copy()
        if err == 0.0:
            fac = fac_max
        else:
            fac = min(fac_max, safety * err ** (-1.0 / 8.0))
        if rejected:
            fac = min(fac, 1.0)
        rejected = False
        h = min(h * fac, h_max, s_max - s)


# ---------------------------------------------------------------------------------------------
# Reversible shooting from the unstable manifold of X+ (section 7, ERRATA 31).

@jit
def _level_set_row(a, p, y, out):
    """I(X* + y) - I(X*) for the first integrals (23)-(25), expanded exactly in y (each integral is
    quadratic, so no cancellation): out = (dI1, dI2, dI3)."""
    K = p[0]
    L = p[1]
    G = p[2]
    out[0] = (2 * a[3] + y[3]) * y[3] + L * (2 * a[4] + y[4]) * y[4] + G * (2 * a[5] + y[5]) * y[5] + 2 * y[2]
    out[1] = (2 * a[0] + y[0]) * y[0] + (2 * a[1] + y[1]) * y[1] + (2 * a[2] + y[2]) * y[2]
    out[2] = (a[0] * y[3] + y[0] * (a[3] - K + y[3]) + L * (a[1] * y[4] + y[1] * (a[4] + y[4]))
              + G * (a[2] * y[5] + y[2] * (a[5] + y[5])))


@jit
def level_set_deviation(Xs, p, Y):
    """:func:`_level_set_row` for every row of Y (n, 6); returns (n, 3)."""
    out = np.empty((Y.shape[0], 3))
    for i in range(Y.shape[0]):
        _level_set_row(Xs, p, Y[i], out[i])
    return out


@jit
def _level_set2(Xs, p, Y, r, Gr):
    """dI1, dI2 of :func:`_level_set_row` at Y and their gradients (2 x 6)."""
    L = p[1]
    G = p[2]
    a = Xs
    d = np.empty(3)
    _level_set_row(Xs, p, Y, d)
    r[0] = d[0]
    r[1] = d[1]
    for j in range(6):
        Gr[0, j] = 0.0
        Gr[1, j] = 0.0
    Gr[0, 2] = 2.0
    Gr[0, 3] = 2 * (a[3] + Y[3])
    Gr[0, 4] = 2 * L * (a[4] + Y[4])
    Gr[0, 5] = 2 * G * (a[5] + Y[5])
    for j in range(3):
        Gr[1, j] = 2 * (a[j] + Y[j])


@jit
def fixed_point_jacobian(Xs, p):
    """g'(X*) (6, 6) at the fixed point X* (eqs. (26)-(31) differentiated, tau0 = 0)."""
    J = np.empty((6, 6))
    _jac_dev(np.zeros(6), Xs, p, J)
    return J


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
    dg = -K / (k * k)
    c1 = np.zeros(6)
    c2 = np.zeros(6)
    c1[0], c1[2], c1[3] = tau * (g + k * dg), dg * tau * tau, 1.0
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
def flow_to_radius(Au, LT, xi, radius, t0):
    """Time t with |L^T exp(Au t) xi| = radius for the linear flow xi' = Au xi, whose Lyapunov norm
    |L^T xi| (M = L L^T, Au^T M + M Au = 2 I) grows monotonically: d ln|L^T xi|/dt = |xi|^2/|L^T xi|^2.
    Newton's method from t0; returns (t, exp(Au t) xi)."""
    E = np.empty((2, 2))
    t = t0
    x0 = x1 = 0.0
    for _ in range(100):
        expm2(Au, t, E)
        x0 = E[0, 0] * xi[0] + E[0, 1] * xi[1]
        x1 = E[1, 0] * xi[0] + E[1, 1] * xi[1]
        z0 = LT[0, 0] * x0 + LT[0, 1] * x1
        z1 = LT[1, 0] * x0 + LT[1, 1] * x1
        zz = z0 * z0 + z1 * z1
        dt = (math.log(radius) - 0.5 * math.log(zz)) * zz / (x0 * x0 + x1 * x1)
        t += dt
        if abs(dt) <= 1e-14 * max(1.0, abs(t)):
            break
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
    for _ in range(5):
        for i in range(6):
            Yc[i] = Y[i] + Qc[i, 0] * c0 + Qc[i, 1] * c1
        _level_set2(Xs, p, Yc, r, Gr)
        m00 = m01 = m10 = m11 = 0.0
        for i in range(6):
            m00 += Gr[0, i] * Qc[i, 0]
            m01 += Gr[0, i] * Qc[i, 1]
            m10 += Gr[1, i] * Qc[i, 0]
            m11 += Gr[1, i] * Qc[i, 1]
        det = m00 * m11 - m01 * m10
        dc0 = (-r[0] * m11 + r[1] * m01) / det
        dc1 = (-r[1] * m00 + r[0] * m10) / det
        c0 += dc0
        c1 += dc1
        if abs(dc0) + abs(dc1) <= 1e-18 * eps:
            break
    for i in range(6):
        Yc[i] = Y[i] + Qc[i, 0] * c0 + Qc[i, 1] * c1
    _level_set2(Xs, p, Yc, r, Gr)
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
    dd0 = (-g0 * m11 + g1 * m01) / det
    dd1 = (-g1 * m00 + g0 * m10) / det
    for i in range(6):
        W0[i] = Yc[i]
        W0[6 + i] = dY[i] + Qc[i, 0] * dd0 + Qc[i, 1] * dd1


@jit
def shoot(Qu, Au, LT, LinvT, label, eps, Xs, p, Qc, rtol, h0, s_max, crossing, nv, S_out, Y_out):
    """One shot: start on W^u(X+) at ``label``, integrate to the ``crossing``-th downward crossing of
    F1 = 0 and return (status, n_nodes, G = F2 there, dG/dlabel, s*, X(s*)).

    With s*(label) fixed by F1(s*) = 0: dG/dlabel = Z2 - F2' Z1 / F1' (Z = dY/dlabel)."""
    W0 = np.empty(12)
    manifold_start(Qu, Au, LT, LinvT, label, eps, Xs, p, Qc, W0)
    st, n, s, W, dW = dop853(W0[: 6 * (1 + nv)], Xs, p, nv, s_max, rtol, 1e-300, h0, 1.0, 0, 0.0, -1,
                             crossing, 1e3, S_out, Y_out)
    X = np.empty(6)
    for i in range(6):
        X[i] = Xs[i] + W[i]
    if st != EVENT_FOUND:
        return st, n, math.nan, math.nan, s, X
    dG = W[7] - dW[1] * W[6] / dW[0] if nv > 0 else math.nan
    return st, n, W[1], dG, s, X


# ---------------------------------------------------------------------------------------------
# Gauss-Legendre collocation (m = 4 stages, order 8 at the mesh points), condensed per interval.

_GAUSS_M = 4


def _gauss_tableau(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre collocation tableau (c, A, b) with m stages (Hairer-Wanner II, IV.5)."""
    x, w = np.polynomial.legendre.leggauss(m)
    c = 0.5 * (x + 1.0)
    b = 0.5 * w
    # a_ij = int_0^{c_i} l_j(t) dt with l_j the Lagrange polynomials on the nodes c
    V = np.vander(c, m, increasing=True)  # V[i, k] = c_i^k
    coef = np.linalg.inv(V)               # l_j(t) = sum_k coef[k, j] t^k
    pw = np.array([[ci ** (k + 1) / (k + 1) for k in range(m)] for ci in c])
    A = pw @ coef
    return c, A, b


GAUSS_C, GAUSS_A, GAUSS_B = _gauss_tableau(_GAUSS_M)
assert np.allclose(GAUSS_A.sum(axis=1), GAUSS_C) and abs(GAUSS_B.sum() - 1.0) < 1e-15


@jit
def _jac_dev(Y, Xs, p, J):
    """Jacobian g'(X* + Y), eqs. (26)-(31) differentiated (tau0 = 0)."""
    K, L, G = p[0], p[1], p[2]
    x0, x1, x2 = Xs[0] + Y[0], Xs[1] + Y[1], Xs[2] + Y[2]
    x3, x4, x5 = Xs[3] + Y[3], Xs[4] + Y[4], Xs[5] + Y[5]
    for i in range(6):
        for j in range(6):
            J[i, j] = 0.0
    J[0, 1], J[0, 2], J[0, 4], J[0, 5] = x5, -x4, -x2, x1
    J[1, 0], J[1, 2], J[1, 3], J[1, 5] = -x5, x3, x2, -x0
    J[2, 0], J[2, 1], J[2, 3], J[2, 4] = x4, -x3, -x1, x0
    J[3, 1] = 1.0
    J[3, 4] = (L - G) * x5
    J[3, 5] = (L - G) * x4
    J[4, 0] = -1.0 / L
    J[4, 3] = -(1.0 - G) * x5 / L
    J[4, 5] = -((1.0 - G) * x3 - K) / L
    J[5, 3] = (1.0 - L) * x4 / G
    J[5, 4] = ((1.0 - L) * x3 - K) / G


@jit
def _lu_solve_inplace(M, R):
    """Solve M X = R (M n x n, R n x k) by Gaussian elimination with partial pivoting; R is
    overwritten by X, M by its factors.  Returns the smallest pivot magnitude."""
    n = M.shape[0]
    k = R.shape[1]
    pmin = np.inf
    for c in range(n):
        piv = c
        best = abs(M[c, c])
        for r in range(c + 1, n):
            if abs(M[r, c]) > best:
                best = abs(M[r, c])
                piv = r
        pmin = min(pmin, best)
        if best == 0.0:
            return 0.0
        if piv != c:
            for j in range(n):
                M[c, j], M[piv, j] = M[piv, j], M[c, j]
            for j in range(k):
                R[c, j], R[piv, j] = R[piv, j], R[c, j]
        inv = 1.0 / M[c, c]
        for r in range(c + 1, n):
            f = M[r, c] * inv
            if f != 0.0:
                for j in range(c + 1, n):
                    M[r, j] -= f * M[c, j]
                for j in range(k):
                    R[r, j] -= f * R[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / M[c, c]
        for j in range(k):
            acc = R[c, j]
            for q in range(c + 1, n):
                acc -= M[c, q] * R[q, j]
            R[c, j] = acc * inv
    return pmin


@jit
def gauss_newton_system(Ymesh, Kst, hs, Xs, p, Ga, Gb, G_out, c_out, S_out, t_out):
    """Linearise the Gauss collocation equations of Y' = g(X* + Y) on every interval and
    eliminate the stage unknowns.

    Unknowns: mesh values Ymesh (N+1, 6) and stage derivatives Kst (N, m, 6).  Equations per
    interval i (width h = hs[i]): K_j = g(X* + y_i + h sum_l A_jl K_l) and
    y_{i+1} = y_i + h sum_j b_j K_j.  With the Newton corrections dK = S_i dy_i + t_i the mesh
    equations become dy_{i+1} = G_i dy_i + c_i; this fills G_out (N, 6, 6), c_out (N, 6) and
    S_out (N, 6m, 6), t_out (N, 6m).  Returns (max residual, smallest pivot).
    """
    N = hs.shape[0]
    m = Ga.shape[0]
    nm = 6 * m
    M = np.empty((nm, nm))
    R = np.empty((nm, 7))
    J = np.empty((m, 6, 6))
    Ystage = np.empty(6)
    gv = np.empty(6)
    res_max = 0.0
    pmin = np.inf
    for i in range(N):
        h = hs[i]
        # stage residuals and Jacobians
        for j in range(m):
            for q in range(6):
                acc = 0.0
                for l in range(m):
                    acc += Ga[j, l] * Kst[i, l, q]
                Ystage[q] = Ymesh[i, q] + h * acc
            dev_rhs(Ystage, Xs, p, 0, gv)
            _jac_dev(Ystage, Xs, p, J[j])
            for q in range(6):
                r = gv[q] - Kst[i, j, q]
                R[6 * j + q, 6] = r
                res_max = max(res_max, abs(r))
        # M = I - h (A (x) J_j) row-blockwise; RHS columns 0..5: J_j (for dy_i)
        for j in range(m):
            for q in range(6):
                row = 6 * j + q
                for l in range(m):
                    for r_ in range(6):
                        M[row, 6 * l + r_] = -h * Ga[j, l] * J[j, q, r_]
                M[row, row] += 1.0
                for r_ in range(6):
                    R[row, r_] = J[j, q, r_]
        pm = _lu_solve_inplace(M, R)
        pmin = min(pmin, pm)
        for row in range(nm):
            for r_ in range(6):
                S_out[i, row, r_] = R[row, r_]
            t_out[i, row] = R[row, 6]
        # mesh equation residual y_i + h sum b_j K_j - y_{i+1} and its condensed form
        for q in range(6):
            acc = 0.0
            for j in range(m):
                acc += Gb[j] * Kst[i, j, q]
            rmesh = Ymesh[i, q] + h * acc - Ymesh[i + 1, q]
            res_max = max(res_max, abs(rmesh))
            cc = rmesh
            for j in range(m):
                cc += h * Gb[j] * t_out[i, 6 * j + q]
            c_out[i, q] = cc
            for r_ in range(6):
                g = 1.0 if r_ == q else 0.0
                for j in range(m):
                    g += h * Gb[j] * S_out[i, 6 * j + q, r_]
                G_out[i, q, r_] = g
    return res_max, pmin


@jit
def gauss_stage_guess(Yst, Xs, p, Kst):
    """Stage derivatives K = g(X* + Y) from stage values Yst (N, m, 6)."""
    N, m = Yst.shape[0], Yst.shape[1]
    for i in range(N):
        for j in range(m):
            dev_rhs(Yst[i, j], Xs, p, 0, Kst[i, j])


@jit
def gauss_update(Ymesh, Kst, dy, S, t):
    """Apply the Newton correction: y += dy, K_i += S_i dy_i + t_i."""
    N, m = Kst.shape[0], Kst.shape[1]
    for i in range(N):
        for j in range(m):
            for q in range(6):
                acc = t[i, 6 * j + q]
                for r in range(6):
                    acc += S[i, 6 * j + q, r] * dy[i, r]
                Kst[i, j, q] += acc
    for i in range(N + 1):
        for q in range(6):
            Ymesh[i, q] += dy[i, q]


@jit
def bvp_banded_solve(G, c, BL, rL, BR, rR):
    """Solve BL dy_0 = rL, dy_{i+1} - G_i dy_i = c_i (i < N), BR dy_N = rR for dy (N+1, 6).

    The unknowns dy_0..dy_N and the equations in this order form a band matrix (lower bandwidth
    kL + 5, upper 11 - kL for kL = rows of BL); it is factored by Gaussian elimination with partial
    pivoting inside the band (as LAPACK gbsv), which is stable for the dichotomic systems of
    connecting orbits, unlike condensing to a single-shooting matrix product.
    Returns (dy, smallest pivot / largest entry)."""
    N = G.shape[0]
    kL = BL.shape[0]
    n = 6 * (N + 1)
    kl = kL + 5
    ku = 11 - kL
    wd = 2 * kl + ku + 1
    A = np.zeros((n, wd))  # A[i, j - i + kl] = a_ij
    b = np.zeros(n)
    for r in range(kL):
        for q in range(6):
            A[r, q - r + kl] = BL[r, q]
        b[r] = rL[r]
    for i in range(N):
        for q in range(6):
            row = kL + 6 * i + q
            for q2 in range(6):
                A[row, 6 * i + q2 - row + kl] = -G[i, q, q2]
            A[row, 6 * i + 6 + q - row + kl] += 1.0
            b[row] = c[i, q]
    for r in range(6 - kL):
        row = n - (6 - kL) + r
        for q in range(6):
            A[row, 6 * N + q - row + kl] = BR[r, q]
        b[row] = rR[r]
    amax = 0.0
    for i in range(n):
        for j in range(wd):
            amax = max(amax, abs(A[i, j]))
    pmin = np.inf
    for col in range(n):
        last = min(n - 1, col + kl)
        piv = col
        best = abs(A[col, kl])
        for r in range(col + 1, last + 1):
            v = abs(A[r, col - r + kl])
            if v > best:
                best = v
                piv = r
        pmin = min(pmin, best)
        if best == 0.0:
            return np.zeros((N + 1, 6)), 0.0
        cend = min(n - 1, col + ku + kl)
        if piv != col:
            for cc in range(col, cend + 1):
                jp = cc - piv + kl
                jc = cc - col + kl
                A[piv, jp], A[col, jc] = A[col, jc], A[piv, jp]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / A[col, kl]
        for r in range(col + 1, last + 1):
            f = A[r, col - r + kl] * inv
            if f != 0.0:
                for cc in range(col + 1, cend + 1):
                    A[r, cc - r + kl] -= f * A[col, cc - col + kl]
                b[r] -= f * b[col]
    x = np.empty(n)
    for col in range(n - 1, -1, -1):
        acc = b[col]
        cend = min(n - 1, col + ku + kl)
        for cc in range(col + 1, cend + 1):
            acc -= A[col, cc - col + kl] * x[cc]
        x[col] = acc / A[col, kl]
    return x.reshape((N + 1, 6)), pmin / amax


# ---------------------------------------------------------------------------------------------
# Dense output of a stored orbit: Hermite interpolation of degree 9 with derivatives from the ODE.

HERMITE_DERIVATIVES = 5


def _hermite_matrix(nd: int) -> np.ndarray:
    """Inverse of the map from the coefficients of p(t) = sum a_k t^k (k < 2 nd) to the derivatives
    p^(j), j < nd, at t = 0 and t = 1."""
    n = 2 * nd
    M = np.zeros((n, n))
    for j in range(nd):
        M[j, j] = math.factorial(j)
        for kk in range(j, n):
            M[nd + j, kk] = math.factorial(kk) / math.factorial(kk - j)
    return np.linalg.inv(M)


_HERMITE = _hermite_matrix(HERMITE_DERIVATIVES)


@jit
def _bilinear(u, v, p, out):
    """b(u, v): the symmetric bilinear part of g = L X + b(X, X) (26)-(31) (tau0 = 0)."""
    L = p[1]
    G = p[2]
    out[0] = 0.5 * (u[1] * v[5] + v[1] * u[5] - u[2] * v[4] - v[2] * u[4])
    out[1] = 0.5 * (u[2] * v[3] + v[2] * u[3] - u[0] * v[5] - v[0] * u[5])
    out[2] = 0.5 * (u[0] * v[4] + v[0] * u[4] - u[1] * v[3] - v[1] * u[3])
    out[3] = 0.5 * (L - G) * (u[5] * v[4] + v[5] * u[4])
    out[4] = -0.5 * (1.0 - G) * (u[5] * v[3] + v[5] * u[3]) / L
    out[5] = 0.5 * (1.0 - L) * (u[3] * v[4] + v[3] * u[4]) / G


@jit
def hermite_coefficients(s, Y, Xs, p):
    """Coefficients (n-1, 10, 6) in t = (u - s_i)/h_i of the two-point Hermite interpolant of degree
    9 of the deviation Y at the nodes s, matching Y and four derivatives from the ODE at both ends
    (error h^10 |Y^(10)|/(10! 2^10)).  With J = g'(X) and g = L X + b(X, X):
    Y' = g(X* + Y) (deviation form), Y'' = J Y', Y3 = J Y'' + 2 b(Y', Y'), Y4 = J Y3 + 6 b(Y', Y'')."""
    n = s.shape[0]
    nd = HERMITE_DERIVATIVES
    D = np.empty((n, nd, 6))
    W = np.empty(12)
    out = np.empty(12)
    b = np.empty(6)
    for i in range(n):
        for q in range(6):
            W[q] = Y[i, q]
            D[i, 0, q] = Y[i, q]
        dev_rhs(W, Xs, p, 0, out)
        for q in range(6):
            D[i, 1, q] = out[q]
        for d in range(2, nd):
            for q in range(6):
                W[6 + q] = D[i, d - 1, q]
            dev_rhs(W, Xs, p, 1, out)  # out[6:] = J(X) Y^(d-1)
            if d == 2:
                for q in range(6):
                    D[i, d, q] = out[6 + q]
            elif d == 3:
                _bilinear(D[i, 1], D[i, 1], p, b)
                for q in range(6):
                    D[i, d, q] = out[6 + q] + 2.0 * b[q]
            else:
                _bilinear(D[i, 1], D[i, 2], p, b)
                for q in range(6):
                    D[i, d, q] = out[6 + q] + 6.0 * b[q]
    coef = np.zeros((n - 1, 2 * nd, 6))
    for i in range(n - 1):
        h = s[i + 1] - s[i]
        for q in range(6):
            hp = 1.0
            for d in range(nd):
                c0 = D[i, d, q] * hp
                c1 = D[i + 1, d, q] * hp
                # rows r < nd are the Taylor coefficients at t = 0: only (r, r) is nonzero there
                coef[i, d, q] += _HERMITE[d, d] * c0
                for r in range(nd, 2 * nd):
                    coef[i, r, q] += _HERMITE[r, d] * c0 + _HERMITE[r, nd + d] * c1
                hp *= h
    return coef


@jit
def hermite_eval(s, coef, u, out):
    """Evaluate the piecewise polynomial of :func:`hermite_coefficients` at u (within [s0, s_end])."""
    n = s.shape[0]
    m = coef.shape[1]
    for j in range(u.shape[0]):
        x = u[j]
        lo, hi = 0, n - 2
        while lo < hi:  # last i with s[i] <= x, clipped to [0, n-2]
            mid = (lo + hi + 1) // 2
            if s[mid] <= x:
                lo = mid
            else:
                hi = mid - 1
        i = lo
        t = (x - s[i]) / (s[i + 1] - s[i])
        for q in range(6):
            v = coef[i, m - 1, q]
            for r in range(m - 2, -1, -1):
                v = v * t + coef[i, r, q]
            out[j, q] = v


@jit
def _poly_val(coef, i, q, t):
    """Component q of interval i's polynomial at t (Horner)."""
    m = coef.shape[1]
    v = coef[i, m - 1, q]
    for r in range(m - 2, -1, -1):
        v = v * t + coef[i, r, q]
    return v


@jit
def _poly_d2(coef, i, q, t):
    """Value and first two t-derivatives of component q of interval i's polynomial at t."""
    m = coef.shape[1]
    v = coef[i, m - 1, q]
    d1 = 0.0
    d2 = 0.0
    for r in range(m - 2, -1, -1):
        d2 = d2 * t + 2.0 * d1
        d1 = d1 * t + v
        v = v * t + coef[i, r, q]
    return v, d1, d2


@jit
def hermite_component_max(coef, i0, i1, q):
    """Largest value of component q of the piecewise polynomial over intervals i0..i1: in each,
    sampling, then Newton's method on the derivative from the best sample (each interval on its
    own, so that a maximum just beside a node is not lost to the neighbouring interval's endpoint)."""
    best = -np.inf
    for i in range(i0, i1 + 1):
        top, bt = -np.inf, 0.0
        for j in range(65):
            t = j / 64.0
            v = _poly_val(coef, i, q, t)
            if v > top:
                top, bt = v, t
        t = bt
        for _ in range(50):
            v, d1, d2 = _poly_d2(coef, i, q, t)
            if d2 >= 0.0:
                break
            tn = min(1.0, max(0.0, t - d1 / d2))
            if abs(tn - t) < 1e-15:
                t = tn
                break
            t = tn
        best = max(best, top, _poly_val(coef, i, q, t))
    return best


@jit
def hermite_norm_crossing(coef, i, lo, hi, thr):
    """t in [lo, hi] where |p_i(t)| = thr (|p_i| - thr changes sign there): safeguarded Newton."""
    t = 0.5 * (lo + hi)
    flo = 0.0
    for q in range(6):
        flo += _poly_d2(coef, i, q, lo)[0] ** 2
    flo -= thr * thr
    for _ in range(100):
        f = -thr * thr
        df = 0.0
        for q in range(6):
            val, d1, _ = _poly_d2(coef, i, q, t)
            f += val * val
            df += 2.0 * val * d1
        if (f < 0.0) == (flo < 0.0):
            lo = t
        else:
            hi = t
        tn = t - f / df if df != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-15 or hi - lo <= 1e-15:
            return tn
        t = tn
    return t


@jit
def hermite_summary(s, coef, Y, thr, moments):
    """The summary quantities of a stored half orbit (:class:`tendril.perversion.Perversion`) from
    the piecewise polynomial of :func:`hermite_coefficients`, in one pass:

    * ``u_cross``: the outermost u where |p(u)| crosses ``thr`` (sampled at the nodes and the
      interval midpoints, then :func:`hermite_norm_crossing`), or s[0] if |p| > thr already there;
    * ``top``: the largest value of component 5 (:func:`hermite_component_max` around the largest node value);
    * ``exact`` (6,): the integral of p over [s0, s_end] by exact integration of the polynomials;
    * ``gauss`` (6,): the same integral by a Gauss rule in every interval, an independent check of
      ``exact``: ``moments[k]`` = sum_j w_j t_j^k for its nodes t_j and weights w_j on [0, 1] (the
      rule applied to each monomial; = 1/(k+1) up to rounding where it is exact).
    """
    n = s.shape[0]
    m = coef.shape[1]
    thr2 = thr * thr
    # width: the first grid point (nodes and midpoints, in order) with |p| > thr
    u_cross = s[0]
    for g in range(2 * n - 1):
        k = g // 2
        if g == 2 * n - 2:  # the last node, at t = 1 of the last interval
            k = n - 2
            t = 1.0
        elif g % 2 == 0:
            t = 0.0
        else:
            t = (0.5 * (s[k] + s[k + 1]) - s[k]) / (s[k + 1] - s[k])
        nrm2 = 0.0
        for q in range(6):
            nrm2 += _poly_val(coef, k, q, t) ** 2
        if nrm2 > thr2:
            if g > 0:
                kk = (g - 1) // 2
                h = s[kk + 1] - s[kk]
                x0 = (0.5 * (s[kk] + s[kk + 1]) - s[kk]) / h if (g - 1) % 2 == 1 else 0.0
                x1 = (0.5 * (s[kk] + s[kk + 1]) - s[kk]) / h if g % 2 == 1 else 1.0
                u_cross = s[kk] + hermite_norm_crossing(coef, kk, x0, x1, thr) * h
            break
    # max of component 5 around the largest node value
    im = 0
    for i in range(1, n):
        if Y[i, 5] > Y[im, 5]:
            im = i
    top = hermite_component_max(coef, max(im - 1, 0), min(im, n - 2), 5)
    exact = np.zeros(6)
    gauss = np.zeros(6)
    for i in range(n - 1):
        h = s[i + 1] - s[i]
        for q in range(6):
            acc = 0.0
            acc_g = 0.0
            for r in range(m):
                acc += coef[i, r, q] / (r + 1)
                acc_g += coef[i, r, q] * moments[r]
            exact[q] += h * acc
            gauss[q] += h * acc_g
    return u_cross, top, exact, gauss
