"""``tendril connections``: symmetric heteroclinic or homoclinic connections at a tension."""

from __future__ import annotations

import argparse

from .._version import __version__
from ..helices.equilibria import asymptotic_helix
from ..orbits.connections import KINDS, find_connections
from .common import (
    Q,
    add_material_options,
    add_rod_options,
    add_tension_options,
    default_text,
    display,
    keyed_json,
    print_json,
    print_table,
    rod_from_args,
    tension_choice,
)
from .common import format_value as fmt


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "connections", help="further connections at a tension: heteroclinic (R1) or homoclinic (R2)",
        description="Symmetric connections leaving the helix X+ at tension T, classified by crossing, "
                    "handedness reversals, loops and self-intersection (scaled or SI units).")
    add_tension_options(p)
    p.add_argument("--kind", choices=KINDS, default="heteroclinic",
                   help="heteroclinic X+ -> X- (default) or homoclinic X+ -> X+")
    p.add_argument("--max-crossings", type=int, default=3, help="largest crossing index of the centre (default 3)")
    p.add_argument("--n-labels", type=int, default=720, help="orbits in the coarse scan (default 720)")
    p.add_argument("--resolution", type=float, default=1e-5, help="finest label spacing (default 1e-5)")
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    h = asymptotic_helix(rod, **tension_choice(args, rod))
    found = find_connections(rod, h.tension, args.kind, args.max_crossings, n_labels=args.n_labels,
                             resolution=args.resolution)
    if args.json:
        params = [Q("K", rod.K), Q("Lambda", rod.Lambda), Q("Gamma", rod.Gamma), Q("T", h.tension), Q("mu", h.mu),
                  Q("kappa", h.curvature)]
        out = {"tendril_version": __version__,
               "parameters": keyed_json(params, rod, {"kind": args.kind, "max_crossings": args.max_crossings,
                                                      "n_labels": args.n_labels, "resolution": args.resolution}),
               "connections": [c.to_dict(contact=True) for c in found]}
        print_json(out)
        return 0
    T, Tu = display(h.tension, "force", rod)
    k, ku = display(h.curvature, "curvature", rod)
    c_unit = display(1.0, "curvature", rod)[1]
    title = (f"{len(found)} {args.kind} connections within {args.max_crossings} crossings at T = {fmt(T)} {Tu}"
             f"{default_text(args)} (mu = {h.mu:.6g}, kappa = {fmt(k)} {ku}; K={rod.K:g}, Lambda={rod.Lambda:.6g}, "
             f"Gamma={rod.Gamma:.6g})")
    cols = ("crossing", "F3(0)/T", "label", "reversals", "loops", "max curv.", "self-int.", "drift", "residual")
    units = ("", "", "rad", "", "", c_unit, "", "", "")
    rows = []
    for c in found:
        d = c.diagnostics
        rows.append((c.crossing, f"{c.centre[2] / c.tension:+.6f}", f"{c.label:.8f}", c.reversals, c.loops,
                     fmt(display(c.max_curvature, "curvature", rod)[0]), "yes" if c.self_intersecting else "no",
                     f"{d.first_integral_drift:.1e}", f"{max(d.residual, d.symmetry_residual):.1e}"))
    print_table(title, cols, rows, units=units)
    return 0
