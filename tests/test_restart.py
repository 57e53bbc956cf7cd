"""Checkpoint and restart, signals, and the run file after a kill or a full disk.

The case: Poiseuille flow at 10 across (walls, Dirichlet inlet/outlet with inflow and outflow, so
the particle set changes during the run; the config's own scheme and models), a few dozen steps.  With the ``direct`` pressure solver the run is deterministic (two runs give
the same bits), so a run interrupted and resumed must equal the uninterrupted one bit for bit:
any state a checkpoint misses (a history, a counter, a plane pressure) shows up as a difference.
With the default ``pyamg_bicgstab`` (tol 1e-8) the resumed run rebuilds its AMG hierarchy, so it
agrees within the solver tolerance: measured 5e-9 of the largest pressure and 2e-9 of the largest
speed after 17 more steps; the bound 1e-6 leaves room for growth over the steps, and an error in
the restored state (a wrong time step, a lost increment) is O(1e-2) or more.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation
from porescale.hooks import hookimpl
from porescale.io import open_run

ROOT = Path(__file__).resolve().parents[1]
POIS = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"
DIRECT = ["models.pressure_solver=direct", "models.params.pyamg_bicgstab=null"]
BASE = ["scene.params.particles_across=10", "output.every=5", "output.progress=off"]
STEPS = 30


def _run(out, sets, observers=None):
    sim = Simulation(load_config(POIS, BASE + sets), out_dir=out, observers=observers)
    return sim, sim.run()


class _SignalAt:
    """Sends ``signum`` to this process after step ``k`` (the engine's handler stops the run)."""

    def __init__(self, k: int, signum=signal.SIGTERM):
        self.k, self.signum = k, signum

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count == self.k:
            os.kill(os.getpid(), self.signum)


def _same_run(a_dir: Path, b_dir: Path, a_sim, b_sim, exact: bool, rtol: float = 0.0):
    pa, pb = a_sim.particles, b_sim.particles
    assert pa.count == pb.count
    np.testing.assert_array_equal(pa.ident, pb.ident)
    for name in ("position", "velocity", "pressure"):
        x, y = pa.field(name), pb.field(name)
        if exact:
            np.testing.assert_array_equal(x, y, err_msg=name)
        else:
            assert np.max(np.abs(x - y)) <= rtol * np.max(np.abs(x)), name
    ra, rb = open_run(a_dir / "run.h5"), open_run(b_dir / "run.h5")
    da, db = ra.diagnostics, rb.diagnostics
    np.testing.assert_array_equal(da["step"], db["step"])  # one record: every step once, in order
    if exact:
        for key in da:
            if key.endswith("_time") or key == "time":
                continue
            np.testing.assert_array_equal(da[key], db[key], err_msg=key)
    # every snapshot of the uninterrupted run is in the continued file (which also has the
    # snapshot written when the run stopped)
    assert {s.step for s in ra.snapshots} <= {s.step for s in rb.snapshots}


@pytest.mark.parametrize("solver", ["direct", "pyamg_bicgstab"])
def test_sigterm_at_a_random_step_then_resume_equals_the_uninterrupted_run(tmp_path, solver):
    sets = [f"time.max_steps={STEPS}"] + (DIRECT if solver == "direct" else [])
    k = int(np.random.default_rng().integers(2, STEPS - 2))
    a_sim, a = _run(tmp_path / "a", sets)
    b_sim, b = _run(tmp_path / "b", sets, observers=[_SignalAt(k)])
    assert (b["status"], b["steps"], b["signal"]) == ("interrupted", k, signal.SIGTERM), f"k = {k}"
    saved = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert saved["status"] == "interrupted" and saved["steps"] == k and saved["time"] == pytest.approx(b["time"])
    with h5py.File(tmp_path / "b" / "run.h5", "r") as f:  # closed cleanly, readable as it is
        assert f["commit"][3] == 1
    c_sim = Simulation.resume(tmp_path / "b")
    assert c_sim.step_count == k and c_sim.time == b["time"]
    c = c_sim.run()
    assert c["status"] == "max_steps" and c["steps"] == STEPS and c["resumed_from_step"] == k
    if solver == "direct":
        _same_run(tmp_path / "a", tmp_path / "b", a_sim, c_sim, exact=True)
        assert c["reference_errors"] == a["reference_errors"]
    else:
        _same_run(tmp_path / "a", tmp_path / "b", a_sim, c_sim, exact=False, rtol=1e-6)


def test_resume_with_a_longer_end_continues_a_finished_run(tmp_path):
    """A finished run keeps its final checkpoint: ``--set time.max_steps=`` more continues it."""
    a_sim, _ = _run(tmp_path / "a", [f"time.max_steps={STEPS}"] + DIRECT)
    _run(tmp_path / "b", ["time.max_steps=12"] + DIRECT)
    c_sim = Simulation.resume(tmp_path / "b", overrides=[f"time.max_steps={STEPS}"])
    c_sim.run()
    _same_run(tmp_path / "a", tmp_path / "b", a_sim, c_sim, exact=True)


def test_a_checkpoint_of_an_earlier_version_resumes_with_the_new_defaults(tmp_path):
    """A checkpoint pickles the models; one written by an earlier porescale lacks the parameters
    and caches added since.  Simulated here by deleting a parameter and a cache from the pickled
    models: the resumed run gets them from the freshly built models of the same config (the
    parameter's default), and continues exactly like the uninterrupted run."""
    import pickle

    from porescale import checkpoint

    a_sim, _ = _run(tmp_path / "a", [f"time.max_steps={STEPS}"] + DIRECT)
    _run(tmp_path / "b", ["time.max_steps=12"] + DIRECT)
    path = checkpoint.path_in(tmp_path / "b")
    record = pickle.loads(path.read_bytes())
    scheme = record["state"]["models"]["scheme"]
    removed = sorted(type(scheme.params).model_fields)[0]
    del vars(scheme.params)[removed]
    cache = next(k for k in vars(scheme) if k != "params")
    del vars(scheme)[cache]
    path.write_bytes(pickle.dumps(record))
    c_sim = Simulation.resume(tmp_path / "b", overrides=[f"time.max_steps={STEPS}"])
    assert hasattr(c_sim.scheme.params, removed) and hasattr(c_sim.scheme, cache)
    c_sim.run()
    _same_run(tmp_path / "a", tmp_path / "b", a_sim, c_sim, exact=True)


def _cli(args, **kw):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "porescale", "run", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _rows(path: Path) -> int:
    try:
        with open_run(path) as run:  # closed at once: a handle kept open would see a stale file
            return len(run.diagnostics["step"])
    except (OSError, KeyError, ValueError, RuntimeError):  # not there yet, or read during a write
        return 0


def _wait(proc, cond, timeout=120.0):
    t0 = time.time()
    while not cond():
        if proc.poll() is not None:
            raise AssertionError(f"run ended early: rc {proc.returncode}\n{proc.stderr.read()}")
        if time.time() - t0 > timeout:
            proc.kill()
            raise AssertionError("timed out waiting for the run")
        time.sleep(0.05)


@pytest.mark.parametrize("signum, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGKILL, -9)])
def test_signals_leave_a_run_file_that_opens_without_repair(tmp_path, signum, rc):
    out = tmp_path / "run"
    proc = _cli([str(POIS), "--out", str(out), *[f"--set={s}" for s in BASE + DIRECT],
                 "--set=time.max_steps=100000", "--set=time.t_end=1000", "--set=output.diagnostics_buffer=1"])
    try:
        _wait(proc, lambda: _rows(out / "run.h5") >= 5)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == rc, err
    with h5py.File(out / "run.h5", "r") as f:  # plain h5py, no repair step
        n = int(f["commit"][1])
    assert n >= 5
    if signum != signal.SIGKILL:
        s = json.loads((out / "summary.json").read_text())
        assert s["status"] == "interrupted" and s["steps"] > 0 and s["time"] > 0
        assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("interrupted by")
        assert (out / "checkpoint.pkl").is_file()


def test_sigkill_resumes_from_the_last_checkpoint_and_loses_nothing_before_it(tmp_path):
    steps = 120
    sets = BASE + DIRECT + [f"time.max_steps={steps}", "time.t_end=1000", "output.checkpoint_every=4"]
    a_sim = Simulation(load_config(POIS, sets), out_dir=tmp_path / "a")
    a_sim.run()
    out = tmp_path / "b"
    proc = _cli([str(POIS), "--out", str(out), *[f"--set={s}" for s in sets], "--set=output.diagnostics_buffer=1"])
    ckpt = out / "checkpoint.pkl"
    try:
        _wait(proc, lambda: ckpt.is_file() and _rows(out / "run.h5") >= 6)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    with h5py.File(out / "run.h5", "r"):
        pass
    c_sim = Simulation.resume(out)
    assert c_sim.step_count % 4 == 0 and 0 < c_sim.step_count < steps  # killed mid-run, after a checkpoint
    c_sim.run()
    _same_run(tmp_path / "a", out, a_sim, c_sim, exact=True)


def test_a_new_run_refuses_a_folder_with_an_earlier_run_and_overwrite_cleans_it(tmp_path):
    from porescale.cli import main

    out = tmp_path / "o"
    args = ["run", str(POIS), "--out", str(out), *[f"--set={s}" for s in BASE + DIRECT], "--set=time.max_steps=3"]
    assert main(args) == 0
    assert main(args) == 2  # refuses: an earlier run is there
    (out / "summary.json").write_text('{"status": "from another run"}')
    assert main(args + ["--overwrite"]) == 0
    assert json.loads((out / "summary.json").read_text())["status"] == "max_steps"


def _mount_tmpfs(path: Path, size: str) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    path.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    return r.returncode == 0


def test_a_full_disk_ends_with_one_line_and_a_readable_file(tmp_path):
    disk = tmp_path / "disk"
    if not _mount_tmpfs(disk, "1m"):
        pytest.skip("cannot mount a small tmpfs here (needs root and mount): the full-disk case is not run")
    try:
        out = disk / "run"
        r = subprocess.run([sys.executable, "-m", "porescale", "-q", "run", str(POIS), "--out", str(out),
                            *[f"--set={s}" for s in BASE + DIRECT], "--set=time.max_steps=100000",
                            "--set=time.t_end=1000", "--set=output.every=1"], cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.returncode == 3, r.stderr
        lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
        assert "Traceback" not in r.stderr and len(lines) == 1 and "I/O error" in lines[0], r.stderr
        with h5py.File(out / "run.h5", "r") as f:
            assert f["commit"][0] >= 1  # the snapshots written before the disk filled
        with open_run(out / "run.h5") as run:
            assert run.snapshots[0].count > 0
    finally:
        if subprocess.run(["umount", str(disk)], capture_output=True).returncode:
            subprocess.run(["umount", "-l", str(disk)], capture_output=True)
