"""Tests of porescale.io: run files (HDF5 + XDMF), kill robustness, summary.json, git_revision."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from porescale.io import (
    FORMAT_VERSION,
    RunWriter,
    git_revision,
    open_run,
    read_summary,
    write_summary,
)
from porescale.particles import ParticleSet

REPO_ROOT = Path(__file__).resolve().parents[1]

CONFIG = {
    "scene": {"name": "rotating_disk", "params": {"radius": 1.0e-4, "omega": 10.0}},
    "resolution": {"dx": 5.0e-6, "h_over_dx": 2.1},
    "models": {"kernel": "wendland_c2", "params": {"bonet_lok": {"min_singular": 0.1}}},
    "time": {"t_end": 0.1, "dt": 1.0e-3},
    "output": {"dir": "out/x", "every": 10, "fields": ["pressure", "velocity"], "none": None},
    "unicode": "µm ✓",
}
METADATA = {
    "porescale_version": "0.1.0",
    "git_revision": None,
    "plugins": {"kernel": {"name": "wendland_c2", "version": "1.0"}},
    "plan": [{"stage": "density", "plugin": "summation"}, {"stage": "pressure", "order": 2}],
    "numpy_scalar": np.float64(0.5),
}


def make_particles(n: int, seed: int) -> ParticleSet:
    rng = np.random.default_rng(seed)
    ps = ParticleSet.from_arrays(rng.random((n, 2)), rng.integers(0, 3, n), 1.0e-10,
                                 velocity=rng.normal(size=(n, 2)), capacity=n + 5)
    ps.pressure[:] = rng.normal(size=n)
    # emulate an open boundary: a few removed particles make the idents non-contiguous
    if n > 4:
        ps.remove(np.arange(n) % 4 == 1)
    return ps


def make_extra(ps: ParticleSet, seed: int, late: bool) -> dict:
    rng = np.random.default_rng(seed + 1000)
    n = ps.count
    extra = {
        "density": rng.random(n) * 1000.0,
        "normal": rng.normal(size=(n, 2)),
        "neighbours": rng.integers(0, 50, n).astype(np.int32),
        "curvature32": rng.random(n).astype(np.float32),
    }
    if late:
        extra["inlet"] = rng.random(n) > 0.5
        extra["big"] = np.full(n, np.iinfo(np.uint64).max, dtype=np.uint64) - np.arange(n, dtype=np.uint64)
    return extra


def assert_snapshot_equal(snap, t, step, ps, extra):
    assert snap.time == t and snap.step == step
    for name in ("position", "velocity", "pressure", "phase", "ident"):
        want = getattr(ps, name)
        got = getattr(snap, name)
        assert got.dtype == want.dtype, name
        np.testing.assert_array_equal(got, want, err_msg=name)
        np.testing.assert_array_equal(snap.fields[name], want)
    assert set(snap.fields) == {"position", "velocity", "pressure", "phase", "ident", *extra}
    for name, want in extra.items():
        got = snap.fields[name]
        assert got.dtype == want.dtype and got.shape == want.shape, name
        np.testing.assert_array_equal(got, want, err_msg=name)


def write_three(path: Path):
    """3 snapshots with different counts; 'late' diagnostic and extras from the 2nd on."""
    record = []
    with RunWriter(path, CONFIG, METADATA, chunk_rows=16) as w:
        for k, n in enumerate((40, 23, 57)):
            t, step = 0.1 * k + 1e-17, 100 * k
            ps = make_particles(n, k)
            extra = make_extra(ps, k, late=k >= 1)
            assert w.write_snapshot(t, step, ps, extra) == k
            record.append((t, step, ps, extra))
            for sub in range(2):
                vals = {"kinetic_energy": np.float32(k + 0.25 * sub), "n": ps.count}
                if k >= 1:
                    vals["late"] = -1.0 * k
                w.append_diagnostics(t + 0.01 * sub, step + sub, vals)
    return record


def test_round_trip_snapshots_and_diagnostics(tmp_path):
    path = tmp_path / "run.h5"
    record = write_three(path)
    with open_run(path) as run:
        assert run.closed_cleanly
        assert len(run.snapshots) == 3
        for snap, (t, step, ps, extra) in zip(run.snapshots, record):
            assert_snapshot_equal(snap, t, step, ps, extra)
        assert_snapshot_equal(run.snapshots[-1], *record[-1])
        assert [s.count for s in run.snapshots[0:3]] == [ps.count for _, _, ps, _ in record]
        with pytest.raises(IndexError):
            run.snapshots[3]
        assert "inlet" not in run.snapshots[0].fields  # absent in that snapshot
        assert run.extra_fields == ["density", "normal", "neighbours", "curvature32", "inlet", "big"]

        d = run.diagnostics
        assert list(d) == ["time", "step", "kinetic_energy", "n", "late"]
        np.testing.assert_array_equal(d["step"], [0, 1, 100, 101, 200, 201])
        np.testing.assert_array_equal(d["time"], [t + 0.01 * s for t, *_ in record for s in range(2)])
        np.testing.assert_array_equal(d["kinetic_energy"], [0, 0.25, 1, 1.25, 2, 2.25])
        np.testing.assert_array_equal(d["n"], [record[k][2].count for k in range(3) for _ in range(2)])
        np.testing.assert_array_equal(d["late"], [np.nan, np.nan, -1, -1, -2, -2])


def test_config_and_metadata_round_trip(tmp_path):
    path = tmp_path / "run.h5"
    with RunWriter(path, CONFIG, METADATA):
        pass
    with open_run(path) as run:
        assert run.config == CONFIG
        assert run.metadata == {**METADATA, "numpy_scalar": 0.5}
        assert run.attrs["format"] == "porescale-run"
        assert run.attrs["format_version"] == FORMAT_VERSION == 2
        assert len(run.snapshots) == 0 and list(run.snapshots) == []
        assert run.diagnostics["time"].shape == (0,)
    # a cleanly closed file is an ordinary HDF5 file for other tools
    with h5py.File(path, "r") as f:
        assert json.loads(f["config"][()]) == CONFIG


def test_xdmf_references_existing_datasets(tmp_path):
    path = tmp_path / "run.h5"
    record = write_three(path)
    xdmf = tmp_path / "run.xdmf"
    assert xdmf.exists()
    root = ET.parse(xdmf).getroot()
    assert root.tag == "Xdmf"
    coll = root.find("Domain/Grid")
    assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal"
    grids = coll.findall("Grid")
    assert len(grids) == 3
    n_hdf = 0
    with h5py.File(path, "r") as f:
        for grid, (t, step, ps, extra) in zip(grids, record):
            n = ps.count
            assert float(grid.find("Time").get("Value")) == t
            topo = grid.find("Topology")
            assert topo.get("TopologyType") == "Polyvertex" and int(topo.get("NumberOfElements")) == n
            assert grid.find("Geometry").get("GeometryType") == "XY"
            atts = {a.get("Name"): a for a in grid.findall("Attribute")}
            assert set(atts) == {"velocity", "pressure", "phase", "ident", *extra}
            assert atts["velocity"].get("AttributeType") == "Vector"
            assert atts["normal"].get("AttributeType") == "Vector"
            for name in ("pressure", "phase", "ident", "density", "neighbours"):
                assert atts[name].get("AttributeType") == "Scalar"
            items = [("position", grid.find("Geometry/DataItem"))]
            items += [(name, a.find("DataItem")) for name, a in atts.items()]
            for name, slab in items:
                assert slab.get("ItemType") == "HyperSlab"
                sel, ref = slab.findall("DataItem")
                assert ref.get("Format") == "HDF"
                fname, dsname = ref.text.strip().split(":", 1)
                assert fname == path.name
                assert dsname in f, dsname
                ds = f[dsname]
                n_hdf += 1
                assert tuple(int(x) for x in ref.get("Dimensions").split()) == ds.shape
                rank = ds.ndim
                assert sel.get("Dimensions") == f"3 {rank}"
                vals = np.array(sel.text.split(), dtype=np.int64).reshape(3, rank)
                start, stride, count = vals
                assert (stride == 1).all() and (start + count <= np.array(ds.shape)).all()
                out = tuple(int(x) for x in slab.get("Dimensions").split())
                assert math.prod(out) == math.prod(count) and out[0] == n
                # the selected rows are this snapshot's values
                sel_data = ds[tuple(slice(a, a + c) for a, c in zip(start, count))].reshape(out)
                want = ps.position if name == "position" else (
                    getattr(ps, name) if name in ("velocity", "pressure", "phase", "ident")
                    else extra[name])
                np.testing.assert_array_equal(sel_data.astype(want.dtype), want, err_msg=name)
    assert n_hdf > 20


WRITER_SCRIPT = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from porescale.io import RunWriter
    from porescale.particles import ParticleSet

    path, mode = sys.argv[1], sys.argv[2]

    def particles(k):
        rng = np.random.default_rng(k)
        n = 500 + 37 * k
        ps = ParticleSet.from_arrays(rng.random((n, 2)), rng.integers(0, 3, n), 1.0)
        ps.pressure[:] = k
        return ps

    w = RunWriter(path, {"mode": mode}, {"k": 1}, chunk_rows=256)
    k = 0
    while True:
        ps = particles(k)
        w.append_diagnostics(0.5 * k, k, {"energy": float(k), **({"late": 1.0} if k >= 2 else {})})
        w.write_snapshot(0.5 * k, k, ps, {"rho": ps.pressure * 2.0, "k": np.full(ps.count, k)})
        print("snapshot", k, flush=True)
        k += 1
        if mode == "torn" and k == 3:
            # die in the middle of the 4th snapshot: rows and an index entry are written,
            # the commit record is not
            f = w._file
            for name in ("position", "velocity", "pressure", "phase", "ident"):
                f["particles/" + name].resize(w._n_rows + 100, axis=0)
            f["particles/pressure"][w._n_rows:] = -7.0
            for name in ("time", "step", "offset", "count"):
                f["snapshots/" + name].resize((4,))
            f["snapshots/count"][3] = 100
            f.flush()
            print("torn", flush=True)
            time.sleep(60)
    """
)


def start_writer(tmp_path: Path, mode: str):
    script = tmp_path / "writer.py"
    script.write_text(WRITER_SCRIPT)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    path = tmp_path / f"{mode}.h5"
    proc = subprocess.Popen([sys.executable, str(script), str(path), mode], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, path


def wait_for(proc, predicate, timeout=20.0):
    lines = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line.strip())
        if predicate(lines):
            return lines
    proc.kill()
    raise AssertionError(f"writer did not report in time: {lines!r} {proc.stderr.read()!r}")


def assert_snapshot_count_consistent(run):
    for k, snap in enumerate(run.snapshots):
        assert snap.step == k and snap.count == 500 + 37 * k


def check_killed_run(path: Path, reported: int):
    with open_run(path) as run:
        assert not run.closed_cleanly
        assert run.config == {"mode": path.stem}
        n = len(run.snapshots)
        assert n >= reported
        for k, snap in enumerate(run.snapshots):
            rng = np.random.default_rng(k)
            count = 500 + 37 * k
            assert snap.time == 0.5 * k and snap.step == k and snap.count == count
            np.testing.assert_array_equal(snap.position, rng.random((count, 2)))
            np.testing.assert_array_equal(snap.pressure, np.full(count, float(k)))
            np.testing.assert_array_equal(snap.fields["rho"], np.full(count, 2.0 * k))
            np.testing.assert_array_equal(snap.fields["k"], np.full(count, k))
            np.testing.assert_array_equal(snap.ident, np.arange(count))
        d = run.diagnostics
        rows = len(d["time"])
        assert rows >= n  # each snapshot's diagnostics row is committed before it
        np.testing.assert_array_equal(d["step"], np.arange(rows))
        np.testing.assert_array_equal(d["energy"], np.arange(rows, dtype=float))
        if rows > 2:  # "late" first appears in row 2
            np.testing.assert_array_equal(d["late"][:2], [np.nan, np.nan])
            np.testing.assert_array_equal(d["late"][2:], np.ones(rows - 2))
    return n


def test_sigkill_leaves_readable_file(tmp_path):
    proc, path = start_writer(tmp_path, "loop")
    try:
        lines = wait_for(proc, lambda ls: len(ls) >= 1)
        # SWMR: the file can be read while the writer is running
        with open_run(path) as live:
            seen = len(live.snapshots)
            assert seen >= 1
            lines += wait_for(proc, lambda ls: len(lines) + len(ls) >= 3)
            live.refresh()
            assert len(live.snapshots) >= 3
            assert_snapshot_count_consistent(live)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
        proc.stderr.close()
    reported = sum(1 for ln in lines if ln.startswith("snapshot"))
    assert reported >= 3
    check_killed_run(path, reported)
    # the XDMF index is valid XML at any time
    grids = ET.parse(path.with_suffix(".xdmf")).getroot().findall("Domain/Grid/Grid")
    assert len(grids) >= reported
    # ordinary HDF5 readers open the killed writer's file as it is (no repair step)
    with h5py.File(path, "r") as f:
        assert f["commit"][0] >= reported
        # ... and find every field and diagnostic by name, with units
        assert list(f["particles/extra_float"].attrs["columns"]) == ["rho"]
        assert list(f["particles/extra_int"].attrs["columns"]) == ["k"]
        assert list(f["diagnostics/values"].attrs["columns"])[:2] == ["energy", "late"]
        assert f["particles/position"].attrs["units"] == "m"
    check_killed_run(path, reported)


def test_partially_written_snapshot_is_ignored(tmp_path):
    proc, path = start_writer(tmp_path, "torn")
    try:
        wait_for(proc, lambda ls: ls[-1] == "torn")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
        proc.stderr.close()
    with h5py.File(path, "r") as f:
        assert f["snapshots/count"].shape == (4,)  # the torn entry is there ...
    assert check_killed_run(path, 3) == 3  # ... and ignored


def test_writer_errors(tmp_path):
    w = RunWriter(tmp_path / "e.h5", {}, {}, xdmf=False)
    ps = make_particles(5, 0)
    with pytest.raises(ValueError):
        w.write_snapshot(0.0, 0, ps, {"bad": np.zeros(ps.count + 1)})
    with pytest.raises(ValueError):
        w.write_snapshot(0.0, 0, ps, {"pressure": ps.pressure})
    with pytest.raises(TypeError):
        w.write_snapshot(0.0, 0, ps, {"s": np.array(["a"] * ps.count)})
    with pytest.raises(ValueError):
        w.append_diagnostics(0.0, 0, {"time": 1.0})
    with pytest.raises(ValueError):
        w.append_diagnostics(0.0, 0, {"v": [1.0, 2.0]})
    w.write_snapshot(0.0, 0, ps, {"a": np.zeros((ps.count, 2))})
    with pytest.raises(ValueError):
        w.write_snapshot(0.0, 0, ps, {"a": np.zeros(ps.count)})
    w.close()
    w.close()
    with pytest.raises(RuntimeError):
        w.write_snapshot(1.0, 1, ps)
    assert not (tmp_path / "e.xdmf").exists()
    with open_run(tmp_path / "e.h5") as run:
        assert len(run.snapshots) == 1  # failed writes left nothing behind
        assert run.diagnostics["time"].shape == (0,)


def test_summary_round_trip(tmp_path):
    summary = {
        "zeta": np.float32(0.5),
        "count": np.int64(7),
        "ok": np.bool_(True),
        "nan": float("nan"),
        "np_nan": np.float64("nan"),
        "inf": np.inf,
        "ninf": -math.inf,
        "array": np.array([[1.0, np.nan], [np.inf, 2.0]]),
        "ints": np.arange(3),
        "nested": {"b": (1, 2.5), "a": [None, "text"]},
        "path": tmp_path / "x",
    }
    target = write_summary(tmp_path, summary)
    assert target == tmp_path / "summary.json"
    text = target.read_text()
    # strict JSON: no NaN/Infinity tokens, sorted keys, pretty
    raw = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict token {c}"))
    assert list(raw) == sorted(raw) and "\n  " in text
    assert raw["nan"] == "NaN" and raw["inf"] == "Infinity" and raw["ninf"] == "-Infinity"
    back = read_summary(tmp_path)
    assert back == read_summary(target)
    assert back["zeta"] == 0.5 and back["count"] == 7 and back["ok"] is True
    assert type(back["count"]) is int and type(back["ok"]) is bool
    assert math.isnan(back["nan"]) and math.isnan(back["np_nan"])
    assert back["inf"] == math.inf and back["ninf"] == -math.inf
    np.testing.assert_array_equal(np.array(back["array"]), summary["array"])
    assert back["ints"] == [0, 1, 2]
    assert back["nested"] == {"b": [1, 2.5], "a": [None, "text"]}
    assert back["path"] == str(tmp_path / "x")
    # an explicit .json path
    other = write_summary(tmp_path / "sub" / "s.json", {"x": 1})
    assert other == tmp_path / "sub" / "s.json" and read_summary(other) == {"x": 1}


def test_git_revision(tmp_path, monkeypatch):
    assert git_revision(tmp_path) is None  # not a repository
    assert git_revision(tmp_path / "does-not-exist") is None
    rev = git_revision(REPO_ROOT)
    assert rev is None or (len(rev) >= 40 and all(c in "0123456789abcdef" for c in rev[:40]))
    monkeypatch.setenv("PATH", "")
    assert git_revision(REPO_ROOT) is None  # git missing


# ---------------------------------------------------------------------------------------------
# units, self-describing layout, physical pressure, field selection (format version 2)
# ---------------------------------------------------------------------------------------------
def _walk_datasets(f):
    out = []
    f.visititems(lambda name, obj: out.append((name, obj)) if isinstance(obj, h5py.Dataset) else None)
    return out


def test_every_dataset_and_column_carries_units_and_a_description(tmp_path):
    path = tmp_path / "run.h5"
    write_three(path)
    with h5py.File(path, "r") as f:
        for name, ds in _walk_datasets(f):
            assert "units" in ds.attrs and "description" in ds.attrs, name
            assert isinstance(ds.attrs["description"], str) and ds.attrs["description"], name
        assert f["particles/position"].attrs["units"] == "m"
        assert f["particles/velocity"].attrs["units"] == "m/s"
        assert f["particles/pressure"].attrs["units"] == "Pa"
        assert "physical" in f["particles/pressure"].attrs["description"]
        assert f["snapshots/time"].attrs["units"] == "s" and f["diagnostics/time"].attrs["units"] == "s"
        # the column tables: one entry per column
        for pool in ("extra_float", "extra_int"):
            ds = f[f"particles/{pool}"]
            for key in ("columns", "component", "units", "column_descriptions", "dtypes"):
                assert len(ds.attrs[key]) == ds.shape[1], (pool, key)
        floats = f["particles/extra_float"].attrs
        assert list(floats["columns"]) == ["density", "normal", "normal", "curvature32"]
        assert list(floats["component"]) == [0, 0, 1, 0]
        assert list(floats["dtypes"]) == ["float64", "float64", "float64", "float32"]
        assert list(f["particles/extra_int"].attrs["dtypes"]) == ["int32", "bool", "uint64"]
        assert list(f["snapshots/extra_present"].attrs["columns"]) == [
            "density", "normal", "neighbours", "curvature32", "inlet", "big"]
        d = f["diagnostics/values"]
        assert list(d.attrs["columns"]) == ["kinetic_energy", "n", "late"]
        assert list(d.attrs["units"]) == ["J/m", "", ""]  # "n" and "late" are in no table


def test_a_plain_h5py_user_finds_fields_and_diagnostics_by_name(tmp_path):
    """The recipe of porescale/io/format.py and docs/output.md, without porescale."""
    path = tmp_path / "run.h5"
    record = write_three(path)
    with h5py.File(path, "r") as f:
        s = 2
        off, n = f["snapshots/offset"][s], f["snapshots/count"][s]
        ds = f["particles/extra_float"]
        normal = ds[off:off + n][:, ds.attrs["columns"] == "normal"]
        np.testing.assert_array_equal(normal, record[s][3]["normal"])
        ints = f["particles/extra_int"]
        inlet = ints[off:off + n][:, ints.attrs["columns"] == "inlet"][:, 0].astype(ints.attrs["dtypes"][1])
        np.testing.assert_array_equal(inlet, record[s][3]["inlet"])
        d = f["diagnostics/values"]
        rows = f["commit"][1]
        ke = d[:rows, list(d.attrs["columns"]).index("kinetic_energy")]
        np.testing.assert_array_equal(ke, [0, 0.25, 1, 1.25, 2, 2.25])


def test_units_read_back(tmp_path):
    path = tmp_path / "run.h5"
    with RunWriter(path, {}, {}, units={"rho": "kg/m^3", "energy": "J/m", "kinetic_energy": "erg"}) as w:
        ps = make_particles(8, 0)
        w.write_snapshot(0.0, 0, ps, {"rho": np.ones(ps.count), "curvature": np.zeros(ps.count),
                                      "mystery": np.zeros(ps.count)})
        w.append_diagnostics(0.0, 0, {"energy": 1.0, "kinetic_energy": 2.0, "dt": 1e-3, "ppe_iterations": 3,
                                      "clf_angle_deg": 45.0, "flux_inlet": 0.1, "mystery": 1.0})
    with open_run(path) as run:
        assert run.units == {"position": "m", "velocity": "m/s", "pressure": "Pa", "phase": "-", "ident": "-",
                             "rho": "kg/m^3", "curvature": "1/m", "mystery": ""}
        assert run.descriptions["pressure"].startswith("physical pressure")
        assert run.diagnostics_units == {"time": "s", "step": "-", "energy": "J/m", "kinetic_energy": "erg",
                                         "dt": "s", "ppe_iterations": "-", "clf_angle_deg": "deg",
                                         "flux_inlet": "m^2/s", "mystery": ""}
        snap = run.snapshots[0]
        assert snap.units["velocity"] == "m/s" and snap.units["rho"] == "kg/m^3"


def test_the_writer_takes_the_pressure_from_the_caller(tmp_path):
    path = tmp_path / "run.h5"
    ps = make_particles(10, 3)
    physical = ps.pressure + 100.0
    with RunWriter(path, {}, {}) as w:
        w.write_snapshot(0.0, 0, ps, {"pressure_reduced": ps.pressure.copy()}, pressure=physical)
        with pytest.raises(ValueError):
            w.write_snapshot(0.0, 1, ps, pressure=np.zeros(ps.count + 1))
    with open_run(path) as run:
        snap = run.snapshots[0]
        np.testing.assert_array_equal(snap.pressure, physical)
        np.testing.assert_array_equal(snap["pressure_reduced"], ps.pressure)
        assert len(run.snapshots) == 1


def _downgrade_to_version_1(path: Path) -> None:
    """Make a version-2 file look like one of version 1: no units / column attributes, no units in
    the schema records, format_version 1 (the only differences between the two layouts)."""
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = 1
        for _, ds in _walk_datasets(f):
            for key in list(ds.attrs):
                del ds.attrs[key]
        n = int(f["commit"][2])
        lines = bytes(f["schema"][:n]).decode().splitlines()
        recs = [{k: v for k, v in json.loads(ln).items() if k not in ("units", "description")} for ln in lines]
        raw = np.frombuffer("".join(json.dumps(r) + "\n" for r in recs).encode(), dtype=np.uint8)
        f["schema"].resize((raw.size,))
        f["schema"][:] = raw
        f["commit"][2] = raw.size


def test_version_1_files_are_read_with_the_version_2_names(tmp_path):
    """A version-1 run with per-phase offsets stored the reduced pressure as ``pressure`` and the
    physical one as the extra ``pressure_physical``: the reader shows ``pressure`` (physical) and
    ``pressure_reduced``, with the units of the tables."""
    path = tmp_path / "v1.h5"
    ps = make_particles(12, 5)
    reduced = ps.pressure.copy()
    physical = reduced + np.array([0.0, 50.0, 0.0])[ps.phase]
    with RunWriter(path, {"v": 1}, {}) as w:
        w.write_snapshot(0.0, 0, ps, {"pressure_physical": physical, "density": np.ones(ps.count)})
        w.write_snapshot(1.0, 1, ps, {"density": np.ones(ps.count)})  # a run without offsets
        w.append_diagnostics(0.0, 0, {"kinetic_energy": 1.0, "n": 2.0})
    _downgrade_to_version_1(path)
    with open_run(path) as run:
        assert run.format_version == 1
        assert run.extra_fields == ["pressure_reduced", "density"]
        s0, s1 = run.snapshots
        np.testing.assert_array_equal(s0.pressure, physical)
        np.testing.assert_array_equal(s0["pressure_reduced"], reduced)
        assert "pressure_physical" not in s0.fields
        np.testing.assert_array_equal(s1.pressure, reduced)  # no offsets: pressure was physical
        assert "pressure_reduced" not in s1.fields
        assert run.units["pressure"] == run.units["pressure_reduced"] == "Pa"
        assert run.units["density"] == "kg/m^3" and run.units["position"] == "m"
        assert run.diagnostics_units == {"time": "s", "step": "-", "kinetic_energy": "J/m", "n": ""}
    # a version-1 file continued by this writer keeps its version and gains the attributes
    w = RunWriter.resume(path, 1)
    w.write_snapshot(2.0, 2, ps, {"density": np.ones(ps.count), "curvature": np.zeros(ps.count)})
    w.close()
    with h5py.File(path, "r") as f:
        assert f.attrs["format_version"] == 1
        assert list(f["particles/extra_float"].attrs["columns"]) == ["pressure_physical", "density", "curvature"]
        assert f["particles/pressure"].attrs["units"] == "Pa"
    with open_run(path) as run:
        np.testing.assert_array_equal(run.snapshots[0].pressure, physical)
        assert run.units["curvature"] == "1/m"


def test_newer_format_versions_are_refused_with_one_message(tmp_path):
    path = tmp_path / "run.h5"
    with RunWriter(path, {}, {}):
        pass
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = FORMAT_VERSION + 1
    with pytest.raises(ValueError, match="newer than this porescale reads"):
        open_run(path)


def test_resume_rewrites_the_column_attributes(tmp_path):
    path = tmp_path / "run.h5"
    ps = make_particles(9, 1)
    with RunWriter(path, {}, {}) as w:
        for k in range(3):
            w.write_snapshot(float(k), k, ps, {"density": np.ones(ps.count)})
            w.append_diagnostics(float(k), k, {"dt": 0.1})
    w = RunWriter.resume(path, 1)
    w.write_snapshot(2.0, 2, ps, {"density": np.ones(ps.count), "colour": np.zeros(ps.count)})
    w.append_diagnostics(2.0, 2, {"dt": 0.1, "S_w": 0.5})
    w.close()
    with h5py.File(path, "r") as f:
        assert list(f["particles/extra_float"].attrs["columns"]) == ["density", "colour"]
        assert list(f["diagnostics/values"].attrs["columns"]) == ["dt", "S_w"]
        assert list(f["diagnostics/values"].attrs["units"]) == ["s", "-"]
    with open_run(path) as run:
        assert [s.step for s in run.snapshots] == [0, 1, 2]
        assert list(run.diagnostics["step"]) == [0, 1, 2]


def test_diagnostics_csv_has_units_in_the_header(tmp_path):
    import csv

    from porescale.io import write_diagnostics_csv

    path = tmp_path / "run.h5"
    write_three(path)
    target = write_diagnostics_csv(path, tmp_path / "d.csv")
    rows = list(csv.reader(target.open()))
    assert rows[0] == ["time [s]", "step [-]", "kinetic_energy [J/m]", "n", "late"]
    assert len(rows) == 7
    assert rows[1][4] == "" and float(rows[3][4]) == -1.0  # NaN before "late" appeared
    assert int(rows[3][1]) == 100 and float(rows[1][0]) == 1e-17


def test_diagnostics_frame_has_the_units(tmp_path):
    pd = pytest.importorskip("pandas", reason="pandas is optional (pip install pandas)")
    path = tmp_path / "run.h5"
    write_three(path)
    with open_run(path) as run:
        df = run.diagnostics_frame()
        assert isinstance(df, pd.DataFrame)
        assert list(df.columns) == ["time", "step", "kinetic_energy", "n", "late"]
        assert df.attrs["units"] == {"time": "s", "step": "-", "kinetic_energy": "J/m", "n": "", "late": ""}
        np.testing.assert_array_equal(df["kinetic_energy"].to_numpy(), run.diagnostics["kinetic_energy"])
        assert df["late"].isna().sum() == 2
        assert isinstance(run.diagnostics, dict)  # the dict API stays


# ---------------------------------------------------------------------------------------------
# a run: the physical pressure and output.fields
# ---------------------------------------------------------------------------------------------
THROAT = REPO_ROOT / "configs" / "kunz2015" / "throat_entry_pressure.yaml"
ALL_FIELDS = "output.fields=[default,colour,colour_normal,wall_normal,curvature,contact_line,density,volume,viscosity]"


def _small_run(tmp_path, config, sets):
    from porescale.config import load_config
    from porescale.engine import Simulation

    sim = Simulation(load_config(config, ["output.progress=off", *sets]), out_dir=tmp_path / "out")
    return sim, sim.run()


def test_a_run_writes_the_physical_pressure_and_the_selected_fields(tmp_path):
    """Throat entry pressure (per-phase pressure offset of the vertical curvature, CSF, CLF, walls,
    open planes), 8 across, 4 steps: ``pressure`` is the physical pressure, ``pressure_reduced``
    the projection's, and every selectable field is there with its units."""
    from porescale.particles import Phase

    sim, summary = _small_run(tmp_path, THROAT, ["scene.params.particles_across=8", "time.max_steps=4",
                                                 "output.every=2", ALL_FIELDS])
    assert summary["status"] == "max_steps"
    offsets = sim.pressure_offsets
    assert offsets[Phase.NONWETTING] > 0
    with open_run(tmp_path / "out" / "run.h5") as run:
        assert [s.step for s in run.snapshots] == [0, 2, 4]
        for snap in run.snapshots:
            n = snap.count
            np.testing.assert_allclose(snap.pressure, snap["pressure_reduced"] + offsets[snap.phase], rtol=0,
                                       atol=1e-9 * np.max(np.abs(snap.pressure)))
            assert snap["colour_normal"].shape == (n, 2) and snap["wall_normal"].shape == (n, 2)
            assert snap["curvature"].shape == (n,) and snap["contact_line"].dtype == np.bool_
            solid = snap.phase == Phase.SOLID
            assert np.isnan(snap["colour"][solid]).all()
            np.testing.assert_array_equal(snap["colour"][~solid], (snap.phase[~solid] == Phase.NONWETTING))
            assert snap["contact_line"].any() and not snap["contact_line"][solid].any()
            assert np.count_nonzero(snap["curvature"]) > 0
            assert "ghost_of" in snap.fields and snap["density"].shape == (n,)
        last = run.snapshots[-1]
        np.testing.assert_array_equal(last.pressure, sim.physical_pressure())
        np.testing.assert_array_equal(last["pressure_reduced"], sim.particles.pressure)
        assert run.units["colour_normal"] == "1/m" and run.units["curvature"] == "1/m"
        assert run.units["pressure_reduced"] == "Pa" and run.units["contact_line"] == "-"
        assert "pressure_physical" not in last.fields


def test_default_fields_and_a_run_without_offsets(tmp_path, demo_config):
    sim, _ = _small_run(tmp_path, demo_config, ["time.max_steps=2"])
    with open_run(tmp_path / "out" / "run.h5") as run:
        snap = run.snapshots[-1]
        # the scene's fields and ghost_of; no pressure_reduced without offsets
        assert set(snap.fields) == {"position", "velocity", "pressure", "phase", "ident", "vorticity",
                                    "divergence", "ghost_of"}
        assert run.units["vorticity"] == "1/s"


def test_fields_can_be_chosen_and_computed_when_no_model_needs_them(tmp_path, demo_config):
    sim, _ = _small_run(tmp_path, demo_config,
                        ["time.max_steps=2", "output.fields=[vorticity,colour_normal,curvature]"])
    assert "colour_normal" not in sim.fields  # computed for the snapshot only
    with open_run(tmp_path / "out" / "run.h5") as run:
        snap = run.snapshots[-1]
        assert set(snap.fields) == {"position", "velocity", "pressure", "phase", "ident", "vorticity",
                                    "colour_normal", "curvature"}
        assert not snap["colour_normal"].any()  # one phase: no interface


@pytest.mark.parametrize("fields, message", [
    ("[velocity,curvatur]", "output.fields: unknown field 'curvatur'; available: position, velocity, pressure"),
    ("[contact_line]", "output.fields: 'contact_line' needs a contact-line model"),
])
def test_a_wrong_field_name_is_one_line_before_anything_is_written(tmp_path, demo_config, fields, message):
    from porescale.errors import ConfigError

    with pytest.raises(ConfigError) as exc:
        _small_run(tmp_path, demo_config, ["time.max_steps=2", f"output.fields={fields}"])
    assert len(exc.value.lines) == 1 and exc.value.lines[0].startswith(message), exc.value.lines
    if "unknown" in message:
        assert "vorticity" in exc.value.lines[0] and "scene_fields" in exc.value.lines[0]
    assert not (tmp_path / "out" / "run.h5").exists()


def test_cli_names_the_wrong_field(cli, demo_config, tmp_path):
    res = cli(["run", str(demo_config), "--out", str(tmp_path / "o"), "--set", "output.fields=[pressure,bogus]",
               "--set", "time.max_steps=1"])
    assert res.returncode == 2, res.stderr
    err = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "output.fields: unknown field 'bogus'" in err[0] and "Traceback" not in res.stderr


def test_the_same_run_opened_twice_in_one_process(tmp_path):
    """Two readers of one file in one process (a notebook re-opening a run): both read every
    snapshot.  An earlier reader first tried a SWMR open, whose failure on a file the process
    already had open broke HDF5's shared file state (read errors, then a segmentation fault)."""
    path = tmp_path / "twice.h5"
    with RunWriter(path, {}, {}, xdmf=False) as w:
        for k in range(3):
            w.write_snapshot(0.1 * k, k, make_particles(7, k))  # 5 live particles
            w.append_diagnostics(0.1 * k, k, {"x": float(k)})
    a, b = open_run(path), open_run(path)
    try:
        for run in (a, b, a):
            assert [s.step for s in run.snapshots] == [0, 1, 2]
            assert run.snapshots[2].count == 5 and list(run.diagnostics["x"]) == [0.0, 1.0, 2.0]
    finally:
        a.close()
        b.close()
