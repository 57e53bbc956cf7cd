"""Linear solvers for the pressure Poisson equation (Kunz et al. 2015 Eq. 17-18; matrix from
``porescale.projection.ppe_matrix.assemble_ppe``), selectable by name:

* ``pyamg_bicgstab`` — BiCGStab preconditioned by one AMG cycle (pyamg smoothed aggregation or
  Ruge–Stüben).  The reference: Kunz solve the non-symmetric corrected PPE with BoomerAMG +
  BiCGStab (MODELS-REFERENCE 4.4).
* ``pyamg`` — AMG cycles alone (stationary multigrid iteration).
* ``ilu_bicgstab`` — BiCGStab preconditioned by an incomplete LU (scipy ``spilu``).
* ``direct`` — sparse LU (SuperLU via ``scipy.sparse.linalg.splu``) with optional iterative
  refinement.

Every plugin has ``solve(matrix, rhs, x0=None) -> porescale.projection.ppe_matrix.SolveResult`` with
``residual = ||b - A x|| / ||b||`` recomputed from the returned ``x``, ``converged = residual <=
tol``; a solve that does not reach ``tol`` within ``maxiter`` returns ``converged=False`` and does
not raise.  A factorisation that breaks down on a singular matrix raises
``porescale.projection.ppe_matrix.SingularMatrixError`` (a ``SimulationError``).  ``x0`` warm-starts the iterative
solvers.

The solvers live in one module each (``amg_bicgstab``: ``pyamg_bicgstab`` and ``pyamg``;
``ilu_bicgstab``; ``direct``), on the setup reuse policy of :mod:`.reuse` and the compiled
back end of :mod:`.amg_cycle`.  This module holds what they share: the base parameters, input
checks, the explicit residual and the scipy BiCGStab loop.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from pydantic import BaseModel, ConfigDict, Field

from porescale.builtin.pressure_solvers.amg_cycle import _csr_f64, _nb_residual
from porescale.projection.ppe_matrix import SingularMatrixError, SolveResult

__all__ = ["SolverParams", "SolveResult", "SingularMatrixError"]


# ---------------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------------
class SolverParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    tol: float = Field(1e-8, gt=0.0, lt=1.0, description="target relative residual ||b - A x|| / ||b||")
    maxiter: int = Field(500, ge=1, description="maximum iterations (Krylov iterations or AMG cycles)")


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
    if _csr_f64(A):
        r = math.sqrt(_nb_residual(A.indptr, A.indices, A.data, x, b, np.empty_like(b))) / normb
    else:
        r = float(np.linalg.norm(b - A @ x)) / normb
    return r if math.isfinite(r) else math.inf


def _checksum(*arrays) -> int:
    c = 1
    for a in arrays:
        c = zlib.adler32(memoryview(np.ascontiguousarray(a)).cast("B"), c)
    return c


def _zero_result(n: int) -> SolveResult:
    return SolveResult(np.zeros(n), 0, 0.0, True, 0.0, 0.0, False)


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
