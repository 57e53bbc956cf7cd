"""``direct``: sparse LU (SuperLU via ``scipy.sparse.linalg.splu``) with optional iterative
refinement; the LU factors are reused only for a numerically identical matrix."""

from __future__ import annotations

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
from porescale.hooks import hookimpl
from porescale.interfaces import PressureSolverBase
from porescale.projection.ppe_matrix import SingularMatrixError, SolveResult

__all__ = ["Direct", "DirectParams"]


class DirectParams(SolverParams):
    maxiter: int = Field(
        3, ge=1, description="LU solves at most (1 + refinement steps), stopped once the residual is <= tol")
    permc_spec: Literal["COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"] = Field(
        "COLAMD", description="SuperLU column ordering")
    reuse_factorization: bool = Field(True, description="keep the LU factors for an identical matrix")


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

    def __getstate__(self):
        """A checkpoint keeps the parameters, not the LU factors (SuperLU objects do not pickle)."""
        return dict(self.__dict__, _lu=None, _key=None)

    def tolerance(self) -> float:
        return float(self.params.tol)

    def solve(self, matrix, rhs, x0=None, tol=None) -> SolveResult:
        A, b, _ = _prepare(matrix, rhs, x0)
        prm = self.params
        tol = prm.tol if tol is None else float(tol)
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
        while res > tol and iterations < prm.maxiter:
            x_new = x + self._lu.solve(b - A @ x)
            iterations += 1
            res_new = _rel_residual(A, b, x_new, normb)
            if not res_new < res:
                break
            x, res = x_new, res_new
        total = time.perf_counter() - t0
        return SolveResult(x=x, iterations=iterations, residual=float(res), converged=bool(res <= tol),
                           setup_time=setup_time, solve_time=max(total - setup_time, 0.0), reused_hierarchy=reused)


@hookimpl
def porescale_pressure_solvers():
    return [Direct]
