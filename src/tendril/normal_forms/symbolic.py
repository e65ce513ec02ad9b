"""SymPy derivation of the centre manifold and the normal forms of sections 4-6.

Everything is derived from the Kirchhoff right-hand side (17)-(19) with symbolic K, Lambda,
Gamma; nothing is copied from the printed results (the tests compare with them, docs/errata.md applied):

* section 4: the reduced 4-D system (85)-(88) (docs/errata.md #17), the expansion (91) of I1 in mu
  (docs/errata.md #18), the linear part (90), the Jordan basis S (93), the centre manifold H (97), the
  centre-manifold equations (98)-(104) (docs/errata.md #20, 21) and the normal-form transform (113)-(116);
* section 6: the 7-D extended system (118), S (docs/errata.md #24), H2 (123), the centre-manifold
  equations (124), the transform (125) and the normal form (126)-(132) (docs/errata.md #26, 27), and the
  rescaling (133)-(134) to the zeta^3 normal form (135)-(137).

The expansion order N (total degree in the state *and* mu) is a parameter: N = 3 is the paper's;
N = 4, 5 are cheap and show the next corrections.  Polynomials are handled as truncated power
series in a sparse ring over the field Q(K, Lambda, g) with g = sqrt(Gamma), so no expression
swells.  The homological equations are solved degree by degree; the choices that the paper leaves
open (Jordan basis, complement of the range, kernel of the transform, docs/errata.md #23) are fixed by
stated rules, see :func:`derive_section4` and :func:`derive_section6`.

This module imports SymPy and is used only by users, tests and the code generator, never by the
numerical modules: ``python -m tendril.normal_forms.symbolic`` regenerates ``_generated.py``
(``--check`` compares instead, ``--latex`` prints the results).
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import combinations_with_replacement
from pathlib import Path

import sympy as sp
from sympy import QQ
from sympy.polys.matrices import DomainMatrix
from sympy.polys.rings import PolyElement, PolyRing, ring

from .._validate import check_int

__all__ = [
    "K", "Lambda", "Gamma", "mu", "kirchhoff_rhs", "first_integrals", "reduced_system",
    "helix_branch", "i_coefficients", "derive_section4", "derive_section6", "Section4", "Section6",
    "zeta3_rhs", "rescale_section6", "generate_source", "GENERATED_PATH", "main",
]

K = sp.Symbol("K", positive=True)
Lambda = sp.Symbol("Lambda", positive=True)
Gamma = sp.Symbol("Gamma", positive=True)
mu = sp.Symbol("mu", real=True)
_g = sp.Symbol("g", positive=True)  # sqrt(Gamma) inside the derivation
_DOM = QQ.frac_field(K, Lambda, _g)

F1, F2, F3, k1, k2, k3 = STATE = sp.symbols("F1 F2 F3 kappa1 kappa2 kappa3", real=True)
I1s, I3s = sp.symbols("I_1 I_3", real=True)

GENERATED_PATH = Path(__file__).with_name("_generated.py")

#: Largest expansion orders: the derivation time grows steeply with the order (measured: section 4
#: ~3 s at order 4, ~12 s at 5, ~75 s at 6; section 6 ~7 s at 4, ~100 s at 5, over 5 minutes at 6),
#: so a larger order is refused at once instead of running for hours.
MAX_ORDER4 = 6
MAX_ORDER6 = 5


def _public(expr: sp.Expr) -> sp.Expr:
    """An expression in K, Lambda, g as A + sqrt(Gamma) B with A, B factored rational functions
    of K, Lambda, Gamma (so that sqrt(Gamma) never appears inside a factor)."""
    num, den = sp.fraction(sp.together(sp.sympify(expr)))
    parts = []
    for e in (num, den):
        pe = sp.Poly(sp.expand(e), _g)
        ev = sum((c * Gamma ** (m[0] // 2) for m, c in pe.terms() if m[0] % 2 == 0), sp.Integer(0))
        od = sum((c * Gamma ** (m[0] // 2) for m, c in pe.terms() if m[0] % 2 == 1), sp.Integer(0))
        parts.append((ev, od))
    (ne, no), (de, do) = parts
    d = sp.expand(de**2 - Gamma * do**2)
    a = sp.factor(sp.expand(ne * de - Gamma * no * do) / d)
    b = sp.factor(sp.expand(no * de - ne * do) / d)
    return a + sp.sqrt(Gamma) * b


# --------------------------------------------------------------------------- sections 2-3


def kirchhoff_rhs(Gam: sp.Expr = Gamma) -> sp.Matrix:
    """g(X) of (22) from (17)-(19) in the director frame, X = (F1, F2, F3, kappa1, kappa2, kappa3).

    F' = F x kappa and M' = M x kappa + F x e3 with M = (kappa1 - K, Lambda kappa2, Gamma kappa3)
    (intrinsic curvature (21)); the result is (26)-(31).
    """
    F = sp.Matrix([F1, F2, F3])
    kap = sp.Matrix([k1, k2, k3])
    M = sp.Matrix([k1 - K, Lambda * k2, Gam * k3])
    dF = F.cross(kap)
    dM = M.cross(kap) + F.cross(sp.Matrix([0, 0, 1]))
    return sp.Matrix([dF[0], dF[1], dF[2], dM[0], dM[1] / Lambda, dM[2] / Gam]).applyfunc(sp.expand)


def first_integrals(Gam: sp.Expr = Gamma) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(I1, I2, I3) of (23)-(25) for kappa^(u) = (K, 0, 0)."""
    I1 = k1**2 + Lambda * k2**2 + Gam * k3**2 + 2 * F3
    I2 = F1**2 + F2**2 + F3**2
    I3 = F1 * (k1 - K) + Lambda * F2 * k2 + Gam * F3 * k3
    return I1, I2, I3


def reduced_system(Gam: sp.Expr = Gamma) -> tuple[dict, list[sp.Expr]]:
    """The reduced system (85)-(88) (docs/errata.md #17): F1, F3 eliminated with I1 = I_1, I3 = I_3.

    Returns ({F1: ..., F3: ...}, [F2', kappa1', kappa2', kappa3']) in terms of F2, kappa, I_1, I_3.
    """
    I1, _, I3 = first_integrals(Gam)
    sol = sp.solve([I1 - I1s, I3 - I3s], [F1, F3], dict=True)[0]
    g = kirchhoff_rhs(Gam)
    return sol, [sp.factor(sp.together(g[i].subs(sol))) for i in (1, 3, 4, 5)]


def helix_branch(Gam: sp.Expr = Gamma) -> dict[str, sp.Expr]:
    """The asymptotic helices X+ of section 3.2 derived as equilibria of (22).

    With F2 = kappa2 = 0, kappa1 = kappa, kappa3 = tau the equilibrium conditions give F1, F3
    ((35)-(36), docs/errata.md #6); I3 = 0 gives the ellipse (50), tau^2 = kappa (K - kappa)/Gamma; then
    T^2 = I2 ((52)) and I1 ((53)) as functions of kappa.
    """
    kap, tau = sp.symbols("kappa tau", positive=True)
    g = kirchhoff_rhs(Gam)
    on = {F2: 0, k2: 0, k1: kap, k3: tau}
    sol = sp.solve([g[1].subs(on), g[4].subs(on)], [F1, F3], dict=True)[0]
    I1, I2, I3 = (sp.together(e.subs(on).subs(sol)) for e in first_integrals(Gam))
    tau2 = [r for r in sp.solve(sp.factor(I3), tau) if r != 0][0] ** 2
    sub = {tau: sp.sqrt(tau2)}
    return {
        "F1": sol[F1], "F3": sol[F3], "tau2": sp.factor(tau2),
        "T2": sp.factor(I2.subs(sub)), "I1": sp.expand(sp.simplify(I1.subs(sub))), "kappa": kap,
    }


@functools.cache
def _i_series(n: int) -> tuple[sp.Expr, ...]:
    """Coefficients (i_0, ..., i_n) of I1 = sum i_j mu^j along the helix branch, in K, Lambda, g."""
    hb = helix_branch(_g**2)
    kap = hb["kappa"]
    phi = sp.sqrt(sp.sqrt(hb["T2"]))  # phi = sqrt(T), mu = phi - K/sqrt(Gamma)
    ser = sp.series(phi, kap, 0, n + 1).removeO()
    a = [sp.simplify(ser.coeff(kap, j)) for j in range(n + 1)]
    assert sp.simplify(a[0] - K / _g) == 0
    # series reversion: kappa = sum_j c_j mu^j
    c: list[sp.Expr] = []
    for j in range(1, n + 1):
        cj = sp.Symbol("c")
        kser = sum(ci * mu ** (i + 1) for i, ci in enumerate(c)) + cj * mu**j
        lhs = sp.expand(sum(a[i] * kser**i for i in range(1, n + 1)))
        c.append(sp.solve(lhs.coeff(mu, j) - (1 if j == 1 else 0), cj)[0])
    kser = sum(ci * mu ** (i + 1) for i, ci in enumerate(c))
    I1 = sp.expand(hb["I1"].subs(kap, kser))
    return tuple(sp.factor(sp.simplify(I1.coeff(mu, j))) for j in range(n + 1))


def i_coefficients(n: int = 2) -> list[sp.Expr]:
    """[i_1, ..., i_n] of (91), I1 = 2K^2/Gamma + i_1 mu + i_2 mu^2 + ... (docs/errata.md #18)."""
    return [_public(e) for e in _i_series(n)[1:]]


# ------------------------------------------------------------ truncated power-series algebra


def _trunc(p: PolyElement, N: int) -> PolyElement:
    return p.ring.from_dict({m: c for m, c in p.items() if sum(m) <= N}) if p else p


def _homog(p: PolyElement, k: int) -> PolyElement:
    return p.ring.from_dict({m: c for m, c in p.items() if sum(m) == k}) if p else p


def _mul(a: PolyElement, b: PolyElement, N: int) -> PolyElement:
    return _trunc(a * b, N)


def _compose(p: PolyElement, subs: Sequence[PolyElement], N: int) -> PolyElement:
    """p(subs[0], subs[1], ...) truncated at total degree N (subs live in the target ring)."""
    R = subs[0].ring
    powers: list[list[PolyElement]] = [[R.one] for _ in subs]
    out = R.zero
    for m, c in p.items():
        term = R(c)
        for i, e in enumerate(m):
            while len(powers[i]) <= e:
                powers[i].append(_mul(powers[i][-1], subs[i], N))
            if e:
                term = _mul(term, powers[i][e], N)
        out += term
    return out


def _series_inverse(q: PolyElement, N: int) -> PolyElement:
    """1/q as a power series truncated at degree N (q(0) != 0)."""
    q0 = dict(q.items()).get((0,) * q.ring.ngens)
    if not q0:
        raise ValueError("series_inverse needs q(0) != 0")
    r = q.ring(-1) * (q - q0) * q.ring(1 / q0)
    out, term = q.ring.one, q.ring.one
    for _ in range(N):
        term = _mul(term, r, N)
        out += term
    return out * q.ring(1 / q0)


def _to_ring(expr: sp.Expr, R: PolyRing, N: int) -> PolyElement:
    """Taylor polynomial of a rational expression at the origin, truncated at degree N."""
    num, den = sp.fraction(sp.together(sp.expand(expr)))
    return _mul(R(sp.expand(num)), _series_inverse(R(sp.expand(den)), N), N)


def _monomials(n: int, k: int) -> list[tuple[int, ...]]:
    out = []
    for combo in combinations_with_replacement(range(n), k):
        e = [0] * n
        for i in combo:
            e[i] += 1
        out.append(tuple(e))
    return sorted(out, reverse=True)


def _linear_part(field: Sequence[PolyElement]) -> sp.Matrix:
    n = field[0].ring.ngens
    A = sp.zeros(len(field), n)
    for i, f in enumerate(field):
        d = dict(f.items())
        for j in range(n):
            e = tuple(1 if t == j else 0 for t in range(n))
            A[i, j] = _DOM.to_sympy(d.get(e, _DOM.zero))
    return A


def _linear_substitution(field: Sequence[PolyElement], S: sp.Matrix, R: PolyRing, N: int) -> list[PolyElement]:
    """g(Y) = S^{-1} f(S Y) in the ring R of Y."""
    Y = R.gens
    X = [sum((R(_DOM.from_sympy(S[i, j])) * Y[j] for j in range(S.shape[1]) if S[i, j] != 0), R.zero)
         for i in range(S.shape[0])]
    fx = [_compose(f, X, N) for f in field]
    Si = S.inv()
    return [sum((R(_DOM.from_sympy(Si[i, j])) * fx[j] for j in range(len(fx)) if Si[i, j] != 0), R.zero)
            for i in range(len(fx))]


def _chain_basis(A: sp.Matrix, head: sp.Matrix, length: int, free: Sequence[int]) -> list[sp.Matrix]:
    """Jordan chain head = A v_2, v_2 = A v_3, ...: [head, v_2, ..., v_length], each v solving
    A v = previous with the components ``free`` set to zero (the stated normalisation)."""
    chain = [head]
    for _ in range(length - 1):
        v = sp.Matrix(sp.symbols(f"v0:{A.shape[0]}"))
        eqs = list(A * v - chain[-1]) + [v[i] for i in free]
        sol = sp.solve(eqs, list(v), dict=True)
        if len(sol) != 1 or any(s.free_symbols & set(v) for s in sol[0].values()):
            raise RuntimeError("Jordan chain vector is not unique under the normalisation")
        chain.append(v.subs(sol[0]).applyfunc(sp.factor))
    return chain


def _eigvec(A: sp.Matrix, lam: sp.Expr, norm_index: int) -> sp.Matrix:
    """Eigenvector of A for lam with component norm_index = 1."""
    ns = (A - lam * sp.eye(A.shape[0])).applyfunc(sp.simplify).nullspace()
    if len(ns) != 1:
        raise RuntimeError(f"eigenvalue {lam} is not simple")
    v = ns[0] / ns[0][norm_index]
    return v.applyfunc(sp.simplify)


# ----------------------------------------------------------------- centre manifold, normal form


def _derivation(h: PolyElement, J: sp.Matrix, idx: Sequence[int]) -> PolyElement:
    """D h = grad h . (J w), w = the gens idx of h's ring (J acts on those)."""
    R = h.ring
    gens = [R.gens[i] for i in idx]
    out = R.zero
    for a, i in enumerate(idx):
        Jw = sum((R(_DOM.from_sympy(J[a, b])) * gens[b] for b in range(len(idx)) if J[a, b] != 0), R.zero)
        if Jw:
            out += h.diff(R.gens[i]) * Jw
    return out


def _center_manifold(field: list[PolyElement], W: Sequence[int], Z: Sequence[int], J1: sp.Matrix,
                     lam: Sequence[sp.Expr], N: int) -> tuple[list[PolyElement], list[PolyElement]]:
    """H(W) through degree N-1 and the reduced field on Z = H(W) through degree N.

    Solves the invariance equation DH(W) W' = Z' degree by degree: (D - lambda_j) h_j = r_j with
    D the derivation along J1 W (nilpotent) and lambda_j != 0 the diagonal J2, so
    h_j = -sum_n D^n r_j / lambda_j^(n+1).
    """
    R = field[0].ring
    H = [R.zero for _ in Z]

    def substituted(Hc: list[PolyElement], deg: int) -> list[PolyElement]:
        subs = list(R.gens)
        for j, zi in enumerate(Z):
            subs[zi] = Hc[j]
        return [_compose(f, subs, deg) for f in field]

    for k in range(2, N):
        G = substituted(H, k)
        for j, zi in enumerate(Z):
            lhs = sum((_mul(H[j].diff(R.gens[wi]), G[wi], k) for wi in W), R.zero)
            r = _homog(G[zi] - lhs, k)
            h, term = R.zero, r
            for n in range(k * len(W) + 1):
                if not term:
                    break
                h -= term * R(1 / _DOM.from_sympy(lam[j] ** (n + 1)))
                term = _derivation(term, J1, W)
            H[j] = H[j] + h
    G = substituted(H, N)
    return H, [G[wi] for wi in W]


def _transformed(field: list[PolyElement], P: list[PolyElement], W: Sequence[int], N: int) -> list[PolyElement]:
    """C' for W = C + P(C): (I + DP)^{-1} f(C + P(C)), truncated at degree N (field on W)."""
    R = field[0].ring
    subs = list(R.gens)
    for a, wi in enumerate(W):
        subs[wi] = R.gens[wi] + P[a]
    v = [_compose(field[a], subs, N) for a in range(len(W))]
    w = list(v)
    for _ in range(N):
        w = [v[a] - sum((_mul(P[a].diff(R.gens[wi]), w[b], N) for b, wi in enumerate(W)), R.zero)
             for a in range(len(W))]
    return w


def _qq_solve_setup(M: list[list], rows: int, row_order: Sequence[int],
                    col_order: Sequence[int]) -> tuple[list[int], list[int], DomainMatrix]:
    """Complement and basic columns for M p + E n = r (see :func:`_normal_form`); M over QQ.

    Returns the complement rows, the basic P columns and the inverse of [M_basic | E_complement]
    over the coefficient field."""
    ncol = len(M[0]) if M else 0
    Mt = DomainMatrix([[M[r][c] for r in row_order] for c in range(ncol)], (ncol, rows), QQ)
    _, piv_rows = Mt.rref()
    eliminable = {row_order[i] for i in piv_rows}
    complement = [r for r in range(rows) if r not in eliminable]
    Mc = DomainMatrix([[M[r][c] for c in col_order] for r in range(rows)], (rows, ncol), QQ)
    _, piv_cols = Mc.rref()
    basic = [col_order[i] for i in piv_cols]
    B = DomainMatrix([[M[r][c] for c in basic] + [QQ(1 if r == n else 0) for n in complement]
                      for r in range(rows)], (rows, rows), QQ)
    return complement, basic, B.inv().convert_to(_DOM)


def _normal_form(field: list[PolyElement], W: Sequence[int], J1: sp.Matrix, N: int, *, fixed: Sequence[int],
                 elim_key: Callable, use_key: Callable) -> tuple[list[PolyElement], list[PolyElement]]:
    """Near-identity transform W = C + P(C) (degrees 2..N) and the normal form C' = J1 C + N(C).

    At each degree k, L(P_k) + N_k = R_k with L(P) = DP J1 C - J1 P.  The normal-form terms N_k
    lie in the complement of range(L) spanned by the (component, monomial) pairs that are least
    preferred for elimination (``elim_key``, ascending = eliminated first); P_k uses the columns
    first in ``use_key`` order, the others of ker L are set to zero.  Components in ``fixed``
    (the parameters) are not transformed.
    """
    R = field[0].ring
    nW = len(W)
    comps = [a for a in range(nW) if a not in fixed]
    P = [R.zero for _ in W]
    NF: list[PolyElement] = [R.zero for _ in W]
    for k in range(2, N + 1):
        T = _transformed(field, P, W, k)
        mons = [m for m in _monomials(R.ngens, k) if all(m[i] == 0 for i in range(R.ngens) if i not in W)]
        V = [(a, m) for a in comps for m in mons]
        index = {v: i for i, v in enumerate(V)}
        M = [[QQ.zero] * len(V) for _ in V]
        for col, (c, m) in enumerate(V):
            mono = R.from_dict({m: _DOM.one})
            for mm, coef in _derivation(mono, J1, W).items():
                M[index[(c, mm)]][col] += QQ.from_sympy(_DOM.to_sympy(coef))
            for r in comps:
                if J1[r, c] != 0:
                    M[index[(r, m)]][col] -= QQ.from_sympy(sp.nsimplify(J1[r, c]))
        row_order = sorted(range(len(V)), key=lambda i: elim_key(*V[i]))
        col_order = sorted(range(len(V)), key=lambda i: use_key(*V[i]))
        complement, basic, Binv = _qq_solve_setup(M, len(V), row_order, col_order)
        rhs = [dict(T[a].items()).get(m, _DOM.zero) for (a, m) in V]
        if any(dict(T[a].items()) and _homog(T[a], k) for a in fixed):
            raise RuntimeError("a parameter component acquired a nonlinear term")
        sol = Binv * DomainMatrix([[c] for c in rhs], (len(V), 1), _DOM)
        vals = [sol[i, 0].element for i in range(len(V))]
        for i, col in enumerate(basic):
            c, m = V[col]
            if vals[i]:
                P[c] = P[c] + R.from_dict({m: vals[i]})
        for i, row in enumerate(complement):
            a, m = V[row]
            v = vals[len(basic) + i]
            if v:
                NF[a] = NF[a] + R.from_dict({m: v})
    T = _transformed(field, P, W, N)
    for a in range(nW):
        lin = _homog(T[a], 1)
        if T[a] - lin != NF[a]:
            raise RuntimeError("normal-form transform failed its own check")
        NF[a] = T[a]
    return P, NF


Poly = dict[tuple[int, ...], sp.Expr]


def _poly_dict(p: PolyElement, keep: Sequence[int]) -> Poly:
    """A ring polynomial as {exponents of the gens ``keep``: public coefficient}."""
    return {tuple(m[i] for i in keep): _public(_DOM.to_sympy(c)) for m, c in sorted(p.items(), reverse=True)}


def _poly_expr(p: Poly, names: Sequence[sp.Symbol]) -> sp.Expr:
    return sp.Add(*[c * sp.Mul(*[n**e for n, e in zip(names, m, strict=True)]) for m, c in p.items()])


def _coeff(p: PolyElement, m: tuple[int, ...]) -> sp.Expr:
    return _public(_DOM.to_sympy(dict(p.items()).get(m, _DOM.zero)))


# ------------------------------------------------------------------------------ the results


@dataclass(frozen=True)
class _Derivation:
    """Common part of :class:`Section4` and :class:`Section6`.

    ``polys`` holds the polynomial results as {exponents: coefficient} dicts (coefficients are
    SymPy expressions in K, Lambda, Gamma); ``variables`` names the exponents' variables for each
    key.  The properties give the same results as SymPy expressions.
    """

    order: int
    A: sp.Matrix
    S: sp.Matrix
    J: sp.Matrix
    polys: dict[str, tuple[Poly, ...]]
    variables: dict[str, tuple[sp.Symbol, ...]]
    coefficients: dict[str, sp.Expr]

    def _expr(self, key: str) -> tuple[sp.Expr, ...]:
        return tuple(_poly_expr(p, self.variables[key]) for p in self.polys[key])

    @property
    def field(self) -> tuple[sp.Expr, ...]:
        """The extended system whose linear part is A (truncated at ``order``)."""
        return self._expr("field")

    @property
    def H(self) -> tuple[sp.Expr, ...]:
        """The hyperbolic coordinates on the centre manifold, through degree order-1."""
        return self._expr("H")

    @property
    def cm(self) -> tuple[sp.Expr, ...]:
        """The centre-manifold equations (non-parameter components), through degree ``order``."""
        return self._expr("cm")

    @property
    def P(self) -> tuple[sp.Expr, ...]:
        """The near-identity transform W = C + P(C) (non-parameter components)."""
        return self._expr("P")

    @property
    def nf(self) -> tuple[sp.Expr, ...]:
        """The normal form C' (non-parameter components)."""
        return self._expr("nf")


x, y = sp.symbols("x y", real=True)
_Y4 = sp.symbols("y1:6", real=True)


class Section4(_Derivation):
    """Section 4 at expansion order ``order``.

    ``A`` (90) and ``S``, ``J`` (93) act on X = (F2, kappa1, kappa2, kappa3, mu); ``field`` is
    (85)-(88) with I3 = 0 and I1 = 2K^2/Gamma + sum i_j mu^j, expanded; ``H`` = [y4, y5]
    ((97) + higher), ``cm`` = [x', y'] ((98)-(99)), ``P`` = [P_x, P_y] ((114)) and ``nf`` =
    [x', y'] ((115)-(116)) are polynomials in (mu, x, y), x = y2 = C2, y = y3 = C3.
    ``coefficients``: i1, i2, ... (91) and alpha1, beta1, alpha2, beta2, psi_mu, psi_mu2 (100)-(104)
    (docs/errata.md #20, 21) and nf_alpha, nf_psi_mu, nf_psi_mu2 of (116).
    """

    def latex(self) -> dict[str, str]:
        """LaTeX of the main results, keyed by the paper's equation numbers."""
        i = [v for k, v in self.coefficients.items() if k[0] == "i"]
        return _latex_dict({
            "(90) A": self.A, "(93) S": self.S, "(93) J": self.J,
            "(91) I_1": 2 * K**2 / Gamma + sum(c * mu ** (j + 1) for j, c in enumerate(i)),
            "(97) H": sp.Matrix(self.H), "(98) x'": self.cm[0], "(99) y'": self.cm[1],
            "(114) P": sp.Matrix([0, *self.P]), "(115) x'": self.nf[0], "(116) y'": self.nf[1],
            **self.coefficients,
        })


@functools.cache
def derive_section4(order: int = 3) -> Section4:
    """Section 4 from (26)-(31): reduction with I1, I3, centre manifold and normal form.

    Normalisations: S has columns e_mu, v2 = e_kappa3, v3 with A v3 = v2 and no kappa3 or mu
    component, and the eigenvectors of -+K/sqrt(Gamma) with kappa1 = 1 (this is (93)). The normal
    form keeps in y' only terms free of y (the complement of the range of the homological operator
    with y-rich terms eliminated first), and the transform has no monomial free of x = C2 where
    the kernel allows (this reproduces (114); docs/errata.md #23).
    """
    order = check_int("order", order, lo=2, hi=MAX_ORDER4, why=" (see MAX_ORDER4: the time grows steeply)")
    g = _g
    _, red = reduced_system(g**2)
    ii = _i_series(order - 1)
    I1 = sum(ii[j] * mu**j for j in range(order))
    X5 = (F2, k1, k2, k3, mu)
    R5, *_ = ring(list(X5), _DOM)
    field = [_to_ring(e.subs({I3s: 0, I1s: I1}), R5, order) for e in red] + [R5.zero]
    A = _linear_part(field)
    e_k3 = sp.Matrix([0, 0, 0, 1, 0])
    _, v3 = _chain_basis(A, e_k3, 2, free=(3, 4))
    vm, vp = _eigvec(A, -K / g, 1), _eigvec(A, K / g, 1)
    S = sp.Matrix.hstack(sp.Matrix([0, 0, 0, 0, 1]), e_k3, v3, vm, vp)
    J = (S.inv() * A * S).applyfunc(sp.simplify)
    RY, *_ = ring(list(_Y4), _DOM)
    gY = _linear_substitution(field, S, RY, order)
    W, Z = (0, 1, 2), (3, 4)
    J1 = J[:3, :3]
    H, cm = _center_manifold(gY, W, Z, J1, [J[3, 3], J[4, 4]], order)
    P, nf = _normal_form(
        cm, W, J1, order, fixed=(0,),
        elim_key=lambda a, m: (a != 1, -m[2], m),
        use_key=lambda a, m: (m[1] == 0, a, m),
    )
    coeffs = {f"i{j}": _public(ii[j]) for j in range(1, order)}
    coeffs.update({
        "alpha1": -_coeff(cm[1], (0, 2, 1, 0, 0)), "beta1": -_coeff(cm[1], (0, 0, 3, 0, 0)),
        "alpha2": _coeff(cm[2], (0, 3, 0, 0, 0)), "beta2": _coeff(cm[2], (0, 1, 2, 0, 0)),
        "psi_mu": -_coeff(cm[2], (1, 1, 0, 0, 0)), "psi_mu2": -_coeff(cm[2], (2, 1, 0, 0, 0)),
        "nf_alpha": _coeff(nf[2], (0, 3, 0, 0, 0)), "nf_psi_mu": -_coeff(nf[2], (1, 1, 0, 0, 0)),
        "nf_psi_mu2": -_coeff(nf[2], (2, 1, 0, 0, 0)),
    })
    keep = (0, 1, 2)
    polys = {
        "field": tuple(_poly_dict(f, range(5)) for f in field),
        "H": tuple(_poly_dict(h, keep) for h in H), "cm": tuple(_poly_dict(f, keep) for f in cm[1:]),
        "P": tuple(_poly_dict(q, keep) for q in P[1:]), "nf": tuple(_poly_dict(f, keep) for f in nf[1:]),
    }
    W3 = (mu, x, y)
    return Section4(
        order=order, A=A.applyfunc(_public), S=S.applyfunc(_public), J=J.applyfunc(_public), polys=polys,
        variables={"field": X5, "H": W3, "cm": W3, "P": W3, "nf": W3}, coefficients=coeffs,
    )


C1, C2, C3, C4, C5 = _C = sp.symbols("C1:6", real=True)
_Y7 = sp.symbols("y1:8", real=True)
Ft3 = sp.Symbol("Ft3", real=True)  # F3 - phi^2


class Section6(_Derivation):
    """Section 6 at expansion order ``order``.

    ``field`` is the extended system (118) in X = (F1, F2, Ft3 = F3 - phi^2, kappa1, kappa2,
    kappa3, mu); ``A``, ``S`` (docs/errata.md #24), ``J`` (120); ``H`` = [y6, y7] ((123) + higher),
    ``cm`` = [y2', ..., y5'] ((124)), ``P`` = [P2, ..., P5] ((125)) and ``nf`` = [C2', ..., C5']
    ((126)-(129)) are polynomials in (C1 = mu, C2, ..., C5).  ``coefficients``: alpha, beta and
    psi = psi6_mu mu + psi6_mu2 mu^2 + psi6_c5 c5 of (130)-(132) (docs/errata.md #26, 27).
    """

    def latex(self) -> dict[str, str]:
        """LaTeX of the main results, keyed by the paper's equation numbers."""
        return _latex_dict({
            "(118) A": self.A, "docs/errata.md #24 S": self.S, "(120) J": self.J, "(123) H": sp.Matrix(self.H),
            "(124) W'": sp.Matrix(self.cm), "(125) P": sp.Matrix([0, *self.P]),
            "(126)-(129) C'": sp.Matrix(self.nf), **self.coefficients,
        })


@functools.cache
def derive_section6(order: int = 3) -> Section6:
    """Section 6 from (26)-(31) without the first integrals: the 7-D extended system.

    Normalisations: the chain v2 = (F1 = K, kappa3 = 1) in ker A, v3, v4 with A v3 = v2,
    A v4 = v3 and no kappa3, Ft3 or mu component, v5 = e_Ft3, eigenvectors with kappa1 = 1 (this is
    docs/errata.md #24). The normal form eliminates everything from the C2, C3, C5 equations and keeps in
    C4' the terms with the lowest powers of C4, then of C3 ((128)); the transform uses monomials
    containing C2 first (its degree-3 part then differs from the printed (125) by an element of
    the kernel of the homological operator, docs/errata.md #23).
    """
    order = check_int("order", order, lo=2, hi=MAX_ORDER6, why=" (see MAX_ORDER6: the time grows steeply)")
    g = _g
    phi2 = (K / g + mu) ** 2
    gx = kirchhoff_rhs(g**2).subs(F3, Ft3 + phi2)
    X7 = (F1, F2, Ft3, k1, k2, k3, mu)
    R7, *_ = ring(list(X7), _DOM)
    field = [_trunc(R7(sp.expand(e)), order) for e in gx] + [R7.zero]
    A = _linear_part(field)
    v2 = sp.Matrix([K, 0, 0, 0, 0, 1, 0])
    if (A * v2).applyfunc(sp.simplify) != sp.zeros(7, 1):
        raise RuntimeError("(F1 = K, kappa3 = 1) is not in the kernel of A")
    _, v3, v4 = _chain_basis(A, v2, 3, free=(2, 5, 6))
    vm, vp = _eigvec(A, -K / g, 3), _eigvec(A, K / g, 3)
    S = sp.Matrix.hstack(sp.Matrix([0] * 6 + [1]), v2, v3, v4, sp.Matrix([0, 0, 1, 0, 0, 0, 0]), vm, vp)
    J = (S.inv() * A * S).applyfunc(sp.simplify)
    RY, *_ = ring(list(_Y7), _DOM)
    gY = _linear_substitution(field, S, RY, order)
    W, Z = (0, 1, 2, 3, 4), (5, 6)
    J1 = J[:5, :5]
    H, cm = _center_manifold(gY, W, Z, J1, [J[5, 5], J[6, 6]], order)
    P, nf = _normal_form(
        cm, W, J1, order, fixed=(0,),
        elim_key=lambda a, m: (a == 3, -m[3], -m[2], m),
        use_key=lambda a, m: (m[1] == 0, a, m),
    )
    coeffs = {
        "alpha": _coeff(nf[3], (0, 2, 1, 0, 0, 0, 0)), "beta": -_coeff(nf[3], (0, 0, 3, 0, 0, 0, 0)),
        "psi6_mu": _coeff(nf[3], (1, 0, 1, 0, 0, 0, 0)), "psi6_mu2": _coeff(nf[3], (2, 0, 1, 0, 0, 0, 0)),
        "psi6_c5": _coeff(nf[3], (0, 0, 1, 0, 1, 0, 0)),
    }
    keep = (0, 1, 2, 3, 4)
    polys = {
        "field": tuple(_poly_dict(f, range(7)) for f in field),
        "H": tuple(_poly_dict(h, keep) for h in H), "cm": tuple(_poly_dict(f, keep) for f in cm[1:]),
        "P": tuple(_poly_dict(q, keep) for q in P[1:]), "nf": tuple(_poly_dict(f, keep) for f in nf[1:]),
    }
    return Section6(
        order=order, A=A.applyfunc(_public), S=S.applyfunc(_public), J=J.applyfunc(_public), polys=polys,
        variables={"field": X7, "H": _C, "cm": _C, "P": _C, "nf": _C}, coefficients=coeffs,
    )


def zeta3_rhs(psi_tilde: sp.Expr) -> sp.Matrix:
    """The zeta^3 normal form (135)-(137) in (x, y, z)."""
    X, Y, Zs = sp.symbols("x y z", real=True)
    return sp.Matrix([Y, Zs, Y * (psi_tilde + X**2 - Y**2)])


def rescale_section6(alpha: sp.Expr, beta: sp.Expr) -> sp.Matrix:
    """Apply (133)-(134) to C2' = C3, C3' = C4, C4' = C3 (psi + alpha C2^2 - beta C3^2).

    Returns (dx/dt, dy/dt, dz/dt) in terms of x, y, z and psi_tilde = beta psi / alpha; with
    alpha, beta > 0 it simplifies to (135)-(137).
    """
    X, Y, Zs, pt = sp.symbols("x y z psi_tilde", real=True)
    c2, c3, c4 = X / sp.sqrt(beta), sp.sqrt(alpha) * Y / beta, alpha * Zs / beta ** sp.Rational(3, 2)
    dsdt = sp.sqrt(beta / alpha)
    rhs = [c3, c4, c3 * (alpha * pt / beta + alpha * c2**2 - beta * c3**2)]
    scale = [1 / sp.sqrt(beta), sp.sqrt(alpha) / beta, alpha / beta ** sp.Rational(3, 2)]
    return sp.Matrix([sp.simplify(dsdt * r / s) for r, s in zip(rhs, scale, strict=True)])


def _latex_dict(items: dict) -> dict[str, str]:
    return {k: sp.latex(v) for k, v in items.items()}


# ------------------------------------------------------------------------------- code generator

SECTION4_ORDERS = (3, 4, 5)
SECTION6_ORDERS = (3, 4)

_HEADER = '''\
# Generated by `python -m tendril.normal_forms.symbolic` from the SymPy derivation in tendril/normal_forms/symbolic.py
# (SymPy {version}).  Do not edit by hand: tests/test_symbolic.py checks that regenerating gives
# exactly this text.
"""Normal-form coefficients and polynomials of sections 4 and 6 as plain NumPy functions.

Every function takes the scaled rod parameters K, Lambda, Gamma (floats or NumPy arrays).
Polynomials are dicts {{exponents: coefficient}}: section 4 in the variables (mu, x, y) with
x = y2 = C2, y = y3 = C3 (eqs. (93), (113)); section 6 in (C1 = mu, C2, C3, C4, C5)
(eqs. (119), (125)).  See tendril.normal_forms.symbolic for the derivation and the normalisations.
"""

from numpy import sqrt

SYMPY_VERSION = "{version}"
SECTION4_ORDERS = {orders4}
SECTION6_ORDERS = {orders6}
'''


def _code(expr: sp.Expr) -> str:
    return sp.sstr(expr)


def _emit_polys(lines: list[str], name: str, doc: str, groups: dict[str, Sequence[Poly]]) -> None:
    lines += ["", "", f"def {name}(K, Lambda, Gamma):", f'    """{doc}"""', "    return {"]
    for key, polys in groups.items():
        lines.append(f'        "{key}": [')
        for p in polys:
            terms = [(m, _code(c)) for m, c in p.items()]
            if not terms:
                lines.append("            {},")
                continue
            lines.append("            {")
            lines += [f"                {m!r}: {c}," for m, c in terms]
            lines.append("            },")
        lines.append("        ],")
    lines.append("    }")


def _emit_matrix(lines: list[str], name: str, doc: str, S: sp.Matrix) -> None:
    lines += ["", "", f"def {name}(K, Lambda, Gamma):", f'    """{doc}"""', "    return ["]
    for i in range(S.shape[0]):
        lines.append("        [" + ", ".join(_code(S[i, j]) for j in range(S.shape[1])) + "],")
    lines.append("    ]")


def _emit_dict(lines: list[str], name: str, doc: str, items: dict[str, sp.Expr]) -> None:
    lines += ["", "", f"def {name}(K, Lambda, Gamma):", f'    """{doc}"""', "    return {"]
    lines += [f'        "{k}": {_code(v)},' for k, v in items.items()]
    lines.append("    }")


def generate_source() -> str:
    """The text of ``_generated.py`` (derives every order in SECTION4/6_ORDERS)."""
    s4 = {n: derive_section4(n) for n in SECTION4_ORDERS}
    s6 = {n: derive_section6(n) for n in SECTION6_ORDERS}
    lines = [_HEADER.format(version=sp.__version__, orders4=SECTION4_ORDERS, orders6=SECTION6_ORDERS).rstrip("\n")]
    d3, e3 = s4[3], s6[3]
    i_all = {k: v for k, v in s4[max(SECTION4_ORDERS)].coefficients.items() if k[0] == "i"}
    coeffs4 = {**i_all, **{k: v for k, v in d3.coefficients.items() if k[0] != "i"}}
    _emit_dict(lines, "section4_coefficients",
               "Section 4 at order 3: i_j of (91) (docs/errata.md #18; i3, i4 the next terms), (100)-(104) with "
               "psi = psi_mu mu + psi_mu2 mu^2 (docs/errata.md #20), and the normal form (116) (nf_*).", coeffs4)
    _emit_dict(lines, "section6_coefficients",
               "Section 6 at order 3: alpha (130), beta (131, docs/errata.md #26) and psi = psi6_mu mu + psi6_mu2 mu^2 "
               "+ psi6_c5 c5 (132, docs/errata.md #27).", e3.coefficients)
    _emit_matrix(lines, "section4_basis", "S of (93): X = S Y, X = (F2, kappa1, kappa2, kappa3, mu).", d3.S)
    _emit_matrix(lines, "section6_basis",
                 "S of section 6 (docs/errata.md #24): X = S Y, X = (F1, F2, F3 - phi^2, kappa1, kappa2, kappa3, mu).", e3.S)
    for n, d in s4.items():
        _emit_polys(lines, f"section4_order{n}",
                    f"Section 4 at order {n} in (mu, x, y): H = [y4, y5] ((97) + higher), cm = [x', y'] "
                    "(98)-(99), P = [P_x, P_y] (114), nf = [x', y'] (115)-(116).",
                    {k: d.polys[k] for k in ("H", "cm", "P", "nf")})
    for n, e in s6.items():
        _emit_polys(lines, f"section6_order{n}",
                    f"Section 6 at order {n} in (C1, ..., C5): H = [y6, y7] ((123) + higher), cm = [y2', ..., y5'] "
                    "(124), P = [P2, ..., P5] (125), nf = [C2', ..., C5'] (126)-(129).",
                    {k: e.polys[k] for k in ("H", "cm", "P", "nf")})
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m tendril.normal_forms.symbolic [--check] [--latex] [--order N]``."""
    p = argparse.ArgumentParser(prog="python -m tendril.normal_forms.symbolic", description=__doc__.split("\n")[0])
    p.add_argument("--check", action="store_true", help="compare with the committed file instead of writing")
    p.add_argument("--latex", action="store_true", help="print the LaTeX of the results instead")
    p.add_argument("--order", type=int, default=3, help="expansion order for --latex (default 3)")
    a = p.parse_args(argv)
    if a.latex:
        for title, d in (("Section 4", derive_section4(a.order)), ("Section 6", derive_section6(a.order))):
            print(f"% {title}, order {a.order}")
            for k, v in d.latex().items():
                print(f"% {k}\n{v}\n")
        return 0
    text = generate_source()
    if a.check:
        same = GENERATED_PATH.exists() and GENERATED_PATH.read_text() == text
        print(f"{GENERATED_PATH.name}: {'up to date' if same else 'OUT OF DATE'}")
        return 0 if same else 1
    from .._io import write_text_atomic

    write_text_atomic(GENERATED_PATH, text)
    print(f"wrote {GENERATED_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
