"""The dataset of a sweep: variables with units and descriptions, per-point status codes, coordinates
and provenance, as an xarray Dataset (in memory, or the lazy template of a Zarr store), and the
netCDF export.

Units are the paper's scaled units (section 2.3, README "Units"): lengths in 1/K, curvatures and
torsions in K, forces in EI1 K^2, moments in EI1 K.  A status variable holds the code of a
:class:`tendril.Status` per point (``flag_values`` / ``flag_meanings`` give the names, CF
convention); a point whose chunk is not written yet reads NOT_COMPUTED, and every failed point has
NaN data, a non-SUCCESS status and a reason.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import dask.array as da
import numpy as np
import xarray as xr

from .._io import atomic_path
from .._validate import Status
from .._version import __version__
from .grid import SweepSpec
from .tasks import STATUS_NAMES, status_code

__all__ = ["Var", "QUANTITIES", "quantity", "status_var", "reason_var", "Layout", "template", "zarr_encoding",
           "provenance", "block_arrays", "to_netcdf", "MANIFEST_ATTR", "UNITS"]

MANIFEST_ATTR = "tendril_sweep_manifest"
UNITS = ("scaled units of section 2.3 (L = 1/K): lengths in 1/K, curvatures and torsions in K, forces in EI1 K^2, "
         "moments in EI1 K")
STRING = np.dtypes.StringDType()


@dataclass(frozen=True)
class Var:
    """A variable of a sweep dataset: dimensions, kind of values ("float", "status", "string"),
    units and description."""

    name: str
    dims: tuple[str, ...]
    kind: str
    units: str
    description: str

    @property
    def dtype(self) -> Any:
        return {"float": np.float64, "status": np.int8, "string": STRING}[self.kind]

    @property
    def fill(self) -> Any:
        return {"float": np.nan, "status": status_code(Status.NOT_COMPUTED), "string": ""}[self.kind]

    @property
    def attrs(self) -> dict[str, Any]:
        a: dict[str, Any] = {"units": self.units, "description": self.description}
        if self.kind == "status":
            a |= {"flag_values": list(range(len(STATUS_NAMES))), "flag_meanings": " ".join(STATUS_NAMES)}
        return a


#: name -> (units, description) of every quantity a sweep stores
QUANTITIES: dict[str, tuple[str, str]] = {
    # the family table (tendril.orbits.vocabulary.TABLE_COLUMNS)
    "T": ("EI1 K^2", "tension T of the member (the continued parameter; given also where the member failed)"),
    "mu": ("sqrt(EI1) K", "unfolding parameter mu = sqrt(T) - K/sqrt(Gamma) (section 4, eq. (88))"),
    "kappa": ("K", "curvature of the asymptotic helices X+- (eqs. (50)-(52))"),
    "tau": ("K", "torsion of the asymptotic helix X+ (X- has -tau), eq. (51)"),
    "kappa1_0": ("K", "kappa1 at the symmetry point s = 0 of the perversion"),
    "kappa2_0": ("K", "kappa2 at the symmetry point s = 0 of the perversion"),
    "curvature_0": ("K", "curvature sqrt(kappa1^2 + kappa2^2) at the symmetry point s = 0"),
    "width": ("1/K", "perversion width: arclength over which |X(s) - X+-| exceeds 1 % of |X+ - X-|"),
    "width_smooth": ("1/K", "perversion width from the decay rate: twice the |s| at which the envelope of the "
                     "linearised tail reaches 1 % of |X+ - X-| (smooth in T; undefined at T*)"),
    "self_intersecting": ("1", "1 where the centerline passes through itself (at a symmetric pair s, -s), else 0"),
    "total_twist": ("rad", "integral of kappa3 over the line net of the helices' +-tau (0 by the symmetry R1)"),
    "length_excess": ("1/K", "axial length of the perverted rod minus that of a helix of the same arclength"),
    "max_kappa3": ("K", "largest twist density kappa3 along the perversion"),
    "s_core": ("1/K", "half-length of the computed core [-s_core, s_core] (linear tails beyond)"),
    "drift": ("scaled units of (23)-(25)", "largest first-integral drift |I(X) - I(X+)| over the computed nodes"),
    "end_distance": ("scaled state units", "|X(-s_core) - X+|, where the linear tails take over"),
    "connection_residual": ("scaled state units", "max(|F1|, |F2|, |kappa3|, |F3 - T|) at s = 0 (on Fix(R1))"),
    "error_estimate": ("scaled state units", "collocation error from a half-resolution solution; NaN for a "
                       "member computed by shooting (not computed: its integration error shows in drift)"),
    "iterations": ("1", "Newton iterations of the member (shots, or collocation iterations)"),
    "time_s": ("s", "wall time of the member's solve (differs between runs)"),
    "method": ("", "solver of the member: 'shooting' or 'collocation' ('failed' where it failed)"),
    # the asymptotic helices (tendril.asymptotic_helix, section 3.2)
    "gamma": ("1", "gamma = K/kappa - 1 + Gamma of the twistless helix (35)"),
    "radius": ("1/K", "helix radius kappa/(kappa^2 + tau^2)"),
    "pitch": ("1/K", "helix pitch 2 pi tau/(kappa^2 + tau^2)"),
    "curvature_deficit": ("K", "K - kappa, formed without cancellation"),
    "F1": ("EI1 K^2", "force component F1 at s -> +infinity, director frame (56)"),
    "F3": ("EI1 K^2", "force component F3 at s -> +infinity, director frame (56) (F2 = 0)"),
    "M1": ("EI1 K", "moment component M1 = kappa - K at s -> +infinity (57) (M2 = 0)"),
    "M3": ("EI1 K", "moment component M3 = Gamma tau at s -> +infinity (57)"),
    "I1": ("K^2", "first integral I1 = kappa^2 + (Gamma + 2 gamma) tau^2 at X+- (53) (I2 = T^2, I3 = 0)"),
    "rate1": ("K", "sigma (spectrum 'complex': eigenvalues +-sigma +- i nu) or rho1 (spectrum 'real': "
              "+-rho1, +-rho2, rho1 <= rho2) at X+-"),
    "rate2": ("K", "nu (spectrum 'complex') or rho2 (spectrum 'real') at X+-"),
    "spectrum": ("", "'complex' (T < T*: oscillatory tails), 'real' (T > T*) or 'imaginary' (thin ribbons with "
                 "large Gamma: no exponential tails) eigenvalues at X+- (docs/errata.md #9)"),
    # T* and the critical diameter, per rod
    "T_star": ("EI1 K^2", "T*: tension above which the nonzero eigenvalues at X+- are real (docs/errata.md #9)"),
    "T_star_over_Tc": ("1", "T*/Tc with Tc = K^2/Gamma, the tension at which the straight rod loses stability"),
    "D0": ("1/K", "critical diameter D0 = (4 + Gamma tau_o^2)/(2K) between turn contact and kappa <= 2/D "
           "(docs/errata.md #16; independent of Lambda)"),
    # self-contact limits of the asymptotic helices (tendril.helices.contact.self_contact_limit)
    "kappa_max": ("K", "largest asymptotic curvature at which the helices X+- of diameter D are free of "
                  "self-contact (section 3.4; independent of Lambda)"),
    "contact_tau": ("K", "torsion of the helix at kappa_max"),
    "tension_min": ("EI1 K^2", "smallest tension at which the asymptotic helices X+- of a rod of diameter D are "
                    "free of self-contact: consecutive cross-sections do not overlap (kappa <= 2/D, (72)) and "
                    "consecutive turns do not touch ((80)-(83), docs/errata.md #16); the perversion's core is not "
                    "checked; independent of Lambda"),
    "tension_min_over_Tc": ("1", "tension_min/Tc, Tc = K^2/Gamma"),
    "active": ("", "the constraint that sets the limit: 'turn contact' (D < D0) or 'kappa <= 2/D' (D >= D0)"),
}


def quantity(name: str, dims: tuple[str, ...]) -> Var:
    """The variable of quantity ``name`` (:data:`QUANTITIES`) over ``dims``."""
    units, description = QUANTITIES[name]
    return Var(name, dims, "string" if name in ("method", "spectrum", "active") else "float", units, description)


def status_var(name: str, dims: tuple[str, ...], what: str) -> Var:
    return Var(name, dims, "status", "", f"tendril.Status of {what}: the code's name is the entry of "
               "flag_meanings at its position (SUCCESS = 0); NOT_COMPUTED where the chunk is not written yet")


def reason_var(name: str, dims: tuple[str, ...], what: str) -> Var:
    return Var(name, dims, "string", "", f"why {what} failed ('' where it succeeded)")


@dataclass(frozen=True)
class Layout:
    """What a kind stores: the dimension sizes (in order), the coordinates ``name -> (dims, values,
    attrs)``, the variables, and a description of the tolerances for the provenance."""

    sizes: dict[str, int]
    coords: dict[str, tuple[tuple[str, ...], Any, dict[str, str]]]
    variables: tuple[Var, ...]
    tolerances: str

    @property
    def dims(self) -> dict[str, tuple[str, ...]]:
        return {v.name: v.dims for v in self.variables}


def _chunk_shape(spec: SweepSpec, layout: Layout, dims: Sequence[str]) -> tuple[int, ...]:
    chunks = dict(spec.chunks)
    return tuple(chunks.get(d, layout.sizes[d]) for d in dims)


def template(spec: SweepSpec, layout: Layout, *, lazy: bool) -> xr.Dataset:
    """The dataset of ``spec`` before anything is computed: every variable at its fill value (NaN,
    NOT_COMPUTED, ""), as lazy Dask arrays in the store's chunks (``lazy``, for a Zarr template that
    writes only metadata) or as NumPy arrays; coordinates and provenance attrs set."""
    data: dict[str, xr.Variable] = {}
    for v in layout.variables:
        shape = tuple(layout.sizes[d] for d in v.dims)
        arr: Any = (da.full(shape, v.fill, dtype=v.dtype, chunks=_chunk_shape(spec, layout, v.dims)) if lazy
                    else np.full(shape, v.fill, dtype=v.dtype))
        data[v.name] = xr.Variable(v.dims, arr, attrs=v.attrs)
    coords = {k: xr.Variable(dims, np.asarray(values), attrs=attrs) for k, (dims, values, attrs) in layout.coords.items()}
    return xr.Dataset(data, coords=coords, attrs=provenance(spec, layout))


def zarr_encoding(spec: SweepSpec, layout: Layout) -> dict[str, dict[str, Any]]:
    """Chunks (one store chunk per block along the chunked axes) and fill values of the Zarr arrays."""
    return {v.name: {"chunks": _chunk_shape(spec, layout, v.dims), "fill_value": v.fill}
            for v in layout.variables if v.kind != "float"} | {
            v.name: {"chunks": _chunk_shape(spec, layout, v.dims)} for v in layout.variables if v.kind == "float"}


def provenance(spec: SweepSpec, layout: Layout) -> dict[str, Any]:
    """Dataset attrs: what was computed, with which version, tolerances, grid and options, and when."""
    m = spec.manifest()
    versions = ", ".join(f"{p} {importlib.metadata.version(p)}" for p in ("numpy", "scipy", "dask", "xarray", "zarr"))
    return {
        "title": f"tendril sweep, kind {spec.kind!r}", "kind": spec.kind, "tendril_version": __version__,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "grid": json.dumps(m["grid"]), "options": json.dumps(m["options"]), "chunks": json.dumps(m["chunks"]),
        "tolerances": layout.tolerances, "units": UNITS, "software": versions,
        "status_codes": ", ".join(f"{i} {n}" for i, n in enumerate(STATUS_NAMES)),
        "references": "McMillen and Goriely, Tendril perversion in intrinsically curved rods (with docs/errata.md)",
        MANIFEST_ATTR: json.dumps(m),
    }


def to_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> str:
    """Write ``ds`` atomically as netCDF-4 (``h5netcdf`` engine); returns the path."""
    with atomic_path(path, suffix=".nc") as tmp:
        ds.load().to_netcdf(tmp, engine="h5netcdf")
    return os.fspath(path)


def block_arrays(results: Mapping[str, Any], layout: Layout) -> dict[str, np.ndarray]:
    """Task results as arrays of each variable's dtype (strings as NumPy StringDType)."""
    return {v.name: np.asarray(results[v.name], dtype=v.dtype) for v in layout.variables}
