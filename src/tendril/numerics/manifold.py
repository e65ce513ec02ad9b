"""The invariant subspaces of a helix X+ and the chart of its unstable manifold (section 7,
docs/errata.md #9): E^u from a null space or an ordered Schur form, well conditioned through T*,
the level set of the first integrals (23)-(25), labels of the orbits on W^u(X+) independent of the start distance, and why shooting
cannot resolve the connection towards K^2/Gamma (:func:`amplification`)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._frozen import immutable
from .._validate import ConvergenceError
from ..helices.equilibria import Helix, require_unstable_manifold
from ..model.rod import Rod
from . import kernels as kn
from .system import kernel_params

__all__ = ["START_DISTANCE", "Subspaces", "fixed_point_subspaces", "level_set_deviation",
           "level_set_gradient", "Chart", "make_chart", "amplification", "initial_step"]

#: Distance |X(s) - X+| at which the computed orbit starts (and the core ends).
START_DISTANCE = 1e-9


# --------------------------------------------------------------------------------------------
# linear algebra at the fixed point


@immutable
@dataclass(frozen=True)
class Subspaces:
    """Invariant subspaces of J = g'(X*) at a fixed point X* (double zero eigenvalue, docs/errata.md #9).

    ``Qu`` (6, 2): orthonormal basis of the unstable subspace E^u, with ``Au = Qu^T J Qu`` so that
    J Qu = Qu Au; ``Ws`` (6, 2): orthonormal basis of the left stable subspace (W_s^T Y = 0 says
    Y has no component along E^s in the spectral splitting E^u + E^c + E^s); ``Qc`` (6, 2): the
    tangent of the 2-parameter family of helices (35)-(36), the centre subspace (kernel of J).
    """

    Xs: NDArray
    J: NDArray
    Qu: NDArray
    Au: NDArray
    Qc: NDArray

    @functools.cached_property
    def initial_step(self) -> float:
        """First integration step from a start point: a tenth of the fastest linear time scale."""
        return 0.1 / max(1.0, *(abs(a) for a in self.Au.flat))

    @functools.cached_property
    def Ws(self) -> NDArray:
        """The left stable subspace: the orthogonal complement of E^u + E^c (spectral projectors)."""
        return np.linalg.qr(np.column_stack([self.Qu, self.Qc]), mode="complete")[0][:, 4:]


#: smallest ratio of the fourth singular value of (J - lambda1)(J - lambda2) to its largest for which
#: its null space is taken as E^u (:func:`_unstable_null_space`): the two bases then agree to 7e-14
#: (their difference times that ratio stayed below 1.5e-13 over 266 random rods and tensions); the
#: default rod is accepted from T ~ 0.02 to T* (0.18 at mu = -0.1), the ends of the range take the
#: Schur form
NULL_SPACE_MIN_GAP = 1e-2


def fixed_point_subspaces(rod: Rod, helix: Helix) -> Subspaces:
    """Subspaces of the Jacobian at X+ = ``helix.state``: E^u as the null space of
    (J - lambda1)(J - lambda2) for the unstable pair of the closed-form spectrum, else from an
    ordered real Schur form, else from the eigenvectors.

    The orientation of ``Qu`` is fixed by the coordinate axes (first vector along the projection
    of the kappa3 axis, second with positive F2 component) so that it varies smoothly with T.
    """
    require_unstable_manifold(rod, helix, "the unstable subspace of X+")
    Xs = helix.state
    J = kn.fixed_point_jacobian(Xs, kernel_params(rod))
    Q = _unstable_null_space(J, helix)
    if Q is None:
        Q = _unstable_basis_by_schur(J, helix)
    Qu, Au, Qc = kn.fixed_point_bases(Q, J, helix.curvature, helix.torsion, rod.K, rod.Gamma)
    return Subspaces(Xs=Xs, J=J, Qu=Qu, Au=Au, Qc=Qc)


def _unstable_null_space(J: NDArray, helix: Helix) -> NDArray | None:
    """An orthonormal basis of E^u as the null space of M = J^2 - s J + p I, s = lambda1 + lambda2,
    p = lambda1 lambda2 for the unstable pair (sigma +- i nu, or rho2 and rho1: the first two of
    ``helix.eigenvalues``, in closed form), by a compiled one-sided Jacobi SVD
    (:func:`tendril.numerics.kernels.jacobi_svd`; against NumPy's in tests/test_manifold.py); None
    unless the two null singular values are null (below 1e-8 times the next) and the next is at least
    :data:`NULL_SPACE_MIN_GAP` times the largest (the basis's error is ~1e-13 times their ratio).

    M is real for a complex and for a real pair alike and annihilates E^u also where the pair
    coalesces at the spectrum's transitions (a Jordan block), where eigenvectors fail; on E^s it is
    2 s lambda, on E^c p - s N (N nilpotent): as the unstable pair nears E^s (T -> 0) or E^c
    (T -> K^2/Gamma) the ratio of singular values falls like the square of the gap, faster than the
    Schur form's condition, which then takes over.  Preferred to an ordered Schur form (LAPACK's
    dgees) for the SciPy import it saves a first solve: 0.13 s of 0.2 s."""
    l1, l2 = helix.eigenvalues[0], helix.eigenvalues[1]
    s, p = float((l1 + l2).real), float((l1 * l2).real)
    sv, V = kn.unstable_pair_svd(J, s, p)
    if not (sv[3] >= NULL_SPACE_MIN_GAP * sv[0] and sv[4] <= 1e-8 * sv[3]):
        return None
    return np.ascontiguousarray(V[:, 4:])


def _unstable_basis_by_schur(J: NDArray, helix: Helix) -> NDArray:
    """An orthonormal basis of E^u from the ordered real Schur form of J (LAPACK's dgees, the
    eigenvalues with real part above sigma/2 first), else from its eigenvectors."""
    import scipy.linalg as sla  # only here: not imported by a solve that does not come here

    thr = 0.5 * helix.rates[0]
    # LAPACK's dgees directly (scipy.linalg.schur with sort= without its checks and workspace query)
    _, nu, _, _, Z, _, info = sla.lapack.dgees(lambda re, im: re > thr, J, sort_t=1, lwork=64)
    return np.ascontiguousarray(Z[:, :2]) if info == 0 and nu == 2 else _unstable_basis_by_eig(J, thr, helix, info)


def _unstable_basis_by_eig(J: NDArray, thr: float, helix: Helix, info: int) -> NDArray:
    """An orthonormal basis of E^u from the (balanced) eigenvectors of J, where the Schur reordering
    failed (dgees info = 7 or 8: eigenvalues too close to separate, for stiffness ratios near 1e12,
    whose Jacobian is badly scaled): the real and imaginary parts of the unstable eigenvector of a
    complex pair, or the two real unstable eigenvectors."""
    ev, V = np.linalg.eig(J)
    up = np.nonzero(ev.real > thr)[0]
    if up.size == 2:
        B = np.column_stack([V[:, up[0]].real, V[:, up[0]].imag]) if abs(ev[up[0]].imag) > 0 else V[:, up].real
        Q, R = np.linalg.qr(B)
        if abs(R[1, 1]) > 1e-8 * abs(R[0, 0]):
            return np.ascontiguousarray(Q)
    raise ConvergenceError(
        f"no basis of the unstable subspace at X+ (T = {helix.tension:.12g}, kappa = {helix.curvature:.6g}): the "
        f"ordered Schur form failed (LAPACK dgees info {info}) and the eigenvectors give {up.size} unstable "
        f"directions, not 2 (eigenvalues {ev}); the Jacobian is too badly scaled at these stiffness ratios")


def level_set_deviation(rod: Rod, Xs: NDArray, Y: NDArray) -> NDArray:
    """I(X* + Y) - I(X*) for the first integrals (23)-(25), shape (..., 3), without cancellation:
    each integral is quadratic, so the difference is expanded exactly in Y."""
    Y = np.asarray(Y, dtype=float)
    rows = np.ascontiguousarray(Y.reshape(-1, 6)).view()
    rows.setflags(write=False)  # one compiled specialisation: the orbits' nodes are read-only
    return kn.level_set_deviation(np.asarray(Xs, dtype=float), kernel_params(rod), rows).reshape(Y.shape[:-1] + (3,))


def level_set_gradient(rod: Rod, Xs: NDArray, Y: NDArray) -> NDArray:
    """Gradient of :func:`level_set_deviation` with respect to Y, shape (3, 6) for Y of shape (6,)."""
    x = Xs + np.asarray(Y, dtype=float)
    L, G, K = rod.Lambda, rod.Gamma, rod.K
    return np.array([
        [0.0, 0.0, 2.0, 2 * x[3], 2 * L * x[4], 2 * G * x[5]],
        [2 * x[0], 2 * x[1], 2 * x[2], 0.0, 0.0, 0.0],
        [x[3] - K, L * x[4], G * (x[5] - rod.tau0), x[0], L * x[1], G * x[2]],
    ])


# --------------------------------------------------------------------------------------------
# labels of the orbits on the unstable manifold


@immutable
@dataclass(frozen=True)
class Chart:
    """Labels for the orbits on the 2-D unstable manifold W^u(X+), independent of the start distance.

    Near X+ the orbits follow the linear flow xi' = Au xi on E^u (Y = Qu xi).  With M = L L^T the
    solution of Au^T M + M Au = 2 I (Lyapunov; positive definite because Au is anti-stable), the
    norm |L^T xi| grows monotonically along that flow, so every orbit crosses the circle
    |L^T xi| = 1 once: its angle there is the ``label`` (period 2 pi).  Unlike the angle theta of the
    paper's (146) this does not depend on epsilon (docs/numerics.md: theta shifts by ln(10) nu/sigma per
    decade), and it is smooth through T*, where the unstable pair turns from complex to real
    (docs/errata.md #9) and any eigenvector basis degenerates.
    """

    Qu: NDArray
    Au: NDArray
    LT: NDArray
    LinvT: NDArray

    def start(self, sub: Subspaces, rod: Rod, label: float, eps: float = START_DISTANCE) -> tuple[NDArray, NDArray]:
        """Start point Y0 (|Y0| <= eps) of the orbit ``label`` on the level set of X+, and dY0/dlabel.

        The linear point Qu xi is off W^u by O(eps^2); the part of that error along the centre
        directions would persist (the orbit would end on a neighbouring helix) while the stable part
        decays, so the point is moved along span(Qc) onto I1 = I1(X+), I2 = I2(X+) (eqs. (23)-(24)),
        leaving an O(eps^3) centre error."""
        W0 = np.empty(12)
        kn.manifold_start(self.Qu, self.Au, self.LT, self.LinvT, float(label), float(eps), sub.Xs, kernel_params(rod),
                          sub.Qc, W0)
        return W0[:6], W0[6:]

    def locate(self, Y: NDArray) -> float:
        """Label of the orbit through a point Y near X+ (its E^u part): the inverse of :meth:`start`."""
        xi = self.Qu.T @ Y
        a = 0.5 * np.trace(self.Au)
        r = float(np.linalg.norm(self.LT @ xi))
        if not (r > 0.0 and math.isfinite(r)):
            raise ConvergenceError(f"cannot label the point Y = {np.asarray(Y).tolist()}: its unstable component "
                                   f"has Lyapunov norm {r:.3g} (it must be positive and finite)")
        _, x0, x1 = kn.flow_to_radius(self.Au, self.LT, xi, 1.0, -math.log(r) / a)
        z = self.LT @ np.array([x0, x1])
        return math.atan2(z[1], z[0])


def make_chart(sub: Subspaces) -> Chart:
    """The chart of W^u(X+) for the subspaces ``sub`` (see :class:`Chart`)."""
    (a, b), (c, d) = sub.Au.tolist()
    # Au^T M + M Au = 2 I for symmetric M = [[m1, m2], [m2, m3]]: a 3 x 3 system whose determinant
    # tr(Au) det(Au) is positive (Au anti-stable), by Cramer's rule; then M = L L^T (Cholesky)
    det = (a + d) * (a * d - b * c)
    if not (det > 0.0 and math.isfinite(det)):
        raise ConvergenceError(f"the unstable block Au = {sub.Au.tolist()} of X+ is not anti-stable "
                               f"(tr Au det Au = {det:.3g}): no Lyapunov chart of its unstable manifold")
    m1 = ((a + d) * d - b * c + c * c) / det
    m2 = -(a * c + b * d) / det
    m3 = (a * (a + d) - b * c + b * b) / det
    l11 = math.sqrt(m1) if m1 > 0.0 else math.nan
    l21 = m2 / l11
    q = m3 - l21 * l21
    l22 = math.sqrt(q) if q > 0.0 else math.nan
    if not (math.isfinite(l11) and math.isfinite(l22)):
        raise ConvergenceError(f"the Lyapunov matrix of Au = {sub.Au.tolist()} is not positive definite in floating "
                               f"point (M = [[{m1:.3g}, {m2:.3g}], [{m2:.3g}, {m3:.3g}]]): no chart of its unstable "
                               "manifold")
    return Chart(sub.Qu, sub.Au, np.array([[l11, l21], [0.0, l22]]),
                 np.array([[1.0 / l11, -l21 / (l11 * l22)], [0.0, 1.0 / l22]]))


def amplification(helix: Helix) -> float:
    """(delta/epsilon)^(r - 1) above T* (real rates rho1 < rho2, r = rho2/rho1), else 1.

    Along W^u the fast unstable component of an error grows by this factor more than the orbit
    itself between the start (distance epsilon) and the core (distance delta = |X+ - X-|), so the
    label, and with it F2 at the crossing, is resolved only to about 3e-14 times it: the reason
    shooting fails towards K^2/Gamma (docs/numerics.md), where collocation has no such limit."""
    if helix.spectrum != "real":
        return 1.0
    delta = float(np.linalg.norm(helix.state - helix.state_minus))
    if not delta > START_DISTANCE:  # the orbit would start farther from X+ than X- is: nothing is resolved
        return math.inf
    return math.exp(min(700.0, (helix.rates[1] / helix.rates[0] - 1.0) * math.log(delta / START_DISTANCE)))


def initial_step(sub: Subspaces) -> float:
    """First integration step from the start point: a tenth of the fastest linear time scale."""
    return sub.initial_step
