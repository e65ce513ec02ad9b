"""``tendril helix``: the asymptotic helices of a perversion at a tension."""

from __future__ import annotations

import argparse

from ..helices import T_star, asymptotic_helix
from .common import add_material_options, add_rod_options, emit, rod_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("helix", help="asymptotic helices X+- at a tension (eqs. (50)-(57))",
                       description="Asymptotic helices of a perversion at tension T (scaled units).")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--tension", type=float,
                   help="T in (0, K^2/Gamma) (N with SI input); default K^2/(2 Gamma)")
    g.add_argument("--mu", type=float, help="mu = sqrt(T) - K/sqrt(Gamma) in (-K/sqrt(Gamma), 0)")
    g.add_argument("--kappa", type=float, help="asymptotic curvature in (0, K)")
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    si = rod.scales is not None
    tension = args.tension
    if args.mu is None and args.kappa is None and tension is None:
        tension = 0.5 * rod.critical_tension
    elif si and tension is not None:
        tension = rod.scales.from_si(tension, "force")
    h = asymptotic_helix(rod, tension, kappa=args.kappa, mu=args.mu)
    rows = {
        "tension T": h.tension, "mu": h.mu, "curvature kappa": h.curvature, "torsion tau": h.torsion,
        "gamma": h.gamma, "radius": h.radius, "pitch": h.pitch, "handedness (X+)": h.handedness,
        "state X+": h.state, "force at +inf": h.force, "moment at +inf": h.moment,
        "invariants I1,I2,I3": h.invariants, "spectrum": h.spectrum, "rates": list(h.rates),
        "eigenvalues": [complex(z) for z in h.eigenvalues], "T_star": T_star(rod),
        "critical tension K^2/Gamma": rod.critical_tension,
    }
    if si:
        rows |= {"tension T (N)": rod.si(h.tension, "force"), "radius (m)": rod.si(h.radius, "length"),
                 "pitch (m)": rod.si(h.pitch, "length"), "critical tension (N)": rod.si(rod.critical_tension, "force")}
    emit(args, f"Asymptotic helix of a perversion (K={rod.K:g}, Lambda={rod.Lambda:.6g}, Gamma={rod.Gamma:.6g})", rows)
    return 0
