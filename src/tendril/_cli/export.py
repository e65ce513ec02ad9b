"""``tendril export``: a perversion (or its asymptotic helix) as a 3-D file: VTK polyline or tube mesh."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from .._validate import ParameterError, check_int, check_real, check_size
from ..geometry.export import FORMATS, export_obj, export_stl, export_vtp, export_vtu
from ..geometry.frame import default_half_length, rod_shape
from ..geometry.mesh import MAX_SIDES, MAX_VERTICES, tube_mesh
from ..geometry.thickness import max_diameter
from ..model.rod import Rod
from ..orbits.base import RodOrbit
from ..orbits.helix import HelixOrbit
from .common import (
    Q,
    add_material_options,
    add_rod_options,
    add_tension_options,
    check_out_path,
    default_text,
    emit,
    rod_from_args,
    tension_choice,
)

#: the length unit of the written file -> its size in metres (None: the rod's own unit)
UNITS = {"model": None, "m": 1.0, "mm": 1e-3}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="write the 3-D rod as .vtp/.vtu (ParaView) or a tube mesh .obj/.stl",
                       description="Write a perversion (or, with --helix, its asymptotic helix) as a VTK "
                                   "polyline (.vtp PolyData, .vtu by meshio) with radius, curvature and twist as "
                                   "point data, or as a tube mesh of diameter D (OBJ for Blender, STL for 3-D "
                                   "printing).  A diameter at which the rod would overlap itself is refused "
                                   "(exit 2) unless --force.")
    add_tension_options(p)
    p.add_argument("--diameter", type=float,
                   help="rod diameter D > 0 (tube radius D/2); m with SI input (default there: the wire's)")
    p.add_argument("--out", required=True, help="output file")
    p.add_argument("--format", choices=FORMATS, help="file format (default: from the --out suffix)")
    p.add_argument("--length", type=float,
                   help="arclength of the exported piece in scaled units L (also with SI input), centred on the "
                        "perversion (default: its core plus three helix turns each way)")
    p.add_argument("--helix", action="store_true", help="export the asymptotic helix X+ instead of the perversion")
    p.add_argument("--sides", type=int, default=16, help=f"mesh vertices per ring, 3 to {MAX_SIDES} (default 16)")
    p.add_argument("--rings-per-length", type=float, default=8.0,
                   help="mesh rings (or .vtp/.vtu points, x2.5) per unit L of arclength (default 8)")
    p.add_argument("--frame", choices=("rmf", "directors"), default="rmf",
                   help="cross-section frame of the mesh: rotation-minimising (default) or the material directors")
    p.add_argument("--no-caps", action="store_true", help="leave the tube ends open")
    p.add_argument("--units", choices=tuple(UNITS), default="model",
                   help="length unit of the file: the rod's own (default; m with SI input), m or mm (slicers "
                        "expect mm; both need SI input)")
    p.add_argument("--force", action="store_true",
                   help="write the file even if D exceeds the largest admissible diameter (the rod overlaps itself)")
    add_rod_options(p)
    add_material_options(p)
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


def _diameter(rod: Rod, args: argparse.Namespace) -> float:
    """--diameter in the rod's units (from m with SI input; the wire's diameter by default there)."""
    sc = rod.scales
    if args.diameter is None:
        if sc is None:
            raise ParameterError("--diameter is required (scaled units, D > 0) unless SI material input is given")
        return sc.from_si(sc.section.diameter, "length")
    D = check_real("diameter", args.diameter, lo=0.0)
    return D if sc is None else sc.from_si(D, "length")


def _length_scale(rod: Rod, units: str) -> float:
    """Factor from the rod's length unit to the file's (--units)."""
    metres = UNITS[units]
    if metres is None:
        return 1.0 if rod.scales is None else rod.scales.length_m
    if rod.scales is None:
        raise ParameterError(f"--units {units} needs SI material input (--E --poisson --wire-diameter --curvature); "
                             "in scaled units the length unit is the rod's own (--units model)")
    return rod.scales.length_m / metres


def run(args: argparse.Namespace) -> int:
    rod = rod_from_args(args)
    D = _diameter(rod, args)
    out = check_out_path("--out", args.out)
    fmt = args.format or Path(out).suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise ParameterError(f"format = {fmt!r} is not known (from --out {out!r}); choose one of "
                             f"{', '.join(FORMATS)} with --format")
    suffix = Path(out).suffix.lstrip(".").lower()
    if args.format and suffix in FORMATS and suffix != fmt:
        raise ParameterError(f"--format = {fmt!r} does not match the --out suffix {suffix!r}; use one of them")
    scale = _length_scale(rod, args.units)
    rpl = check_real("rings-per-length", args.rings_per_length, lo=0.0, hi=1000.0, hi_closed=True)
    sides = check_int("sides", args.sides, lo=3, hi=MAX_SIDES)
    vtk = fmt in ("vtp", "vtu")
    per = 2.5 * rpl if vtk else rpl
    per_ring = 1 if vtk else sides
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
    if D > thick.diameter and not args.force:
        raise ParameterError(f"--diameter = {_si_length(rod, D)} exceeds the largest admissible diameter "
                             f"{_si_length(rod, thick.diameter)} ({thick.active}): the rod would overlap itself"
                             + (" (its centerline passes through itself)" if thick.diameter <= 1e-7 else "")
                             + "; give a smaller --diameter, another tension, or --force to write it anyway")
    lo, hi = thick.s_range
    n = max(int(np.ceil((hi - lo) * per)), 1) + 1
    s = np.linspace(lo, hi, n)
    shape = rod_shape(orbit, s)
    unit = {"model": "the rod's length unit" if rod.scales is None else "m", "m": "m", "mm": "mm"}[args.units]
    rows = [Q("file", args.out), Q("format", fmt), Q("units", unit, label="length unit of the file"),
            Q("object", "helix" if args.helix else "perversion"), Q("T", orbit.helix.tension),
            Q("kappa", orbit.helix.curvature), Q("s_range", [lo, hi], kind="length", label="arclength range"),
            Q("D", D), Q("max_diameter", thick.diameter), Q("active", thick.active, label="limited by"),
            Q("contact_s", [thick.s1, thick.s2], kind="length", label="first contact at s")]
    if vtk:
        (export_vtp if fmt == "vtp" else export_vtu)(shape, args.out, diameter=D, length_scale=scale)
        rows.append(Q("points", shape.s.size))
    else:
        mesh = tube_mesh(shape, D, sides=sides, caps=not args.no_caps, frame=args.frame)
        (export_obj if fmt == "obj" else export_stl)(mesh, args.out, length_scale=scale)
        rows += [Q("vertices", mesh.vertices.shape[0]), Q("triangles", mesh.faces.shape[0])]
    rows += [Q("axial_length", shape.axial_length, kind="length", label="axial length"),
             Q("orthonormality_error", shape.orthonormality_error, label="frame orthonormality error"),
             Q("moment_drift", shape.moment_drift, label="moment drift")]
    if D > thick.diameter:
        rows.append(Q("warning", "written with --force: D exceeds the largest admissible diameter; the rod "
                                 "overlaps itself"))
    emit(args, f"Exported {'helix' if args.helix else 'perversion'}{default_text(args)} to {args.out}", rows, rod=rod)
    return 0


def _si_length(rod: Rod, x: float) -> str:
    return f"{x:.6g}" if rod.scales is None else f"{rod.si(x, 'length'):.6g} m"
