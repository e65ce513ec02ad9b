"""Parameter sweeps and phase diagrams on Dask, stored as xarray datasets in Zarr (issue 13).

>>> from tendril.sweep import sweep
>>> ds = sweep("family", {"Gamma": "0.3:1.3:41", "Lambda": "0.25:4:33"}, n=200, store="sweep.zarr")  # doctest: +SKIP
>>> ds.width.sel(Lambda=1.0, method="nearest")                                                      # doctest: +SKIP

Kinds (:mod:`.kinds`): "family" (perversion families over (Gamma, Lambda), continued in tension,
one task per family) and "helix" (asymptotic helices, T*, self-contact limits over (Gamma, Lambda,
T, D), one task per block); "clamped" (finite rods) is planned.  The result has named dimensions
and coordinates, every quantity with ``units`` and ``description`` attrs (scaled units: lengths
in 1/K, forces in EI1 K^2), a per-point status code (``flag_meanings``: the tendril.Status names)
with the reason of each failure, and provenance attrs.  Stored in Zarr block by block, each block
marked done after it is written, so that a sweep killed or interrupted is finished by running it
again (:mod:`.store`); :func:`to_netcdf` exports a dataset (h5netcdf).

Modules: ``grid`` (parsing and validation, blocks), ``tasks`` (the pure work functions), ``kinds``
(what each kind stores and its tasks; the extension point), ``dataset`` (variables, units,
template, provenance, netCDF), ``store`` (Zarr store, done flags, resume), ``cluster`` (serial,
LocalCluster or a scheduler address; warm-up), ``core`` (:func:`sweep`).

Dask, xarray, Zarr and rich are imported here, never by ``import tendril``.
"""

from __future__ import annotations

from .cluster import SERIAL
from .core import sweep
from .dataset import QUANTITIES, to_netcdf
from .grid import parse_axis
from .kinds import KINDS, Kind, get_kind
from .store import open_sweep

__all__ = ["sweep", "open_sweep", "to_netcdf", "parse_axis", "KINDS", "Kind", "get_kind", "QUANTITIES", "SERIAL"]
