"""The run opened by the readers of other tools: ParaView's XDMF reader (VTK's ``vtkXdmfReader``)
on ``run.xdmf``, and meshio and VTK on the ``.vtu`` files of ``porescale export --vtk``.

The readers are optional: each test is skipped with the reason when its package is missing
(``pip install meshio`` / ``pip install vtk``).  meshio's XDMF readers cannot open ``run.xdmf``
itself (no HyperSlab data items, one point set for all times), hence the export.
"""

from __future__ import annotations

import argparse
import csv
import math

import numpy as np
import pytest

from porescale.errors import ConfigError
from porescale.io import RunWriter, export_vtk, open_run
from porescale.particles import ParticleSet


def _particles(n: int, seed: int) -> ParticleSet:
    rng = np.random.default_rng(seed)
    ps = ParticleSet.from_arrays(rng.random((n, 2)), rng.integers(0, 3, n), 1.0e-10,
                                 velocity=rng.normal(size=(n, 2)), capacity=n)
    ps.pressure[:] = rng.normal(size=n)
    return ps


def write_run(path):
    """Four snapshots of 30, 17, 0 and 41 particles, extras of every kind, one appearing late."""
    record = []
    with RunWriter(path, {"scene": {"name": "test"}}, {}, chunk_rows=8) as w:
        for k, n in enumerate((30, 17, 0, 41)):
            ps = _particles(n, k)
            rng = np.random.default_rng(100 + k)
            extra = {"density": rng.random(n) * 1000.0, "colour_normal": rng.normal(size=(n, 2)),
                     "neighbours": rng.integers(0, 50, n).astype(np.int32), "contact_line": rng.random(n) > 0.5}
            if k >= 1:
                extra["curvature"] = rng.normal(size=n).astype(np.float32)
            pressure = ps.pressure + 10.0
            t = 0.25 * k
            w.write_snapshot(t, 10 * k, ps, extra, pressure=pressure)
            w.append_diagnostics(t, 10 * k, {"kinetic_energy": float(k), "S_w": 0.5})
            record.append((t, 10 * k, ps, pressure, extra))
    return record


def _expected(ps, pressure, extra):
    fields = {"velocity": ps.velocity, "pressure": pressure, "phase": ps.phase, "ident": ps.ident, **extra}
    return fields


def _as_columns(a, n):
    a = np.asarray(a)
    return a.reshape(n, int(np.prod(a.shape[1:], dtype=np.int64)))


# ---------------------------------------------------------------------------------------------
# ParaView / VTK: the XDMF index
# ---------------------------------------------------------------------------------------------
def test_vtk_xdmf_reader_reads_every_snapshot(tmp_path):
    vtk = pytest.importorskip("vtk", reason="VTK is not installed (pip install vtk): ParaView's XDMF reader "
                                            "is not tried")
    from vtk.util.numpy_support import vtk_to_numpy

    path = tmp_path / "run.h5"
    record = write_run(path)
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(path.with_suffix(".xdmf")))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    key = vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()
    times = [info.Get(key, i) for i in range(info.Length(key))]
    assert times == [t for t, *_ in record]
    for t, _, ps, pressure, extra in record:
        if ps.count == 0:
            continue  # an empty grid reads with VTK warnings (porescale/io/xdmf.py)
        reader.UpdateTimeStep(t)
        grid = reader.GetOutputDataObject(0)
        n = ps.count
        assert grid.GetNumberOfPoints() == n
        np.testing.assert_array_equal(vtk_to_numpy(grid.GetPoints().GetData())[:, :2], ps.position)
        pd = grid.GetPointData()
        for name, want in _expected(ps, pressure, extra).items():
            got = vtk_to_numpy(pd.GetArray(name))
            want = _as_columns(want, n)
            np.testing.assert_array_equal(_as_columns(got, n)[:, :want.shape[1]], want.astype(got.dtype), err_msg=name)


# ---------------------------------------------------------------------------------------------
# porescale export --vtk: .vtu + .pvd
# ---------------------------------------------------------------------------------------------
def _check_vtu_files(record, files, read, empty=True):
    """``read(path) -> (points (n, 3), point_data dict, time)``; ``empty``: read the snapshot
    without particles too."""
    assert len(files) == len(record) + 1 and files[-1].suffix == ".pvd"
    for (t, step, ps, pressure, extra), path in zip(record, files):
        if ps.count == 0 and not empty:
            continue
        points, data, time = read(path)
        n = ps.count
        assert points.shape == (n, 3)
        np.testing.assert_array_equal(points[:, :2], ps.position)
        assert not points[:, 2].any()
        assert time == t
        want_all = _expected(ps, pressure, extra)
        assert set(data) == set(want_all), path
        for name, want in want_all.items():
            got = _as_columns(data[name], n)
            want = _as_columns(want, n)
            if want.shape[1] == 2:  # 2-D vectors get a zero third component
                assert got.shape[1] == 3 and not got[:, 2].any()
            np.testing.assert_array_equal(got[:, :want.shape[1]], want.astype(got.dtype), err_msg=name)


def test_meshio_reads_the_exported_vtu_files(tmp_path):
    meshio = pytest.importorskip("meshio", reason="meshio is not installed (pip install meshio)")
    record = write_run(tmp_path / "run.h5")
    files = export_vtk(tmp_path, tmp_path / "vtk")

    def read(path):
        m = meshio.read(path)
        if len(m.points):
            assert [c.type for c in m.cells] == ["vertex"] and len(m.cells[0].data) == len(m.points)
        return m.points, m.point_data, float(m.field_data["TimeValue"][0])

    # meshio 5.3 reads no grid without cells (its vtu reader: IndexError in vtk_cells_from_data;
    # it cannot write one either): the snapshot without particles is left to VTK (next test)
    _check_vtu_files(record, files, read, empty=False)


def test_vtk_reads_the_exported_vtu_files(tmp_path):
    vtk = pytest.importorskip("vtk", reason="VTK is not installed (pip install vtk)")
    from vtk.util.numpy_support import vtk_to_numpy

    record = write_run(tmp_path / "run.h5")
    files = export_vtk(tmp_path / "run.h5", tmp_path / "vtk", stem="drop")
    assert files[0].name == "drop_000000.vtu" and files[-1].name == "drop.pvd"

    def read(path):
        r = vtk.vtkXMLUnstructuredGridReader()
        r.SetFileName(str(path))
        r.Update()
        g = r.GetOutput()
        assert g.GetNumberOfCells() == g.GetNumberOfPoints()
        pd = g.GetPointData()
        data = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)) for i in range(pd.GetNumberOfArrays())}
        pts = vtk_to_numpy(g.GetPoints().GetData()) if g.GetNumberOfPoints() else np.zeros((0, 3))
        return pts, data, float(vtk_to_numpy(g.GetFieldData().GetArray("TimeValue"))[0])

    _check_vtu_files(record, files, read)


def test_the_pvd_lists_every_snapshot_with_its_time(tmp_path):
    import xml.etree.ElementTree as ET

    record = write_run(tmp_path / "run.h5")
    files = export_vtk(tmp_path / "run.h5", tmp_path / "vtk")
    root = ET.parse(files[-1]).getroot()
    assert root.get("type") == "Collection"
    sets = root.findall("Collection/DataSet")
    assert [float(d.get("timestep")) for d in sets] == [t for t, *_ in record]
    assert [d.get("file") for d in sets] == [f.name for f in files[:-1]]
    text = files[1].read_text()
    assert "units: position [m], velocity [m/s], pressure [Pa]" in text and "density [kg/m^3]" in text


# ---------------------------------------------------------------------------------------------
# porescale export (porescale/export_cli.py)
# ---------------------------------------------------------------------------------------------
def _export(argv):
    from porescale.export_cli import add_parser

    p = argparse.ArgumentParser(prog="porescale")
    add_parser(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(["export", *argv])
    return args.func(args)


def test_export_command_writes_vtk_and_csv(tmp_path, capsys):
    record = write_run(tmp_path / "run.h5")
    assert _export([str(tmp_path), "--vtk", str(tmp_path / "v"), "--csv", str(tmp_path / "d.csv")]) == 0
    out = capsys.readouterr().out
    assert "4 snapshots" in out and "4 diagnostics rows" in out
    assert len(list((tmp_path / "v").glob("run_*.vtu"))) == len(record)
    rows = list(csv.reader((tmp_path / "d.csv").open()))
    assert rows[0] == ["time [s]", "step [-]", "kinetic_energy [J/m]", "S_w [-]"]
    assert [float(r[0]) for r in rows[1:]] == [t for t, *_ in record]
    with open_run(tmp_path / "run.h5") as run:  # a still-readable source
        assert run.closed_cleanly and math.isclose(run.snapshots[1].pressure[0], record[1][3][0])


@pytest.mark.parametrize("argv, message", [
    (["{tmp}/nothing", "--csv", "{tmp}/d.csv"], "RUN: no run file at"),
    (["{tmp}"], "export: nothing to write"),
    (["{tmp}", "--vtk", "{tmp}/run.h5"], "--vtk: "),
    (["{tmp}", "--csv", "{tmp}"], "--csv: "),
])
def test_export_command_errors_are_one_line(tmp_path, argv, message):
    write_run(tmp_path / "run.h5")
    with pytest.raises(ConfigError) as exc:
        _export([a.format(tmp=tmp_path) for a in argv])
    assert len(exc.value.lines) == 1 and exc.value.lines[0].startswith(message), exc.value.lines


def test_export_command_refuses_a_file_that_is_no_run(tmp_path):
    (tmp_path / "run.h5").write_bytes(b"not hdf5")
    with pytest.raises(ConfigError) as exc:
        _export([str(tmp_path), "--csv", str(tmp_path / "d.csv")])
    assert exc.value.lines[0].startswith("RUN: ") and "cannot be read as a run file" in exc.value.lines[0]
