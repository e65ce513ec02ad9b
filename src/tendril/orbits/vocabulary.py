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

__all__ = ["TABLE_COLUMNS", "LABELS", "json_safe", "labelled", "scalar_rows"]

#: Columns of the family table and the flat record of one perversion, in order.
TABLE_COLUMNS = ("T", "mu", "kappa", "tau", "kappa1_0", "kappa2_0", "curvature_0", "width", "total_twist",
                 "length_excess", "max_kappa3", "s_core", "drift", "end_distance", "connection_residual",
                 "error_estimate", "iterations", "time_s", "method")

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
}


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
