"""``tendril helix``: the asymptotic helices of a perversion at a tension."""

from __future__ import annotations

import argparse

from ..helices.equilibria import T_star, asymptotic_helix
from .common import (
    Q,
    add_material_options,
    add_rod_options,
    add_tension_options,
    default_text,
    emit,
    rod_from_args,
    tension_choice,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("helix", help="asymptotic helices X+- at a tension (eqs. (50)-(57))",
                       description="Asymptotic helices of a perversion at tension T (scaled or SI units).")
    add_tension_options(p)
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    h = asymptotic_helix(rod, **tension_choice(args, rod))
    rows = [
        Q("T", h.tension), Q("mu", h.mu), Q("kappa", h.curvature), Q("tau", h.torsion), Q("gamma", h.gamma),
        Q("radius", h.radius), Q("pitch", h.pitch), Q("handedness", h.handedness),
        Q("state", h.state, label="state X+ (F, kappa)"), Q("force", h.force), Q("moment", h.moment),
        Q("invariants", h.invariants), Q("spectrum", h.spectrum), Q("rates", list(h.rates)),
        Q("eigenvalues", [complex(z) for z in h.eigenvalues]), Q("T_star", T_star(rod)),
        Q("critical_tension", rod.critical_tension),
    ]
    emit(args, f"Asymptotic helix of a perversion{default_text(args)} (K={rod.K:g}, Lambda={rod.Lambda:.6g}, "
         f"Gamma={rod.Gamma:.6g})", rows, rod=rod)
    return 0
