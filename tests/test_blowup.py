"""Blow-up detection: every failure mode stops the run at that step with one message naming the
step, the time, the cause and the worst particles (row index, id, phase, position), a
``SimulationError`` (exit code 3 in the CLI), the last good state written to ``run.h5`` and
nothing non-finite in any output.

Each failure is provoked on a coarse run of a few steps: the kinematic rotating disk
(``configs/demo/rotating_disk.yaml``, ~1250 particles, no PPE) for the state checks, and the
Poiseuille channel at 10 particles across (``configs/kunz2015/poiseuille.yaml``: walls and two open
planes, ~900 particles) for the PPE, the density error and the open-plane volume balance.
"""

import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation
from porescale.errors import SimulationError
from porescale.hooks import hookimpl
from porescale.interfaces import SolveResult
from porescale.io import open_run, read_summary
from porescale.io.units import diagnostic_units
from porescale.plotting import unit_of

ROOT = Path(__file__).resolve().parents[1]
DISK = ROOT / "configs" / "demo" / "rotating_disk.yaml"
POIS = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"
POIS_BASE = ["scene.params.particles_across=10", "output.every=5", "output.progress=off"]

#: "step S, t = T s: " at the start of every failure message
HEAD = re.compile(r"^step (\d+), t = ([0-9.e+-]+) s: ")
#: one named particle: "#row (id ident, phase) at (x, y) m" (or "at a non-finite position")
PARTICLE = re.compile(r"#(\d+) \(id (\d+), (w|n|solid)( ghost)?\) "
                      r"(?:at \(([-0-9.e+]+), ([-0-9.e+]+)\) m|at a non-finite position)")


def _fail(config, tmp_path, sets=(), observers=(), prepare=None) -> tuple[SimulationError, Simulation]:
    sim = Simulation(load_config(config, list(sets)), out_dir=tmp_path / "out", observers=list(observers))
    if prepare is not None:
        prepare(sim)
    with pytest.raises(SimulationError) as exc:
        sim.run()
    return exc.value, sim


def _assert_names(err: SimulationError, step: int, cause: str, rows=None):
    """The message starts with the step and the time, names the cause and at least one particle
    (row, id, phase, position); the summary's entry (``err.particles``) agrees with it."""
    msg = str(err)
    assert "\n" not in msg
    head = HEAD.match(msg)
    assert head is not None, msg
    assert int(head.group(1)) == step == err.step, msg
    assert float(head.group(2)) == pytest.approx(err.time, rel=1e-5)
    assert cause in msg and cause in err.cause, msg
    named = PARTICLE.findall(msg)
    assert 1 <= len(named) <= 3, msg
    assert [int(n[0]) for n in named] == [d["index"] for d in err.particles]
    assert all(d["phase"].split()[0] in ("w", "n", "solid") for d in err.particles)
    if rows is not None:
        assert [int(n[0]) for n in named][:len(rows)] == list(rows), msg
    return msg


# ---- 1. non-finite values --------------------------------------------------------------------
class _Poison:
    """Fault injection: NaN / inf into chosen rows of a particle array after step ``at``."""

    def __init__(self, at, field, rows, value=np.nan):
        self.at, self.field, self.rows, self.value = at, field, rows, value

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count == self.at:
            sim.particles.field(self.field)[self.rows] = self.value


def test_non_finite_velocity_names_the_bad_particles(tmp_path):
    """NaN in the velocity of particles 7 and 3 after step 5: the run stops at step 5 (the check
    after the observers) and names exactly those two rows, in row order, with their (finite)
    positions and phase n (the disk's fluid); a message that only said "non-finite" would fail."""
    err, sim = _fail(DISK, tmp_path, observers=[_Poison(5, "velocity", [7, 3])])
    msg = _assert_names(err, 5, "non-finite velocity", rows=[3, 7])
    assert "2 of 1" in msg and "|v| = nan m/s" in msg
    pos = sim.particles.position
    d = err.particles[0]
    assert d["position"] == pytest.approx(pos[3].tolist()) and d["phase"] == "n" and d["ident"] == 3


class _PoisonBefore(_Poison):
    @hookimpl
    def porescale_before_step(self, sim):
        if sim.step_count == self.at:
            sim.particles.field(self.field)[self.rows] = self.value

    porescale_after_step = None


def test_non_finite_inside_a_step_is_a_simulation_error(tmp_path):
    """A NaN position at the start of step 4 reaches the neighbour search inside the scheme's
    advance (which refuses NaN with a ValueError): the run still stops with the SimulationError of
    step 4 naming particle 20, not with a traceback of the neighbour search."""
    err, _ = _fail(DISK, tmp_path, observers=[_PoisonBefore(3, "position", [20])])
    msg = _assert_names(err, 4, "non-finite position", rows=[20])
    assert "at a non-finite position" in msg


def test_non_finite_position_is_reported_without_a_position(tmp_path):
    """An infinite position (row 11) is named, but its position is 'non-finite', never printed as
    a number; the summary entry holds None there (strict JSON, no non-finite value)."""
    err, _ = _fail(DISK, tmp_path, observers=[_Poison(4, "position", [11], np.inf)])
    msg = str(err)
    assert HEAD.match(msg) and "non-finite position" in msg
    assert "#11 (id 11, n) at a non-finite position" in msg
    assert err.particles[0]["position"] is None


def test_non_finite_output_field_stops_before_it_is_written(tmp_path, monkeypatch):
    """A scene field of the snapshots (the disk's ``vorticity``) turning infinite at particle 5 at
    step 10, a snapshot step: the state itself is finite, so only the check of the snapshot's extra
    fields can catch it; the run stops at step 10 and no step-10 snapshot reaches the file."""
    scene_cls = type(Simulation(load_config(DISK), out_dir=None).scene)
    original = scene_cls.snapshot_fields

    def poisoned(self, sim):
        out = dict(original(self, sim))
        if sim.step_count == 10:
            out["vorticity"] = np.array(out["vorticity"], dtype=float)
            out["vorticity"][5] = np.inf
        return out

    monkeypatch.setattr(scene_cls, "snapshot_fields", poisoned)
    err, _ = _fail(DISK, tmp_path, ["output.every=5"])
    msg = _assert_names(err, 10, "non-finite vorticity", rows=[5])
    assert "vorticity = inf" in msg
    run = open_run(tmp_path / "out" / "run.h5")
    assert [s.step for s in run.snapshots] == [0, 5, 9]  # 9: the last good state


def test_non_finite_diagnostic_stops_before_its_row(tmp_path, monkeypatch):
    """A scene diagnostic that turns infinite at step 6 (an overflow with a finite state): the run
    stops at step 6 naming the diagnostic, with the fastest particles as the pointer, and the
    diagnostics table ends at step 5 (the infinite value is never written)."""
    scene_cls = type(Simulation(load_config(DISK), out_dir=None).scene)
    original = scene_cls.diagnostics

    def overflowing(self, sim):
        out = dict(original(self, sim))
        if sim.step_count == 6:
            out["position_error_max"] = np.inf
        return out

    monkeypatch.setattr(scene_cls, "diagnostics", overflowing)
    err, _ = _fail(DISK, tmp_path)
    msg = _assert_names(err, 6, "non-finite position_error_max")
    assert "diagnostic position_error_max is inf" in msg and "fastest particles" in msg
    assert list(open_run(tmp_path / "out" / "run.h5").diagnostics["step"]) == list(range(6))


# ---- 2. time-step collapse -------------------------------------------------------------------
class _KickOne:
    """Fault injection: particle ``row`` at 1e4 m/s and ``row2`` at 1e3 m/s after step 3."""

    def __init__(self, row, row2):
        self.row, self.row2 = row, row2

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count == 3:
            sim.particles.velocity[self.row] = (1e4, 0.0)
            sim.particles.velocity[self.row2] = (0.0, 1e3)


def test_cfl_breach_names_the_fastest_particles(tmp_path):
    """Two particles at 1e4 and 1e3 m/s, where the disk's speeds are <= omega R = 0.01 m/s, collapse
    the CFL limit h / |v|max by 1e6 (below time.min_dt_ratio = 1e-3 of the first dt): the run stops
    at step 3 and names those two as the fastest, in that order, before any particle of the disk."""
    err, _ = _fail(DISK, tmp_path, observers=[_KickOne(400, 900)])
    msg = _assert_names(err, 3, "CFL breach", rows=[400, 900])
    assert "time step collapsed" in msg and "limiting: cfl" in msg and "fastest particles" in msg
    speeds = [d["value"] for d in err.particles]
    assert speeds[:2] == pytest.approx([1e4, 1e3]) and speeds[2] <= 0.0101


# ---- 3. escape -------------------------------------------------------------------------------
class _Push:
    """Fault injection: particles 12 and 30 moved far outside the box before step 4."""

    @hookimpl
    def porescale_before_step(self, sim):
        if sim.step_count == 3:
            sim.particles.position[12] += (1.0, 0.0)  # 1 m: ~1e4 radii away
            sim.particles.position[30] += (0.0, -0.01)


def test_escaped_particles_are_named_farthest_first(tmp_path):
    """Two particles pushed out of the (non-periodic) box by 1 m and 1 cm: step 4 stops with
    'particle escape' naming both, the farther one first, with their positions outside the box."""
    err, sim = _fail(DISK, tmp_path, observers=[_Push()])
    msg = _assert_names(err, 4, "particle escape", rows=[12, 30])
    assert "2 particle(s) escaped the domain" in msg and "escaped particles" in msg
    assert err.particles[0]["position"][0] > sim.setup.box_hi[0] + 0.9


# ---- 4. PPE ----------------------------------------------------------------------------------
def test_ppe_stagnating_names_the_worst_rows(tmp_path):
    """One BiCGStab iteration for a relative residual of 1e-12: the residual falls (from 1 at the
    zero warm start) but not to tol, i.e. it stagnated, at the first solve (step 1); the message
    says so with both residuals and names the rows of the largest row residual."""
    err, _ = _fail(POIS, tmp_path, POIS_BASE + ["time.max_steps=3",
                                                "models.params.pyamg_bicgstab={tol: 1.0e-12, maxiter: 1}"])
    msg = _assert_names(err, 1, "PPE did not converge")
    assert "the residual stagnated (fell from" in msg and "after 1 iterations; tol 1e-12" in msg
    assert "worst rows" in msg
    values = [d["value"] for d in err.particles]
    assert values == sorted(values, reverse=True) and values[0] > 0


def test_ppe_diverging_is_told_from_stagnating(tmp_path):
    """A solver that returns a worse iterate than its warm start (x0 + 1e3: the residual grows)
    and reports no convergence: the message says 'diverged (grew from ...)', not 'stagnated'."""

    def prepare(sim):
        solver = sim.scheme.projection.solver

        def bad_solve(matrix, rhs, x0=None, tol=None):
            x = np.asarray(x0, dtype=float) + 1e3
            res = float(np.linalg.norm(rhs - matrix @ x) / np.linalg.norm(rhs))
            return SolveResult(x=x, iterations=7, residual=res, converged=False)

        solver.solve = bad_solve

    err, _ = _fail(POIS, tmp_path, POIS_BASE + ["time.max_steps=3"], prepare=prepare)
    msg = _assert_names(err, 1, "PPE did not converge")
    assert "the residual diverged (grew from" in msg and "after 7 iterations" in msg
    assert "stagnated" not in msg


# ---- 5. density error ------------------------------------------------------------------------
def test_density_error_past_its_bound(tmp_path):
    """dfdi measures the number-density error each step; the channel starts on the lattice, so its
    error is ~1e-7 after one step: a bound of 1e-9 must stop the run (and the default 0.5 must not,
    which the other tests on this config show).  The worst particles carry the error value."""
    err, _ = _fail(POIS, tmp_path, POIS_BASE + ["time.max_steps=4", "models.scheme=dfdi",
                                                "checks.density_error_max=1.0e-9"])
    assert err.step in (1, 2)
    msg = _assert_names(err, err.step, "density error past its bound")
    assert "checks.density_error_max = 1e-09" in msg
    assert all(abs(d["value"]) > 1e-9 for d in err.particles)


# ---- 6. open-plane volume balance -----------------------------------------------------------
def test_open_plane_volume_imbalance(tmp_path):
    """The inlet plane of the channel no longer refills (its ``inflow`` flag off), so fluid leaves
    at the outlet and nothing enters: the real fluid volume falls by a lattice row each time the
    flow advances one spacing.  With the default bound (0.1 + one row per plane) the run stops
    within 60 steps (measured: at steps 26-32, 17 % below), naming the plane volumes and fluxes (the
    outlet's removed volume > 0, the inlet's inserted 0) and the fastest particles at the planes."""

    def prepare(sim):
        sim.open_boundary_handler.open_planes()[0].inflow = False

    err, _ = _fail(POIS, tmp_path, POIS_BASE + ["time.max_steps=60"], prepare=prepare)
    msg = _assert_names(err, err.step, "open-boundary volume imbalance")
    assert "below its initial" in msg and "checks.volume_drift_max = 0.1" in msg
    assert re.search(r"inlet \(in 0 m\^2, out 0 m\^2, flux [-0-9.e+]+ m\^2/s\)", msg), msg
    assert re.search(r"outlet \(in 0 m\^2, out [1-9][0-9.e+-]* m\^2", msg), msg
    assert "fastest particles through the planes" in msg


# ---- the outputs of a failed run -------------------------------------------------------------
def _numeric_datasets(path):
    """Every floating-point dataset of the file; of the extra-field pool, the values each snapshot
    holds (``extra_present`` = 1: a snapshot without a field, as the core-only last-good one, leaves
    the format's NaN fill of "absent" in its rows, which no reader returns as a value)."""
    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "fc":
            out[name] = obj[()]

    with h5py.File(path, "r") as f:
        f.visititems(visit)
        attrs = dict(f.attrs)
        pool = f["particles/extra_float"]
        present = f["snapshots/extra_present"][()]
        names = list(f["snapshots/extra_present"].attrs["columns"])
        columns = list(pool.attrs["columns"])
        held = []
        for s, (off, n) in enumerate(zip(f["snapshots/offset"][()], f["snapshots/count"][()])):
            cols = [c for c, name in enumerate(columns) if present[s, names.index(name)]]
            held.append(pool[off:off + n][:, cols].ravel())
        out["particles/extra_float"] = np.concatenate(held)
    return out, attrs


def _no_non_finite(obj, where="summary"):
    if isinstance(obj, dict):
        for k, v in obj.items():
            _no_non_finite(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _no_non_finite(v, f"{where}[{i}]")
    elif isinstance(obj, float):
        assert np.isfinite(obj), where
    elif isinstance(obj, str):
        assert obj not in ("NaN", "Infinity", "-Infinity"), where


def test_failed_run_keeps_a_finite_file_with_the_last_good_state(tmp_path):
    """NaN velocities at step 13 (snapshots every 5): every value in run.h5 is finite, the
    file ends with the state of step 12 (the last good one, marked by ``last_good_snapshot`` and
    ``failed_step``) with the positions the run had then, and summary.json has the failure's step,
    time, cause and particles and no non-finite value anywhere (its raw text has no NaN marker)."""
    positions = {}

    class Record:
        @hookimpl
        def porescale_after_step(self, sim):
            positions[sim.step_count] = sim.particles.position.copy()

    err, _ = _fail(DISK, tmp_path, ["output.every=5"], observers=[Record(), _Poison(13, "velocity", [0, 1, 2, 3])])
    assert err.step == 13
    out = tmp_path / "out"
    data, attrs = _numeric_datasets(out / "run.h5")
    assert data and all(np.all(np.isfinite(v)) for v in data.values()), [k for k, v in data.items()
                                                                          if not np.all(np.isfinite(v))]
    run = open_run(out / "run.h5")
    assert [s.step for s in run.snapshots] == [0, 5, 10, 12]
    assert attrs["last_good_snapshot"] == 3 and attrs["failed_step"] == 13
    assert run.snapshots[-1].position == pytest.approx(positions[12])
    assert list(run.diagnostics["step"]) == list(range(13))  # no row of the failed step
    text = (out / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    summary = read_summary(out / "summary.json")
    _no_non_finite(json.loads(text))
    f = summary["failure"]
    assert summary["status"] == "failed"
    assert f["step"] == 13 and f["time"] == pytest.approx(err.time) and f["cause"] == "non-finite velocity"
    assert [p["index"] for p in f["particles"]] == [0, 1, 2]
    assert f["last_good_step"] == 12 and f["last_good_snapshot"] == 3
    assert f["message"] == str(err)


def test_cli_exit_code_and_one_line(cli, tmp_path):
    """The CLI prints the failure as one line with the particles and exits 3."""
    res = cli(["-q", "run", str(POIS), "--out", str(tmp_path / "o"), *[f"--set={s}" for s in POIS_BASE],
               "--set=time.max_steps=3", "--set=models.scheme=dfdi", "--set=checks.density_error_max=1e-9"])
    assert res.returncode == 3, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if "density error past its bound" in ln]
    assert len(lines) == 1 and PARTICLE.search(lines[0]) and "step " in lines[0], res.stderr


# ---- time-step limits ------------------------------------------------------------------------
def test_time_step_limits_are_diagnostics_and_counted(tmp_path):
    """Each limit of choose_dt is a diagnostic dt_<name> [s] (the disk's only limit is the CFL one,
    time.cfl h / |v|max, which then equals dt except on the last steps, shortened to meet t_end),
    and summary.json counts the steps each limit set dt; a fixed time.dt counts as 'fixed'."""
    sim = Simulation(load_config(DISK, ["time.max_steps=12"]), out_dir=tmp_path / "a")
    summary = sim.run()
    d = open_run(tmp_path / "a" / "run.h5").diagnostics
    assert np.all(np.isfinite(d["dt_cfl"])) and d["dt_cfl"][1:] == pytest.approx(d["dt"][1:], rel=1e-12)
    assert summary["dt_limiting_steps"] == {"cfl": 12}
    assert diagnostic_units("dt_cfl") == "s" and unit_of("dt_viscous") == "s"
    fixed = Simulation(load_config(DISK, ["time.max_steps=4", "time.dt=1.0e-4"]), out_dir=tmp_path / "b").run()
    assert fixed["dt_limiting_steps"] == {"fixed": 4}
    assert fixed["final_diagnostics"]["dt_cfl"] > 0.0
