"""A comparison matrix: a base run config and axes over any config path.

Matrix file (YAML)::

    title: PPE solvers on Poiseuille flow          # optional, heads the report
    base: ../kunz2015/poiseuille.yaml               # a run config, relative to this file
    set:                                            # overrides applied to every run (optional)
      time.t_end: 0.004
      models.params: {}
    axes:                                           # config path -> list of values
      models.pressure_solver: [pyamg_bicgstab, pyamg, direct, ilu_bicgstab]
      scene.params.particles_across: [10, 14, 20]
    resolution: scene.params.particles_across       # the axis each plotted line runs along
    combinations: product                           # (default) or a list of {path: value} runs
    metrics: [velocity_error_mean]                  # errors for the table and plot (optional)

``base`` may instead be an inline mapping under ``base_config``.  An axis value is used as it is;
an entry ``{value: V, label: L, set: {path: value, ...}}`` attaches a short label and extra
overrides to a value (wrap a mapping-valued value the same way: ``{value: {...}}``).
The axis ``variant`` is not a config path: each of its values is a named set of overrides,
``{value: NAME, set: {path: value, ...}}`` (``value`` is the name; ``set`` may be empty for the
reference), for a matrix whose variants each change other fields (one model of a reference set).
``combinations`` as a list runs exactly those combinations (each a mapping of axis path to value)
instead of the full product.  Every run is a *variant* (its values on the axes other than the
resolution axis) at one resolution.  ``resolution`` defaults to the first axis whose path is one of
``RESOLUTION_PATHS`` (or ends in ``particles_across`` / ``particles_per_side``).

Every problem in the file is a :class:`porescale.errors.ConfigError` with one line per problem.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


from porescale.config import load_raw
from porescale.yamlfile import read_yaml
from porescale.errors import ConfigError

RESOLUTION_PATHS = ("resolution.dx", "resolution.h_over_dx")
_KEYS = {"title", "base", "base_config", "set", "axes", "resolution", "combinations", "metrics", "testing"}
_VALUE_KEYS = {"value", "label", "set"}


@dataclass(frozen=True)
class AxisValue:
    """One value of an axis: the config value, its label in tables/plots, extra overrides."""

    value: Any
    label: str
    extra: tuple[tuple[str, Any], ...] = ()


@dataclass
class RunSpec:
    """One run of a matrix."""

    run_id: str
    variant: dict[str, str]            # axis path -> label, without the resolution axis
    resolution: Any                    # the value on the resolution axis (None without one)
    resolution_label: str
    overrides: list[str]               # ``PATH=JSON`` strings for porescale.config.load_config
    testing: dict = field(default_factory=dict)
    base: dict | None = None           # this run's own base config (validation cases); None: the matrix's

    @property
    def variant_label(self) -> str:
        return ", ".join(f"{_short(p)}={v}" for p, v in self.variant.items()) or "base"


@dataclass
class Matrix:
    path: Path
    title: str
    base: dict
    common: list[tuple[str, Any]]
    axes: dict[str, list[AxisValue]]
    resolution: str | None
    metrics: list[str] | None
    runs: list[RunSpec]


#: the axis whose values are named override sets, not values of one config path
VARIANT_AXIS = "variant"


def _short(path: str) -> str:
    return path.split(".")[-1]


def _label(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value, separators=(",", ":"), sort_keys=True)
    return str(value)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "run"


def override(path: str, value: Any) -> str:
    """A ``--set`` string whose value round-trips exactly (JSON is YAML)."""
    return f"{path}={json.dumps(value)}"


def _axis_value(where: str, entry: Any, errors: list[str]) -> AxisValue | None:
    if isinstance(entry, dict) and "value" in entry and set(entry) <= _VALUE_KEYS:
        extra = entry.get("set") or {}
        if not isinstance(extra, dict):
            errors.append(f"{where}.set: must be a mapping of config path to value")
            return None
        return AxisValue(entry["value"], str(entry.get("label", _label(entry["value"]))), tuple(extra.items()))
    if isinstance(entry, dict):
        errors.append(f"{where}: a mapping value must be written {{value: ..., label: ..., set: ...}}")
        return None
    return AxisValue(entry, _label(entry))


def _default_resolution(paths: list[str]) -> str | None:
    for p in paths:
        if p in RESOLUTION_PATHS or p.endswith(("particles_across", "particles_per_side", "particles_per_radius")):
            return p
    return None


def load_matrix(path: str | Path) -> Matrix:
    """Read and expand a matrix file (see the module docstring); a shipped example matrix
    (``configs/compare/...``) is found outside the repository too."""
    from porescale.config import resolve_config_path

    path = resolve_config_path(path)
    if not path.is_file():
        raise ConfigError([f"{path}: no such matrix file" + (" (a folder)" if path.is_dir() else "")])
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError([f"{path}: a matrix must be a mapping with keys base, set, axes, ..."])
    errors = [f"{path}: {k}: unknown key (known: {', '.join(sorted(_KEYS))})" for k in data if k not in _KEYS]

    # base config
    base: dict = {}
    if "base_config" in data and "base" in data:
        errors.append(f"{path}: give either base (a file) or base_config (inline), not both")
    elif "base_config" in data:
        if not isinstance(data["base_config"], dict):
            errors.append(f"{path}: base_config: must be a run config mapping")
        else:
            base = data["base_config"]
    elif "base" in data:
        base_path = Path(str(data["base"]))
        if not base_path.is_absolute():
            base_path = path.parent / base_path
        try:
            base = load_raw(base_path)
        except ConfigError as exc:
            errors += [f"{path}: base: {line}" for line in exc.lines]
    else:
        errors.append(f"{path}: base: missing (the run config every variant starts from)")

    common = data.get("set") or {}
    if not isinstance(common, dict):
        errors.append(f"{path}: set: must be a mapping of config path to value")
        common = {}

    # axes
    axes: dict[str, list[AxisValue]] = {}
    raw_axes = data.get("axes") or {}
    if not isinstance(raw_axes, dict):
        errors.append(f"{path}: axes: must be a mapping of config path to a list of values")
        raw_axes = {}
    for ap, values in raw_axes.items():
        if not isinstance(values, list) or not values:
            errors.append(f"{path}: axes.{ap}: must be a non-empty list of values")
            continue
        axes[ap] = [v for i, e in enumerate(values) if (v := _axis_value(f"{path}: axes.{ap}[{i}]", e, errors))]

    # combinations
    combos_raw = data.get("combinations", "product")
    combos: list[dict[str, AxisValue]] = []
    if combos_raw == "product":
        if not axes and not errors:
            errors.append(f"{path}: axes: give at least one axis (or a list of combinations)")
        keys = list(axes)
        for prod in itertools.product(*(axes[k] for k in keys)):
            combos.append(dict(zip(keys, prod)))
    elif isinstance(combos_raw, list) and combos_raw:
        for i, c in enumerate(combos_raw):
            if not isinstance(c, dict) or not c:
                errors.append(f"{path}: combinations[{i}]: must be a mapping of axis path to value")
                continue
            combo = {}
            for ap, e in c.items():
                v = _axis_value(f"{path}: combinations[{i}].{ap}", e, errors)
                if v is None:
                    continue
                plain = not isinstance(e, dict)
                match = next((a for a in axes.get(ap, []) if a.label == v.label), None) if plain else None
                combo[ap] = match or v
            combos.append(combo)
    else:
        errors.append(f"{path}: combinations: must be 'product' or a non-empty list of {{axis path: value}}")

    paths = list(dict.fromkeys([p for c in combos for p in c]))
    resolution = data.get("resolution", _default_resolution(paths))
    if resolution is not None and resolution not in paths:
        errors.append(f"{path}: resolution: {resolution!r} is not an axis (axes: {', '.join(paths) or 'none'})")
    metrics = data.get("metrics")
    if metrics is not None and (not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics)):
        errors.append(f"{path}: metrics: must be a list of error names from the scene's reference_errors")
    testing = data.get("testing") or {}
    if not isinstance(testing, dict):
        errors.append(f"{path}: testing: must be a mapping")
        testing = {}
    if errors:
        raise ConfigError(errors)

    runs: list[RunSpec] = []
    seen: dict[str, int] = {}
    for combo in combos:
        ov = [override(k, v) for k, v in common.items()]
        for ap, av in combo.items():
            if ap != VARIANT_AXIS:
                ov.append(override(ap, av.value))
            ov += [override(k, v) for k, v in av.extra]
        variant = {ap: av.label for ap, av in combo.items() if ap != resolution}
        res = combo.get(resolution) if resolution else None
        parts = [f"{_short(ap)}-{av.label}" for ap, av in combo.items()]
        run_id = _slug("_".join(parts))
        if len(run_id) > 96:
            run_id = run_id[:80] + "-" + hashlib.sha1(run_id.encode()).hexdigest()[:10]
        if run_id in seen:
            seen[run_id] += 1
            run_id = f"{run_id}-{seen[run_id]}"
        else:
            seen[run_id] = 0
        runs.append(RunSpec(run_id, variant, None if res is None else res.value,
                            "" if res is None else res.label, ov, _testing_for(testing, run_id)))
    title = str(data.get("title") or path.stem)
    return Matrix(path, title, base, list(common.items()), axes, resolution, metrics, runs)


def _testing_for(testing: dict, run_id: str) -> dict:
    """Test-only hooks of one run (``testing: {kill_worker: {match: REGEX, at_step: N, attempts: K}}``).

    ``kill_worker`` makes a matching run kill its own worker process at step ``at_step`` on its
    first ``attempts`` attempts; the execution tests use it to simulate a crashed worker.
    """
    out = {}
    kw = testing.get("kill_worker")
    try:
        if isinstance(kw, dict) and re.search(str(kw.get("match", "")), run_id):
            out["kill_worker"] = {"at_step": int(kw.get("at_step", 1)), "attempts": int(kw.get("attempts", 1))}
    except (re.error, TypeError, ValueError) as exc:
        raise ConfigError([f"testing.kill_worker: {exc}"]) from None
    return out
