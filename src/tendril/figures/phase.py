"""Phase diagrams from a sweep dataset (:func:`tendril.sweep.sweep`; the Dataset is passed in, this
module imports nothing of the sweep): Axes in, Axes out, a colour bar with the quantity's units,
failed points marked (x) where their status is not SUCCESS.  matplotlib is imported inside the
functions; without an Axes a new Figure is made that pyplot does not know (no global state).

* :func:`plot_tstar`: T*/Tc over (Gamma, Lambda) (helix kind): where the tails of the perversion
  stop oscillating (the eigenvalues at X+- turn real, docs/errata.md item 9), as a fraction of Tc = K^2/Gamma.
* :func:`plot_contact_tension`: over (Gamma, D) (helix kind), the smallest tension at which the
  asymptotic helices X+- of a rod of diameter D are free of self-contact
  (:func:`tendril.helices.contact.self_contact_limit`, section 3.4, docs/errata.md item 16): consecutive
  cross-sections do not overlap (kappa <= 2/D, (72)) and consecutive turns do not touch
  ((80)-(83)).  It is a bound from the helices only: the core of the perversion is not checked.
  It does not depend on Lambda.
* :func:`plot_family_map`: a family quantity (width, length excess, ...) over (Gamma, T) at one
  Lambda (family kind), T the members' tensions (or T/Tc).
* :func:`plot_map`: any numeric variable over its two leading axes (what ``tendril sweep plot``
  draws).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._validate import ParameterError

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.axes import Axes

__all__ = ["plot_map", "plot_tstar", "plot_contact_tension", "plot_family_map", "numeric_variables"]

_AXIS_LABEL = {"Gamma": r"$\Gamma$", "Lambda": r"$\Lambda$", "T": r"tension $T$ [EI$_1$K$^2$]",
               "D": r"diameter $D$ [1/K]"}


def numeric_variables(ds: xr.Dataset) -> list[str]:
    """The variables :func:`plot_map` can draw (numbers over Gamma and a second axis; no statuses)."""
    return sorted(str(k) for k, v in ds.data_vars.items()
                  if v.dtype.kind == "f" and "Gamma" in v.dims and v.ndim >= 2)


def plot_map(ds: xr.Dataset, var: str, *, Lambda: float | None = None, relative: bool = False,
             log: bool = False, ax: Axes | None = None) -> Axes:
    """``var`` of the sweep ``ds`` as a colour map over Gamma (x) and its second axis (y): Lambda for
    the per-rod quantities (T*, D0), the diameter D for the self-contact limits, the tension T for
    the asymptotic helices and the families (a family's members sit at their own tensions, which
    depend on Gamma; ``relative``: y = T/Tc, Tc = K^2/Gamma).  Other axes are taken at the ``Lambda``
    nearest the one given (default: the middle of the grid).  ``log``: logarithmic colour scale
    (for widths, which grow without bound at both ends of a family).  Points whose status is not
    SUCCESS are marked x (their value is NaN)."""
    names = numeric_variables(ds)
    if var not in names:
        raise ParameterError(f"var = {var!r} is not a numeric variable of this sweep; choose one of {', '.join(names)}")
    data = ds[var]
    status = next(ds[s] for s in ("status", "T_star_status", "contact_status") if s in ds and ds[s].dims == data.dims)
    title = var
    if "Lambda" in data.dims and data.ndim > 2:
        lam = float(ds.Lambda[ds.sizes["Lambda"] // 2]) if Lambda is None else float(Lambda)
        pick = {"Lambda": lam}
        data, status = data.sel(pick, method="nearest"), status.sel(pick, method="nearest")
        title = f"{var} at $\\Lambda$ = {float(data.Lambda):.4g}"
    ydim = str(data.dims[1])
    if data.shape[0] < 2 or data.shape[1] < 2:
        raise ParameterError(f"a phase diagram of {var!r} needs at least 2 values of Gamma and of {ydim} in the sweep")
    G = np.broadcast_to(ds.Gamma.values[:, None], data.shape)
    if ydim == "member":
        Y = ds["T"].sel(Lambda=float(data.Lambda)).values
    else:
        Y = np.broadcast_to(ds[ydim].values[None, :], data.shape)
    ylabel = _AXIS_LABEL.get(ydim if ydim != "member" else "T", ydim)
    if relative:
        if ydim not in ("T", "member"):
            raise ParameterError(f"relative=True scales the tension axis by Tc; {var!r} is drawn over {ydim}")
        Y = Y / ds.Tc.values[:, None]
        ylabel = r"$T/T_c$, $T_c = K^2/\Gamma$"
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(5.0, 3.8), layout="constrained").add_subplot()
    from matplotlib.colors import LogNorm

    mesh = ax.pcolormesh(_corners(G), _corners(Y), np.ma.masked_invalid(data.values), shading="flat", cmap="viridis",
                         norm=LogNorm() if log else None)
    units = data.attrs.get("units", "")
    ax.figure.colorbar(mesh, ax=ax, label=f"{var} [{units}]" if units else var)
    bad = status.values != 0
    if bad.any():
        ax.plot(G[bad], Y[bad], "x", color="k", ms=4, label="not SUCCESS (see status, reason)")
        ax.legend(loc="best")
    ax.set_xlabel(_AXIS_LABEL["Gamma"])
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return ax


def _corners(a: np.ndarray) -> np.ndarray:
    """Cell corners (n+1, m+1) of the cell centres ``a`` (n, m >= 2): the centres extended by linear
    extrapolation by one row and column, then averaged over each 2 x 2 block (midpoints on a
    rectangular grid; the member tensions of a family vary with Gamma, so their cells are quadrilaterals)."""
    for axis in (0, 1):
        first, last = np.take(a, [0], axis), np.take(a, [-1], axis)
        a = np.concatenate([2 * first - np.take(a, [1], axis), a, 2 * last - np.take(a, [-2], axis)], axis=axis)
    return 0.25 * (a[:-1, :-1] + a[1:, :-1] + a[:-1, 1:] + a[1:, 1:])


def plot_tstar(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """T*/Tc over (Gamma, Lambda) from a helix sweep (variable ``T_star_over_Tc``)."""
    return plot_map(ds, "T_star_over_Tc", ax=ax)


def plot_contact_tension(ds: xr.Dataset, ax: Axes | None = None, *, relative: bool = False) -> Axes:
    """The self-contact tension ``tension_min`` (or ``tension_min_over_Tc`` with ``relative``) over
    (Gamma, D) from a helix sweep (see the module docstring for what it bounds)."""
    return plot_map(ds, "tension_min_over_Tc" if relative else "tension_min", ax=ax)


def plot_family_map(ds: xr.Dataset, var: str = "width", *, Lambda: float | None = None, relative: bool = False,
                    log: bool = False, ax: Axes | None = None) -> Axes:
    """A family quantity (``width``, ``length_excess``, ...) over (Gamma, T) at ``Lambda`` from a
    family sweep (``relative``: over (Gamma, T/Tc); ``log``: logarithmic colour scale)."""
    if "member" not in ds.dims:
        raise ParameterError("plot_family_map needs a sweep of kind 'family' (dimension 'member')")
    return plot_map(ds, var, Lambda=Lambda, relative=relative, log=log, ax=ax)
