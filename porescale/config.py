"""Run configuration: pydantic models, YAML loading, ``--set`` overrides, plugin-aware validation.

A run config has five sections::

    scene:      {name: rotating_disk, params: {radius: 1.0e-4, omega: 10.0}}
    resolution: {dx: 5.0e-6, h_over_dx: 2.1}
    models:     {kernel: wendland_c2, correction: bonet_lok, scheme: prescribed_motion,
                 params: {bonet_lok: {min_singular: 0.1}}}
    time:       {t_end: 0.1, dt: 1.0e-3}
    output:     {dir: out/rotating_disk, every: 10}

Validation happens in two passes.  The structure is checked by the models below; then every
selected plugin name is looked up in the registry and its own ``Params`` model validates
``models.params.<name>`` (and the scene's ``Params`` validates ``scene.params``).  Every error is
reported as one line ``field.path: message``.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from porescale.errors import ConfigError, UnknownPluginError


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SceneConfig(_Strict):
    name: str = Field(description="scene plugin name (see `porescale plugins`)")
    params: dict[str, Any] = Field(default_factory=dict, description="the scene's own parameters")


class ResolutionConfig(_Strict):
    dx: float | None = Field(None, gt=0.0, description="initial particle spacing [m]; None: the scene's default")
    h_over_dx: float = Field(2.1, gt=0.5, le=6.0, description="smoothing length over spacing (Kunz: h = 2.1 dx)")


class ModelsConfig(_Strict):
    kernel: str = "wendland_c2"
    correction: str = "bonet_lok"
    scheme: str = "prescribed_motion"
    pressure_solver: str | None = None
    surface_tension: str | None = None
    contact_line: str | None = None
    shifting: str | None = None
    boundaries: list[str] = Field(default_factory=list)
    dimension_reduction: list[str] = Field(default_factory=list)
    diagnostics: list[str] = Field(default_factory=list, description="extra diagnostics beyond the scene's own")
    controllers: list[str] = Field(default_factory=list, description="controllers that change boundary data "
                                                                   "between steps or stop the run")
    params: dict[str, dict[str, Any]] = Field(default_factory=dict, description="plugin name -> its parameters")


#: config field -> plugin kind (list-valued fields select several)
MODEL_FIELDS: dict[str, str] = {
    "kernel": "kernel",
    "correction": "correction",
    "scheme": "scheme",
    "pressure_solver": "pressure_solver",
    "surface_tension": "surface_tension",
    "contact_line": "contact_line",
    "shifting": "shifting",
    "boundaries": "boundary",
    "dimension_reduction": "dimension_reduction",
    "diagnostics": "diagnostic",
    "controllers": "controller",
}


class TimeConfig(_Strict):
    t_end: float = Field(gt=0.0, description="simulated end time [s]")
    dt: float | None = Field(None, gt=0.0, description="fixed time step [s]; None: from the stability limits")
    cfl: float = Field(0.25, gt=0.0, le=1.0, description="CFL number of the advective limit dt <= cfl h / |v|max "
                                                       "(the other limits carry their own coefficients)")
    max_steps: int | None = Field(None, ge=1, description="stop after this many steps")
    min_dt_ratio: float = Field(1e-3, gt=0.0, lt=1.0,
                                description="stop (CFL breach) when dt falls below this fraction of the first dt")


class OutputConfig(_Strict):
    dir: str | None = Field(None, description="output folder; default out/<scene name>")
    every: int = Field(10, ge=1, description="write a snapshot every this many steps (and at the end)")
    times: list[float] = Field(default_factory=list, description="also write a snapshot at the first step at or "
                                                                 "after each of these simulated times [s]")
    diagnostics_buffer: int = Field(50, ge=1, description="diagnostics rows kept in memory before a block is written "
                                                          "(flushed with every snapshot and at the end)")
    progress: Literal["auto", "on", "off"] = "auto"


class RunConfig(_Strict):
    scene: SceneConfig
    resolution: ResolutionConfig = Field(default_factory=ResolutionConfig)
    models: ModelsConfig = Field(default_factory=ModelsConfig)
    time: TimeConfig
    output: OutputConfig = Field(default_factory=OutputConfig)

    def selected_models(self) -> list[tuple[str, str, str]]:
        """(config field, kind, name) for every selected plugin."""
        out = []
        for fld, kind in MODEL_FIELDS.items():
            value = getattr(self.models, fld)
            if value is None:
                continue
            for i, name in enumerate(value if isinstance(value, list) else [value]):
                path = f"models.{fld}" + (f"[{i}]" if isinstance(value, list) else "")
                out.append((path, kind, name))
        return out


# ---------------------------------------------------------------------------------------------
def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def error_lines(exc: ValidationError, prefix: str = "") -> list[str]:
    lines = []
    for err in exc.errors():
        path = _loc(err["loc"])
        if prefix:
            path = prefix + ("." + path if path else "")
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown field"
        lines.append(f"{path or '<root>'}: {msg}")
    return lines


def parse_override(text: str) -> tuple[list[str], Any]:
    if "=" not in text:
        raise ConfigError([f"--set {text}: expected PATH=VALUE, e.g. models.kernel=cubic_spline"])
    path, raw = text.split("=", 1)
    keys = [k for k in path.strip().split(".") if k]
    if not keys:
        raise ConfigError([f"--set {text}: empty field path"])
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        value = raw
    return keys, value


def apply_overrides(raw: dict, overrides: list[str]) -> dict:
    """Set dotted paths in a raw config dict (values parsed as YAML scalars / lists)."""
    raw = copy.deepcopy(raw)
    for text in overrides:
        keys, value = parse_override(text)
        node = raw
        for depth, key in enumerate(keys[:-1]):
            nxt = node.get(key)
            if nxt is None:
                nxt = node[key] = {}
            if not isinstance(nxt, dict):
                raise ConfigError([f"{'.'.join(keys[:depth + 1])}: is not a section, cannot set {'.'.join(keys)}"])
            node = nxt
        node[keys[-1]] = value
    return raw


def load_raw(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ConfigError([f"{path}: no such config file"])
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError([f"{path}:{where} not valid YAML ({getattr(exc, 'problem', exc)})"]) from None
    if not isinstance(data, dict):
        raise ConfigError([f"{path}: a config must be a mapping with sections scene, resolution, models, time, output"])
    return data


class ResolvedConfig:
    """A validated config with its plugins looked up and their parameters validated."""

    def __init__(self, config: RunConfig, scene_params: BaseModel, model_params: dict[str, BaseModel]):
        self.config = config
        self.scene_params = scene_params
        self.model_params = model_params

    def to_dict(self) -> dict:
        d = self.config.model_dump(mode="json")
        d["scene"]["params"] = self.scene_params.model_dump(mode="json")
        d["models"]["params"] = {k: v.model_dump(mode="json") for k, v in self.model_params.items()}
        return d


def _lenient_name_check(raw: dict, registry) -> list[str]:
    """Unknown plugin names in a config whose structure is invalid, so all errors show at once."""
    lines = []
    models = raw.get("models") if isinstance(raw, dict) else None
    if isinstance(models, dict):
        for fld, kind in MODEL_FIELDS.items():
            value = models.get(fld)
            values = value if isinstance(value, list) else [value]
            for i, name in enumerate(values):
                if isinstance(name, str):
                    try:
                        registry.get(kind, name)
                    except UnknownPluginError as exc:
                        path = f"models.{fld}" + (f"[{i}]" if isinstance(value, list) else "")
                        lines.append(f"{path}: {exc}")
    scene = raw.get("scene") if isinstance(raw, dict) else None
    if isinstance(scene, dict) and isinstance(scene.get("name"), str):
        try:
            registry.get("scene", scene["name"])
        except UnknownPluginError as exc:
            lines.append(f"scene.name: {exc}")
    return lines


def validate_config(raw: dict, registry=None) -> ResolvedConfig:
    """Validate a raw dict: structure first, then plugin names and each plugin's ``Params``."""
    if registry is None:
        from porescale.registry import get_registry

        registry = get_registry()
    params = raw.get("models", {}).get("params") if isinstance(raw.get("models"), dict) else None
    if isinstance(params, dict):  # `--set models.params.NAME=null` removes a plugin's parameters
        for key in [k for k, v in params.items() if v is None]:
            del params[key]
    try:
        cfg = RunConfig.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(error_lines(exc) + _lenient_name_check(raw, registry)) from None

    lines: list[str] = []
    model_params: dict[str, BaseModel] = {}
    selected_names = set()
    scene_params = None
    try:
        scene_cls = registry.get("scene", cfg.scene.name)
        try:
            scene_params = scene_cls.Params.model_validate(cfg.scene.params)
        except ValidationError as exc:
            lines += error_lines(exc, "scene.params")
    except UnknownPluginError as exc:
        lines.append(f"scene.name: {exc}")

    for path, kind, name in cfg.selected_models():
        try:
            cls = registry.get(kind, name)
        except UnknownPluginError as exc:
            lines.append(f"{path}: {exc}")
            continue
        selected_names.add(name)
        try:
            model_params[name] = cls.Params.model_validate(cfg.models.params.get(name, {}))
        except ValidationError as exc:
            lines += error_lines(exc, f"models.params.{name}")
    for name in cfg.models.params:
        if name not in selected_names and not any(line.startswith(f"models.") and f"'{name}'" in line for line in lines):
            lines.append(f"models.params.{name}: parameters given for a plugin that is not selected "
                         f"(remove them with --set models.params.{name}=null)")
    if lines:
        raise ConfigError(lines)
    return ResolvedConfig(cfg, scene_params, model_params)


def load_config(path: str | Path | None = None, overrides: list[str] | None = None, raw: dict | None = None,
                registry=None) -> ResolvedConfig:
    """Load a YAML config (or a raw dict), apply ``--set`` overrides, validate everything."""
    if raw is None:
        if path is None:
            raise ConfigError(["no config given"])
        raw = load_raw(path)
    raw = apply_overrides(raw, overrides or [])
    return validate_config(raw, registry)


def config_schema() -> dict:
    """JSON schema of the run config (plugin parameters are documented by `porescale plugins`)."""
    return RunConfig.model_json_schema()
