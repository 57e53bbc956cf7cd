"""The plugin's own checks: it is registered through its entry point and passes porescale's
conformance kit for kernels (normalisation, symmetry, compact support, gradient)."""

import porescale.testing
from porescale.registry import get_registry
from porescale_gaussian.plugin import Gaussian


def test_registered_through_entry_point():
    entry = get_registry().entry("kernel", "gaussian")
    assert entry.package == "porescale-gaussian"
    assert entry.cls is Gaussian


@porescale.testing.parametrize_with_checks([Gaussian])
def test_conformance(plugin, check):
    check(plugin)
