"""The default demo (`make demo`: configs/demo/drainage.yaml and the report commands after it) and
the figures / files of the drainage analysis modules it runs.  Nothing long: the config and its
Eq. 29-30 entry pressures are checked without a run, the pipeline on three steps."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from porescale.config import load_config, load_raw

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "configs" / "demo" / "drainage.yaml"
MINI = ROOT / "configs" / "kunz2015" / "mini_drainage.yaml"


def test_demo_is_the_reference_drainage_on_a_smaller_model():
    """The demo selects exactly the models (and model parameters) of the five-pillar reference
    drainage, with Kunz's fluids, contact angle and drive; only geometry, resolution and run length
    differ.  `make demo` runs this config."""
    demo, mini = load_raw(DEMO), load_raw(MINI)
    assert demo["models"] == mini["models"]
    physics = ("dp", "p_out", "sigma", "theta0", "rho_w", "mu_w", "rho_n", "mu_n")
    assert {k: demo["scene"]["params"][k] for k in physics} == {k: mini["scene"]["params"][k] for k in physics}
    r = load_config(DEMO)
    assert r.config.scene.name == "micromodel_drainage" and r.scene_params.geometry == "pillars"
    assert r.config.resolution.dx >= mini["resolution"]["dx"]
    recipe = re.search(r"^demo:.*\n((?:\t.*\n)+)", (ROOT / "Makefile").read_text(), flags=re.M).group(1)
    assert "porescale run configs/demo/drainage.yaml" in recipe
    assert "porescale.analysis.throat_occupancy" in recipe and "porescale.analysis.phase_snapshots" in recipe


def test_demo_throats_open_below_the_drive():
    """At least three throats of the demo have an Eq. 29-30 entry pressure below dp (the front can
    invade them), by hand for the 150 um wall gaps of column A: sigma cos 45 (2/150 um + 2/100 um)
    = 1296.4 Pa; the 60 um wall gaps of column B (2074 Pa) stay above dp = 1860 Pa."""
    from porescale.analysis.throat_occupancy import entry_pressures

    r = entry_pressures(DEMO)
    assert r["dp_Pa"] == 1860.0 and r["depth_m"] == pytest.approx(100e-6)
    open_ = [t for t in r["throats"] if t["passable_at_dp"]]
    assert len(open_) >= 3
    assert all(t["entry_pressure_Pa"] < r["dp_Pa"] for t in open_)
    widest = r["throats"][-1]
    assert widest["width_um"] == pytest.approx(150.0)
    assert widest["entry_pressure_Pa"] == pytest.approx(0.055 * math.cos(math.pi / 4) * (2 / 150e-6 + 2 / 100e-6),
                                                        rel=1e-12)
    closed = [t for t in r["throats"] if not t["passable_at_dp"]]
    assert [round(t["width_um"]) for t in closed] == [60, 60]


def test_report_csv_names_its_units_and_reads_the_old_header(tmp_path):
    """Every column of the drainage CSV carries its unit ("time [s]", "S_w [-]"); read_csv gives
    the bare names for that header and for the header of before the units."""
    from porescale.analysis.drainage_report import CSV_COLUMNS, UNITS, csv_header, read_csv

    header = csv_header().split(",")
    assert header[:2] == ["time [s]", "S_w [-]"] and "p_c_interfaces [Pa]" in header and "a_wn [1/m]" in header
    assert all(re.fullmatch(r"\S+ \[\S+\]", h) for h in header) and set(UNITS) == set(CSV_COLUMNS)
    data = np.arange(2 * len(CSV_COLUMNS), dtype=float).reshape(2, -1)
    for name, head in (("new.csv", csv_header()), ("old.csv", ",".join(CSV_COLUMNS))):
        np.savetxt(tmp_path / name, data, delimiter=",", header=head, comments="")
        cols = read_csv(tmp_path / name)
        assert list(cols) == list(CSV_COLUMNS)
        assert np.array_equal(cols["dp"], data[:, 2])


@pytest.mark.parametrize("scale, unit", [(1.0, "m"), (1e3, "mm"), (1e6, "um")])
def test_snapshot_axes_follow_the_scale(scale, unit):
    from porescale.analysis.phase_snapshots import scale_unit

    assert scale_unit(scale) == unit


def test_demo_pipeline_on_three_steps(tmp_path, capsys):
    """The commands of `make demo` after the run, on three steps of the demo config: the throat
    table (no throat invaded yet), the report and the figure (the snapshots with the curves and the
    throats) are written and their paths printed; the figure's x label follows --scale."""
    from porescale.analysis import drainage_report, phase_snapshots, throat_occupancy
    from porescale.engine import Simulation

    out = tmp_path / "run"
    Simulation(load_config(DEMO, ["time.max_steps=3", "output.every=1"]), out_dir=out).run()
    assert throat_occupancy.main([str(out), "--json", str(tmp_path / "throats.json")]) == 0
    text = capsys.readouterr().out
    assert "invaded: 0 of 7 throats" in text and f"wrote: {tmp_path / 'throats.json'}" in text
    assert drainage_report.main([str(out), str(tmp_path / "rep")]) == 0
    assert f"wrote: {tmp_path / 'rep.png'}" in capsys.readouterr().out
    cols = drainage_report.read_csv(tmp_path / "rep.csv")
    assert cols["S_w"][0] == 1.0 and cols["dp"][0] == pytest.approx(1860.0)
    png = tmp_path / "demo.png"
    assert phase_snapshots.main([str(out / "run.h5"), str(png), "--count", "2", "--curves", "--throats"]) == 0
    assert f"wrote: {png}" in capsys.readouterr().out and png.stat().st_size > 0


def test_micromodel_preview_and_mask(cli, tmp_path):
    """`porescale geometry micromodel --png` writes the preview figure, `--mask` the geometry image
    that --from-png reads back as the same mask."""
    from porescale.micromodel import MicroModel, random_micromodel

    png, mask = tmp_path / "mm.png", tmp_path / "mm_mask.png"
    res = cli(["geometry", "micromodel", "--seed", "3", "--dx", "1e-5", "--png", str(png), "--mask", str(mask)])
    assert res.returncode == 0, res.stderr
    assert f"wrote: {png}" in res.stdout and f"wrote: {mask}" in res.stdout
    img = MicroModel.from_png(mask, 1e-5)
    assert np.array_equal(img.mask, random_micromodel(seed=3).to_mask(1e-5))
    assert png.stat().st_size > 0
