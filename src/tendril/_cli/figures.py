"""``tendril figures``: every figure of the paper with computed content, as PNG, PDF and CSV."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from .._validate import ParameterError
from ..model.rod import Rod
from .common import (
    add_material_options,
    add_tension_options,
    check_out_path,
    default_text,
    print_table,
    progress_bar,
    rod_from_args,
    tension_choice,
)

if TYPE_CHECKING:  # tendril.figures needs matplotlib: imported only when the command runs
    from ..figures import FigureResult


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("figures", help="reproduce the paper's figures (PNG, PDF and CSV data)",
                       description="Compute and draw the figures of the paper that show computed content "
                       "(Figs. 1-2, 8-9, 11-22) with the parameters of their captions; each figNN is written "
                       "as PNG, vector PDF and the plotted data as CSV.  With a material (--E --poisson "
                       "--wire-diameter --curvature) instead: that rod in SI units, rod.png (helices, spring, "
                       "self-contact, perversion width against tension) and perversion.png at the tension "
                       "of --tension/--mu/--kappa.")
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument("--only", help="comma-separated figure numbers, e.g. 13,21 (default: all)")
    p.add_argument("--quick", action="store_true", help="reduced grids (a fast check, not for print)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_material_options(p)
    add_tension_options(p)
    p.set_defaults(func=run)


def _parse_only(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        nums = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:  # also int() of a number too long to convert
        raise ParameterError(f"--only = {text!r} is not a comma-separated list of figure numbers") from None
    if not nums:
        raise ParameterError("--only is empty; give figure numbers such as 13,21")
    return nums


def run(args: argparse.Namespace) -> int:
    check_out_path("--out", args.out)
    if any(getattr(args, k) is not None for k in ("E", "poisson", "wire_diameter", "section", "curvature")):
        return _material(args, rod_from_args(args))
    if any(getattr(args, k) is not None for k in ("tension", "mu", "kappa")):
        raise ParameterError("--tension, --mu and --kappa go with a material (--E --poisson --wire-diameter "
                             "--curvature); the paper's figures use the tensions of their captions")
    only = _parse_only(args.only)
    import matplotlib

    matplotlib.use("Agg")  # files only, never a window
    from ..figures import FigureUnavailable, make_figures

    with progress_bar("figures", quiet=args.quiet) as update:
        def progress(i: int, n: int, number: int, result: FigureResult | Exception | None) -> None:
            update(i, n, f"fig {number}" + (" ..." if result is None else ""))

        results = make_figures(args.out, only, quick=args.quick, progress=progress)
    missing = [k for k, r in results.items() if isinstance(r, FigureUnavailable)]
    rows = [(k, f"not made: {r}", "") if isinstance(r, FigureUnavailable) else
            (k, f"{r.png.name}, {r.pdf.name}, {r.csv.name}", f"{r.seconds:.1f}") for k, r in sorted(results.items())]
    print_table(f"wrote {len(results) - len(missing)} figures to {args.out} (PNG, PDF, CSV each)",
                ("figure", "files", "time"), rows, units=("", "", "s"))
    return 1 if missing else 0


def _material(args: argparse.Namespace, rod: Rod) -> int:
    """The figures of one rod from material data: rod.png/.pdf/.csv and perversion.png/.pdf."""
    if args.only is not None:
        raise ParameterError("--only selects the paper's figures; with a material the command draws rod.png and "
                             "perversion.png")
    import matplotlib

    matplotlib.use("Agg")
    from ..figures import perversion_picture
    from ..figures.perversions import rod_figure
    from ..orbits.perversion import solve_perversion

    sc = rod.scales
    assert sc is not None
    with progress_bar("figures", quiet=args.quiet) as update:
        update(0, 2, "rod")
        res = rod_figure(rod, args.out, quick=args.quick)
        update(1, 2, "perversion")
        pv = solve_perversion(rod, **tension_choice(args, rod))
        pictures = perversion_picture(pv, args.out, diameter=sc.from_si(sc.section.diameter, "length"))
        update(2, 2, "")
    T = rod.si(pv.tension, "force")
    print_table(f"wrote the figures of the rod to {args.out} (perversion at T = {T:.6g} N{default_text(args)})",
                ("figure", "files", "time"),
                [("rod", f"{res.png.name}, {res.pdf.name}, {res.csv.name}", f"{res.seconds:.1f}"),
                 ("perversion", ", ".join(p.name for p in pictures), "")], units=("", "", "s"))
    return 0
