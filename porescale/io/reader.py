"""Reading a run file: :func:`open_run` and the :class:`Run` / :class:`Snapshot` views.

``open_run`` reads the file back, also while the writer is still running or after it was killed;
it trusts the ``/commit`` record only (see :mod:`porescale.io.writer`).  It reads files of format
versions 1 and 2 (:mod:`porescale.io.format`); a version-1 snapshot is presented with the
version-2 names (``pressure`` the physical pressure, ``pressure_reduced`` the reduced one) and
the units of :mod:`porescale.io.units`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Sequence
from pathlib import Path

import h5py
import numpy as np

from porescale.io import units as _units
from porescale.io.format import _POOLS, CORE_FIELDS, FORMAT, READABLE_VERSIONS, _from_pool, _read_str


class Snapshot:
    """One snapshot: ``time`` [s], ``step``, ``index``, the per-particle arrays in ``fields`` and
    their ``units`` (field name -> units, those of the run)."""

    __slots__ = ("index", "time", "step", "fields", "units")

    def __init__(self, index: int, time: float, step: int, fields: dict[str, np.ndarray],
                 units: dict[str, str] | None = None):
        self.index = index
        self.time = time
        self.step = step
        self.fields = fields
        self.units = {name: (units or {}).get(name, "") for name in fields}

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


def _open(path: Path) -> h5py.File:
    """``path`` opened for reading.  No file lock: the writer of a running simulation keeps the
    file open, and the reader trusts the ``/commit`` record only.  A format-1 file written in SWMR
    mode whose writer was killed is refused by a plain open; it is opened as a SWMR reader."""
    try:
        return h5py.File(path, "r", locking=False)
    except OSError:
        return h5py.File(path, "r", libver="latest", swmr=True, locking=False)


#: attempts to read a file that a running writer is changing (a read can meet a half-written
#: write; the writer's writes take milliseconds), and the pause between them [s]
_TRIES, _PAUSE = 40, 0.05


class Run:
    """A run file opened for reading (use :func:`open_run`).

    Attributes: ``config``, ``metadata`` (dicts), ``attrs`` (file attributes: format and library
    versions), ``diagnostics`` (name -> array over the committed rows, including ``time`` and
    ``step``), ``diagnostics_units`` (name -> units, the same keys), ``units`` and
    ``descriptions`` (per-particle field name -> units / description: the core fields and every
    extra field of the run), ``snapshots`` (:class:`SnapshotSequence`), ``closed_cleanly`` (the
    writer called ``close()``).  :meth:`diagnostics_frame` gives the diagnostics as a pandas
    DataFrame.  ``refresh()`` picks up what a still-running writer has committed since.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._file = _open(self.path)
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
            self.format_version = int(self.attrs.get("format_version", 1))
            if self.format_version not in READABLE_VERSIONS:
                raise ValueError(f"{self.path}: run file format version {self.format_version} is newer than this "
                                 f"porescale reads ({', '.join(map(str, READABLE_VERSIONS))}); update porescale")
            self.config = json.loads(_read_str(f["config"]))
            self.metadata = json.loads(_read_str(f["metadata"]))
            self.snapshots = SnapshotSequence(self)
            self._ds: dict[str, h5py.Dataset] = {}
            self.refresh()
        except BaseException:
            self.close()
            raise

    def refresh(self) -> None:
        """Re-read the commit record (and schema, index, diagnostics) from the file.  A file not in
        SWMR mode is reopened first (HDF5 caches its metadata per open), and a read that meets a
        write of a running writer in progress is tried again."""
        import time

        for attempt in range(_TRIES):
            try:
                if self._ds and not self._file.swmr_mode or attempt:
                    self._reopen()
                self._refresh()
                return
            except (OSError, RuntimeError, KeyError, ValueError):
                if attempt == _TRIES - 1:
                    raise
                time.sleep(_PAUSE)

    def _refresh(self) -> None:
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
        diag_units = {name: _units.diagnostic_units(name) for name in ("time", "step")}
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
                diag_units[rec["name"]] = rec.get("units", _units.diagnostic_units(rec["name"]))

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
        units = {name: _units.field_units(name) for name in CORE_FIELDS}
        descriptions = {name: _units.field_description(name) for name in CORE_FIELDS}
        for name in CORE_FIELDS:  # a version-2 file says so itself
            d = ds(f"particles/{name}")
            for table, key in ((units, "units"), (descriptions, "description")):
                v = d.attrs.get(key)
                if v is not None:
                    table[name] = v.decode("utf-8") if isinstance(v, bytes) else str(v)
        for name in sorted(extras, key=lambda k: extras[k]["index"]):
            rec = extras[name]
            shown = self._shown_name(name)
            units[shown] = rec.get("units", _units.field_units(shown))
            descriptions[shown] = rec.get("description", _units.field_description(shown))
        if self._v1_physical is not None:  # version 1: the reduced pressure was the core field
            units["pressure_reduced"] = units.get("pressure", "Pa")
            descriptions["pressure_reduced"] = _units.field_description("pressure_reduced")
            descriptions["pressure"] = _units.field_description("pressure")
        self.units = units
        self.descriptions = descriptions

        dtime, dstep, dvals = (ds(f"diagnostics/{k}") for k in ("time", "step", "values"))
        n_diag = min(n_diag, dtime.shape[0], dstep.shape[0], dvals.shape[0])
        values = dvals[:n_diag] if dvals.shape[1] else np.zeros((n_diag, 0))
        diagnostics = {"time": dtime[:n_diag], "step": dstep[:n_diag]}
        for name, col in sorted(diag_cols.items(), key=lambda kv: kv[1]):
            diagnostics[name] = (values[:, col].copy() if col < values.shape[1]
                                 else np.full(n_diag, np.nan))
        self.diagnostics = diagnostics
        self.diagnostics_units = {name: diag_units.get(name, "") for name in diagnostics}

    def diagnostics_frame(self):
        """The diagnostics as a ``pandas.DataFrame`` (one row per committed row, columns ``time``,
        ``step`` and every diagnostic, in order of first appearance) with the units in
        ``df.attrs["units"]`` (column -> units).  Needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Run.diagnostics_frame needs pandas (pip install pandas); run.diagnostics is "
                              "the same data as a dict of numpy arrays") from None
        df = pd.DataFrame({name: np.asarray(v) for name, v in self.diagnostics.items()})
        df.attrs["units"] = dict(self.diagnostics_units)
        return df

    # version 1: ``pressure`` was the reduced pressure, ``pressure_physical`` the physical one
    @property
    def _v1_physical(self) -> dict | None:
        if self.format_version >= 2:
            return None
        return self._extras.get("pressure_physical")

    def _shown_name(self, name: str) -> str:
        return "pressure" if name == "pressure_physical" and self.format_version < 2 else name

    @property
    def extra_fields(self) -> list[str]:
        """Names of the extra per-particle fields (in order of first appearance; for a version-1
        file with ``pressure_physical``: ``pressure_reduced`` in its place)."""
        names = sorted(self._extras, key=lambda k: self._extras[k]["index"])
        if self._v1_physical is not None:
            names = list(dict.fromkeys("pressure_reduced" if n == "pressure_physical" else n for n in names))
        return names

    def _read_snapshot(self, i: int) -> Snapshot:
        """Snapshot ``i``.  A SWMR reader can see a writer's new dataset extent before the file's
        end-of-allocation it cached at open ("addr overflow"); the file is then reopened and the
        read tried again (the committed snapshots never change, so ``i`` stays valid)."""
        import time

        for attempt in range(_TRIES):
            try:
                return self._read_snapshot_once(i)
            except OSError:
                if attempt == _TRIES - 1:
                    raise
                time.sleep(_PAUSE)
                self._reopen()
                self.refresh()

    def _reopen(self) -> None:
        """Close and open the file again (HDF5 caches its metadata and end-of-allocation per open)."""
        self._file.close()
        self._file = _open(self.path)
        self._ds = {}

    def _read_snapshot_once(self, i: int) -> Snapshot:
        ds = self._ds
        off, n = int(self._snap_offset[i]), int(self._snap_count[i])
        fields = {name: ds[f"particles/{name}"][off:off + n] for name in CORE_FIELDS}
        for name in sorted(self._extras, key=lambda k: self._extras[k]["index"]):
            rec = self._extras[name]
            idx = rec["index"]
            if idx >= self._present.shape[1] or not self._present[i, idx]:
                continue
            dsname = _POOLS[rec["pool"]][0]
            c, w = rec["column"], rec["width"]
            block = ds[f"particles/{dsname}"][off:off + n, c:c + w]
            block = block.reshape((n,) + tuple(rec["shape"]))
            fields[name] = _from_pool(block, np.dtype(rec["dtype"]))
        if "pressure_physical" in fields and self.format_version < 2:
            fields["pressure_reduced"] = fields["pressure"]
            fields["pressure"] = fields.pop("pressure_physical")
        return Snapshot(i, float(self._snap_time[i]), int(self._snap_step[i]), fields, self.units)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (f"Run({str(self.path)!r}, snapshots={len(self.snapshots)}, "
                f"diagnostic_rows={len(self.diagnostics['time'])}, "
                f"closed_cleanly={self.closed_cleanly})")


def open_run(path: str | os.PathLike) -> Run:
    """Open a run file read-only (works while the writer runs and after it was killed)."""
    return Run(path)
