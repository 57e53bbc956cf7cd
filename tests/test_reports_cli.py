"""`porescale report ...` / `porescale snapshots`: the analysis modules as subcommands, their help,
one-line errors; `porescale plugins` parameter lines; `porescale config-schema` with the plugins."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from porescale.reports_cli import REPORTS, SNAPSHOTS, parameter_lines, split_unit

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = [["report", r.name] for r in REPORTS] + [[SNAPSHOTS.name]]
ANALYSIS_MAINS = sorted(p.stem for p in (ROOT / "porescale" / "analysis").glob("*.py")
                        if "def main(" in p.read_text())


@pytest.mark.parametrize("sub", SUBCOMMANDS, ids=" ".join)
def test_every_subcommand_help_shows_the_module_options(sub, capsys):
    from porescale.cli import main

    with pytest.raises(SystemExit) as exc:
        main([*sub, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    report = next(r for r in [*REPORTS, SNAPSHOTS] if r.name == sub[-1])
    assert f"porescale.analysis.{report.module}" in out
    if report.run_arg is not None:
        assert "OUT" in out


def test_every_analysis_module_with_a_main_has_a_subcommand():
    assert sorted(r.module for r in [*REPORTS, SNAPSHOTS]) == ANALYSIS_MAINS


@pytest.mark.parametrize("module", ANALYSIS_MAINS)
def test_python_m_help_exits_0(module):
    r = subprocess.run([sys.executable, "-m", f"porescale.analysis.{module}", "--help"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-1500:]
    assert "usage:" in r.stdout


@pytest.mark.parametrize("sub", [s for s in SUBCOMMANDS if s[-1] != "contact-line-bias"], ids=" ".join)
def test_out_without_a_run_is_one_line_exit_2(sub, tmp_path, capsys):
    from porescale.cli import main

    assert main([*sub, str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {tmp_path}: no run.h5 (a run folder made by porescale run)"]


def test_report_drainage_on_a_tiny_run(tmp_path, cli):
    out = tmp_path / "run"
    r = cli(["run", str(ROOT / "configs" / "kunz2015" / "mini_drainage.yaml"), "--out", str(out),
             "--set", "resolution.dx=25e-6", "--set", "time.max_steps=4", "--set", "output.every=2", "-q"])
    assert r.returncode == 0, r.stderr[-2000:]
    rep = cli(["report", "drainage", str(out)])
    assert rep.returncode == 0, rep.stderr[-2000:]
    for suffix in ("csv", "json", "png"):
        assert (out / f"drainage_report.{suffix}").is_file()
    assert json.loads((out / "drainage_report.json").read_text())["steps"] == 4
    snap = cli(["snapshots", str(out), str(tmp_path / "phases.png")])
    assert snap.returncode == 0 and (tmp_path / "phases.png").is_file(), snap.stderr[-2000:]
    wrong = cli(["report", "poiseuille", str(out)])  # a run of another scene: one line, exit 2
    assert wrong.returncode == 2 and len(wrong.stderr.strip().splitlines()) == 1, wrong.stderr
    assert "not a poiseuille run" in wrong.stderr


def test_plugins_lists_literal_choices_defaults_units(capsys):
    from porescale.cli import main

    assert main(["plugins", "--kind", "surface_tension"]) == 0
    out = capsys.readouterr().out
    line = next(x.strip() for x in out.splitlines() if x.strip().startswith("curvature:"))
    assert line.startswith("curvature: one of reproducing | morris | kunz = morris  - ")
    assert "Literal" not in out
    assert main(["plugins", "--kind", "scene"]) == 0
    out = capsys.readouterr().out
    assert any(x.strip().startswith("height: float > 0.0 = 0.0093 [m]  - height H") for x in out.splitlines())


def test_parameter_units_from_the_description():
    assert split_unit("side of the periodic box L [m]") == ("side of the periodic box L", "m")
    assert split_unit("gravity [m/s^2], acting in -y") == ("gravity [m/s^2], acting in -y", "m/s^2")
    assert split_unit("Reynolds number U L / nu") == ("Reynolds number U L / nu", "")
    from pydantic import BaseModel, Field

    class P(BaseModel):
        n: int = Field(3, ge=1, description="a count")
        mode: str | None = Field(None, description="a mode")

    assert parameter_lines(P) == ["n: int >= 1 = 3  - a count", "mode: str or null = null  - a mode"]


def test_config_schema_has_every_plugin_parameter(cli):
    from porescale.config import config_schema
    from porescale.registry import get_registry

    schema = config_schema()
    params = schema["$defs"]["ModelsConfig"]["properties"]["params"]["properties"]
    reg = get_registry()
    for kind in reg.kinds():
        if kind == "scene":
            continue
        for e in reg.entries(kind):
            assert set(params[e.name]["properties"]) == set(e.cls.Params.model_fields), e.name
    assert params["csf"]["properties"]["curvature"]["enum"] == ["reproducing", "morris", "kunz"]
    scene_rules = schema["$defs"]["SceneConfig"]["allOf"]
    assert {r["if"]["properties"]["name"]["const"] for r in scene_rules} == {e.name for e in reg.entries("scene")}
    res = cli(["config-schema"])
    assert res.returncode == 0 and "pyamg_bicgstab" in json.loads(res.stdout)["$defs"]["ModelsConfig"]["properties"][
        "params"]["properties"]


def test_report_throats_of_a_config_needs_no_run(capsys):
    """``porescale report throats --config X`` (no OUT): the Eq. 29-30 table of a pillar config
    before any run; the demo's seven throats, five of them passable at its dp."""
    from porescale.cli import main

    assert main(["report", "throats", "--config", str(ROOT / "configs" / "demo" / "drainage.yaml")]) == 0
    assert "passable at dp: 5 of 7 throats" in capsys.readouterr().out
