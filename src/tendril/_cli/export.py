"""``tendril export``: a perversion (or its asymptotic helix) as a 3-D file: VTK polyline or tube mesh."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from .._validate import ParameterError, check_int, check_real, check_size
from ..geometry.export import FORMATS, export_obj, export_stl, export_vtp
from ..geometry.frame import default_half_length, rod_shape
from ..geometry.mesh import MAX_SIDES, MAX_VERTICES, tube_mesh
from ..geometry.thickness import max_diameter
from ..model.rod import Rod
from ..orbits.base import RodOrbit
from ..orbits.helix import HelixOrbit
from .common import add_rod_options, add_tension_options, check_out_path, emit, rod_from_args, tension_choice


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="write the 3-D rod as .vtp (ParaView) or a tube mesh .obj/.stl",
                       description="Write a perversion (or, with --helix, its asymptotic helix) as a VTK "
                                   "PolyData polyline with radius, curvature and twist as point data, or as "
                                   "a tube mesh of diameter D (OBJ for Blender, STL for 3-D printing).")
    add_tension_options(p, default="K^2/(2 Gamma)")
    p.add_argument("--diameter", type=float, required=True, help="rod diameter D > 0 (tube radius D/2)")
    p.add_argument("--out", required=True, help="output file")
    p.add_argument("--format", choices=FORMATS, help="file format (default: from the --out suffix)")
    p.add_argument("--length", type=float,
                   help="arclength of the exported piece, centred on the perversion (default: its core "
                        "plus three helix turns each way)")
    p.add_argument("--helix", action="store_true", help="export the asymptotic helix X+ instead of the perversion")
    p.add_argument("--sides", type=int, default=16, help=f"mesh vertices per ring, 3 to {MAX_SIDES} (default 16)")
    p.add_argument("--rings-per-length", type=float, default=8.0,
                   help="mesh rings (or .vtp points, x2.5) per unit arclength (default 8)")
    p.add_argument("--frame", choices=("rmf", "directors"), default="rmf",
                   help="cross-section frame of the mesh: rotation-minimising (default) or the material directors")
    p.add_argument("--no-caps", action="store_true", help="leave the tube ends open")
    add_rod_options(p)
    p.set_defaults(func=run)


def _orbit(rod: Rod, args: argparse.Namespace) -> RodOrbit:
    if args.helix:
        return HelixOrbit(rod, **tension_choice(args, rod))
    try:
        from ..orbits.perversion import solve_perversion
    except ImportError:
        raise ParameterError("the perversion solver (tendril.perversion) is not available in this "
                             "installation; use --helix to export the asymptotic helix") from None
    return solve_perversion(rod, **tension_choice(args, rod))


def _check_vertices(length: float, per: float, per_ring: int, fmt: str) -> None:
    """The points (.vtp) or mesh vertices of an export of ``length`` at ``per`` rings per unit length."""
    n = (math.ceil(length * per) + 1) * per_ring
    what = "--length x --rings-per-length" + ("" if fmt == "vtp" else " x --sides")
    check_size(what, n, MAX_VERTICES, "a shorter --length or fewer rings" + ("" if fmt == "vtp" else " or sides"))


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    D = check_real("diameter", args.diameter, lo=0.0)
    out = check_out_path("--out", args.out)
    fmt = args.format or Path(out).suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise ParameterError(f"format = {fmt!r} is not known (from --out {out!r}); choose one of "
                             f"{', '.join(FORMATS)} with --format")
    suffix = Path(out).suffix.lstrip(".").lower()
    if args.format and suffix in FORMATS and suffix != fmt:
        raise ParameterError(f"--format = {fmt!r} does not match the --out suffix {suffix!r}; use one of them")
    rpl = check_real("rings-per-length", args.rings_per_length, lo=0.0, hi=1000.0, hi_closed=True)
    sides = check_int("sides", args.sides, lo=3, hi=MAX_SIDES)
    per = 2.5 * rpl if fmt == "vtp" else rpl
    per_ring = 1 if fmt == "vtp" else sides
    if args.length is None:
        s_range = None
    else:  # the size is known before any work: check it first
        half = 0.5 * check_real("length", args.length, lo=1e-3, hi=1e5, lo_closed=True, hi_closed=True)
        s_range = (-half, half)
        _check_vertices(2 * half, per, per_ring, fmt)
    orbit = _orbit(rod, args)
    if s_range is None:
        half = default_half_length(orbit)
        _check_vertices(2 * half, per, per_ring, fmt)
        s_range = (-half, half)
    thick = max_diameter(orbit, s_range)
    lo, hi = thick.s_range
    n = max(int(np.ceil((hi - lo) * per)), 1) + 1
    s = np.linspace(lo, hi, n)
    shape = rod_shape(orbit, s)
    rows = {"file": args.out, "format": fmt, "object": "helix" if args.helix else "perversion",
            "tension T": orbit.helix.tension, "asymptotic curvature": orbit.helix.curvature,
            "arclength range": [lo, hi], "diameter D": D, "max admissible diameter": thick.diameter,
            "limited by": thick.active, "first contact at s": [thick.s1, thick.s2]}
    if fmt == "vtp":
        export_vtp(shape, args.out, diameter=D)
        rows["points"] = shape.s.size
    else:
        mesh = tube_mesh(shape, D, sides=sides, caps=not args.no_caps, frame=args.frame)
        (export_obj if fmt == "obj" else export_stl)(mesh, args.out)
        rows["vertices"], rows["triangles"] = mesh.vertices.shape[0], mesh.faces.shape[0]
    rows["axial length"] = shape.axial_length
    rows["frame orthonormality error"] = shape.orthonormality_error
    rows["moment drift"] = shape.moment_drift
    if D > thick.diameter:
        rows["warning"] = (f"D = {D:.6g} exceeds the largest admissible diameter {thick.diameter:.6g}: "
                           "the rod overlaps itself" + (" (its centerline passes through itself)"
                                                        if thick.diameter <= 1e-7 else ""))
    emit(args, f"Exported {rows['object']} to {args.out}", rows)
    return 0
