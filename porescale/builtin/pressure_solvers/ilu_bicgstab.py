"""``ilu_bicgstab``: BiCGStab preconditioned by an incomplete LU factorisation (scipy ``spilu``)."""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.sparse.linalg as sla
from pydantic import Field

from porescale.builtin.pressure_solvers.common import _bicgstab
from porescale.builtin.pressure_solvers.reuse import ReuseParams, _ReusingSolver
from porescale.hooks import hookimpl
from porescale.projection.ppe_matrix import SingularMatrixError

__all__ = ["IluBicgstab", "IluParams"]


class IluParams(ReuseParams):
    drop_tol: float = Field(1e-3, ge=0.0, description="spilu drop tolerance")
    fill_factor: float = Field(2.0, ge=1.0, description="spilu fill factor (memory bound nnz(LU)/nnz(A))")
    permc_spec: Literal["COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"] = Field(
        "COLAMD", description="SuperLU column ordering (NATURAL is good for spatially sorted particles)")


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
        return _bicgstab(A, b, x, normb, self.active_tol, maxiter, M)


@hookimpl
def porescale_pressure_solvers():
    return [IluBicgstab]
