"""Where a sweep's results go, chunk by chunk, so that an interrupted sweep can be resumed.

A Zarr store (format 3, a folder) is created whole: its template (metadata, coordinates, the
provenance with the sweep's manifest) is written to a temporary folder beside the target and renamed
into place.  Each block is then written into its own Zarr chunks and only then marked done: an
empty file ``.tendril-done/<block key>`` (in an empty Zarr group, so that Zarr readers pass it by)
written atomically (temporary name, rename) after the
chunk writes returned.  A block whose writing was cut off has no done flag and is computed again;
nothing half-written is read as done.  Reopening a store for a sweep whose manifest differs is a
:class:`ParameterError`, raised before anything is written.

:class:`MemoryTarget` keeps the arrays in memory instead (``store=None``).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
import zarr

from .._io import write_text_atomic
from .._validate import ParameterError
from .dataset import MANIFEST_ATTR, Layout, template, zarr_encoding
from .grid import Block, SweepSpec, blocks
from .kinds import get_kind

__all__ = ["DONE_DIR", "inspect_store", "ZarrTarget", "MemoryTarget", "open_sweep", "read_manifest"]

DONE_DIR = ".tendril-done"
_BLOCK_KEY = re.compile(r"\d+(\.\d+)*")
_DONE_TEXT = ("done flags of tendril.sweep: an empty file per block of the store, named by its index in the "
              "chunk grid, written after the block's chunks")


def _done_keys(path: Path) -> set[str]:
    """The block keys ("i.j...") with a done flag; a temporary left by a process killed while it
    wrote a flag (a hidden name) is not a flag."""
    return {k for k in os.listdir(path / DONE_DIR) if _BLOCK_KEY.fullmatch(k)}


def read_manifest(path: Path) -> dict[str, Any]:
    """The manifest of the sweep store at ``path``; ParameterError if it is not one."""
    if not path.is_dir() or not (path / "zarr.json").is_file():
        raise ParameterError(f"store = {os.fspath(path)!r} exists and is not a Zarr store; give a new path")
    text = zarr.open_group(path, mode="r").attrs.get(MANIFEST_ATTR)
    if not isinstance(text, str):
        raise ParameterError(f"store = {os.fspath(path)!r} is a Zarr store but not a tendril sweep; give a new path")
    manifest: dict[str, Any] = json.loads(text)
    return manifest


def inspect_store(path: str | os.PathLike, manifest: Mapping[str, Any], *, resume: bool) -> str:
    """What to do with ``path`` (reads only): "new" (nothing there), "resume" (a store of the same
    sweep) or "replace" (a sweep store, ``resume=False``); ParameterError for a store of another
    sweep (naming what differs) or a path that is not a sweep store."""
    p = Path(path)
    if not p.exists():
        return "new"
    old = read_manifest(p)
    if not resume:
        return "replace"
    if old != manifest:
        raise ParameterError(f"store = {os.fspath(p)!r} holds a sweep with other parameters ({_differences(old, manifest)}); "
                             "resuming needs the same arguments: give another store path, or resume=False to "
                             "replace it")
    return "resume"


def _differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += [f"{key}.{k}: {_short(a.get(k))} there, {_short(b.get(k))} now" for k in sorted(set(a) | set(b))
                    if a.get(k) != b.get(k)]
        elif a != b:
            out.append(f"{key}: {_short(a)} there, {_short(b)} now")
    return "; ".join(out)


def _short(x: Any) -> str:
    text = json.dumps(x)
    return text if len(text) <= 60 else text[:57] + "..."


class ZarrTarget:
    """A sweep's Zarr store: created (:meth:`create`) or reopened, written block by block."""

    def __init__(self, path: str | os.PathLike, spec: SweepSpec, layout: Layout) -> None:
        self.path = Path(path)
        self.spec, self.layout = spec, layout
        self._arrays = {v.name: zarr.open_array(self.path / v.name, mode="r+") for v in layout.variables}

    @classmethod
    def create(cls, path: str | os.PathLike, spec: SweepSpec, layout: Layout, *, replace: bool) -> ZarrTarget:
        """Write the template to a temporary folder beside ``path`` and rename it into place (an
        existing sweep store there is moved aside first and removed after, with ``replace``)."""
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.parent / f".{target.name}.{secrets.token_hex(6)}.tmp"
        try:
            template(spec, layout, lazy=True).to_zarr(tmp, mode="w-", compute=False, zarr_format=3, consolidated=False,
                                                      encoding=zarr_encoding(spec, layout))
            zarr.open_group(tmp, mode="r+").create_group(DONE_DIR, attributes={"description": _DONE_TEXT})
            old = target.parent / f".{target.name}.{secrets.token_hex(6)}.old" if replace else None
            if old is not None:
                os.replace(target, old)
            os.replace(tmp, target)
            if old is not None:
                shutil.rmtree(old)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                shutil.rmtree(tmp)
            raise
        return cls(target, spec, layout)

    def done(self) -> set[str]:
        """Keys of the blocks written completely."""
        return _done_keys(self.path)

    def write(self, block: Block, arrays: Mapping[str, np.ndarray]) -> None:
        """Write ``block`` into its chunks, then its done flag (atomically, last)."""
        dims = self.layout.dims
        for name, arr in arrays.items():
            self._arrays[name][block.region(dims[name])] = arr
        write_text_atomic(self.path / DONE_DIR / block.key, "")

    def dataset(self) -> xr.Dataset:
        return open_sweep(self.path)


class MemoryTarget:
    """The arrays of a sweep in memory (no store): the template filled block by block."""

    def __init__(self, spec: SweepSpec, layout: Layout) -> None:
        self.layout = layout
        self._ds = template(spec, layout, lazy=False)
        self._done: set[str] = set()

    def done(self) -> set[str]:
        return set(self._done)

    def write(self, block: Block, arrays: Mapping[str, np.ndarray]) -> None:
        dims = self.layout.dims
        for name, arr in arrays.items():
            self._ds[name].data[block.region(dims[name])] = arr
        self._done.add(block.key)

    def dataset(self) -> xr.Dataset:
        return self._ds


def open_sweep(path: str | os.PathLike, *, require_complete: bool = True) -> xr.Dataset:
    """The dataset of the sweep store at ``path`` (lazy, Dask arrays over the Zarr chunks).

    With ``require_complete`` (default) a store with blocks not yet done is a ParameterError saying how
    many are missing (run the same sweep again to finish them); otherwise its missing points read
    NaN with status NOT_COMPUTED."""
    p = Path(path)
    if not p.exists():
        raise ParameterError(f"store = {os.fspath(p)!r} does not exist; run a sweep with store= (CLI: --out) first")
    m = read_manifest(p)
    kind = get_kind(m["kind"])
    spec = kind.spec(m["grid"], m["options"], m["chunks"])
    total = len(blocks(spec))
    done = len(_done_keys(p))
    if require_complete and done < total:
        raise ParameterError(f"store = {os.fspath(p)!r} is incomplete: {done} of {total} chunks done; run the same "
                             "sweep again to finish it")
    return xr.open_zarr(p, consolidated=False)
