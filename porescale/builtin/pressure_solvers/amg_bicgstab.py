"""AMG PPE solvers: ``pyamg_bicgstab`` (BiCGStab preconditioned by one AMG cycle, the
reference; Kunz Eq. 17-18) and ``pyamg`` (AMG cycles alone), on pyamg's hierarchy.

Smoother (``smoother``)
-----------------------
``"symmetric_gs"`` (default): one symmetric Gauss–Seidel sweep (forward + backward) before and
after the coarse correction on every level, as pyamg's default.  ``"gs_fb"``: one forward sweep
before and one backward sweep after — half the smoothing work, and the cycle stays symmetric for
a symmetric matrix (a valid fixed preconditioner for BiCGStab either way).  Both back ends run the
same cycle (pyamg is built with ``presmoother`` forward / ``postsmoother`` backward).  On the
Kunz Eq. 18 matrix (1e5 unknowns, ~56 entries a row, Bonet–Lok corrected, one thread) the
fine-level sweeps are most of a V-cycle (one directional sweep ~2.6x a matrix-vector product of
4.2 ms: each row update waits for the previous one): V-cycle 41.6 -> 24.1 ms (SA) and 44.2 ->
25.5 ms (RS) with gs_fb, for ~1.3 more BiCGStab iterations with SA and ~0.3 with RS at tol 1e-4;
measured amortised costs in
docs/performance.md ("Amortised cost per PPE inside a running simulation").
"""

from __future__ import annotations

from typing import Literal

import numba as nb
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from pydantic import Field

from porescale.builtin.pressure_solvers.amg_cycle import (
    _csr_f64,
    _layout,
    _nb_amg_iterate,
    _nb_bicgstab,
    _nb_inv_diagonal,
    _nb_sparsify,
    _NumbaHierarchy,
)
from porescale.builtin.pressure_solvers.common import _bicgstab, _rel_residual
from porescale.builtin.pressure_solvers.reuse import ReuseParams, _ReusingSolver
from porescale.hooks import hookimpl
from porescale.projection.ppe_matrix import is_diagonal_first, lower_bound

__all__ = ["PyamgBicgstab", "Pyamg", "AmgParams"]


class AmgParams(ReuseParams):
    amg: Literal["sa", "rs"] = Field("sa", description="smoothed aggregation or Ruge-Stuben (classical) AMG")
    cycle: Literal["V", "W", "F"] = Field("V", description="multigrid cycle")
    symmetry: Literal["hermitian", "nonsymmetric"] = Field(
        "hermitian", description="pyamg smoothed-aggregation symmetry setting (rs ignores it)")
    max_coarse: int = Field(10, ge=1, description="size of the coarsest level (solved by pinv)")
    max_levels: int = Field(10, ge=2, description="maximum number of levels")
    smoother: Literal["symmetric_gs", "gs_fb"] = Field(
        "symmetric_gs",
        description="symmetric_gs: symmetric Gauss-Seidel pre and post; gs_fb: forward pre, backward post")
    smoother_drop: float = Field(
        0.0, ge=0.0, lt=0.1,
        description="numba: smooth with off-diagonals below this fraction of the diagonal lumped (0: off)")
    backend: Literal["pyamg", "numba"] = Field(
        "numba", description="who runs the cycles on pyamg's hierarchy: numba (compiled loops) or pyamg (Python)")


class _AmgSetup:
    def __init__(self, ml, numba_hierarchy=None):
        self.ml = ml
        self.nh = numba_hierarchy


@nb.njit(cache=True, parallel=True)
def _restore_entry_order(indptr, indices, data, original):
    """Put every row of a column-sorted CSR matrix (unique columns) back in the entry order whose
    column indices are ``original``, in place: each original column's value is found in the
    sorted row by bisection."""
    for k in nb.prange(indptr.shape[0] - 1):
        s = indptr[k]
        m = indptr[k + 1] - s
        cols = indices[s:s + m].copy()
        vals = data[s:s + m].copy()
        for q in range(m):
            c = original[s + q]
            indices[s + q] = c
            data[s + q] = vals[lower_bound(cols, 0, m, c)]


def _fine(A):
    return (np.ascontiguousarray(A.indptr), np.ascontiguousarray(A.indices), np.ascontiguousarray(A.data))


class _AmgBase(_ReusingSolver):
    Params = AmgParams

    def _build(self, A):
        import pyamg

        prm = self.params
        order = None
        if sp.isspmatrix_csr(A) and not A.has_sorted_indices:
            # pyamg's setup expects canonical CSR; the cycles do not.  A diagonal-first matrix (unique
            # columns) is sorted in place and put back in its own entry order after the setup: a
            # copy of its column indices (4 bytes an entry) instead of a copy of the matrix at the
            # setup's peak, and the same bits as a setup on a sorted copy
            if is_diagonal_first(A) and A.data.dtype == np.float64:
                order = (A.indptr.copy(), A.indices.copy())
                A.sort_indices()
            else:
                A = A.sorted_indices()
        if prm.smoother == "gs_fb":
            pre, post = ("gauss_seidel", {"sweep": "forward"}), ("gauss_seidel", {"sweep": "backward"})
        else:
            pre = post = ("gauss_seidel", {"sweep": "symmetric"})
        # pyamg's setup draws random vectors from numpy's global generator (the spectral-radius
        # estimate of the smoothed-aggregation prolongator): seed it for the setup, so that a run is
        # reproducible, and give the caller's generator state back afterwards
        state = np.random.get_state()
        np.random.seed(0)
        try:
            if prm.amg == "sa":
                ml = pyamg.smoothed_aggregation_solver(
                    A, symmetry=prm.symmetry, presmoother=pre, postsmoother=post,
                    max_coarse=prm.max_coarse, max_levels=prm.max_levels)
            else:
                ml = pyamg.ruge_stuben_solver(A, presmoother=pre, postsmoother=post,
                                              max_coarse=prm.max_coarse, max_levels=prm.max_levels)
        finally:
            np.random.set_state(state)
            if order is not None:
                if not np.array_equal(A.indptr, order[0]):  # pragma: no cover - pyamg changed the pattern
                    raise RuntimeError("the AMG setup changed the matrix pattern it was given")
                _restore_entry_order(A.indptr, A.indices, A.data, order[1])
                A.has_sorted_indices = False
                A.porescale_diagonal_first = True
        use_numba = prm.backend == "numba" and prm.cycle == "V" and _csr_f64(A)
        return _AmgSetup(ml, self._numba_hierarchy(ml) if use_numba else None)

    def _numba_hierarchy(self, ml):
        """The compiled cycle's arrays of ``ml`` (sweeps -1: forward pre, backward post)."""
        return _NumbaHierarchy(ml, sweeps=-1 if self.params.smoother == "gs_fb" else 1)

    def _remap(self, setup, A, old_ids, new_ids):
        """The hierarchy carried over to changed rows: the first-level prolongation keeps the row of
        every particle that was a row before (by identity) and gets a zero row for a new one, so
        that the coarse levels stay and a new particle is reached by the fine-level smoother only;
        the restriction is its transpose (``R = P^T`` in both setups here)."""
        import copy

        ml = setup.ml
        if len(ml.levels) < 2 or (self.params.amg == "sa" and self.params.symmetry != "hermitian"):
            return None
        order = np.argsort(old_ids, kind="stable")
        pos = np.searchsorted(old_ids, new_ids, sorter=order)
        pos = np.minimum(pos, old_ids.size - 1)
        found = old_ids[order[pos]] == new_ids
        rows = np.flatnonzero(found)
        n_new, n_old = int(new_ids.size), int(old_ids.size)
        select = sp.csr_matrix((np.ones(rows.size), (rows, order[pos[rows]])), shape=(n_new, n_old))
        level0 = copy.copy(ml.levels[0])
        level0.A = A
        level0.P = (select @ sp.csr_matrix(ml.levels[0].P)).tocsr()
        level0.R = level0.P.T.tocsr()
        moved = copy.copy(ml)
        moved.levels = [level0] + list(ml.levels[1:])
        compiled = setup.nh is not None
        setup.nh = None  # the kept setup is replaced: its compiled arrays go before the new ones are made
        return _AmgSetup(moved, self._numba_hierarchy(moved) if compiled else None)

    def _refresh(self, setup, A) -> None:
        # Gauss-Seidel reads the matrix at call time, so swapping the fine level is consistent;
        # the numba cycle is handed the current matrix at every call.
        setup.ml.levels[0].A = A

    def _release(self, setup) -> None:
        setup.ml.levels[0].A = None

    def _numba_loop(self, kernel, setup, A, b, x, normb, maxiter):
        """Run a compiled solve loop; restart (as ``_bicgstab``) until the explicit residual meets tol."""
        nh = setup.nh
        fptr, fidx, fval = _fine(A)
        drop = self.params.smoother_drop
        if drop > 0.0:
            if nh.sparse is None or nh.sparse[1].shape[0] < fidx.shape[0]:
                nh.sparse = (np.empty_like(fptr), np.empty_like(fidx), np.empty_like(fval))
            sptr, sidx, sval = nh.sparse
            nnz = _nb_sparsify(fptr, fidx, fval, drop, sptr, sidx, sval)
            sidx, sval = sidx[:nnz], sval[:nnz]
            _nb_inv_diagonal(sptr, sidx, sval, nh.dinv, 2)
        else:
            sptr, sidx, sval = fptr, fidx, fval
            _nb_inv_diagonal(fptr, fidx, fval, nh.dinv, _layout(A))
        tol = self.active_tol
        total = 0
        for _restart in range(4):
            left = maxiter - total
            if left <= 0:
                break
            self._known_residual = None
            its, status = kernel(fptr, fidx, fval, sptr, sidx, sval, nh.dinv, b, x, normb, tol, left, nh.arrays,
                                 nh.work)
            total += its
            if not np.all(np.isfinite(x)):
                break
            if status == 1:
                break
            res = _rel_residual(A, b, x, normb)
            self._known_residual = (x, res)
            if res <= tol:
                break
        return x, total


def _amg_preconditioner(ml, cycle: str):
    """One AMG cycle from a zero guess as a LinearOperator (no residual norms computed)."""
    cycle_fn = getattr(ml, "_MultilevelSolver__solve", None)
    n = ml.levels[0].A.shape[0]
    if cycle_fn is None or len(ml.levels) < 2:  # pragma: no cover - other pyamg versions
        return ml.aspreconditioner(cycle=cycle)

    def matvec(r):
        r = np.ascontiguousarray(r, dtype=np.float64).ravel()
        z = np.zeros_like(r)
        cycle_fn(0, z, r, cycle, 1)
        return z

    return sla.LinearOperator((n, n), matvec=matvec, dtype=np.float64)


class PyamgBicgstab(_AmgBase):
    """BiCGStab preconditioned by one pyamg AMG cycle (the reference PPE solver; Kunz Eq. 17-18)."""

    name = "pyamg_bicgstab"

    def _iterate(self, setup, A, b, x, normb, maxiter):
        if setup.nh is not None:
            return self._numba_loop(_nb_bicgstab, setup, A, b, x, normb, maxiter)
        return _bicgstab(A, b, x, normb, self.active_tol, maxiter, _amg_preconditioner(setup.ml, self.params.cycle))


class Pyamg(_AmgBase):
    """pyamg AMG cycles alone as the PPE solver (no Krylov acceleration)."""

    name = "pyamg"

    def _iterate(self, setup, A, b, x, normb, maxiter):
        if setup.nh is not None:
            return self._numba_loop(_nb_amg_iterate, setup, A, b, x, normb, maxiter)
        residuals: list[float] = []
        x = setup.ml.solve(b, x0=x, tol=self.active_tol, maxiter=maxiter, cycle=self.params.cycle,
                           accel=None, residuals=residuals)
        return np.asarray(x, dtype=np.float64).ravel(), max(len(residuals) - 1, 0)


@hookimpl
def porescale_pressure_solvers():
    return [PyamgBicgstab, Pyamg]
