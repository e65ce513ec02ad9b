"""The kinds of sweep: what grid each takes, what it stores and how it splits into tasks.

=========  =====================================================================================
kind       what
=========  =====================================================================================
family     perversion families over (Gamma, Lambda), each continued in tension (section 7):
           one task per family (:func:`tendril.sweep.tasks.family_task`), sequential inside;
           dimensions (Gamma, Lambda, member)
helix      asymptotic helices, T*, critical diameter and self-contact limits over (Gamma, Lambda,
           T, D) (sections 3.2-3.4): one task per block of rods (:func:`~tendril.sweep.tasks.helix_task`)
=========  =====================================================================================

**Adding a kind** (``"clamped"``, the finite clamped rods of issue 9, once ``tendril.finite`` has
them): subclass :class:`Kind` with its grid axes, options, :meth:`Kind.layout` (the variables, from
:data:`tendril.sweep.dataset.QUANTITIES` plus its own), :meth:`Kind.tasks` (pure functions in
``tasks.py``: a worker may die and the task be rerun) and :meth:`Kind.combine`, and enter it in
:data:`KINDS`; the store, the resume, the schedulers and the CLI's ``tendril sweep KIND`` (with its
options in ``_cli/sweep.py``) work unchanged.  Until then :func:`get_kind` says it is planned.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from .._validate import ParameterError, check_choice, check_real
from ..helices.contact import D_MIN
from ..orbits.perversion import METHODS
from .dataset import Layout, Var, block_arrays, quantity, reason_var, status_var
from .grid import Axis, Block, SweepSpec, check_chunks, parse_axis
from .tasks import (
    CONTACT_QUANTITIES,
    FAMILY_COLUMNS,
    HELIX_QUANTITIES,
    T_STAR_QUANTITIES,
    family_task,
    helix_task,
    kappa_targets,
    warm_up_family,
    warm_up_helix,
)

__all__ = ["Task", "Kind", "FamilyKind", "HelixKind", "KINDS", "PLANNED", "get_kind"]

#: a task: a pure function and its arguments
Task = tuple[Callable[..., Any], tuple[Any, ...]]

#: coordinate -> (units, description)
COORDS: dict[str, tuple[str, str]] = {
    "Gamma": ("1", "Gamma = mu J/(E I1), torsional over bending stiffness"),
    "Lambda": ("1", "Lambda = I2/I1, ratio of the bending stiffnesses"),
    "T": ("EI1 K^2", "tension T"),
    "D": ("1/K", "rod diameter D"),
    "member": ("1", "index of the member in its family"),
    "kappa_target": ("K", "asymptotic curvature of the member: evenly spaced in [0.02 K, 0.98 K] "
                     "(perversion_family's grid)"),
    "Tc": ("EI1 K^2", "Tc = K^2/Gamma, where the straight rod loses stability (section 4, eq. (84))"),
}


def _coord(name: str, dims: tuple[str, ...], values: Any) -> tuple[tuple[str, ...], Any, dict[str, str]]:
    units, description = COORDS[name]
    return dims, values, {"units": units, "description": description}


class Kind(abc.ABC):
    """A kind of sweep (see the module docstring); instances are stateless."""

    name: ClassVar[str]
    #: grid axes that must / may be given, in dataset order
    required: ClassVar[tuple[str, ...]]
    optional: ClassVar[tuple[str, ...]] = ()
    #: axes split into blocks, and the default block sizes
    chunked: ClassVar[tuple[str, ...]]
    default_chunks: ClassVar[dict[str, int]]
    #: option -> default
    defaults: ClassVar[dict[str, Any]]

    def spec(self, grid: Mapping[str, Any], options: Mapping[str, Any],
             chunks: int | Mapping[str, int] | None) -> SweepSpec:
        """Check ``grid``, ``options`` and ``chunks`` (ParameterError naming the first problem)."""
        if not isinstance(grid, Mapping):
            raise ParameterError(f"grid = {grid!r} is not a mapping axis -> values; give e.g. "
                                 f"{{'Gamma': '0.3:1.3:41', 'Lambda': '0.25:4:33'}}")
        known = (*self.required, *self.optional)
        for k in grid:
            if k not in known:
                raise ParameterError(f"grid axis {k!r} is not one of the {self.name} kind's axes: "
                                     f"{', '.join(known)} ({', '.join(self.optional) or 'none'} optional)")
        for k in self.required:
            if k not in grid:
                raise ParameterError(f"grid lacks the axis {k!r}; the {self.name} kind needs {', '.join(self.required)}")
        for k in options:
            if k not in self.defaults:
                raise ParameterError(f"option {k!r} is not an option of the {self.name} kind; valid: "
                                     f"{', '.join(self.defaults)}")
        axes = {k: parse_axis(k, grid[k]) for k in known if k in grid}
        opts = self.check_options(axes, {**self.defaults, **options})
        return SweepSpec(self.name, tuple(axes.items()), tuple(opts.items()),
                         check_chunks(chunks, self.chunked, self.default_chunks))

    @abc.abstractmethod
    def check_options(self, axes: dict[str, Axis], options: dict[str, Any]) -> dict[str, Any]:
        """The options as JSON values, checked together with the axes."""

    @abc.abstractmethod
    def layout(self, spec: SweepSpec) -> Layout:
        """Dimensions, coordinates and variables of the dataset."""

    @abc.abstractmethod
    def tasks(self, spec: SweepSpec, block: Block) -> list[Task]:
        """The tasks that compute ``block``."""

    @abc.abstractmethod
    def combine(self, spec: SweepSpec, block: Block, results: list[Any]) -> dict[str, np.ndarray]:
        """The arrays of ``block`` (per variable, in its dimensions) from the results of its tasks."""

    @abc.abstractmethod
    def warm_up(self) -> Callable[[], float]:
        """The task a worker runs once before the sweep (returns its seconds)."""


def _K(options: dict[str, Any]) -> float:
    return check_real("K", options["K"], lo=0.0)


class FamilyKind(Kind):
    """Perversion families over (Gamma, Lambda), continued in tension: ``n`` members whose asymptotic
    curvatures are evenly spaced in [0.02 K, 0.98 K] (default 200), or the tensions of a ``T`` axis
    (each below K^2/Gamma for every Gamma of the grid)."""

    name = "family"
    required = ("Gamma", "Lambda")
    optional = ("T",)
    chunked = ("Gamma", "Lambda")
    default_chunks = {"Gamma": 4, "Lambda": 4}
    defaults = {"K": 1.0, "n": None, "method": "auto", "tol": 1e-10}

    def check_options(self, axes: dict[str, Axis], options: dict[str, Any]) -> dict[str, Any]:
        K, n = _K(options), options["n"]
        if "T" in axes:
            if n is not None:
                raise ParameterError("give either the members' tensions (a T axis) or n, not both")
            Tc = K * K / max(axes["Gamma"])
            if max(axes["T"]) >= Tc:
                raise ParameterError(f"T = {max(axes['T']):.12g} in the grid is out of range for Gamma = "
                                     f"{max(axes['Gamma']):.12g}; valid range: (0, K^2/Gamma) = (0, {Tc:.12g}) "
                                     "for every Gamma of the grid")
        else:
            n = 200 if n is None else n
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 2 <= n <= 100_000:
                raise ParameterError(f"n = {n!r} is out of range; valid range: a whole number 2 <= n <= 100000")
            n = int(n)
        method = check_choice("method", options["method"], METHODS)
        tol = check_real("tol", options["tol"], lo=1e-13, hi=1e-4, lo_closed=True, hi_closed=True)
        return {"K": K, "n": n, "method": method, "tol": tol}

    def layout(self, spec: SweepSpec) -> Layout:
        grid, o = spec.grid, spec.opts
        members = o["n"] if o["n"] is not None else len(grid["T"])
        dims = ("Gamma", "Lambda", "member")
        coords = {"Gamma": _coord("Gamma", ("Gamma",), grid["Gamma"]),
                  "Lambda": _coord("Lambda", ("Lambda",), grid["Lambda"]),
                  "member": _coord("member", ("member",), np.arange(members)),
                  "Tc": _coord("Tc", ("Gamma",), o["K"] ** 2 / np.asarray(grid["Gamma"]))}
        if o["n"] is not None:
            coords["kappa_target"] = _coord("kappa_target", ("member",), kappa_targets(o["K"], o["n"]))
        what = "the member (perversion_family, throw=False)"
        variables = (quantity("T", dims), *(quantity(c, dims) for c in FAMILY_COLUMNS), quantity("method", dims),
                     status_var("status", dims, what), reason_var("reason", dims, what))
        return Layout({"Gamma": len(grid["Gamma"]), "Lambda": len(grid["Lambda"]), "member": members}, coords,
                      variables, f"tol = {o['tol']:g} per member (solve_perversion), method = {o['method']!r}")

    def tasks(self, spec: SweepSpec, block: Block) -> list[Task]:
        grid, o = spec.grid, spec.opts
        tensions = grid.get("T")
        return [(family_task, (o["K"], g, lam, o["n"], tensions, o["method"], o["tol"]))
                for g in block.values(grid, "Gamma") for lam in block.values(grid, "Lambda")]

    def combine(self, spec: SweepSpec, block: Block, results: list[Any]) -> dict[str, np.ndarray]:
        layout = self.layout(spec)
        shape = (len(block.values(spec.grid, "Gamma")), len(block.values(spec.grid, "Lambda")), layout.sizes["member"])
        stacked = {v.name: np.stack([np.asarray(r[v.name], dtype=object if v.kind == "string" else None)
                                     for r in results]).reshape(shape) for v in layout.variables}
        return block_arrays(stacked, layout)

    def warm_up(self) -> Callable[[], float]:
        return warm_up_family


class HelixKind(Kind):
    """Asymptotic helices over (Gamma, Lambda, T), T* over (Gamma, Lambda) and the self-contact limits
    over (Gamma, Lambda, D) (independent of Lambda; stored per rod).  A tension T >= K^2/Gamma has no
    asymptotic helix: recorded as OUT_OF_RANGE with the reason."""

    name = "helix"
    required = ("Gamma", "Lambda", "T", "D")
    chunked = ("Gamma", "Lambda")
    default_chunks = {"Gamma": 8, "Lambda": 8}
    defaults = {"K": 1.0}

    def check_options(self, axes: dict[str, Axis], options: dict[str, Any]) -> dict[str, Any]:
        K = _K(options)
        if axes["D"][0] * K < D_MIN:
            raise ParameterError(f"D = {axes['D'][0]:.6g} in the grid is out of range; valid range: D >= {D_MIN:g}/K "
                                 "(thinner rods touch at kappa = K to double precision)")
        return {"K": K}

    def layout(self, spec: SweepSpec) -> Layout:
        grid, K = spec.grid, spec.opts["K"]
        rod, helix, contact = ("Gamma", "Lambda"), ("Gamma", "Lambda", "T"), ("Gamma", "Lambda", "D")
        variables: tuple[Var, ...] = (
            *(quantity(q, helix) for q in HELIX_QUANTITIES),
            status_var("status", helix, "the asymptotic helix"), reason_var("reason", helix, "the asymptotic helix"),
            *(quantity(q, rod) for q in T_STAR_QUANTITIES),
            status_var("T_star_status", rod, "T*"), reason_var("T_star_reason", rod, "T*"),
            *(quantity(q, contact) for q in CONTACT_QUANTITIES),
            status_var("contact_status", contact, "the self-contact limit"),
            reason_var("contact_reason", contact, "the self-contact limit"))
        coords = {k: _coord(k, (k,), grid[k]) for k in self.required}
        coords["Tc"] = _coord("Tc", ("Gamma",), K * K / np.asarray(grid["Gamma"]))
        return Layout({k: len(grid[k]) for k in self.required}, coords, variables,
                      "closed forms (52)-(57) by safeguarded Newton to 4e-16; T* by brentq (xtol 1e-16, rtol 1e-15); "
                      "self-contact limits by brentq (xtol 1e-14, rtol 1e-15)")

    def tasks(self, spec: SweepSpec, block: Block) -> list[Task]:
        grid = spec.grid
        return [(helix_task, (spec.opts["K"], block.values(grid, "Gamma"), block.values(grid, "Lambda"), grid["T"],
                              grid["D"]))]

    def combine(self, spec: SweepSpec, block: Block, results: list[Any]) -> dict[str, np.ndarray]:
        return block_arrays(results[0], self.layout(spec))

    def warm_up(self) -> Callable[[], float]:
        return warm_up_helix


#: the kinds by name (the extension point: see the module docstring)
KINDS: dict[str, Kind] = {k.name: k for k in (FamilyKind(), HelixKind())}

#: kinds that are planned but need code that is not written yet
PLANNED = {"clamped": "finite clamped rods (tendril.finite, issue 9) are not in the code base yet"}


def get_kind(name: Any) -> Kind:
    """The kind called ``name``, or ParameterError listing the valid kinds."""
    if isinstance(name, str) and name in KINDS:
        return KINDS[name]
    planned = f" ({PLANNED[name]})" if isinstance(name, str) and name in PLANNED else ""
    raise ParameterError(f"kind = {name!r} is not a known sweep kind{planned}; choose one of "
                         f"{', '.join(map(repr, KINDS))}")
