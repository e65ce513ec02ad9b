"""Stability of a clamped equilibrium (issue 9, item 3): the index of the second variation.

The energy (eq. (20) integrated over the rod)

    E = int_0^L 1/2 [(kappa1 - K)^2 + Lambda kappa2^2 + Gamma (kappa3 - tau0)^2] ds

is discretised on ``segments`` equal segments of length h: frames D_j at the nodes s_j = j h (the
directors as columns), the curvature of segment j the rotation vector of D_j^T D_{j+1} over h (the
midpoint Darboux vector in the director frame, second order), E = sum_j h e(kappa_j), and the end
position x(L) = sum_j h d3(s_j) with trapezoidal weights.  A nearby state is D_j -> exp([theta_j]) D_j
(theta_j a rotation vector in the fixed frame); the clamps fix theta_0 = theta_N = 0.

* **displacement control**: minimise E subject to x(L) = (0, 0, z);
* **force control**: minimise E - T x3(L) subject to x1(L) = x2(L) = 0.

At an equilibrium the gradient of E is G^T lambda, G = dx(L)/dtheta, with the Lagrange multiplier
lambda = n, the end force (lambda3 = T = dE/dz).  The second variation is the Hessian of the
Lagrangian H = d2E - sum_k lambda_k d2 x_k(L) (the same under both controls) restricted to the null
space of the constraint rows (three rows under displacement control, two under force control:
the two indices differ).  Its number of negative eigenvalues (the index; 0 = stable) is counted
without forming the null space, by Haynsworth's inertia formula for the bordered matrix:

    index = neg(H) - neg(G H^-1 G^T),

with neg(H) from the banded eigenvalue solver (H is block tridiagonal) and G H^-1 G^T a 3 x 3 (or
2 x 2) matrix from a banded solve, so one index costs O(N).  d2E is assembled from central second
differences of the segment energies (each segment sees two nodes).

At the straight state under displacement control (z = L) the straight rod is the only admissible
shape (inextensible): the index is 0 there by definition, and dx3(L)/dtheta vanishes.

The same discretisation carries the jump of a quasi-static path at a fold
(:func:`tendril.finite.quasistatic`): :func:`unstable_direction` (the lowest eigenpair of the
second variation on the admissible directions) and :func:`descend`, a damped Newton method on E
subject to x(L) = (0, 0, z) that accepts only energy-decreasing steps and ends at a discrete
equilibrium of index 0 (:class:`Descent`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._frozen import immutable
from .._validate import ConvergenceError, ParameterError, Status, check_int, check_real
from ..model.rod import Rod

if TYPE_CHECKING:
    from .solution import ClampedSolution

__all__ = ["Stability", "stability", "stability_of_frames", "constrained_hessian", "segment_energies",
           "end_position", "SEGMENTS_PER_TURN", "Descent", "descend", "discrete_energy", "unstable_direction"]

#: default resolution of the discretised energy
SEGMENTS_PER_TURN = 32
_EPS = 1e-4  # step of the central differences (radians)


@immutable
@dataclass(frozen=True)
class Stability:
    """The index (number of negative eigenvalues of the second variation) of a clamped equilibrium.

    ``index_displacement`` / ``index_force``: under displacement (z prescribed) and force (T
    prescribed) control; ``multiplier``: the end force from the discrete Lagrange multipliers
    (certifies the equilibrium against the solver's end force); ``gradient_residual``: |grad E -
    G^T lambda| / |grad E| of the discrete equilibrium (O(h^2) for a converged continuous
    solution); ``segments`` of the discretisation; ``straight``: the state is the straight rod (its
    displacement-control index is 0 by definition, module docstring)."""

    index_displacement: int
    index_force: int
    multiplier: NDArray
    gradient_residual: float
    segments: int
    straight: bool

    @property
    def stable_displacement(self) -> bool:
        return self.index_displacement == 0

    @property
    def stable_force(self) -> bool:
        return self.index_force == 0

    def to_dict(self) -> dict[str, Any]:
        return {"index_displacement": self.index_displacement, "index_force": self.index_force,
                "stability_multiplier": [float(v) for v in self.multiplier],
                "stability_gradient_residual": float(self.gradient_residual), "stability_segments": self.segments}


def _hat(v: NDArray) -> NDArray:
    """[v]x, shape (..., 3, 3)."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _expm(theta: NDArray) -> NDArray:
    """exp([theta]x) by Rodrigues' formula, vectorised, shape (..., 3, 3)."""
    a = np.linalg.norm(theta, axis=-1)[..., None, None]
    W = _hat(theta)
    small = a < 1e-6
    safe = np.where(small, 1.0, a)
    s1 = np.where(small, 1.0 - a**2 / 6.0, np.sin(safe) / safe)
    s2 = np.where(small, 0.5 - a**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + s1 * W + s2 * (W @ W)


def _logv(R: NDArray) -> NDArray:
    """The rotation vector of R (vee of the matrix logarithm), vectorised; angles below pi.  With
    w = vee(R - R^T) / 2 = sin(theta) n and cos(theta) = (tr R - 1) / 2, theta = atan2(|w|, cos)
    and the vector theta w / |w| (1 + theta^2 / 6 for |w| -> 0): exact to rounding for the small
    segment rotations here, 15 times faster than scipy's quaternion route, which is kept for
    angles above 2.5 rad (cos < -0.8), where |w| is small and the axis badly determined."""
    w = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
                       axis=-1)
    sin = np.linalg.norm(w, axis=-1)
    cos = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    theta = np.arctan2(sin, cos)
    tiny = sin < 1e-8
    out = np.where(tiny, 1.0 + theta**2 / 6.0, theta / np.where(tiny, 1.0, sin))[..., None] * w
    wide = cos < -0.8
    if np.any(wide):
        from scipy.spatial.transform import Rotation

        out[wide] = Rotation.from_matrix(R[wide]).as_rotvec()
    return out


def segment_energies(frames: NDArray, h: float, rod: Rod, a: NDArray | None = None, b: NDArray | None = None
                     ) -> NDArray:
    """h e(kappa_j) of each segment j, with the perturbations ``a`` (node j) and ``b`` (node j+1):
    arrays of shape (..., N, 3) broadcasting against the N segments (None: no perturbation)."""
    D0, D1 = frames[:-1], frames[1:]
    if a is not None:
        D0 = _expm(a) @ D0
    if b is not None:
        D1 = _expm(b) @ D1
    k = _logv(np.swapaxes(D0, -1, -2) @ D1) / h
    e = (k[..., 0] - rod.K) ** 2 + rod.Lambda * k[..., 1] ** 2 + rod.Gamma * (k[..., 2] - rod.tau0) ** 2
    return 0.5 * h * e


def end_position(frames: NDArray, h: float, theta: NDArray | None = None) -> NDArray:
    """x(L) = h sum_j w_j d3(s_j) (trapezoid), with the node perturbations ``theta`` (N+1, 3) if given."""
    d3 = frames[..., :, 2]
    if theta is not None:
        d3 = np.einsum("nij,nj->ni", _expm(theta), d3)
    w = np.ones(d3.shape[0])
    w[0] = w[-1] = 0.5
    return h * np.einsum("n,ni->i", w, d3)


def _local_derivatives(frames: NDArray, h: float, rod: Rod) -> tuple[NDArray, NDArray]:
    """Gradient (N, 6) and Hessian (N, 6, 6) of every segment energy in its two node rotations."""
    N = frames.shape[0] - 1
    eps = _EPS
    E = np.eye(6)
    stencils = [np.zeros(6)]
    for i in range(6):
        stencils += [eps * E[i], -eps * E[i]]
    pairs = [(i, j) for i in range(6) for j in range(i + 1, 6)]
    for i, j in pairs:
        stencils += [eps * (E[i] + E[j]), eps * (E[i] - E[j]), eps * (-E[i] + E[j]), -eps * (E[i] + E[j])]
    P = np.array(stencils)[:, None, :]  # (S, 1, 6): the same rotations for every segment
    e = segment_energies(frames, h, rod, P[..., 0:3], P[..., 3:6])  # (S, N)
    e0 = e[0]
    g = np.empty((N, 6))
    H = np.empty((N, 6, 6))
    for i in range(6):
        ep, em = e[1 + 2 * i], e[2 + 2 * i]
        g[:, i] = (ep - em) / (2 * eps)
        H[:, i, i] = (ep - 2 * e0 + em) / eps**2
    base = 13
    for n, (i, j) in enumerate(pairs):
        pp, pm, mp, mm = e[base + 4 * n: base + 4 * n + 4]
        H[:, i, j] = H[:, j, i] = (pp - pm - mp + mm) / (4 * eps**2)
    return g, H


@dataclass(frozen=True)
class _Discrete:
    """The discretised second variation: banded Lagrangian Hessian, constraint rows, multiplier."""

    H_blocks: NDArray  # (n, 3, 3) diagonal blocks of H for the n = N - 1 interior nodes
    H_off: NDArray  # (n - 1, 3, 3) blocks (k, k+1)
    G: NDArray  # (3, 3 n) constraint rows dx(L)/dtheta
    multiplier: NDArray
    gradient_residual: float
    straight: bool
    gradient: NDArray  # (3 n,) dE/dtheta of the interior nodes

    def dense(self) -> NDArray:
        n = self.H_blocks.shape[0]
        H = np.zeros((3 * n, 3 * n))
        for k in range(n):
            H[3 * k:3 * k + 3, 3 * k:3 * k + 3] = self.H_blocks[k]
            if k + 1 < n:
                H[3 * k:3 * k + 3, 3 * k + 3:3 * k + 6] = self.H_off[k]
                H[3 * k + 3:3 * k + 6, 3 * k:3 * k + 3] = self.H_off[k].T
        return H

    def banded(self) -> NDArray:
        """Upper banded storage (5 superdiagonals: ab[5 + i - j, j] = H[i, j]) for scipy.linalg."""
        n = self.H_blocks.shape[0]
        ab = np.zeros((6, 3 * n))
        k, i, j = np.meshgrid(np.arange(n), np.arange(3), np.arange(3), indexing="ij")
        up = j >= i
        rows, cols = 3 * k + i, 3 * k + j
        ab[5 + rows[up] - cols[up], cols[up]] = self.H_blocks[up]
        if n > 1:
            ko, io, jo = k[:-1], i[:-1], j[:-1]
            r, c = 3 * ko + io, 3 * (ko + 1) + jo
            ab[5 + r - c, c] = self.H_off[ko, io, jo]
        return ab


def _discretise(frames: NDArray, length: float, rod: Rod) -> _Discrete:
    N = frames.shape[0] - 1
    h = length / N
    g_loc, H_loc = _local_derivatives(frames, h, rod)
    n = N - 1
    grad = np.zeros((n, 3))
    Hd = np.zeros((n, 3, 3))
    Ho = np.zeros((max(n - 1, 0), 3, 3))
    # segment j joins node j (local 0:3) and node j+1 (local 3:6); interior node k is block k - 1
    grad[:, :] += g_loc[1:, 0:3]
    grad[:, :] += g_loc[:-1, 3:6]
    Hd += H_loc[1:, 0:3, 0:3]
    Hd += H_loc[:-1, 3:6, 3:6]
    Ho += H_loc[1:-1, 0:3, 3:6]
    d3 = frames[1:-1, :, 2]  # interior nodes
    G_blocks = -h * _hat(d3)  # d(exp([theta]) v)/dtheta = -[v]x, (n, 3, 3): rows x, cols theta
    G = G_blocks.transpose(1, 0, 2).reshape(3, 3 * n)
    gvec = grad.ravel()
    lam, *_ = np.linalg.lstsq(G.T, gvec, rcond=None)
    scale = max(float(np.linalg.norm(g_loc)), 1e-300)  # the segment gradients before they telescope
    res = float(np.linalg.norm(gvec - G.T @ lam)) / scale
    straight = bool(np.max(np.abs(frames[:, :, 2] - np.array([0.0, 0.0, 1.0]))) < 1e-9)
    if straight:  # lambda1,2 = 0 and lambda3 = T cannot be read from a vanishing gradient row
        lam = np.array([lam[0], lam[1], np.nan])
    return _Discrete(Hd, Ho, G, lam, res, straight, gvec)


def _with_multiplier(disc: _Discrete, lam: NDArray, h: float, d3: NDArray) -> tuple[NDArray, NDArray]:
    """Blocks of the Lagrangian Hessian d2E - lam . d2x(L); the second term is, per node,
    h [(lam d3^T + d3 lam^T)/2 - (lam . d3) I] (the second derivative of exp([theta]) d3 at 0)."""
    outer = 0.5 * (lam[None, :, None] * d3[:, None, :] + d3[:, :, None] * lam[None, None, :])
    dot = d3 @ lam
    C = h * (outer - dot[:, None, None] * np.eye(3))
    return disc.H_blocks - C, disc.H_off


def _lagrangian(frames: NDArray, length: float, rod: Rod, tension: float | None) -> tuple[_Discrete, NDArray, NDArray]:
    disc = _discretise(frames, length, rod)
    lam = disc.multiplier.copy()
    if tension is not None:
        lam[2] = tension
    if not np.all(np.isfinite(lam)):
        raise ParameterError("tension is needed for the stability of the straight state (its end force "
                             "cannot be read from the energy gradient); pass tension=T")
    h = length / (frames.shape[0] - 1)
    Hd, Ho = _with_multiplier(disc, lam, h, frames[1:-1, :, 2])
    return _Discrete(Hd, Ho, disc.G, lam, disc.gradient_residual, disc.straight, disc.gradient), lam, disc.G


def constrained_hessian(frames: NDArray, length: float, rod: Rod, control: str = "z", *,
                        tension: float | None = None) -> tuple[NDArray, NDArray, NDArray]:
    """The dense second variation on the admissible directions: (Z^T H Z, Z, multiplier), Z an
    orthonormal basis of the null space of the constraint rows ("z": x(L); "tension": x1, x2), of
    the 3 (N - 1) interior node rotations.  For tests and small problems (O(N^3))."""
    from scipy.linalg import null_space

    if control not in ("z", "tension"):
        raise ParameterError(f"control = {control!r} is not a stability control; choose 'z' or 'tension'")
    disc, lam, G = _lagrangian(frames, length, rod, tension)
    rows = G if control == "z" else G[:2]
    Z = null_space(rows, rcond=1e-10)
    H = disc.dense()
    return Z.T @ H @ Z, Z, lam


def _indices(disc: _Discrete, G: NDArray) -> tuple[int, int]:
    """(index under displacement control, under force control): neg(H) - neg(rows H^-1 rows^T)
    (Haynsworth) with the rows G of x(L) and G[:2] of its transverse part; H banded, its inertia
    and H^-1 G^T computed once for both (the force-control Schur complement is the leading 2 x 2
    block of the displacement-control one)."""
    from scipy.linalg import eig_banded, solve_banded

    ab = disc.banded()
    w = eig_banded(ab, lower=False, eigvals_only=True, select="v", select_range=(-np.inf, 0.0))
    neg_H = int(w.size)
    S = G @ solve_banded((5, 5), _full_band(ab), G.T)
    S = 0.5 * (S + S.T)

    def neg(M: NDArray) -> int:
        return int(np.sum(np.linalg.eigvalsh(M) < 0.0))

    return neg_H - neg(S), neg_H - neg(S[:2, :2])


def _full_band(ab: NDArray) -> NDArray:
    """General (5, 5) banded storage for scipy.linalg.solve_banded from the upper storage ``ab``."""
    n3 = ab.shape[1]
    full = np.zeros((11, n3))
    for d in range(6):
        full[5 - d, d:] = ab[5 - d, d:]
        if d:
            full[5 + d, :n3 - d] = ab[5 - d, d:]
    return full


def stability_of_frames(frames: NDArray, length: float, rod: Rod, *, tension: float | None = None) -> Stability:
    """The :class:`Stability` of the equilibrium whose frames at the N + 1 equally spaced nodes of
    [0, ``length``] are ``frames`` (shape (N + 1, 3, 3), directors as columns).  ``tension`` (the
    solver's end force n3) replaces the multiplier lambda3 when given (needed at the straight state)."""
    frames = np.asarray(frames, dtype=float)
    if frames.ndim != 3 or frames.shape[1:] != (3, 3) or frames.shape[0] < 4:
        raise ParameterError(f"frames has shape {frames.shape}; valid: (N + 1, 3, 3) with N >= 3")
    disc, lam, G = _lagrangian(frames, length, rod, tension)
    idx_z, idx_T = _indices(disc, G)
    if disc.straight:
        idx_z = 0
    return Stability(idx_z, idx_T, lam, disc.gradient_residual, frames.shape[0] - 1, disc.straight)


def default_segments(solution: ClampedSolution) -> int:
    return max(64, 2 * math.ceil(SEGMENTS_PER_TURN * solution.problem.turns / 2))


def stability(solution: ClampedSolution, *, segments: int | None = None) -> Stability:
    """The :class:`Stability` of a :class:`~tendril.finite.ClampedSolution` (module docstring), on
    ``segments`` equal segments (default: 32 per natural turn, at least 64)."""
    N = default_segments(solution) if segments is None else check_int("segments", segments, lo=4, hi=100_000)
    s = np.linspace(0.0, solution.problem.L, N + 1)
    return stability_of_frames(solution.frame(s), solution.problem.L, solution.rod, tension=solution.tension)


# -- descent of the discretised energy (the jump at a fold, issue 9 item 4) -------------------------
@immutable
@dataclass(frozen=True)
class Descent:
    """The end of :func:`descend`: a stable equilibrium of the discretised energy under
    displacement control.  ``frames`` at the nodes (N + 1, 3, 3), ``multiplier`` (the end force n
    from the Lagrange multipliers, dE/dx(L)), ``energies`` (the start and every accepted step:
    strictly decreasing), ``gradient_residual`` (|grad E - G^T lambda| / scale at the end, as
    :attr:`Stability.gradient_residual`), ``index`` (0: stable), ``iterations`` (Newton steps
    tried) and ``escapes`` (times a saddle was left along its unstable eigenvector)."""

    frames: NDArray
    multiplier: NDArray
    energies: tuple[float, ...]
    gradient_residual: float
    index: int
    iterations: int
    escapes: int

    @property
    def energy(self) -> float:
        return self.energies[-1]


def discrete_energy(frames: NDArray, length: float, rod: Rod) -> float:
    """E = sum_j h e(kappa_j), the discretised energy (module docstring) of the node frames."""
    h = length / (frames.shape[0] - 1)
    return float(np.sum(segment_energies(frames, h, rod)))


def _rotated(frames: NDArray, theta: NDArray) -> NDArray:
    """exp([theta_j]) D_j at the interior nodes (``theta`` of shape (N - 1, 3) or flat)."""
    out = frames.copy()
    out[1:-1] = _expm(np.asarray(theta).reshape(-1, 3)) @ frames[1:-1]
    return out


def _constraint_rows(frames: NDArray, h: float) -> NDArray:
    """G = dx(L)/dtheta (3, 3 (N - 1)): -h [d3_j]x for each interior node."""
    return (-h * _hat(frames[1:-1, :, 2])).transpose(1, 0, 2).reshape(3, -1)


def _restore(frames: NDArray, h: float, target: NDArray, *, max_iter: int = 30) -> NDArray:
    """The frames moved back onto x(L) = ``target`` by minimum-norm Gauss-Newton steps in the node
    rotations (quadratic convergence; the clamps fix the end nodes)."""
    tol = 1e-13 * max(1.0, float(np.max(np.abs(target))))
    for _ in range(max_iter):
        c = end_position(frames, h) - target
        if float(np.max(np.abs(c))) <= tol:
            return frames
        G = _constraint_rows(frames, h)
        frames = _rotated(frames, -G.T @ np.linalg.solve(G @ G.T, c))
    raise ConvergenceError(f"descent: the end position could not be restored to {target} (residual "
                           f"{float(np.max(np.abs(c))):.3g}); the perturbation is too large", Status.DIVERGED)


def _newton_direction(frames: NDArray, length: float, rod: Rod, mu: float
                      ) -> tuple[NDArray, int, NDArray, float]:
    """The step of the shifted Newton model at a state on the constraint: minimise
    g.d + d.(H + mu I).d / 2 subject to G d = 0 (H the Lagrangian Hessian), by the bordered
    banded solve; with the index of H + mu I on the null space of G (Haynsworth, as :func:`_index`),
    the multiplier and the gradient residual."""
    from scipy.linalg import eig_banded, solve_banded

    disc, lam, G = _lagrangian(frames, length, rod, None)
    ab = disc.banded()
    ab[5] += mu
    neg_A = int(eig_banded(ab, lower=False, eigvals_only=True, select="v", select_range=(-np.inf, 0.0)).size)
    Y = solve_banded((5, 5), _full_band(ab), np.column_stack([disc.gradient, G.T]))
    y, X = Y[:, 0], Y[:, 1:]
    S = G @ X
    index = neg_A - int(np.sum(np.linalg.eigvalsh(0.5 * (S + S.T)) < 0.0))
    d = -y + X @ np.linalg.solve(S, G @ y)
    return d, index, lam, disc.gradient_residual


def unstable_direction(frames: NDArray, length: float, rod: Rod) -> tuple[float, NDArray]:
    """(lowest eigenvalue, its eigenvector as node rotations (N - 1, 3)) of the second variation
    under displacement control (:func:`constrained_hessian`): the direction along which an
    unstable equilibrium loses energy fastest."""
    Hc, Z, _ = constrained_hessian(frames, length, rod, "z")
    w, V = np.linalg.eigh(Hc)
    return float(w[0]), (Z @ V[:, 0]).reshape(-1, 3)


def _kick(frames: NDArray, length: float, rod: Rod, direction: NDArray, amplitude: float,
          target: NDArray) -> NDArray:
    """The frames rotated by +- ``amplitude`` direction / max |direction| and restored to the
    constraint: the side of lower energy."""
    h = length / (frames.shape[0] - 1)
    v = np.asarray(direction, dtype=float).reshape(-1, 3)
    v = v / max(float(np.max(np.linalg.norm(v, axis=1))), 1e-300)
    sides = [_restore(_rotated(frames, sg * amplitude * v), h, target) for sg in (1.0, -1.0)]
    return min(sides, key=lambda f: discrete_energy(f, length, rod))


def descend(frames: NDArray, length: float, rod: Rod, *, z: float | None = None, direction: NDArray | None = None,
            amplitude: float = 0.1, tol: float = 1e-7, max_iter: int = 300, max_step: float = 0.3) -> Descent:
    """Descend the discretised energy E (module docstring) from the node ``frames`` under
    displacement control, x(L) = (0, 0, ``z``) (default: the end position of ``frames``), to a
    stable equilibrium: a damped Newton method that only accepts energy-decreasing steps.

    The state is first rotated along ``direction`` (node rotations (N - 1, 3), e.g. the unstable
    eigenvector of :func:`unstable_direction` just past a fold) by ``amplitude`` radians at its
    largest, on the side of lower energy, and moved onto the constraint (:func:`_restore`).  Each
    step minimises the quadratic model with the Lagrangian Hessian shifted by mu I on the
    admissible directions (mu raised until the shifted second variation has index 0, so the step
    descends), its largest node rotation limited to ``max_step``; a step is taken only if E
    decreases, else mu grows.  Where the gradient residual is below ``tol`` at a saddle (index > 0)
    the state is kicked along its unstable eigenvector and the descent goes on.  Raises
    :class:`ConvergenceError` after ``max_iter`` steps."""
    frames = np.array(frames, dtype=float)
    if frames.ndim != 3 or frames.shape[1:] != (3, 3) or frames.shape[0] < 4:
        raise ParameterError(f"frames has shape {frames.shape}; valid: (N + 1, 3, 3) with N >= 3")
    h = length / (frames.shape[0] - 1)
    end = end_position(frames, h)
    target = np.array([0.0, 0.0, end[2] if z is None else check_real("z", z, lo=0.0, hi=length, hi_closed=True)])
    if direction is not None:
        frames = _kick(frames, length, rod, direction, amplitude, target)
    else:
        frames = _restore(frames, h, target)
    energies = [discrete_energy(frames, length, rod)]
    mu, escapes = 0.0, 0
    mu_floor = 1e-6 * float(np.max(np.abs(_lagrangian(frames, length, rod, None)[0].H_blocks)))
    for it in range(1, max_iter + 1):
        d, index, lam, res = _newton_direction(frames, length, rod, mu)
        if index > 0 and mu == 0.0 and res <= tol:  # an equilibrium, a saddle: leave it downhill
            frames = _kick(frames, length, rod, unstable_direction(frames, length, rod)[1], amplitude, target)
            energies.append(discrete_energy(frames, length, rod))
            escapes += 1
            continue
        if index > 0:  # the model is not convex on the admissible directions: shift it
            mu = max(2.0 * mu, mu_floor)
            continue
        if res <= tol and mu == 0.0:
            return Descent(frames, lam, tuple(energies), res, 0, it, escapes)
        big = float(np.max(np.linalg.norm(d.reshape(-1, 3), axis=1)))
        trial = _restore(_rotated(frames, d * min(1.0, max_step / max(big, 1e-300))), h, target)
        E = discrete_energy(trial, length, rod)
        if E < energies[-1]:
            frames = trial
            energies.append(E)
            mu = 0.0 if mu <= mu_floor else mu / 4.0
        else:
            mu = max(4.0 * mu, mu_floor)
    raise ConvergenceError(f"descent: no stable equilibrium within {max_iter} steps (gradient residual {res:.3g}, "
                           f"energy {energies[-1]:.10g}); raise max_iter", Status.MAX_ITERATIONS)

