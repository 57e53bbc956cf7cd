"""Helpers of the checks that run simulations: a registry that holds the class under test, and
short runs in temporary folders (cached per config within a test session)."""

from __future__ import annotations

import copy
import json
import tempfile
import types

from porescale.interfaces import KINDS

_RUNS: dict[str, dict] = {}


def registry_with(cls):
    """The default registry if it already holds ``cls`` under its name, else a fresh registry with
    ``cls`` added through the same hook a package would use."""
    from porescale.errors import UnknownPluginError
    from porescale.hooks import hookimpl
    from porescale.registry import build_registry, get_registry

    reg = get_registry()
    try:
        if reg.get(cls.kind, cls.name) is cls:
            return reg
    except UnknownPluginError:
        pass
    hook_name = KINDS[cls.kind][0]
    plugin = types.ModuleType(f"porescale_testing_{cls.kind}_{cls.name}")

    def provide():
        return [cls]

    provide.__name__ = hook_name
    setattr(plugin, hook_name, hookimpl(provide))
    return build_registry(extra_plugins=[plugin])


def scene_available(name: str, registry=None) -> bool:
    from porescale.registry import get_registry

    reg = registry if registry is not None else get_registry()
    return name in reg.names("scene")  # a registry lookup of the scene the check runs


def simulation(raw: dict, registry):
    """A Simulation of ``raw`` (not run), in a temporary output folder."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    resolved = load_config(raw=copy.deepcopy(raw), registry=registry)
    return Simulation(resolved, registry, out_dir=tempfile.mkdtemp(prefix="porescale-check-"))


def run(raw: dict, registry) -> dict:
    """Run ``raw`` to its end and return the summary (cached by config within the process).

    A failed run (``SimulationError``) is an ``AssertionError`` with the engine's reason.
    """
    from porescale.errors import SimulationError

    key = json.dumps(raw, sort_keys=True, default=str) + f"@{id(registry)}"
    if key not in _RUNS:
        try:
            _RUNS[key] = simulation(raw, registry).run()
        except SimulationError as exc:
            raise AssertionError(f"the check's simulation failed: {exc}") from None
    return _RUNS[key]
