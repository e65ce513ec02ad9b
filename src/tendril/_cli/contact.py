"""``tendril contact``: self-contact limits of the asymptotic helices (section 3.4)."""

from __future__ import annotations

import argparse

from .._validate import ParameterError
from ..helices import contact
from .common import Q, add_material_options, add_rod_options, emit, rod_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("contact", help="self-contact limit of the asymptotic helices (section 3.4)",
                       description="Tightest admissible asymptotic helix and smallest tension for a rod "
                       "of diameter D (Figs. 13-14, docs/errata.md item 16).")
    p.add_argument("--diameter", type=float,
                   help="rod diameter D (scaled; m with SI input, default the wire diameter)")
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    scales = rod.scales
    if args.diameter is None:
        if scales is None:
            raise ParameterError("--diameter is required (scaled units, D > 0) unless SI material input is given")
        D = scales.from_si(scales.section.diameter, "length")
    else:
        D = scales.from_si(args.diameter, "length") if scales is not None else args.diameter
    lim = contact.self_contact_limit(rod, D)
    opt = contact.optimal_helix(D)
    rows = [Q("D", D), Q("kappa_max", lim.kappa_max), Q("tau_at_kappa_max", lim.tau), Q("tension_min", lim.tension_min),
            Q("active", lim.active), Q("D0", contact.critical_diameter(rod)), Q("optimal_kappa", opt.kappa),
            Q("optimal_tau", opt.tau), Q("pitch_over_radius", opt.pitch_over_radius)]
    emit(args, "Self-contact limit of the asymptotic helices (section 3.4)", rows, rod=rod)
    return 0
