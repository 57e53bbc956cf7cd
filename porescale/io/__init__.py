"""Run output: one HDF5 file per run (plus an XDMF index for ParaView) and ``summary.json``.

Writing
-------
``RunWriter(path, config, metadata)`` creates ``path`` (HDF5) and ``path.with_suffix(".xdmf")``.
``write_snapshot`` stores the live particle fields, ``append_diagnostics`` appends one row of
scalar time series; both are *committed* before they return (see "Robustness").  ``open_run``
reads the file back, also while the writer is still running or after it was killed.

HDF5 layout (``format = "porescale-run"``, ``format_version = 1``)
------------------------------------------------------------------
Snapshots are stored concatenated: the rows of snapshot ``s`` are
``offset[s] : offset[s] + count[s]`` of every ``/particles/*`` dataset, so the particle count
may change from one snapshot to the next.  All growing datasets are chunked with unlimited
maximum shape::

    /                           attrs: format, format_version, porescale_version,
                                       h5py_version, hdf5_version, created (UTC, ISO 8601)
    /config                     scalar UTF-8 string: the run config as JSON
    /metadata                   scalar UTF-8 string: the metadata dict as JSON
    /commit                     int64 (4,): [n_snapshots, n_diagnostic_rows, schema_nbytes, closed]
    /schema                     uint8 (B,): JSON lines, one record per extra field or diagnostic
                                column (see below); only the first schema_nbytes are committed
    /snapshots/time             float64 (S,)
    /snapshots/step             int64   (S,)
    /snapshots/offset           int64   (S,)   first row of the snapshot in /particles/*
    /snapshots/count            int64   (S,)   number of particles in the snapshot
    /snapshots/extra_present    int8    (S, E) 1 where extra field e was written in snapshot s
    /particles/position         float64 (R, 2)
    /particles/velocity         float64 (R, 2)
    /particles/pressure         float64 (R,)
    /particles/phase            int8    (R,)
    /particles/ident            int64   (R,)
    /particles/extra_float      float64 (R, Cf)  columns of the floating-point extra fields
    /particles/extra_int        int64   (R, Ci)  columns of the integer and boolean extra fields
    /diagnostics/time           float64 (T,)
    /diagnostics/step           int64   (T,)
    /diagnostics/values         float64 (T, K)   one column per diagnostic name, NaN-filled

Schema records (one JSON object per line of ``/schema``)::

    {"kind": "extra", "name": "density", "index": e, "pool": "float" | "int",
     "column": c, "width": k, "shape": [] | [k], "dtype": "<f8"}
    {"kind": "diagnostic", "name": "kinetic_energy", "column": c}

An extra field of shape (n,) occupies one column of its pool, one of shape (n, k) occupies ``k``
consecutive columns.  Extras are stored exactly: floats up to 64 bits in ``extra_float``;
booleans and integers (uint64 bit-cast) in ``extra_int``; the original dtype is restored on read.
Extra fields need not be written in every snapshot (``extra_present``), and diagnostic names
may appear at any row (earlier rows read as NaN).  Diagnostic values are stored as float64.

Robustness
----------
The file is written in SWMR (single-writer/multiple-reader) mode with ``libver="latest"``.
This is not optional: a ``libver="latest"`` file (superblock v3) that is open for ordinary
writing carries a "file open for write" flag, and if the writer is SIGKILLed the flag stays set
and HDF5 refuses to open the file at all (``h5clear`` needed).  Under SWMR, HDF5 orders its
metadata writes so that the file on disk is consistent at every moment, and a SWMR reader may
open a file whose writer is alive or dead.  SWMR forbids creating new objects after it has
started, which is why the layout is fixed at creation: fields and diagnostic names that appear
later become new *columns* of pre-created 2-D datasets (resizing is allowed) named in the
append-only ``/schema`` log, rather than new datasets.

Every write first extends and fills the data datasets, flushes, and only then writes the new
counts into ``/commit`` and flushes again.  Readers trust ``/commit`` only, so a snapshot or
diagnostics row that was being written when the writer died is ignored.

XDMF
----
``<stem>.xdmf`` (XDMF 3) holds a temporal collection with one Polyvertex grid per snapshot; its
``DataItem``\\s are HyperSlabs selecting the snapshot's rows (and, for extras, columns) of the
datasets above.  Positions are the XY geometry, ``velocity`` and other (n, 2)/(n, 3) fields are
Vector attributes, the rest Scalar.  The file is rewritten (atomically, via ``os.replace``) after
each snapshot, so it is valid at any time and lists the committed snapshots.  (If the writer dies
in the middle of a snapshot the HDF5 datasets can be longer than the XDMF declares; the
referenced rows are still the right ones, and VTK's XDMF reader accepts this.)  The files were
checked with VTK's ``vtkXdmfReader`` (ParaView's "XDMF Reader"): times, point counts and
values match; an empty snapshot (0 particles) reads as an empty grid, with warnings.

ParaView, ``h5ls`` and other tools open HDF5 files non-SWMR, so they refuse the file while the
writer is running, and also after it was killed (its "open for SWMR write" flag is still set)
until :func:`clear_status_flags` (the equivalent of ``h5clear -s``) has been run on it.  A cleanly
closed file has no flags set.

``summary.json``
----------------
``write_summary`` writes pretty JSON with sorted keys.  numpy scalars and arrays become plain
numbers and (nested) lists, tuples become lists, paths strings.  Non-finite floats are written
as the *strings* ``"NaN"``, ``"Infinity"`` and ``"-Infinity"`` (the file is strict JSON);
``read_summary`` turns exactly these strings back into floats, so a summary round-trips.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import subprocess
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape, quoteattr

import h5py
import numpy as np

FORMAT = "porescale-run"
FORMAT_VERSION = 1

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
# git
# ---------------------------------------------------------------------------------------------
def git_revision(path: str | os.PathLike = ".", dirty: bool = False) -> str | None:
    """The commit hash of ``HEAD`` of the git work tree containing ``path``.

    With ``dirty=True`` ``"-dirty"`` is appended when tracked files have uncommitted changes.
    Returns None when git is missing, ``path`` is not in a repository, the repository has no
    commit yet, or anything else goes wrong; never raises.
    """
    try:
        p = Path(path)
        cwd = p if p.is_dir() else p.parent
        out = subprocess.run(["git", "rev-parse", "--verify", "-q", "HEAD"], cwd=cwd,
                             capture_output=True, text=True, timeout=10)
        rev = out.stdout.strip()
        if out.returncode != 0 or not rev:
            return None
        if dirty:
            st = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
                                capture_output=True, text=True, timeout=10)
            if st.returncode == 0 and st.stdout.strip():
                rev += "-dirty"
        return rev
    except Exception:  # noqa: BLE001 - documented: never raises
        return None


# ---------------------------------------------------------------------------------------------
# summary.json
# ---------------------------------------------------------------------------------------------
_NONFINITE_OUT = {"nan": "NaN", "inf": "Infinity", "-inf": "-Infinity"}
_NONFINITE_IN = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def _summary_path(path: str | os.PathLike) -> Path:
    p = Path(path)
    return p if p.suffix.lower() == ".json" else p / "summary.json"


def _to_plain(obj: Any) -> Any:
    """Recursively convert to plain JSON values; non-finite floats become marker strings."""
    if isinstance(obj, np.ndarray):
        return _to_plain(obj.tolist())
    if isinstance(obj, np.generic):
        return _to_plain(obj.item())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else _NONFINITE_OUT[repr(obj)]
    if isinstance(obj, Mapping):
        return {str(k): _to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        items = sorted(obj) if isinstance(obj, (set, frozenset)) else obj
        return [_to_plain(v) for v in items]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, complex):
        raise TypeError("complex numbers are not supported in summary.json")
    try:  # other number types (fractions, decimals, ...)
        return _to_plain(float(obj))
    except (TypeError, ValueError):
        raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable") from None


def _from_plain(obj: Any) -> Any:
    if isinstance(obj, str):
        return _NONFINITE_IN.get(obj, obj)
    if isinstance(obj, list):
        return [_from_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _from_plain(v) for k, v in obj.items()}
    return obj


def write_summary(path: str | os.PathLike, summary: Mapping[str, Any]) -> Path:
    """Write ``summary`` as pretty JSON (indent 2, sorted keys) and return the file written.

    ``path`` ending in ``.json`` is the file itself; anything else is a directory (created if
    needed) that receives ``summary.json``.  NaN/inf are written as the strings ``"NaN"``,
    ``"Infinity"``, ``"-Infinity"``; the file is replaced atomically.
    """
    target = _summary_path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_to_plain(dict(summary)), indent=2, sort_keys=True, allow_nan=False)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(text + "\n", encoding="utf-8")
    os.replace(tmp, target)
    return target


def read_summary(path: str | os.PathLike) -> dict:
    """Read a summary written by :func:`write_summary` (``"NaN"``/``"Infinity"`` -> floats)."""
    with open(_summary_path(path), encoding="utf-8") as fh:
        return _from_plain(json.load(fh))


# ---------------------------------------------------------------------------------------------
# writer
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
    """

    def __init__(self, path: str | os.PathLike, config: Any, metadata: Any | None = None, *,
                 chunk_rows: int = 8192, xdmf: bool = True, overwrite: bool = True,
                 diagnostics_buffer: int = 1):
        self.path = Path(path)
        self._diag_buffer: list[tuple[float, int, dict]] = []
        self._diag_buffer_rows = max(1, int(diagnostics_buffer))
        self.xdmf_path = self.path.with_suffix(".xdmf") if xdmf else None
        config = _as_plain_dict(config, "config")
        metadata = _as_plain_dict(metadata, "metadata")
        config_json, metadata_json = _dumps(config), _dumps(metadata)  # fail before creating
        self.path.parent.mkdir(parents=True, exist_ok=True)

        import porescale

        f = h5py.File(self.path, "w" if overwrite else "w-", libver="latest")
        self._file = f
        try:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["porescale_version"] = getattr(porescale, "__version__", "unknown")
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
            f.flush()
            f.swmr_mode = True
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
        self._xdmf = _XdmfText()
        self._closed = False
        self._write_commit()
        self._write_xdmf()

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

    def _write_commit(self, closed: int = 0) -> None:
        self._file.flush()  # data first ...
        self._commit[:] = np.array([self._n_snapshots, self._n_diag, self._schema_nbytes, closed],
                                   dtype=np.int64)
        self._file.flush()  # ... then the counts that make it visible

    # ---- snapshots ---------------------------------------------------------------------
    def write_snapshot(self, time: float, step: int, particles, extra: Mapping[str, Any] | None = None
                       ) -> int:
        """Write the live particles (and ``extra`` per-particle arrays); returns the snapshot index.

        ``particles`` is a :class:`~porescale.particles.ParticleSet` (anything with
        ``position``, ``velocity``, ``pressure``, ``phase`` and ``ident`` attributes).  Each
        extra array has shape (n,) or (n, k) with n the live particle count; its name, shape
        and dtype are fixed by its first appearance (later values are cast to that dtype).
        """
        self._check_open()
        self._write_diagnostics_block()
        core = {}
        for name, (trailing, dtype) in CORE_FIELDS.items():
            core[name] = np.asarray(getattr(particles, name))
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
        for name, arr in extras.items():
            if name in self._extras:
                continue
            pool = _extra_pool(arr.dtype)
            width = 1 if arr.ndim == 1 else int(arr.shape[1])
            rec = {"kind": "extra", "name": name, "index": len(self._extras), "pool": pool,
                   "column": self._pool_width[pool], "width": width,
                   "shape": list(arr.shape[1:]), "dtype": arr.dtype.str}
            self._pool_width[pool] += width
            self._extras[name] = rec
            self._append_schema(rec)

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
        for _, _, row in rows:
            for name in row:
                if name not in self._diag_columns:
                    self._diag_columns[name] = len(self._diag_columns)
                    self._append_schema({"kind": "diagnostic", "name": name,
                                         "column": self._diag_columns[name]})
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


# ---- XDMF text -------------------------------------------------------------------------------
# Each grid's text is built once, with placeholders for the current lengths of the datasets it
# references (they grow with every snapshot); a rewrite joins the cached grids and substitutes
# the lengths.  The placeholders contain "<", which XML-escaped names cannot.
_XDMF_ROWS, _XDMF_POOL = "<@rows>", {"float": "<@float>", "int": "<@int>"}
_XDMF_HEAD = """<?xml version="1.0" encoding="utf-8"?>
<Xdmf Version="3.0" xmlns:xi="http://www.w3.org/2001/XInclude">
  <Domain>
    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">
"""
_XDMF_TAIL = """    </Grid>
  </Domain>
</Xdmf>
"""


def _number_type(dtype: np.dtype) -> tuple[str, int]:
    dtype = np.dtype(dtype)
    if dtype.kind == "f":
        return "Float", dtype.itemsize
    if dtype.kind == "i":
        return ("Char" if dtype.itemsize == 1 else "Int"), dtype.itemsize
    if dtype.kind in "ub":
        return ("UChar" if dtype.itemsize == 1 else "UInt"), dtype.itemsize
    raise TypeError(f"no XDMF number type for {dtype}")


def _xdmf_hyperslab(ind: str, ref: str, dtype: np.dtype, full: tuple[str, ...],
                    start: tuple[int, ...], count: tuple[int, ...], out: tuple[int, ...]) -> str:
    rank = len(full)
    nt, prec = _number_type(dtype)
    sel = " ".join(map(str, (*start, *(1,) * rank, *count)))
    return (f'{ind}<DataItem ItemType="HyperSlab" Type="HyperSlab" Dimensions="{" ".join(map(str, out))}">\n'
            f'{ind}  <DataItem Dimensions="3 {rank}" Format="XML" NumberType="Int">{sel}</DataItem>\n'
            f'{ind}  <DataItem Dimensions="{" ".join(full)}" NumberType="{nt}" Precision="{prec}" '
            f'Format="HDF">{ref}</DataItem>\n'
            f'{ind}</DataItem>\n')


def _xdmf_grid(h5name: str, index: int, time: float, step: int, offset: int, n: int,
               extras: Sequence[dict]) -> str:
    """The text of one snapshot's grid (with dataset-length placeholders)."""
    ind = " " * 6
    out = [f'{ind}<Grid Name="snapshot_{index:06d}" GridType="Uniform">\n',
           f'{ind}  <Time Value="{time!r}"/>\n',
           f'{ind}  <Information Name="step" Value="{int(step)}"/>\n',
           f'{ind}  <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>\n',
           f'{ind}  <Geometry GeometryType="XY">\n',
           _xdmf_hyperslab(ind + "    ", escape(f"{h5name}:/particles/position"), np.dtype(np.float64),
                           (_XDMF_ROWS, "2"), (offset, 0), (n, 2), (n, 2)),
           f'{ind}  </Geometry>\n']

    def attribute(name: str, kind: str, body: str) -> None:
        out.append(f'{ind}  <Attribute Name={quoteattr(name)} AttributeType="{kind}" Center="Node">\n')
        out.append(body)
        out.append(f'{ind}  </Attribute>\n')

    for name, (trailing, dtype) in CORE_FIELDS.items():
        if name == "position":
            continue
        full = (_XDMF_ROWS,) + tuple(map(str, trailing))
        attribute(name, "Vector" if trailing else "Scalar",
                  _xdmf_hyperslab(ind + "    ", escape(f"{h5name}:/particles/{name}"), dtype, full,
                                  (offset,) + (0,) * len(trailing), (n,) + trailing,
                                  (n,) + trailing))
    for rec in extras:
        w = rec["width"]
        kind = "Scalar" if not rec["shape"] else ("Vector" if w in (2, 3) else "Matrix")
        dsname, dtype, _ = _POOLS[rec["pool"]]
        attribute(rec["name"], kind,
                  _xdmf_hyperslab(ind + "    ", escape(f"{h5name}:/particles/{dsname}"), dtype,
                                  (_XDMF_ROWS, _XDMF_POOL[rec["pool"]]), (offset, rec["column"]),
                                  (n, w), (n,) if not rec["shape"] else (n, w)))
    out.append(f"{ind}</Grid>\n")
    return "".join(out)


class _XdmfText:
    """The XDMF document as cached pieces, so that a rewrite costs one ``str.join``.

    Grid texts carry placeholders for the dataset lengths; the pool widths (which change rarely)
    are substituted when a grid is added (all grids are redone when a width changed), and the
    text is kept split at the row-count placeholder, which changes with every snapshot.
    """

    def __init__(self):
        self.grids: list[str] = []
        self.widths: dict[str, int] = {}
        self.parts: list[str] = [_XDMF_HEAD]

    def _with_widths(self, text: str) -> str:
        for key, token in _XDMF_POOL.items():
            text = text.replace(token, str(self.widths.get(key, 0)))
        return text

    def add(self, grid: str, pool_width: Mapping[str, int]) -> None:
        self.grids.append(grid)
        if dict(pool_width) != self.widths:
            self.widths = dict(pool_width)
            self.parts = self._with_widths(_XDMF_HEAD + "".join(self.grids)).split(_XDMF_ROWS)
            return
        new = self._with_widths(grid).split(_XDMF_ROWS)
        self.parts[-1] += new[0]
        self.parts.extend(new[1:])

    def text(self, n_rows: int) -> str:
        return str(n_rows).join(self.parts) + _XDMF_TAIL


# ---------------------------------------------------------------------------------------------
# reader
# ---------------------------------------------------------------------------------------------
class Snapshot:
    """One snapshot: ``time``, ``step``, ``index`` and the per-particle arrays in ``fields``."""

    __slots__ = ("index", "time", "step", "fields")

    def __init__(self, index: int, time: float, step: int, fields: dict[str, np.ndarray]):
        self.index = index
        self.time = time
        self.step = step
        self.fields = fields

    position = property(lambda self: self.fields["position"])
    velocity = property(lambda self: self.fields["velocity"])
    pressure = property(lambda self: self.fields["pressure"])
    phase = property(lambda self: self.fields["phase"])
    ident = property(lambda self: self.fields["ident"])

    @property
    def count(self) -> int:
        return int(self.fields["position"].shape[0])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def __repr__(self) -> str:
        return (f"Snapshot(index={self.index}, time={self.time!r}, step={self.step}, "
                f"count={self.count}, fields={sorted(self.fields)})")


class SnapshotSequence(Sequence):
    """The committed snapshots of a :class:`Run`; each access reads the snapshot from disk."""

    def __init__(self, run: "Run"):
        self._run = run

    def __len__(self) -> int:
        return self._run._n_snapshots

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        n = len(self)
        i = int(i)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"snapshot index out of range (have {n})")
        return self._run._read_snapshot(i)

    def __iter__(self) -> Iterator[Snapshot]:
        for i in range(len(self)):
            yield self._run._read_snapshot(i)

    @property
    def times(self) -> np.ndarray:
        return self._run._snap_time.copy()

    @property
    def steps(self) -> np.ndarray:
        return self._run._snap_step.copy()


class Run:
    """A run file opened for reading (use :func:`open_run`).

    Attributes: ``config``, ``metadata`` (dicts), ``attrs`` (file attributes: format and library
    versions), ``diagnostics`` (name -> array over the committed rows, including ``time`` and
    ``step``), ``snapshots`` (:class:`SnapshotSequence`), ``closed_cleanly`` (the writer called
    ``close()``).  ``refresh()`` picks up what a still-running writer has committed since.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        try:
            self._file = h5py.File(self.path, "r", libver="latest", swmr=True)
        except OSError:
            # not written in SWMR mode (e.g. copied/repacked by another tool)
            self._file = h5py.File(self.path, "r")
        try:
            f = self._file
            fmt = f.attrs.get("format")
            if isinstance(fmt, bytes):
                fmt = fmt.decode()
            if fmt != FORMAT:
                raise ValueError(f"{self.path} is not a porescale run file (format={fmt!r})")
            self.attrs = {k: (v.decode() if isinstance(v, bytes) else
                              v.item() if isinstance(v, np.generic) else v)
                          for k, v in f.attrs.items()}
            self.config = json.loads(_read_str(f["config"]))
            self.metadata = json.loads(_read_str(f["metadata"]))
            self.snapshots = SnapshotSequence(self)
            self._ds: dict[str, h5py.Dataset] = {}
            self.refresh()
        except BaseException:
            self._file.close()
            raise

    def refresh(self) -> None:
        """Re-read the commit record (and schema, index, diagnostics) from the file."""
        f = self._file
        swmr = f.swmr_mode
        handles = self._ds

        def ds(name):
            d = handles.get(name)
            if d is None:
                d = handles[name] = f[name]
            elif swmr:
                d.refresh()
            return d

        commit = ds("commit")[()]
        n_snap, n_diag, n_schema, closed = (int(x) for x in commit)
        # defensive clamps (a consistent file never needs them)
        snap = {k: ds(f"snapshots/{k}") for k in ("time", "step", "offset", "count")}
        n_snap = min([n_snap] + [d.shape[0] for d in snap.values()])
        schema_ds = ds("schema")
        raw = bytes(schema_ds[: min(n_schema, schema_ds.shape[0])])
        extras: dict[str, dict] = {}
        diag_cols: dict[str, int] = {}
        for line in raw.decode("utf-8", errors="replace").split("\n"):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                break  # a torn record can only be the last one
            if rec.get("kind") == "extra":
                extras[rec["name"]] = rec
            elif rec.get("kind") == "diagnostic":
                diag_cols[rec["name"]] = int(rec["column"])

        self._snap_time = snap["time"][:n_snap]
        self._snap_step = snap["step"][:n_snap]
        self._snap_offset = snap["offset"][:n_snap]
        self._snap_count = snap["count"][:n_snap]
        n_rows = min(ds(f"particles/{name}").shape[0] for name in CORE_FIELDS)
        for key, (dsname, _, _) in _POOLS.items():
            ds(f"particles/{dsname}")
        ok = self._snap_offset + self._snap_count <= n_rows
        if not ok.all():
            n_snap = int(np.argmin(ok))
            self._snap_time, self._snap_step, self._snap_offset, self._snap_count = (
                a[:n_snap] for a in (self._snap_time, self._snap_step, self._snap_offset,
                                     self._snap_count))
        self._n_snapshots = n_snap
        present = ds("snapshots/extra_present")
        self._present = (present[:n_snap] if present.shape[0] >= n_snap and present.size
                         else np.zeros((n_snap, present.shape[1]), np.int8))
        self._extras = extras
        self.closed_cleanly = bool(closed)

        dtime, dstep, dvals = (ds(f"diagnostics/{k}") for k in ("time", "step", "values"))
        n_diag = min(n_diag, dtime.shape[0], dstep.shape[0], dvals.shape[0])
        values = dvals[:n_diag] if dvals.shape[1] else np.zeros((n_diag, 0))
        diagnostics = {"time": dtime[:n_diag], "step": dstep[:n_diag]}
        for name, col in sorted(diag_cols.items(), key=lambda kv: kv[1]):
            diagnostics[name] = (values[:, col].copy() if col < values.shape[1]
                                 else np.full(n_diag, np.nan))
        self.diagnostics = diagnostics

    @property
    def extra_fields(self) -> list[str]:
        """Names of the extra per-particle fields (in order of first appearance)."""
        return sorted(self._extras, key=lambda k: self._extras[k]["index"])

    def _read_snapshot(self, i: int) -> Snapshot:
        ds = self._ds
        off, n = int(self._snap_offset[i]), int(self._snap_count[i])
        fields = {name: ds[f"particles/{name}"][off:off + n] for name in CORE_FIELDS}
        for name in self.extra_fields:
            rec = self._extras[name]
            idx = rec["index"]
            if idx >= self._present.shape[1] or not self._present[i, idx]:
                continue
            dsname = _POOLS[rec["pool"]][0]
            c, w = rec["column"], rec["width"]
            block = ds[f"particles/{dsname}"][off:off + n, c:c + w]
            block = block.reshape((n,) + tuple(rec["shape"]))
            fields[name] = _from_pool(block, np.dtype(rec["dtype"]))
        return Snapshot(i, float(self._snap_time[i]), int(self._snap_step[i]), fields)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (f"Run({str(self.path)!r}, snapshots={len(self.snapshots)}, "
                f"diagnostic_rows={len(self.diagnostics['time'])}, "
                f"closed_cleanly={self.closed_cleanly})")


def _read_str(ds: h5py.Dataset) -> str:
    value = ds[()]
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def open_run(path: str | os.PathLike) -> Run:
    """Open a run file read-only (works while the writer runs and after it was killed)."""
    return Run(path)


# ---------------------------------------------------------------------------------------------
# status flags (what `h5clear -s` does)
# ---------------------------------------------------------------------------------------------
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle``, the checksum of HDF5 metadata."""
    m = 0xFFFFFFFF

    def rot(x, k):
        return ((x << k) | (x >> (32 - k))) & m

    length = len(data)
    a = b = c = (0xDEADBEEF + length + initval) & m
    i = 0
    while length - i > 12:
        a = (a + int.from_bytes(data[i:i + 4], "little")) & m
        b = (b + int.from_bytes(data[i + 4:i + 8], "little")) & m
        c = (c + int.from_bytes(data[i + 8:i + 12], "little")) & m
        a = (a - c) & m; a ^= rot(c, 4); c = (c + b) & m  # noqa: E702
        b = (b - a) & m; b ^= rot(a, 6); a = (a + c) & m  # noqa: E702
        c = (c - b) & m; c ^= rot(b, 8); b = (b + a) & m  # noqa: E702
        a = (a - c) & m; a ^= rot(c, 16); c = (c + b) & m  # noqa: E702
        b = (b - a) & m; b ^= rot(a, 19); a = (a + c) & m  # noqa: E702
        c = (c - b) & m; c ^= rot(b, 4); b = (b + a) & m  # noqa: E702
        i += 12
    tail = data[i:]
    if not tail:
        return c
    tail = tail + b"\0" * (12 - len(tail))
    a = (a + int.from_bytes(tail[0:4], "little")) & m
    b = (b + int.from_bytes(tail[4:8], "little")) & m
    c = (c + int.from_bytes(tail[8:12], "little")) & m
    c ^= b; c = (c - rot(b, 14)) & m  # noqa: E702
    a ^= c; a = (a - rot(c, 11)) & m  # noqa: E702
    b ^= a; b = (b - rot(a, 25)) & m  # noqa: E702
    c ^= b; c = (c - rot(b, 16)) & m  # noqa: E702
    a ^= c; a = (a - rot(c, 4)) & m  # noqa: E702
    b ^= a; b = (b - rot(a, 14)) & m  # noqa: E702
    c ^= b; c = (c - rot(b, 24)) & m  # noqa: E702
    return c


def clear_status_flags(path: str | os.PathLike) -> bool:
    """Clear the "open for (SWMR) write" flags a killed writer left in the file's superblock.

    A SWMR reader (:func:`open_run`) does not need this, but tools that open HDF5 files the
    ordinary way (ParaView via the XDMF file, ``h5ls``, HDFView) refuse a file whose writer died
    ("file is already open for write").  This does what ``h5clear -s`` does: it zeroes the
    consistency flags of the version 2/3 superblock and rewrites its checksum, after checking
    that the stored checksum is the one it computes.  Only use it on a file that no process is
    writing.  Returns True if flags were cleared, False if none were set.
    """
    with open(path, "r+b") as fh:
        size = fh.seek(0, os.SEEK_END)
        base = 0
        while base < size:  # the superblock is at 0, 512, 1024, 2048, ... (after a user block)
            fh.seek(base)
            if fh.read(8) == _HDF5_SIGNATURE:
                break
            base = 512 if base == 0 else 2 * base
        else:
            raise ValueError(f"{path}: no HDF5 superblock found")
        fh.seek(base)
        head = fh.read(12)
        version, size_of_offsets = head[8], head[9]
        if version < 2:
            return False  # version 0/1 superblocks have no status flags
        n = 12 + 4 * size_of_offsets
        fh.seek(base)
        block = bytearray(fh.read(n + 4))
        stored = int.from_bytes(block[n:n + 4], "little")
        if _lookup3(bytes(block[:n])) != stored:
            raise ValueError(f"{path}: superblock checksum mismatch; not modifying the file")
        if block[11] == 0:
            return False
        block[11] = 0
        block[n:n + 4] = _lookup3(bytes(block[:n])).to_bytes(4, "little")
        fh.seek(base)
        fh.write(block)
        fh.flush()
        os.fsync(fh.fileno())
    return True


__all__ = ["RunWriter", "Run", "Snapshot", "SnapshotSequence", "open_run", "write_summary",
           "read_summary", "git_revision", "clear_status_flags", "FORMAT", "FORMAT_VERSION",
           "CORE_FIELDS"]
