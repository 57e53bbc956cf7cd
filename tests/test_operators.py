"""Shared SPH operators against analytic values."""

import numpy as np

from porescale.builtin.kernels.standard import WendlandC2
from porescale.geometry import square_lattice
from porescale.neighbours import build_neighbours
from porescale.operators import morris_viscous_masked
from porescale.pairs import PairCache


def test_morris_viscous_term_on_a_lattice():
    """Morris et al. (1997) / Kunz Eq. 5 on a full support of a square lattice, h/dx = 2.1.

    For v = (x^2 + y^2, x y), nu lap v = (4 nu, 0).  The Brookshaw-type operator is exact for
    quadratics only in the continuum without the eta^2 = 0.01 h^2 regulariser; on the lattice
    we measured 1.5 % error in the x component (the regulariser weakens the nearest neighbours by
    r^2 / (r^2 + eta^2), about 4 % at r = dx) and round-off (3e-15 relative) in y, so 2 % and 1e-10 bound them.
    A wrong sign (grad_j instead of grad_i, the Kunz misprint) gives -100 %.
    """
    dx = 1.0
    pts = square_lattice((0, 0), (40, 40), dx)
    h = 2.1 * dx
    K = WendlandC2()
    lo, hi = (-1, -1), (41, 41)
    nl = build_neighbours(pts, K.support_radius(h), lo, hi, (False, False))
    pc = PairCache.build(pts, nl, K, h, lo, hi, (False, False))
    n = len(pts)
    vol = np.full(n, dx * dx)
    rho = np.full(n, 1000.0)
    mu = np.full(n, 1e-3)
    vel = np.column_stack([pts[:, 0] ** 2 + pts[:, 1] ** 2, pts[:, 0] * pts[:, 1]])
    out = np.zeros((n, 2))
    every = np.ones(n, dtype=bool)
    morris_viscous_masked(pc.ptr, pc.idx, pc.rij, pc.grad_w, vol, rho, mu, vel, 0.01 * h * h, every, every, out)
    interior = np.all((pts > 12) & (pts < 28), axis=1)
    exact = 4.0 * 1e-3 / 1000.0
    assert np.max(np.abs(out[interior, 0] - exact)) < 0.02 * exact
    assert np.max(np.abs(out[interior, 1])) < 1e-10 * exact
