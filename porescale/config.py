"""Run configuration: pydantic models, YAML loading, ``--set`` overrides, plugin-aware validation.

A run config has five sections (and an optional sixth, ``checks``: the bounds that stop a run)::

    scene:      {name: rotating_disk, params: {radius: 1.0e-4, omega: 10.0}}
    resolution: {dx: 5.0e-6, h_over_dx: 2.1}
    models:     {kernel: wendland_c2, correction: bonet_lok, scheme: prescribed_motion,
                 params: {bonet_lok: {min_singular: 0.1}}}
    time:       {t_end: 0.1, dt: 1.0e-3}
    output:     {dir: out/rotating_disk, every: 10}
    checks:     {density_error_max: 0.5, volume_drift_max: 0.1}

Validation happens in two passes.  The structure is checked by the models below; then every
selected plugin name is looked up in the registry and its own ``Params`` model validates
``models.params.<name>`` (and the scene's ``Params`` validates ``scene.params``).  Every error is
reported as one line ``field.path: message``.
"""

from __future__ import annotations

import copy
import math
import numbers
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from porescale.yamlfile import read_yaml
from porescale.errors import ConfigError, UnknownPluginError


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SceneConfig(_Strict):
    name: str = Field(description="scene plugin name (see `porescale plugins`)")
    params: dict[str, Any] = Field(default_factory=dict, description="the scene's own parameters")


class ResolutionConfig(_Strict):
    dx: float | None = Field(None, gt=0.0, description="initial particle spacing [m]; None: the scene's default")
    h_over_dx: float = Field(2.1, gt=0.5, le=6.0, description="smoothing length over spacing (Kunz: h = 2.1 dx); "
                             "at least 2 / (the kernel's support factor): 1.0 for the support-2h kernels "
                             "(checked before the run, porescale.preflight)")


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
    capillary_factor: float = Field(0.25, gt=0.0, le=1.0,
                                    description="coefficient C of the capillary limit dt <= C sqrt(rho_min h^3 / "
                                                "(2 pi sigma)) (docs/performance.md: stable fractions)")
    max_steps: int | None = Field(None, ge=1, description="stop after this many steps")
    min_dt_ratio: float = Field(1e-3, gt=0.0, lt=1.0,
                                description="stop (CFL breach) when dt falls below this fraction of the first dt")
    allow_unstable_dt: bool = Field(False, description="run with a fixed time.dt above a stability limit at t = 0 "
                                                       "(a warning in the log and the summary instead of an error)")


class ChecksConfig(_Strict):
    density_error_max: float = Field(0.5, gt=0.0, description="stop when a density-invariant scheme's largest "
                                                              "relative number-density error exceeds this")
    volume_drift_max: float = Field(0.1, gt=0.0, description="stop when the real fluid volume between open "
                                                             "planes drifts from its initial value by more than "
                                                             "this fraction (plus one inflow row per plane)")


class OutputConfig(_Strict):
    dir: str | None = Field(None, description="output folder; default out/<scene name>")
    every: int = Field(10, ge=1, description="write a snapshot every this many steps (and at the end)")
    times: list[Annotated[float, Field(ge=0.0)]] = Field(
        default_factory=list, description="also write a snapshot at the first step at or after each of these "
                                          "simulated times [s] (>= 0)")
    diagnostics_buffer: int = Field(50, ge=1, description="diagnostics rows kept in memory before a block is written "
                                                          "(flushed with every snapshot and at the end)")
    progress: Literal["auto", "on", "off"] = Field("auto", description="progress line on a terminal: auto (when "
                                                                       "stderr is a terminal), on or off")
    checkpoint_interval: float = Field(600.0, gt=0.0, description="write a restart checkpoint every this many "
                                                                  "wall-clock seconds (and when the run stops)")
    checkpoint_every: int | None = Field(None, ge=1, description="also write a checkpoint every this many steps")
    fields: list[str] = Field(
        default_factory=lambda: ["position", "velocity", "pressure", "phase", "ident", "pressure_reduced",
                                 "ghost_of", "scene_fields"],
        description="per-particle fields of the snapshots (position, velocity, pressure [physical], phase and "
                    "ident are always written): pressure_reduced, ghost_of, density, volume, viscosity, colour, "
                    "colour_normal, wall_normal, curvature, contact_line, scene_fields (all of the scene's, or "
                    "each by name), default (this default list); checked when the run starts "
                    "(porescale.io.fields)")

    @field_validator("progress", mode="before")
    @classmethod
    def _yaml_boolean(cls, v):
        """YAML reads an unquoted off / on (no / yes, false / true) as a boolean."""
        return ("on" if v else "off") if isinstance(v, bool) else v

    @field_validator("fields")
    @classmethod
    def _field_names(cls, v):
        names = [str(n).strip() for n in v]
        if any(not n for n in names):
            raise ValueError("field names must not be empty")
        return names


class RunConfig(_Strict):
    scene: SceneConfig
    resolution: ResolutionConfig = Field(default_factory=ResolutionConfig)
    models: ModelsConfig = Field(default_factory=ModelsConfig)
    time: TimeConfig
    output: OutputConfig = Field(default_factory=OutputConfig)
    checks: ChecksConfig = Field(default_factory=ChecksConfig)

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


#: pydantic error types of a number's bounds: for a NaN or infinite input the cause is named instead
_BOUND_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal", "multiple_of", "finite_number"}


def _non_finite(value: Any) -> float | None:
    """``value`` as a float when it is a NaN or an infinity (a number or its text), else None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        try:
            value = float(value.strip())
        except ValueError:
            return None
    if not isinstance(value, numbers.Real):
        return None
    f = float(value)
    return None if math.isfinite(f) else f


def _not_finite_message(value: float) -> str:
    return f"not a finite number ({value!r})"


def error_lines(exc: ValidationError, prefix: str = "") -> list[str]:
    lines = []
    for err in exc.errors():
        path = _loc(err["loc"])
        if prefix:
            path = prefix + ("." + path if path else "")
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown field"
        elif err["type"] in _BOUND_ERRORS and (bad := _non_finite(err.get("input"))) is not None:
            msg = _not_finite_message(bad)
        line = f"{path or '<root>'}: {msg}"
        if line not in lines:
            lines.append(line)
    return lines


def non_finite_lines(value: Any, path: str = "", skip: tuple[str, ...] = ()) -> list[str]:
    """One ``path: not a finite number (nan)`` line for every NaN or infinity in a validated value:
    pydantic models (every field, nested models, dicts and lists included), mappings, sequences,
    numpy arrays.  Paths in ``skip`` (validated elsewhere) are left out."""
    import numpy as np

    if path in skip:
        return []
    if isinstance(value, BaseModel):
        out = []
        items = [(name, getattr(value, name)) for name in type(value).model_fields]
        items += list((value.model_extra or {}).items())
        for name, v in items:
            out += non_finite_lines(v, f"{path}.{name}" if path else str(name), skip)
        return out
    if isinstance(value, dict):
        out = []
        for k, v in value.items():
            out += non_finite_lines(v, f"{path}.{k}" if path else str(k), skip)
        return out
    if isinstance(value, (list, tuple)):
        out = []
        for i, v in enumerate(value):
            out += non_finite_lines(v, f"{path}[{i}]", skip)
        return out
    if isinstance(value, np.ndarray) and value.dtype.kind in "fc":
        bad = np.argwhere(~np.isfinite(value))
        if bad.size:
            idx = "".join(f"[{int(i)}]" for i in bad[0])
            return [f"{path}{idx}: {_not_finite_message(float(value[tuple(bad[0])].real))}"]
        return []
    if isinstance(value, float) and not math.isfinite(value):
        return [f"{path or '<root>'}: {_not_finite_message(value)}"]
    return []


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


# ---- where config files are ----------------------------------------------------------------
#: the folder above the package: the repository root in a checkout (or an editable install),
#: site-packages in an installed one
PACKAGE_PARENT = Path(__file__).resolve().parents[1]
#: the example configs inside an installed package (setup.py maps the repository's configs/ here)
SHIPPED_EXAMPLES = Path(__file__).resolve().parent / "example_configs"


def repository_root() -> Path | None:
    """The repository this porescale runs from (``pyproject.toml`` and ``configs/`` next to the
    package: a checkout or an editable install), or None for an installed package."""
    root = PACKAGE_PARENT
    return root if (root / "pyproject.toml").is_file() and (root / "configs").is_dir() else None


def examples_dir() -> Path:
    """The example configs: ``configs/`` of the repository, else the copy shipped in the package."""
    root = repository_root()
    return root / "configs" if root is not None else SHIPPED_EXAMPLES


def example_name(path: str | Path) -> str | None:
    """The name of a shipped example (``kunz2015/poiseuille.yaml``) that a relative path names,
    with or without the leading ``configs/`` (None if it names none)."""
    path = Path(path)
    if path.is_absolute() or not path.parts or ".." in path.parts:
        return None
    parts = path.parts[1:] if path.parts[0] == "configs" and len(path.parts) > 1 else path.parts
    name = Path(*parts)
    return name.as_posix() if (examples_dir() / name).is_file() else None


def display_path(path: str | Path) -> str:
    """A config file as a user types it: ``configs/NAME`` for an example (the repository's or the
    shipped copy, which ``porescale run configs/NAME`` finds anywhere), else the path itself."""
    path = Path(path)
    for base in (examples_dir(), SHIPPED_EXAMPLES):
        try:
            return "configs/" + path.resolve().relative_to(base.resolve()).as_posix()
        except ValueError:
            continue
    return str(path)


def resolve_config_path(path: str | Path, note: bool = True) -> Path:
    """``path`` itself if it exists; else, for a relative path that names an example
    (``configs/kunz2015/poiseuille.yaml`` or ``kunz2015/poiseuille.yaml``), that example of
    :func:`examples_dir`, with a one-line note in the log (on the console at the default
    verbosity, porescale.logs).  So every ``porescale run configs/...`` of the README works in any
    folder after a plain ``pip install``; a file in the working directory always wins."""
    path = Path(path)
    if path.exists():
        return path
    name = example_name(path)
    if name is None:
        return path
    found = examples_dir() / name
    if note:
        import logging

        logging.getLogger("porescale.config").info(
            "note: %s: not in %s; using porescale's example %s (`porescale examples copy %s` copies it here)",
            path, Path.cwd(), found, name)
    return found


def load_raw(path: str | Path) -> dict:
    path = resolve_config_path(path)
    if path.is_dir():
        raise ConfigError([f"{path}: is a folder, not a config file"])
    if not path.is_file():
        raise ConfigError([f"{path}: no such config file" + ("" if path.is_absolute() else
                           " (`porescale examples` lists the example configs that ship with porescale)")])
    data = read_yaml(path)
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

    # no NaN or infinity anywhere (pydantic's floats take both): the run config here, the plugins'
    # parameters below with their own Params
    lines: list[str] = non_finite_lines(cfg, skip=("scene.params", "models.params"))
    model_params: dict[str, BaseModel] = {}
    selected_names = set()
    scene_params = None
    try:
        scene_cls = registry.get("scene", cfg.scene.name)
        try:
            scene_params = scene_cls.Params.model_validate(cfg.scene.params)
            lines += non_finite_lines(scene_params, "scene.params")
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
            lines += non_finite_lines(model_params[name], f"models.params.{name}")
        except ValidationError as exc:
            lines += error_lines(exc, f"models.params.{name}")
    for name in cfg.models.params:
        if name not in selected_names and not any(line.startswith(f"models.") and f"'{name}'" in line for line in lines):
            lines.append(f"models.params.{name}: parameters given for a plugin that is not selected "
                         f"(remove them with --set models.params.{name}=null)")
    if not lines:
        lines += _resolution_lines(cfg, registry, model_params)
    if lines:
        raise ConfigError(lines)
    return ResolvedConfig(cfg, scene_params, model_params)


#: the fewest spacings a kernel's support must reach: support radius >= 2 dx.  On a square
#: lattice a particle then has the 12 points within 2 dx in its support (pi (2 dx)^2 / dx^2 ~ 12),
#: 8 of them inside it with a weight.  Wendland C2 (support 2h) on the lattice: partition of
#: unity sum W V - 1 = +11.4 % at h/dx = 0.8, +5.8 % at 0.9, +3.8 % at 1.0, +1.8 % at 1.2,
#: +0.1 % at 2.1; the Morris Laplacian of r^2 is 24 % off at 0.8, 8.8 % at 0.9, 2.4 % at 1.0,
#: 0.07 % at 2.1 (at 0.8 the 4 diagonal neighbours sit at q = 1.77 with almost no weight).  The
#: static drop's Laplace jump at h/dx = 0.8 is 38 % off.
MIN_SUPPORT_OVER_DX = 2.0


def _resolution_lines(cfg: RunConfig, registry, model_params: dict[str, BaseModel]) -> list[str]:
    """``resolution.h_over_dx`` against the selected kernel's support (see MIN_SUPPORT_OVER_DX)."""
    name = cfg.models.kernel
    try:
        kernel = registry.get("kernel", name)(model_params.get(name))
        support_over_h = float(kernel.support_radius(1.0))
    except Exception:  # noqa: BLE001 - a kernel that cannot say its support is the conformance kit's concern
        return []
    if not (math.isfinite(support_over_h) and support_over_h > 0.0):
        return []
    least = MIN_SUPPORT_OVER_DX / support_over_h
    if cfg.resolution.h_over_dx < least * (1.0 - 1e-12):
        return [f"resolution.h_over_dx: {cfg.resolution.h_over_dx:g} is below {least:.3g}, the least for kernel "
                f"{name!r} (support {support_over_h:g} h): its support must reach {MIN_SUPPORT_OVER_DX:g} dx, about "
                f"12 neighbours a particle"]
    return []


def load_config(path: str | Path | None = None, overrides: list[str] | None = None, raw: dict | None = None,
                registry=None) -> ResolvedConfig:
    """Load a YAML config (or a raw dict), apply ``--set`` overrides, validate everything."""
    if raw is None:
        if path is None:
            raise ConfigError(["no config given"])
        raw = load_raw(path)
    raw = apply_overrides(raw, overrides or [])
    return validate_config(raw, registry)


def config_schema(registry=None) -> dict:
    """JSON schema of the run config with every installed plugin, so that an editor can complete
    and check a config: ``models.params.<name>`` is the schema of that plugin's parameters (all
    installed plugins of every kind but scenes), ``scene.params`` follows ``scene.name`` (one
    ``if``/``then`` per scene), and the model fields (``models.kernel``, ``models.boundaries`` ...)
    and ``scene.name`` list the installed names (``enum``)."""
    import json

    if registry is None:
        from porescale.registry import get_registry

        registry = get_registry()
    schema = RunConfig.model_json_schema()
    defs = schema.setdefault("$defs", {})

    def params_schema(kind: str, entry) -> dict:
        s = entry.cls.Params.model_json_schema()
        text = json.dumps(s)
        for key, value in s.get("$defs", {}).items():  # nested models go to the root $defs
            new = key if defs.get(key, value) == value else f"{kind}_{entry.name}_{key}"
            text = text.replace(f'"#/$defs/{key}"', f'"#/$defs/{new}"')
        s = json.loads(text)
        for key, value in s.pop("$defs", {}).items():
            new = key if defs.get(key, value) == value else f"{kind}_{entry.name}_{key}"
            defs[new] = value
        s["title"] = f"{entry.name} ({kind}) parameters"
        try:
            described = entry.cls.describe()
        except Exception:  # noqa: BLE001 - a plugin's description never breaks the schema
            described = ""
        s["description"] = f"{described} [{entry.package} {entry.version}]".strip()
        return s

    models = defs["ModelsConfig"]
    plugin_params = {}
    for kind in registry.kinds():
        if kind == "scene":
            continue
        for entry in registry.entries(kind):
            plugin_params.setdefault(entry.name, params_schema(kind, entry))
    models["properties"]["params"] = {
        "title": "Params", "type": "object", "default": {}, "additionalProperties": False,
        "description": "plugin name -> its parameters (`porescale plugins` lists them)",
        "properties": dict(sorted(plugin_params.items()))}
    for field_name, kind in MODEL_FIELDS.items():
        names = [e.name for e in registry.entries(kind)]
        prop = models["properties"].get(field_name)
        if prop is None or not names:
            continue
        if prop.get("type") == "array":
            prop["items"] = {"type": "string", "enum": names}
        elif prop.get("type") == "string":
            prop["enum"] = names
        elif "anyOf" in prop:
            for alt in prop["anyOf"]:
                if alt.get("type") == "string":
                    alt["enum"] = names
    scenes = registry.entries("scene")
    scene = defs.get("SceneConfig")
    if scene is not None and scenes:
        scene["properties"]["name"]["enum"] = [e.name for e in scenes]
        rules = []
        for entry in scenes:
            s = params_schema("scene", entry)
            rules.append({"if": {"properties": {"name": {"const": entry.name}}, "required": ["name"]},
                          "then": {"properties": {"params": s}}})
        scene["allOf"] = rules
    return schema
