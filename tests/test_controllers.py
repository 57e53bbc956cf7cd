"""Controllers: the inlet-velocity PI control, the quasistatic drainage protocol (Kunz Sect. 4.2.3)
and the breakthrough stop (Sect. 4.2.2).  Tolerances are justified per test."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from porescale.references.duct import kappa_reduced
from porescale.builtin.controllers.drainage import QuasistaticDrainage
from porescale.config import load_config
from porescale.engine import Simulation
from porescale.errors import ConfigError
from porescale.interfaces import OpenBoundary
from porescale.particles import Phase

ROOT = Path(__file__).resolve().parents[1]
POIS = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"

PI_CHANNEL = ["scene.params.particles_across=12", "scene.params.dp=5.0", "time.t_end=0.012",
              "models.dimension_reduction=[hele_shaw]", "models.params.hele_shaw.depth=1.0e-4",
              "models.params.hele_shaw.implicit=false", "models.controllers=[inlet_velocity_pi]",
              "models.params.inlet_velocity_pi.setpoint=0.01", "models.params.inlet_velocity_pi.kp=1800.0",
              "models.params.inlet_velocity_pi.ki=1.8e6", "models.params.inlet_velocity_pi.window=6",
              "output.every=1000"]


def test_pi_control_finds_the_pressure_drop_of_the_reduced_channel(tmp_path):
    """Plates D = 160 um apart with the Hele-Shaw drag of a 100 um gap (Eq. 25), driven by the PI
    control of the inlet pressure to a mean inflow velocity of 1 cm/s.  At steady state the
    pressure drop must be the one of the reduced model, dp = v mu L / kappa_reduced(D, a)
    (porescale.references.duct; docs/models.md), 8.972 Pa, and the inflow velocity the set point.

    The controller knows nothing of that value: it finds it by feedback.  Measured: dp = 8.75 Pa
    (-2.5 %) at 12 across and 8.91 Pa (-0.7 %) at 24 across, so the error is the channel's
    discretisation and converges (as in Table 1, whose 40-across rows are within 2 %); the
    velocity is held to < 1e-4 relative.  Bounds: 4 % on dp (the 12-across discretisation error with margin), 0.5 % on
    the velocity.  The explicit drag is used: the implicit one carries an O(c dt) = 12 % steady
    bias in a pressure-driven flow at this dt (dimension_reduction.py), which this test would see.
    """
    sim = Simulation(load_config(POIS, PI_CHANNEL), out_dir=tmp_path)
    s = sim.run()
    d = s["final_diagnostics"]
    L, D = 3 * 160e-6, 160e-6
    dp_ref = 0.01 * 1e-3 * L / kappa_reduced(D, 1e-4)
    assert dp_ref == pytest.approx(8.972, rel=1e-3)
    assert abs(d["pi_inflow_velocity"] - 0.01) < 5e-3 * 0.01
    assert abs(d["pi_dp"] - dp_ref) < 0.04 * dp_ref
    assert d["flux_inlet"] == pytest.approx(-0.01 * D, rel=5e-3)


def test_controller_needs_an_open_boundary_and_names_the_planes(tmp_path):
    bad = [o for o in PI_CHANNEL if "setpoint" not in o] + ["models.params.inlet_velocity_pi.boundary=inflow"]
    with pytest.raises(ConfigError, match="no open boundary 'inflow'; the scene has: inlet, outlet"):
        Simulation(load_config(POIS, bad), out_dir=tmp_path)
    closed = PI_CHANNEL + ["models.boundaries=[morris_wall]"]
    with pytest.raises(ConfigError, match="needs an open-boundary handler"):
        Simulation(load_config(POIS, closed), out_dir=tmp_path)


def test_breakthrough_stop_ends_the_run_with_status_stopped(tmp_path):
    """The Poiseuille fluid is one non-wetting phase that touches the outlet from the start, so the
    breakthrough condition holds after the first step: the run ends there with status 'stopped',
    the reason in the summary, and the last state on disk."""
    from porescale.io import open_run

    ov = ["scene.params.particles_across=10", "time.t_end=0.01", "models.controllers=[breakthrough_stop]"]
    sim = Simulation(load_config(POIS, ov), out_dir=tmp_path)
    s = sim.run()
    assert s["status"] == "stopped" and s["steps"] == 1
    assert "breakthrough" in s["stop_reason"]
    assert s["controllers"]["breakthrough_stop"]["breakthrough"] is True
    run = open_run(tmp_path / "run.h5")
    assert run.snapshots[-1].step == 1


class _Handler:
    def __init__(self, planes):
        self.planes = planes

    def plane(self, name):
        return next(b for b in self.planes if b.name == name)

    def set_pressure(self, name, value):
        self.plane(name).pressure = float(value)


def _fake_sim(n_w=100, n_n=0):
    """A channel of real fluid particles in x in [0, 1], the wetting ones at the outlet end."""
    n = n_w + n_n
    x = np.linspace(0.0, 1.0, n, endpoint=False)
    phase = np.where(np.arange(n) < n_n, Phase.NONWETTING, Phase.WETTING).astype(np.int8)
    particles = SimpleNamespace(position=np.c_[x, np.zeros(n)], velocity=np.zeros((n, 2)), volume=np.ones(n),
                                phase=phase, real_fluid_mask=np.ones(n, dtype=bool))
    planes = [OpenBoundary("inlet", (0.0, 0.0), (-1.0, 0.0), (-1.0, 1.0), 1000.0, inflow=True),
              OpenBoundary("outlet", (1.0, 0.0), (1.0, 0.0), (0.0, 1.0), 1000.0)]
    stops = []
    sim = SimpleNamespace(particles=particles, open_boundary_handler=_Handler(planes),
                          scene=SimpleNamespace(provides=lambda what: False),
                          dx=0.01, dt=1e-4, time=0.0, request_stop=stops.append)
    return sim, stops


def test_displacement_measure_reads_the_motion_of_the_particles_not_their_velocity():
    """``measure: displacement`` must read the band's mean displacement over the last step / dt,
    which includes the scheme's position corrections, where ``velocity`` reads the velocity field
    alone.  The stand-in particles have zero velocity and are moved by 1e-3 into the domain per
    step (dt = 1e-4, so 10 m/s), a first-order exact rate: the reading must be 10 m/s to round-off
    (1e-9 relative) from the second call on, 0 at the first (nothing to difference yet), while the
    velocity measure reads 0.  Particles that enter or leave the band during the step (the band
    is the first 10 dx = 0.1 from the inlet plane) are not counted."""
    from porescale.builtin.controllers.drainage import InletVelocityPI

    sim, _ = _fake_sim()
    sim.particles.ident = np.arange(100, dtype=np.int64)[::-1].copy()  # not sorted: matched by id
    readings = {}
    for measure in ("velocity", "displacement"):
        c = InletVelocityPI({"measure": measure, "window": 10.0})
        c.setup(sim)
        x0 = sim.particles.position.copy()
        got = []
        for step in range(3):
            got.append(c.inflow_velocity(sim))
            sim.particles.position[:, 0] += 1e-3
        sim.particles.position[:] = x0
        readings[measure] = got
    assert readings["velocity"] == [0.0, 0.0, 0.0]
    assert readings["displacement"][0] == 0.0
    assert readings["displacement"][1:] == pytest.approx([10.0, 10.0], rel=1e-9)


def test_quasistatic_protocol_relaxes_after_each_saturation_drop_and_stops():
    """The protocol of Kunz Sect. 4.2.3 on a stand-in state (no flow is computed: the controller's
    logic alone).  Each time 5 % of the wetting volume has been replaced, the set point must go to
    0 for t_relax; at the end of a relaxation p_c = p_in - p_out, averaged over its last 20 %, and
    S_w are recorded; after `stages` relaxations the run is asked to stop.  The inlet pressure of
    the stand-in is set by the controller itself (no flow answers it), so p_c is checked against
    the value the controller wrote over the averaging window, exactly."""
    sim, stops = _fake_sim()
    c = QuasistaticDrainage({"stages": 2, "t_relax": 1e-3, "kp": 0.0, "ki": 1e5, "setpoint": 0.01})
    c.setup(sim)
    assert c.s_start == 1.0 and c.mode == "displace"
    p = sim.particles
    modes, written = [], []
    for step in range(200):
        sim.time += sim.dt
        k = min(step // 5, 99)  # one wetting particle turns non-wetting every five steps
        p.phase[:k] = Phase.NONWETTING
        c.after_step(sim)
        modes.append(c.mode)
        written.append((sim.time, c.plane.pressure - 1000.0))
        if stops:
            break
    assert stops and "2 relaxed states" in stops[0]
    assert [r["stage"] for r in c.relaxed] == [1, 2]
    first = c.relaxed[0]
    assert first["S_w"] <= 0.95 + 1e-12
    # the displacement resumes after the relaxation: the second state is 5 % further down
    assert c.relaxed[1]["S_w"] <= first["S_w"] - 0.05 + 1e-12
    # during a relaxation the set point is 0: with no flow answering, the error is 0 and the
    # integral (so p_in) stays constant, so p_c equals the pressure the controller kept there
    t1 = first["time"]
    # each sample is the pressure in force during that step, i.e. the one written a step before
    window = [v for t, v in written if t1 - 0.2e-3 - sim.dt - 1e-12 <= t <= t1 - sim.dt + 1e-12]
    assert first["p_c"] == pytest.approx(np.mean(window), rel=1e-12)
    assert "relax" in modes and modes.index("relax") > 0


def test_quasistatic_states_record_the_throats_where_the_scene_has_them():
    """Where the scene provides ``throats``, each relaxed state must carry the non-wetting fraction
    of every throat at that instant and the summary the throats' widths and entry pressures (what
    the quasistatic p_c is set against); the stand-in scene's fractions follow the phase field."""
    sim, stops = _fake_sim()
    p = sim.particles

    def throats(s):
        frac = np.array([np.mean(p.phase[:50] == Phase.NONWETTING), np.mean(p.phase[50:] == Phase.NONWETTING)])
        return {"width": np.array([80e-6, 120e-6]), "entry_pressure": np.array([1750.0, 1426.0]),
                "nonwetting_fraction": frac}

    sim.scene = SimpleNamespace(provides=lambda what: what == "throats", throats=throats)
    c = QuasistaticDrainage({"stages": 1, "t_relax": 1e-3, "kp": 0.0, "ki": 1e5, "setpoint": 0.01})
    c.setup(sim)
    for step in range(100):
        sim.time += sim.dt
        p.phase[:min(step // 2, 30)] = Phase.NONWETTING
        c.after_step(sim)
        if stops:
            break
    assert stops
    s = c.summary(sim)
    assert s["throats"] == {"width_m": [80e-6, 120e-6], "entry_pressure_Pa": [1750.0, 1426.0]}
    # the state at the end of the relaxation (the stand-in kept draining: 10 of the first 50)
    assert s["relaxed_states"][0]["throat_nonwetting_fraction"] == list(throats(sim)["nonwetting_fraction"]) == [0.2, 0.0]


def test_breakthrough_stop_ends_a_run_whose_front_has_stopped():
    """``stall_time``: the run must be asked to stop once S_w has fallen by less than
    ``stall_saturation`` over a full ``stall_time`` (a front held at a barrier, Kunz's 1.678 kPa),
    and not while the front advances.  The stand-in drains one particle of 100 (0.01 of S_w) a
    step for 30 steps, then holds still: with stall_time = 10 steps and stall_saturation = 5e-3,
    no stop while it drains, a stop exactly when the last drained particle lies stall_time back
    (the drop over the window is then 0; a step earlier it is 0.01 > 5e-3)."""
    from porescale.builtin.controllers.drainage import BreakthroughStop

    sim, stops = _fake_sim()
    p = sim.particles
    p.position[:, 0] -= 1.0  # the whole stand-in well away from the outlet at x = 1: no breakthrough
    c = BreakthroughStop({"stall_time": 10 * sim.dt, "stall_saturation": 5e-3, "distance": 3.0})
    c.setup(sim)
    stopped_at = None
    for step in range(1, 60):
        sim.time = step * sim.dt
        if step <= 30:
            p.phase[step - 1] = Phase.NONWETTING
        c.after_step(sim)
        if stops:
            stopped_at = step
            break
    assert stopped_at == 40, stopped_at
    assert "stopped front" in stops[0] and "S_w = 0.7000" in stops[0]
    assert c.summary(sim) == {"breakthrough": False, "stopped_front": True, "time": sim.time}


def test_implicit_drag_bias_under_a_pressure_drive_and_auto_mode(tmp_path):
    """The implicit Hele-Shaw drag divides v* by 1 + c dt but not the projection's correction, so
    at a steady pressure-driven state the pressure force is amplified by 1 + c dt: the PI control
    then finds a dp smaller by exactly that factor (docs/models.md).  With c = 12 mu/(rho a^2) =
    1200 1/s and this run's dt the factor is 1/(1 + 0.118); bound 1 % on the ratio (the two runs'
    discretisation errors are the same to well below that).  ``implicit: auto`` (the default) is
    explicit at this c dt < 0.5 and must give the explicit answer (to 1e-6: two runs of the same
    config differ at 3e-9, the AMG set-up is not bit-reproducible)."""
    ex = Simulation(load_config(POIS, PI_CHANNEL), out_dir=tmp_path / "ex")
    s_ex = ex.run()
    im = Simulation(load_config(POIS, PI_CHANNEL + ["models.params.hele_shaw.implicit=true"]), out_dir=tmp_path / "im")
    s_im = im.run()
    auto = Simulation(load_config(POIS, PI_CHANNEL + ["models.params.hele_shaw.implicit=auto"]), out_dir=tmp_path / "au")
    s_au = auto.run()
    c_dt = 1200.0 * s_ex["final_diagnostics"]["dt"]
    ratio = s_im["final_diagnostics"]["pi_dp"] / s_ex["final_diagnostics"]["pi_dp"]
    assert ratio == pytest.approx(1.0 / (1.0 + c_dt), rel=0.01)
    assert s_au["final_diagnostics"]["pi_dp"] == pytest.approx(s_ex["final_diagnostics"]["pi_dp"], rel=1e-6)
