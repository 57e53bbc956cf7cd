"""The run file format: layout constants, schema pools and (de)serialisation helpers.

HDF5 layout (``format = "porescale-run"``, ``format_version = 2``)
------------------------------------------------------------------
Snapshots are stored concatenated: the rows of snapshot ``s`` are
``offset[s] : offset[s] + count[s]`` of every ``/particles/*`` dataset, so the particle count
may change from one snapshot to the next.  All growing datasets are chunked with unlimited
maximum shape.  Every dataset carries the attributes ``units`` (plain ASCII: ``m``, ``m/s``,
``Pa``, ...; ``"-"`` dimensionless, ``""`` not known; see :mod:`porescale.io.units`) and
``description``::

    /                           attrs: format, format_version, porescale_version,
                                       h5py_version, hdf5_version, created (UTC, ISO 8601);
                                       a failed run also last_good_snapshot (the index of the
                                       snapshot of the state before the failed step) and
                                       failed_step
    /config                     scalar UTF-8 string: the run config as JSON
    /metadata                   scalar UTF-8 string: the metadata dict as JSON
    /commit                     int64 (4,): [n_snapshots, n_diagnostic_rows, schema_nbytes, closed]
    /schema                     uint8 (B,): JSON lines, one record per extra field or diagnostic
                                column (see below); only the first schema_nbytes are committed
    /snapshots/time             float64 (S,)   [s]
    /snapshots/step             int64   (S,)
    /snapshots/offset           int64   (S,)   first row of the snapshot in /particles/*
    /snapshots/count            int64   (S,)   number of particles in the snapshot
    /snapshots/extra_present    int8    (S, E) 1 where extra field e was written in snapshot s
                                               attrs: columns (E,) the extra field names
    /particles/position         float64 (R, 2) [m]
    /particles/velocity         float64 (R, 2) [m/s]
    /particles/pressure         float64 (R,)   [Pa]  the physical pressure
    /particles/phase            int8    (R,)   0 wetting, 1 non-wetting, 2 solid
    /particles/ident            int64   (R,)
    /particles/extra_float      float64 (R, Cf)  columns of the floating-point extra fields
    /particles/extra_int        int64   (R, Ci)  columns of the integer and boolean extra fields
    /diagnostics/time           float64 (T,)   [s]
    /diagnostics/step           int64   (T,)
    /diagnostics/values         float64 (T, K)   one column per diagnostic name, NaN-filled

The column tables name their columns in attributes, one entry per column, so a plain HDF5 user
needs neither the schema log nor this package:

* ``/particles/extra_float`` and ``/particles/extra_int``: ``columns`` (the field each column
  belongs to; a field of shape (n, k) owns k consecutive columns, in component order),
  ``component`` (0 .. k-1), ``units``, ``column_descriptions`` and ``dtypes`` (the field's own
  dtype: ``bool``, ``int32``, ``uint64`` -- bit-cast --, ``float32``, ...);
* ``/diagnostics/values``: ``columns`` (the diagnostic names) and ``units``.

With h5py, the field ``curvature`` of snapshot ``s`` and one diagnostic::

    off, n = f["snapshots/offset"][s], f["snapshots/count"][s]
    ds = f["particles/extra_float"]
    kappa = ds[off:off + n][:, ds.attrs["columns"] == "curvature"]      # (n, 1); [1/m]
    d = f["diagnostics/values"]
    ke = d[:, list(d.attrs["columns"]).index("kinetic_energy")]          # d.attrs["units"][...]

Rows beyond ``/commit`` (``n_snapshots`` for ``/snapshots/*``, the end of the last committed
snapshot for ``/particles/*``, ``n_diagnostic_rows`` for ``/diagnostics/*``) are not yet, or never
will be, committed: a killed writer can leave a torn last row.  Columns named in the attributes
but absent from a snapshot read as NaN (floats) or 0 (integers); ``extra_present`` tells.

Schema records (one JSON object per line of ``/schema``; the writer's bookkeeping, what
:func:`porescale.io.open_run` trusts)::

    {"kind": "extra", "name": "density", "index": e, "pool": "float" | "int",
     "column": c, "width": k, "shape": [] | [k], "dtype": "<f8", "units": "kg/m^3",
     "description": "..."}
    {"kind": "diagnostic", "name": "kinetic_energy", "column": c, "units": "J/m"}

An extra field of shape (n,) occupies one column of its pool, one of shape (n, k) occupies ``k``
consecutive columns.  Extras are stored exactly: floats up to 64 bits in ``extra_float``;
booleans and integers (uint64 bit-cast) in ``extra_int``; the original dtype is restored on read.
Extra fields need not be written in every snapshot (``extra_present``), and diagnostic names
may appear at any row (earlier rows read as NaN).  Diagnostic values are stored as float64.

Version 1 (read as well)
------------------------
The same datasets without the ``units`` / ``description`` / column attributes and without units
in the schema records (the reader takes them from :mod:`porescale.io.units`), and ``pressure``
was the *reduced* pressure p' = p - offset[phase] of runs with per-phase pressure offsets, whose
physical pressure was the extra ``pressure_physical``.  The reader maps such a snapshot to the
version-2 names: ``pressure`` the physical pressure, ``pressure_reduced`` the reduced one.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

import h5py
import numpy as np

FORMAT = "porescale-run"
FORMAT_VERSION = 2
#: versions the reader opens
READABLE_VERSIONS = (1, 2)

#: core per-particle fields written in every snapshot: name -> (trailing shape, dtype)
CORE_FIELDS: dict[str, tuple[tuple[int, ...], np.dtype]] = {
    "position": ((2,), np.dtype(np.float64)),
    "velocity": ((2,), np.dtype(np.float64)),
    "pressure": ((), np.dtype(np.float64)),
    "phase": ((), np.dtype(np.int8)),
    "ident": ((), np.dtype(np.int64)),
}

_POOLS = {"float": ("extra_float", np.dtype(np.float64), np.nan),
          "int": ("extra_int", np.dtype(np.int64), 0)}
_RESERVED_DIAGNOSTICS = ("time", "step")
_STR = h5py.string_dtype("utf-8")


# ---------------------------------------------------------------------------------------------
# JSON helpers
# ---------------------------------------------------------------------------------------------
def _json_default(obj: Any) -> Any:
    """``json.dumps`` hook: numpy scalars/arrays, paths, sets."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


def _as_plain_dict(obj: Any, what: str) -> dict:
    if obj is None:
        return {}
    if hasattr(obj, "model_dump"):  # a pydantic model
        obj = obj.model_dump(mode="json")
    elif not isinstance(obj, Mapping) and hasattr(obj, "to_dict"):
        obj = obj.to_dict()
    if not isinstance(obj, Mapping):
        raise TypeError(f"{what} must be a dict, got {type(obj).__name__}")
    return dict(obj)


def _dumps(obj: Any) -> str:
    return json.dumps(obj, default=_json_default)


# ---------------------------------------------------------------------------------------------
# extra-field pools
# ---------------------------------------------------------------------------------------------
def _extra_pool(dtype: np.dtype) -> str:
    if dtype.kind == "f" and dtype.itemsize <= 8:
        return "float"
    if dtype.kind in "biu" and dtype.itemsize <= 8:
        return "int"
    raise TypeError(f"unsupported dtype {dtype} for an extra field (bool, int or float only)")


def _to_pool(arr: np.ndarray, pool: str) -> np.ndarray:
    if pool == "float":
        return arr.astype(np.float64)
    if arr.dtype == np.uint64:
        return arr.view(np.int64)
    return arr.astype(np.int64)


def _from_pool(arr: np.ndarray, dtype: np.dtype) -> np.ndarray:
    if dtype == np.uint64:
        return arr.view(np.uint64)
    return arr.astype(dtype)


def _set_str_attr(obj, name: str, value: str) -> None:
    obj.attrs.create(name, data=str(value), dtype=_STR)


def _set_str_list_attr(obj, name: str, values) -> None:
    values = [str(v) for v in values]
    obj.attrs.create(name, data=np.array(values, dtype=object), dtype=_STR, shape=(len(values),))


def _str_list_attr(obj, name: str) -> list[str]:
    """A string-array attribute as a list (empty when absent)."""
    value = obj.attrs.get(name)
    if value is None:
        return []
    return [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in np.atleast_1d(value)]


def _read_str(ds: h5py.Dataset) -> str:
    value = ds[()]
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)
