"""Kernel-specific reference values.

The generic kernel checks (normalisation, symmetry, compact support and positivity, gradient
against finite differences) are in the conformance kit, ``porescale.testing.kernels``, and run
over every registered kernel in tests/test_conformance.py.
"""

import numpy as np

from porescale.registry import get_registry


def test_wendland_c2_matches_kunz_eq4():
    """Kunz Eq. 4: W = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), checked at a few points by hand."""
    k = get_registry().create("kernel", "wendland_c2")
    h = 2.0
    q = np.array([0.0, 0.5, 1.0, 1.5])
    expected = 7.0 / (4 * np.pi * h * h) * (1 - q / 2) ** 4 * (2 * q + 1)
    np.testing.assert_allclose(k.w(q * h, h), expected, rtol=1e-14)
