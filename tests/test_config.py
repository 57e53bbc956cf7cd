"""Configuration: validation with field paths, --set overrides, plugin Params, CLI exit codes."""

import json

import pytest

from porescale.config import apply_overrides, load_config, load_raw
from porescale.errors import ConfigError


def test_demo_config_validates(demo_config):
    r = load_config(demo_config)
    assert r.config.models.kernel == "wendland_c2"
    assert r.scene_params.radius == pytest.approx(1e-4)


def test_set_overrides_nested_fields(demo_config):
    r = load_config(demo_config, ["models.kernel=cubic_spline", "resolution.dx=2e-6",
                                  "scene.params.omega=5", "models.params.bonet_lok.min_singular=0.2"])
    assert r.config.models.kernel == "cubic_spline"
    assert r.config.resolution.dx == pytest.approx(2e-6)
    assert r.scene_params.omega == 5.0
    assert r.model_params["bonet_lok"].min_singular == 0.2


def test_null_removes_a_plugins_parameters(demo_config):
    """Switching a plugin with --set leaves the old plugin's parameters behind: they are refused
    (with the remedy in the message) until ``models.params.NAME=null`` removes them."""
    with pytest.raises(ConfigError, match="models.params.bonet_lok=null"):
        load_config(demo_config, ["models.params.bonet_lok.min_singular=0.2", "models.correction=none"])
    r = load_config(demo_config, ["models.params.bonet_lok.min_singular=0.2", "models.correction=none",
                                  "models.params.bonet_lok=null"])
    assert "bonet_lok" not in r.config.models.params


@pytest.mark.parametrize("override, expected", [
    ("resolution.dx=-1", "resolution.dx: Input should be greater than 0"),
    ("scene.params.radius=0", "scene.params.radius: Input should be greater than 0"),
    ("scene.params.radiuss=1", "scene.params.radiuss: unknown field"),
    ("models.kernel=wendlnd_c2", "models.kernel: unknown kernel 'wendlnd_c2'"),
    ("models.params.bonet_lok.min_singular=2", "models.params.bonet_lok.min_singular: Input should be less than 1"),
    ("time.t_end=abc", "time.t_end: Input should be a valid number"),
    ("models.params.cubic_spline.x=1", "models.params.cubic_spline: parameters given for a plugin that is not selected"),
])
def test_invalid_values_name_the_field(demo_config, override, expected):
    with pytest.raises(ConfigError) as exc:
        load_config(demo_config, [override])
    assert any(line.startswith(expected) for line in exc.value.lines), exc.value.lines


def test_unknown_kernel_suggests(demo_config):
    with pytest.raises(ConfigError) as exc:
        load_config(demo_config, ["models.kernel=wendlnd_c2"])
    assert "did you mean 'wendland_c2'" in exc.value.lines[0]


def test_all_errors_reported_at_once(demo_config):
    with pytest.raises(ConfigError) as exc:
        load_config(demo_config, ["resolution.dx=-1", "output.every=0"])
    assert len(exc.value.lines) == 2


def test_override_into_scalar_is_an_error():
    with pytest.raises(ConfigError):
        apply_overrides({"time": {"t_end": 1.0}}, ["time.t_end.x=2"])


def test_bad_config_cli_exits_2_with_field_path(cli, demo_config):
    res = cli(["run", str(demo_config), "--set", "resolution.dx=-1", "--set", "models.kernel=nope"])
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert any(l.startswith("error: resolution.dx:") for l in lines)
    assert any(l.startswith("error: models.kernel: unknown kernel 'nope'") for l in lines)


def test_missing_file_and_bad_yaml(cli, tmp_path):
    res = cli(["run", str(tmp_path / "nope.yaml")])
    assert res.returncode == 2 and "no such config file" in res.stderr and "Traceback" not in res.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("scene: [unclosed\n")
    res = cli(["run", str(bad)])
    assert res.returncode == 2 and "not valid YAML" in res.stderr and "Traceback" not in res.stderr


def test_config_schema(cli):
    res = cli(["config-schema"])
    assert res.returncode == 0
    schema = json.loads(res.stdout)
    assert {"scene", "resolution", "models", "time", "output"} <= set(schema["properties"])


def test_yaml_scientific_notation_without_dot(tmp_path, demo_config):
    """YAML 1.1 reads 1e-5 as a string; the config still takes it as a number."""
    raw = load_raw(demo_config)
    raw["resolution"]["dx"] = "5e-6"
    r = load_config(raw=raw)
    assert r.config.resolution.dx == 5e-6


def test_non_finite_numbers_are_refused_with_their_path(demo_config):
    """pydantic's floats take NaN and infinity; a config takes neither, anywhere (nested lists,
    plugin parameters, numbers under a bound), each line naming the field."""
    import math

    import numpy as np
    from pydantic import BaseModel

    from porescale.config import non_finite_lines

    class Inner(BaseModel):
        v: list[tuple[float, float]] = []

    class Outer(BaseModel):
        a: float = 1.0
        inner: Inner = Inner()
        d: dict[str, float] = {}
        arr: object = None

    o = Outer(a=math.inf, inner=Inner(v=[(1.0, 2.0), (math.nan, 3.0)]), d={"k": -math.inf},
              arr=np.array([[1.0, 2.0], [np.nan, 0.0]]))
    assert non_finite_lines(o, "x") == ["x.a: not a finite number (inf)", "x.inner.v[1][0]: not a finite number (nan)",
                                        "x.d.k: not a finite number (-inf)", "x.arr[1][0]: not a finite number (nan)"]
    with pytest.raises(ConfigError) as exc:
        load_config(demo_config, ["scene.params.omega=.nan", "scene.params.radius=.inf", "time.t_end=.inf"])
    assert exc.value.lines == ["time.t_end: not a finite number (inf)", "scene.params.radius: not a finite number (inf)",
                               "scene.params.omega: not a finite number (nan)"]


def test_h_over_dx_floor_follows_the_kernel_support(demo_config):
    load_config(demo_config, ["resolution.h_over_dx=1.0"])
    load_config(demo_config, ["resolution.h_over_dx=0.7", "models.kernel=quintic_spline"])  # support 3h
    with pytest.raises(ConfigError, match=r"^resolution.h_over_dx: 0.9 is below 1, the least for kernel 'wendland_c2'"):
        load_config(demo_config, ["resolution.h_over_dx=0.9"])
