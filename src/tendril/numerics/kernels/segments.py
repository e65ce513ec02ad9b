"""The clamped rod's condensed mesh equations solved on a few segment nodes, compiled (see
:mod:`._jit`): :func:`condense_segments` and :func:`expand_segments`.

A Newton step of the collocation equations, after the stages are eliminated
(:func:`.collocation.gauss_newton_system`), is the linear recurrence dy_{i+1} = G_i dy_i + c_i on
the N intervals with the clamps' rows at both ends.  Carried over a segment of intervals
i0 .. i1 - 1 it becomes dy_{i1} = P dy_{i0} + q with P = G_{i1-1} ... G_{i0}: the band system of
the segment nodes only (13 per node: some 20 nodes for a 10-turn rod, against 305 mesh points) is
solved by LAPACK's pivoted band LU, and the mesh values inside each segment follow from the node by
the recurrence.  That is multiple shooting on the discrete equations, as the continuation's Jacobian
already is (:mod:`tendril.finite.equations`); a segment ends where its product outgrows
``growth``, so the recurrence amplifies rounding by at most that factor (single shooting over the
whole rod would amplify it by the product over all segments).

The step derivatives are block triangular in (x, q, w), w = (F, kappa): the stages see neither x
nor, in w, q, and x' = d3 does not depend on x (G_xx = I).  Products keep the structure: row r has
non-zero entries in columns lo(r) .. n - 1 only, and column c in rows 0 .. hi(c) - 1 only
(lo = 0, 3, 7 and hi = 3, 7, 13 on the x, q and w blocks), which the products skip: 0.75 thousand
multiply-adds per interval instead of 2.2.  The same structured product is written out in
:func:`.collocation.gauss_segment_products` (the shooting map's): a helper shared by both, called
once per interval, measured 1.3x (here) and 1.7x (there) slower, so each loop stays inline.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["condense_segments", "expand_segments", "segment_rhs"]

_N = 13


@jit
def _lo(r):
    """The first column of row r that can be non-zero."""
    return 0 if r < 3 else (3 if r < 7 else 7)


@jit
def _hi(c):
    """One past the last row of column c that can be non-zero."""
    return 3 if c < 3 else (7 if c < 7 else _N)


@jit
def condense_segments(G, c, growth, P_out, q_out, nodes_out):
    """The segments' products P_out[k] = G_{i1-1} ... G_{i0} and q_out[k] (dy_{i1} = P dy_{i0} + q
    for the recurrence dy_{i+1} = G_i dy_i + c_i), with the nodes nodes_out[k] = i0 (nodes_out[0] =
    0, nodes_out[M] = N): a segment ends after the interval at which the largest entry of its
    product exceeds ``growth`` (NaN in a G ends it too, and the NaN goes on into the band matrix).
    P_out, q_out need N rows at most.  Returns the number M of segments."""
    N = G.shape[0]
    P = np.empty((_N, _N))
    tmp = np.empty((_N, _N))
    q = np.empty(_N)
    tq = np.empty(_N)
    k = 0
    nodes_out[0] = 0
    fresh = True
    for i in range(N):
        if fresh:
            for r in range(_N):
                for col in range(_N):
                    P[r, col] = 1.0 if r == col else 0.0
                q[r] = 0.0
            fresh = False
        big = 0.0
        for r in range(_N):
            lo = _lo(r)
            acc = c[i, r]
            for l in range(lo, _N):
                acc += G[i, r, l] * q[l]
            tq[r] = acc
            for col in range(_N):
                if col < lo:
                    tmp[r, col] = 0.0
                    continue
                acc = 0.0
                for l in range(lo, _hi(col)):
                    acc += G[i, r, l] * P[l, col]
                tmp[r, col] = acc
                a = abs(acc)
                big = a if a > big or a != a else big
        for r in range(_N):
            q[r] = tq[r]
            for col in range(_N):
                P[r, col] = tmp[r, col]
        if not big <= growth or i == N - 1:
            for r in range(_N):
                q_out[k, r] = q[r]
                for col in range(_N):
                    P_out[k, r, col] = P[r, col]
            k += 1
            nodes_out[k] = i + 1
            fresh = True
    return k


@jit
def expand_segments(G, c, nodes, M, dy_nodes, dy_out):
    """The mesh values dy_out (N + 1, 13) from the node values dy_nodes (M + 1, 13) by the
    recurrence dy_{i+1} = G_i dy_i + c_i inside each segment (a node takes its solved value)."""
    y = np.empty(_N)
    for k in range(M):
        i0, i1 = nodes[k], nodes[k + 1]
        for r in range(_N):
            y[r] = dy_nodes[k, r]
            dy_out[i0, r] = y[r]
        for i in range(i0, i1 - 1):
            for r in range(_N):
                acc = c[i, r]
                for l in range(_lo(r), _N):
                    acc += G[i, r, l] * y[l]
                dy_out[i + 1, r] = acc
            for r in range(_N):
                y[r] = dy_out[i + 1, r]
    for r in range(_N):
        dy_out[nodes[M], r] = dy_nodes[M, r]


@jit
def segment_rhs(G, c, nodes, M, q_out):
    """q_out[k] (M, 13): the right-hand side of segment k's node equation dy_{i1} = P_k dy_{i0} +
    q_k for the recurrence dy_{i+1} = G_i dy_i + c_i (:func:`condense_segments` with the products
    and the nodes known: a new right-hand side for the factored node system)."""
    q = np.empty(_N)
    tq = np.empty(_N)
    for k in range(M):
        for r in range(_N):
            q[r] = 0.0
        for i in range(nodes[k], nodes[k + 1]):
            for r in range(_N):
                acc = c[i, r]
                for l in range(_lo(r), _N):
                    acc += G[i, r, l] * q[l]
                tq[r] = acc
            for r in range(_N):
                q[r] = tq[r]
        for r in range(_N):
            q_out[k, r] = q[r]
