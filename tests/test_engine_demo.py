"""The time loop on the kinematic demo scene (rigid rotation of a free disk).

The velocity field v = Omega e_z x r is linear, so with the Bonet–Lok corrected gradient its
vorticity (2 Omega) and divergence (0) are exact on every particle, the free edge included; the
error is round-off (~1e-13 measured), hence the 1e-10 bound.  Without correction, edge particles
have O(1) relative error, which the second test checks so that the first can fail.
The trajectory is integrated with RK4 at Omega dt ~ 0.03: the phase error after one revolution is
~ (Omega dt)^4 * Omega t ~ 1e-6 rad, i.e. < 1e-3 dx at R = 20 dx.
"""

import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation
from porescale.errors import SimulationError
from porescale.hooks import hookimpl
from porescale.io import open_run, read_summary


def _run(demo_config, tmp_path, overrides=()):
    r = load_config(demo_config, list(overrides))
    sim = Simulation(r, out_dir=tmp_path / "out")
    return sim, sim.run()


def test_demo_bonet_lok_exact_for_linear_field(demo_config, tmp_path):
    sim, summary = _run(demo_config, tmp_path)
    err = summary["reference_errors"]
    assert summary["status"] == "finished"
    assert err["vorticity_error_max"] < 1e-10
    assert err["divergence_max"] < 1e-10
    assert err["position_error_max"] < 1e-3
    assert summary["time"] == pytest.approx(2 * np.pi / 100.0, rel=1e-12)
    run = open_run(tmp_path / "out" / "run.h5")
    assert run.config["scene"]["name"] == "rotating_disk"
    assert len(run.snapshots) >= 2
    assert run.diagnostics["time"][-1] == pytest.approx(summary["time"])
    snap = run.snapshots[-1]
    assert snap.position.shape == (summary["particles"], 2)
    assert "vorticity" in snap.fields
    assert [s["stage"] for s in run.metadata["plan"]][:3] == ["neighbours", "pair_cache", "kernel_correction"]
    assert read_summary(tmp_path / "out" / "summary.json")["steps"] == summary["steps"]


def test_demo_uncorrected_gradient_is_wrong_at_the_edge(demo_config, tmp_path):
    sim, summary = _run(demo_config, tmp_path, ["models.correction=none", "time.max_steps=3"])
    assert summary["reference_errors"]["vorticity_error_max"] > 1e-2
    assert "kernel_correction" not in [s["stage"] for s in summary["plan"]]


def test_plan_lists_only_what_runs(demo_config):
    r = load_config(demo_config)
    sim = Simulation(r, out_dir=None)
    stages = [s.name for s in sim.plan]
    assert "field:velocity_gradient" in stages
    for absent in ("surface_tension", "contact_line", "shifting", "pressure_solver"):
        assert absent not in stages


class _Poison:
    """An observer that injects a NaN after step 25 (fault injection)."""

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count == 25:
            sim.particles.velocity[3, 0] = np.nan


def test_non_finite_state_stops_with_step_time_and_cause(demo_config, tmp_path):
    r = load_config(demo_config, ["output.every=10"])
    sim = Simulation(r, out_dir=tmp_path / "out", observers=[_Poison()])
    with pytest.raises(SimulationError) as exc:
        sim.run()
    msg = str(exc.value)
    assert "step 25" in msg and "non-finite velocity" in msg and "t = " in msg
    run = open_run(tmp_path / "out" / "run.h5")
    # the regular snapshots, then the last good state (before the failed step 25) marked in the file
    assert [s.step for s in run.snapshots] == [0, 10, 20, 24]
    assert run.attrs["last_good_snapshot"] == 3 and run.attrs["failed_step"] == 25
    assert read_summary(tmp_path / "out" / "summary.json")["status"] == "failed"


def test_cli_run_demo(cli, demo_config, tmp_path):
    res = cli(["run", str(demo_config), "--out", str(tmp_path / "o")])
    assert res.returncode == 0, res.stderr
    assert "plan:" in res.stderr and "errors against the reference" in res.stdout
    assert "\r" not in res.stderr  # no progress bar when stderr is not a terminal


class _Kick:
    """Fault injection: multiply the speeds by 1e5 after step 5 (the CFL limit then collapses dt)."""

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count == 5:
            sim.particles.velocity[:] *= 1e5


def test_cfl_breach_stops_the_run(demo_config, tmp_path):
    r = load_config(demo_config, ["output.every=2"])
    sim = Simulation(r, out_dir=tmp_path / "out", observers=[_Kick()])
    with pytest.raises(SimulationError) as exc:
        sim.run()
    assert "CFL breach" in str(exc.value) and "step " in str(exc.value)
    # the last snapshot is the state the breach was found in (step 5, after the kick)
    assert [s.step for s in open_run(tmp_path / "out" / "run.h5").snapshots] == [0, 2, 4, 5]


def test_cfl_breach_stops_a_run_with_fixed_dt(demo_config, tmp_path):
    """With ``time.dt`` fixed the time step cannot collapse, so the stable limits themselves are
    watched: speeds 1e5 times larger shrink the advective limit h/|v| by 1e5 < min_dt_ratio = 1e-3
    (seen before this check: an unshifted Taylor-Green run reached |v| ~ 1e12 and 'finished')."""
    r = load_config(demo_config, ["output.every=2", "time.dt=1.0e-3", "time.allow_unstable_dt=true"])
    sim = Simulation(r, out_dir=tmp_path / "out", observers=[_Kick()])
    with pytest.raises(SimulationError) as exc:
        sim.run()
    msg = str(exc.value)
    assert "CFL breach" in msg and "fixed time.dt" in msg and "step 5" in msg
    run = open_run(tmp_path / "out" / "run.h5")
    assert [s.step for s in run.snapshots] == [0, 2, 4, 5]
    # the buffered diagnostics rows (output.diagnostics_buffer = 50) are all on disk: steps 0..5
    assert list(run.diagnostics["step"]) == [0, 1, 2, 3, 4, 5]
