"""``tendril sweep KIND``: parameter sweeps (Dask -> xarray/Zarr) and ``tendril sweep plot``: phase
diagrams from a stored sweep.  tendril.sweep (Dask, xarray, Zarr) is imported inside the commands,
not when the CLI starts.

Input is in the paper's scaled units only: the grid axes are the dimensionless rod parameters
Gamma and Lambda, which the SI material options would fix to one value (a round wire has
Lambda = 1 and Gamma = 1/(1 + poisson)).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from typing import Any

from .._io import atomic_path
from .._validate import ParameterError
from ..orbits.perversion import METHODS
from .common import Q, emit

GRID_HELP = "start:stop:count (evenly spaced, both ends) or a comma list"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="parameter sweeps on Dask, stored as xarray/Zarr; phase diagrams",
                       description="Sweeps over rod parameters, computed on a Dask cluster (or in this process) and "
                       "written chunk by chunk to a Zarr store; a killed sweep is finished by running the same "
                       "command again.  'tendril sweep plot STORE --var NAME' draws a phase diagram.")
    kinds = p.add_subparsers(dest="sweep_kind", metavar="KIND", parser_class=type(p))
    kinds.required = True
    fam = kinds.add_parser("family", help="perversion families over (Gamma, Lambda), continued in tension",
                           description="One perversion family per (Gamma, Lambda) point (section 7): --n members with "
                           "asymptotic curvatures evenly spaced in [0.02 K, 0.98 K], or the given --tension values.")
    _grid_options(fam, "tensions of the members instead of --n, each < K^2/Gamma for every Gamma")
    fam.add_argument("--n", type=int, help="members per family (default 200)")
    fam.add_argument("--method", choices=METHODS, default="auto", help="solver (default auto)")
    fam.add_argument("--tol", type=float, default=1e-10, help="target accuracy of each orbit (default 1e-10)")
    hel = kinds.add_parser("helix", help="asymptotic helices, T*, self-contact limits over (Gamma, Lambda, T, D)",
                           description="Asymptotic helices at the tensions T (eqs. (50)-(57)), T* (docs/errata.md item 9) and the "
                           "self-contact limits at the diameters D (section 3.4) of every rod of the grid.")
    _grid_options(hel, "tensions T (points with T >= K^2/Gamma are recorded as OUT_OF_RANGE)", tension_required=True)
    hel.add_argument("--diameter", required=True, help=f"rod diameters D in 1/K: {GRID_HELP}")
    for q in (fam, hel):
        q.set_defaults(func=run)
    pl = kinds.add_parser("plot", help="a phase diagram from a sweep store",
                          description="A colour map of one variable of a stored sweep over Gamma and its second axis "
                          "(figures.phase.plot_map).")
    pl.add_argument("store", help="the sweep's Zarr store (the --out of 'tendril sweep KIND')")
    pl.add_argument("--var", required=True, help="the variable, e.g. width, length_excess, T_star_over_Tc, tension_min")
    pl.add_argument("--Lambda", type=float, help="draw at the Lambda of the grid nearest this (default the middle)")
    pl.add_argument("--relative", action="store_true", help="tension axis as T/Tc, Tc = K^2/Gamma")
    pl.add_argument("--log", action="store_true", help="logarithmic colour scale")
    pl.add_argument("--out", required=True, metavar="FILE", help="the figure (.png, .pdf or .svg)")
    pl.set_defaults(func=run_plot)


def _grid_options(p: argparse.ArgumentParser, tension_help: str, *, tension_required: bool = False) -> None:
    p.add_argument("--Gamma", required=True, help=f"Gamma values in (0, 4/3): {GRID_HELP}")
    p.add_argument("--Lambda", required=True, help=f"Lambda values > 0: {GRID_HELP}")
    p.add_argument("--tension", required=tension_required, help=f"{tension_help}: {GRID_HELP}")
    p.add_argument("--K", type=float, default=1.0, help="intrinsic curvature K > 0 (default 1)")
    p.add_argument("--chunks", default=None, help="block size: N for every chunked axis or 'Gamma=4,Lambda=2'")
    p.add_argument("--scheduler", default="local",
                   help="'local' (default: a Dask LocalCluster on 127.0.0.1, a process per CPU), 'serial' "
                   "(this process) or a scheduler address tcp://host:port")
    p.add_argument("--out", required=True, metavar="STORE", help="the Zarr store to write (a folder, e.g. sweep.zarr)")
    p.add_argument("--netcdf", metavar="FILE", help="also export the dataset as netCDF-4 (h5netcdf)")
    p.add_argument("--no-resume", action="store_true", help="replace an existing store of a sweep instead of resuming it")
    p.add_argument("--quiet", action="store_true", help="no progress bar, dashboard address or warm-up times")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _chunks(text: str | None) -> int | dict[str, int] | None:
    if text is None:
        return None
    try:
        if "=" not in text:
            return int(text)
        return {k.strip(): int(v) for k, v in (item.split("=") for item in text.split(",") if item.strip())}
    except ValueError:
        raise ParameterError(f"--chunks = {text!r} is not N or 'Gamma=4,Lambda=2' (whole numbers >= 1)") from None


def run(args: argparse.Namespace) -> int:
    from ..sweep import sweep, to_netcdf

    kind = args.sweep_kind
    grid = {"Gamma": args.Gamma, "Lambda": args.Lambda}
    options: dict[str, Any] = {"K": args.K}
    if args.tension is not None:
        grid["T"] = args.tension
    if kind == "family":
        options |= {"n": args.n, "method": args.method, "tol": args.tol}
    else:
        grid["D"] = args.diameter
    if args.netcdf is not None and not args.netcdf.lower().endswith(".nc"):
        raise ParameterError(f"--netcdf = {args.netcdf!r} must end in .nc")
    scheduler = None if args.scheduler == "local" else args.scheduler
    t0 = time.perf_counter()
    try:
        ds = sweep(kind, grid, scheduler=scheduler, chunks=_chunks(args.chunks), store=args.out,
                   resume=not args.no_resume, progress=not args.quiet, **options)
    except KeyboardInterrupt:
        print(f"tendril sweep: interrupted; the finished chunks are in {args.out}: run the same command again to "
              "compute the rest", file=sys.stderr)
        return 130
    statuses = [s for s in ds.data_vars if str(s).endswith("status")]
    names = ds["status"].attrs["flag_meanings"].split()
    rows = [Q("kind", kind), Q("store", args.out), Q("dimensions", dict(ds.sizes)),
            Q("time_s", time.perf_counter() - t0)]
    for s in statuses:
        counts = Counter(names[int(c)] for c in ds[s].values.ravel())
        rows.append(Q(f"{s}_counts", dict(sorted(counts.items())), label=f"{s} counts"))
    if args.netcdf is not None:
        rows.append(Q("netcdf", to_netcdf(ds, args.netcdf)))
    axes = ", ".join(f"{d} = {_span(ds[d].values)}" for d in ds.sizes if d in ds.coords)
    emit(args, f"Sweep {kind!r} over {axes} (K={args.K:g}; scaled units)", rows)
    return 0


def _span(values: Any) -> str:
    """The swept values of one axis, as 'a ... b (n values)' or the single value."""
    v = [float(x) for x in values]
    return f"{v[0]:.6g}" if len(v) == 1 else f"{min(v):.6g} ... {max(v):.6g} ({len(v)} values)"


def run_plot(args: argparse.Namespace) -> int:
    from ..figures.phase import plot_map
    from ..sweep import open_sweep

    ext = args.out.lower().rpartition(".")[2]
    if ext not in ("png", "pdf", "svg"):
        raise ParameterError(f"--out = {args.out!r} must end in .png, .pdf or .svg")
    from matplotlib.figure import Figure

    ds = open_sweep(args.store).load()
    fig = Figure(figsize=(5.0, 3.8), layout="constrained")
    plot_map(ds, args.var, Lambda=args.Lambda, relative=args.relative, log=args.log, ax=fig.add_subplot())
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, format=ext, dpi=150)
    print(args.out)
    return 0
