"""The work of a sweep, as pure functions of their arguments (safe to rerun: a worker that dies
mid-task has the task rerun elsewhere, with the same result).  They import nothing of Dask,
xarray or Zarr, so a worker needs only tendril and NumPy to run them.

* :func:`family_task`: one perversion family, continued in tension (section 7), by
  :func:`tendril.perversion_family` with ``throw=False``: a member that fails is recorded with its
  :class:`tendril.Status` and reason, NaN in its row.
* :func:`helix_task`: a block of rods (Gamma x Lambda): for each the asymptotic helices at the
  tensions T (eqs. (50)-(57), :func:`tendril.asymptotic_helix`), T* (docs/errata.md #9,
  :func:`tendril.T_star`), the critical diameter D0 and the self-contact limits at the diameters D
  (section 3.4, docs/errata.md #16, :func:`tendril.helices.contact.self_contact_limit`).  The helpers are
  scalar, so the block is a loop over its points.
* ``warm_up_*``: what a worker runs once before the sweep: the first call of the compiled kernels
  (numba compiles them, or loads them from its on-disk cache); returns the seconds it took.

Statuses travel as small integer codes: :data:`STATUS_NAMES` ``[code]`` is the name of the
:class:`tendril.Status`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import ConvergenceError, ParameterError, Status
from ..helices.contact import critical_diameter, self_contact_limit
from ..helices.equilibria import T_star, asymptotic_helix, tension_of_kappa
from ..model.rod import Rod
from ..orbits.family import perversion_family
from ..orbits.vocabulary import TABLE_COLUMNS

__all__ = ["STATUS_NAMES", "status_code", "kappa_targets", "FAMILY_COLUMNS", "family_task", "HELIX_QUANTITIES",
           "T_STAR_QUANTITIES", "CONTACT_QUANTITIES", "helix_task", "warm_up_family", "warm_up_helix"]

#: code -> name of the :class:`tendril.Status` (the code is the position in the enumeration)
STATUS_NAMES: tuple[str, ...] = tuple(s.name for s in Status)

#: the numeric columns of the family table that become variables (T is the members' parameter)
FAMILY_COLUMNS: tuple[str, ...] = tuple(c for c in TABLE_COLUMNS if c not in ("T", "method"))

#: quantities of the asymptotic helices (per Gamma, Lambda, T), of T* (per Gamma, Lambda) and of the
#: self-contact limit (per Gamma, Lambda, D); strings: ``spectrum``, ``active``
HELIX_QUANTITIES = ("kappa", "tau", "gamma", "mu", "radius", "pitch", "curvature_deficit", "F1", "F3", "M1", "M3",
                    "I1", "rate1", "rate2", "spectrum")
T_STAR_QUANTITIES = ("T_star", "T_star_over_Tc", "D0")
CONTACT_QUANTITIES = ("kappa_max", "contact_tau", "tension_min", "tension_min_over_Tc", "active")


def status_code(status: Status) -> int:
    """The integer code of ``status`` in the datasets (its index in :data:`STATUS_NAMES`)."""
    return STATUS_NAMES.index(status.name)


def kappa_targets(K: float, n: int) -> NDArray:
    """The asymptotic curvatures of the members of a family of ``n``: evenly spaced in [0.02 K, 0.98 K]
    (the default grid of :func:`tendril.perversion_family`)."""
    return np.linspace(0.02 * K, 0.98 * K, n)


def family_task(K: float, Gamma: float, Lambda: float, n: int | None, tensions: Sequence[float] | None,
                method: str, tol: float) -> dict[str, Any]:
    """The family of perversions of Rod(K, Lambda, Gamma): ``perversion_family(rod, n=n, throw=False)``,
    or at the given ``tensions``.

    Returns per member: the table columns :data:`FAMILY_COLUMNS` (NaN for a failed member), ``T`` (the
    member's tension, also for a failed member), ``method``, ``status`` (codes) and ``reason`` ("" for
    a converged member).  A family that cannot start (ConvergenceError) gives every member its status.
    """
    rod = Rod(K=K, Lambda=Lambda, Gamma=Gamma)
    try:
        fam = perversion_family(rod, tensions, n=n, method=method, tol=tol, throw=False)
    except ConvergenceError as e:
        T = np.array([tension_of_kappa(rod, k) for k in kappa_targets(K, n)] if n is not None else tensions, dtype=float)
        nan = np.full(T.size, math.nan)
        return {**dict.fromkeys(FAMILY_COLUMNS, nan), "T": T, "method": ["failed"] * T.size,
                "status": np.full(T.size, status_code(e.status), dtype=np.int8), "reason": [str(e)] * T.size}
    return {**{c: np.asarray(fam.table[c], dtype=float) for c in FAMILY_COLUMNS}, "T": np.asarray(fam.values),
            "method": [str(m) for m in fam.table["method"]],
            "status": np.array([status_code(s) for s in fam.status], dtype=np.int8), "reason": list(fam.reasons)}


def helix_task(K: float, Gammas: Sequence[float], Lambdas: Sequence[float], Ts: Sequence[float],
               Ds: Sequence[float]) -> dict[str, Any]:
    """Asymptotic helices, T* and self-contact limits of the rods Rod(K, Lambda, Gamma) of a block.

    Arrays of shape (Gamma, Lambda, T) for :data:`HELIX_QUANTITIES` with ``status``/``reason``,
    (Gamma, Lambda) for :data:`T_STAR_QUANTITIES` with ``T_star_status``/``T_star_reason``, and
    (Gamma, Lambda, D) for :data:`CONTACT_QUANTITIES` with ``contact_status``/``contact_reason``.
    A point outside the domain of its quantity (T >= K^2/Gamma: no asymptotic helix; no real-spectrum
    range: no T*) has NaN, status OUT_OF_RANGE and the ParameterError's message as reason.
    Quotients by Tc = K^2/Gamma are formed on the whole block at once.
    """
    G, L, T, D = (np.asarray(x, dtype=float) for x in (Gammas, Lambdas, Ts, Ds))
    out: dict[str, Any] = {}
    groups = (("", HELIX_QUANTITIES, T.size), ("T_star_", T_STAR_QUANTITIES, 0), ("contact_", CONTACT_QUANTITIES, D.size))
    for prefix, names, m in groups:
        shape = (G.size, L.size, m) if m else (G.size, L.size)
        for q in names:
            out[q] = np.full(shape, "", dtype=object) if q in ("spectrum", "active") else np.full(shape, math.nan)
        out[f"{prefix}status"] = np.full(shape, status_code(Status.SUCCESS), dtype=np.int8)
        out[f"{prefix}reason"] = np.full(shape, "", dtype=object)

    def failed(prefix: str, where: tuple[int, ...], e: ParameterError) -> None:
        out[f"{prefix}status"][where] = status_code(Status.OUT_OF_RANGE)
        out[f"{prefix}reason"][where] = str(e)

    for i, g in enumerate(G):
        for j, lam in enumerate(L):
            rod = Rod(K=K, Lambda=float(lam), Gamma=float(g))
            for k, t in enumerate(T):
                try:
                    h = asymptotic_helix(rod, float(t))
                except ParameterError as e:
                    failed("", (i, j, k), e)
                    continue
                values = (h.curvature, h.torsion, h.gamma, h.mu, h.radius, h.pitch, h.curvature_deficit,
                          h.force[0], h.force[2], h.moment[0], h.moment[2], h.invariants[0], *h.rates, h.spectrum)
                for q, v in zip(HELIX_QUANTITIES, values, strict=True):
                    out[q][i, j, k] = v
            try:
                out["T_star"][i, j] = T_star(rod)
            except ParameterError as e:
                failed("T_star_", (i, j), e)
            out["D0"][i, j] = critical_diameter(rod)
            for k, d in enumerate(D):
                lim = self_contact_limit(rod, float(d))
                out["kappa_max"][i, j, k], out["contact_tau"][i, j, k] = lim.kappa_max, lim.tau
                out["tension_min"][i, j, k], out["active"][i, j, k] = lim.tension_min, lim.active
    Tc = (K * K / G)[:, None]
    out["T_star_over_Tc"] = out["T_star"] / Tc
    out["tension_min_over_Tc"] = out["tension_min"] / Tc[..., None]
    return out


def warm_up_family() -> float:
    """Seconds for a small family (8 members, shooting and collocation): compiles the numba kernels
    or loads them from numba's cache."""
    t0 = time.perf_counter()
    perversion_family(Rod(), n=8, throw=False)
    return time.perf_counter() - t0


def warm_up_helix() -> float:
    """Seconds for the first asymptotic helix, T* and self-contact limit (imports SciPy's root finders)."""
    t0 = time.perf_counter()
    rod = Rod()
    asymptotic_helix(rod, 0.5)
    T_star(rod)
    self_contact_limit(rod, 0.5)
    return time.perf_counter() - t0
