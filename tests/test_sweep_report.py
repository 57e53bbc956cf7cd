"""The sweep report (porescale.analysis.sweep_report) on synthetic run folders: run.h5 files written
with porescale's own RunWriter (the five-pillar mini_drainage config, a lattice of particles, a
few hundred diagnostics rows with known end values) and summary.json files; no simulation."""

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from porescale.analysis import sweep_report
from porescale.config import load_raw
from porescale.io import RunWriter, write_summary

ROOT = Path(__file__).resolve().parents[1]
MINI = ROOT / "configs" / "kunz2015" / "mini_drainage.yaml"
DX = 20e-6  # the lattice of the synthetic snapshots (the config's dx is 10 um; only the drawing uses it)


def _config(dp: float, controller: str = "breakthrough_stop") -> dict:
    cfg = load_raw(MINI)
    cfg["scene"]["params"]["dp"] = dp
    cfg["models"]["controllers"] = [controller]
    return cfg


def _particles(front: float) -> SimpleNamespace:
    """Fluid particles on a lattice over the inflow channel and the micro-model (pillars included:
    the report does not care), non-wetting for x < front."""
    p = load_raw(MINI)["scene"]["params"]
    xs = np.arange(0.5, round((p["inflow_length"] + p["length"]) / DX)) * DX
    ys = np.arange(0.5, round(p["width"] / DX)) * DX
    pos = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    n = len(pos)
    return SimpleNamespace(position=pos, velocity=np.zeros((n, 2)), pressure=2000.0 - 1e6 * pos[:, 0],
                           phase=np.where(pos[:, 0] < front, 1, 0).astype(np.int8), ident=np.arange(n))


def write_run(folder: Path, dp: float, s_w_end: float, a_wn_end: float, *, rows: int = 200, dt: float = 5e-5,
              summary: dict | None = None, extra=None, controller: str = "breakthrough_stop") -> Path:
    """A run folder: S_w falls linearly from 1 to ``s_w_end``, A_wn rises to ``a_wn_end`` [m^2],
    p_c at the interfaces is 900 Pa in the first half and 1500 Pa (with zeros: no interface) in the
    second; ``extra(k)`` adds diagnostics to row k."""
    t = np.arange(rows) * dt
    f = t / t[-1]
    with RunWriter(folder / "run.h5", _config(dp, controller), {}, diagnostics_buffer=rows, xdmf=False) as w:
        w.write_snapshot(0.0, 0, _particles(0.3e-3))
        for k in range(rows):
            pc = 900.0 if f[k] < 0.5 else (0.0 if k % 5 == 0 else 1500.0)
            vals = {"S_w": 1.0 - (1.0 - s_w_end) * f[k], "p_in": 1000.0 + dp, "p_out": 1000.0,
                    "p_c_interfaces": pc, "L_wn_h": 1e-3, "A_wn": 5e-8 + (a_wn_end - 5e-8) * f[k],
                    "a_wn": 300.0 + 100.0 * f[k], "A_ws": 6e-6, "F": -2e-7, "inflow_velocity": 0.01,
                    "pore_volume": 1e-10, **(extra(k) if extra else {})}
            w.append_diagnostics(float(t[k]), k, vals)
        w.write_snapshot(float(t[-1]), rows - 1, _particles(0.3e-3 + 0.4e-3 * (1.0 - s_w_end)))
    if summary is not None:
        write_summary(folder / "summary.json", {"steps": rows - 1, "time": float(t[-1]), "wall_time_s": 12.5,
                                                "status": "stopped", "resumed_from_step": None, **summary})
    return folder


def _breakthrough(t_end: float = 199 * 5e-5) -> dict:
    return {"controllers": {"breakthrough_stop": {"breakthrough": True, "stopped_front": False, "time": t_end}}}


def _stopped() -> dict:
    return {"controllers": {"breakthrough_stop": {"breakthrough": False, "stopped_front": True, "time": 0.0}}}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Five runs: a stopped front (1.5 kPa), one still running with a stale summary (2 kPa), and
    breakthrough at 3, 4 and 6 kPa (S_w at breakthrough 0.7, 0.55, 0.4; A_wn 0.1, 0.2, 0.3 mm^2)."""
    base = tmp_path_factory.mktemp("sweep")
    stale = {"steps": 50, "time": 50 * 5e-5, "status": "interrupted",
             "controllers": {"breakthrough_stop": {"breakthrough": False, "stopped_front": False}}}
    runs = {
        "dp1500": write_run(base / "dp1500", 1500.0, 0.9, 0.8e-7, summary=_stopped(),
                            extra=lambda k: {"volume_balance_error": 1e-3 * k / 199}),
        "dp2000": write_run(base / "dp2000", 2000.0, 0.85, 0.9e-7),
        "dp3000": write_run(base / "dp3000", 3000.0, 0.7, 1e-7, summary=_breakthrough(),
                            extra=lambda k: {"inlet_inserted_volume": 2e-7 * k, "inlet_removed_volume": 0.0,
                                             "outlet_inserted_volume": 0.0, "outlet_removed_volume": 1.9e-7 * k}),
        "dp4000": write_run(base / "dp4000", 4000.0, 0.55, 2e-7, summary=_breakthrough()),
        "dp6000": write_run(base / "dp6000", 6000.0, 0.4, 3e-7, summary=_breakthrough()),
    }
    write_summary(runs["dp2000"] / "summary.json", stale)  # of an earlier session: not read
    return base, runs


def test_rows_read_the_end_from_the_summary(sweep):
    _, runs = sweep
    rows = {k: sweep_report.load_run(p).row for k, p in runs.items()}
    assert [rows[k]["end"] for k in runs] == ["stopped front", "not finished", "breakthrough", "breakthrough",
                                              "breakthrough"]
    assert rows["dp2000"]["end_words"] == f"running/interrupted at t = {199 * 5e-5 * 1e3:.4g} ms"
    assert rows["dp2000"]["wall_time_s"] is None and rows["dp2000"]["steps"] == 199
    assert any("summary.json is of an earlier" in n for n in rows["dp2000"]["notes"])
    r = rows["dp4000"]
    assert r["dp_kPa"] == 4.0 and r["t_end_ms"] == pytest.approx(199 * 5e-5 * 1e3)
    assert r["steps"] == 199 and r["wall_time_s"] == 12.5
    assert r["S_w_end"] == pytest.approx(0.55) and r["A_wn_end_mm2"] == pytest.approx(0.2)
    assert r["a_wn_end_per_m"] == pytest.approx(400.0)
    assert r["p_c_median_second_half_Pa"] == 1500.0  # the zeros (no interface) left out
    assert r["volume_balance_error_end"] is None  # neither the diagnostic nor the plane volumes
    assert rows["dp1500"]["volume_balance_error_end"] == pytest.approx(1e-3)
    # from the plane volumes: |net in - net out| / pore area of the five-pillar model
    p = load_raw(MINI)["scene"]["params"]
    pore = p["length"] * p["width"] - sum(math.pi * r ** 2 for _, _, r in p["pillars"])
    assert rows["dp3000"]["volume_balance_error_end"] == pytest.approx(0.1e-7 * 199 / pore, rel=1e-9)
    assert rows["dp3000"]["volume_balance_max_abs"] == pytest.approx(0.1e-7 * 199 / pore, rel=1e-9)
    # the signed balance 0.1e-7 k / pore averaged over rows k = 100 ... 199 (t >= t_end / 2)
    assert rows["dp3000"]["volume_balance_mean_second_half"] == pytest.approx(0.1e-7 * 149.5 / pore, rel=1e-9)
    assert rows["dp1500"]["volume_balance_mean_second_half"] is None  # the diagnostic only: no sign
    assert r["throats"] > 0 and 0 <= r["invaded_throats"] <= r["throats"]


def test_checks_over_the_breakthrough_runs(sweep):
    _, runs = sweep
    rows = sorted((sweep_report.load_run(p).row for p in runs.values()), key=lambda r: r["dp_kPa"])
    sw, awn, front = sweep_report.checks(rows)
    assert sw["passed"] is True and sw["dp_kPa"] == [3.0, 4.0, 6.0]
    assert sw["S_w_end"] == pytest.approx([0.7, 0.55, 0.4])
    assert awn["passed"] is True and awn["A_wn_end_mm2"] == pytest.approx([0.1, 0.2, 0.3])
    assert front["highest_stopped_dp_kPa"] == 1.5 and front["lowest_breakthrough_dp_kPa"] == 3.0
    assert front["passed"] is True
    swapped = [dict(r) for r in rows]  # S_w at breakthrough rising with dp, A_wn falling
    for r in swapped:
        if r["end"] == "breakthrough":
            r["S_w_end"], r["A_wn_end_mm2"] = 1.1 - r["S_w_end"], 0.4 - r["A_wn_end_mm2"]
    sw, awn, _ = sweep_report.checks(swapped)
    assert sw["passed"] is False and awn["passed"] is False
    md = sweep_report.markdown(rows, sweep_report.checks(rows))
    assert "- S_w at breakthrough decreases as dp increases: true (dp = 3, 4, 6 kPa: S_w [-] = 0.7, 0.55, 0.4)" in md
    assert "| 4 | breakthrough | 9.95 | 199 | 12.5 | 0.55 | 0.2 | 400 | 1500 |" in md
    assert md.splitlines()[0].startswith("| dp [kPa] | end | t_end [ms] | steps | wall time [s] | S_w end [-] |")
    one = sweep_report.checks([r for r in rows if r["dp_kPa"] in (1.5, 3.0)])
    assert one[0]["passed"] is None and one[2]["passed"] is True


def test_report_writes_figures_json_and_markdown(sweep, tmp_path, capsys):
    """`porescale report sweep` with --quasistatic (relaxed states from its summary) and --final."""
    _, runs = sweep
    qs = write_run(tmp_path / "qs", 0.0, 0.95, 0.7e-7, controller="quasistatic_drainage",
                   extra=lambda k: {"qs_stage": float(k >= 100), "qs_relaxing": 0.0, "qs_S_w": 1.0},
                   summary={"controllers": {"quasistatic_drainage": {"relaxed_states": [
                       {"stage": 1, "time": 0.005, "S_w": 0.97, "p_c": 950.0}]}}})
    prefix = tmp_path / "rep" / "sweep"
    argv = [str(runs[k]) for k in ("dp6000", "dp1500", "dp4000")]
    from porescale.cli import main  # `porescale report sweep`: the options reach the module

    assert main(["report", "sweep", *argv, "--out", str(prefix), "--quasistatic", str(qs),
                 "--final", f"{runs['dp1500']},{runs['dp6000']}"]) == 0
    out = capsys.readouterr().out
    for suffix in (".png", "_final.png", ".json", ".md"):
        path = prefix.parent / (prefix.name + suffix)
        assert path.stat().st_size > 0 and f"wrote: {path}" in out
    info = json.loads((prefix.parent / "sweep.json").read_text())
    assert [r["dp_kPa"] for r in info["runs"]] == [1.5, 4.0, 6.0]  # sorted by dp
    state = info["quasistatic"]["relaxed_states"][0]
    assert state["p_c"] == 950.0 and state["a_wn"] == pytest.approx(300.0 + 100.0 * 0.005 / (199 * 5e-5))
    assert "| dp [kPa] |" in out and (prefix.parent / "sweep.md").read_text() in out


def test_running_median_leaves_out_zeros():
    y = np.array([1.0, 0.0, 3.0, 100.0, 2.0, 0.0, 4.0])
    m = sweep_report.running_median(y, 3)
    assert m.tolist() == [1.0, 2.0, 51.5, 3.0, 51.0, 3.0, 4.0]


def test_folder_without_run_h5_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        sweep_report.main([str(tmp_path), "--out", str(tmp_path / "x")])
    assert exc.value.code == f"error: sweep report: {tmp_path} has no run.h5"
    from porescale.cli import main

    assert main(["report", "sweep", str(tmp_path), "--out", str(tmp_path / "x")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"error: {tmp_path}: no run.h5 (a run folder made by porescale run)"]


def test_missing_out_is_an_argparse_error(sweep, capsys):
    _, runs = sweep
    with pytest.raises(SystemExit) as exc:
        sweep_report.main([str(runs["dp4000"])])
    assert exc.value.code == 2 and "--out" in capsys.readouterr().err


def test_quasistatic_stage_check_sets_p_c_against_the_throats_being_invaded():
    """Three throats (entry pressures 1750, 1500, 1300 Pa).  Stage 1: the 1300 Pa throat is
    invaded (fraction 0 -> 1) and the 1500 Pa one holds a meniscus (0.4), p_c = 1480 Pa: nearest
    is 1500 Pa, error 1.33 % (passed).  Stage 2: the 1500 Pa throat is now invaded (0.4 -> 1) and
    the 1750 Pa one holds a meniscus (0.3), p_c = 1600 Pa: nearest 1500 Pa, error 6.7 % (failed).
    Stage 3 carries no fractions (a run of an older porescale) and is left out."""
    from porescale.analysis.sweep_report import quasistatic_stage_check, stage_markdown

    throats = {"width_m": [80e-6, 100e-6, 130e-6], "entry_pressure_Pa": [1750.0, 1500.0, 1300.0]}
    states = [{"stage": 1, "S_w": 0.95, "p_c": 1480.0, "throat_nonwetting_fraction": [0.0, 0.4, 1.0]},
              {"stage": 2, "S_w": 0.90, "p_c": 1600.0, "throat_nonwetting_fraction": [0.3, 1.0, None]},
              {"stage": 3, "S_w": 0.85, "p_c": 1700.0}]
    rows = quasistatic_stage_check(states, throats)
    assert [r["stage"] for r in rows] == [1, 2]
    a, b = rows
    assert (a["newly_invaded"], a["menisci"]) == (1, 1) and a["nearest_entry_pressure_Pa"] == 1500.0
    assert a["error"] == pytest.approx(20.0 / 1500.0) and a["passed"] is True
    assert a["entry_pressure_range_Pa"] == [1300.0, 1500.0]
    # stage 2: the 100 um throat went 0.4 -> 1.0 (newly invaded), the 80 um one holds a meniscus
    assert (b["newly_invaded"], b["menisci"]) == (1, 1)
    assert b["nearest_entry_pressure_Pa"] == 1500.0 and b["error"] == pytest.approx(100.0 / 1500.0)
    assert b["passed"] is False
    assert quasistatic_stage_check(states, None) == []
    md = stage_markdown(rows)
    assert md.count("\n") == 4 and "| 1 | 0.95 | 1480 |" in md


def test_resolution_pair_measures_the_S_w_difference_and_the_throat_sets(sweep, tmp_path):
    """`porescale report resolution`: two runs of one drainage whose S_w(t) fall linearly to 0.55
    and 0.53 differ by at most 0.02 (at the end; the finer run interpolated onto the coarse times),
    within 0.03, and hold the same throats (fronts 0.48 and 0.488 mm into the synthetic lattice);
    a pair ending at 0.55 and 0.2 differs by 0.35, and the deeper front (0.62 mm) holds one throat
    more, the 124.5 um one whose midpoint is at x = 0.615 mm, invaded in the finer run only."""
    from porescale.analysis import resolution_report
    from porescale.cli import main as cli

    _, runs = sweep
    near = write_run(tmp_path / "near", 4000.0, 0.53, 2e-7, summary=_breakthrough())
    deep = write_run(tmp_path / "deep", 4000.0, 0.2, 2e-7, summary=_breakthrough())
    close = resolution_report.compare_pair(runs["dp4000"], near)
    assert close["max_abs_dS_w"] == pytest.approx(0.02, abs=1e-9) and close["S_w_agrees"] is True
    assert close["t_max_abs_dS_w_ms"] == pytest.approx(199 * 5e-5 * 1e3)
    assert close["end"] == ["breakthrough at t = 9.95 ms"] * 2
    assert close["same_invaded_throats"] is True and close["invaded_throats"][0] > 0
    far = resolution_report.compare_pair(runs["dp4000"], deep)
    assert far["max_abs_dS_w"] == pytest.approx(0.35, abs=1e-9) and far["S_w_agrees"] is False
    assert far["same_invaded_throats"] is False and not far["invaded_coarse_only"]
    assert far["invaded_throats"][1] == far["invaded_throats"][0] + 1
    (extra,) = far["invaded_fine_only"]
    assert extra["width_um"] == pytest.approx(124.5, abs=0.1) and extra["x_mid_mm"] == pytest.approx(0.615, abs=1e-3)
    prefix = tmp_path / "res" / "pair"
    assert cli(["report", "resolution", str(runs["dp4000"]), str(near), str(runs["dp4000"]), str(deep),
                "--out", str(prefix)]) == 0
    for suffix in (".png", ".json", ".md"):
        assert (tmp_path / "res" / f"pair{suffix}").is_file()
    md = (tmp_path / "res" / "pair.md").read_text()
    assert len([line for line in md.splitlines() if line.startswith("| ")]) == 3
    assert "| yes (tol 0.03) |" in md and "| no (tol 0.03) |" in md and "fine: 125 um at (0.615, " in md
    with pytest.raises(SystemExit, match="in pairs"):
        resolution_report.report([runs["dp4000"]], prefix)
