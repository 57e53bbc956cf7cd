"""What boundary plugins contribute to the PPE of an ISPH step (part of the public API through
``porescale.projection``: ``PPETerms``, ``RowReplacement``).

``PressureProjection.solve`` creates one ``PPETerms`` per solve, lets every selected boundary plugin add to it
(``BoundaryBase.ppe_terms(sim, terms)``), then assembles with ``porescale.projection.ppe_matrix.assemble_ppe``:

* ``unknown`` (n,) bool: particles that are PPE unknowns.  Default: every particle that is not a
  ghost (fluid and solid); a boundary may clear entries (e.g. solid particles far from fluid).
* ``p_fixed`` (n,) float: pressures of the particles that are not unknowns (default 0).
* ``assembly_volume`` (n,) float: the volumes the assembly uses.  Ghost particles get 0 here so
  that their pairs drop out of the ordinary rows; their effect enters through ``ghost_pairs``
  (Eq. 22 elimination).  Every other operator (divergence, pressure force, viscous, number
  density) uses the true volumes.
* ``ghost_pairs``: list of ``porescale.projection.ppe_matrix.GhostPairs`` (row particle i, mirrored real particle j,
  coefficient a_ij', wall pressure p_w), concatenated by ``merged_ghosts()``.
* ``row_replacements``: list of ``RowReplacement``: rows of particles whose PPE row is not the
  Eq. 18 Laplacian (e.g. wall particles whose pressure is extrapolated from the fluid).  Each
  gives, for particle ``i``, the entries ``sum_k coef_k p_{col_k} = rhs_i`` in particle indices.
* ``source_mask`` (n,) bool: where the projection source of Eq. 17 applies (fluid rows); other
  unknown rows get source 0.
* ``dirichlet``: True when some boundary prescribes a pressure (else the gauge is fixed).
* ``auxiliary``: set by the scheme for a solve whose unknown is not the physical pressure
  (homogeneous boundary data; see the field).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np

from porescale.projection.ppe_matrix import is_diagonal_first


@dataclass
class RowReplacement:
    """Rows ``rows[r]``: ``sum_k coef[k] * p[cols[k]] = rhs[r]`` for ``k`` in ``ptr[r]:ptr[r+1]``."""

    rows: np.ndarray  # (m,) particle indices
    ptr: np.ndarray  # (m + 1,)
    cols: np.ndarray  # particle indices
    coef: np.ndarray
    rhs: np.ndarray  # (m,)


@dataclass
class PPETerms:
    unknown: np.ndarray
    p_fixed: np.ndarray
    assembly_volume: np.ndarray
    source_mask: np.ndarray
    ghost_pairs: list = field(default_factory=list)
    row_replacements: list = field(default_factory=list)
    #: set by a boundary that prescribes a pressure level (open boundaries); without one the
    #: system is closed and the scheme fixes the gauge (pins one fluid row, removes the mean)
    dirichlet: bool = False
    #: the solve is for an auxiliary field (the Lagrange multiplier of the density-invariance
    #: correction in ``dfdi``), not the physical pressure: boundaries give homogeneous data
    #: (p_w = 0 at open planes; no body force and no v* in the wall rows)
    auxiliary: bool = False

    @classmethod
    def default(cls, particles, is_ghost: np.ndarray | None = None) -> "PPETerms":
        n = particles.count
        ghost = np.zeros(n, dtype=bool) if is_ghost is None else is_ghost
        vol = particles.volume.copy()
        vol[ghost] = 0.0
        fluid = particles.fluid_mask & ~ghost
        return cls(unknown=~ghost, p_fixed=np.zeros(n), assembly_volume=vol, source_mask=fluid)

    def merged_ghosts(self):
        from porescale.projection.ppe_matrix import GhostPairs

        if not self.ghost_pairs:
            return None
        return GhostPairs(
            row=np.concatenate([g.row for g in self.ghost_pairs]),
            mirror=np.concatenate([g.mirror for g in self.ghost_pairs]),
            coef=np.concatenate([g.coef for g in self.ghost_pairs]),
            p_wall=np.concatenate([np.broadcast_to(g.p_wall, g.row.shape) for g in self.ghost_pairs]),
        )


def apply_row_replacements(system, replacements: list[RowReplacement], p_fixed: np.ndarray,
                           in_place: bool = True) -> np.ndarray:
    """Replace the rows of ``system`` (a ``porescale.projection.ppe_matrix.PPESystem``) named by ``replacements``.

    ``in_place``: write the new matrix over the assembled one's arrays when no output row needs
    more room than the rows before it freed (the usual case: a wall row's extrapolation stencil is
    shorter than its Laplacian row); the assembled matrix is then no longer valid.

    Returns the per-row source mask correction: the replaced rows get their own right-hand side
    in ``system.rhs_offset`` and must receive a zero projection source (the caller zeroes the
    source there).  Columns of fixed particles move to the right-hand side with ``p_fixed``.
    """
    import scipy.sparse as sp

    if not replacements:
        return np.zeros(0, dtype=np.int64)
    row_of = system.row_of
    rows_p = np.concatenate([r.rows for r in replacements])
    if rows_p.size == 0:
        return rows_p
    A = system.matrix.tocsr()
    nrows = A.shape[0]
    r_rows, r_cols, r_vals = [], [], []
    offset = np.zeros(rows_p.size)
    base = 0
    for rep in replacements:
        counts = np.diff(rep.ptr)
        local = np.repeat(np.arange(rep.rows.size), counts)
        cr = row_of[rep.cols]
        fixed = cr < 0
        np.add.at(offset, base + local[fixed], -rep.coef[fixed] * p_fixed[rep.cols[fixed]])
        r_rows.append(row_of[rep.rows][local[~fixed]])
        r_cols.append(cr[~fixed])
        r_vals.append(rep.coef[~fixed])
        offset[base:base + rep.rows.size] += rep.rhs
        base += rep.rows.size
    rr = row_of[rows_p]
    if np.any(rr < 0):
        raise ValueError("a replaced row belongs to a particle that is not a PPE unknown")
    keep = np.ones(nrows, dtype=np.bool_)
    keep[rr] = False
    # scale the replaced rows to the size of the Laplacian rows: an O(1) row among O(1e8) rows
    # (h ~ 1e-5 m) wrecks AMG-preconditioned BiCGStab (measured: stagnation at 3e-3 after 500
    # iterations vs 10 iterations scaled); row scaling does not change the solution
    from porescale.projection.ppe_matrix import matrix_diagonal

    lap_diag = matrix_diagonal(A)[keep]
    scale = float(np.median(np.abs(lap_diag))) if lap_diag.size else 1.0
    if not (np.isfinite(scale) and scale > 0):
        scale = 1.0
    offset *= scale
    e_rows = np.concatenate(r_rows).astype(np.int64)
    order = np.argsort(e_rows, kind="stable")
    e_cols = np.ascontiguousarray(np.concatenate(r_cols)[order], dtype=np.int64)
    e_vals = np.ascontiguousarray(scale * np.concatenate(r_vals)[order], dtype=np.float64)
    eptr = np.zeros(nrows + 1, dtype=np.int64)
    np.cumsum(np.bincount(e_rows, minlength=nrows), out=eptr[1:])
    a_ptr = A.indptr.astype(np.int64, copy=False)
    counts = np.empty(nrows, dtype=np.int64)
    _count_replaced(a_ptr, keep, eptr, e_cols, counts)
    out_ptr = np.zeros(nrows + 1, dtype=np.int64)
    np.cumsum(counts, out=out_ptr[1:])
    a_diag_first = is_diagonal_first(A)
    nnz = int(out_ptr[-1])
    if in_place and A.data.dtype == np.float64 and np.all(out_ptr <= a_ptr):
        # every output row starts at or before its row of A: the rows are written forward over A's
        # arrays (each write lands on entries already read), so no second matrix is allocated
        out_idx, out_val = A.indices, A.data
    else:
        out_idx = np.empty(nnz, dtype=A.indices.dtype)
        out_val = np.empty(nnz, dtype=np.float64)
    diag_first = _fill_replaced(a_ptr, A.indices, A.data, keep, eptr, e_cols, e_vals, out_ptr, out_idx, out_val)
    M = sp.csr_matrix((out_val[:nnz], out_idx[:nnz], out_ptr.astype(A.indices.dtype, copy=False)), shape=A.shape,
                      copy=False)
    M.has_sorted_indices = False
    M.porescale_diagonal_first = bool(diag_first and a_diag_first)
    system.matrix = M
    system.rhs_offset = system.rhs_offset.copy()
    system.rhs_offset[rr] = offset
    system.replaced_rows = rr
    system.row_scale = scale
    return rr


@nb.njit(cache=True)
def _count_replaced(a_ptr, keep, eptr, e_cols, counts):
    """Entries of every output row: A's row where ``keep``, else the distinct columns of the
    replacement entries ``e_cols[eptr[k]:eptr[k+1]]``."""
    for k in range(keep.shape[0]):
        if keep[k]:
            counts[k] = a_ptr[k + 1] - a_ptr[k]
            continue
        c = 0
        for q in range(eptr[k], eptr[k + 1]):
            dup = False
            for q2 in range(eptr[k], q):
                if e_cols[q2] == e_cols[q]:
                    dup = True
                    break
            if not dup:
                c += 1
        counts[k] = c


@nb.njit(cache=True)
def _fill_replaced(a_ptr, a_idx, a_val, keep, eptr, e_cols, e_vals, out_ptr, out_idx, out_val):
    """Copy the kept rows of A; write the replaced rows from their entries (duplicates summed,
    the diagonal moved first when present).  Returns True when every replaced row has its
    diagonal (the kept rows keep A's layout).

    ``out_idx`` / ``out_val`` may be ``a_idx`` / ``a_val`` themselves when ``out_ptr <= a_ptr``
    row by row: rows are processed in order, a kept row is copied forward entry by entry, and a
    replaced row reads only its own entries and what it has written."""
    all_diag = True
    for k in range(keep.shape[0]):
        t = out_ptr[k]
        if keep[k]:
            for q in range(a_ptr[k], a_ptr[k + 1]):
                out_idx[t] = a_idx[q]
                out_val[t] = a_val[q]
                t += 1
            continue
        s = t
        for q in range(eptr[k], eptr[k + 1]):
            j = e_cols[q]
            found = False
            for u in range(s, t):
                if out_idx[u] == j:
                    out_val[u] += e_vals[q]
                    found = True
                    break
            if not found:
                out_idx[t] = j
                out_val[t] = e_vals[q]
                t += 1
        has = False
        for u in range(s, t):
            if out_idx[u] == k:
                if u != s:
                    ji, vi = out_idx[s], out_val[s]
                    out_idx[s], out_val[s] = out_idx[u], out_val[u]
                    out_idx[u], out_val[u] = ji, vi
                has = True
                break
        if not has:
            all_diag = False
    return all_diag


def boundary_offset(system, terms: PPETerms) -> np.ndarray | None:
    """The known part ``c`` of ``A x = c - b`` for new boundary data on an already assembled
    ``system`` with the same pairs, unknowns, ghost coefficients and replaced-row coefficients
    (a second solve within one pair update: only p_w of the ghosts and the replaced rows'
    right-hand sides change).  None when fixed particles carry a non-zero pressure (their
    columns would have to be re-eliminated): the caller then assembles anew."""
    if np.any(terms.p_fixed[~terms.unknown] != 0.0):
        return None
    out = np.zeros(system.nrows)
    g = terms.merged_ghosts()
    if g is not None and len(g.row):
        k = system.row_of[g.row]
        keep = k >= 0
        np.add.at(out, k[keep], -2.0 * g.coef[keep] * g.p_wall[keep])  # Eq. 22 elimination (ppe._fill_rows)
    if terms.row_replacements:
        rr = system.replaced_rows
        if rr is None:
            return None
        out[rr] = system.row_scale * np.concatenate([r.rhs for r in terms.row_replacements])
    return out
