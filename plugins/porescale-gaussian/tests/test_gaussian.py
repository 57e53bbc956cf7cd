"""The plugin's own checks: it is registered through its entry point and behaves as a kernel."""

import numpy as np

from porescale.registry import get_registry


def test_registered_through_entry_point():
    entry = get_registry().entry("kernel", "gaussian")
    assert entry.package == "porescale-gaussian"


def test_normalised():
    """Lattice sum at h/dx = 20 equals the exact integral 1 to well below 1e-6."""
    k = get_registry().create("kernel", "gaussian")
    h, dx = 1.0, 0.05
    g = np.arange(-70, 71) * dx
    xx, yy = np.meshgrid(g, g)
    r = np.sqrt(xx ** 2 + yy ** 2).ravel()
    assert abs(np.sum(k.w(r, h)) * dx * dx - 1.0) < 1e-6
