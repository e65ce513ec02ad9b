"""Dense output of a stored orbit: two-point Hermite interpolation of degree 9 with four
derivatives from the ODE (tau0 = 0), its evaluation and the summary quantities of a perversion
(width crossing, largest twist, exact and Gauss integrals), compiled (see :mod:`._jit`)."""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .system import dev_rhs

__all__ = ["HERMITE_DERIVATIVES", "hermite_coefficients", "hermite_eval", "hermite_component_max",
           "hermite_norm_crossing", "hermite_summary", "axial_core_returns"]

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
    none = n - n  # 0 and 1 tangent vectors as run-time integers: a literal 0 or 1 would compile dev_rhs again
    one = none + 1
    for i in range(n):
        for q in range(6):
            W[q] = Y[i, q]
            D[i, 0, q] = Y[i, q]
        dev_rhs(W, Xs, p, none, out)
        for q in range(6):
            D[i, 1, q] = out[q]
        for d in range(2, nd):
            for q in range(6):
                W[6 + q] = D[i, d - 1, q]
            dev_rhs(W, Xs, p, one, out)  # out[6:] = J(X) Y^(d-1)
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
def _interval_of(s, x):
    """The last i with s[i] <= x, clipped to [0, len(s) - 2] (bisection on the increasing s)."""
    lo, hi = 0, s.shape[0] - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if s[mid] <= x:
            lo = mid
        else:
            hi = mid - 1
    return lo


@jit
def hermite_eval(s, coef, u, out):
    """Evaluate the piecewise polynomial of :func:`hermite_coefficients` at u (within [s0, s_end])."""
    m = coef.shape[1]
    for j in range(u.shape[0]):
        x = u[j]
        i = _interval_of(s, x)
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
        if t == 0.0:  # at a node the polynomial is its constant coefficient
            for q in range(6):
                nrm2 += coef[k, 0, q] ** 2
        else:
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


@jit
def axial_core_returns(s, coef, F3p, u):
    """Whether the axial advance of a perversion returns to its symmetry plane on the core, from the
    F3 polynomials (component 2) of :func:`hermite_coefficients` on the half orbit's nodes ``s``
    (ascending to 0), F3p = F3 at X+ and the unit arclengths ``u`` <= 0 of a grid:
    T k (z(-u) - z(0)) = F3p (-u) + int_u^0 Y2 (Y2 the F3 deviation, integrated exactly).

    Returns (hit, unsafe0): hit when that is <= 0 at a node in [min u, 0) or at a grid point of the
    core on an interval where F3 can be negative (its lower bound F3p + c0 - sum_{r>0} |c_r| over
    t in [0, 1] is <= 0; elsewhere z increases there and its least value is at a node, tested);
    unsafe0 whether the first interval is such one (grid points below the core are then tested
    on the linear tail by the caller)."""
    n = s.shape[0]
    m = coef.shape[1]
    R = np.empty(n)  # int_{s_j}^0 Y2, summed from s = 0 outwards
    R[n - 1] = 0.0
    acc = 0.0
    for i in range(n - 2, -1, -1):
        a = 0.0
        for r in range(m):
            a += coef[i, r, 2] / (r + 1)
        acc += (s[i + 1] - s[i]) * a
        R[i] = acc
    u_min = u[0]
    for j in range(u.shape[0]):
        u_min = min(u_min, u[j])
    for i in range(n):
        if s[i] < 0.0 and s[i] >= u_min and F3p * -s[i] + R[i] <= 0.0:
            return True, False
    unsafe = np.empty(n - 1, dtype=np.bool_)
    for i in range(n - 1):
        low = F3p + coef[i, 0, 2]
        for r in range(1, m):
            low -= abs(coef[i, r, 2])
        unsafe[i] = low <= 0.0
    for j in range(u.shape[0]):
        x = u[j]
        if x < s[0]:
            continue
        lo = _interval_of(s, x)
        if not unsafe[lo]:
            continue
        h = s[lo + 1] - s[lo]
        t = (x - s[lo]) / h
        v = coef[lo, m - 1, 2] / m
        for r in range(m - 2, -1, -1):
            v = v * t + coef[lo, r, 2] / (r + 1)
        if F3p * -x + R[lo] - h * v * t <= 0.0:
            return True, unsafe[0]
    return False, unsafe[0]
