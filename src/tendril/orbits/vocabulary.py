"""One vocabulary for every output of the orbit results: the same key names in the Python table
(:attr:`tendril.Family.table`), ``to_dict()``, the CLI ``--json``, the saved JSON and the CSV headers,
and one label per key for the rows the CLI prints (``summary()``).

Keys follow the paper's notation: T (tension), mu (the unfolding parameter (88)), kappa and tau of
the asymptotic helix (50)-(52), kappa1_0 = kappa1 at the symmetry point s = 0, ...  A value that
does not exist (an error estimate that shooting does not compute) is JSON ``null`` with its
reason under ``"null_reasons"``; JSON never holds NaN or Infinity tokens.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["FAMILY_COLUMNS", "TABLE_COLUMNS", "LABELS", "DIMENSIONS", "FIXED_UNITS", "json_safe", "labelled", "scalar_rows"]

#: Columns of the family table and the flat record of one perversion, in order.
FAMILY_COLUMNS = ("T", "mu", "kappa", "tau", "kappa1_0", "kappa2_0", "curvature_0", "width", "width_smooth",
                  "total_twist", "length_excess", "max_kappa3", "s_core", "self_intersecting", "drift", "end_distance",
                  "connection_residual", "error_estimate", "iterations", "time_s", "method")
#: The columns family sweeps store (tendril.sweep reads this name, kept from 0.1.0, and describes each
#: column in tendril.sweep.dataset.QUANTITIES): the whole family table.
TABLE_COLUMNS = FAMILY_COLUMNS

#: key -> the label the CLI prints for it
LABELS: dict[str, str] = {
    "K": "K", "Lambda": "Lambda", "Gamma": "Gamma", "tau0": "tau0",
    "T": "tension T", "mu": "mu", "kappa": "asymptotic curvature kappa", "tau": "torsion tau",
    "gamma": "gamma (35)", "radius": "helix radius", "pitch": "helix pitch", "spectrum": "spectrum at X+-",
    "rates": "unstable rates", "kappa1_0": "kappa1(0)", "kappa2_0": "kappa2(0)", "curvature_0": "curvature(0)",
    "width": "width (1 % state distance)", "max_kappa3": "max kappa3", "total_twist": "total twist",
    "length_excess": "axial length excess", "s_core": "core half-length s_core", "symmetry_point": "X(0)",
    "method": "method", "iterations": "iterations", "time_s": "time (s)", "tol": "tol",
    "drift": "first-integral drift", "end_distance": "end distance", "connection_residual": "connection residual",
    "error_estimate": "error estimate",
    "width_smooth": "width (decay rate, smooth)", "self_intersecting": "self-intersecting",
    "curvature": "asymptotic curvature kappa", "torsion": "torsion tau", "force": "force F at +inf",
    "moment": "moment M at +inf", "invariants": "invariants I1, I2, I3", "eigenvalues": "eigenvalues",
    "handedness": "handedness of X+", "T_star": "T* (spectrum turns real)", "critical_tension": "critical tension K^2/Gamma",
    "extension": "extension d", "fraction": "fraction delta = dK/(2 pi)", "stiffness": "spring constant dT/dd",
    "hooke_tension": "ideal (Hooke) tension", "hooke_h": "h = Gamma EI1 K^2 (per unit delta)",
    "rest_fraction": "rest fraction delta0", "hooke_delta": "Hooke constant dT/ddelta",
    "D": "rod diameter D", "kappa_max": "kappa_max (tightest helix)", "tau_at_kappa_max": "tau at kappa_max",
    "tension_min": "tension_min", "active": "active constraint", "D0": "critical diameter D0",
    "optimal_kappa": "optimal helix kappa", "optimal_tau": "optimal helix tau",
    "pitch_over_radius": "optimal pitch/radius", "max_diameter": "max admissible diameter",
    # finite clamped rods (tendril.finite, issue 9)
    "L": "rod length L", "turns": "natural turns N", "z": "end distance z", "rotation": "end rotation n (turns)",
    "torque": "axial end moment m3(L)", "perversions": "perversions", "max_curvature": "max curvature",
    "energy": "elastic energy", "Tw": "twist Tw", "Wr": "writhe Wr (Fuller, closure along e3)",
    "Lk": "link Lk = Tw + Wr", "bc_residual": "boundary-condition residual", "norm_drift": "quaternion-norm drift",
    "wrench_drift": "force/moment drift", "intervals": "mesh intervals", "helix_turns": "turns of each helix",
}

#: key -> the kind of quantity (:data:`tendril.model.rod.SI_UNITS`) it is, for the CLI's units column
#: and SI output; keys not listed are pure numbers (or, as mu, stay in scaled units).
DIMENSIONS: dict[str, str] = {
    **dict.fromkeys(("T", "force", "T_star", "critical_tension", "tension_min", "hooke_tension", "hooke_h"),
                    "force"),
    **dict.fromkeys(("kappa", "tau", "curvature", "torsion", "kappa1_0", "kappa2_0", "curvature_0", "max_kappa3",
                     "kappa_max", "tau_at_kappa_max", "optimal_kappa", "optimal_tau", "K", "tau0"), "curvature"),
    **dict.fromkeys(("radius", "pitch", "width", "width_smooth", "length_excess", "s_core", "extension", "D", "D0",
                     "max_diameter"), "length"),
    "moment": "moment", "stiffness": "stiffness", "rates": "curvature",
    "L": "length", "z": "length", "torque": "moment", "energy": "moment", "max_curvature": "curvature",
}

#: key -> unit of quantities that have one unit in every system (scaled or SI)
FIXED_UNITS: dict[str, str] = {"time_s": "s", "total_twist": "rad"}


def json_safe(value: Any) -> Any:
    """``value`` as plain JSON values: NumPy scalars and arrays to Python, NaN and +-inf to None."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def scalar_rows(doc: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """(label, value) rows of the scalar entries of a ``to_dict()`` document and of its sections."""
    rows: list[tuple[str, Any]] = []
    for k, v in doc.items():
        if isinstance(v, Mapping):
            rows += scalar_rows(v)
        elif not isinstance(v, list):
            rows.append((LABELS.get(k, k), v))
    return rows


def labelled(sections: Mapping[str, Mapping[str, Any]], skip: tuple[str, ...] = ()) -> list[tuple[str, Any]]:
    """The (label, value) rows of the keys in ``sections`` (in order), for the CLI's table."""
    return [(LABELS.get(k, k), v) for sec in sections.values() for k, v in sec.items() if k not in skip]
