"""Shared options and output of the CLI commands.

Units: a command that takes a rod takes it in scaled units (--K --Lambda --Gamma) or as a material
(--E --poisson and --wire-diameter or --section, --curvature; SI).  Its table then prints every
quantity in SI (lengths in mm below 1 m, else m; forces in N; stiffness in N/m), with a units column,
rounded to the digits that mean something (6 significant digits for physical values, 2 for residuals
and drifts); ``--json`` keeps the full precision, in scaled units under the keys of
:mod:`tendril.orbits.vocabulary`, and with SI input adds "si" (the same keys in SI base units) and
"units".  The conversion is :meth:`tendril.model.rod.Scales.to_si`; :func:`display` chooses the
printed unit.  Tables and progress bars are rich's (loaded only when a command prints).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, TypedDict

import numpy as np

from .._validate import ParameterError, check_real
from ..model.rod import SCALED_UNITS, SI_UNITS, CrossSection, Rod
from ..orbits.vocabulary import DIMENSIONS, FIXED_UNITS, LABELS

#: Range of the SI material inputs (Pa, m, 1/m): the section's fourth powers d^4 and the products
#: E I K^2 must stay normal doubles (a 1e-300 m wire gives I = 0).
SI_RANGE = (1e-30, 1e30)

__all__ = ["add_rod_options", "add_material_options", "add_tension_options", "TensionChoice", "tension_choice",
           "rod_from_args", "emit", "to_jsonable", "json_text", "print_json", "check_out_path", "Q", "quantities",
           "display", "keyed_json", "DEFAULT_MU", "default_text", "print_table", "progress_bar", "format_value"]

#: The one default of every command that needs a tension: mu = -0.1 K (the paper's mu = -0.1 of
#: Fig. 20 for K = 1; scaled with K so that it is the same shape for every length unit).
DEFAULT_MU = -0.1


class TensionChoice(TypedDict):
    """The keywords ``tension``, ``mu``, ``kappa`` of asymptotic_helix / solve_perversion / HelixOrbit."""

    tension: float | None
    mu: float | None
    kappa: float | None


def add_rod_options(p: argparse.ArgumentParser) -> None:
    """--K --Lambda --Gamma (the paper's defaults 1, 1, 0.75) and --json."""
    g = p.add_argument_group("rod (scaled units, length 1/K)")
    g.add_argument("--K", type=float, default=1.0, help="intrinsic curvature K > 0 (default 1)")
    g.add_argument("--Lambda", type=float, default=1.0, help="I2/I1 > 0 (default 1)")
    g.add_argument("--Gamma", type=float, default=0.75, help="muJ/EI1 in (0, 4/3) (default 0.75)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def add_material_options(p: argparse.ArgumentParser) -> None:
    """SI input: a round wire of given material; then lengths are in m and forces in N."""
    g = p.add_argument_group("material (SI input: --E, --poisson, --curvature and --wire-diameter or --section; "
                             "then lengths print in mm or m, forces in N, stiffness in N/m)")
    g.add_argument("--E", type=float, help="Young's modulus in Pa")
    g.add_argument("--poisson", type=float, help="Poisson ratio in (-1, 0.5]")
    g.add_argument("--wire-diameter", type=float, help="diameter of the round cross-section in m")
    g.add_argument("--section", metavar="KIND:W1[,W2]",
                   help="instead of --wire-diameter: circle:D, ellipse:W1,W2 or rectangle:W1,W2 (widths in m "
                        "along d1, d2)")
    g.add_argument("--curvature", type=float, help="intrinsic curvature in 1/m (1/radius of the unstressed ring)")


def add_tension_options(p: argparse.ArgumentParser, *, default: str = "") -> None:
    """One of --tension, --mu, --kappa: which asymptotic helices (section 3.2).  With none given
    every command uses :data:`DEFAULT_MU` (``default`` is kept for callers that name it; the help
    text says the one default)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--tension", type=float,
                   help="T in (0, K^2/Gamma), N with SI input; default mu = -0.1 K (the paper's Fig. 20)")
    g.add_argument("--mu", type=float, help="mu = sqrt(T) - K/sqrt(Gamma) in (-K/sqrt(Gamma), 0), scaled units "
                   "(also with SI input)")
    g.add_argument("--kappa", type=float, help="asymptotic curvature in (0, K), 1/m with SI input")


def tension_choice(args: argparse.Namespace, rod: Rod, *, default_mu: float | None = None) -> TensionChoice:
    """Keywords ``tension``, ``mu``, ``kappa`` for asymptotic_helix / solve_perversion from the options
    of :func:`add_tension_options`, in scaled units (with SI input --tension is in N and --kappa in
    1/m); with none given ``mu = DEFAULT_MU K`` (``default_mu`` is accepted for old callers and
    must equal DEFAULT_MU: one default everywhere)."""
    choice: TensionChoice = {"tension": getattr(args, "tension", None), "mu": getattr(args, "mu", None),
                             "kappa": getattr(args, "kappa", None)}
    if default_mu is not None and default_mu != DEFAULT_MU:
        raise ValueError(f"default_mu = {default_mu} differs from the one default DEFAULT_MU = {DEFAULT_MU}")
    if all(v is None for v in choice.values()):
        choice["mu"] = DEFAULT_MU * rod.K
    elif rod.scales is not None:
        if choice["tension"] is not None:
            choice["tension"] = rod.scales.from_si(check_real("--tension", choice["tension"]), "force")
        if choice["kappa"] is not None:
            choice["kappa"] = rod.scales.from_si(check_real("--kappa", choice["kappa"]), "curvature")
    return choice


def default_text(args: argparse.Namespace) -> str:
    """' (default mu = -0.1 K)' when none of --tension, --mu, --kappa was given, else ''."""
    given = any(getattr(args, k, None) is not None for k in ("tension", "mu", "kappa"))
    return "" if given else f" (default mu = {DEFAULT_MU:g} K)"


def rod_from_args(args: argparse.Namespace) -> Rod:
    """The scaled rod, or the rod of the material options when they are given (SI)."""
    E, nu, d, c = (getattr(args, k, None) for k in ("E", "poisson", "wire_diameter", "curvature"))
    sec = getattr(args, "section", None)
    if any(v is not None for v in (E, nu, d, c, sec)):
        if d is not None and sec is not None:
            raise ParameterError("give one of --wire-diameter and --section, not both")
        if E is None or nu is None or (d is None and sec is None) or c is None:
            raise ParameterError("material input needs all of --E, --poisson, --wire-diameter (or --section), "
                                 "--curvature")
        why = " (SI units; the section's d^4 and E I K^2 must be normal doubles)"
        E, c = (check_real(flag, v, lo=SI_RANGE[0], hi=SI_RANGE[1], lo_closed=True, hi_closed=True, why=why)
                for flag, v in (("--E", E), ("--curvature", c)))
        if sec is not None:
            section = _section(sec)
        else:
            section = CrossSection.circle(check_real("--wire-diameter", d, lo=SI_RANGE[0], hi=SI_RANGE[1],
                                                     lo_closed=True, hi_closed=True, why=why))
        return Rod.from_material(E=E, poisson=nu, section=section, curvature=c)
    return Rod(K=args.K, Lambda=args.Lambda, Gamma=args.Gamma, tau0=getattr(args, "tau0", 0.0) or 0.0)


def _section(text: str) -> CrossSection:
    """The cross-section of ``--section KIND:W1[,W2]`` (widths in m)."""
    kind, _, widths = text.partition(":")
    try:
        w = [float(x) for x in widths.split(",")]
    except ValueError:
        w = []
    n = {"circle": 1, "ellipse": 2, "rectangle": 2}.get(kind.strip())
    if n is None or len(w) != n:
        raise ParameterError(f"--section = {text!r} is not circle:D, ellipse:W1,W2 or rectangle:W1,W2 (m)")
    why = " (SI units; the section's d^4 and E I K^2 must be normal doubles)"
    w = [check_real("--section", x, lo=SI_RANGE[0], hi=SI_RANGE[1], lo_closed=True, hi_closed=True, why=why)
         for x in w]
    if kind.strip() == "circle":
        return CrossSection.circle(w[0])
    return (CrossSection.ellipse if kind.strip() == "ellipse" else CrossSection.rectangle)(w[0], w[1])


def to_jsonable(x: Any, reasons: dict[str, str] | None = None, where: str = "") -> Any:
    """``x`` as plain JSON values (NumPy to Python, complex to {"re", "im"}); a NaN or an infinity
    becomes None, with the reason recorded in ``reasons`` under its path (``where``)."""
    if isinstance(x, dict):
        return {str(k): to_jsonable(v, reasons, f"{where}.{k}" if where else str(k)) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v, reasons, f"{where}[{i}]") for i, v in enumerate(x)]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist(), reasons, where)
    if isinstance(x, np.generic):
        return to_jsonable(x.item(), reasons, where)
    if isinstance(x, complex):
        return {"re": to_jsonable(x.real, reasons, f"{where}.re"), "im": to_jsonable(x.imag, reasons, f"{where}.im")}
    if isinstance(x, float) and not math.isfinite(x):
        if reasons is not None:
            reasons[where or "value"] = ("not defined here (NaN)" if math.isnan(x) else
                                         f"{'+' if x > 0 else '-'}infinity (no finite value: unbounded or absent)")
        return None
    return x


def json_text(doc: Any, *, indent: int | None = 2) -> str:
    """Standard JSON for ``doc``: never a NaN or Infinity token (``allow_nan=False``, so a value
    that slips through is an error, not a file other programs cannot read).  Non-finite numbers
    become null with the reason under the top-level "null_reasons" (merged with the reasons a
    result's ``to_dict()`` already gives, which win)."""
    reasons: dict[str, str] = {}
    out = to_jsonable(doc, reasons)
    if reasons and isinstance(out, dict):
        given = out.get("null_reasons")
        out["null_reasons"] = {**reasons, **given} if isinstance(given, dict) else reasons
    return json.dumps(out, indent=indent, allow_nan=False)


def print_json(doc: Any) -> None:
    """``doc`` as standard JSON (:func:`json_text`) on stdout."""
    sys.stdout.write(json_text(doc) + "\n")


def check_out_path(flag: str, value: str) -> str:
    """An output path given on the command line: not empty (``''`` would mean the current folder),
    no NUL character."""
    if not value.strip():
        raise ParameterError(f"{flag} = {value!r} is empty; valid: a file or folder name")
    if "\0" in value:
        raise ParameterError(f"{flag} = {value!r} contains a NUL character; valid: a file or folder name")
    return value


@dataclass(frozen=True)
class Q:
    """One row of a CLI table: a ``value`` under the vocabulary ``key`` (its label from
    :data:`tendril.orbits.vocabulary.LABELS` unless ``label`` is given), of the ``kind`` of
    :data:`tendril.model.rod.SI_UNITS` (default: :data:`tendril.orbits.vocabulary.DIMENSIONS` of
    the key; keys of :data:`tendril.orbits.vocabulary.FIXED_UNITS` have one unit, e.g. 's'); neither:
    a pure number."""

    key: str
    value: Any
    kind: str | None = None
    label: str | None = None

    @property
    def dimension(self) -> str | None:
        return self.kind if self.kind is not None else DIMENSIONS.get(self.key)


#: keys printed with 2 significant digits (error measures: more digits mean nothing)
_ROUGH = {"drift", "end_distance", "connection_residual", "error_estimate", "residual", "symmetry_residual",
          "tol", "orthonormality_error", "moment_drift", "time_s"}


def quantities(doc: Mapping[str, Any], skip: tuple[str, ...] = ()) -> list[Q]:
    """The scalar entries of a ``to_dict()`` document (sections flattened) as rows."""
    out: list[Q] = []
    for k, v in doc.items():
        if k in skip or k == "null_reasons":
            continue
        if isinstance(v, Mapping):
            out += quantities(v, skip)
        elif not isinstance(v, list) or all(isinstance(x, (int, float)) for x in v):
            out.append(Q(k, v))
    return out


def display(value: Any, kind: str | None, rod: Rod | None) -> tuple[Any, str]:
    """``value`` (scaled) and its unit text as printed: in SI when ``rod`` has scales (lengths in
    mm below 1 m, else m), else in the scaled units of :data:`tendril.model.rod.SCALED_UNITS`."""
    if kind is None or not _numeric(value):
        return value, ""
    if rod is None or rod.scales is None:
        return value, SCALED_UNITS[kind]
    v = rod.scales.to_si(_finite_part(value), kind)
    v = _restore_nonfinite(value, v)
    if kind == "length" and np.nanmax(np.abs(np.atleast_1d(v)), initial=0.0) < 1.0:
        return v * 1e3, "mm"
    return v, SI_UNITS[kind]


def _numeric(v: Any) -> bool:
    if isinstance(v, (bool, str)) or v is None:
        return False
    try:
        np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _finite_part(v: Any) -> Any:
    a = np.asarray(v, dtype=float)
    return float(np.nan_to_num(a)) if a.ndim == 0 else np.nan_to_num(a)


def _restore_nonfinite(orig: Any, v: Any) -> Any:
    a = np.asarray(orig, dtype=float)
    if np.all(np.isfinite(a)):
        return v
    out = np.where(np.isfinite(a), v, a)
    return float(out) if out.ndim == 0 else out


def keyed_json(rows: list[Q], rod: Rod | None, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The --json document of ``rows``: {key: value} in scaled units (full precision) and, with SI
    input, "si" {key: value in SI base units} and "units" {key: SI unit}."""
    doc: dict[str, Any] = {q.key: q.value for q in rows}
    if rod is not None and rod.scales is not None:
        sc = rod.scales
        si = {q.key: _restore_nonfinite(q.value, sc.to_si(_finite_part(q.value), q.dimension))
              for q in rows if q.dimension is not None and _numeric(q.value)}
        doc["si"] = si
        doc["units"] = {k: SI_UNITS[str(q.dimension)] for q in rows if (k := q.key) in si}
    if extra:
        doc |= dict(extra)
    return doc


def emit(args: argparse.Namespace, title: str, rows: Mapping[str, Any] | list[Q], *, rod: Rod | None = None,
         doc: Mapping[str, Any] | None = None) -> None:
    """Print ``rows`` as a table (quantity, value, unit; :func:`print_table`), or with --json the
    JSON ``doc`` (default: :func:`keyed_json` of the rows; for a mapping {label: value}, the mapping)."""
    if getattr(args, "json", False):
        if doc is None:
            doc = keyed_json(rows, rod) if isinstance(rows, list) else rows
        print_json(doc)
        return
    if not isinstance(rows, list):
        rows = [v if isinstance(v, Q) else Q(k, v, label=k) for k, v in rows.items()]
    table = []
    for q in rows:
        v, unit = display(q.value, q.dimension, rod)
        table.append((q.label or LABELS.get(q.key, q.key), format_value(v, rough=q.key in _ROUGH),
                      unit or FIXED_UNITS.get(q.key, "")))
    print_table(title, ("quantity", "value", "unit"), table)


def print_table(title: str, columns: tuple[str, ...], rows: list[tuple[Any, ...]], *,
                units: tuple[str, ...] | None = None) -> None:
    """``rows`` (already formatted text) under ``columns`` as a rich table on stdout; ``units``
    adds a units row under the header (for tables with one quantity per column)."""
    from rich import box
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    console = Console(file=sys.stdout, width=None if sys.stdout.isatty() else 160, highlight=False)
    t = Table(box=box.SIMPLE_HEAD, pad_edge=False)
    for i, c in enumerate(columns):
        head = Text(c if units is None or not units[i] else f"{c}\n[{units[i]}]")
        t.add_column(head, justify="right" if units is not None and i > 0 else "left", overflow="fold")
    for r in rows:
        t.add_row(*(Text(str(x)) for x in r))
    console.print(title, markup=False)
    console.print(t)


@contextlib.contextmanager
def progress_bar(what: str, *, quiet: bool = False) -> Iterator[Callable[..., None]]:
    """A rich progress bar on stderr (the one used by every command: family, figures, sweep);
    yields ``update(done, total, note="")``.  Nothing is drawn with ``quiet``."""
    if quiet:
        yield lambda done, total, note="": None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn(f"{what} {{task.description}}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task("", total=None)

        def update(done: int, total: int, note: str = "") -> None:
            bar.update(task, completed=done, total=total, description=note)

        try:
            yield update
        except BaseException:  # a failure is one stderr line: the bar leaves nothing behind
            bar.live.transient = True
            bar.console.quiet = True
            raise


def format_value(v: Any, *, rough: bool = False) -> str:
    """``v`` as table text: floats to 6 significant digits (2 with ``rough``: residuals, drifts),
    lists element by element, None as 'n/a'."""
    if v is None:
        return "n/a"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            return str(v)
        return f"{v:.2g}" if rough else f"{v:.6g}"
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format_value(x, rough=rough) for x in v) + "]"
    if isinstance(v, complex):
        return f"{v.real:.6g}{v.imag:+.6g}j"
    return str(v)
