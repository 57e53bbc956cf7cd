"""PPE assembly (Kunz Eq. 18, ghosts Eq. 22), the Eq. 19 / Eq. 6 operators and the solver plugins.

Tolerances (all measured here, h/dx = 2.1, Wendland C2, jitter = uniform +-0.1 dx per coordinate):

* (a) Laplacian of p = x^2 + y^2 (exact 4/rho).  On the perfect lattice every interior particle
  gives 0.9849 * 4/rho: the lattice sum of the kernel's second moment differs from the integral
  (and eta^2 = 0.01 h^2 lowers every term slightly); 1.5 % is the whole error, so the lattice test
  uses 2.5 %.  On a jittered lattice K-18 is not first-order consistent: a linear field
  g.x gives a residual ``sum_j a_ij g.r_ij`` of measured max 0.031-0.041 |g| 4/(rho h) (8 seeds),
  so the result for x^2 + y^2 depends on the origin through ``grad p = 2 x_i``.  The test splits
  the two: the linear-field residual must stay below 0.07 |g| 4/(rho h) (it is 1e-15 on the
  lattice, where the test asks for 1e-12), and the quadratic result minus that linear part
  (``L(x^2+y^2)_i - 2 x_i . L(x)_i``, the intrinsic second-moment error) must be within 8 % of
  4/rho per particle (measured max 3.5-4.6 %) and within 3 % on average (measured 0.978-0.991).
  A factor-2 or sign error in a_ij, or a wrong eta, fails these.
* (c) Dirichlet problem p = x^2 - y^2 (harmonic) on [-0.5, 0.5]^2, boundary layers of width 2h
  fixed at the exact values.  The error is the discretisation error of the jittered K-18
  (6 seeds: max |p - p_exact| 1.6-2.6e-3 at dx = 1/24 and 1.1-1.3e-3 at dx = 1/72, p in
  [-0.25, 0.25]; RMS 5.1-9.2e-4 -> 2.7-2.9e-4, ratio 0.31-0.53 for 3x refinement).  It is zero
  on the perfect lattice (x^2 - y^2 is then discretely harmonic by symmetry), hence the jitter;
  it decreases slowly because the consistency error is noise-like (~ jitter) and is smoothed by
  the inverse Laplacian.  Every solver, run to tol = 1e-10, must agree with the direct solution
  to 1e-7 (far below the discretisation error) and stay below 4e-3 (1.5x the largest measured
  error); the RMS error must drop by at least 0.7x from dx = 1/24 to 1/72.
* (d) divergence / pressure force with the first-order corrected gradient: exact for linear
  fields by construction (L_i M_i = I), so only round-off (1e-10 as in test_correction).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from porescale.builtin.kernels.standard import WendlandC2
from porescale.builtin.pressure_solvers.amg_bicgstab import Pyamg, PyamgBicgstab
from porescale.builtin.pressure_solvers.direct import Direct
from porescale.builtin.pressure_solvers.ilu_bicgstab import IluBicgstab
from porescale.correction import correct
from porescale.geometry import jittered, square_lattice
from porescale.neighbours import build_neighbours
from porescale.pairs import PairCache
from porescale.projection.ppe_matrix import (GhostPairs, SingularMatrixError, apply_laplacian, assemble_ppe, divergence,
                           ghost_coefficients, matrix_diagonal, pressure_gradient_force)
from porescale.registry import get_registry

RHO = 1000.0
KERNEL = WendlandC2()
SOLVERS = ["pyamg_bicgstab", "pyamg", "direct", "ilu_bicgstab"]


def _pairs(points, h, lo, hi, periodic=(False, False)):
    nl = build_neighbours(points, KERNEL.support_radius(h), lo, hi, periodic)
    return PairCache.build(points, nl, KERNEL, h, lo, hi, periodic)


def _block(m, jitter=0.1, seed=0, side=1.0):
    """m x m jittered lattice on [-side/2, side/2]^2; returns points, pairs, dx, h, interior mask."""
    dx = side / m
    lattice = square_lattice((-side / 2, -side / 2), (side / 2, side / 2), dx)
    pts = jittered(lattice, dx, jitter, seed) if jitter else lattice
    h = 2.1 * dx
    pairs = _pairs(pts, h, (-side, -side), (side, side))
    # interior = lattice site farther than 2h from the block edge (same count for every seed)
    edge = np.min(np.minimum(lattice + side / 2, side / 2 - lattice), axis=1)
    return pts, pairs, dx, h, edge > 2.0 * h


# ---------------------------------------------------------------------------------------------
# (a) consistency of the assembled Laplacian
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 3])
def test_laplacian_of_quadratic_and_linear_fields_jittered(seed):
    pts, pairs, dx, h, inner = _block(24, 0.1, seed)
    sysm = assemble_ppe(pairs, dx * dx, RHO, h)      # closed block: no pin here
    A = sysm.matrix
    assert sysm.rows.tolist() == list(range(len(pts)))
    quad = -(A @ (pts ** 2).sum(axis=1)) * RHO / 4.0        # A is -L
    lx, ly = -(A @ pts[:, 0]), -(A @ pts[:, 1])
    # the matrix is the matrix-free Eq. 18 operator
    np.testing.assert_allclose(-(A @ pts[:, 0]), apply_laplacian(pairs, dx * dx, RHO, pts[:, 0]), atol=1e-13 * A.diagonal().max())
    lin_scale = 4.0 / (RHO * h)
    assert np.max(np.hypot(lx, ly)[inner]) < 0.07 * lin_scale
    intrinsic = quad - 2.0 * (pts[:, 0] * lx + pts[:, 1] * ly) * RHO / 4.0
    assert np.max(np.abs(intrinsic[inner] - 1.0)) < 0.08
    assert abs(np.mean(quad[inner]) - 1.0) < 0.03
    # ... whereas a truncated support at the edge is wrong by O(1) (so "interior" matters)
    assert np.max(np.abs(quad[~inner] - 1.0)) > 0.3


def test_laplacian_on_perfect_lattice():
    pts, pairs, dx, h, inner = _block(24, jitter=0.0)
    A = assemble_ppe(pairs, dx * dx, RHO, h).matrix
    quad = -(A @ (pts ** 2).sum(axis=1)) * RHO / 4.0
    assert np.max(np.abs(quad[inner] - 1.0)) < 0.025
    g = np.array([0.6, -0.8])
    assert np.max(np.abs((A @ (pts @ g + 3.0))[inner])) < 1e-12 * 4.0 / (RHO * h)


def test_matrix_structure_sign_and_canonical_csr():
    pts, pairs, dx, h, inner = _block(16, 0.1, 2)
    A = assemble_ppe(pairs, dx * dx, RHO, h).matrix
    assert isinstance(A, sp.csr_matrix) and A.has_canonical_format
    A.check_format(full_check=True)
    d = A.diagonal()
    off = A - sp.diags(d)
    assert np.all(d > 0) and off.max() <= 0.0                       # M-matrix for plain gradients
    np.testing.assert_allclose(A @ np.ones(A.shape[0]), 0.0, atol=1e-12 * d.max())  # closed: rows sum to 0
    # no self pair, no explicit zeros, one entry per neighbour pair with a nonzero coefficient
    assert np.all(A.data != 0.0)
    n_nb = pairs.npairs - len(pts)                                 # neighbours without self pairs
    assert A.nnz == n_nb + len(pts)


# ---------------------------------------------------------------------------------------------
# (b) symmetry
# ---------------------------------------------------------------------------------------------
def test_matrix_symmetric_with_plain_gradient_and_not_with_corrected():
    pts, pairs, dx, h, inner = _block(20, 0.15, 4)
    n = len(pts)
    rho = np.where(pts[:, 0] > 0.0, RHO, 1.0)                      # a density jump keeps symmetry
    A = assemble_ppe(pairs, dx * dx, rho, h).matrix
    assert abs(A - A.T).max() <= 1e-14 * abs(A).max()
    res = correct(pairs, np.full(n, dx * dx), order=1)
    pairs.grad_corr = res.grad
    Ac = assemble_ppe(pairs, dx * dx, rho, h, use_corrected=True).matrix
    assert abs(Ac - Ac.T).max() > 1e-3 * abs(Ac).max()


# ---------------------------------------------------------------------------------------------
# (c) manufactured Dirichlet problem, every solver
# ---------------------------------------------------------------------------------------------
def _dirichlet_problem(m, seed=1):
    pts, pairs, dx, h, inner = _block(m, 0.1, seed)
    exact = pts[:, 0] ** 2 - pts[:, 1] ** 2
    sysm = assemble_ppe(pairs, dx * dx, RHO, h, unknown=inner, p_fixed=exact)
    return pts, exact, sysm


def test_dirichlet_problem_all_solvers_and_convergence():
    pts, exact, sysm = _dirichlet_problem(24)
    assert sysm.has_dirichlet and not sysm.floating_components()
    b = sysm.rhs(np.zeros(len(pts)))                               # harmonic: zero source
    reg = get_registry()
    sols = {}
    for name in SOLVERS:
        solver = reg.create("pressure_solver", name, {"tol": 1e-10})
        res = solver.solve(sysm.matrix, b)
        assert res.converged and res.residual <= 1e-10, name
        p = sysm.pressure(res.x)
        np.testing.assert_array_equal(p[~np.isin(np.arange(len(pts)), sysm.rows)], exact[~np.isin(np.arange(len(pts)), sysm.rows)])
        sols[name] = p
        assert np.max(np.abs(p - exact)) < 4e-3, name
    for name in SOLVERS:
        assert np.max(np.abs(sols[name] - sols["direct"])) < 1e-7, name
    err_coarse = np.sqrt(np.mean((sols["direct"] - exact)[sysm.rows] ** 2))
    pts2, exact2, sys2 = _dirichlet_problem(72)
    res2 = PyamgBicgstab({"tol": 1e-10}).solve(sys2.matrix, sys2.rhs(np.zeros(len(pts2))))
    assert res2.converged
    err_fine = np.sqrt(np.mean((sys2.pressure(res2.x) - exact2)[sys2.rows] ** 2))
    assert err_fine < 0.7 * err_coarse, (err_coarse, err_fine)


def test_ghost_elimination_matches_explicit_ghost_particles():
    """Eq. 22 elimination == the Laplacian over real + ghost particles with p_j' = 2 p_w - p_j.

    Open plane x = 0 (fluid at x > 0) with p_w = 0.7; a fixed strip at the top (unknown=False)
    exercises fixed columns and ghosts whose mirror particle is fixed.
    """
    dx = 0.05
    pts = jittered(square_lattice((0.0, 0.0), (1.0, 0.6), dx), dx, 0.1, 7)
    h = 2.1 * dx
    n = len(pts)
    near = np.flatnonzero(pts[:, 0] < KERNEL.support_radius(h))
    ghosts = pts[near] * np.array([-1.0, 1.0])
    allpts = np.vstack([pts, ghosts])
    pairs_all = _pairs(allpts, h, (-1.0, -1.0), (2.0, 2.0))
    vol = np.full(len(allpts), dx * dx)
    rho = np.where(allpts[:, 1] > 0.3, RHO, 2.0 * RHO)
    rho[n:] = rho[near]
    rng = np.random.default_rng(0)
    p = rng.normal(size=n)
    p_w = 0.7
    p_all = np.concatenate([p, 2.0 * p_w - p[near]])
    ref = apply_laplacian(pairs_all, vol, rho, p_all)[:n]
    # real-only pair cache + ghost pairs taken from the explicit cache
    pairs = _pairs(pts, h, (-1.0, -1.0), (2.0, 2.0))
    rows = np.repeat(np.arange(len(allpts)), np.diff(pairs_all.ptr))
    sel = (rows < n) & (pairs_all.idx >= n)
    gi, gj = rows[sel], pairs_all.idx[sel]
    coef = ghost_coefficients(pairs_all.rij[sel], pairs_all.grad_w[sel], vol[gj], rho[gi], rho[gj], h)
    gh = GhostPairs(row=gi, mirror=near[gj - n], coef=coef, p_wall=p_w)
    unknown = pts[:, 1] < 0.5
    sysm = assemble_ppe(pairs, vol[:n], rho[:n], h, unknown=unknown, p_fixed=p, ghosts=gh)
    assert sysm.has_dirichlet
    lhs = sysm.rhs_offset - sysm.matrix @ p[sysm.rows]           # = b_i = L(p)_i at the rows
    np.testing.assert_allclose(lhs, ref[sysm.rows], rtol=0, atol=1e-10 * np.abs(ref).max())
    # reflection is an isometry: the uncorrected matrix with ghosts stays symmetric when all real
    # particles are unknowns and the density is uniform
    coef_uniform = ghost_coefficients(pairs_all.rij[sel], pairs_all.grad_w[sel], dx * dx, RHO, RHO, h)
    sym = assemble_ppe(pairs, dx * dx, RHO, h, ghosts=GhostPairs(gi, near[gj - n], coef_uniform, p_w)).matrix
    assert abs(sym - sym.T).max() <= 1e-13 * abs(sym).max()
    # the schemes' unsorted layout (column_order="pairs") is the same matrix with the same known
    # part, its diagonal first in every row, and every solver accepts it
    for use_corr in (False, True):
        ref_sys = assemble_ppe(pairs, vol[:n], rho[:n], h, unknown=unknown, p_fixed=p, ghosts=gh,
                               use_corrected=use_corr)
        un = assemble_ppe(pairs, vol[:n], rho[:n], h, unknown=unknown, p_fixed=p, ghosts=gh,
                          use_corrected=use_corr, column_order="pairs")
        A = un.matrix
        assert not A.has_sorted_indices
        assert np.all(A.indices[A.indptr[:-1]] == np.arange(A.shape[0]))       # diagonal first
        S = A.sorted_indices()
        S.check_format(full_check=True)                                          # no duplicates
        assert abs(S - ref_sys.matrix).max() <= 1e-12 * abs(S).max()
        np.testing.assert_allclose(un.rhs_offset, ref_sys.rhs_offset, rtol=1e-12, atol=0)
        np.testing.assert_allclose(matrix_diagonal(A), ref_sys.matrix.diagonal(), rtol=1e-14)
        b = un.rhs(np.random.default_rng(1).normal(size=n))
        x_ref = Direct().solve(ref_sys.matrix, b).x
        for cls in (Direct, PyamgBicgstab, IluBicgstab):
            solver = cls(cls.Params(tol=1e-10))
            res = solver.solve(A, b)
            assert res.converged
            np.testing.assert_allclose(res.x, x_ref, rtol=0, atol=1e-7 * np.abs(x_ref).max())


# ---------------------------------------------------------------------------------------------
# (d) divergence (Eq. 19) and pressure force (Eq. 6) with the corrected gradient
# ---------------------------------------------------------------------------------------------
def test_divergence_and_pressure_force_exact_for_linear_fields_with_corrected_gradient():
    pts, pairs, dx, h, inner = _block(16, 0.2, 5)
    n = len(pts)
    vol = np.full(n, dx * dx)
    res = correct(pairs, vol, order=1)
    assert res.n_fallback == 0
    pairs.grad_corr = res.grad
    G = np.array([[0.3, -1.1], [0.8, 0.5]])
    vel = pts @ G.T + np.array([2.0, -1.0])
    div = divergence(pairs, vol, vel, use_corrected=True)
    assert np.max(np.abs(div - np.trace(G))) < 1e-10              # everywhere, edge included
    assert np.max(np.abs(divergence(pairs, vol, vel)[~inner] - np.trace(G))) > 0.1  # plain: wrong at the edge
    g = np.array([1.5, -0.4])
    p = 10.0 + pts @ g
    rho = np.where(pts[:, 0] > 0, RHO, 500.0)
    acc = pressure_gradient_force(pairs, vol, rho, p, use_corrected=True)
    np.testing.assert_allclose(acc, -g[None, :] / rho[:, None], rtol=0, atol=1e-10 / 500.0)


# ---------------------------------------------------------------------------------------------
# (e) solver reporting
# ---------------------------------------------------------------------------------------------
def test_solver_reports_and_non_convergence():
    pts, exact, sysm = _dirichlet_problem(24)
    b = sysm.rhs(np.zeros(len(pts)))
    for cls in (PyamgBicgstab, Pyamg, IluBicgstab, Direct):
        res = cls({"tol": 1e-9}).solve(sysm.matrix, b)
        assert res.converged and res.iterations >= 1 and 0.0 <= res.residual <= 1e-9
        assert res.setup_time > 0.0 and res.solve_time >= 0.0 and res.reused_hierarchy is False
        r = np.linalg.norm(b - sysm.matrix @ res.x) / np.linalg.norm(b)
        assert res.residual == pytest.approx(r, rel=1e-6, abs=1e-16)
    for cls in (PyamgBicgstab, Pyamg, IluBicgstab):
        res = cls({"tol": 1e-14, "maxiter": 1}).solve(sysm.matrix, b)
        assert res.converged is False and res.iterations == 1 and res.residual > 1e-14
        assert np.all(np.isfinite(res.x))
    # zero right-hand side: zero solution, nothing to do
    res = PyamgBicgstab().solve(sysm.matrix, np.zeros(sysm.nrows))
    assert res.converged and res.iterations == 0 and not res.x.any()


def test_hierarchy_reuse_and_warm_start():
    pts, exact, sysm = _dirichlet_problem(40)
    rng = np.random.default_rng(3)
    b = sysm.rhs(rng.normal(size=len(pts)))
    solver = PyamgBicgstab({"tol": 1e-8})
    cold = solver.solve(sysm.matrix, b)
    assert cold.converged and not cold.reused_hierarchy
    b2 = b * (1.0 + 1e-3 * rng.normal(size=b.shape))
    warm = solver.solve(sysm.matrix, b2, x0=cold.x)
    assert warm.converged and warm.reused_hierarchy and warm.setup_time == 0.0
    assert warm.iterations < cold.iterations
    # a new pattern (another particle set of the same size) rebuilds under "same_pattern" ...
    pts3, exact3, sys3 = _dirichlet_problem(40, seed=9)
    other = sys3.matrix
    assert other.shape == sysm.matrix.shape
    res = solver.solve(other, b)
    assert res.converged and not res.reused_hierarchy
    # ... and is reused as a preconditioner under "same_shape"
    s2 = PyamgBicgstab({"tol": 1e-8, "reuse": "same_shape"})
    s2.solve(sysm.matrix, b)
    res = s2.solve(other, b)
    assert res.converged and res.reused_hierarchy
    # a reused hierarchy that cannot converge is rebuilt at once
    s3 = Pyamg({"tol": 1e-8, "reuse": "same_shape", "maxiter": 60})
    s3.solve(sysm.matrix, b)
    rescaled = sp.csr_matrix(sysm.matrix * 1e-3)   # the old coarse levels now correct 1000x too little
    res = s3.solve(rescaled, b)
    assert res.converged and not res.reused_hierarchy
    # the direct solver keeps its factors for an identical matrix only
    d = Direct()
    d.solve(sysm.matrix, b)
    assert d.solve(sysm.matrix, b2).reused_hierarchy
    assert not d.solve(other, b2).reused_hierarchy


def test_direct_singular_matrix_raises():
    A = sp.csr_matrix(np.array([[1.0, 1.0], [1.0, 1.0]]))
    with pytest.raises(SingularMatrixError) as exc:
        Direct().solve(A, np.array([1.0, 0.0]))
    assert "singular" in str(exc.value)


# ---------------------------------------------------------------------------------------------
# (f) closed / periodic system: gauge fix
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SOLVERS)
def test_periodic_pure_neumann_system_zero_mean(name):
    """The projection's gauge (``porescale.projection.gauge``) on a periodic jittered block: the
    assembled matrix is singular (A 1 = 0); with the compatible source, the pinned row and the mean
    removed, every solver gives the zero-mean pressure whose Laplacian is the projected source in
    every row, the pinned one included (V is the left null vector for plain gradients, so the
    pinned row's equation follows from the others; tolerance: solver tol 1e-10 times |src|)."""
    from porescale.projection import gauge

    m = 32
    dx = 1.0 / m
    pts = jittered(square_lattice((0.0, 0.0), (1.0, 1.0), dx), dx, 0.1, 11) % 1.0
    h = 2.1 * dx
    pairs = _pairs(pts, h, (0.0, 0.0), (1.0, 1.0), (True, True))
    n = len(pts)
    vol = np.full(n, dx * dx)
    sysm = assemble_ppe(pairs, vol, RHO, h)
    assert not sysm.has_dirichlet and len(sysm.floating_components()) == 1
    assert np.abs(sysm.matrix @ np.ones(n)).max() < 1e-10 * sysm.matrix.diagonal().max()
    rng = np.random.default_rng(5)
    src = 1.0 + rng.normal(size=n)                                 # deliberately incompatible (mean 1)
    gauge.compatible_source(src, slice(None), vol)
    k = gauge.pin_first(sysm, np.ones(n, dtype=bool))
    rhs = sysm.rhs(src)
    rhs[k] = 0.0
    res = get_registry().create("pressure_solver", name, {"tol": 1e-10}).solve(sysm.matrix, rhs)
    assert res.converged
    p = sysm.pressure(res.x)
    gauge.remove_mean(p, slice(None), slice(None), vol)
    assert abs(p.mean()) < 1e-12 * np.abs(p).max()
    lap = apply_laplacian(pairs, vol, RHO, p)
    np.testing.assert_allclose(lap, src, rtol=0, atol=1e-7 * np.abs(src).max())


def test_wall_pair_density_gives_each_fluid_its_single_phase_wall():
    """``wall_pair_density`` (NaN at the walls): in a fluid-wall pair the wall takes the fluid
    particle's density.  On a jittered block whose bottom rows are 'wall' (density 1800) under two
    fluids (1000 left, 1800 right), every fluid row of the Eq. 18 matrix and of the pair-density
    pressure force equals the one built with the walls at that row's own density, to round-off
    (the pair mean (rho + rho) / 2 is exact); fluid-fluid pairs are bitwise unchanged."""
    from porescale.projection.ppe_matrix import pressure_gradient_force, wall_pair_density

    pts, pairs, dx, h, _ = _block(14, jitter=0.1, seed=2)
    solid = pts[:, 1] < -0.5 + 3 * dx
    rho = np.where(pts[:, 0] < 0.0, 1000.0, 1800.0)
    rho[solid] = 1800.0
    vol = np.full(len(pts), dx * dx)
    nan_rho = wall_pair_density(rho, solid)
    A = assemble_ppe(pairs, vol, nan_rho, h).matrix.tocsr()
    p = 1.0 + pts[:, 0] ** 2 + 0.3 * pts[:, 1]
    f = pressure_gradient_force(pairs, vol, nan_rho, p, use_corrected=False, form="pair_density")
    for own in (1000.0, 1800.0):
        r = rho.copy()
        r[solid] = own
        B = assemble_ppe(pairs, vol, r, h).matrix.tocsr()
        g = pressure_gradient_force(pairs, vol, r, p, use_corrected=False, form="pair_density")
        rows = np.flatnonzero(~solid & (rho == own))
        assert np.allclose(A[rows].toarray(), B[rows].toarray(), rtol=1e-14, atol=0.0)
        assert np.allclose(f[rows], g[rows], rtol=1e-13, atol=1e-13 * np.abs(g[rows]).max())
    # where a row has no wall neighbour both arrays give the same numbers exactly
    B = assemble_ppe(pairs, vol, rho, h).matrix.tocsr()
    far = np.flatnonzero(pts[:, 1] > -0.5 + 3 * dx + 2.2 * h)
    assert (A[far] != B[far]).nnz == 0
    # and with the wall at the other fluid's density the rows differ (the effect is real)
    r = rho.copy()
    r[solid] = 1800.0
    B = assemble_ppe(pairs, vol, r, h).matrix.tocsr()
    near_water = np.flatnonzero(~solid & (rho == 1000.0) & (pts[:, 1] < -0.5 + 3 * dx + h))
    assert np.abs(A[near_water] - B[near_water]).max() > 1e-3 * np.abs(B[near_water]).max()


def test_direct_fallback_when_the_iterative_solve_misses_its_tolerance():
    """``fallback: direct``: with maxiter = 1 and tol = 1e-12 BiCGStab cannot converge; the solve
    is then redone by sparse LU, whose residual (~1e-15 on this well-conditioned Dirichlet
    problem) meets the tolerance, and the result says so.  Without the fallback the same call
    reports non-convergence."""
    pts, _, sysm = _dirichlet_problem(16)
    A, b = sysm.matrix, sysm.rhs(np.zeros(len(pts)))
    strict = {"tol": 1e-12, "maxiter": 1}
    plain = PyamgBicgstab(strict).solve(A, b)
    assert not plain.converged and not plain.fallback
    res = PyamgBicgstab(dict(strict, fallback="direct")).solve(A, b)
    assert res.converged and res.fallback and res.residual < 1e-12
    x = sp.linalg.spsolve(A.tocsc(), b)
    assert np.allclose(res.x, x, rtol=1e-10, atol=1e-12 * np.abs(x).max())
