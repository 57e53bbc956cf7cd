"""Writing a run file: :class:`RunWriter`.

Writing
-------
``RunWriter(path, config, metadata)`` creates ``path`` (HDF5) and ``path.with_suffix(".xdmf")``.
``write_snapshot`` stores the live particle fields, ``append_diagnostics`` appends one row of
scalar time series; both are *committed* before they return (see "Robustness").  ``open_run``
reads the file back, also while the writer is still running or after it was killed.

Robustness
----------
The file uses the default (oldest compatible) HDF5 format and is kept open for the run; every
write is flushed to disk before the writer returns.  That format has no "file open for write"
flag, so a file whose writer was killed (SIGKILL, a crash, a batch system's hard limit) opens in
plain ``h5py.File(path)``, ParaView or VTK without a repair step (a ``libver="latest"`` file keeps
that flag set after a kill and HDF5 then refuses to open it).  The writer holds no state on disk
that a reader needs besides ``/commit``: every write first extends and fills the data datasets,
flushes, and only then writes the new counts into ``/commit`` and flushes again.  Readers trust
``/commit`` only, so a snapshot or diagnostics row that was being written when the writer died is
ignored.  The layout is fixed at creation: fields and diagnostic names that appear later become
new *columns* of pre-created 2-D datasets (resizing is allowed) named in the append-only
``/schema`` log, rather than new datasets; the column tables' attributes (``columns``,
``units``, ...) are rewritten before the commit that makes a new column visible, so that a plain
HDF5 user finds every field and diagnostic by name (:mod:`porescale.io.format`).
:meth:`RunWriter.resume` reopens a file to continue a run from a checkpoint: it keeps what was
committed up to that checkpoint's step and writes on.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from porescale.io import units as _units
from porescale.io.format import (
    _POOLS,
    _RESERVED_DIAGNOSTICS,
    _STR,
    CORE_FIELDS,
    FORMAT,
    FORMAT_VERSION,
    _as_plain_dict,
    _dumps,
    _extra_pool,
    _set_str_attr,
    _set_str_list_attr,
    _to_pool,
)
from porescale.io.xdmf import _xdmf_grid, _XdmfText


class RunWriter:
    """Write one run: config, metadata, particle snapshots and diagnostics (see module doc).

    Parameters
    ----------
    path:
        The HDF5 file to create (parent folders are created; an existing file is replaced
        unless ``overwrite=False``).  The XDMF file is ``path.with_suffix(".xdmf")``.
    config, metadata:
        JSON-serialisable dicts (numpy values allowed; a pydantic model or an object with
        ``to_dict()`` is converted).  Read back as ``run.config`` / ``run.metadata``; tuples
        come back as lists.
    chunk_rows:
        Chunk length (rows) of the particle datasets.
    xdmf:
        Write the XDMF index next to the HDF5 file.
    diagnostics_buffer:
        Diagnostics rows kept in memory before they are written as one block (1: every row is
        written and committed at once).  The buffer is also written before every snapshot, by
        :meth:`flush_diagnostics` and on :meth:`close`, so a run that stops with an error keeps
        every row; only a killed process loses the rows since the last write.  Writing a row
        at a time costs ~1 ms (HDF5 resize + two flushes), a tenth of a Taylor-Green step.
    units:
        name -> units of extra fields and diagnostics that the tables of
        :mod:`porescale.io.units` do not know (or that they should override); recorded when the
        name first appears.
    """

    def __init__(self, path: str | os.PathLike, config: Any, metadata: Any | None = None, *,
                 chunk_rows: int = 8192, xdmf: bool = True, overwrite: bool = True,
                 diagnostics_buffer: int = 1, units: Mapping[str, str] | None = None):
        self.path = Path(path)
        self._units = {str(k): str(v) for k, v in (units or {}).items()}
        self._diag_buffer: list[tuple[float, int, dict]] = []
        self._diag_buffer_rows = max(1, int(diagnostics_buffer))
        self.xdmf_path = self.path.with_suffix(".xdmf") if xdmf else None
        config = _as_plain_dict(config, "config")
        metadata = _as_plain_dict(metadata, "metadata")
        config_json, metadata_json = _dumps(config), _dumps(metadata)  # fail before creating
        self.path.parent.mkdir(parents=True, exist_ok=True)

        import porescale

        f = h5py.File(self.path, "w" if overwrite else "w-")
        self._file = f
        try:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["porescale_version"] = porescale.__version__
            f.attrs["h5py_version"] = h5py.version.version
            f.attrs["hdf5_version"] = h5py.version.hdf5_version
            f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
            f.create_dataset("config", data=config_json, dtype=_STR)
            f.create_dataset("metadata", data=metadata_json, dtype=_STR)
            self._commit = f.create_dataset("commit", data=np.zeros(4, np.int64), chunks=(4,),
                                            maxshape=(4,))
            self._schema = f.create_dataset("schema", shape=(0,), maxshape=(None,), dtype=np.uint8,
                                            chunks=(4096,))

            rows = max(int(chunk_rows), 1)

            def grow(group, name, trailing, dtype, chunk, fill=None):
                return group.create_dataset(name, shape=(0,) + trailing,
                                            maxshape=(None,) * (1 + len(trailing)),
                                            chunks=(chunk,) + (1,) * len(trailing),
                                            dtype=dtype, fillvalue=fill)

            g = f.create_group("snapshots")
            self._snap = {
                "time": g.create_dataset("time", shape=(0,), maxshape=(None,), dtype=np.float64,
                                         chunks=(256,)),
                "step": g.create_dataset("step", shape=(0,), maxshape=(None,), dtype=np.int64,
                                         chunks=(256,)),
                "offset": g.create_dataset("offset", shape=(0,), maxshape=(None,),
                                           dtype=np.int64, chunks=(256,)),
                "count": g.create_dataset("count", shape=(0,), maxshape=(None,), dtype=np.int64,
                                          chunks=(256,)),
            }
            self._present = grow(g, "extra_present", (0,), np.int8, 256, 0)

            g = f.create_group("particles")
            self._core = {}
            for name, (trailing, dtype) in CORE_FIELDS.items():
                self._core[name] = g.create_dataset(
                    name, shape=(0,) + trailing, maxshape=(None,) + trailing,
                    chunks=(rows,) + trailing, dtype=dtype)
            self._pool = {key: grow(g, dsname, (0,), dtype, rows, fill)
                          for key, (dsname, dtype, fill) in _POOLS.items()}

            g = f.create_group("diagnostics")
            self._diag_time = g.create_dataset("time", shape=(0,), maxshape=(None,),
                                               dtype=np.float64, chunks=(1024,))
            self._diag_step = g.create_dataset("step", shape=(0,), maxshape=(None,),
                                               dtype=np.int64, chunks=(1024,))
            self._diag_values = grow(g, "values", (0,), np.float64, 1024, np.nan)
            _describe_layout(f)
            f.flush()
        except BaseException:
            f.close()
            raise

        self._n_snapshots = 0
        self._n_rows = 0  # particle rows
        self._n_diag = 0
        self._schema_nbytes = 0
        self._extras: dict[str, dict] = {}  # name -> schema record
        self._pool_width = {"float": 0, "int": 0}
        self._diag_columns: dict[str, int] = {}
        self._diag_units: dict[str, str] = {}
        self._xdmf = _XdmfText()
        self._closed = False
        self._write_column_attrs()
        self._write_commit()
        self._write_xdmf()

    @classmethod
    def resume(cls, path: str | os.PathLike, step: int, *, xdmf: bool = True,
               diagnostics_buffer: int = 1, units: Mapping[str, str] | None = None) -> "RunWriter":
        """Reopen the run file ``path`` to continue it after step ``step``: the snapshots and
        diagnostics rows committed for steps <= ``step`` are kept, later ones are dropped (a
        run killed after its last checkpoint wrote them; the continued run writes them anew).
        A file of format version 1 keeps its version (its earlier snapshots keep their meaning;
        the reader handles each snapshot by what it holds) and gets the units attributes."""
        self = cls.__new__(cls)
        self.path = Path(path)
        self._units = {str(k): str(v) for k, v in (units or {}).items()}
        self._diag_buffer = []
        self._diag_buffer_rows = max(1, int(diagnostics_buffer))
        self.xdmf_path = self.path.with_suffix(".xdmf") if xdmf else None
        f = h5py.File(self.path, "r+")
        self._file = f
        try:
            self._commit = f["commit"]
            self._schema = f["schema"]
            g = f["snapshots"]
            self._snap = {k: g[k] for k in ("time", "step", "offset", "count")}
            self._present = g["extra_present"]
            g = f["particles"]
            self._core = {name: g[name] for name in CORE_FIELDS}
            self._pool = {key: g[dsname] for key, (dsname, _, _) in _POOLS.items()}
            g = f["diagnostics"]
            self._diag_time, self._diag_step, self._diag_values = g["time"], g["step"], g["values"]
            n_snap, n_diag, n_schema, _ = (int(x) for x in self._commit[()])
            for key in ("last_good_snapshot", "failed_step"):  # the continued run has not failed (yet)
                if key in f.attrs:
                    del f.attrs[key]
            steps = self._snap["step"][:n_snap]
            keep = int(np.count_nonzero(steps <= step))
            self._n_snapshots = keep
            self._n_rows = int(self._snap["offset"][keep - 1] + self._snap["count"][keep - 1]) if keep else 0
            self._n_diag = int(np.count_nonzero(self._diag_step[:n_diag] <= step))
            self._schema_nbytes = n_schema
            self._extras, self._diag_columns, self._diag_units = {}, {}, {}
            self._pool_width = {"float": 0, "int": 0}
            raw = bytes(self._schema[:n_schema]).decode("utf-8")
            for line in raw.split("\n"):
                if not line.strip():
                    continue
                rec = json.loads(line)
                if rec["kind"] == "extra":
                    self._extras[rec["name"]] = rec
                    self._pool_width[rec["pool"]] = max(self._pool_width[rec["pool"]], rec["column"] + rec["width"])
                elif rec["kind"] == "diagnostic":
                    self._diag_columns[rec["name"]] = rec["column"]
                    self._diag_units[rec["name"]] = rec.get("units", _units.diagnostic_units(rec["name"]))
            for rec in self._extras.values():  # a version-1 file: the tables' units
                rec.setdefault("units", _units.field_units(rec["name"]))
                rec.setdefault("description", _units.field_description(rec["name"]))
            self._xdmf = _XdmfText()
            by_index = sorted(self._extras.values(), key=lambda r: r["index"])
            for s in range(keep):
                present = self._present[s, :] if self._present.shape[1] else np.zeros(0)
                ex = [r for r in by_index if r["index"] < present.size and present[r["index"]]]
                self._xdmf.add(_xdmf_grid(self.path.name, s, float(self._snap["time"][s]), int(self._snap["step"][s]),
                                          int(self._snap["offset"][s]), int(self._snap["count"][s]), ex),
                               self._pool_width)
            self._closed = False
            _describe_layout(f)
            self._write_column_attrs()
            self._write_commit()
            self._write_xdmf()
        except BaseException:
            f.close()
            raise
        return self

    # ---- internals ---------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"RunWriter for {self.path} is closed")

    def _append_schema(self, record: dict) -> None:
        data = np.frombuffer((json.dumps(record) + "\n").encode("utf-8"), dtype=np.uint8)
        start = self._schema_nbytes
        self._schema.resize((start + data.size,))
        self._schema[start:start + data.size] = data
        self._schema_nbytes += data.size

    def _write_column_attrs(self) -> None:
        """The self-description of the column tables (format.py): which field or diagnostic each
        column holds, with its units; rewritten whenever a column is added, before the commit."""
        by_index = sorted(self._extras.values(), key=lambda r: r["index"])
        for pool, ds in self._pool.items():
            names, comps, units, descr, dtypes = [], [], [], [], []
            for rec in sorted((r for r in by_index if r["pool"] == pool), key=lambda r: r["column"]):
                for k in range(rec["width"]):
                    names.append(rec["name"])
                    comps.append(k)
                    units.append(rec.get("units", ""))
                    descr.append(rec.get("description", ""))
                    dtypes.append(np.dtype(rec["dtype"]).name)
            _set_str_list_attr(ds, "columns", names)
            ds.attrs["component"] = np.asarray(comps, dtype=np.int64)
            _set_str_list_attr(ds, "units", units)
            _set_str_list_attr(ds, "column_descriptions", descr)
            _set_str_list_attr(ds, "dtypes", dtypes)
        _set_str_list_attr(self._present, "columns", [r["name"] for r in by_index])
        diag = sorted(self._diag_columns.items(), key=lambda kv: kv[1])
        _set_str_list_attr(self._diag_values, "columns", [name for name, _ in diag])
        _set_str_list_attr(self._diag_values, "units", [self._diag_units.get(name, "") for name, _ in diag])

    def _write_commit(self, closed: int = 0) -> None:
        self._file.flush()  # data first ...
        self._commit[:] = np.array([self._n_snapshots, self._n_diag, self._schema_nbytes, closed],
                                   dtype=np.int64)
        self._file.flush()  # ... then the counts that make it visible

    # ---- snapshots ---------------------------------------------------------------------
    def write_snapshot(self, time: float, step: int, particles, extra: Mapping[str, Any] | None = None,
                       *, pressure: Any | None = None) -> int:
        """Write the live particles (and ``extra`` per-particle arrays); returns the snapshot index.

        ``particles`` is a :class:`~porescale.particles.ParticleSet` (anything with
        ``position``, ``velocity``, ``pressure``, ``phase`` and ``ident`` attributes).
        ``pressure`` (n,): the values of the core field ``pressure``, which is the *physical*
        pressure [Pa]; None takes ``particles.pressure`` (a run with per-phase pressure offsets
        passes ``sim.physical_pressure()``, see :func:`porescale.io.fields.snapshot_fields`).  Each
        extra array has shape (n,) or (n, k) with n the live particle count; its name, shape
        and dtype are fixed by its first appearance (later values are cast to that dtype).
        """
        self._check_open()
        self._write_diagnostics_block()
        core = {}
        for name, (trailing, dtype) in CORE_FIELDS.items():
            value = pressure if name == "pressure" and pressure is not None else getattr(particles, name)
            core[name] = np.asarray(value)
        n = core["position"].shape[0] if core["position"].ndim == 2 else -1
        for name, (trailing, dtype) in CORE_FIELDS.items():
            if core[name].shape != (n,) + trailing:
                raise ValueError(f"particle field {name!r} has shape {core[name].shape}, "
                                 f"expected {(n,) + trailing}")
        extras = {}
        for name, value in (extra or {}).items():
            name = str(name)
            if name in CORE_FIELDS or not name:
                raise ValueError(f"invalid extra field name {name!r}")
            arr = np.asarray(value)
            if arr.ndim not in (1, 2) or arr.shape[0] != n:
                raise ValueError(f"extra field {name!r} has shape {arr.shape}; expected ({n},) "
                                 f"or ({n}, k)")
            rec = self._extras.get(name)
            if rec is not None:
                if list(arr.shape[1:]) != rec["shape"]:
                    raise ValueError(f"extra field {name!r} has shape {arr.shape}; it was first "
                                     f"written with trailing shape {tuple(rec['shape'])}")
                try:
                    arr = arr.astype(np.dtype(rec["dtype"]), casting="same_kind")
                except TypeError as exc:
                    raise TypeError(f"extra field {name!r}: {exc}") from None
            else:
                _extra_pool(arr.dtype)  # validates the dtype
            extras[name] = arr

        # new extras: schema records and pool columns
        new_columns = False
        for name, arr in extras.items():
            if name in self._extras:
                continue
            pool = _extra_pool(arr.dtype)
            width = 1 if arr.ndim == 1 else int(arr.shape[1])
            rec = {"kind": "extra", "name": name, "index": len(self._extras), "pool": pool,
                   "column": self._pool_width[pool], "width": width,
                   "shape": list(arr.shape[1:]), "dtype": arr.dtype.str,
                   "units": self._units.get(name, _units.field_units(name)),
                   "description": _units.field_description(name)}
            self._pool_width[pool] += width
            self._extras[name] = rec
            self._append_schema(rec)
            new_columns = True

        s, r0, r1 = self._n_snapshots, self._n_rows, self._n_rows + n
        for name, ds in self._core.items():
            ds.resize(r1, axis=0)
            if n:
                ds[r0:r1] = core[name].astype(CORE_FIELDS[name][1], copy=False)
        for key, ds in self._pool.items():
            ds.resize((r1, self._pool_width[key]))
        for name, arr in extras.items():
            rec = self._extras[name]
            if n:
                c = rec["column"]
                block = _to_pool(arr, rec["pool"]).reshape(n, rec["width"])
                self._pool[rec["pool"]][r0:r1, c:c + rec["width"]] = block
        present = np.zeros(len(self._extras), dtype=np.int8)
        for name in extras:
            present[self._extras[name]["index"]] = 1
        self._present.resize((s + 1, len(self._extras)))
        if present.size:
            self._present[s, :] = present
        for key, value in (("time", float(time)), ("step", int(step)), ("offset", r0),
                           ("count", n)):
            ds = self._snap[key]
            ds.resize((s + 1,))
            ds[s] = value
        if new_columns:
            self._write_column_attrs()
        self._n_snapshots += 1
        self._n_rows = r1
        self._write_commit()
        if self.xdmf_path is not None:
            self._xdmf.add(_xdmf_grid(self.path.name, s, float(time), int(step), r0, n,
                                      [self._extras[name] for name in extras]), self._pool_width)
            self._write_xdmf()
        return s

    # ---- diagnostics -------------------------------------------------------------------
    def append_diagnostics(self, time: float, step: int, values: Mapping[str, float]) -> int:
        """Append one row (``time``, ``step`` and scalar ``values``); returns the row index.

        A name not seen before becomes a new column whose earlier rows are NaN; a name missing
        from a row is NaN in that row.  Values are stored as float64.
        """
        self._check_open()
        row = {}
        for name, value in values.items():
            name = str(name)
            if name in _RESERVED_DIAGNOSTICS or not name:
                raise ValueError(f"invalid diagnostic name {name!r}")
            arr = np.asarray(value)
            if arr.size != 1 or arr.dtype.kind not in "biuf":
                raise ValueError(f"diagnostic {name!r} must be a real scalar, got {value!r}")
            row[name] = float(arr.reshape(()))
        self._diag_buffer.append((float(time), int(step), row))
        t = self._n_diag + len(self._diag_buffer) - 1
        if len(self._diag_buffer) >= self._diag_buffer_rows:
            self.flush_diagnostics()
        return t

    def flush_diagnostics(self) -> None:
        """Write the buffered diagnostics rows and commit them (no-op when none are waiting)."""
        if self._diag_buffer and not self._closed:
            self._write_diagnostics_block()
            self._write_commit()

    def _write_diagnostics_block(self) -> None:
        rows = self._diag_buffer
        if not rows:
            return
        new_columns = False
        for _, _, row in rows:
            for name in row:
                if name not in self._diag_columns:
                    self._diag_columns[name] = len(self._diag_columns)
                    units = self._units.get(name, _units.diagnostic_units(name))
                    self._diag_units[name] = units
                    self._append_schema({"kind": "diagnostic", "name": name,
                                         "column": self._diag_columns[name], "units": units})
                    new_columns = True
        t0, k = self._n_diag, len(rows)
        block = np.full((k, len(self._diag_columns)), np.nan)
        for r, (_, _, row) in enumerate(rows):
            for name, value in row.items():
                block[r, self._diag_columns[name]] = value
        self._diag_values.resize((t0 + k, len(self._diag_columns)))
        if block.size:
            self._diag_values[t0:t0 + k, :] = block
        self._diag_time.resize((t0 + k,))
        self._diag_time[t0:t0 + k] = np.array([r[0] for r in rows])
        self._diag_step.resize((t0 + k,))
        self._diag_step[t0:t0 + k] = np.array([r[1] for r in rows], dtype=np.int64)
        if new_columns:
            self._write_column_attrs()
        self._n_diag += k
        self._diag_buffer = []

    # ---- XDMF --------------------------------------------------------------------------
    def _write_xdmf(self) -> None:
        if self.xdmf_path is None:
            return
        text = self._xdmf.text(self._n_rows)
        tmp = self.xdmf_path.with_name(self.xdmf_path.name + ".tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.xdmf_path)

    def mark_last_good(self, snapshot: int, failed_step: int) -> None:
        """Record that snapshot ``snapshot`` is the last good state of a run that failed at step
        ``failed_step`` (file attributes ``last_good_snapshot``, ``failed_step``)."""
        self._check_open()
        self._file.attrs["last_good_snapshot"] = int(snapshot)
        self._file.attrs["failed_step"] = int(failed_step)
        self._write_commit()

    # ---- closing -----------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def snapshot_count(self) -> int:
        return self._n_snapshots

    def close(self) -> None:
        """Mark the run as cleanly closed and close the file (idempotent)."""
        if self._closed:
            return
        try:
            self._write_diagnostics_block()
            self._write_commit(closed=1)
        finally:
            self._closed = True
            self._file.close()

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _describe_layout(f: h5py.File) -> None:
    """``units`` and ``description`` attributes of the datasets of the fixed layout (the column
    tables get per-column ``units`` from :meth:`RunWriter._write_column_attrs`)."""
    for path, (units, description) in _units.DATASETS.items():
        if path not in f:
            continue
        if path not in _COLUMN_TABLES:
            _set_str_attr(f[path], "units", units)
        _set_str_attr(f[path], "description", description)
    for name in CORE_FIELDS:
        ds = f[f"particles/{name}"]
        _set_str_attr(ds, "units", _units.field_units(name))
        _set_str_attr(ds, "description", _units.field_description(name))


#: datasets whose ``units`` attribute is an array, one entry per column
_COLUMN_TABLES = ("diagnostics/values", "particles/extra_float", "particles/extra_int")
