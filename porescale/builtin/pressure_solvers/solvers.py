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

Back ends of the AMG solvers (``backend``)
------------------------------------------
``"pyamg"`` (default) runs pyamg's cycles and scipy's BiCGStab: Python code per level, per
smoothing call and per Krylov step.  ``"numba"`` runs the same V-cycle (symmetric Gauss–Seidel
pre- and post-smoothing, pseudo-inverse on the coarsest level) on the same pyamg hierarchy, and
the Krylov loop (the scipy BiCGStab algorithm, or the stationary cycle iteration), in compiled
loops: one cycle equals pyamg's to round-off, the matrix-vector products and vector updates run
in parallel, the Gauss–Seidel sweeps stay serial (a parallel l1 hybrid sweep needs a spatial
block order to keep its smoothing: with particles in index order most neighbours lie in other
blocks and it needed 2x the iterations).  Measured on the Taylor–Green PPE (2500 unknowns,
55 entries per row, one thread): 0.55 ms per V-cycle against 0.76 ms, 0.06 ms per
matrix-vector product against 0.10 ms (numba: unsigned index casts and reassociated row sums);
per warm-started solve see docs/performance.md ("Taylor–Green against PySPH").  Only CSR
float64 matrices and V-cycles take the compiled path; anything else runs on pyamg.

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

import math
import time
import zlib
from typing import Literal

import numba as nb
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import PressureSolverBase
from porescale.projection.ppe_matrix import SingularMatrixError, SolveResult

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
    fallback: Literal["none", "direct"] = Field(
        "none", description="what to do when a solve misses tol even with a fresh setup: 'none' (report it; the "
                            "scheme's max_ppe_failures decides) or 'direct' (solve that system once with scipy's "
                            "sparse LU and report the LU residual; the result says fallback=True)")


class AmgParams(ReuseParams):
    amg: Literal["sa", "rs"] = Field("sa", description="smoothed aggregation or Ruge-Stuben (classical) AMG")
    cycle: Literal["V", "W", "F"] = Field("V", description="multigrid cycle")
    symmetry: Literal["hermitian", "nonsymmetric"] = Field(
        "hermitian", description="pyamg smoothed-aggregation symmetry setting (rs ignores it)")
    max_coarse: int = Field(10, ge=1, description="size of the coarsest level (solved by pinv)")
    max_levels: int = Field(10, ge=2, description="maximum number of levels")
    smoother: Literal["symmetric_gs", "gs_fb"] = Field(
        "symmetric_gs", description="symmetric_gs: one symmetric Gauss-Seidel sweep (forward + backward) before "
                                    "and after the coarse correction (pyamg's default); gs_fb: one forward sweep "
                                    "before, one backward sweep after (half the smoothing work, still a "
                                    "symmetric cycle)")
    smoother_drop: float = Field(
        0.0, ge=0.0, lt=0.1, description="numba back end: Gauss-Seidel on a sparsified copy of the fine-level matrix, "
                                         "off-diagonal entries below this fraction of the diagonal lumped into it "
                                         "(0: off).  The Krylov products and the residual use the full matrix, so the "
                                         "solution is unchanged; 0.02 keeps ~17 of 55 entries a row of the Eq. 18 "
                                         "matrix at h = 2.1 dx and saves about a third of the V-cycle cost")
    backend: Literal["pyamg", "numba"] = Field(
        "pyamg", description="who runs the cycles on pyamg's hierarchy: pyamg (Python per level and per "
                             "Krylov step) or porescale's compiled V-cycle and Krylov loop (the same "
                             "symmetric Gauss-Seidel V-cycle; parallel matrix-vector products)")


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
    if _csr_f64(A):
        r = math.sqrt(_nb_residual(A.indptr, A.indices, A.data, x, b, np.empty_like(b))) / normb
    else:
        r = float(np.linalg.norm(b - A @ x)) / normb
    return r if math.isfinite(r) else math.inf


def _layout(A) -> int:
    """Row layout code of :func:`_nb_inv_diagonal`: 1 canonical, 2 diagonal-first unique columns
    (the flag ``porescale_diagonal_first`` that ``assemble_ppe`` sets; in-place edits of the values
    keep it, copies drop it), else 0."""
    if A.has_canonical_format:
        return 1
    return 2 if getattr(A, "porescale_diagonal_first", False) else 0


def _csr_f64(A) -> bool:
    return (sp.isspmatrix_csr(A) or isinstance(A, sp.csr_array)) and A.dtype == np.float64 \
        and A.indices.dtype in (np.int32, np.int64)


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
            self._known_residual = None
            x, iterations = self._iterate(self._setup, A, b, x, normb, prm.maxiter)
            res = self._explicit_residual(A, b, x, normb)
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
            self._known_residual = None
            x, extra = self._iterate(self._setup, A, b, start, normb, prm.maxiter)
            iterations += extra
            res = self._explicit_residual(A, b, x, normb)
            # rate of the fresh part only
            self._record_rate(extra, r0, res, fresh=True)
        else:
            self._record_rate(iterations, r0, res, fresh=not reused)
        fallback = False
        if res > prm.tol and prm.fallback == "direct":
            ts = time.perf_counter()
            try:
                y = sla.splu(A.tocsc()).solve(b)
            except RuntimeError:  # exactly singular: keep the iterative result, reported as not converged
                y = None
            setup_time += time.perf_counter() - ts
            ry = _rel_residual(A, b, y, normb) if y is not None else math.inf
            if math.isfinite(ry) and ry < res:
                x, res, fallback = y, ry, True
        total = time.perf_counter() - t0
        return SolveResult(x=x, iterations=int(iterations), residual=float(res), converged=bool(res <= prm.tol),
                           setup_time=setup_time, solve_time=max(total - setup_time, 0.0), reused_hierarchy=reused,
                           fallback=fallback)

    def _explicit_residual(self, A, b, x, normb) -> float:
        """||b - A x|| / ||b||; an ``_iterate`` that has just computed it for this ``x`` leaves it in
        ``self._known_residual`` (the numba loops do), which saves one product."""
        known = getattr(self, "_known_residual", None)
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


# ---------------------------------------------------------------------------------------------
# numba back end of the AMG solvers: pyamg's V-cycle (symmetric Gauss-Seidel, pinv on the
# coarsest level) and BiCGStab in compiled loops (no Python per cycle), on pyamg's hierarchy
# ---------------------------------------------------------------------------------------------
# Index note: numba adds a negative-index wrap-around test to every array access with a signed
# index; casting the CSR indices to unsigned (``_u``) removes it (2.2x on the CSR matvec here).
# ``_FM`` lets the row sums be reassociated (vectorised); the order is fixed, so results are
# deterministic for a given thread count.
_FM = {"reassoc", "contract"}
_u = nb.uint64


@nb.njit(cache=True, parallel=True, fastmath=_FM)
def _nb_residual(ptr, idx, val, x, b, r):
    """r = b - A x; returns ||r||^2."""
    n = ptr.shape[0] - 1
    acc = 0.0
    for i in nb.prange(n):
        s = 0.0
        for k in range(_u(ptr[i]), _u(ptr[i + 1])):
            s += val[k] * x[_u(idx[k])]
        ri = b[i] - s
        r[i] = ri
        acc += ri * ri
    return acc


@nb.njit(cache=True, parallel=True, fastmath=_FM)
def _nb_matvec(ptr, idx, val, x, y):
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        s = 0.0
        for k in range(_u(ptr[i]), _u(ptr[i + 1])):
            s += val[k] * x[_u(idx[k])]
        y[i] = s


@nb.njit(cache=True, fastmath=_FM)
def _nb_matvec_serial(ptr, idx, val, x, y, add):
    """y = A x (``add``: y += A x), serial (small coarse operators)."""
    n = ptr.shape[0] - 1
    for i in range(n):
        s = 0.0
        for k in range(_u(ptr[i]), _u(ptr[i + 1])):
            s += val[k] * x[_u(idx[k])]
        if add:
            y[i] += s
        else:
            y[i] = s


@nb.njit(cache=True)
def _nb_inv_diagonal(ptr, idx, val, out, sorted_rows):
    """out[i] = 1 / A_ii (0 where the diagonal is missing or zero: the row is left alone).
    ``sorted_rows``: 1 = the columns of every row are sorted and unique (binary search); 2 = the
    diagonal is the first entry of every row and the columns are unique (``assemble_ppe`` with
    ``column_order="pairs"``, see :func:`_layout`); 0 = anything (scan, duplicates summed).
    Serial: ~20 us, less than a parallel region costs when another process holds a core."""
    n = ptr.shape[0] - 1
    for i in range(n):
        d = 0.0
        if sorted_rows == 2 and ptr[i + 1] > ptr[i] and idx[ptr[i]] == i:
            d = val[ptr[i]]
        elif sorted_rows == 1:
            lo = ptr[i]
            hi = ptr[i + 1]
            while lo < hi:
                mid = (lo + hi) // 2
                if idx[mid] < i:
                    lo = mid + 1
                else:
                    hi = mid
            if lo < ptr[i + 1] and idx[lo] == i:
                d = val[lo]
        else:  # any layout (and a diagonal-first row that lacks its diagonal): scan, duplicates summed
            for k in range(ptr[i], ptr[i + 1]):
                if idx[k] == i:
                    d += val[k]
        out[i] = 1.0 / d if d != 0.0 else 0.0


@nb.njit(cache=True)
def _nb_sparsify(ptr, idx, val, drop, optr, oidx, oval):
    """Copy of A for the smoother: off-diagonal entries with |a_ij| < drop |a_ii| are left out and
    added to the diagonal (diagonal compensation: the row sums, hence the smooth modes' response,
    are kept).  The output rows hold their diagonal first.  Returns the number of entries.

    The Eq. 18 coefficients fall off as W'(r)/r: with Wendland C2 at h = 2.1 dx the nearest
    neighbours carry ~0.1 of the diagonal, those beyond ~2.5 dx below 0.01, so drop = 0.02 keeps
    ~17 of 55 entries a row.  In the Taylor-Green run (2500 unknowns, tol 1e-2, SA hierarchy kept;
    docs/performance.md) the iterations rose from 1.85 to 2.07 and the solve time fell 9 %, with
    no change of the run time, so it is off by default.  Without the compensation the iterations
    roughly double (a one-off probe, not kept)."""
    n = ptr.shape[0] - 1
    e = 0
    optr[0] = 0
    for i in range(n):
        d = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            if idx[k] == i:
                d += val[k]
        thr = drop * abs(d)
        dk = e
        oidx[e] = i
        oval[e] = d
        e += 1
        lumped = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if j == i:
                continue
            a = val[k]
            if abs(a) >= thr:
                oidx[e] = j
                oval[e] = a
                e += 1
            else:
                lumped += a
        oval[dk] += lumped
        optr[i + 1] = e
    return e


@nb.njit(cache=True, inline="always", fastmath=_FM)
def _gs_row(ptr, idx, val, dinv, x, b, i):
    """Gauss-Seidel update of row i in residual form x_i += (b_i - sum_j a_ij x_j) / a_ii (the same
    update as (b_i - sum_{j != i} a_ij x_j) / a_ii, but a branch-free, vectorisable row sum)."""
    s = 0.0
    for k in range(_u(ptr[i]), _u(ptr[i + 1])):
        s += val[k] * x[_u(idx[k])]
    x[i] += (b[i] - s) * dinv[i]


@nb.njit(cache=True)
def _nb_gs(ptr, idx, val, dinv, x, b, sweeps):
    """Symmetric Gauss-Seidel (forward then backward sweep), as pyamg's ``sweep="symmetric"``.

    ``sweeps`` < 0 selects one one-directional sweep: -1 forward, -2 backward (the ``gs_fb``
    smoother: forward before, backward after the coarse correction)."""
    n = ptr.shape[0] - 1
    if sweeps == -1:
        for i in range(n):
            _gs_row(ptr, idx, val, dinv, x, b, i)
        return
    if sweeps == -2:
        for i in range(n - 1, -1, -1):
            _gs_row(ptr, idx, val, dinv, x, b, i)
        return
    for _ in range(sweeps):
        for i in range(n):
            _gs_row(ptr, idx, val, dinv, x, b, i)
        for i in range(n - 1, -1, -1):
            _gs_row(ptr, idx, val, dinv, x, b, i)


@nb.njit(cache=True)
def _nb_vcycle(fptr, fidx, fval, fdinv, nlev, n_l, voff, aptr, aidx, aval, aptr_off, annz_off, adinv,
               pptr, pidx, pval, pptr_off, pnnz_off, rptr, ridx, rval, rptr_off, rnnz_off,
               coarse_inv, sweeps, xs, bs, ws, rhs, z):
    """z = M rhs: one V-cycle from a zero guess (pyamg's ``__solve`` with symmetric Gauss-Seidel
    pre- and post-smoothing and a pseudo-inverse on the coarsest level).  Level 0 is
    (fptr, fidx, fval) with inverse diagonal ``fdinv``; levels 1..nlev-1 are slices of the flat
    arrays (inverse diagonals in ``adinv`` at offsets ``voff``).  ``xs``, ``bs``, ``ws`` are
    per-level work vectors (flat, offsets ``voff``)."""
    n0 = n_l[0]
    for i in range(n0):
        bs[i] = rhs[i]
    post = sweeps if sweeps > 0 else np.int64(-2)  # gs_fb: forward before, backward after
    # down
    for lev in range(nlev - 1):
        o = voff[lev]
        n = n_l[lev]
        x = xs[o:o + n]
        b = bs[o:o + n]
        w = ws[o:o + n]
        x[:] = 0.0
        if lev == 0:
            _nb_gs(fptr, fidx, fval, fdinv, x, b, sweeps)
            _nb_residual(fptr, fidx, fval, x, b, w)
        else:
            ap = aptr[aptr_off[lev]:aptr_off[lev] + n + 1]
            ai = aidx[annz_off[lev]:annz_off[lev + 1]]
            av = aval[annz_off[lev]:annz_off[lev + 1]]
            _nb_gs(ap, ai, av, adinv[o:o + n], x, b, sweeps)
            _nb_matvec_serial(ap, ai, av, x, w, False)
            for i in range(n):
                w[i] = b[i] - w[i]
        # restrict
        oc = voff[lev + 1]
        nc = n_l[lev + 1]
        rp = rptr[rptr_off[lev]:rptr_off[lev] + nc + 1]
        ri = ridx[rnnz_off[lev]:rnnz_off[lev + 1]]
        rv = rval[rnnz_off[lev]:rnnz_off[lev + 1]]
        _nb_matvec_serial(rp, ri, rv, w, bs[oc:oc + nc], False)
    # coarsest: dense solve
    lev = nlev - 1
    o = voff[lev]
    n = n_l[lev]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += coarse_inv[i, j] * bs[o + j]
        xs[o + i] = s
    # up
    for lev in range(nlev - 2, -1, -1):
        o = voff[lev]
        n = n_l[lev]
        oc = voff[lev + 1]
        pp = pptr[pptr_off[lev]:pptr_off[lev] + n + 1]
        pi = pidx[pnnz_off[lev]:pnnz_off[lev + 1]]
        pv = pval[pnnz_off[lev]:pnnz_off[lev + 1]]
        x = xs[o:o + n]
        b = bs[o:o + n]
        xc = xs[oc:oc + n_l[lev + 1]]
        if lev == 0:
            _nb_prolong_add(pp, pi, pv, xc, x)
            _nb_gs(fptr, fidx, fval, fdinv, x, b, post)
        else:
            _nb_matvec_serial(pp, pi, pv, xc, x, True)
            ap = aptr[aptr_off[lev]:aptr_off[lev] + n + 1]
            ai = aidx[annz_off[lev]:annz_off[lev + 1]]
            av = aval[annz_off[lev]:annz_off[lev + 1]]
            _nb_gs(ap, ai, av, adinv[o:o + n], x, b, post)
    for i in range(n0):
        z[i] = xs[i]


@nb.njit(cache=True, parallel=True, fastmath=_FM)
def _nb_prolong_add(pptr, pidx, pval, xc, x):
    n = pptr.shape[0] - 1
    for i in nb.prange(n):
        s = 0.0
        for k in range(_u(pptr[i]), _u(pptr[i + 1])):
            s += pval[k] * xc[_u(pidx[k])]
        x[i] += s


@nb.njit(cache=True, parallel=True)
def _nb_dot(a, b):
    s = 0.0
    for i in nb.prange(a.shape[0]):
        s += a[i] * b[i]
    return s


@nb.njit(cache=True)
def _nb_bicgstab(ptr, idx, val, sptr, sidx, sval, dinv, b, x, normb, tol, maxiter, h, work):
    """Right-preconditioned BiCGStab (the scipy algorithm) with the V-cycle ``h`` as M.

    ``h`` is the tuple of hierarchy arrays of :func:`_nb_vcycle` (after ``fptr, fidx, fval, fdinv``);
    the V-cycle smooths with the fine-level matrix ``sptr, sidx, sval`` (``A`` itself, or its
    sparsified copy of :func:`_nb_sparsify`; ``dinv`` is its inverse diagonal), the Krylov
    products use ``A`` (``ptr, idx, val``), so the solution and the residual are those of ``A``;
    ``work`` (8, n).  Stops when the recursive residual is <= tol ||b||; returns the number of
    iterations (a half iteration that already converges counts as one) and a status
    (0 converged, 1 maxiter, -1 breakdown).
    """
    n = b.shape[0]
    r = work[0]
    rhat = work[1]
    p = work[2]
    v = work[3]
    phat = work[4]
    s = work[5]
    shat = work[6]
    t = work[7]
    rr = _nb_residual(ptr, idx, val, x, b, r)
    if math.sqrt(rr) <= tol * normb:
        return 0, 0
    for i in range(n):
        rhat[i] = r[i]
        p[i] = 0.0
        v[i] = 0.0
    rho_prev = 1.0
    alpha = 1.0
    omega = 1.0
    thresh = tol * normb
    for it in range(maxiter):
        rho = _nb_dot(rhat, r)
        if rho == 0.0 or omega == 0.0:
            return it, -1
        beta = (rho / rho_prev) * (alpha / omega)
        _nb_axpby_p(p, r, v, beta, omega)
        _nb_vcycle(sptr, sidx, sval, dinv, *h, p, phat)
        _nb_matvec(ptr, idx, val, phat, v)
        den = _nb_dot(rhat, v)
        if den == 0.0:
            return it, -1
        alpha = rho / den
        ss = _nb_sub_scaled(r, v, alpha, s)
        if math.sqrt(ss) <= thresh:
            _nb_add_scaled(x, phat, alpha)
            return it + 1, 0
        _nb_vcycle(sptr, sidx, sval, dinv, *h, s, shat)
        _nb_matvec(ptr, idx, val, shat, t)
        tt = _nb_dot(t, t)
        omega = _nb_dot(t, s) / tt if tt != 0.0 else 0.0
        rr = _nb_update(x, phat, shat, alpha, omega, r, s, t)
        if math.sqrt(rr) <= thresh:
            return it + 1, 0
        rho_prev = rho
    return maxiter, 1


@nb.njit(cache=True, parallel=True)
def _nb_axpby_p(p, r, v, beta, omega):
    for i in nb.prange(p.shape[0]):
        p[i] = r[i] + beta * (p[i] - omega * v[i])


@nb.njit(cache=True, parallel=True)
def _nb_sub_scaled(r, v, alpha, s):
    acc = 0.0
    for i in nb.prange(r.shape[0]):
        si = r[i] - alpha * v[i]
        s[i] = si
        acc += si * si
    return acc


@nb.njit(cache=True, parallel=True)
def _nb_add_scaled(x, y, a):
    for i in nb.prange(x.shape[0]):
        x[i] += a * y[i]


@nb.njit(cache=True, parallel=True)
def _nb_update(x, phat, shat, alpha, omega, r, s, t):
    acc = 0.0
    for i in nb.prange(x.shape[0]):
        x[i] += alpha * phat[i] + omega * shat[i]
        ri = s[i] - omega * t[i]
        r[i] = ri
        acc += ri * ri
    return acc


@nb.njit(cache=True)
def _nb_amg_iterate(ptr, idx, val, sptr, sidx, sval, dinv, b, x, normb, tol, maxiter, h, work):
    """Stationary AMG: x += M (b - A x) until ||b - A x|| <= tol ||b||; returns (cycles, status)."""
    r = work[0]
    z = work[1]
    for it in range(maxiter + 1):
        rr = _nb_residual(ptr, idx, val, x, b, r)
        if math.sqrt(rr) <= tol * normb:
            return it, 0
        if it == maxiter:
            break
        _nb_vcycle(sptr, sidx, sval, dinv, *h, r, z)
        _nb_add_scaled(x, z, 1.0)
    return maxiter, 1


class _NumbaHierarchy:
    """pyamg's hierarchy as flat arrays for :func:`_nb_vcycle` (levels >= 1; level 0 is the matrix
    passed to each solve, so a reused hierarchy always smooths the current matrix)."""

    def __init__(self, ml, sweeps: int = 1):
        levels = ml.levels
        nlev = len(levels)
        n_l = np.array([lv.A.shape[0] for lv in levels], dtype=np.int64)
        voff = np.zeros(nlev + 1, dtype=np.int64)
        np.cumsum(n_l, out=voff[1:])

        def flat(mats):
            ptrs, idxs, vals, ptr_off, nnz_off = [], [], [], [0], [0]
            for m in mats:
                m = sp.csr_matrix(m)
                ptrs.append(m.indptr.astype(np.int64))
                idxs.append(m.indices.astype(np.int64))
                vals.append(m.data.astype(np.float64))
                ptr_off.append(ptr_off[-1] + m.shape[0] + 1)
                nnz_off.append(nnz_off[-1] + m.nnz)
            cat = (lambda a, dt: np.concatenate(a).astype(dt) if a else np.zeros(1, dt))
            return (cat(ptrs, np.int64), cat(idxs, np.int64), cat(vals, np.float64),
                    np.array(ptr_off, dtype=np.int64), np.array(nnz_off, dtype=np.int64))

        # level l of the flat A arrays is level l of the hierarchy (slot 0: a placeholder)
        A = flat([sp.csr_matrix((1, 1))] + [lv.A for lv in levels[1:]])
        P = flat([lv.P for lv in levels[:-1]])
        R = flat([lv.R for lv in levels[:-1]])
        coarse = levels[-1].A
        coarse = coarse.toarray() if sp.issparse(coarse) else np.asarray(coarse)
        coarse_inv = np.ascontiguousarray(np.linalg.pinv(coarse), dtype=np.float64)
        n0 = int(n_l[0])
        total = int(voff[-1])
        adinv = np.zeros(total)
        for lev in range(1, nlev):
            m = sp.csr_matrix(levels[lev].A)
            _nb_inv_diagonal(m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data.astype(np.float64),
                             adinv[voff[lev]:voff[lev + 1]], 0)
        self.n = n0
        self.arrays = (np.int64(nlev), n_l, voff, A[0], A[1], A[2], A[3], A[4], adinv,
                       P[0], P[1], P[2], P[3], P[4], R[0], R[1], R[2], R[3], R[4], coarse_inv, np.int64(sweeps),
                       np.zeros(total), np.zeros(total), np.zeros(total))
        self.work = np.zeros((8, n0))
        self.dinv = np.zeros(n0)
        self.sparse = None  # buffers of the sparsified fine-level smoother matrix


class _AmgSetup:
    def __init__(self, ml, numba_hierarchy=None):
        self.ml = ml
        self.nh = numba_hierarchy


def _fine(A):
    return (np.ascontiguousarray(A.indptr), np.ascontiguousarray(A.indices), np.ascontiguousarray(A.data))


class _AmgBase(_ReusingSolver):
    Params = AmgParams

    def _build(self, A):
        import pyamg

        prm = self.params
        if sp.isspmatrix_csr(A) and not A.has_sorted_indices:
            A = A.sorted_indices()  # pyamg's setup expects canonical CSR; the cycles do not
        if prm.smoother == "gs_fb":
            pre, post, sweeps = ("gauss_seidel", {"sweep": "forward"}), ("gauss_seidel", {"sweep": "backward"}), -1
        else:
            pre = post = ("gauss_seidel", {"sweep": "symmetric"})
            sweeps = 1
        if prm.amg == "sa":
            ml = pyamg.smoothed_aggregation_solver(
                A, symmetry=prm.symmetry, presmoother=pre, postsmoother=post,
                max_coarse=prm.max_coarse, max_levels=prm.max_levels)
        else:
            ml = pyamg.ruge_stuben_solver(A, presmoother=pre, postsmoother=post,
                                          max_coarse=prm.max_coarse, max_levels=prm.max_levels)
        use_numba = prm.backend == "numba" and prm.cycle == "V" and _csr_f64(A)
        return _AmgSetup(ml, _NumbaHierarchy(ml, sweeps=sweeps) if use_numba else None)

    def _refresh(self, setup, A) -> None:
        # Gauss-Seidel reads the matrix at call time, so swapping the fine level is consistent;
        # the numba cycle is handed the current matrix at every call.
        setup.ml.levels[0].A = A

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
        tol = self.params.tol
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
        return _bicgstab(A, b, x, normb, self.params.tol, maxiter, _amg_preconditioner(setup.ml, self.params.cycle))


class Pyamg(_AmgBase):
    """pyamg AMG cycles alone as the PPE solver (no Krylov acceleration)."""

    name = "pyamg"

    def _iterate(self, setup, A, b, x, normb, maxiter):
        if setup.nh is not None:
            return self._numba_loop(_nb_amg_iterate, setup, A, b, x, normb, maxiter)
        residuals: list[float] = []
        x = setup.ml.solve(b, x0=x, tol=self.params.tol, maxiter=maxiter, cycle=self.params.cycle,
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
