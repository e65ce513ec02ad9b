"""Independent checks of the collocation at the ends of the range it alone reaches (issue 10, item 5).

* Above T*, where the unstable rates are real and double-precision shooting cannot resolve the
  label (its error is amplified by (delta/epsilon)^(rho2/rho1 - 1), 2.6e9 at kappa = 0.06), the
  half orbit is shot again in extended precision: a Taylor-series integrator of (26)-(31) in
  fixed-point arithmetic on Python integers (160 bits, ~48 digits), started on the unstable
  eigenvector of X+ computed with mpmath at 50 digits, with the secant method on the weight of the
  fast eigenvector.  Nothing of tendril's numerics is used but the asymptotic helix's curvature.
* Near K^2/Gamma the collocation is compared with the normal form (sections 4-6) over the whole
  orbit: the difference must shrink at the rates of the normal form's convergence study
  (NUMERICS.md: twist ~ |mu|^1.5, curvature ~ |mu|^2) down to mu = -1.5e-4 (T = 1.33300, 99.98 %
  of K^2/Gamma), where the normal form's own error is still far above the collocation's.
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest
from scipy.stats import linregress

import tendril as t

ROD = t.Rod(1.0, 1.0, 0.75)
P_BITS = 160  # fixed-point fraction bits
ORDER = 30  # Taylor order per step
H_SHIFT = 3  # step h = 2^-3


def _fx(x) -> int:
    """x (a float, Fraction or mpf) in fixed point with P_BITS fraction bits."""
    if isinstance(x, mpmath.mpf):
        return int(mpmath.nint(x * mpmath.mpf(2) ** P_BITS))
    return round(Fraction(x) * 2**P_BITS)


def _to_mpf(n: int) -> mpmath.mpf:
    return mpmath.mpf(n) / mpmath.mpf(2) ** P_BITS


class TaylorKirchhoff:
    """Taylor-series steps of (26)-(31) (tau0 = 0) in fixed point: X' = (F2 k3 - F3 k2, F3 k1 - F1 k3,
    F1 k2 - F2 k1, F2 + (L - G) k3 k2, -(F1 + (1 - G) k3 k1 - K k3)/L, ((1 - L) k1 k2 - K k2)/G).
    The right-hand side is quadratic, so the coefficients of the series follow from Cauchy products."""

    def __init__(self, rod: t.Rod) -> None:
        one = Fraction(1)
        K, L, G = Fraction(rod.K), Fraction(rod.Lambda), Fraction(rod.Gamma)
        self.K, self.LG, self.oneG, self.oneL = _fx(K), _fx(L - G), _fx(one - G), _fx(one - L)
        self.invL, self.invG = _fx(one / L), _fx(one / G)

    def coefficients(self, X: list[int]) -> list[list[int]]:
        """a[i][n] = X_i^(n)(0) h^n / n! for n <= ORDER."""
        a = [[x] for x in X]
        P = P_BITS
        for n in range(ORDER):
            def c(u: int, v: int, n: int = n) -> int:
                au, av = a[u], a[v]
                return sum(au[k] * av[n - k] for k in range(n + 1)) >> P

            d = (c(1, 5) - c(2, 4),
                 c(2, 3) - c(0, 5),
                 c(0, 4) - c(1, 3),
                 a[1][n] + (self.LG * c(5, 4) >> P),
                 -((a[0][n] + (self.oneG * c(5, 3) >> P) - (self.K * a[5][n] >> P)) * self.invL >> P),
                 ((self.oneL * c(3, 4) >> P) - (self.K * a[4][n] >> P)) * self.invG >> P)
            for i in range(6):
                a[i].append((d[i] >> H_SHIFT) // (n + 1))
        return a

    def shoot(self, X0: list[int], s_max: float) -> tuple[mpmath.mpf, list[mpmath.mpf]]:
        """Integrate from X0 to the first downward crossing of F1 = 0: (s*, X(s*))."""
        X, s = X0, 0
        h = mpmath.mpf(2) ** -H_SHIFT
        while s * h < s_max:
            a = self.coefficients(X)
            Xn = [sum(ai) for ai in a]
            if X[0] > 0 >= Xn[0]:
                c0 = [_to_mpf(v) for v in a[0]]
                x = mpmath.mpf(X[0]) / (X[0] - Xn[0])
                for _ in range(60):  # Newton on the step's polynomial of F1
                    f = mpmath.polyval(c0[::-1], x)
                    df = mpmath.polyval([k * c for k, c in enumerate(c0)][:0:-1], x)
                    dx = f / df
                    x -= dx
                    if abs(dx) < mpmath.mpf(10) ** -45:
                        break
                Xs = [mpmath.polyval([_to_mpf(v) for v in ai][::-1], x) for ai in a]
                return (s + x) * h, Xs
            X, s = Xn, s + 1
        raise AssertionError("no crossing of F1 = 0")


def _oriented(v: list) -> list:
    """An eigenvector scaled to unit length with a positive kappa1 component (index 3)."""
    n = sum(x * x for x in v) ** 0.5
    return [x / n if v[3] > 0 else -x / n for x in v]


def _shoot_in_extended_precision(kappa: float, side: float, weight: float) -> tuple[mpmath.mpf, list[mpmath.mpf]]:
    """The perversion at the asymptotic curvature ``kappa`` (above T*: real unstable rates
    rho1 < rho2, unit eigenvectors v1, v2 :func:`_oriented`): the start X+ + eps (side v1 + eta v2)
    with eps = 1e-10, where the orbit's invariant c2 / |c1|^(rho2/rho1) is ``weight`` to begin with; eta by
    the secant method for F2 = 0 at the first downward crossing of F1 = 0 (ERRATA 31)."""
    mpmath.mp.dps = 50
    K, L, G = (mpmath.mpf(Fraction(x).numerator) / Fraction(x).denominator for x in (ROD.K, ROD.Lambda, ROD.Gamma))
    k = mpmath.mpf(kappa)
    u = K - k
    tau = mpmath.sqrt(k / G) * mpmath.sqrt(u)
    g = u / k + G
    Xp = [g * k * tau, mpmath.mpf(0), g * tau * tau, k, mpmath.mpf(0), tau]  # (35)-(36)
    F1, F2, F3, k1, k2, k3 = Xp
    J = mpmath.matrix([
        [0, k3, -k2, 0, -F3, F2],
        [-k3, 0, k1, F3, 0, -F1],
        [k2, -k1, 0, -F2, F1, 0],
        [0, 1, 0, 0, (L - G) * k3, (L - G) * k2],
        [-1 / L, 0, 0, -(1 - G) * k3 / L, 0, -((1 - G) * k1 - K) / L],
        [0, 0, 0, (1 - L) * k2 / G, ((1 - L) * k1 - K) / G, 0]])
    ev, V = mpmath.eig(J)
    unstable = sorted((i for i in range(6) if mpmath.re(ev[i]) > 1e-20), key=lambda i: mpmath.re(ev[i]))
    assert len(unstable) == 2 and all(abs(mpmath.im(ev[i])) < 1e-40 for i in unstable)
    v1, v2 = (_oriented([mpmath.re(V[j, i]) for j in range(6)]) for i in unstable)
    r = mpmath.re(ev[unstable[1]]) / mpmath.re(ev[unstable[0]])
    eps = mpmath.mpf("1e-10")
    tk = TaylorKirchhoff(ROD)

    def G_of(eta: mpmath.mpf) -> tuple[mpmath.mpf, list[mpmath.mpf]]:
        X0 = [_fx(Xp[i] + eps * (side * v1[i] + eta * v2[i])) for i in range(6)]
        Xc = tk.shoot(X0, s_max=400.0)[1]
        return Xc[1], Xc

    a = mpmath.mpf(weight) * eps ** (r - 1)
    b = a * (1 + mpmath.mpf("1e-3"))
    ga, gb = G_of(a)[0], G_of(b)[0]
    for _ in range(16):
        c = b - gb * (b - a) / (gb - ga)
        gc, Xc = G_of(c)
        if abs(gc) < mpmath.mpf(10) ** -25:
            return gc, Xc
        a, ga, b, gb = b, gb, c, gc
    raise AssertionError(f"secant did not converge: F2 = {gc}")


def test_collocation_above_tstar_against_extended_precision_shooting():
    kappa = 0.07
    h = t.asymptotic_helix(ROD, kappa=kappa)
    amplification = (np.linalg.norm(h.state - h.state_minus) / 1e-9) ** (h.rates[1] / h.rates[0] - 1)
    assert h.spectrum == "real" and amplification > 1e5  # beyond double-precision shooting at 1e-10
    pv = t.solve_perversion(ROD, kappa=kappa)
    assert pv.diagnostics.method == "collocation"
    # a first guess of the orbit's invariant c2 / c1^r from the collocation where |X - X+| ~ 1e-7:
    # far enough out for rounding (1e-23) and close enough for the quadratic terms (c1^2 against
    # c1^r, r = 1.67), which the secant iteration then removes
    w, V = np.linalg.eig(t.jacobian(h.state, ROD))
    up = sorted((i for i in range(6) if w[i].real > 1e-8), key=lambda i: w[i].real)
    B = np.column_stack([_oriented(list(V[:, i].real)) if i in up else V[:, i] for i in range(6)])
    Y = pv.nodes[1] - h.state
    j = int(np.argmin(np.abs(np.log(np.linalg.norm(Y, axis=1) / 1e-7))))
    c = np.linalg.solve(B, Y[j].astype(complex)).real
    r = w[up[1]].real / w[up[0]].real
    G, Xc = _shoot_in_extended_precision(kappa, float(np.sign(c[up[0]])), c[up[1]] / abs(c[up[0]]) ** r)
    assert abs(float(Xc[0])) < 1e-30 and abs(float(G)) < 1e-25
    X0 = pv.symmetry_point
    assert np.max(np.abs(np.array([float(x) for x in Xc]) - X0)) < 1e-9


def test_collocation_near_the_end_converges_to_the_normal_form_at_its_rates():
    mus = -np.geomspace(2e-3, 1.5e-4, 4)
    tw, cu = [], []
    for m in mus:
        exact = t.solve_perversion(ROD, mu=float(m))
        assert exact.diagnostics.method == "collocation"
        a = t.approximate_perversion(ROD, mu=float(m))
        s = np.linspace(-12 * a.decay_length, 12 * a.decay_length, 2001)
        Xa, Xe = a.evaluate(s), exact.evaluate(s)
        tw.append(np.max(np.abs(Xa[:, 5] - Xe[:, 5])))
        cu.append(np.max(np.abs(np.hypot(Xa[:, 3], Xa[:, 4]) - np.hypot(Xe[:, 3], Xe[:, 4]))))
    # NUMERICS.md / tests/test_normal_form.py: twist ~ |mu|^1.5, curvature ~ |mu|^2 (mu from -0.04 to -0.004)
    assert linregress(np.log(-mus), np.log(tw)).slope == pytest.approx(1.5, abs=0.1)
    assert linregress(np.log(-mus), np.log(cu)).slope == pytest.approx(2.0, abs=0.15)
    assert max(tw[-1], cu[-1]) > 1e3 * exact.diagnostics.tol  # the normal form's error, not the solver's
