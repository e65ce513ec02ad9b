"""Shared options and output of the CLI commands."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, TypedDict

import numpy as np

from .._validate import ParameterError
from ..model.rod import CrossSection, Rod

__all__ = ["add_rod_options", "add_material_options", "add_tension_options", "TensionChoice", "tension_choice",
           "rod_from_args", "emit", "to_jsonable"]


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
        return Rod.from_material(E=E, poisson=nu, section=CrossSection.circle(d), curvature=c)
    return Rod(K=args.K, Lambda=args.Lambda, Gamma=args.Gamma, tau0=getattr(args, "tau0", 0.0) or 0.0)


def to_jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, complex):
        return {"re": x.real, "im": x.imag}
    if isinstance(x, np.generic):
        return to_jsonable(x.item())
    return x


def emit(args: argparse.Namespace, title: str, rows: dict[str, Any]) -> None:
    """Print ``rows`` as an aligned table, or as JSON with --json."""
    if getattr(args, "json", False):
        json.dump(to_jsonable(rows), sys.stdout, indent=2)
        sys.stdout.write("\n")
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
