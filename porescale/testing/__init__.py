"""Conformance checks for porescale plugins, usable by any package as one pytest parametrization.

::

    import porescale.testing
    from my_package.plugin import MyKernel

    @porescale.testing.parametrize_with_checks([MyKernel])          # classes, "kind:name" or (kind, name)
    def test_conformance(plugin, check):
        check(plugin)

Every check is a function ``check(cls)`` that raises ``AssertionError`` with the measured value and
the tolerance when the implementation does not conform, and calls ``pytest.skip`` (with the
reason) when it cannot apply here (e.g. the two-phase scenes it needs are not installed).

Checks by kind (tolerances are justified in each check's docstring):

* every kind: :mod:`porescale.testing.generic` (subclass of the kind's base, a name, a
  default-constructible ``Params``, a one-line description);
* ``kernel``: :mod:`porescale.testing.kernels` (normalisation, symmetry, compact support,
  gradient against finite differences);
* ``pressure_solver``: :mod:`porescale.testing.solvers` (a manufactured PPE with known solution, a
  Dirichlet-anchored one with non-zero boundary pressures, a near-singular one, reuse on a
  changed matrix, honest ``converged`` / ``residual``);
* ``boundary`` and ``dimension_reduction``: :mod:`porescale.testing.channels` (coarse channel
  flows with analytic answers: the Hele-Shaw duct of Kunz Table 1, Poiseuille flow);
* ``surface_tension``: :mod:`porescale.testing.surface_tension` (no force on a flat interface,
  Laplace pressure of a static drop within the plugin's ``capabilities.laplace_tolerance``,
  momentum balance where ``capabilities.conserves_momentum`` is True).

A check reads what a plugin declares (``cls.capabilities``, its declared methods), never its name;
where it needs a partner model it takes the registry's first one with the capability it needs
(each check's docstring says which).

The project's own test suite runs every check over every registered implementation
(``registered()``), so an installed third-party plugin is checked too.
"""

from __future__ import annotations

from typing import Callable, Iterable

from porescale.interfaces import KINDS, ModelBase

Check = Callable[[type], None]


def _kind_of(cls: type) -> str:
    for kind, (_, base) in KINDS.items():
        if isinstance(cls, type) and issubclass(cls, base):
            return kind
    raise TypeError(f"{cls!r} is not a porescale plugin class (subclass of one of the porescale.interfaces bases)")


def _resolve(item, registry=None) -> type:
    if isinstance(item, type):
        return item
    if registry is None:
        from porescale.registry import get_registry

        registry = get_registry()
    if isinstance(item, str):
        if ":" not in item:
            raise ValueError(f"{item!r}: give a plugin as a class, 'kind:name' or (kind, name)")
        kind, name = item.split(":", 1)
        return registry.get(kind, name)
    kind, name = item
    return registry.get(kind, name)


def checks_for(cls: type) -> list[Check]:
    """The conformance checks that apply to the plugin class ``cls`` (by its kind)."""
    from porescale.testing import channels, generic, kernels, solvers, surface_tension

    kind = _kind_of(cls)
    out = list(generic.CHECKS)
    out += {"kernel": kernels.CHECKS, "pressure_solver": solvers.CHECKS, "boundary": channels.BOUNDARY_CHECKS,
            "dimension_reduction": channels.DIMENSION_REDUCTION_CHECKS,
            "surface_tension": surface_tension.CHECKS}.get(kind, [])
    return out


def registered(kinds: Iterable[str] | None = None, registry=None) -> list[type]:
    """Every implementation class in the registry (built-ins and installed packages)."""
    if registry is None:
        from porescale.registry import get_registry

        registry = get_registry()
    kinds = list(kinds) if kinds is not None else registry.kinds()
    return [e.cls for k in kinds for e in registry.entries(k)]


def all_checks(plugins: Iterable, registry=None) -> list[tuple[type, Check]]:
    pairs = []
    for item in plugins:
        cls = _resolve(item, registry)
        pairs += [(cls, chk) for chk in checks_for(cls)]
    return pairs


def check_id(cls: type, check: Check) -> str:
    return f"{_kind_of(cls)}:{cls.name or cls.__name__}-{check.__name__.removeprefix('check_')}"


def parametrize_with_checks(plugins: Iterable, registry=None):
    """A ``pytest.mark.parametrize("plugin, check", ...)`` over every check of every plugin.

    ``plugins``: classes, ``"kind:name"`` strings or ``(kind, name)`` tuples (looked up in the
    registry).  Test ids read ``kernel:gaussian-normalisation``.
    """
    import pytest

    pairs = all_checks(plugins, registry)
    return pytest.mark.parametrize("plugin, check", pairs, ids=[check_id(c, k) for c, k in pairs])


__all__ = ["parametrize_with_checks", "checks_for", "registered", "all_checks", "check_id", "ModelBase"]
