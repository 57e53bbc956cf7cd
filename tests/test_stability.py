"""`porescale stability`: the shipped suite, its checks on input, the time step as a multiple of a
stability limit, and one small real suite through the CLI (a survived and a failed cell, the map)."""

from pathlib import Path

import pytest

from porescale.errors import ConfigError
from porescale.stability import SUITE, build_specs, limit_at_start, load_suite

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_suite_covers_the_model_kinds_and_has_a_quick_subset():
    """Every case config exists and resolves to a run; the rows include the projection variants,
    the surface-tension models, the contact-line angle estimates and the PPE solvers."""
    suite = load_suite(SUITE)
    assert {"reference", "df", "di", "incremental", "hu_adams", "pairwise", "clf_local", "direct",
            "ilu_bicgstab"} <= set(suite.rows)
    assert all(c.config.is_file() for c in suite.cases)
    assert 3 <= sum(c.quick for c in suite.cases) <= 6
    used = {r for c in suite.cases for r in c.rows}
    assert used == set(suite.rows), f"rows no case runs: {set(suite.rows) - used}"


def test_unknown_row_and_bad_dt_are_one_line_errors(tmp_path):
    p = tmp_path / "suite.yaml"
    cfg = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"
    p.write_text(f"rows: {{reference: {{set: []}}}}\ncases:\n  - {{name: a, config: {cfg}, rows: [nope]}}\n")
    with pytest.raises(ConfigError, match="no row or group 'nope'; rows: reference"):
        load_suite(p)
    p.write_text(f"rows: {{reference: {{set: []}}}}\ncases:\n  - {{name: a, config: {cfg}, dt: {{limit: cfl}}}}\n")
    with pytest.raises(ConfigError, match=r"dt: must be \{limit: NAME, factor: NUMBER > 0\}"):
        load_suite(p)


def test_row_needing_a_model_the_case_lacks_is_not_applicable(tmp_path):
    p = tmp_path / "suite.yaml"
    cfg = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"
    p.write_text("rows:\n  reference: {set: []}\n  hu: {set: [models.surface_tension=hu_adams], "
                 f"needs: [surface_tension]}}\ncases:\n  - {{name: a, config: {cfg}, rows: [reference, hu]}}\n")
    items = build_specs(load_suite(p))
    assert [(r, s is None) for _, r, s in items] == [("reference", False), ("hu", True)]


def test_dt_multiple_is_the_engine_limit_times_the_factor(tmp_path):
    """The fixed dt of a `dt` case is factor x the limit the engine itself computes at t = 0 (the
    viscous limit 0.125 h^2 / nu of the hydrostatic box, written out here)."""
    cfg = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"
    p = tmp_path / "suite.yaml"
    p.write_text(f"rows: {{reference: {{set: []}}}}\ncases:\n  - {{name: a, config: {cfg}, "
                 "set: [scene.params.particles_across=10], dt: {limit: viscous, factor: 2.0}}\n")
    (_, _, spec), = build_specs(load_suite(p))
    dt = float(next(o for o in spec.overrides if o.startswith("time.dt=")).split("=")[1])
    h = 2.1 * 1.0e-3 / 10
    assert dt == pytest.approx(2.0 * 0.125 * h ** 2 / (1.0e-3 / 1000.0), rel=1e-12)
    assert "time.allow_unstable_dt=true" in spec.overrides
    with pytest.raises(ConfigError, match="'capillary' is not a limit of this case at t = 0; its limits: "):
        limit_at_start({"scene": {"name": "hydrostatic", "params": {"particles_across": 10}},
                        "models": {"scheme": "df", "pressure_solver": "direct", "boundaries": ["morris_wall"]},
                        "time": {"t_end": 1.0}}, [], "capillary")


def test_stability_cli_survived_and_failed_cells(tmp_path, cli):
    """A two-row suite on the hydrostatic box: the reference survives; a row with a fixed dt far
    above the viscous limit fails with the engine's message.  The failure of a non-reference row
    does not set the exit status; a failure of the reference row does, unless the case lists it
    as a known failure."""
    cfg = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"
    suite = tmp_path / "suite.yaml"
    base = ("rows:\n  reference: {set: []}\n  huge_dt: {set: [time.dt=0.05, time.allow_unstable_dt=true]}\n"
            f"cases:\n  - {{name: box, config: {cfg}, set: [scene.params.particles_across=10, time.max_steps=30],"
            " rows: [reference, huge_dt], reference: {metric: pressure_error, bound: 0.5}")
    suite.write_text(base + "}\n")
    doc = tmp_path / "stability.md"
    r = cli(["stability", "--suite", str(suite), "--doc", str(doc), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert r.returncode == 0, r.stderr[-2000:]
    text = doc.read_text()
    assert "| reference | survived |" in text
    line = next(ln for ln in text.splitlines() if ln.startswith("| huge_dt |"))
    assert "**failed**" in line and "step" in line
    assert (tmp_path / "stability" / "generated" / "stability_map.png").is_file()
    # the reference row failing sets the exit status ...
    suite.write_text(base.replace("rows: [reference, huge_dt]", "rows: [reference]").replace(
        "time.max_steps=30]", "time.max_steps=30, time.dt=0.05, time.allow_unstable_dt=true]") + "}\n")
    r = cli(["stability", "--suite", str(suite), "--doc", str(doc), "--out", str(tmp_path / "o2"), "--workers", "1"])
    assert r.returncode == 1 and "1 reference-row runs failed or missed their bound" in r.stderr
    # ... unless it is a known failure with its bound
    suite.write_text(base.replace("rows: [reference, huge_dt]", "rows: [reference]").replace(
        "time.max_steps=30]", "time.max_steps=30, time.dt=0.05, time.allow_unstable_dt=true]")
        + ", expect_failure: 'dt above the viscous limit'}\n")
    r = cli(["stability", "--suite", str(suite), "--doc", str(doc), "--out", str(tmp_path / "o3"), "--workers", "1"])
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Known failure of the reference set: dt above the viscous limit" in doc.read_text()


@pytest.mark.parametrize("config, overrides, expected", [
    ("two_phase/static_drop.yaml", ["scene.params.particles_across=20"], "incremental"),
    ("two_phase/static_drop.yaml", ["scene.params.particles_across=20", "scene.params.rho_n=100.0"], "standard"),
    ("two_phase/wall_drop.yaml", ["scene.params.particles_across=12", "scene.params.rho_w=1.8"], "standard"),
    ("two_phase/wall_drop.yaml", ["scene.params.particles_across=12"], "standard"),
    ("kunz2015/mini_drainage.yaml", ["resolution.dx=25.0e-6"], "standard"),
])
def test_projection_auto_uses_the_increment_only_inside_its_measured_range(config, overrides, expected):
    """`projection: auto` takes the increment on periodic scenes up to density ratio 10 (the drop:
    spurious currents below Ca 1e-3) and the standard projection next to walls (where the increment
    grows a wall mode with surface tension and a density jump: the five-pillar drainage diverges at
    step 116) and at large density ratios; the run's notes say which and why."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    sim = Simulation(load_config(ROOT / "configs" / config,
                                 overrides + ['models.params.dfdi={"projection": "auto"}']), out_dir=None)
    assert sim.scheme._projection == expected
    assert (sim.scheme.increment_weight is not None) == (expected == "incremental")
    note = next(n for n in sim.setup.notes if "projection auto" in n)
    assert note.startswith(f"dfdi: projection auto -> {expected}")
    assert (expected == "standard") == ("(" in note)  # the reason when the increment is not used


@pytest.mark.parametrize("rho_w, warned", [(1.8, False), (1000.0, True)])
def test_two_fluids_of_very_different_density_next_to_walls_are_flagged(rho_w, warned):
    """Next to walls the two-phase models were measured stable up to a density ratio of 2 with any
    viscosity ratio (the Fluorinert / water pair is 1.8); the wall drop at 10-1000 with a
    viscosity ratio of 100 fails within 75 steps.  A scene outside that range runs with a warning
    in the log and the summary naming the bound."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    sim = Simulation(load_config(ROOT / "configs" / "two_phase" / "wall_drop.yaml",
                                 ["scene.params.particles_across=12", f"scene.params.rho_w={rho_w}"]), out_dir=None)
    flagged = [w for w in sim.preflight_warnings if "outside the measured stable range" in w]
    assert bool(flagged) == warned
    if warned:
        assert flagged[0].startswith("two fluids of density ratio 1e+03 with surface tension next to walls")


def test_jittered_hydrostatic_box_is_stable_with_the_reference_set(tmp_path):
    """The hydrostatic box with every fluid position jittered by 20 % of dx: `df` alone drifts (in
    the suite: speed 0.07 sqrt(gH), pressure error 7 % after 250 steps; at 10 % jitter it blew up
    near step 240), the reference set (dfdi: density-invariant correction + shifting) holds the
    state.  Bounds: the ordered box's own validation bounds, pressure error 5e-3 of rho g H and
    speed 1e-3 sqrt(gH) (configs/validation/cases.yaml, hydrostatic)."""
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.stability import load_suite

    suite = load_suite(SUITE)
    ov = suite.reference_set + ["scene.params.particles_across=20", "scene.params.perturb=0.2", "time.max_steps=150",
                                "output.every=1000"]
    s = Simulation(load_config(ROOT / "configs" / "kunz2015" / "hydrostatic.yaml", ov), out_dir=tmp_path).run()
    assert s["status"] == "max_steps"
    assert s["reference_errors"]["pressure_error"] < 5e-3
    assert s["final_diagnostics"]["max_speed_ratio"] < 1e-3
