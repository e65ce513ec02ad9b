"""Independent reference solver for the rod clamped at both ends (issue 9): ``scipy.integrate.solve_bvp``.

This is the test oracle for :mod:`tendril.finite` and the baseline of ``benchmarks/finite.py``.  It
shares nothing with the package but the model: it is written in the lab frame with the directors
as unknowns (not quaternions) and the internal force as three unknown constants (no body loads, so
the force is constant along the rod).

Model (Kirchhoff, inextensible, unshearable; stiffnesses EI1 = 1, EI2 = Lambda, muJ = Gamma,
intrinsic curvature (K, 0, tau0), paper eq. (19)):

    x' = d3,    d_i' = u x d_i,    u = sum_i kappa_i d_i,    kappa_i = (m . d_i)/B_i + kappa0_i,
    n' = 0,     m' = n x d3,

with B = (1, Lambda, Gamma).  State y = (x, d1, d2, d3, m), 15 components; parameters p = n (three)
under displacement control, (n1, n2) with n3 = T under force control.

Ends: x(0) = 0, (d1, d2, d3)(0) = identity (12 conditions); at s = L: x(L) = (0, 0, z) (or x1 = x2 = 0
under force control) and the frame equal to the identity turned by 2 pi n about e3 (three
conditions: the skew part of Dt^T D(L)).  The tension is n3 (the force the clamp at s = L exerts,
positive when it pulls).

Linear problem about the straight rod (derived here by hand, independent of the package): with a
small rotation phi of the frame, phi1 = 0 and phi3' = -(K/Gamma) phi2, and phi2 solves

    phi2'' + omega^2 phi2 = C,   phi2(0) = phi2(L) = 0,   int phi2 = 0,   omega^2 = (K^2/Gamma - T)/Lambda,

the clamped-column problem: omega L = 2 pi j (C = 0, centerline symmetric about s = L/2) or
tan(omega L/2) = omega L/2 (C != 0, antisymmetric).  Hence the critical tensions

    T_c = K^2/Gamma - Lambda omega^2,   omega L = 2 pi, 8.98682, 4 pi, 15.4505, ...

The j-th one (j = 1, 2, 3) has phi2 with j interior zeros: j perversions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

__all__ = ["RefSolution", "critical_tensions", "mode_guess", "solve", "natural_branch", "refine", "as_state", "rotation_z",
           "straight_guess"]


def rotation_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _omega_roots(k: int) -> list[tuple[float, str]]:
    """The first k values of omega L of the clamped column, with the symmetry of the centerline."""
    roots: list[tuple[float, str]] = []
    j = 1
    while len(roots) < 2 * k + 2:
        roots.append((2.0 * np.pi * j, "symmetric"))
        a, b = (2 * j - 1) * np.pi + 1e-9, (2 * j + 1) * np.pi - 1e-9  # tan(x/2) = x/2, x/2 in ((j-1/2)pi, (j+1/2)pi)
        x = 2.0 * brentq(lambda h: np.sin(h) - h * np.cos(h), a / 2 + 1e-9, b / 2 - 1e-9)
        roots.append((x, "antisymmetric"))
        j += 1
    roots.sort()
    return roots[:k]


def critical_tensions(K: float, Lambda: float, Gamma: float, L: float, k: int = 3) -> list[tuple[float, str]]:
    """Closed form T_c = K^2/Gamma - Lambda (omega/L)^2 of the clamped linear problem, largest first."""
    return [(K**2 / Gamma - Lambda * (w / L) ** 2, sym) for w, sym in _omega_roots(k)]


@dataclass(frozen=True)
class RefSolution:
    """A converged reference solution (scipy's ``solve_bvp`` result and what it means)."""

    K: float
    Lambda: float
    Gamma: float
    tau0: float
    L: float
    z: float
    rotation: float
    force: np.ndarray  # n, the constant internal force (the clamp at s = L exerts it)
    bvp: object  # scipy's result

    @property
    def tension(self) -> float:
        return float(self.force[2])

    @property
    def s(self) -> np.ndarray:
        return self.bvp.x  # type: ignore[attr-defined]

    def y(self, s: np.ndarray) -> np.ndarray:
        return self.bvp.sol(s)  # type: ignore[attr-defined]

    def frames(self, s: np.ndarray) -> np.ndarray:
        """Director matrices D(s), shape (m, 3, 3), columns d1, d2, d3."""
        y = self.y(np.asarray(s, dtype=float))
        return np.stack([y[3:6], y[6:9], y[9:12]], axis=0).transpose(2, 1, 0)

    def centerline(self, s: np.ndarray) -> np.ndarray:
        return self.y(np.asarray(s, dtype=float))[0:3].T

    def curvatures(self, s: np.ndarray) -> np.ndarray:
        """(kappa1, kappa2, kappa3) in the director frame, shape (m, 3)."""
        return _kappas(self.y(np.asarray(s, dtype=float)), self._B, self._k0).T

    def moment(self, s: np.ndarray) -> np.ndarray:
        return self.y(np.asarray(s, dtype=float))[12:15].T

    @property
    def _B(self) -> np.ndarray:
        return np.array([1.0, self.Lambda, self.Gamma])

    @property
    def _k0(self) -> np.ndarray:
        return np.array([self.K, 0.0, self.tau0])

    def fine(self, per_node: int = 8) -> np.ndarray:
        s = self.s
        return np.unique(np.concatenate([np.linspace(a, b, per_node + 1) for a, b in zip(s[:-1], s[1:], strict=True)]))

    @property
    def energy(self) -> float:
        """int 1/2 [(kappa1 - K)^2 + Lambda kappa2^2 + Gamma (kappa3 - tau0)^2] ds (Simpson on a fine grid)."""
        from scipy.integrate import simpson
        s = self.fine()
        k = self.curvatures(s)
        e = 0.5 * ((k[:, 0] - self.K) ** 2 + self.Lambda * k[:, 1] ** 2 + self.Gamma * (k[:, 2] - self.tau0) ** 2)
        return float(simpson(e, x=s))

    @property
    def max_curvature(self) -> float:
        """max over s of the centerline curvature sqrt(kappa1^2 + kappa2^2)."""
        s = self.fine(16)
        k = self.curvatures(s)
        return float(np.max(np.hypot(k[:, 0], k[:, 1])))

    @property
    def axial_torque(self) -> float:
        """m(L) . e3: the axial moment the clamp at s = L exerts."""
        return float(self.moment(np.array([self.L]))[0, 2])

    @property
    def mid_curvature(self) -> np.ndarray:
        return self.curvatures(np.array([self.L / 2]))[0]


def as_state(sol: RefSolution):
    """s -> (x, q, F, kappa)(s), shape (len(s), 13): the 13-component state of tendril.model.clamped
    (quaternion (w, v), force and curvature in the director frame), as a guess for the package."""
    from scipy.spatial.transform import Rotation

    def f(s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        grid, where = np.unique(np.concatenate([s, np.linspace(0.0, sol.L, int(64 * sol.L) + 2)]), return_inverse=True)
        D = sol.frames(grid)
        q = Rotation.from_matrix(D).as_quat()[:, [3, 0, 1, 2]]
        flips = np.concatenate([[np.sign(q[0, 0]) or 1.0], np.sign(np.sum(q[1:] * q[:-1], axis=1))])
        q *= np.cumprod(flips)[:, None]  # continuous along s, q(0) = +1
        F = np.einsum("nji,j->ni", D, sol.force)
        X = np.concatenate([sol.centerline(grid), q, F, sol.curvatures(grid)], axis=1)
        return X[where[:s.size]]

    return f


def _kappas(y: np.ndarray, B: np.ndarray, k0: np.ndarray) -> np.ndarray:
    m = y[12:15]
    d = (y[3:6], y[6:9], y[9:12])
    return np.stack([np.sum(m * d[i], axis=0) / B[i] + k0[i] for i in range(3)])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _make(K: float, Lambda: float, Gamma: float, tau0: float, L: float, z: float | None,
          tension: float | None, rotation: float):
    B = np.array([1.0, Lambda, Gamma])
    k0 = np.array([K, 0.0, tau0])
    Dt = rotation_z(2.0 * np.pi * rotation)

    def force(p: np.ndarray) -> np.ndarray:
        return np.asarray(p) if tension is None else np.array([p[0], p[1], tension])

    def fun(s: np.ndarray, y: np.ndarray, p: np.ndarray) -> np.ndarray:
        n = force(p)[:, None]
        d1, d2, d3 = y[3:6], y[6:9], y[9:12]
        k = _kappas(y, B, k0)
        u = k[0] * d1 + k[1] * d2 + k[2] * d3
        return np.concatenate([d3, _cross(u, d1), _cross(u, d2), _cross(u, d3), _cross(np.broadcast_to(n, d3.shape), d3)])

    def bc(ya: np.ndarray, yb: np.ndarray, p: np.ndarray) -> np.ndarray:
        eye = np.eye(3).ravel(order="F")
        left = np.concatenate([ya[0:3], ya[3:12] - eye])
        D = np.stack([yb[3:6], yb[6:9], yb[9:12]], axis=1)
        A = Dt.T @ D
        frame = np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])
        pos = yb[0:3] - np.array([0.0, 0.0, z]) if tension is None else yb[0:2]
        return np.concatenate([left, pos, frame])

    return fun, bc


def solve(K: float, Lambda: float, Gamma: float, L: float, *, tau0: float = 0.0, z: float | None = None,
          tension: float | None = None, rotation: float = 0.0, guess: tuple[np.ndarray, np.ndarray, np.ndarray],
          tol: float = 1e-8, max_nodes: int = 200_000) -> RefSolution:
    """Solve the clamped problem with ``solve_bvp`` from ``guess = (s, y, force)``; raise if it fails.

    Exactly one of ``z`` (displacement control) and ``tension`` (force control) is given; ``rotation``
    is the end rotation n in turns."""
    if (z is None) == (tension is None):
        raise ValueError("give exactly one of z and tension")
    fun, bc = _make(K, Lambda, Gamma, tau0, L, z, tension, rotation)
    s, y, n = guess
    p = np.asarray(n, dtype=float) if tension is None else np.asarray(n, dtype=float)[:2]
    res = solve_bvp(fun, bc, s, y, p=p, tol=tol, max_nodes=max_nodes, bc_tol=tol)
    if not res.success:
        raise RuntimeError(f"solve_bvp failed: {res.message} (max rms residual {np.max(res.rms_residuals):.3g})")
    force = res.p if tension is None else np.array([res.p[0], res.p[1], tension])
    zz = float(res.y[2, -1])
    return RefSolution(K, Lambda, Gamma, tau0, L, zz, rotation, np.array(force, dtype=float), res)


def _state(s: np.ndarray, phi: np.ndarray, K: float, Lambda: float, Gamma: float, tau0: float) -> np.ndarray:
    """y = (x, d1, d2, d3, m) from the frame rotation vector phi(s) (lab frame), shape (3, m)."""
    from scipy.integrate import cumulative_trapezoid
    from scipy.spatial.transform import Rotation
    R = Rotation.from_rotvec(phi.T).as_matrix()  # (m, 3, 3), columns are d_i
    d = [R[:, :, i].T for i in range(3)]
    x = cumulative_trapezoid(d[2], s, axis=1, initial=0.0)
    dphi = np.gradient(phi, s, axis=1)
    B = np.array([1.0, Lambda, Gamma])
    k0 = np.array([K, 0.0, tau0])
    kap = np.stack([np.sum(dphi * d[i], axis=0) for i in range(3)])  # small rotations: kappa ~ phi'
    m = sum(B[i] * (kap[i] - k0[i]) * d[i] for i in range(3))
    return np.concatenate([x, d[0], d[1], d[2], m])


def straight_guess(K: float, Lambda: float, Gamma: float, L: float, T: float, nodes: int = 200,
                   tau0: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = np.linspace(0.0, L, nodes)
    return s, _state(s, np.zeros((3, nodes)), K, Lambda, Gamma, tau0), np.array([0.0, 0.0, T])


def mode_guess(K: float, Lambda: float, Gamma: float, L: float, z: float, mode: int = 1, nodes: int = 400,
               sign: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The straight rod plus the j-th linear mode with the amplitude that gives end distance ``z``."""
    (w, sym) = _omega_roots(mode)[-1]
    T = K**2 / Gamma - Lambda * (w / L) ** 2
    s = np.linspace(0.0, L, nodes)
    om = w / L
    if sym == "symmetric":
        shape, C = np.sin(om * s), 0.0
    else:  # A = -C/om^2, B from phi2(L) = 0
        A = -1.0
        Bc = -A * (np.cos(w) - 1.0) / np.sin(w)
        shape = A * np.cos(om * s) + Bc * np.sin(om * s) - A
        C = -A * om**2
    delta = L - z
    scale = np.sqrt(2.0 * delta / np.trapezoid(shape**2, s))
    phi2 = sign * scale * shape
    from scipy.integrate import cumulative_trapezoid
    phi3 = -(K / Gamma) * cumulative_trapezoid(phi2, s, initial=0.0)
    phi = np.stack([np.zeros_like(s), phi2, phi3])
    y = _state(s, phi, K, Lambda, Gamma, 0.0)
    n = np.array([-Lambda * C * sign * scale, 0.0, T])
    return s, y, n


def refine(sol: RefSolution, tol: float = 1e-9) -> RefSolution:
    """The same solution at a tighter tolerance (from the solution as the guess)."""
    return solve(sol.K, sol.Lambda, sol.Gamma, sol.L, tau0=sol.tau0, z=sol.z, rotation=sol.rotation,
                 guess=(sol.s, sol.y(sol.s), sol.force), tol=tol)


def natural_branch(K: float, Lambda: float, Gamma: float, L: float, z_values: np.ndarray, *, mode: int = 1,
                   tol: float = 1e-6, nodes: int | None = None, max_nodes: int = 20_000,
                   halvings: int = 4) -> list[RefSolution]:
    """Natural-parameter continuation in z from the j-th bifurcation of the straight rod (the baseline).

    Secant predictor: the last two solutions extrapolated linearly in z, on a uniform mesh of
    ``nodes`` points (solve_bvp refines from there; it never coarsens, so each step starts afresh).
    A step that fails is halved (up to ``halvings`` times; the intermediate solutions are steps, not
    results)."""
    nodes = nodes or max(200, int(32 * K * L))
    out: list[RefSolution] = []
    s = np.linspace(0.0, L, nodes)
    last: list[RefSolution] = []

    def step(z: float) -> RefSolution:
        if len(last) >= 2:
            a, b = last[-2], last[-1]
            t = (z - b.z) / (b.z - a.z)
            guess = (s, b.y(s) + t * (b.y(s) - a.y(s)), b.force + t * (b.force - a.force))
        elif last:
            guess = (s, last[-1].y(s), last[-1].force)
        else:
            guess = mode_guess(K, Lambda, Gamma, L, z, mode=mode, nodes=nodes)
        sol = solve(K, Lambda, Gamma, L, z=z, guess=guess, tol=tol, max_nodes=max_nodes)
        last.append(sol)
        return sol

    def reach(z: float, depth: int) -> RefSolution:
        try:
            return step(z)
        except RuntimeError:
            if depth >= halvings or not last:
                raise
            reach(0.5 * (last[-1].z + z), depth + 1)
            return reach(z, depth + 1)

    for z in z_values:
        out.append(reach(float(z), 0))
    return out
