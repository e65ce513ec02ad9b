"""``tendril normal-form``: centre-manifold and normal-form coefficients (sections 4-6)."""

from __future__ import annotations

import argparse

from .._validate import ParameterError, check_int
from ..normal_forms import _generated as gen
from ..normal_forms.reduction import approximate_perversion, normal_form_coefficients
from ..normal_forms.zeta3 import PSI_TILDE_MIN, heteroclinic_level
from .common import add_rod_options, emit, rod_from_args

#: --latex orders: the derivation takes ~2 s at order 2-3 and ~10 s at order 4, but ~100 s at order 5 and
#: more than 5 minutes at order 6 (sections 4 and 6 together, measured on one core)
LATEX_ORDERS = (2, 4)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("normal-form", help="centre-manifold and normal-form coefficients (sections 4-6)",
                       description="Coefficients of the centre-manifold equations (98)-(104), the normal forms "
                       "(115)-(116) and (126)-(132) (errata applied), and with --order the normal-form "
                       "polynomials at that order; --latex prints the symbolic results (needs SymPy).")
    p.add_argument("--order", type=int, default=3,
                   help=f"expansion order: {', '.join(map(str, gen.SECTION4_ORDERS))} from the generated code "
                   f"(default 3, the paper's); with --latex {LATEX_ORDERS[0]} to {LATEX_ORDERS[1]}")
    p.add_argument("--mu", type=float, default=None,
                   help="also give psi, psi~ and the normal-form helix at mu = sqrt(T) - K/sqrt(Gamma) < 0")
    p.add_argument("--latex", action="store_true", help="print the symbolic results as LaTeX (SymPy)")
    add_rod_options(p)
    p.set_defaults(func=run)


def _poly_text(poly: dict, names: tuple[str, ...]) -> dict[str, float]:
    out = {}
    for exps, c in poly.items():
        mono = "*".join(f"{n}^{e}" if e > 1 else n for n, e in zip(names, exps, strict=True) if e) or "1"
        out[mono] = float(c)
    return out


def run(args: argparse.Namespace) -> int:
    if args.latex:
        return _latex(args)
    rod = rod_from_args(args)
    c = normal_form_coefficients(rod)
    if args.order not in gen.SECTION4_ORDERS:
        raise ParameterError(f"--order = {args.order} is not generated; valid: "
                             f"{', '.join(map(str, gen.SECTION4_ORDERS))} ({LATEX_ORDERS[0]} to {LATEX_ORDERS[1]} "
                             "with --latex)")
    rows: dict = {
        "i1 (91)": c.i1, "i2 (91)": c.i2, "i3, i4 (next terms)": [c.i3, c.i4],
        "alpha1 (100)": c.alpha1, "beta1 (101)": c.beta1, "alpha2 (103)": c.alpha2, "beta2 (104)": c.beta2,
        "psi (102) = a mu + b mu^2: [a, b]": [c.psi_mu, c.psi_mu2],
        "alpha (130)": c.alpha, "beta (131)": c.beta,
        "psi6 (132) = a mu + b mu^2 + c c5: [a, b, c]": [c.psi6_mu, c.psi6_mu2, c.psi6_c5],
    }
    polys = getattr(gen, f"section4_order{args.order}")(rod.K, rod.Lambda, rod.Gamma)
    rows[f"order-{args.order} normal form y' (section 4)"] = _poly_text(polys["nf"][1], ("mu", "x", "y"))
    if args.order in gen.SECTION6_ORDERS:
        p6 = getattr(gen, f"section6_order{args.order}")(rod.K, rod.Lambda, rod.Gamma)
        rows[f"order-{args.order} normal form C4' (section 6)"] = _poly_text(p6["nf"][2], ("C1", "C2", "C3", "C4", "C5"))
    if args.mu is not None:
        a = approximate_perversion(rod, mu=args.mu, order=args.order)
        pt = float(c.psi_tilde(args.mu))
        rows |= {"mu": args.mu, "tension T": a.tension, "psi(mu)": float(c.psi(args.mu)),
                 "psi~(mu) (134)": pt, "normal-form x* = kappa3": a.x_star,
                 "mapped fixed point X+": a.fixed_point, "exact helix X+": a.helix.state,
                 "torsion error": a.diagnostics.torsion_error, "curvature error": a.diagnostics.curvature_error}
        if PSI_TILDE_MIN < pt < 0:
            x1, Ct = heteroclinic_level(pt)
            rows |= {"heteroclinic x1 (144)": x1, "heteroclinic C~ (143)": Ct}
    emit(args, f"Normal forms (K={rod.K:g}, Lambda={rod.Lambda:g}, Gamma={rod.Gamma:g}, order {args.order})", rows)
    return 0


def _latex(args: argparse.Namespace) -> int:
    check_int("--order", args.order, lo=LATEX_ORDERS[0], hi=LATEX_ORDERS[1],
              why=" with --latex (the symbolic derivation takes ~10 s at order 4, ~100 s at 5 and minutes beyond; "
                  "from Python, tendril.normal_forms.symbolic.derive_section4 goes to order 6, derive_section6 to 5)")
    try:
        from ..normal_forms import symbolic
    except ImportError as e:
        raise ParameterError(f"--latex needs SymPy ({e}); pip install 'tendril-rods[symbolic]'") from None
    rows: dict[str, str] = {}
    for sec, d in (("section 4", symbolic.derive_section4(args.order)), ("section 6", symbolic.derive_section6(args.order))):
        rows |= {f"{sec} {k}": v for k, v in d.latex().items()}
    emit(args, f"Normal forms, symbolic K, Lambda, Gamma, order {args.order} (LaTeX)", rows)
    return 0
