"""Numba back end of the AMG solvers (``backend="numba"``).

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
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import scipy.sparse as sp

from porescale.projection.ppe_matrix import is_diagonal_first, lower_bound


def _layout(A) -> int:
    """Row layout code of :func:`_nb_inv_diagonal`: 1 canonical, 2 diagonal-first unique columns
    (the flag ``porescale_diagonal_first`` that ``assemble_ppe`` sets; in-place edits of the values
    keep it, copies drop it), else 0."""
    if A.has_canonical_format:
        return 1
    return 2 if is_diagonal_first(A) else 0


def _csr_f64(A) -> bool:
    return (sp.isspmatrix_csr(A) or isinstance(A, sp.csr_array)) and A.dtype == np.float64 \
        and A.indices.dtype in (np.int32, np.int64)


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
            lo = lower_bound(idx, ptr[i], ptr[i + 1], i)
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
            """The CSR arrays of ``mats`` one after the other, written straight into the result
            (no per-matrix converted copies beside it)."""
            mats = [sp.csr_matrix(m) for m in mats]
            ptr_off = np.zeros(len(mats) + 1, dtype=np.int64)
            nnz_off = np.zeros(len(mats) + 1, dtype=np.int64)
            np.cumsum([m.shape[0] + 1 for m in mats], out=ptr_off[1:])
            np.cumsum([m.nnz for m in mats], out=nnz_off[1:])
            ptr = np.zeros(max(int(ptr_off[-1]), 1), dtype=np.int64)
            idx = np.zeros(max(int(nnz_off[-1]), 1), dtype=np.int64)
            val = np.zeros(max(int(nnz_off[-1]), 1), dtype=np.float64)
            for k, m in enumerate(mats):
                ptr[ptr_off[k]:ptr_off[k + 1]] = m.indptr
                idx[nnz_off[k]:nnz_off[k + 1]] = m.indices
                val[nnz_off[k]:nnz_off[k + 1]] = m.data
            return ptr, idx, val, ptr_off, nnz_off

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
