"""Copies of a run in formats that other tools read without porescale.

* :func:`export_vtk` -- one VTK XML UnstructuredGrid file (``.vtu``) per snapshot and a ParaView
  collection (``.pvd``) with their times: ParaView ("File > Open" the ``.pvd``), VTK's
  ``vtkXMLUnstructuredGridReader`` and ``meshio.read`` open them.  Each particle is a point with a
  ``vertex`` cell; 2-D vectors get a zero third component (VTK's vectors have three); booleans are
  UInt8.  Each ``.vtu`` holds the snapshot's ``TimeValue`` [s] and ``step`` as field data, and an XML
  comment with the units of its arrays.  meshio cannot read the run's own XDMF: its XDMF readers
  take neither HyperSlab data items nor a point set that changes between time steps (the
  particles move), so the ``.vtu`` files are the way for meshio.
* :func:`write_diagnostics_csv` -- the diagnostics as CSV with the units in the header
  (``time [s],step [-],kinetic_energy [J/m],...``; a name whose units are not known stands
  alone); NaN (a diagnostic absent from a row) is an empty field.

Both read the run through :func:`porescale.io.open_run`, so they work on a run that is still going
or was killed, and on files of every readable format version.  ``porescale export`` is the
command line (``porescale.export_cli``).
"""

from __future__ import annotations

import base64
import csv
import math
import os
from collections.abc import Mapping
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from porescale.io.reader import Run, open_run
from porescale.io.units import with_units

_VTK_TYPES = {"f4": "Float32", "f8": "Float64", "i1": "Int8", "i2": "Int16", "i4": "Int32", "i8": "Int64",
              "u1": "UInt8", "u2": "UInt16", "u4": "UInt32", "u8": "UInt64", "b1": "UInt8"}
_VTK_VERTEX = 1


def _as_run(run: Run | str | os.PathLike) -> tuple[Run, bool]:
    if isinstance(run, Run):
        return run, False
    path = Path(run)
    if path.is_dir():
        path = path / "run.h5"
    return open_run(path), True


def _vtk_array(values: np.ndarray) -> tuple[np.ndarray, str]:
    """(little-endian contiguous array, VTK type name); bool -> UInt8, float16 -> Float32."""
    a = np.asarray(values)
    if a.dtype == np.bool_:
        a = a.astype(np.uint8)
    elif a.dtype.kind == "f" and a.dtype.itemsize < 4:
        a = a.astype(np.float32)
    key = f"{a.dtype.kind}{a.dtype.itemsize}"
    if key not in _VTK_TYPES:
        raise TypeError(f"no VTK type for {a.dtype}")
    return np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<")), _VTK_TYPES[key]


def _data_array(ind: str, values: np.ndarray, name: str | None = None, components: int | None = None) -> str:
    a, vtk_type = _vtk_array(values)
    raw = a.tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    attrs = f'type="{vtk_type}"'
    if name is not None:
        attrs += f" Name={quoteattr(name)}"
    if components is not None:
        attrs += f' NumberOfComponents="{components}"'
    return f'{ind}<DataArray {attrs} format="binary">{payload}</DataArray>\n'


def _point_array(values: np.ndarray, n: int) -> tuple[np.ndarray, int]:
    """(n, k) values as VTK point data: vectors of 2 get a third (zero) component."""
    a = np.asarray(values)
    a = a.reshape(n, int(np.prod(a.shape[1:], dtype=np.int64)))
    k = a.shape[1]
    if k == 2:
        a = np.concatenate([a, np.zeros((n, 1), dtype=a.dtype)], axis=1)
        k = 3
    return a, k


def write_vtu(path: str | os.PathLike, fields: Mapping[str, np.ndarray], time: float = math.nan,
              step: int = -1, units: Mapping[str, str] | None = None) -> Path:
    """One snapshot's ``fields`` (``position`` (n, 2) and any per-particle arrays) as a VTK XML
    UnstructuredGrid of n vertices; written atomically."""
    path = Path(path)
    pos = np.asarray(fields["position"], dtype=np.float64)
    n = int(pos.shape[0])
    units = dict(units or {})
    points = np.zeros((n, 3))
    points[:, : pos.shape[1]] = pos
    names = [k for k in fields if k != "position"]
    scalars = next((k for k in ("pressure",) if k in names), None)
    vectors = next((k for k in ("velocity",) if k in names), None)
    listed = ", ".join(f"{k} [{units[k]}]" if units.get(k) else k for k in ["position", *names])
    out = ['<?xml version="1.0"?>\n',
           "<!-- " + f"porescale snapshot, step {int(step)}, t = {time!r} s; units: {listed}".replace("--", "- -")
           + " -->\n",
           '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n',
           "  <UnstructuredGrid>\n",
           "    <FieldData>\n",
           f'      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{time!r}</DataArray>\n',
           f'      <DataArray type="Int64" Name="step" NumberOfTuples="1" format="ascii">{int(step)}</DataArray>\n',
           "    </FieldData>\n",
           f'    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">\n']
    head = "    <PointData"
    if scalars:
        head += f" Scalars={quoteattr(scalars)}"
    if vectors:
        head += f" Vectors={quoteattr(vectors)}"
    out.append(head + ">\n")
    for name in names:
        a, k = _point_array(fields[name], n)
        out.append(_data_array("        ", a, name, k))
    out.append("    </PointData>\n")
    out.append("    <Points>\n")
    out.append(_data_array("        ", points, "Points", 3))
    out.append("    </Points>\n")
    out.append("    <Cells>\n")
    out.append(_data_array("        ", np.arange(n, dtype=np.int64), "connectivity"))
    out.append(_data_array("        ", np.arange(1, n + 1, dtype=np.int64), "offsets"))
    out.append(_data_array("        ", np.full(n, _VTK_VERTEX, dtype=np.uint8), "types"))
    out.append("    </Cells>\n")
    out.append("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n")
    _write_text(path, "".join(out))
    return path


def _write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def export_vtk(run: Run | str | os.PathLike, out_dir: str | os.PathLike, stem: str = "run",
               snapshots=None) -> list[Path]:
    """Write ``<stem>_<index>.vtu`` for every snapshot of ``run`` (a :class:`Run`, a run file or a
    run folder; ``snapshots``: indices, default all) and ``<stem>.pvd`` listing them with their
    times.  Returns the files written, the ``.pvd`` last."""
    run, opened = _as_run(run)
    out_dir = Path(out_dir)
    try:
        indices = range(len(run.snapshots)) if snapshots is None else [int(i) for i in snapshots]
        written, entries = [], []
        for i in indices:
            snap = run.snapshots[i]
            target = out_dir / f"{stem}_{snap.index:06d}.vtu"
            write_vtu(target, snap.fields, snap.time, snap.step, run.units)
            written.append(target)
            entries.append(f'    <DataSet timestep="{snap.time!r}" group="" part="0" file={quoteattr(target.name)}/>\n')
        pvd = out_dir / f"{stem}.pvd"
        _write_text(pvd, '<?xml version="1.0"?>\n'
                         '<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">\n'
                         "  <Collection>\n" + "".join(entries) + "  </Collection>\n</VTKFile>\n")
        written.append(pvd)
        return written
    finally:
        if opened:
            run.close()


def write_diagnostics_csv(run: Run | str | os.PathLike, path: str | os.PathLike) -> Path:
    """The diagnostics of ``run`` as CSV: a header ``name [units]`` per column, one row per
    committed diagnostics row (floats with 17 significant digits, NaN as an empty field)."""
    run, opened = _as_run(run)
    path = Path(path)
    try:
        names = list(run.diagnostics)
        cols = [np.asarray(run.diagnostics[k]) for k in names]
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow([with_units(k, run.diagnostics_units.get(k, "")) for k in names])
            for r in range(len(cols[0]) if cols else 0):
                w.writerow([_csv_value(c[r]) for c in cols])
        os.replace(tmp, path)
        return path
    finally:
        if opened:
            run.close()


def _csv_value(v) -> str:
    if isinstance(v, (np.integer, int)):
        return str(int(v))
    f = float(v)
    return "" if math.isnan(f) else repr(f)
