"""Shared options and output of the CLI commands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, TypedDict

import numpy as np

from .._validate import ParameterError, check_real
from ..model.rod import CrossSection, Rod

#: Range of the SI material inputs (Pa, m, 1/m): the section's fourth powers d^4 and the products
#: E I K^2 must stay normal doubles (a 1e-300 m wire gives I = 0).
SI_RANGE = (1e-30, 1e30)

__all__ = ["add_rod_options", "add_material_options", "add_tension_options", "TensionChoice", "tension_choice",
           "rod_from_args", "emit", "to_jsonable", "json_text", "print_json", "check_out_path"]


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
    g = p.add_argument_group("material (SI input; give all four to use SI units)")
    g.add_argument("--E", type=float, help="Young's modulus in Pa")
    g.add_argument("--poisson", type=float, help="Poisson ratio in (-1, 0.5]")
    g.add_argument("--wire-diameter", type=float, help="diameter of the round cross-section in m")
    g.add_argument("--curvature", type=float, help="intrinsic curvature in 1/m")


def add_tension_options(p: argparse.ArgumentParser, *, default: str) -> None:
    """One of --tension, --mu, --kappa: which asymptotic helices (section 3.2); ``default`` says
    what is used when none is given."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--tension", type=float, help=f"T in (0, K^2/Gamma); default: {default}")
    g.add_argument("--mu", type=float, help="mu = sqrt(T) - K/sqrt(Gamma) in (-K/sqrt(Gamma), 0)")
    g.add_argument("--kappa", type=float, help="asymptotic curvature in (0, K)")


def tension_choice(args: argparse.Namespace, rod: Rod, *, default_mu: float | None = None) -> TensionChoice:
    """Keywords ``tension``, ``mu``, ``kappa`` for asymptotic_helix / solve_perversion from the options
    of :func:`add_tension_options`; with none given, ``mu = default_mu`` or else T = K^2/(2 Gamma)."""
    choice: TensionChoice = {"tension": args.tension, "mu": args.mu, "kappa": args.kappa}
    if all(v is None for v in choice.values()):
        if default_mu is not None:
            choice["mu"] = default_mu
        else:
            choice["tension"] = 0.5 * rod.critical_tension
    return choice


def rod_from_args(args: argparse.Namespace) -> Rod:
    """The scaled rod, or the rod of the material options when they are given (SI)."""
    E, nu, d, c = (getattr(args, k, None) for k in ("E", "poisson", "wire_diameter", "curvature"))
    if any(v is not None for v in (E, nu, d, c)):
        if E is None or nu is None or d is None or c is None:
            raise ParameterError("material input needs all of --E, --poisson, --wire-diameter, --curvature")
        why = " (SI units; the section's d^4 and E I K^2 must be normal doubles)"
        E, d, c = (check_real(flag, v, lo=SI_RANGE[0], hi=SI_RANGE[1], lo_closed=True, hi_closed=True, why=why)
                   for flag, v in (("--E", E), ("--wire-diameter", d), ("--curvature", c)))
        return Rod.from_material(E=E, poisson=nu, section=CrossSection.circle(d), curvature=c)
    return Rod(K=args.K, Lambda=args.Lambda, Gamma=args.Gamma, tau0=getattr(args, "tau0", 0.0) or 0.0)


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


def emit(args: argparse.Namespace, title: str, rows: dict[str, Any]) -> None:
    """Print ``rows`` as an aligned table, or as JSON with --json."""
    if getattr(args, "json", False):
        print_json(rows)
        return
    print(title)
    w = max(len(k) for k in rows)
    for k, v in rows.items():
        print(f"  {k:<{w}}  {_fmt(v)}")


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.12g}"
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, complex):
        return f"{v.real:.10g}{v.imag:+.10g}j"
    return str(v)
