"""An adaptive DOP853 integrator (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5) of the
deviation equation with tangent vectors, error control relative to |Y|, event location by its
7th-order dense output, compiled (see :mod:`._jit`)."""

from __future__ import annotations

import math

import numpy as np

from . import _dop853_tableau as _dc
from ._jit import jit
from .system import dev_rhs

__all__ = ["dop853", "EVENT_FOUND", "EVENT_SPAN_END", "EVENT_MAX_STEPS", "EVENT_FAILED"]

# DOP853 tableau (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5), as shipped with SciPy (:mod:`._dop853_tableau`).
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
