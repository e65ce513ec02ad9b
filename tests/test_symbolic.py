"""The SymPy derivation of sections 4-6 against the paper's printed formulas (ERRATA applied).

Every closed form below is typed in from the paper or ERRATA.md, not taken from the code.
"""

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from tendril import Rod, kirchhoff  # noqa: E402
from tendril import symbolic as sym  # noqa: E402

K, L, G, mu = sym.K, sym.Lambda, sym.Gamma, sym.mu
F1, F2, F3, k1, k2, k3 = sym.STATE
x, y = sym.x, sym.y
C1, C2, C3, C4, C5 = sym.C1, sym.C2, sym.C3, sym.C4, sym.C5
rG = sp.sqrt(G)


def zero(e) -> bool:
    return sp.simplify(sp.sympify(e)) == 0


def mat_equal(A, B) -> bool:
    return all(zero(a - b) for a, b in zip(A, B, strict=True))


def test_kirchhoff_rhs_is_26_to_31_and_matches_numeric_rhs():
    g = sym.kirchhoff_rhs()
    printed = [F2 * k3 - F3 * k2, F3 * k1 - F1 * k3, F1 * k2 - F2 * k1, F2 + (L - G) * k3 * k2,
               -(F1 + (1 - G) * k3 * k1 - K * k3) / L, ((1 - L) * k1 * k2 - K * k2) / G]
    assert mat_equal(g, printed)
    f = sp.lambdify([sym.STATE, K, L, G], list(g))
    X = np.random.default_rng(1).normal(size=6)
    rod = Rod(1.3, 0.7, 0.9)
    assert np.allclose(f(X, 1.3, 0.7, 0.9), kirchhoff.rhs(X, rod), rtol=1e-13, atol=1e-13)


def test_first_integrals_are_conserved():
    g = sym.kirchhoff_rhs()
    for I in sym.first_integrals():
        assert zero(sum(sp.diff(I, v) * gv for v, gv in zip(sym.STATE, g, strict=True)))


def test_reduced_system_85_88_with_errata_17():
    _, red = sym.reduced_system()
    I1, I3 = sym.I1s, sym.I3s
    printed = [
        k1 / 2 * (I1 - k1**2 - L * k2**2 - G * k3**2)
        + k3 * (2 * I3 - 2 * L * F2 * k2 + G * k3 * (-I1 + k1**2 + L * k2**2 + G * k3**2)) / (2 * (K - k1)),
        F2 + (L - G) * k2 * k3,
        (2 * I3 - 2 * L * F2 * k2 + k3 * (2 * K**2 - I1 * G - 2 * K * (2 - G) * k1 + (2 - G) * k1**2
                                           + G * L * k2**2 + G**2 * k3**2)) / (2 * L * (K - k1)),
        -K / G * k2 + (1 - L) * k1 * k2 / G,  # ERRATA 17: the (1 - Lambda) term is divided by Gamma
    ]
    assert mat_equal(red, printed)


def test_helix_branch_50_52_53():
    hb = sym.helix_branch()
    kap = hb["kappa"]
    assert zero(hb["tau2"] - kap * (K - kap) / G)  # ellipse (50)
    assert zero(hb["T2"] - (K - kap * (1 - G)) ** 3 * (K - kap) / G**2)  # (52)
    assert zero(hb["I1"] - (2 * K**2 / G + (3 - 4 / G) * K * kap + 2 / G * (1 - G) * kap**2))  # (53)


def test_i1_i2_errata_18_and_series_against_exact_helices():
    i1, i2, i3 = sym.i_coefficients(3)
    assert zero(i1 - 4 * K / rG) and zero(i2 - 2 * (4 - G) / (4 - 3 * G))
    # the series against the numerical helices of tendril.helices: remainder / mu^4 stays bounded
    from tendril import asymptotic_helix

    rod = Rod(1.0, 1.0, 0.75)
    vals = {K: 1.0, G: 0.75}
    c = [float(e.subs(vals)) for e in (i1, i2, i3)]
    for m in (-1e-2, -3e-3):
        I1 = asymptotic_helix(rod, mu=m).invariants[0]
        rem = I1 - (2 / 0.75 + c[0] * m + c[1] * m**2 + c[2] * m**3)
        assert abs(rem) < 10 * m**4


@pytest.fixture(scope="module")
def s4():
    return sym.derive_section4(3)


@pytest.fixture(scope="module")
def s6():
    return sym.derive_section6(3)


def test_section4_linear_part_jordan_basis_90_93(s4):
    A = sp.Matrix([[0, K**2 / G, 0, 0, 0], [1, 0, 0, 0, 0], [0] * 5, [0, 0, -K / G, 0, 0], [0] * 5])
    S = sp.Matrix([[0, 0, 0, -K / rG, K / rG], [0, 0, 0, 1, 1], [0, 0, -G / K, 0, 0],
                   [0, 1, 0, 0, 0], [1, 0, 0, 0, 0]])
    J = sp.diag(0, sp.Matrix([[0, 1], [0, 0]]), -K / rG, K / rG)
    assert mat_equal(s4.A, A) and mat_equal(s4.S, S) and mat_equal(s4.J, J)


def test_section4_center_manifold_97(s4):
    c = G / (2 * K**3)
    H = [c * (K**2 * x**2 - K * (2 + L - G) * rG * x * y + (2 + L - G) * G * y**2),
         c * (K**2 * x**2 + K * (2 + L - G) * rG * x * y + (2 + L - G) * G * y**2)]
    assert mat_equal(s4.H, H)


def test_section4_coefficients_100_104_errata_20(s4):
    i1, i2 = 4 * K / rG, 2 * (4 - G) / (4 - 3 * G)
    a1 = G / K**2 * (1 - L)
    b1 = G**2 / K**4 * (1 - L) * (2 + L - G)
    psi = -(i1 * mu + i2 * mu**2) / (2 * L)  # ERRATA 20: the 1/Lambda
    a2 = (4 - 3 * G) / (2 * L)
    b2 = G / (2 * L * K**2) * (2 * G**2 - (8 + L) * G + 2 * (4 - L**2))
    assert mat_equal(s4.cm, [y * (1 - a1 * x**2 - b1 * y**2), x * (-psi + a2 * x**2 + b2 * y**2)])
    c = s4.coefficients
    assert zero(c["alpha1"] - a1) and zero(c["beta1"] - b1) and zero(c["alpha2"] - a2) and zero(c["beta2"] - b2)


def test_section4_transform_114_and_normal_form_115_116(s4):
    P2 = x * G * (K**2 * (2 * G**2 - G * (8 + L) + 2 * (4 - 2 * L + L**2)) * x**2
                  - 12 * G * (2 + L - G) * (1 - L) * L * y**2) / (12 * K**4 * L)
    P3 = G * (2 * G**2 - G * (8 + L) + 2 * (4 - L**2)) * x**2 * y / (4 * K**2 * L)
    assert mat_equal(s4.P, [P2, P3])
    psi = -(4 * K / rG * mu + 2 * (4 - G) / (4 - 3 * G) * mu**2) / (2 * L)
    assert mat_equal(s4.nf, [y, x * (-psi + (4 - 3 * G) / (2 * L) * x**2)])


def test_section6_basis_errata_24_and_jordan_form_120(s6):
    S = sp.zeros(7, 7)
    S[6, 0] = 1                               # y1 -> mu
    S[0, 1], S[5, 1] = K, 1                   # y2 -> (F1 = K, kappa3 = 1)
    S[4, 2] = -G / K                          # y3 -> kappa2 = -Gamma/K
    S[0, 3] = G * L / K                       # y4 -> F1 = Gamma Lambda/K
    S[2, 4] = 1                               # y5 -> F3~
    S[1, 5], S[3, 5] = -K / rG, 1             # y6 -> (F2 = -K/sqrt(Gamma), kappa1 = 1)
    S[1, 6], S[3, 6] = K / rG, 1              # y7 -> (F2 = +K/sqrt(Gamma), kappa1 = 1)
    J = sp.zeros(7, 7)
    J[1, 2] = J[2, 3] = 1                     # ERRATA 24: the 1's at (2,3), (3,4)
    J[5, 5], J[6, 6] = -K / rG, K / rG
    assert mat_equal(s6.S, S) and mat_equal(s6.J, J)


def test_section6_center_manifold_123(s6):
    y2, y3, y4 = C2, C3, C4
    common = K**4 * y2**2
    H = []
    for sgn in (-1, 1):
        e = (common + (6 - 3 * G + 4 * L) * (G**2 * y4**2 + sgn * K * G ** sp.Rational(3, 2) * y3 * y4)
             + K**2 * G * ((2 - G + L) * (y3**2 + y2 * y4 + sgn * K / rG * y2 * y3) + L * y2 * y4))
        H.append(G * e / (2 * K**5))
    assert mat_equal(s6.H, H)


def _printed_125():
    """(125) with the closing parentheses of ERRATA 25."""
    P2 = G / (18 * K**6 * L) * C2 * (
        2 * K**4 * (2 * G**2 - G * (8 + 3 * L) + 2 * (4 + L + L**2)) * C2**2
        + 3 * K**2 * G * (24 + 15 * G**2 + 28 * L - 2 * L**2 - G * (42 + 26 * L - 3 * L**2)) * C2 * C4
        - 3 * G * (K**2 * (6 + 6 * G**2 + 22 * L - 2 * L**2 - 6 * L**3 - G * (15 + 17 * L - 6 * L**2)) * C3**2
                   + 6 * G * (6 - 3 * G + 4 * L) * (1 - L) * L * C4**2))
    P3 = -G / (6 * K**4 * L) * C3 * (
        2 * K**2 * (-8 - 2 * G**2 - 5 * L + L**2 + G * (8 + 3 * L)) * C2**2
        + G * (6 + 6 * G**2 + 10 * L + 4 * L**2 - G * (15 + 11 * L)) * C3**2
        + 6 * (1 - G) * G * (-6 + 3 * G - 4 * L) * C2 * C4)
    P4 = (6 * K**4 * (-1 + G) * C2**3 + 2 * K**2 * G * (10 + G**2 + 7 * L - 2 * L**2 - G * (7 + 3 * L)) * C2 * C3**2
          - 2 * K**2 * G * (L + L**2 - 2 - G * (1 + 3 * L - G)) * C2**2 * C4
          + 3 * G**2 * (6 - 3 * G + 4 * L) * (1 - L) * C3**2 * C4) / (6 * K**4 * L)
    P5 = G / (2 * K**2) * C2 * (-2 * G * L * C4 + C2 * (-K**2 + 2 * K * rG * C1 + G * C5))
    return [P2, P3, P4, P5]


def _normal_form_126_129():
    alpha = 3 * (4 - 3 * G) / (2 * L)
    beta = G * (G**2 - 2 * G * (2 + 3 * L) + L**2 + 10 * L + 4) / (3 * L * K**2)  # ERRATA 26
    psi = (2 * C1 * K / rG + C1**2 + C5) / L  # ERRATA 27 (C1 = mu, C5 = c5)
    return [C3, C4, C3 * (psi + alpha * C2**2 - beta * C3**2), 0], (alpha, beta, psi)


def test_section6_normal_form_126_132_errata_26_27(s6):
    nf, (alpha, beta, psi) = _normal_form_126_129()
    assert mat_equal(s6.nf, nf)
    c = s6.coefficients
    assert zero(c["alpha"] - alpha) and zero(c["beta"] - beta)
    assert zero(c["psi6_mu"] * C1 + c["psi6_mu2"] * C1**2 + c["psi6_c5"] * C5 - psi)
    assert zero(s6.P[3] - _printed_125()[3])  # the C5 row of (125) is unique and equal


def _truncate(e, eps, n):
    e = sp.expand(e)
    return sum(e.coeff(eps, j) * eps**j for j in range(n + 1))


@pytest.mark.parametrize("vals", [(sp.Rational(3, 2), sp.Rational(5, 7), sp.Rational(9, 16)),
                                  (sp.Integer(1), sp.Integer(1), sp.Rational(9, 16)),
                                  (sp.Rational(2, 3), sp.Rational(9, 4), sp.Rational(25, 36))])
def test_printed_transform_125_gives_the_normal_form(s6, vals):
    """(125) is one valid transform (ERRATA 23, 25): applied to the derived (124) it gives (126)-(129).

    Checked in exact rational arithmetic at parameter points with rational sqrt(Gamma); the derived
    P differs from (125) by an element of the kernel of the homological operator."""
    par = dict(zip((K, L, G), vals, strict=True))
    eps = sp.Symbol("eps")
    Cs = [C1, C2, C3, C4, C5]
    scale = {c: eps * c for c in Cs}

    def num(e):
        return sp.expand(sp.sympify(e).subs(par).subs(scale, simultaneous=True))

    P = [sp.Integer(0)] + [num(q) for q in _printed_125()]
    f = [sp.Integer(0)] + [sp.expand(e.subs(par)) for e in s6.cm]  # in the unscaled C
    W = {c: eps * c + q for c, q in zip(Cs, P, strict=True)}
    fw = [_truncate(e.subs(W, simultaneous=True), eps, 3) for e in f]
    DP = [[sp.diff(q, c) / eps for c in Cs] for q in P]  # dP/d(eps C)
    Cp = list(fw)
    for _ in range(3):
        Cp = [_truncate(fw[i] - sum(DP[i][j] * Cp[j] for j in range(5)), eps, 3) for i in range(5)]
    nf, _ = _normal_form_126_129()
    target = [0] + [num(e) for e in nf]
    assert all(sp.expand(a - b) == 0 for a, b in zip(Cp, target, strict=True))


def test_derived_transform_differs_from_125_by_a_kernel_element(s6):
    """P_derived - P_(125) = c (2 C2 C4 - C3^2) (C2, C3, C4, 0): 2 C2 C4 - C3^2 is invariant under the
    linear flow and (C2, C3, C4) commutes with J, so the difference is in the homological kernel."""
    diff = [sp.factor(a - b) for a, b in zip(s6.P, _printed_125(), strict=True)]
    inv = 2 * C2 * C4 - C3**2
    ratios = [sp.cancel(d / (inv * v)) for d, v in zip(diff[:3], (C2, C3, C4), strict=True)]
    assert zero(ratios[0] - ratios[1]) and zero(ratios[0] - ratios[2]) and zero(diff[3])
    assert not ratios[0].free_symbols & {C1, C2, C3, C4, C5}
    assert zero(ratios[0].subs(L, 1))  # equal for round cross-sections


def test_zeta3_rescaling_133_134_gives_135_137():
    al, be = sp.symbols("alpha beta", positive=True)
    X, Y, Z, pt = sp.symbols("x y z psi_tilde", real=True)
    assert mat_equal(sym.rescale_section6(al, be), [Y, Z, Y * (pt + X**2 - Y**2)])


def test_first_integrals_139_142_of_the_zeta3_normal_form():
    X, Y, Z, p = sp.symbols("x y z psi_tilde", real=True)
    f = sym.zeta3_rhs(p)
    R = sp.Matrix([[sp.cos(sp.sqrt(2) * X), -sp.sin(sp.sqrt(2) * X)], [sp.sin(sp.sqrt(2) * X), sp.cos(sp.sqrt(2) * X)]])
    m = R * sp.Matrix([Y**2 - X**2 + 1 - p, sp.sqrt(2) * (Z - X)])  # (139)
    I = -4 * X * Z + Y**4 + 2 * Z**2 + Y**2 * (2 * (1 - p) - 2 * X**2) + X**2 * (2 * p + X**2)  # (142)

    def along(e):
        return sum(sp.diff(e, v) * fv for v, fv in zip((X, Y, Z), f, strict=True))

    assert zero(along(m[0])) and zero(along(m[1])) and zero(along(I))
    assert zero(m[0] ** 2 + m[1] ** 2 - (1 - p) ** 2 - I)  # the two lines of (142)


def test_first_integral_109_and_orbit_111_112_errata_22():
    X, Y, a, b, p = sp.symbols("x y alpha beta psi", positive=True)
    I = (Y**2 + a / b * X**2 + (a - b * p) / b**2) * sp.exp(-b * X**2)  # (109)
    flow = [Y, X * (-p + a * X**2 + b * Y**2)]  # (105)-(106)
    assert zero(sp.diff(I, X) * flow[0] + sp.diff(I, Y) * flow[1])
    I_star = a / b**2 * sp.exp(-b * p / a)  # (111)
    assert zero(I.subs({X: sp.sqrt(p / a), Y: 0}) - I_star)
    y2 = a / b**2 * (sp.exp(b * (X**2 - p / a)) - b * X**2) + (b * p - a) / b**2  # (112), ERRATA 22
    assert zero(I.subs(Y, sp.sqrt(y2)) - I_star)
    y2_printed = a / b**2 * (sp.exp(b * (X**2 - p / a)) - X**2) + (b * p - a) / b**2
    assert not zero(I.subs(Y, sp.sqrt(y2_printed)) - I_star)


def test_heteroclinic_level_errata_29_identity():
    x1, p = sp.symbols("x1 psi_tilde", positive=True)
    t = sp.sqrt(2) * x1
    cot = (1 - p - x1**2) / t  # (144)
    Ct = 2 * x1**2 * (1 + cot**2) - (1 - p) ** 2  # (143) corrected: 1/sin^2 = 1 + cot^2
    assert zero(Ct - (x1**4 + 2 * p * x1**2))


@pytest.mark.slow
def test_higher_orders_keep_the_normal_form_structure():
    d4 = sym.derive_section4(4)
    assert zero(d4.nf[0] - y)
    assert all(m[2] == 0 and m[1] % 2 == 1 for m in d4.polys["nf"][1])  # y' = x q(mu, x^2)
    assert zero(d4.coefficients["i3"] - sym.i_coefficients(3)[2])


@pytest.mark.slow
def test_generated_module_is_up_to_date():
    from tendril import _normal_form_generated as gen

    text = sym.generate_source()
    if gen.SYMPY_VERSION != sp.__version__:
        # another SymPy may print the same expressions differently: compare the numbers instead
        ns: dict = {}
        exec(compile(text, "<regenerated>", "exec"), ns)  # noqa: S102
        args = (1.3, 0.7, 0.9)
        for name in ("section4_coefficients", "section6_coefficients"):
            new, old = ns[name](*args), getattr(gen, name)(*args)
            assert new.keys() == old.keys() and all(np.isclose(new[k], old[k], rtol=1e-12) for k in new)
        pytest.skip(f"generated with SymPy {gen.SYMPY_VERSION}, running {sp.__version__}: numbers compared only")
    assert text == sym.GENERATED_PATH.read_text(), "run `python -m tendril.symbolic` and commit the result"
