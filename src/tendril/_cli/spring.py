"""``tendril spring``: the perversion spring (59)-(64) and the helical spring (66)-(71)."""

from __future__ import annotations

import argparse
import math

from .._validate import ParameterError, check_real
from ..helices import springs
from ..model.rod import Rod
from .common import Q, add_material_options, add_rod_options, emit, rod_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("spring", help="spring laws of perverted and helical rods (section 3.3)",
                       description="Tension for a given extension of a perversion spring (59)-(64) or, "
                       "with --tau0, of a helical spring (66)-(71).  The extension d is that of one unstressed "
                       "turn (arclength 2 pi/K); a cord of n turns stretches n d, so its spring constant is "
                       "(dT/dd)/n.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--extension", type=float,
                   help="axial separation d of points one unstressed turn apart (m with SI input)")
    g.add_argument("--fraction", type=float, help="fractional extension delta in [0, 1) (eqs. (63), (67))")
    g.add_argument("--tension", type=float, help="tension T (N with SI input): print the extension")
    p.add_argument("--tau0", type=float, default=0.0,
                   help="intrinsic twist > 0: helical spring (66)-(71) instead of the perversion spring")
    add_rod_options(p)
    add_material_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    scales = rod.scales
    if args.tau0:
        if scales is not None:
            raise ParameterError("--tau0 with SI material input is not supported; use scaled units")
        return _helical(args, rod)
    turn = 2 * math.pi / rod.K
    if args.tension is not None:
        T = scales.from_si(args.tension, "force") if scales is not None else args.tension
        d = springs.perversion_spring_extension(rod, T)
    else:
        if args.extension is not None:
            d = scales.from_si(args.extension, "length") if scales is not None else args.extension
        else:
            d = check_real("--fraction", args.fraction, lo=0.0, hi=1.0, lo_closed=True, hi_closed=True) * turn
        T = springs.perversion_spring_tension(rod, d)
    k = springs.perversion_hooke_constant(rod)
    rows = [Q("extension", d), Q("fraction", d / turn), Q("T", T), Q("stiffness", k, label="spring constant dT/dd "
                                                                        "(Hooke, d -> 0)"),
            Q("hooke_tension", k * d), Q("hooke_h", rod.Gamma * rod.K**2, kind="force")]
    emit(args, "Perversion spring (eqs. (59)-(64)), one unstressed turn", rows, rod=rod)
    return 0


def _helical(args: argparse.Namespace, rod: Rod) -> int:
    if args.tension is not None:
        T = args.tension
        delta = springs.helical_spring_extension(rod, T)
    else:
        if args.extension is not None:
            raise ParameterError("the helical spring takes --fraction delta in [delta0, 1) or --tension")
        delta = args.fraction
        T = springs.helical_spring_tension(rod, delta)
    emit(args, "Helical spring (eqs. (66)-(71))", [
        Q("fraction", delta, label="fraction delta"), Q("rest_fraction", springs.helical_rest_fraction(rod)),
        Q("T", T), Q("hooke_delta", springs.helical_hooke_constant(rod), kind="force")], rod=rod)
    return 0
