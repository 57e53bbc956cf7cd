"""Options of the AMG PPE solvers added for the in-simulation cost: the ``gs_fb``
smoother (one forward Gauss-Seidel sweep before the coarse correction, one backward sweep after)
with smoothed aggregation and Ruge-Stuben, on both back ends.

Checks and why they can fail:

* the compiled V-cycle with ``gs_fb`` equals pyamg's cycle built with presmoother forward /
  postsmoother backward Gauss-Seidel (measured difference ~1e-15 of |z|; bound 1e-10 relative) —
  a wrong sweep direction or a swapped pre/post gives an O(1) difference;
* the ``symmetric_gs`` default is unchanged (same comparison);
* every combination (sa/rs x gs_fb/symmetric_gs x pyamg/numba) solves the Bonet-Lok corrected
  (non-symmetric) Dirichlet PPE to tol 1e-10, and agrees with the direct solution to 1e-7
  relative (far below that residual times the condition number);
* with ``gs_fb`` a kept hierarchy (``reuse: same_shape``) still preconditions the matrix of a
  moved particle set and the warm start needs fewer iterations than the cold solve.
"""

from __future__ import annotations

import numpy as np
import pytest

from porescale.builtin.kernels.standard import WendlandC2
from porescale.builtin.pressure_solvers.amg_bicgstab import Pyamg, PyamgBicgstab, _amg_preconditioner
from porescale.builtin.pressure_solvers.amg_cycle import _nb_inv_diagonal, _nb_vcycle
from porescale.builtin.pressure_solvers.direct import Direct
from porescale.correction import correct
from porescale.geometry import jittered, square_lattice
from porescale.neighbours import build_neighbours
from porescale.pairs import PairCache
from porescale.projection.ppe_matrix import assemble_ppe

KERNEL = WendlandC2()


def _system(m=36, seed=0, move=0.0):
    """m x m jittered block with 5 fixed layers at p = 0 around it; Bonet-Lok corrected matrix."""
    layers = 5
    side = m + 2 * layers
    lattice = square_lattice((0.0, 0.0), (float(side), float(side)), 1.0)
    pts = jittered(lattice, 1.0, 0.1, seed)
    edge = np.min(np.minimum(lattice, side - lattice), axis=1)
    unknown = edge > layers
    if move:
        rng = np.random.default_rng(seed + 7)
        pts[unknown] += move * rng.normal(size=(int(unknown.sum()), 2))
    h = 2.1
    lo, hi = (-1.0, -1.0), (side + 1.0, side + 1.0)
    nl = build_neighbours(pts, KERNEL.support_radius(h), lo, hi, (False, False))
    pairs = PairCache.build(pts, nl, KERNEL, h, lo, hi, (False, False))
    vol = np.ones(len(pts))
    res = correct(pairs, vol, order=1)
    pairs.w_corr, pairs.grad_corr = res.w, res.grad
    system = assemble_ppe(pairs, vol, 1000.0, h, unknown=unknown, p_fixed=np.zeros(len(pts)), use_corrected=True)
    rng = np.random.default_rng(seed)
    return system.matrix, system.rhs(rng.uniform(-1, 1, size=len(pts)))


@pytest.mark.parametrize("amg", ["sa", "rs"])
@pytest.mark.parametrize("smoother", ["gs_fb", "symmetric_gs"])
def test_numba_vcycle_equals_pyamg_cycle(amg, smoother):
    A, b = _system()
    setup = PyamgBicgstab({"backend": "numba", "amg": amg, "smoother": smoother})._build(A)
    assert setup.nh is not None and len(setup.ml.levels) >= 2
    z_ref = _amg_preconditioner(setup.ml, "V").matvec(b)
    dinv = np.empty(A.shape[0])
    _nb_inv_diagonal(A.indptr, A.indices, A.data, dinv, 1)
    z = np.empty_like(b)
    _nb_vcycle(A.indptr, A.indices, A.data, dinv, *setup.nh.arrays, b, z)
    assert np.abs(z - z_ref).max() < 1e-10 * np.abs(z_ref).max()


def test_gs_fb_is_a_different_cycle():
    """Guards the test above against comparing a cycle with itself."""
    A, b = _system()
    z = {}
    for smoother in ("gs_fb", "symmetric_gs"):
        setup = PyamgBicgstab({"backend": "numba", "smoother": smoother})._build(A)
        dinv = np.empty(A.shape[0])
        _nb_inv_diagonal(A.indptr, A.indices, A.data, dinv, 1)
        z[smoother] = np.empty_like(b)
        _nb_vcycle(A.indptr, A.indices, A.data, dinv, *setup.nh.arrays, b, z[smoother])
    assert np.abs(z["gs_fb"] - z["symmetric_gs"]).max() > 1e-3 * np.abs(z["symmetric_gs"]).max()


@pytest.mark.parametrize("backend", ["pyamg", "numba"])
@pytest.mark.parametrize("amg", ["sa", "rs"])
@pytest.mark.parametrize("smoother", ["gs_fb", "symmetric_gs"])
def test_corrected_matrix_solves(backend, amg, smoother):
    A, b = _system(seed=1)
    ref = Direct({"tol": 1e-12}).solve(A, b)
    res = PyamgBicgstab({"tol": 1e-10, "amg": amg, "smoother": smoother, "backend": backend}).solve(A, b)
    assert res.converged and res.residual <= 1e-10
    r = np.linalg.norm(b - A @ res.x) / np.linalg.norm(b)
    assert res.residual == pytest.approx(r, rel=1e-6, abs=1e-16)
    assert np.abs(res.x - ref.x).max() < 1e-7 * np.abs(ref.x).max()


@pytest.mark.parametrize("amg", ["sa", "rs"])
def test_gs_fb_kept_hierarchy_on_a_moved_particle_set(amg):
    A, b = _system(seed=2)
    A2, b2 = _system(seed=2, move=0.01)            # the same particles, moved: a new pattern
    s = PyamgBicgstab({"tol": 1e-8, "amg": amg, "smoother": "gs_fb", "reuse": "same_shape", "backend": "numba"})
    cold = s.solve(A, b)
    warm = s.solve(A2, b2, x0=cold.x)
    assert cold.converged and warm.converged and warm.reused_hierarchy
    assert warm.iterations < cold.iterations


@pytest.mark.parametrize("name", ["pyamg_bicgstab", "pyamg"])
def test_sparsified_smoother_keeps_the_solution(name):
    """``smoother_drop``: the V-cycle smooths a sparsified, diagonal-compensated copy of A; the
    Krylov products and the residual use A, so the solution must be A's to the tolerance
    (direct solution, 1e-7 relative at tol 1e-10), with a bounded iteration cost (at most twice
    the unsparsified count), on the Bonet-Lok corrected (non-symmetric) system; the sparsified
    copy keeps the row sums and leaves out entries (a copy that dropped nothing would not test
    anything)."""
    A, b = _system(seed=3)
    cls = PyamgBicgstab if name == "pyamg_bicgstab" else Pyamg
    ref = Direct({"tol": 1e-12}).solve(A, b)
    full = cls({"tol": 1e-10, "backend": "numba"}).solve(A, b)
    solver = cls({"tol": 1e-10, "backend": "numba", "smoother_drop": 0.02})
    res = solver.solve(A, b)
    assert res.converged and res.residual <= 1e-10
    assert np.abs(res.x - ref.x).max() < 1e-7 * np.abs(ref.x).max()
    assert res.iterations <= 2 * full.iterations
    sptr, sidx, sval = solver._setup.nh.sparse
    nnz = int(sptr[A.shape[0]])
    S_ = __import__("scipy.sparse", fromlist=["csr_matrix"]).csr_matrix((sval[:nnz], sidx[:nnz], sptr), shape=A.shape)
    assert nnz < 0.6 * A.nnz
    np.testing.assert_allclose(S_ @ np.ones(A.shape[0]), A @ np.ones(A.shape[0]), rtol=0,
                               atol=1e-12 * np.abs(A.data).max())


@pytest.mark.parametrize("name", ["pyamg_bicgstab", "pyamg_bicgstab_pyamg", "pyamg", "ilu_bicgstab", "direct"])
def test_per_solve_tolerance(name):
    """``solve(..., tol=)``: a looser tolerance for one solve (the density-invariance solve of
    ``dfdi``) is met and reported (converged, residual <= tol), the iterative solvers stop early
    (their residual stays above the configured 1e-10, with fewer iterations), and the next call
    without ``tol`` is back to the configured one."""
    from porescale.builtin.pressure_solvers.ilu_bicgstab import IluBicgstab

    A, b = _system(seed=5)
    make = {"pyamg_bicgstab": lambda: PyamgBicgstab({"tol": 1e-10, "backend": "numba"}),
            "pyamg_bicgstab_pyamg": lambda: PyamgBicgstab({"tol": 1e-10, "backend": "pyamg"}),
            "pyamg": lambda: Pyamg({"tol": 1e-10, "backend": "numba"}),
            "ilu_bicgstab": lambda: IluBicgstab({"tol": 1e-10}),
            "direct": lambda: Direct({"tol": 1e-10})}[name]
    solver = make()
    loose = solver.solve(A, b, tol=1e-3)
    assert loose.converged and loose.residual <= 1e-3
    full = make().solve(A, b)
    assert full.converged and full.residual <= 1e-10
    if name != "direct":
        assert loose.residual > 1e-10 and loose.iterations < full.iterations
    again = solver.solve(A, b)
    assert again.converged and again.residual <= 1e-10


def test_amg_setup_is_reproducible_and_leaves_the_global_generator_alone():
    """Two fresh smoothed-aggregation setups of the same matrix give the same solve to the bit
    (pyamg's setup draws random vectors: seeded for the setup), and the caller's numpy global
    random stream is where it was (the draw after the setup equals the draw without it)."""
    A, b = _system(seed=6)
    np.random.seed(123)
    expected = np.random.rand()
    np.random.seed(123)
    r1 = PyamgBicgstab({"tol": 1e-10, "backend": "numba"}).solve(A, b)
    after = np.random.rand()
    r2 = PyamgBicgstab({"tol": 1e-10, "backend": "numba"}).solve(A, b)
    assert after == expected
    np.testing.assert_array_equal(r1.x, r2.x)


@pytest.mark.parametrize("amg", ["sa", "rs"])
def test_remap_carries_the_hierarchy_over_inserted_and_removed_unknowns(amg):
    """``reuse: remap``: an open boundary removes some unknowns and inserts others between two
    solves.  The kept hierarchy is carried over by particle identity (``porescale_row_ids``): no
    fresh setup, the solve meets tol, and it needs at most two iterations more than a fresh
    hierarchy on the same matrix (measured on this 36 x 36 corrected PPE at tol 1e-8: rs 4 vs 4,
    sa 9 vs 8; the setup took 0.8 ms vs 9 ms and 10 ms vs 31 ms, not asserted: timings are the
    benchmarks' job).  Without identities on the matrix the
    changed shape still rebuilds (the ``same_shape`` behaviour), and an id change at the same
    shape (one row out, one in) remaps instead of reusing positionally."""
    A, b = _system(seed=3)
    n = A.shape[0]
    ids = np.arange(n) + 100
    keep = np.ones(n, dtype=bool)
    keep[[0, 17, n // 2, n - 3]] = False
    A_kept = A[keep][:, keep].tocsr()
    # three inserted unknowns, each coupled to one kept row as a copy of a kept row's diagonal
    new = 3
    d = A.diagonal()[:new]
    coupling = np.zeros((new, A_kept.shape[0]))
    coupling[np.arange(new), [5, 40, 90]] = -0.1 * d
    import scipy.sparse as sp

    A2 = sp.bmat([[A_kept, sp.csr_matrix(coupling.T)], [sp.csr_matrix(coupling), sp.diags(d)]]).tocsr()
    ids2 = np.concatenate([ids[keep], [10 ** 6, 10 ** 6 + 1, 10 ** 6 + 2]])
    b2 = np.random.default_rng(4).uniform(-1.0, 1.0, A2.shape[0])
    prm = {"tol": 1e-8, "amg": amg, "smoother": "gs_fb", "reuse": "remap", "backend": "numba"}
    s = PyamgBicgstab(prm)
    A.porescale_row_ids = ids
    first = s.solve(A, b)
    A2.porescale_row_ids = ids2
    moved = s.solve(A2, b2)
    fresh = PyamgBicgstab(dict(prm, reuse="never")).solve(A2, b2)
    assert first.converged and moved.converged and moved.reused_hierarchy and s.remaps == 1
    print(f"remap {amg}: {moved.iterations} iterations, fresh {fresh.iterations}; setup {moved.setup_time:.2e} s vs {fresh.setup_time:.2e} s")
    assert moved.iterations <= fresh.iterations + 2, (moved.iterations, fresh.iterations)
    ref = Direct({}).solve(A2, b2)
    assert np.abs(moved.x - ref.x).max() < 1e-6 * np.abs(ref.x).max()

    plain = PyamgBicgstab(prm)
    plain.solve(A, b)
    A3 = A2.copy()  # no identities: a changed shape builds a fresh hierarchy
    assert not plain.solve(A3, b2).reused_hierarchy and plain.remaps == 0

    swap = PyamgBicgstab(prm)
    swap.solve(A, b)
    A4 = A.copy()
    A4.porescale_row_ids = np.concatenate([ids[1:], [10 ** 7]])  # one row out, one in: same shape
    r4 = swap.solve(A4, b)
    assert r4.reused_hierarchy and swap.remaps == 1 and r4.converged


@pytest.mark.parametrize("amg", ["sa", "rs"])
def test_setup_on_a_diagonal_first_matrix_sorts_in_place_and_restores(amg):
    """The AMG setup of a diagonal-first PPE matrix (``column_order="pairs"``, as the projection
    assembles it) sorts it in place for pyamg and puts its entries back in their own order after:
    the same arrays bit for bit (so the cycles' rounding is that of the assembled matrix), no
    second copy of the matrix, and the same hierarchy as a setup on a sorted copy (same V-cycle
    to 1e-12)."""
    from porescale.projection.ppe_matrix import is_diagonal_first

    pts = jittered(square_lattice((0.0, 0.0), (30.0, 30.0), 1.0), 1.0, 0.1, 3)
    h, lo, hi = 2.1, (-1.0, -1.0), (31.0, 31.0)
    nl = build_neighbours(pts, KERNEL.support_radius(h), lo, hi, (False, False))
    pairs = PairCache.build(pts, nl, KERNEL, h, lo, hi, (False, False))
    edge = np.min(np.minimum(pts, 30.0 - pts), axis=1)
    system = assemble_ppe(pairs, np.ones(len(pts)), 1000.0, h, unknown=edge > 3.0, p_fixed=np.zeros(len(pts)),
                          column_order="pairs")
    A = system.matrix
    assert is_diagonal_first(A) and not A.has_sorted_indices
    ref = A.copy()
    data0 = A.data
    setup = PyamgBicgstab({"backend": "numba", "amg": amg, "reuse": "remap"})._build(A)
    assert A.data is data0 and is_diagonal_first(A) and not A.has_sorted_indices
    np.testing.assert_array_equal(A.indices, ref.indices)
    np.testing.assert_array_equal(A.data, ref.data)
    np.testing.assert_array_equal(A.indptr, ref.indptr)
    copy_setup = PyamgBicgstab({"backend": "numba", "amg": amg, "reuse": "same_pattern"})._build(ref.copy())
    b = np.random.default_rng(2).uniform(-1, 1, A.shape[0])
    z = {}
    for name, s in (("in_place", setup), ("copy", copy_setup)):
        dinv = np.empty(A.shape[0])
        _nb_inv_diagonal(A.indptr, A.indices, A.data, dinv, 1)
        z[name] = np.empty_like(b)
        _nb_vcycle(A.indptr, A.indices, A.data, dinv, *s.nh.arrays, b, z[name])
    assert np.abs(z["in_place"] - z["copy"]).max() <= 1e-12 * np.abs(z["copy"]).max()
