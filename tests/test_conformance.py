"""The plugin conformance kit (porescale.testing) over every registered implementation.

This is the parametrized pytest matrix of the project: built-ins and any installed third-party
plugin (entry points) are checked with the same checks a plugin package runs on its own.
Surface-tension checks skip with a reason until two-phase flow (scenes flat_interface,
static_drop) is installed.
"""

import porescale.testing
from porescale.testing import parametrize_with_checks, registered


@parametrize_with_checks(registered())
def test_plugin_conforms(plugin, check):
    check(plugin)


def test_every_kind_with_checks_has_a_registered_implementation_or_is_two_phase():
    """The matrix is not empty for the kinds that exist today (a broken registry would make the
    parametrization silently empty)."""
    kinds = {c.kind for c in registered()}
    assert {"kernel", "pressure_solver", "boundary", "dimension_reduction", "scene"} <= kinds
    names = [porescale.testing.check_id(c, k) for c, k in porescale.testing.all_checks(registered())]
    assert "kernel:wendland_c2-normalisation" in names
    assert "pressure_solver:pyamg_bicgstab-manufactured_solution" in names
    assert "boundary:morris_wall-channel_flow" in names
    assert "dimension_reduction:hele_shaw-dimension_reduction_channel" in names
