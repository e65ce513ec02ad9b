"""``tendril helix``: the asymptotic helices of a perversion at a tension."""

from __future__ import annotations

import argparse

from ..helices.equilibria import T_star, asymptotic_helix
from .common import (
    add_material_options,
    add_rod_options,
    add_tension_options,
    emit,
    rod_from_args,
    tension_choice,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("helix", help="asymptotic helices X+- at a tension (eqs. (50)-(57))",
                       description="Asymptotic helices of a perversion at tension T (scaled units).")
    add_tension_options(p, default="K^2/(2 Gamma) (N with SI input)")
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    si = rod.scales is not None
    choice = tension_choice(args, rod)
    if rod.scales is not None and args.tension is not None:
        choice["tension"] = rod.scales.from_si(args.tension, "force")
    h = asymptotic_helix(rod, **choice)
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
