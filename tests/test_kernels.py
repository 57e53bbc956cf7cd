"""Kernel plugins: normalisation, gradient consistency, compact support, positivity.

Parametrized over every registered kernel, so a third-party kernel installed in the environment
is checked as well.
"""

import numpy as np
import pytest

from porescale.registry import get_registry

KERNELS = get_registry().names("kernel")


def kernel(name):
    return get_registry().create("kernel", name)


@pytest.mark.parametrize("name", KERNELS)
def test_normalised_on_fine_lattice(name):
    """sum_j W(|r_j|) dx^2 over a fine square lattice -> integral of W over the plane = 1.

    With h/dx = 20 the midpoint-type lattice sum of a smooth compactly supported kernel converges
    much faster than O(dx^2) (it is spectrally accurate for C2+ kernels, error ~1e-9 measured);
    1e-6 is the issue's tolerance and leaves margin for the cubic spline's C2 seams.
    """
    k = kernel(name)
    h = 1.0
    dx = h / 20.0
    R = k.support_radius(h)
    n = int(np.ceil(R / dx)) + 1
    g = np.arange(-n, n + 1) * dx
    xx, yy = np.meshgrid(g, g)
    r = np.sqrt(xx ** 2 + yy ** 2).ravel()
    total = np.sum(k.w(r, h)) * dx * dx
    assert abs(total - 1.0) < 1e-6


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("h", [0.5, 1.0, 3.7e-6])
def test_gradient_matches_finite_difference(name, h):
    """dW/dr against a central difference of W (step 1e-6 h): O(eps^2) truncation ~1e-12 relative
    plus round-off ~1e-10 relative to max|W'|; 1e-6 relative leaves a wide margin yet catches
    any wrong constant or sign."""
    k = kernel(name)
    R = k.support_radius(h)
    r = np.linspace(0.01 * h, R * 0.999, 400)
    eps = 1e-6 * h
    fd = (k.w(r + eps, h) - k.w(r - eps, h)) / (2 * eps)
    d = k.dwdr(r, h)
    scale = np.max(np.abs(d))
    assert np.max(np.abs(fd - d)) < 1e-6 * scale


@pytest.mark.parametrize("name", KERNELS)
def test_compact_support_and_positive(name):
    """W and W' vanish at and beyond the support radius; W > 0 inside; W' <= 0 (monotone)."""
    k = kernel(name)
    h = 1.3
    R = k.support_radius(h)
    outside = np.array([R, R * 1.0001, 2 * R, 100 * R])
    assert np.all(k.w(outside, h) == 0.0)
    assert np.all(k.dwdr(outside, h) == 0.0)
    inside = np.linspace(0.0, R * 0.999, 200)
    assert np.all(k.w(inside, h) > 0.0)
    assert np.all(k.dwdr(inside, h) <= 0.0)
    assert k.dwdr(np.array([0.0]), h)[0] == 0.0


def test_wendland_c2_matches_kunz_eq4():
    """Kunz Eq. 4: W = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), checked at a few points by hand."""
    k = kernel("wendland_c2")
    h = 2.0
    q = np.array([0.0, 0.5, 1.0, 1.5])
    expected = 7.0 / (4 * np.pi * h * h) * (1 - q / 2) ** 4 * (2 * q + 1)
    np.testing.assert_allclose(k.w(q * h, h), expected, rtol=1e-14)
