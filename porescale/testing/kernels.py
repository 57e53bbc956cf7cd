"""Kernel checks: normalisation, symmetry, compact support, gradient consistency.

Each check instantiates the kernel with its default parameters and evaluates it through the
public ``evaluate`` / ``w`` / ``dwdr`` methods and, for symmetry, through the pair cache the
engine uses.
"""

from __future__ import annotations

import numpy as np


def _kernel(cls):
    return cls(None)


def check_normalisation(cls) -> None:
    """sum_j W(|r_j|) dx^2 over a fine square lattice equals the plane integral of W, 1.

    At h/dx = 20 the lattice sum of a smooth compactly supported kernel converges much faster
    than O(dx^2) (measured ~1e-9 for the built-in C2 kernels and the Gaussian); 1e-6 leaves margin
    for C2 seams (cubic spline) and catches a wrong constant (a 2D kernel normalised in 1D or 3D
    is off by O(1), a typo in a coefficient by >= 1e-3).  Checked at h = 1 and h = 3.7e-6 (the
    h^-2 scaling of W).
    """
    k = _kernel(cls)
    for h in (1.0, 3.7e-6):
        dx = h / 20.0
        R = k.support_radius(h)
        n = int(np.ceil(R / dx)) + 1
        g = np.arange(-n, n + 1) * dx
        xx, yy = np.meshgrid(g, g)
        r = np.sqrt(xx ** 2 + yy ** 2).ravel()
        total = float(np.sum(k.w(r, h)) * dx * dx)
        assert abs(total - 1.0) < 1e-6, f"{cls.name}: integral of W over the plane = {total:.9g} at h = {h:g}, " \
                                        f"expected 1 within 1e-6"


def check_symmetry(cls) -> None:
    """In the pair cache on jittered particles, W_ij = W_ji and grad_i W_ij = -grad_j W_ji, and W
    is largest at r = 0 with dW/dr(0) = 0 (so grad W is odd and continuous at the origin).

    The pair cache computes both directions from ``evaluate`` independently: a kernel that
    reads anything but r (e.g. an index-dependent or stateful fill) breaks the equalities, which
    are exact in exact arithmetic; 1e-12 relative to max W (max |grad W|) allows round-off of
    r_ij vs r_ji only.
    """
    from porescale.geometry import jittered, square_lattice
    from porescale.neighbours import build_neighbours
    from porescale.pairs import PairCache

    k = _kernel(cls)
    h = 1.3
    dx = h / 2.1
    pts = jittered(square_lattice((0.0, 0.0), (12 * dx, 12 * dx), dx), dx, 0.3, seed=5)
    lo, hi = (-dx, -dx), (13 * dx, 13 * dx)
    nl = build_neighbours(pts, k.support_radius(h), lo, hi, (False, False))
    pc = PairCache.build(pts, nl, k, h, lo, hi, (False, False))
    rows = np.repeat(np.arange(nl.n), np.diff(pc.ptr))
    cols = np.asarray(pc.idx)
    lookup = {(int(i), int(j)): p for p, (i, j) in enumerate(zip(rows, cols))}
    rev = np.array([lookup.get((int(j), int(i)), -1) for i, j in zip(rows, cols)])
    assert np.all(rev >= 0), "the neighbour list is not symmetric (a pair has no reverse)"
    wmax = float(np.max(np.abs(pc.w)))
    gmax = float(np.max(np.abs(pc.grad_w)))
    assert wmax > 0.0, f"{cls.name}: W is zero on every pair inside the support"
    dw = float(np.max(np.abs(pc.w - pc.w[rev])))
    dg = float(np.max(np.abs(pc.grad_w + pc.grad_w[rev])))
    assert dw <= 1e-12 * wmax, f"{cls.name}: W_ij - W_ji up to {dw:.3g} (max W {wmax:.3g})"
    assert dg <= 1e-12 * gmax, f"{cls.name}: grad W_ij + grad W_ji up to {dg:.3g} (max |grad W| {gmax:.3g})"
    w0, d0 = k.w(np.array([0.0]), h)[0], k.dwdr(np.array([0.0]), h)[0]
    assert d0 == 0.0, f"{cls.name}: dW/dr(0) = {d0:.3g}, must be 0 (grad W would jump at the origin)"
    r = np.linspace(0.0, k.support_radius(h), 300)
    assert np.all(k.w(r, h) <= w0), f"{cls.name}: W has its maximum away from r = 0"


def check_compact_support(cls) -> None:
    """W and dW/dr are exactly 0 at and beyond the support radius (the neighbour search cuts
    there: any non-zero value is a force from particles that are never found), W > 0 inside and
    dW/dr <= 0 (monotone: a kernel gradient of the wrong sign makes the pressure force attract)."""
    k = _kernel(cls)
    h = 1.3
    R = k.support_radius(h)
    assert R > 0.0
    outside = np.array([R, R * 1.0001, 2 * R, 100 * R])
    assert np.all(k.w(outside, h) == 0.0), f"{cls.name}: W != 0 at r >= support radius {R:g}"
    assert np.all(k.dwdr(outside, h) == 0.0), f"{cls.name}: dW/dr != 0 at r >= support radius {R:g}"
    inside = np.linspace(0.0, R * 0.999, 200)
    assert np.all(k.w(inside, h) > 0.0), f"{cls.name}: W <= 0 somewhere inside the support"
    assert np.all(k.dwdr(inside, h) <= 0.0), f"{cls.name}: dW/dr > 0 somewhere inside the support"


def check_gradient_consistency(cls) -> None:
    """dW/dr against a central difference of W (step 1e-6 h) at h = 0.5, 1 and 3.7e-6.

    Truncation O(eps^2) ~ 1e-12 relative plus round-off ~1e-10 relative to max |W'|; a bound of
    1e-6 relative leaves a wide margin yet catches any wrong constant, sign or power of h.
    """
    k = _kernel(cls)
    for h in (0.5, 1.0, 3.7e-6):
        R = k.support_radius(h)
        r = np.linspace(0.01 * h, R * 0.999, 400)
        eps = 1e-6 * h
        fd = (k.w(r + eps, h) - k.w(r - eps, h)) / (2 * eps)
        d = k.dwdr(r, h)
        scale = float(np.max(np.abs(d)))
        err = float(np.max(np.abs(fd - d)))
        assert scale > 0.0, f"{cls.name}: dW/dr is zero everywhere"
        assert err < 1e-6 * scale, f"{cls.name}: |dW/dr - finite difference| up to {err / scale:.3g} of max " \
                                   f"|dW/dr| at h = {h:g} (bound 1e-6)"


CHECKS = [check_normalisation, check_symmetry, check_compact_support, check_gradient_consistency]
