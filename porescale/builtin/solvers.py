"""Linear solvers for the pressure Poisson equation (Kunz et al. 2015 Eq. 17-18; matrix from
``porescale.ppe.assemble_ppe``), selectable by name:

* ``pyamg_bicgstab`` — BiCGStab preconditioned by one AMG cycle (pyamg smoothed aggregation or
  Ruge–Stüben).  The reference: Kunz solve the non-symmetric corrected PPE with BoomerAMG +
  BiCGStab (MODELS-REFERENCE 4.4).
* ``pyamg`` — AMG cycles alone (stationary multigrid iteration).
* ``ilu_bicgstab`` — BiCGStab preconditioned by an incomplete LU (scipy ``spilu``).
* ``direct`` — sparse LU (SuperLU via ``scipy.sparse.linalg.splu``) with optional iterative
  refinement.

Every plugin has ``solve(matrix, rhs, x0=None) -> porescale.ppe.SolveResult`` with
``residual = ||b - A x|| / ||b||`` recomputed from the returned ``x``, ``converged = residual <=
tol``; a solve that does not reach ``tol`` within ``maxiter`` returns ``converged=False`` and does
not raise.  A factorisation that breaks down on a singular matrix raises
``porescale.ppe.SingularMatrixError`` (a ``SimulationError``).  ``x0`` warm-starts the iterative
solvers.

Reuse of the hierarchy / preconditioner (``pyamg_bicgstab``, ``pyamg``, ``ilu_bicgstab``)
------------------------------------------------------------------------------------------
The setup (AMG hierarchy, ILU factors) is kept between calls and reused while the matrix is
"the same" in the sense of ``reuse``: ``"same_pattern"`` (default: same shape and identical CSR
``indptr``/``indices``), ``"same_shape"`` (any matrix of the same size: the old hierarchy is only
a preconditioner for the new matrix), or ``"never"``.  On reuse the AMG fine level is replaced by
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
import zlib
from typing import Literal

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import PressureSolverBase
from porescale.ppe import SingularMatrixError, SolveResult

__all__ = ["PyamgBicgstab", "Pyamg", "IluBicgstab", "Direct", "SolveResult", "SingularMatrixError"]


# ---------------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------------
class SolverParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    tol: float = Field(1e-8, gt=0.0, lt=1.0, description="target relative residual ||b - A x|| / ||b||")
    maxiter: int = Field(500, ge=1, description="maximum iterations (Krylov iterations or AMG cycles)")


class ReuseParams(SolverParams):
    reuse: Literal["never", "same_pattern", "same_shape"] = Field(
        "same_pattern", description="when to reuse the previous setup (hierarchy / preconditioner)")
    rebuild_factor: float = Field(
        2.0, gt=1.0, description="rebuild once a reused setup needs more than this factor times the "
                                 "iterations per decade measured right after setup")


class AmgParams(ReuseParams):
    amg: Literal["sa", "rs"] = Field("sa", description="smoothed aggregation or Ruge-Stuben (classical) AMG")
    cycle: Literal["V", "W", "F"] = Field("V", description="multigrid cycle")
    symmetry: Literal["hermitian", "nonsymmetric"] = Field(
        "hermitian", description="pyamg smoothed-aggregation symmetry setting (rs ignores it)")
    max_coarse: int = Field(10, ge=1, description="size of the coarsest level (solved by pinv)")
    max_levels: int = Field(10, ge=2, description="maximum number of levels")


class IluParams(ReuseParams):
    drop_tol: float = Field(1e-3, ge=0.0, description="spilu drop tolerance")
    fill_factor: float = Field(2.0, ge=1.0, description="spilu fill factor (memory bound nnz(LU)/nnz(A))")
    permc_spec: Literal["COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"] = Field(
        "COLAMD", description="SuperLU column ordering (NATURAL is good for spatially sorted particles)")


class DirectParams(SolverParams):
    maxiter: int = Field(3, ge=1, description="LU solves at most: 1 + iterative-refinement steps, "
                                              "stopped as soon as the residual is <= tol")
    permc_spec: Literal["COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"] = Field(
        "COLAMD", description="SuperLU column ordering")
    reuse_factorization: bool = Field(True, description="keep the LU factors for an identical matrix")


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _prepare(matrix, rhs, x0):
    if not sp.issparse(matrix):
        raise TypeError("matrix must be a scipy sparse matrix")
    A = matrix if (sp.isspmatrix_csr(matrix)) else sp.csr_matrix(matrix)
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"matrix must be square, got {A.shape}")
    n = A.shape[0]
    b = np.ascontiguousarray(rhs, dtype=np.float64).ravel()
    if b.shape != (n,):
        raise ValueError(f"rhs must have shape ({n},), got {b.shape}")
    if x0 is None:
        x = np.zeros(n)
    else:
        x = np.array(x0, dtype=np.float64).ravel()
        if x.shape != (n,):
            raise ValueError(f"x0 must have shape ({n},), got {x.shape}")
    return A, b, x


def _rel_residual(A, b, x, normb) -> float:
    r = float(np.linalg.norm(b - A @ x)) / normb
    return r if math.isfinite(r) else math.inf


def _checksum(*arrays) -> int:
    c = 1
    for a in arrays:
        c = zlib.adler32(memoryview(np.ascontiguousarray(a)).cast("B"), c)
    return c


def _pattern_key(A, mode: str):
    if mode == "same_shape":
        return (A.shape,)
    return (A.shape, A.nnz, _checksum(A.indptr, A.indices))


def _zero_result(n: int) -> SolveResult:
    return SolveResult(np.zeros(n), 0, 0.0, True, 0.0, 0.0, False)


# ---------------------------------------------------------------------------------------------
# iterative solvers with a reusable setup
# ---------------------------------------------------------------------------------------------
class _ReusingSolver(PressureSolverBase):
    """Common solve loop: setup reuse policy, warm start, explicit residual (module docstring)."""

    Params = ReuseParams

    def __init__(self, params=None):
        super().__init__(params)
        self.reset()

    def reset(self) -> None:
        """Forget the kept setup (the next solve builds a fresh one)."""
        self._setup = None
        self._key = None
        self._rate0 = None
        self._stale = False

    # -- to implement ------------------------------------------------------------------------
    def _build(self, A):  # pragma: no cover - contract
        raise NotImplementedError

    def _refresh(self, setup, A) -> None:
        """Adapt a reused setup to the new matrix ``A`` (default: nothing)."""

    def _iterate(self, setup, A, b, x, normb, maxiter):  # pragma: no cover - contract
        """Iterate from ``x``; returns (x, iterations)."""
        raise NotImplementedError

    # -- the loop ----------------------------------------------------------------------------
    def solve(self, matrix, rhs, x0=None) -> SolveResult:
        A, b, x = _prepare(matrix, rhs, x0)
        prm = self.params
        normb = float(np.linalg.norm(b))
        if normb == 0.0:
            return _zero_result(A.shape[0])
        t0 = time.perf_counter()
        key = _pattern_key(A, prm.reuse) if prm.reuse != "never" else None
        reused = self._setup is not None and key is not None and key == self._key and not self._stale
        setup_time = 0.0
        if reused:
            self._refresh(self._setup, A)
        else:
            self._setup = None  # free the old setup before building the new one
            ts = time.perf_counter()
            self._setup = self._build(A)
            setup_time = time.perf_counter() - ts
            self._key = key
            self._stale = False
        r0 = _rel_residual(A, b, x, normb) if x0 is not None else 1.0
        if not math.isfinite(r0):
            x[:] = 0.0
            r0 = 1.0
        iterations = 0
        res = r0
        if res > prm.tol:
            x, iterations = self._iterate(self._setup, A, b, x, normb, prm.maxiter)
            res = _rel_residual(A, b, x, normb)
        if reused and res > prm.tol:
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
            x, extra = self._iterate(self._setup, A, b, start, normb, prm.maxiter)
            iterations += extra
            res = _rel_residual(A, b, x, normb)
            # rate of the fresh part only
            self._record_rate(extra, r0, res, fresh=True)
        else:
            self._record_rate(iterations, r0, res, fresh=not reused)
        total = time.perf_counter() - t0
        return SolveResult(x=x, iterations=int(iterations), residual=float(res), converged=bool(res <= prm.tol),
                           setup_time=setup_time, solve_time=max(total - setup_time, 0.0), reused_hierarchy=reused)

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


def _bicgstab(A, b, x, normb, tol, maxiter, M):
    """scipy BiCGStab with iteration counting and restarts until the *explicit* residual meets tol."""
    count = [0]

    def cb(_xk):
        count[0] += 1

    for _restart in range(4):
        left = maxiter - count[0]
        if left <= 0:
            break
        x, info = sla.bicgstab(A, b, x0=x, rtol=tol, atol=0.0, maxiter=left, M=M, callback=cb)
        if not np.all(np.isfinite(x)):
            break
        if info > 0 or _rel_residual(A, b, x, normb) <= tol:
            break
        # info == 0 with a drifted recursive residual, or a breakdown (info < 0): restart from x
    return x, count[0]


class _AmgBase(_ReusingSolver):
    Params = AmgParams

    def _build(self, A):
        import pyamg

        prm = self.params
        gs = ("gauss_seidel", {"sweep": "symmetric"})
        if prm.amg == "sa":
            return pyamg.smoothed_aggregation_solver(
                A, symmetry=prm.symmetry, presmoother=gs, postsmoother=gs,
                max_coarse=prm.max_coarse, max_levels=prm.max_levels)
        return pyamg.ruge_stuben_solver(A, presmoother=gs, postsmoother=gs,
                                        max_coarse=prm.max_coarse, max_levels=prm.max_levels)

    def _refresh(self, ml, A) -> None:
        # Gauss-Seidel reads the matrix at call time, so swapping the fine level is consistent.
        ml.levels[0].A = A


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

    def _iterate(self, ml, A, b, x, normb, maxiter):
        return _bicgstab(A, b, x, normb, self.params.tol, maxiter, _amg_preconditioner(ml, self.params.cycle))


class Pyamg(_AmgBase):
    """pyamg AMG cycles alone as the PPE solver (no Krylov acceleration)."""

    name = "pyamg"

    def _iterate(self, ml, A, b, x, normb, maxiter):
        residuals: list[float] = []
        x = ml.solve(b, x0=x, tol=self.params.tol, maxiter=maxiter, cycle=self.params.cycle,
                     accel=None, residuals=residuals)
        return np.asarray(x, dtype=np.float64).ravel(), max(len(residuals) - 1, 0)


class IluBicgstab(_ReusingSolver):
    """BiCGStab preconditioned by an incomplete LU factorisation (scipy spilu)."""

    name = "ilu_bicgstab"
    Params = IluParams

    def _build(self, A):
        try:
            ilu = sla.spilu(A.tocsc(), drop_tol=self.params.drop_tol, fill_factor=self.params.fill_factor,
                            permc_spec=self.params.permc_spec)
        except RuntimeError as exc:
            raise SingularMatrixError(f"ILU factorisation of the PPE matrix failed: {exc}", cause="singular") from exc
        n = A.shape[0]
        return sla.LinearOperator((n, n), matvec=ilu.solve, dtype=np.float64)

    def _iterate(self, M, A, b, x, normb, maxiter):
        return _bicgstab(A, b, x, normb, self.params.tol, maxiter, M)


# ---------------------------------------------------------------------------------------------
# direct
# ---------------------------------------------------------------------------------------------
class Direct(PressureSolverBase):
    """Sparse LU (SuperLU, scipy splu) with iterative refinement; raises on a singular matrix."""

    name = "direct"
    Params = DirectParams

    def __init__(self, params=None):
        super().__init__(params)
        self._lu = None
        self._key = None

    def reset(self) -> None:
        self._lu = None
        self._key = None

    def solve(self, matrix, rhs, x0=None) -> SolveResult:
        A, b, _ = _prepare(matrix, rhs, x0)
        prm = self.params
        normb = float(np.linalg.norm(b))
        if normb == 0.0:
            return _zero_result(A.shape[0])
        t0 = time.perf_counter()
        key = (A.shape, A.nnz, _checksum(A.indptr, A.indices, A.data)) if prm.reuse_factorization else None
        reused = self._lu is not None and key is not None and key == self._key
        setup_time = 0.0
        if not reused:
            self._lu = None
            self._key = None
            ts = time.perf_counter()
            try:
                self._lu = sla.splu(A.tocsc(), permc_spec=prm.permc_spec)
            except RuntimeError as exc:
                raise SingularMatrixError(f"LU factorisation of the PPE matrix failed: {exc}", cause="singular") from exc
            setup_time = time.perf_counter() - ts
            self._key = key
        x = self._lu.solve(b)
        iterations = 1
        if not np.all(np.isfinite(x)):
            raise SingularMatrixError("LU solve of the PPE matrix gave non-finite values (singular matrix)",
                                      cause="singular")
        res = _rel_residual(A, b, x, normb)
        while res > prm.tol and iterations < prm.maxiter:
            x_new = x + self._lu.solve(b - A @ x)
            iterations += 1
            res_new = _rel_residual(A, b, x_new, normb)
            if not res_new < res:
                break
            x, res = x_new, res_new
        total = time.perf_counter() - t0
        return SolveResult(x=x, iterations=iterations, residual=float(res), converged=bool(res <= prm.tol),
                           setup_time=setup_time, solve_time=max(total - setup_time, 0.0), reused_hierarchy=reused)


@hookimpl
def porescale_pressure_solvers():
    return [PyamgBicgstab, Pyamg, IluBicgstab, Direct]
