"""Neighbour search (cell list vs brute force) and the pair cache (vs direct numpy evaluation)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from porescale.builtin.kernels.standard import CubicSpline, QuinticSpline, WendlandC2
from porescale.neighbours import (
    NeighbourList,
    brute_force_neighbours,
    build_neighbours,
    spatial_order,
)
from porescale.pairs import PairCache, pair_sum_scalar, pair_sum_vector, row_of_pair

PERIODICITIES = [(False, False), (True, False), (False, True), (True, True)]


def pair_keys(nl: NeighbourList) -> np.ndarray:
    """Sorted (i, j) keys i * n + j of a CSR list."""
    rows = np.repeat(np.arange(nl.n, dtype=np.int64), np.diff(nl.ptr))
    return np.sort(rows * nl.n + nl.idx.astype(np.int64))


def assert_same_pairs(a: NeighbourList, b: NeighbourList) -> None:
    assert a.n == b.n
    assert a.ptr.dtype == np.int64 and a.idx.dtype == np.int32
    assert a.ptr.shape == (a.n + 1,) and a.ptr[0] == 0 and a.ptr[-1] == a.npairs
    np.testing.assert_array_equal(np.diff(a.ptr), np.diff(b.ptr))  # same count per row
    ka, kb = pair_keys(a), pair_keys(b)
    assert np.unique(ka).size == ka.size, "a pair is listed twice"
    np.testing.assert_array_equal(ka, kb)


def min_image_np(d: np.ndarray, length: float, periodic: bool) -> np.ndarray:
    return d - length * np.round(d / length) if periodic else d


# ---------------------------------------------------------------------------------------------
# hypothesis: cell list == brute force
# ---------------------------------------------------------------------------------------------
@st.composite
def point_sets(draw):
    periodic = draw(st.sampled_from(PERIODICITIES))
    lo = np.array([draw(st.floats(-3.0, 3.0)), draw(st.floats(-3.0, 3.0))])
    length = np.array([draw(st.floats(0.3, 4.0)), draw(st.floats(0.3, 4.0))])
    hi = lo + length
    length = hi - lo  # the box length as the code will compute it (rounded)
    # periodic directions need L >= 2 * radius; the smallest allowed box is exercised too
    lmax = min([length[d] for d in range(2) if periodic[d]], default=float(length.max()))
    frac = draw(st.sampled_from([0.02, 0.1, 0.25, 0.34, 0.49, 0.5, None]))
    radius = 0.5 * lmax * (frac * 2 if frac is not None else draw(st.floats(0.01, 1.0)))
    radius = max(radius, 1e-3)
    n = draw(st.integers(0, 60))
    unit = st.tuples(st.floats(-0.1, 1.1), st.floats(-0.1, 1.1))
    u = np.array(draw(st.lists(unit, min_size=n, max_size=n)))
    pos = lo + u.reshape(-1, 2) * length if n else np.zeros((0, 2))
    # points exactly on edges and corners, and exact duplicates
    on_edge = st.sampled_from([0.0, 0.5, 1.0])
    edges = draw(st.lists(st.tuples(on_edge, on_edge), max_size=6))
    if edges:
        pos = np.concatenate([pos, lo + np.array(edges, dtype=float) * length])
    if len(pos) and draw(st.booleans()):
        pos = np.concatenate([pos, pos[: draw(st.integers(1, 3))]])
    return pos, radius, tuple(lo), tuple(hi), periodic


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_sets())
def test_cell_list_matches_brute_force(case):
    pos, radius, lo, hi, periodic = case
    fast = build_neighbours(pos, radius, lo, hi, periodic)
    ref = brute_force_neighbours(pos, radius, lo, hi, periodic)
    assert_same_pairs(fast, ref)
    # every particle lists itself
    for i in range(min(fast.n, 10)):
        assert i in fast.row(i)


@pytest.mark.parametrize("periodic", PERIODICITIES)
@pytest.mark.parametrize("ncells_across", [2.0, 2.3, 3.0, 7.0, 7.5])
def test_small_periodic_boxes_no_duplicates(periodic, ncells_across):
    """Boxes of 2-8 radii (1-2 radius-wide cells): every pair exactly once."""
    rng = np.random.default_rng(int(ncells_across * 10) + 3 * periodic[0] + periodic[1])
    radius = 1.0
    lo, hi = (0.0, -1.0), (ncells_across * radius, -1.0 + ncells_across * radius)
    pos = np.array(lo) + rng.uniform(-0.05, 1.05, (300, 2)) * (np.array(hi) - np.array(lo))
    fast = build_neighbours(pos, radius, lo, hi, periodic)
    assert_same_pairs(fast, brute_force_neighbours(pos, radius, lo, hi, periodic))


def test_stray_particles_far_outside_box():
    rng = np.random.default_rng(5)
    pos = rng.uniform(0.0, 1.0, (400, 2))
    pos[:10] = [[-50, 0.5], [-50.01, 0.5], [80, 80], [0.5, -1e6], [0.5, -1e6 + 0.01],
                [1e6, 1e6], [-3, -3], [2, 2], [1.05, 0.5], [-0.05, 0.5]]
    for periodic in [(False, False), (True, False)]:
        fast = build_neighbours(pos, 0.08, (0, 0), (1, 1), periodic)
        assert_same_pairs(fast, brute_force_neighbours(pos, 0.08, (0, 0), (1, 1), periodic))


def test_periodic_box_too_small_raises():
    pos = np.zeros((3, 2))
    with pytest.raises(ValueError, match="2 \\* radius"):
        build_neighbours(pos, 0.6, (0, 0), (1, 1), (True, False))
    with pytest.raises(ValueError, match="2 \\* radius"):
        build_neighbours(pos, 0.6, (0, 0), (2, 1), (False, True))
    build_neighbours(pos, 0.5, (0, 0), (1, 1), (True, True))  # L == 2 r is allowed


def test_large_jittered_lattice_periodic_x():
    """>= 1e4 particles, h/dx = 2.1, Wendland support 2h, periodic in x: equals brute force."""
    rng = np.random.default_rng(42)
    nx, ny, dx = 110, 100, 1.0
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx)
    pos = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-0.2, 0.2, (nx * ny, 2)) * dx
    pos = pos[rng.permutation(len(pos))]  # the builder must not rely on the input order
    radius = 2.0 * 2.1 * dx
    lo, hi = (0.0, 0.0), (nx * dx, ny * dx)
    fast = build_neighbours(pos, radius, lo, hi, (True, False))
    ref = brute_force_neighbours(pos, radius, lo, hi, (True, False))
    assert fast.n >= 10_000
    assert_same_pairs(fast, ref)
    assert 50 < fast.npairs / fast.n < 60
    # a rebuild into the previous buffers gives the same list
    again = build_neighbours(pos, radius, lo, hi, (True, False), reuse=fast)
    assert again.idx.base is fast.idx.base or again.idx is fast.idx
    np.testing.assert_array_equal(pair_keys(again), pair_keys(ref))


# ---------------------------------------------------------------------------------------------
# pair cache vs direct numpy
# ---------------------------------------------------------------------------------------------
def wendland_c2_np(r, h):
    a = 7.0 / (4.0 * math.pi * h * h)
    q = r / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return a * t**4 * (2.0 * q + 1.0), -5.0 * a * q * t**3 / h


@pytest.mark.parametrize("periodic", PERIODICITIES)
def test_pair_cache_matches_numpy(periodic):
    rng = np.random.default_rng(7)
    h = 0.05
    kernel = WendlandC2()
    lo, hi = (-0.5, 0.25), (0.5, 1.0)
    pos = np.array(lo) + rng.uniform(-0.02, 1.02, (1500, 2)) * (np.array(hi) - np.array(lo))
    pos[1] = pos[0]  # a coincident pair of distinct particles: r == 0 with i != j
    nl = build_neighbours(pos, kernel.support_radius(h), lo, hi, periodic)
    pc = PairCache.build(pos, nl, kernel, h, lo, hi, periodic)

    rows = row_of_pair(nl.ptr)
    np.testing.assert_array_equal(rows, np.repeat(np.arange(nl.n), np.diff(nl.ptr)))
    j = nl.idx
    length = np.array(hi) - np.array(lo)
    d = pos[rows] - pos[j]
    rij = np.column_stack([min_image_np(d[:, k], length[k], periodic[k]) for k in range(2)])
    r = np.hypot(rij[:, 0], rij[:, 1])
    w, dwdr = wendland_c2_np(r, h)
    with np.errstate(invalid="ignore", divide="ignore"):
        grad = np.where(r[:, None] > 0, dwdr[:, None] * rij / r[:, None], 0.0)

    assert pc.rij.shape == (nl.npairs, 2) and pc.grad_w.shape == (nl.npairs, 2)
    np.testing.assert_allclose(pc.rij, rij, rtol=0, atol=1e-14)
    np.testing.assert_allclose(pc.r, r, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(pc.w, w, rtol=1e-12, atol=1e-12 * w.max())
    np.testing.assert_allclose(pc.dwdr, dwdr, rtol=1e-12, atol=1e-12 * np.abs(dwdr).max())
    np.testing.assert_allclose(pc.grad_w, grad, rtol=1e-12, atol=1e-12 * np.abs(grad).max())
    assert np.all(pc.r < kernel.support_radius(h) * (1 + 1e-12))
    assert np.isfinite(pc.grad_w).all() and np.isfinite(pc.w).all()
    # r == 0 (self pairs and the coincident pair): gradient exactly zero
    zero = pc.r == 0.0
    assert zero.sum() == nl.n + 2
    assert np.all(pc.grad_w[zero] == 0.0)
    # the corrected views default to the same arrays
    assert pc.w_corr is pc.w and pc.grad_corr is pc.grad_w
    assert pc.ptr is nl.ptr and pc.idx is nl.idx and pc.h == h and pc.kernel is kernel


@pytest.mark.parametrize("kernel_cls", [CubicSpline, QuinticSpline])
def test_pair_cache_other_kernels(kernel_cls):
    rng = np.random.default_rng(3)
    kernel, h = kernel_cls(), 0.04
    pos = rng.uniform(0, 1, (800, 2))
    nl = build_neighbours(pos, kernel.support_radius(h), (0, 0), (1, 1), (True, True))
    pc = PairCache.build(pos, nl, kernel, h, (0, 0), (1, 1), (True, True))
    np.testing.assert_allclose(pc.w, kernel.w(pc.r, h), rtol=1e-14)
    assert np.all(pc.grad_w[pc.r == 0] == 0.0) and np.isfinite(pc.grad_w).all()


def test_pair_cache_refill_reuses_arrays():
    rng = np.random.default_rng(11)
    kernel, h = WendlandC2(), 0.03
    pos = rng.uniform(0, 1, (2000, 2))
    radius = kernel.support_radius(h)
    nl = build_neighbours(pos, radius)
    pc = PairCache.build(pos, nl, kernel, h)
    arrays = [pc.rij, pc.r, pc.w, pc.grad_w]
    moved = pos + rng.uniform(-1e-3, 1e-3, pos.shape)
    pc.refill(moved)  # same list: same arrays, new values
    assert all(a is b for a, b in zip(arrays, [pc.rij, pc.r, pc.w, pc.grad_w]))
    ref = PairCache.build(moved, nl, kernel, h)
    np.testing.assert_array_equal(pc.rij, ref.rij)
    np.testing.assert_array_equal(pc.grad_w, ref.grad_w)
    # a new list with a slightly different pair count: same buffers, right sizes and values
    nl2 = build_neighbours(moved, radius)
    assert nl2.npairs != nl.npairs
    pc.refill(moved, nl2)
    assert pc.r.shape == (nl2.npairs,) and np.shares_memory(pc.r, arrays[1])
    ref2 = PairCache.build(moved, nl2, kernel, h)
    np.testing.assert_array_equal(pc.r, ref2.r)
    np.testing.assert_array_equal(pc.w, ref2.w)
    assert pc.w_corr is pc.w and pc.grad_corr is pc.grad_w
    # a much bigger list: reallocated
    nl3 = build_neighbours(moved, 2 * radius)
    pc.refill(moved, nl3)
    assert pc.r.shape == (nl3.npairs,)
    np.testing.assert_array_equal(pc.w, PairCache.build(moved, nl3, kernel, h).w)


def test_pair_sums():
    rng = np.random.default_rng(2)
    pos = rng.uniform(0, 1, (500, 2))
    nl = build_neighbours(pos, 0.1)
    vals = rng.normal(size=nl.npairs)
    vec = rng.normal(size=(nl.npairs, 2))
    rows = row_of_pair(nl.ptr)
    expected_scalar = np.bincount(rows, vals, minlength=nl.n)
    np.testing.assert_allclose(pair_sum_scalar(nl.ptr, vals), expected_scalar, rtol=1e-12, atol=1e-13)
    expected = np.column_stack([np.bincount(rows, vec[:, k], minlength=nl.n) for k in range(2)])
    np.testing.assert_allclose(pair_sum_vector(nl.ptr, vec), expected, rtol=1e-12, atol=1e-13)


# ---------------------------------------------------------------------------------------------
# spatial order
# ---------------------------------------------------------------------------------------------
def test_spatial_order_is_cell_major_permutation():
    rng = np.random.default_rng(9)
    pos = rng.uniform(-0.1, 1.1, (5000, 2))  # some outside the box
    cell_size = 0.05
    perm = spatial_order(pos, cell_size, (0, 0), (1, 1))
    assert perm.shape == (len(pos),) and perm.dtype == np.int64
    np.testing.assert_array_equal(np.sort(perm), np.arange(len(pos)))
    # cell-major: the cell row is non-decreasing along the permutation, and inside a row the column
    p = pos[perm]
    cy = (p[:, 1] - p[:, 1].min()) / cell_size  # the grid starts at the lowest particle here
    assert np.all(np.floor(cy[1:] + 1e-4) >= np.floor(cy[:-1] - 1e-4))
    # reordering then searching gives the same pairs, renumbered
    nl = build_neighbours(pos, 0.04)
    nl_sorted = build_neighbours(p, 0.04)
    renumbered = NeighbourList(nl_sorted.ptr, nl_sorted.idx, 0.04)
    inv = np.argsort(perm)
    old_rows = perm[np.repeat(np.arange(renumbered.n), np.diff(renumbered.ptr))]
    keys_sorted = np.sort(old_rows * len(pos) + perm[renumbered.idx])
    np.testing.assert_array_equal(keys_sorted, pair_keys(nl))
    assert inv[perm[7]] == 7
    assert spatial_order(np.zeros((0, 2)), 0.1).shape == (0,)


def test_pair_cache_blocked_fill_matches_one_block(monkeypatch):
    """The kernel and gradient pass runs in blocks of ``_BLOCK`` pairs with a block-sized dW/dr
    scratch; blocks that split rows (here 97 pairs, a prime, against ~50 pairs a row) must give
    the same bits as one block, and ``dwdr`` (evaluated on access) the kernel's derivative."""
    import porescale.pairs as pairs_mod

    rng = np.random.default_rng(5)
    kernel, h = WendlandC2(), 0.03
    pos = rng.uniform(0, 1, (1500, 2))
    nl = build_neighbours(pos, kernel.support_radius(h))
    one = PairCache.build(pos, nl, kernel, h)
    assert one.npairs < pairs_mod._BLOCK
    monkeypatch.setattr(pairs_mod, "_BLOCK", 97)
    blocked = PairCache.build(pos, nl, kernel, h)
    np.testing.assert_array_equal(blocked.w, one.w)
    np.testing.assert_array_equal(blocked.grad_w, one.grad_w)
    np.testing.assert_array_equal(blocked.dwdr, kernel.dwdr(one.r, h))
