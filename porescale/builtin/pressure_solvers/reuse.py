"""The setup reuse policy of the iterative PPE solvers: :class:`_ReusingSolver`.

Reuse of the hierarchy / preconditioner (``pyamg_bicgstab``, ``pyamg``, ``ilu_bicgstab``)
------------------------------------------------------------------------------------------
The setup (AMG hierarchy, ILU factors) is kept between calls and reused while the matrix is
"the same" in the sense of ``reuse``: ``"same_pattern"`` (default: same shape and identical CSR
``indptr``/``indices``), ``"same_shape"`` (any matrix of the same size: the old hierarchy is only
a preconditioner for the new matrix), ``"remap"`` (as ``same_shape``, and across a change of
the unknowns too: where the matrix carries the particle identity of every row,
``porescale_row_ids``, which the projection sets, the kept setup is carried over to the new rows
by identity; see ``_remap`` of the AMG solvers), or ``"never"``.  Open boundaries insert and
remove particles in most steps of a drainage, so ``same_shape`` rebuilds the hierarchy there.  On reuse the AMG fine level is replaced by
the new matrix (the coarse levels stay), so the smoother and residuals act on the system being
solved.  Right after each fresh setup the solver records its convergence rate in *iterations per
decade* of relative-residual reduction (independent of how good ``x0`` was); a reused solve that
needs more than ``rebuild_factor * rate0 * decades + 2`` iterations marks the setup stale, so the
next call rebuilds it.  A reused solve that does not converge is redone at once with a fresh
setup (the result then reports ``reused_hierarchy=False`` and the summed times and iterations).
``direct`` reuses its LU factors only for a numerically identical matrix.
"""

from __future__ import annotations

import math
import time
from typing import Literal

import numpy as np
import scipy.sparse.linalg as sla
from pydantic import Field

from porescale.builtin.pressure_solvers.common import (
    SolverParams,
    _checksum,
    _prepare,
    _rel_residual,
    _zero_result,
)
from porescale.interfaces import PressureSolverBase
from porescale.projection.ppe_matrix import SolveResult


class ReuseParams(SolverParams):
    reuse: Literal["never", "same_pattern", "same_shape", "remap"] = Field(
        "same_pattern", description="when to reuse the previous setup (hierarchy / preconditioner)")
    rebuild_factor: float = Field(
        2.0, gt=1.0,
        description="rebuild when a reused setup needs > this factor x the iterations per decade of a fresh one")
    fallback: Literal["none", "direct"] = Field(
        "none", description="a solve that misses tol with a fresh setup: report it, or redo it by sparse LU")


def _pattern_key(A, mode: str):
    if mode in ("same_shape", "remap"):
        return (A.shape,)
    return (A.shape, A.nnz, _checksum(A.indptr, A.indices))


# ---------------------------------------------------------------------------------------------
# iterative solvers with a reusable setup
# ---------------------------------------------------------------------------------------------
class _ReusingSolver(PressureSolverBase):
    """Common solve loop: setup reuse policy, warm start, explicit residual (module docstring)."""

    Params = ReuseParams

    def __init__(self, params=None):
        super().__init__(params)
        self._known_residual = None
        self.active_tol = float(self.params.tol)  # the tolerance of the solve under way
        self.reset()

    def __getstate__(self):
        """A checkpoint keeps the parameters, not the setup (a hierarchy is rebuilt on the next solve)."""
        state = dict(self.__dict__)
        state.update(_setup=None, _key=None, _rate0=None, _stale=False, _known_residual=None, _ids=None)
        return state

    def reports_fallback(self) -> bool:
        return self.params.fallback == "direct"

    def tolerance(self) -> float:
        return float(self.params.tol)

    def reset(self) -> None:
        """Forget the kept setup (the next solve builds a fresh one)."""
        self._setup = None
        self._ids = None  # particle identities of the rows of the kept setup (reuse "remap")
        self.remaps = 0  # solves whose setup was carried over to changed rows
        self._key = None
        self._rate0 = None
        self._stale = False

    # -- to implement ------------------------------------------------------------------------
    def _build(self, A):  # pragma: no cover - contract
        raise NotImplementedError

    def _refresh(self, setup, A) -> None:
        """Adapt a reused setup to the new matrix ``A`` (default: nothing)."""

    def _release(self, setup) -> None:
        """Drop the setup's references to the matrix of the solve just done (default: nothing), so
        that it is freed before the next step assembles its own; ``_refresh`` gives it the next."""

    def _remap(self, setup, A, old_ids, new_ids):
        """The kept setup carried over to the rows ``new_ids`` of ``A`` from the rows ``old_ids`` it
        was made for (particle identities), or None where the solver cannot (default)."""
        return None

    def _iterate(self, setup, A, b, x, normb, maxiter):  # pragma: no cover - contract
        """Iterate from ``x``; returns (x, iterations)."""
        raise NotImplementedError

    # -- the loop ----------------------------------------------------------------------------
    def solve(self, matrix, rhs, x0=None, tol=None) -> SolveResult:
        A, b, x = _prepare(matrix, rhs, x0)
        prm = self.params
        self.active_tol = tol = prm.tol if tol is None else float(tol)
        normb = float(np.linalg.norm(b))
        if normb == 0.0:
            return _zero_result(A.shape[0])
        t0 = time.perf_counter()
        key = _pattern_key(A, prm.reuse) if prm.reuse != "never" else None
        ids = A.__dict__.get("porescale_row_ids") if prm.reuse == "remap" else None
        usable = self._setup is not None and key is not None and not self._stale
        reused = usable and key == self._key
        setup_time = 0.0
        moved = ids is not None and self._ids is not None and not (
            reused and ids.shape == self._ids.shape and np.array_equal(ids, self._ids))
        if usable and moved:
            reused = False
            ts = time.perf_counter()
            remapped = self._remap(self._setup, A, self._ids, ids)
            if remapped is not None:
                self._setup, self._key, reused = remapped, key, True
                setup_time = time.perf_counter() - ts
                self.remaps += 1
        if reused:
            self._refresh(self._setup, A)
        else:
            self._setup = None  # free the old setup before building the new one
            ts = time.perf_counter()
            self._setup = self._build(A)
            setup_time = time.perf_counter() - ts
            self._key = key
            self._stale = False
        self._ids = None if ids is None else np.array(ids, copy=True)
        r0 = _rel_residual(A, b, x, normb) if x0 is not None else 1.0
        if not math.isfinite(r0):
            x[:] = 0.0
            r0 = 1.0
        iterations = 0
        res = r0
        if res > tol:
            self._known_residual = None
            x, iterations = self._iterate(self._setup, A, b, x, normb, prm.maxiter)
            res = self._explicit_residual(A, b, x, normb)
        if reused and res > tol:
            # the kept setup no longer does the job: rebuild and go on from the current iterate
            ts = time.perf_counter()
            self._setup = None
            self._setup = self._build(A)
            setup_time += time.perf_counter() - ts
            self._key = key
            self._stale = False
            reused = False
            start = x if res < r0 else np.zeros_like(x)
            r0 = min(res, r0) if res < r0 else 1.0
            self._known_residual = None
            x, extra = self._iterate(self._setup, A, b, start, normb, prm.maxiter)
            iterations += extra
            res = self._explicit_residual(A, b, x, normb)
            # rate of the fresh part only
            self._record_rate(extra, r0, res, fresh=True)
        else:
            self._record_rate(iterations, r0, res, fresh=not reused)
        fallback = False
        if res > tol and prm.fallback == "direct":
            ts = time.perf_counter()
            try:
                y = sla.splu(A.tocsc()).solve(b)
            except RuntimeError:  # exactly singular: keep the iterative result, reported as not converged
                y = None
            setup_time += time.perf_counter() - ts
            ry = _rel_residual(A, b, y, normb) if y is not None else math.inf
            if math.isfinite(ry) and ry < res:
                x, res, fallback = y, ry, True
        if self._setup is not None:
            self._release(self._setup)
        total = time.perf_counter() - t0
        return SolveResult(x=x, iterations=int(iterations), residual=float(res), converged=bool(res <= tol),
                           setup_time=setup_time, solve_time=max(total - setup_time, 0.0), reused_hierarchy=reused,
                           fallback=fallback)

    def _explicit_residual(self, A, b, x, normb) -> float:
        """||b - A x|| / ||b||; an ``_iterate`` that has just computed it for this ``x`` leaves it in
        ``self._known_residual`` (the numba loops do), which saves one product."""
        known = self._known_residual
        self._known_residual = None
        if known is not None and known[0] is x:
            return known[1]
        return _rel_residual(A, b, x, normb)

    def _record_rate(self, iterations, r0, res, fresh: bool) -> None:
        if iterations <= 0 or not (0.0 < res < r0):
            if fresh and iterations > 0:
                self._rate0 = None  # no reduction measured: do not trust this setup for reuse
                self._stale = True
            return
        decades = math.log10(r0 / res)
        if fresh:
            self._rate0 = iterations / decades
        elif self._rate0 is not None and iterations > self.params.rebuild_factor * self._rate0 * decades + 2:
            self._stale = True
