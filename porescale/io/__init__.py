"""Run output: one HDF5 file per run (plus an XDMF index for ParaView) and ``summary.json``.

Writing
-------
``RunWriter(path, config, metadata)`` creates ``path`` (HDF5) and ``path.with_suffix(".xdmf")``.
``write_snapshot`` stores the live particle fields, ``append_diagnostics`` appends one row of
scalar time series; both are *committed* before they return (see "Robustness" in
:mod:`porescale.io.writer`).  Every dataset and every column carries its units
(:mod:`porescale.io.units`).  ``open_run`` reads the file back, also while the writer is still
running or after it was killed: ``run.snapshots[-1].pressure``, ``run.units``,
``run.diagnostics`` / ``run.diagnostics_units`` / ``run.diagnostics_frame()`` (pandas).

The package is split by concern; the names below are re-exported here:

* :mod:`porescale.io.format` -- HDF5 layout (documented there and in docs/output.md), schema
  pools, JSON (de)serialisation
* :mod:`porescale.io.units` -- the units and descriptions of fields, diagnostics and datasets
* :mod:`porescale.io.writer` -- :class:`RunWriter` (and the robustness rules it follows)
* :mod:`porescale.io.fields` -- what a snapshot of a simulation writes (``output.fields``)
* :mod:`porescale.io.xdmf` -- the XDMF index for ParaView
* :mod:`porescale.io.reader` -- :func:`open_run`, :class:`Run`, :class:`Snapshot`
* :mod:`porescale.io.export` -- :func:`export_vtk` (``.vtu`` + ``.pvd``: ParaView, VTK, meshio)
  and :func:`write_diagnostics_csv` (``porescale export``)
* :mod:`porescale.io.summary` -- ``summary.json`` and :func:`git_revision`
"""

from __future__ import annotations

from porescale.io.export import export_vtk, write_diagnostics_csv
from porescale.io.format import CORE_FIELDS, FORMAT, FORMAT_VERSION
from porescale.io.reader import Run, Snapshot, SnapshotSequence, open_run
from porescale.io.summary import git_revision, read_summary, write_summary
from porescale.io.writer import RunWriter

__all__ = ["RunWriter", "Run", "Snapshot", "SnapshotSequence", "open_run", "write_summary",
           "read_summary", "git_revision", "FORMAT", "FORMAT_VERSION",
           "CORE_FIELDS", "export_vtk", "write_diagnostics_csv"]
