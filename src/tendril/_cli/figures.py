"""``tendril figures``: every figure of the paper with computed content, as PNG, PDF and CSV."""

from __future__ import annotations

import argparse
import sys
import time
from typing import TYPE_CHECKING

from .._validate import ParameterError
from .common import check_out_path

if TYPE_CHECKING:  # tendril.figures needs matplotlib: imported only when the command runs
    from ..figures import FigureResult


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("figures", help="reproduce the paper's figures (PNG, PDF and CSV data)",
                       description="Compute and draw the figures of the paper that show computed content "
                       "(Figs. 1-2, 8-9, 11-22) with the parameters of their captions; each figNN is written "
                       "as PNG, vector PDF and the plotted data as CSV.")
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument("--only", help="comma-separated figure numbers, e.g. 13,21 (default: all)")
    p.add_argument("--quick", action="store_true", help="reduced grids (a fast check, not for print)")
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


class _Progress:
    """One stderr line per figure (a bar redrawn in place when stderr is a terminal)."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.t0 = time.perf_counter()

    def __call__(self, i: int, n: int, number: int, result: FigureResult | Exception | None) -> None:
        bar = "#" * round(20 * i / n) + "-" * (20 - round(20 * i / n))
        elapsed = time.perf_counter() - self.t0
        if result is None:
            msg = f"[{bar}] {i}/{n} fig {number} ..."
        elif isinstance(result, Exception):
            msg = f"[{bar}] {i}/{n} fig {number} skipped: {result}"
        else:
            msg = f"[{bar}] {i}/{n} fig {number} done in {result.seconds:.1f} s"
        line = f"tendril figures: {msg} ({elapsed:.0f} s)"
        if self.tty and result is None:
            sys.stderr.write("\r\033[K" + line)
        else:
            sys.stderr.write(("\r\033[K" if self.tty else "") + line + "\n")
        sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    check_out_path("--out", args.out)
    only = _parse_only(args.only)
    import matplotlib

    matplotlib.use("Agg")  # files only, never a window
    from ..figures import FigureUnavailable, make_figures

    results = make_figures(args.out, only, quick=args.quick, progress=_Progress())
    missing = [k for k, r in results.items() if isinstance(r, FigureUnavailable)]
    print(f"wrote {len(results) - len(missing)} figures to {args.out} (PNG, PDF, CSV each)")
    for k, r in sorted(results.items()):
        if isinstance(r, FigureUnavailable):
            print(f"  fig {k:2d}: not made: {r}")
        else:
            print(f"  fig {k:2d}: {r.png.name}, {r.pdf.name}, {r.csv.name}  ({r.seconds:.1f} s)")
    return 1 if missing else 0
