"""The discretised clamped rod as a continuation problem F(u, p) = 0 (issue 9; docs/architecture.md,
"Adding a problem: the finite clamped rod").

Interface (for :mod:`tendril.continuation` and for the branch code of this package)::

    eq = ClampedEquations(problem, "z", tension=..., rotation=0.0)   # or "tension" / "rotation"
    u = eq.straight(T)                 # the straight state x = s e3, q = 1, F = T e3, kappa = 0
    r = eq.residual(u, p)              # (n,), n = 13 (M + 1)
    Fu, Fp = eq.jacobian(u, p)         # dense (n, n) and (n,), analytic
    Fu, Fp = eq.sparse_jacobian(u, p)  # the same with Fu a scipy.sparse CSC matrix
    Fu, Fp = eq.block_jacobian(u, p)   # the same with Fu a BlockJacobian (its blocks; banded palc)
    eq.problem_for_continuation()      # a tendril.continuation.ContinuationProblem (parameter "z",
                                       # "tension" or "rotation"; monitor: z, tension, rotation,
                                       # torque, max_curvature)
    sol = eq.unpack(u, p)              # a ClampedSolution on the mesh eq.s
    eq.mesh_values(u)                  # the state on every mesh point (N + 1, 13)
    eq.pack(Y)                         # u from mesh values (N + 1, 13) (or any callable s -> X)

The state X = (x, q, F, kappa) (:mod:`tendril.model.clamped`) is discretised by Gauss collocation
(4 stages, order 8) on the mesh ``s`` of [0, L]; the unknowns u are the states at M + 1 shooting
nodes ``s[first]`` (every few mesh points, segments short enough that their growth stays small),
and the mesh steps between nodes are integrated by the Gauss steps (the same discrete solution as
one collocation system on the mesh, :class:`tendril.numerics.collocation.GaussShooting`).  The
equations: the 7 conditions at s = 0, the shooting defects Phi_k(u_k) - u_{k+1} (13 each) and the 6
conditions at s = L of :class:`tendril.numerics.bc.ClampedEnds` with the controlled parameter p:

* ``"z"``: p = z = x3(L), frame at L rotated by 2 pi ``rotation``; the straight state is a solution
  at z = L for every T (a line of solutions: F_u is singular there, with null vector dT);
* ``"tension"``: p = T = n3(L), the axial force; the straight state is the regular branch
  p -> straight(p), losing stability at the critical tensions (:func:`~tendril.finite.critical_tensions`);
* ``"rotation"``: p = n, the end rotation in turns, at fixed ``z``; the axial end moment is the
  monitored ``torque``.

F_u is block bidiagonal, and the continuation factors its bordered matrices [[F_u, F_p], [w^T]]
banded (:class:`BlockJacobian`): the dense row w . (x, p) = r is carried along the nodes by running
sums sigma_0 = w_0 . x_0, sigma_k = sigma_{k-1} + w_k . x_k and the last equation sigma_M + w_p p = r,
one more unknown and equation per node.  Ordered node by node, (x_k, sigma_k) with the rows of the
left clamp, sigma_0, then per segment the 13 defects and sigma_{k+1}, then the right clamp (with p
last) and the border row, that system is banded (20 sub-, 12 super-diagonals) and is factored by
LAPACK gbtrf with partial pivoting (:func:`tendril.continuation.newton.factor_banded`): O(n) work in
place of the O(n^3) of the dense LU, with pivoting across the segments (no condensation
x_{k+1} = G_k x_k, which would grow like the product of the G_k).  The sums are a unit lower
bidiagonal block, so its elimination leaves J exactly and det(augmented) = det J times the parities
of the two orderings (:class:`_BandLayout`).

Solutions are independent of the control: the same u is a solution of the "z" equations at
p = x3(L) and of the "tension" equations at p = n3(L) (switch with :meth:`ClampedEquations.value_of`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError, ParameterError, check_choice, check_real
from ..model import clamped as cm
from ..numerics.bc import CLAMP_CONTROLS, ClampedEnds
from ..numerics.collocation import ClampedSystem, GaussShooting
from .problem import ClampedRod

if TYPE_CHECKING:
    from ..continuation import ContinuationProblem
    from .solution import ClampedSolution

__all__ = ["ClampedEquations", "BlockJacobian", "default_mesh", "shooting_nodes", "MESH_STEP", "SEGMENT_GROWTH",
           "SPARSE_SIZE"]

#: mesh step in units of 1/rate, rate = max(K, |tau0|, the largest rate of the straight state)
MESH_STEP = 0.3
#: a shooting segment spans about this many units of 1/rate (growth ~ e^4 per segment)
SEGMENT_GROWTH = 4.0
#: with ``problem_for_continuation(banded=False)``: from this many unknowns on the continuation
#: factors the sparse F_u (measured, K = 1, Gamma = 0.75: a bordered factorisation costs 1.7 ms dense
#: and 8.6 ms sparse for 10 turns, 247 unknowns; 37 and 23 ms for 25 turns, 585; 132 and 77 ms for
#: 50 turns, 1144; December 2026, one BLAS thread, medians: dense 1.2, 8.4, 40 ms, sparse 2.0, 5.1,
#: 14 ms, and the banded factorisation of the default, with its condition estimate, 0.27, 0.50, 0.81 ms)
SPARSE_SIZE = 500


def straight_rate(problem: ClampedRod, tension: float | None = None) -> float:
    """The largest |eigenvalue| of the linearisation about the straight state at ``tension``
    (default K^2/Gamma), with K and |tau0|: the fastest rate of the problem."""
    from .linear import straight_matrix

    rod = problem.rod
    T = rod.K**2 / rod.Gamma if tension is None else tension
    lam = np.linalg.eigvals(straight_matrix(rod, T))
    return float(max(rod.K, abs(rod.tau0), np.max(np.abs(lam))))


def default_mesh(problem: ClampedRod, *, step: float | None = None, tension: float | None = None,
                 intervals: int | None = None) -> tuple[NDArray, NDArray]:
    """A uniform mesh of [0, L] and its shooting nodes (indices, first 0, last N).

    ``intervals`` (even) fixes the number of mesh intervals; else the step is ``step`` or
    MESH_STEP / rate (:func:`straight_rate`).  The number of intervals is even, so that every other
    point is a mesh of its own (the error estimate)."""
    L = problem.L
    rate = straight_rate(problem, tension)
    if intervals is None:
        h = MESH_STEP / rate if step is None else check_real("step", step, lo=0.0)
        N = 2 * max(4, math.ceil(L / h / 2))
    else:
        N = int(intervals)
        if N < 2 or N % 2:
            raise ParameterError(f"intervals = {intervals!r} must be an even integer >= 2")
    s = np.linspace(0.0, L, N + 1)
    return s, shooting_nodes(problem, s)


def shooting_nodes(problem: ClampedRod, s: NDArray) -> NDArray:
    """Indices of the shooting nodes on the mesh ``s``: a node where the arclength since the last
    one reaches SEGMENT_GROWTH / rate (:func:`straight_rate`), and the last point."""
    seg = SEGMENT_GROWTH / straight_rate(problem)
    first = [0]
    for i in range(1, s.size - 1):
        if s[i] - s[first[-1]] >= seg * (1 - 1e-12):
            first.append(i)
    first.append(s.size - 1)
    return np.asarray(first, dtype=np.int64)


class ClampedEquations:
    """F(u, p) = 0 for the clamped rod ``problem`` with the control ``control`` (module docstring).

    ``z``, ``tension`` and ``rotation`` are the values of the quantities that are not the parameter
    (``z`` for "rotation", ``rotation`` for "z" and "tension"); ``s`` and ``first`` the mesh and the
    shooting nodes (default :func:`default_mesh`; with ``s`` given, :func:`shooting_nodes`)."""

    def __init__(self, problem: ClampedRod, control: str, *, z: float | None = None, rotation: float = 0.0,
                 s: NDArray | None = None, first: NDArray | None = None) -> None:
        if not isinstance(problem, ClampedRod):
            raise ParameterError(f"problem = {problem!r} is not a ClampedRod")
        self.problem = problem
        self.control = check_choice("control", control, CLAMP_CONTROLS)
        self.rotation = check_real("rotation", rotation)
        zz = problem.L if z is None else check_real("z", z, lo=0.0, hi=problem.L, hi_closed=True,
                                                    why=" (0 < z <= L)")
        self.z = zz
        if s is None:
            s, first = default_mesh(problem)
        self.s = np.asarray(s, dtype=float)
        if self.s.ndim != 1 or self.s.size < 2 or self.s[0] != 0.0 or not math.isclose(self.s[-1], problem.L) \
                or np.any(np.diff(self.s) <= 0):
            raise ParameterError(f"s must be an increasing mesh of [0, L = {problem.L:.12g}]")
        self.first = np.asarray(first if first is not None else shooting_nodes(problem, self.s), dtype=np.int64)
        if self.first[0] != 0 or self.first[-1] != self.s.size - 1:
            raise ParameterError("first must start at mesh point 0 and end at the last mesh point")
        self.system = ClampedSystem(problem.rod)
        self._shooter = GaussShooting(self.system, self.s, self.first)
        self.size = 13 * self.first.size
        self._bc_cache: tuple[float, ClampedEnds] | None = None
        self._last: tuple[bytes, bool, tuple[NDArray, NDArray, NDArray]] | None = None
        self._pat: tuple[NDArray, NDArray] | None = None

    # -- the equations ---------------------------------------------------------------------------
    def bc(self, p: float) -> ClampedEnds:
        """The clamps with the parameter at ``p``."""
        if self._bc_cache is None or self._bc_cache[0] != p:
            kw = {"z": self.z, "rotation": self.rotation, "tension": 0.0}
            kw[self.control] = float(p)
            self._bc_cache = (float(p), ClampedEnds(self.control, **kw))
        return self._bc_cache[1]

    def _shoot(self, u: NDArray, derivatives: bool = True) -> tuple[NDArray, NDArray, NDArray]:
        """(mesh values, segment ends, segment derivatives) at u, from the last shoot when it was at
        the same u (and had the derivatives, if they are asked for); without ``derivatives`` the
        shoot without the linearisation of the stages (derivatives NaN).  The corrector asks for the
        residual first and for the Jacobian at the same u after it: that second shoot starts from
        converged stages and only linearises them, and at the last iterate (whose tangent comes from
        the corrector's factored matrix, :mod:`tendril.continuation.palc`) it is not needed."""
        key = np.asarray(u, dtype=float).tobytes()
        if self._last is None or self._last[0] != key or (derivatives and not self._last[1]):
            try:
                out = self._shooter.shoot(np.asarray(u, dtype=float), derivatives=derivatives)
            except ConvergenceError:  # a stage solve failed: NaN, which the corrector takes as divergence
                n, N, M = 13, self.s.size - 1, self.first.size - 1
                out = (np.full((N + 1, n), np.nan), np.full((M, n), np.nan), np.full((M, n, n), np.nan))
            self._last = (key, derivatives, out)
        return self._last[2]

    def residual(self, u: NDArray, p: float) -> NDArray:
        """F(u, p): left conditions (7), shooting defects (13 M), right conditions (6); NaN where the
        Gauss stage equations of a segment cannot be solved from u (a step too far)."""
        nodes = np.asarray(u, dtype=float).reshape(-1, 13)
        _, ends, _ = self._shoot(u, derivatives=False)
        bc = self.bc(p)
        return np.concatenate([bc.left(nodes[0])[0], (ends - nodes[1:]).ravel(), bc.right(nodes[-1])[0]])

    def jacobian(self, u: NDArray, p: float) -> tuple[NDArray, NDArray]:
        """(F_u, F_p), dense, from the Gauss step derivatives (exact derivatives of the discrete
        equations)."""
        Fu, Fp = self.block_jacobian(u, p)
        return Fu.toarray(), Fp

    def sparse_jacobian(self, u: NDArray, p: float) -> tuple[Any, NDArray]:
        """:meth:`jacobian` with F_u as a ``scipy.sparse`` CSC matrix (block bidiagonal: the
        continuation then solves its bordered systems by sparse LU)."""
        from scipy.sparse import csc_matrix

        nodes = np.asarray(u, dtype=float).reshape(-1, 13)
        _, _, Gs = self._shoot(u)
        bc = self.bc(p)
        n, M = self.size, self.first.size - 1
        rows, cols = self._pattern()
        data = np.concatenate([bc.left(nodes[0])[1].ravel(), Gs.ravel(), -np.ones(13 * M),
                               bc.right(nodes[-1])[1].ravel()])
        Fp = np.zeros(n)
        Fp[n - 6:] = bc.right_dp(nodes[-1])
        return csc_matrix((data, (rows, cols)), shape=(n, n)), Fp

    def block_jacobian(self, u: NDArray, p: float) -> tuple[BlockJacobian, NDArray]:
        """:meth:`jacobian` with F_u as its blocks (:class:`BlockJacobian`: palc factors its
        bordered matrices banded)."""
        nodes = np.asarray(u, dtype=float).reshape(-1, 13)
        _, _, Gs = self._shoot(u)
        bc = self.bc(p)
        Fp = np.zeros(self.size)
        Fp[self.size - 6:] = bc.right_dp(nodes[-1])
        return BlockJacobian(bc.left(nodes[0])[1], Gs, bc.right(nodes[-1])[1]), Fp

    def _pattern(self) -> tuple[NDArray, NDArray]:
        """Row and column indices of the entries of F_u in the order of :meth:`sparse_jacobian`."""
        if self._pat is None:
            n, M = self.size, self.first.size - 1
            b = np.arange(13)
            r_l, c_l = np.meshgrid(np.arange(7), b, indexing="ij")
            k = np.arange(M)[:, None, None]
            r_g = 7 + 13 * k + b[None, :, None] + 0 * b[None, None, :]
            c_g = 13 * k + b[None, None, :] + 0 * b[None, :, None]
            r_i = (7 + 13 * np.arange(M)[:, None] + b[None, :]).ravel()
            c_i = (13 * np.arange(M)[:, None] + 13 + b[None, :]).ravel()
            r_r, c_r = np.meshgrid(np.arange(n - 6, n), np.arange(n - 13, n), indexing="ij")
            self._pat = (np.concatenate([r_l.ravel(), r_g.ravel(), r_i, r_r.ravel()]),
                         np.concatenate([c_l.ravel(), c_g.ravel(), c_i, c_r.ravel()]))
        return self._pat

    # -- states ----------------------------------------------------------------------------------
    def straight(self, tension: float) -> NDArray:
        """u of the straight state under axial force ``tension`` (a solution of the "tension"
        equations at p = T, of the "z" equations at z = L, of the "rotation" ones at n = 0, z = L)."""
        return cm.straight_state(self.s[self.first], check_real("tension", tension)).ravel()

    def pack(self, X: NDArray | Callable[[NDArray], NDArray]) -> NDArray:
        """u from the mesh values X (N + 1, 13), or from a function s -> X(s) (shape (len(s), 13))."""
        if callable(X):
            vals = np.asarray(X(self.s[self.first]), dtype=float)
            return vals.reshape(self.first.size, 13).ravel()
        X = np.asarray(X, dtype=float)
        if X.shape != (self.s.size, 13):
            raise ParameterError(f"mesh values must have shape ({self.s.size}, 13), got {X.shape}")
        return X[self.first].ravel()

    def mesh_values(self, u: NDArray) -> NDArray:
        """The state at every mesh point (N + 1, 13), integrated from the nodes."""
        return self._shoot(u, derivatives=False)[0].copy()

    def value_of(self, u: NDArray, control: str) -> float:
        """The value of ``control`` ("z": x3(L), "tension": n3(L), "rotation": the parameter given)
        at the state u."""
        end = np.asarray(u, dtype=float).reshape(-1, 13)[-1]
        if control == "z":
            return float(end[2])
        if control == "tension":
            return float(cm.spatial_force(end)[2])
        return self.rotation

    def monitor(self, u: NDArray, p: float) -> Mapping[str, float]:
        """The quantities recorded along a branch: z, tension (n3(L)), rotation, torque (m3(L),
        the axial moment of the clamp at L), max_curvature (on the shooting nodes: the solution's
        ``max_curvature`` is the accurate one), less the parameter (the
        branch table has it as its own column)."""
        nodes = np.asarray(u, dtype=float).reshape(-1, 13)
        end = nodes[-1]
        rot = float(p) if self.control == "rotation" else self.rotation
        out = {"z": float(end[2]), "tension": float(cm.spatial_force(end)[2]), "rotation": rot,
               "torque": float(cm.spatial_moment(end, self.problem.rod)[2]),
               "max_curvature": float(np.max(np.hypot(nodes[:, 10], nodes[:, 11])))}
        del out[self.control]  # the parameter is a column of its own
        return out

    def unpack(self, u: NDArray, p: float, **kw: Any) -> ClampedSolution:
        """The :class:`~tendril.finite.ClampedSolution` of u (keywords go to
        :func:`tendril.finite.solution.make_solution`)."""
        from .solution import make_solution

        rot = float(p) if self.control == "rotation" else self.rotation
        return make_solution(self.problem, self.s, self.mesh_values(u), rotation=rot, **kw)

    def problem_for_continuation(self, *, banded: bool = True) -> ContinuationProblem:
        """This problem as a :class:`tendril.continuation.ContinuationProblem` (members:
        :meth:`unpack`), with F_u as its blocks (:meth:`block_jacobian`: banded LU of the bordered
        matrices, module docstring), or with ``banded`` False the sparse F_u
        (:meth:`sparse_jacobian`, SuperLU in the corrector) from :data:`SPARSE_SIZE` unknowns on
        and the dense one below."""
        from ..continuation import ContinuationProblem

        jac: Callable[[NDArray, float], tuple[Any, NDArray]]
        if banded:
            jac = self.block_jacobian
        else:
            jac = self.sparse_jacobian if self.size >= SPARSE_SIZE else self.jacobian
        return ContinuationProblem(self.residual, jac, monitor=self.monitor, parameter=self.control,
                                   member=self.unpack)


class _BandLayout:
    """Where the entries of the augmented bordered system (module docstring) of M segments lie in
    LAPACK band storage, and how its rows and columns map to those of J = [[F_u, F_p], [w^T]].

    Unknowns, node by node: x_k (13) at columns 14 k .. 14 k + 12, sigma_k at 14 k + 13, p at
    14 (M + 1).  Rows: the left clamp 0..6, sigma_k's row 7 + 14 k, segment k's defects
    8 + 14 k .. 8 + 14 k + 12, the right clamp 8 + 14 M .. 13 + 14 M, the border row 14 (M + 1)."""

    def __init__(self, M: int, m: int = 13, a: int = 7) -> None:
        self.M, self.m, self.a = M, m, a
        b, s, n = m - a, m + 1, m * (M + 1)
        self.N = N = s * (M + 1) + 1
        k, r, c = np.arange(M), np.arange(m), np.arange(m)
        kk = np.arange(M + 1)
        defect = a + 1 + s * k[:, None] + r[None, :]  # (M, m) rows of the defects
        right = a + 1 + s * M + np.arange(b)
        aux = a + s * kk  # sigma_k's rows
        groups = [  # (rows, cols) in the order of the data of :meth:`values`
            np.meshgrid(np.arange(a), c, indexing="ij"),
            (np.broadcast_to(defect[:, :, None], (M, m, m)), np.broadcast_to((s * k[:, None, None] + c), (M, m, m))),
            (defect, s * (k[:, None] + 1) + r[None, :]),
            np.meshgrid(right, s * M + c, indexing="ij"),
            (right, np.full(b, N - 1)),
            (aux, s * kk + m),
            (aux[1:], s * kk[1:] - 1),
            (np.broadcast_to(aux[:, None], (M + 1, m)), s * kk[:, None] + c[None, :]),
            (np.array([N - 1]), np.array([s * M + m])),
            (np.array([N - 1]), np.array([N - 1])),
        ]
        rows = np.concatenate([np.ravel(g[0]) for g in groups])
        cols = np.concatenate([np.ravel(g[1]) for g in groups])
        self.band = (int(np.max(rows - cols)), int(np.max(cols - rows)))
        kl, ku = self.band
        self.flat = (kl + ku + rows - cols) * N + cols
        self.shape = (2 * kl + ku + 1, N)
        jrows = np.concatenate([np.arange(a), defect.ravel(), right, [N - 1]])
        jcols = np.concatenate([(s * kk[:, None] + c[None, :]).ravel(), [N - 1]])
        self.maps = (jrows, jcols)
        from ..continuation.newton import permutation_sign

        # det A = det(P_r) det(P_c) det [[D J-part, .], [., sums]], and the sums' block has det 1
        self.order_sign = permutation_sign(np.concatenate([jrows, aux])) * \
            permutation_sign(np.concatenate([jcols, s * kk + m]))
        assert jrows.size == n + 1 == jcols.size


_LAYOUTS: dict[int, _BandLayout] = {}


def _layout(M: int) -> _BandLayout:
    if M not in _LAYOUTS:
        _LAYOUTS[M] = _BandLayout(M)
    return _LAYOUTS[M]


class BlockJacobian:
    """F_u of :class:`ClampedEquations` by its blocks: the ``left`` clamp rows (7 x 13) on node 0,
    per segment k the rows [G_k, -I] on nodes k, k + 1 (``G``: (M, 13, 13)), the ``right`` clamp
    rows (6 x 13) on the last node.  ``toarray()`` (and ``numpy.asarray``) is the dense matrix of
    :meth:`ClampedEquations.jacobian`; ``bordered(Fp, row)`` the bordered matrix of the
    continuation, factored banded (module docstring)."""

    def __init__(self, left: NDArray, G: NDArray, right: NDArray) -> None:
        self.left, self.G, self.right = left, G, right
        n = 13 * (G.shape[0] + 1)
        self.shape = (n, n)

    def toarray(self) -> NDArray:
        n, M = self.shape[0], self.G.shape[0]
        J = np.zeros((n, n))
        J[:7, :13] = self.left
        for k in range(M):
            r = 7 + 13 * k
            J[r:r + 13, 13 * k:13 * k + 13] = self.G[k]
            J[r:r + 13, 13 * k + 13:13 * k + 26] -= np.eye(13)
        J[n - 6:, n - 13:] = self.right
        return J

    def __array__(self, dtype: Any = None, copy: Any = None) -> NDArray:
        return self.toarray() if dtype is None else self.toarray().astype(dtype)

    def factor_structured(self, equilibrate: bool) -> Any:
        """F_u alone (natural continuation): the dense LU."""
        from ..continuation.newton import factor

        return factor(self.toarray(), equilibrate=equilibrate)

    def bordered(self, Fp: NDArray, row: NDArray) -> _Bordered:
        return _Bordered(self, np.asarray(Fp, dtype=float), np.asarray(row, dtype=float))


class _Bordered:
    """[[F_u, F_p], [row]] for a :class:`BlockJacobian` F_u: ``toarray()``, and
    ``factor_structured`` by the banded LU of the augmented system (module docstring); the dense LU
    where F_p is not confined to the right clamp's rows."""

    def __init__(self, Fu: BlockJacobian, Fp: NDArray, row: NDArray) -> None:
        self.Fu, self.Fp, self.row = Fu, Fp, row
        self.shape = (Fp.size + 1, Fp.size + 1)

    def toarray(self) -> NDArray:
        from ..continuation.newton import bordered

        return np.asarray(bordered(self.Fu.toarray(), self.Fp, self.row))

    def factor_structured(self, equilibrate: bool) -> Any:
        from ..continuation.newton import factor, factor_banded

        n, Fu = self.Fp.size, self.Fu
        if np.any(self.Fp[:n - 6]):
            return factor(self.toarray(), equilibrate=equilibrate)
        lay = _layout(Fu.G.shape[0])
        scale = self.row_scale() if equilibrate else np.ones(n + 1)
        if scale is None:
            return None
        ab, norm1 = self.band_storage(lay, scale)
        return factor_banded(ab, lay.band, lay.maps, lay.order_sign, norm1, scale)

    def row_scale(self) -> NDArray | None:
        """1 / max |row| of each row of J (its row equilibration, as the dense corrector's), or None
        for a zero row."""
        Fu, FpR = self.Fu, self.Fp[-6:]
        top = np.concatenate([np.max(np.abs(Fu.left), axis=1), np.maximum(np.max(np.abs(Fu.G), axis=2), 1.0).ravel(),
                              np.maximum(np.max(np.abs(Fu.right), axis=1), np.abs(FpR)), [np.max(np.abs(self.row))]])
        if not np.all(top > 0.0):  # a zero row (or NaN: then the factorisation says not finite)
            return None if np.any(top == 0.0) else np.full(top.size, np.nan)
        return np.asarray(1.0 / top)

    def band_storage(self, lay: _BandLayout, scale: NDArray) -> tuple[NDArray, float]:
        """The augmented matrix of D J in band storage, and ||D J||_1."""
        Fu, M, n = self.Fu, self.Fu.G.shape[0], self.Fp.size
        dl, dd, dr, d = scale[:7], scale[7:n - 6].reshape(M, 13), scale[n - 6:n], scale[n]
        left, G, right = Fu.left * dl[:, None], Fu.G * dd[:, :, None], Fu.right * dr[:, None]
        FpR, w = self.Fp[-6:] * dr, d * self.row
        data = np.concatenate([left.ravel(), G.ravel(), -dd.ravel(), right.ravel(), FpR, np.ones(M + 1),
                               -np.ones(M), -w[:n], [1.0, w[n]]])
        ab = np.zeros(lay.shape)
        ab.reshape(-1)[lay.flat] = data  # a view: ab is contiguous
        cs = np.abs(w[:n]).reshape(M + 1, 13)
        cs[0] += np.abs(left).sum(axis=0)
        cs[:M] += np.abs(G).sum(axis=1)
        cs[1:] += dd
        cs[M] += np.abs(right).sum(axis=0)
        return ab, float(max(np.max(cs), np.abs(FpR).sum() + abs(w[n])))
