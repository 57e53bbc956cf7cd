"""Bonet–Lok corrected kernel and gradient (Kunz Eq. 13-16).

A linear field is reproduced exactly by the corrected gradient by construction (L_i M_i = I), so
the only error is floating-point round-off: with O(60) terms of size O(1/h) and coordinates of
O(1) the sums carry ~1e-14 relative error; 1e-10 (the issue's tolerance) is far above round-off
but far below any discretisation error (the uncorrected gradient misses by O(1) at a truncated
support, checked below so the test can fail).
"""

import numpy as np
import pytest

from porescale.builtin.kernels.standard import WendlandC2
from _correction_oracles import gradient_difference, gradient_sum
from porescale.correction import correct
from porescale.geometry import jittered, square_lattice
from porescale.neighbours import build_neighbours
from porescale.pairs import PairCache


def _setup(points, h, kernel=None):
    kernel = kernel or WendlandC2()
    lo = points.min(axis=0) - 1.0
    hi = points.max(axis=0) + 1.0
    nl = build_neighbours(points, kernel.support_radius(h), lo, hi, (False, False))
    pairs = PairCache.build(points, nl, kernel, h, lo, hi, (False, False))
    return pairs


def _free_block(seed=1, jitter=0.2):
    """A jittered block with four free edges: truncated support on the boundary rows."""
    dx = 1.0
    pts = jittered(square_lattice((0, 0), (16, 12), dx), dx, jitter, seed)
    return pts, dx


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_linear_field_gradient_exact_with_truncated_support(seed):
    pts, dx = _free_block(seed)
    h = 2.1 * dx
    pairs = _setup(pts, h)
    vol = np.full(len(pts), dx * dx)
    res = correct(pairs, vol, order=1, min_singular=1e-3)
    assert res.n_fallback == 0
    g = np.array([0.7, -1.3])
    phi = 3.0 + pts @ g
    out = np.empty((len(pts), 2))
    gradient_difference(pairs.ptr, pairs.idx, res.grad, vol, phi, out)
    assert np.max(np.abs(out - g)) < 1e-10
    gradient_sum(pairs.ptr, pairs.idx, res.grad, vol, phi, out)
    assert np.max(np.abs(out - g)) < 1e-10
    # constant field: gradient zero in the sum form (sum_j V_j grad~W~_ij = 0)
    gradient_sum(pairs.ptr, pairs.idx, res.grad, vol, np.ones(len(pts)), out)
    assert np.max(np.abs(out)) < 1e-10
    # ... while the plain gradient is badly wrong on the edge (so the test can fail)
    gradient_sum(pairs.ptr, pairs.idx, pairs.grad_w, vol, phi, out)
    assert np.max(np.abs(out - g)) > 0.1


def test_shepard_reproduces_constants_and_kernel_partition():
    pts, dx = _free_block(4)
    h = 2.1 * dx
    pairs = _setup(pts, h)
    vol = np.full(len(pts), dx * dx)
    res = correct(pairs, vol, order=0)
    # sum_j V_j W~_ij = 1 and sum_j V_j grad W~_ij = 0 on every particle, edge included
    n = len(pts)
    rows = np.repeat(np.arange(n), np.diff(pairs.ptr))
    s = np.bincount(rows, weights=vol[pairs.idx] * res.w, minlength=n)
    gx = np.bincount(rows, weights=vol[pairs.idx] * res.grad[:, 0], minlength=n)
    gy = np.bincount(rows, weights=vol[pairs.idx] * res.grad[:, 1], minlength=n)
    np.testing.assert_allclose(s, 1.0, atol=1e-12)
    assert np.max(np.abs(gx)) < 1e-10 and np.max(np.abs(gy)) < 1e-10


def test_transposed_matrix_would_fail_on_jittered_set():
    """On a jittered set M_i is not symmetric; a transposed L would not reproduce linear fields.
    Guard against the index-order pitfall of MODELS-REFERENCE section 2."""
    pts, dx = _free_block(5, jitter=0.3)
    pairs = _setup(pts, 2.1 * dx)
    vol = np.full(len(pts), dx * dx)
    res = correct(pairs, vol, order=1)
    L = res.matrix
    asym = np.max(np.abs(L[:, 0, 1] - L[:, 1, 0]))
    assert asym > 1e-3  # the test set is able to tell M from M^T


def test_near_singular_matrix_falls_back_without_nan():
    """A collinear filament (one particle thick) and an isolated pair: M_i is singular.
    The correction must fall back (counted) and produce finite values only."""
    dx = 1.0
    line = np.column_stack([np.arange(12.0), np.zeros(12)])
    pair = np.array([[40.0, 40.0], [40.5, 40.0]])
    lone = np.array([[80.0, 80.0]])
    pts = np.vstack([line, pair, lone])
    pairs = _setup(pts, 2.1 * dx)
    vol = np.full(len(pts), dx * dx)
    res = correct(pairs, vol, order=1)
    assert res.n_fallback == len(pts)
    assert np.all(np.isfinite(res.grad)) and np.all(np.isfinite(res.w)) and np.all(np.isfinite(res.matrix))
    np.testing.assert_array_equal(res.matrix[res.fallback], np.eye(2)[None].repeat(res.n_fallback, 0))


def test_include_mask_restricts_neighbour_set():
    """Built over a subset (e.g. fluid only), the correction is exact for sums over that subset."""
    pts, dx = _free_block(6)
    pairs = _setup(pts, 2.1 * dx)
    vol = np.full(len(pts), dx * dx)
    include = pts[:, 0] < 9.0  # a 'wall' on the right is excluded
    res = correct(pairs, vol, order=1, include=include, min_singular=1e-3)
    g = np.array([-0.4, 2.0])
    phi = pts @ g
    out = np.empty((len(pts), 2))
    gradient_difference(pairs.ptr, pairs.idx, res.grad, vol, phi, out)
    ok = include & ~res.fallback
    assert ok.sum() > 0.4 * len(pts)
    assert np.max(np.abs(out[ok] - g)) < 1e-10


def test_fused_bonet_lok_equals_the_two_passes():
    """``correct(order=1)`` runs the fused kernel; it must give the Shepard pass followed by the
    first-order pass (Eq. 13-16) to round-off (1e-12 relative: the fused form sums the matrix
    from two sums instead of the Shepard gradients, a reassociation of O(60) terms), with a
    partial ``include`` mask and rows that fall back."""
    from _correction_oracles import first_order_correction
    from porescale.correction import shepard_kernel

    pts, dx = _free_block(4, jitter=0.3)
    pts = np.vstack([pts, [[60.0, 60.0], [60.4, 60.0]]])  # an isolated pair: singular M
    pairs = _setup(pts, 2.1 * dx)
    vol = np.linspace(0.8, 1.2, len(pts)) * dx * dx
    include = pts[:, 1] > 2.5
    res = correct(pairs, vol, order=1, include=include, min_singular=0.1)
    n = len(pts)
    g2, s2 = np.empty_like(pairs.grad_w), np.empty(n)
    shepard_kernel(pairs.ptr, pairs.idx, pairs.w, pairs.grad_w, vol, include, g2, s2, np.ones(n, dtype=bool))
    inv = np.divide(1.0, s2, out=np.zeros(n), where=s2 > 0)
    w2 = np.where(include[pairs.idx], pairs.w * np.repeat(inv, np.diff(pairs.ptr)), 0.0)
    m2, fb2 = np.empty((n, 2, 2)), np.empty(n, dtype=np.bool_)
    first_order_correction(pairs.ptr, pairs.idx, pairs.rij, vol, include, 0.1, g2, m2, fb2)
    assert 0 < res.n_fallback < n
    np.testing.assert_array_equal(res.fallback, fb2)
    np.testing.assert_allclose(res.shepard, s2, rtol=1e-13, atol=0)
    np.testing.assert_allclose(res.w, w2, rtol=1e-13, atol=0)
    scale = np.abs(g2).max()
    np.testing.assert_allclose(res.grad, g2, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(res.matrix, m2, rtol=0, atol=1e-12 * np.abs(m2).max())


def test_gradient_over_of_each_correction():
    """``CorrectionBase.gradient_over`` (the colour gradient next to walls, Kunz Fig. 3b): ``none``
    keeps the plain gradient, ``shepard`` is the order-0 correction over the included neighbours,
    ``bonet_lok`` the order-1 correction with its own ``min_singular`` (default 0.1: the values the
    colour gradient had before it asked the correction), bit for bit."""
    from types import SimpleNamespace

    from porescale.builtin.corrections.standard import BonetLokCorrection, NoCorrection, ShepardCorrection

    pts, dx = _free_block(7)
    pairs = _setup(pts, 2.1 * dx)
    vol = np.full(len(pts), dx * dx)
    particles = SimpleNamespace(volume=vol)
    include = pts[:, 0] < 9.0
    none = NoCorrection()
    none.apply(particles, pairs, {})
    assert none.gradient_over(particles, pairs, include) is pairs.grad_w
    assert not NoCorrection.capabilities.corrects_kernel and BonetLokCorrection.capabilities.corrects_kernel
    np.testing.assert_array_equal(ShepardCorrection().gradient_over(particles, pairs, include),
                                  correct(pairs, vol, order=0, include=include).grad)
    np.testing.assert_array_equal(BonetLokCorrection().gradient_over(particles, pairs, include),
                                  correct(pairs, vol, order=1, include=include).grad)
    strict = BonetLokCorrection({"min_singular": 0.5}).gradient_over(particles, pairs, include)
    np.testing.assert_array_equal(strict, correct(pairs, vol, order=1, include=include, min_singular=0.5).grad)


def test_colour_gradient_on_the_band_gives_the_full_colour_normal_and_curvature(tmp_path):
    """The colour gradient next to walls is computed on the colour band only (fluid particles with
    a fluid neighbour of the other colour); every colour sum sum_j V_j (c_j - c_i) grad_ij vanishes
    off the band, so the colour normal (Eq. 9) and the Kunz-form curvature (which reads this
    gradient) must equal those of the full pass to the last bit, on a wall drop after a few steps
    (jittered by the flow).  The band must be a strict subset of the fluid, or nothing is left out."""
    from pathlib import Path

    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.interface_fields import colour, colour_band, colour_normal

    cfg = Path(__file__).resolve().parents[1] / "configs" / "two_phase" / "wall_drop.yaml"
    sim = Simulation(load_config(cfg, ["time.max_steps=5", "models.params.csf.curvature=kunz"]), out_dir=tmp_path)
    sim.run()
    p = sim.particles
    fluid = p.fluid_mask
    band = np.empty(p.count, dtype=np.bool_)
    colour_band(sim.pairs.ptr, sim.pairs.idx, colour(p), fluid, band)
    assert 0 < band.sum() < 0.5 * fluid.sum()
    full = sim.correction.gradient_over(p, sim.pairs, include=fluid)
    part = sim.correction.gradient_over(p, sim.pairs, include=fluid, rows=band)
    np.testing.assert_array_equal(part[np.repeat(band, np.diff(sim.pairs.ptr))],
                                  full[np.repeat(band, np.diff(sim.pairs.ptr))])
    out = {}
    for name, g in (("full", full), ("band", part)):
        out[name] = np.empty((p.count, 2))
        colour_normal(sim.pairs.ptr, sim.pairs.idx, g, p.volume, colour(p), fluid, p.real_fluid_mask, out[name])
    np.testing.assert_array_equal(out["band"], out["full"])
    st = sim.selected("surface_tension")[0]
    kappa_band = st.interface_state(sim)[3]
    sim.fields["colour_gradient"] = full
    kappa_full = st.interface_state(sim)[3]
    np.testing.assert_array_equal(kappa_band, kappa_full)


@pytest.mark.parametrize("name", ["shepard", "bonet_lok"])
def test_correction_writes_into_the_pair_cache_buffer(name):
    """``apply`` writes ``grad_corr`` into the pair cache's one corrected-gradient buffer (no fresh
    pages a step): the same memory after a refill at moved positions, the values of a fresh
    ``correct`` there, and ``w_corr`` (made when read) the Shepard kernel W_ij / S_i (Eq. 13)."""
    from porescale.builtin.corrections.standard import BonetLokCorrection, ShepardCorrection

    pts, dx = _free_block(4)
    pairs = _setup(pts, 2.1 * dx)
    vol = np.full(len(pts), dx * dx)
    model = {"shepard": ShepardCorrection, "bonet_lok": BonetLokCorrection}[name]()
    order = 0 if name == "shepard" else 1

    class _P:
        volume = vol

    model.apply(_P, pairs, {})
    first = pairs.grad_corr
    moved = pts + np.random.default_rng(0).uniform(-0.05, 0.05, pts.shape)
    pairs.refill(moved)
    assert pairs.grad_corr is pairs.grad_w
    model.apply(_P, pairs, {})
    assert np.shares_memory(pairs.grad_corr, first)
    ref = correct(pairs, vol, order=order)
    np.testing.assert_array_equal(pairs.grad_corr, ref.grad)
    s = np.repeat(ref.shepard, np.diff(pairs.ptr))
    np.testing.assert_allclose(pairs.w_corr, pairs.w / s, rtol=1e-15, atol=0)


def test_sparse_zeros_is_zeros_and_leaves_numpy_as_it_was():
    """``sparse_zeros`` (the band-restricted corrections' outputs) gives zeros of the shape and
    dtype asked, and gives numpy's huge-page setting back as it found it."""
    from porescale.correction import sparse_zeros

    toggle = getattr(getattr(np, "_core", None), "multiarray", None)
    toggle = getattr(toggle, "_set_madvise_hugepage", None)
    before = toggle(True) if toggle is not None else None
    try:
        a = sparse_zeros((1 << 20, 2))
        b = sparse_zeros(7, dtype=np.bool_)
        assert a.shape == (1 << 20, 2) and a.dtype == np.float64 and not a.any()
        assert b.dtype == np.bool_ and not b.any()
        if toggle is not None:
            assert toggle(True) is True  # still on after the calls
    finally:
        if toggle is not None:
            toggle(before)
