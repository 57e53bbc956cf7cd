"""The drainage report (porescale.analysis.drainage_report) on a few steps of the quasistatic config."""

import json
from pathlib import Path

import pytest

from porescale.analysis.drainage_report import COLUMNS, read_csv, report
from porescale.config import load_config
from porescale.engine import Simulation

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs" / "kunz2015" / "quasistatic_drainage.yaml"


def test_report_of_a_short_quasistatic_run(tmp_path):
    """Three steps at 40 across (the coarsest the scene accepts for its 60 um throats): the report
    must read the run, start at S_w = 1 (the porous part is filled with FC-43 by construction),
    carry the controller's inlet pressure in dp, and stretch the time by exactly 1 + a under Eq. 37
    (a uniform stretch, whatever the history)."""
    out = tmp_path / "run"
    sim = Simulation(load_config(CFG, ["scene.params.particles_across=40", "time.max_steps=3"]), out_dir=out)
    s = sim.run()
    assert s["status"] == "max_steps"
    info = report(out, tmp_path / "rep" / "qs")
    assert info["S_w_start"] == 1.0
    assert info["resistances"]["time_RSP_end_s"] == pytest.approx(2.75 * info["time_s"], rel=1e-12)
    assert info["resistances"]["time_RSP_RCL_end_s"] is None  # no displacement yet: Eq. 38 undefined
    assert info["relaxed_states"] == []
    data = read_csv(tmp_path / "rep" / "qs.csv")  # the header names the units: "time [s]", "dp [Pa]"
    assert list(data)[:len(COLUMNS)] == list(COLUMNS)
    assert data["dp"][-1] == pytest.approx(s["final_diagnostics"]["pi_dp"], rel=1e-12)
    assert (tmp_path / "rep" / "qs.png").stat().st_size > 0
    assert json.loads((tmp_path / "rep" / "qs.json").read_text())["steps"] == 3
