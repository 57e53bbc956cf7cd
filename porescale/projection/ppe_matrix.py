"""Pressure Poisson equation (PPE) of the ISPH projection: Kunz et al. (2015) Eq. 17-19, 6, 22.

Operators (``g_ij`` is the gradient array chosen by ``use_corrected``: ``pairs.grad_w`` =
``grad_i W_ij`` or ``pairs.grad_corr`` = the Bonet–Lok gradient of Eq. 13-16, which need not be
antisymmetric):

* Laplacian, Eq. 18 (MODELS-REFERENCE 4.4), with the regulariser ``eta^2 = 0.01 h^2``::

      (div (1/rho) grad p)_i = sum_j a_ij (p_i - p_j),
      a_ij = V_j * 4 / (rho_i + rho_j) * (r_ij . g_ij) / (r_ij^2 + eta^2)       (< 0 for g = grad W)

* divergence source, Eq. 19: ``(div v)_i = sum_j V_j (v_j - v_i) . g_ij`` (:func:`divergence`);
* pressure-gradient acceleration, Eq. 6 (symmetric form, Morris 2000):
  ``-(grad p / rho)_i = -(1 / rho_i) sum_j V_j (p_i + p_j) g_ij`` (= ``-V_0/rho_i sum_j (p_i+p_j) g_ij``
  for Kunz's uniform ``V_j = V_0``) (:func:`pressure_gradient_force`).

The linear system (:func:`assemble_ppe`)
----------------------------------------
Row ``i`` of Eq. 17 with Eq. 18 reads ``(sum_j a_ij) p_i - sum_j a_ij p_j = b_i``.  The matrix
returned is that operator **multiplied by -1** (positive diagonal; for plain gradients an
M-matrix with non-positive off-diagonals, preferred by AMG)::

      A_ii = -sum_j a_ij            (sum over every neighbour j != i, unknown or not, + ghosts)
      A_ij = +a_ij                  (j != i an unknown; = -|a_ij| when a_ij < 0)

No absolute value is taken: with a corrected gradient an ``a_ij`` may be positive and then so is
``A_ij``, as the formula gives.  The system solved is ``A x = rhs`` with::

      rhs = PPESystem.rhs(b) = rhs_offset - b[rows]

where ``b`` is the particle source of Eq. 17 (e.g. ``divergence(...) / dt``) and ``rhs_offset``
collects everything known:

* **fixed particles** (``unknown[j] == False``, e.g. wall or boundary-layer particles with given
  pressure ``p_fixed[j]``): their column moves to the right-hand side,
  ``rhs_offset_i -= a_ij p_fixed_j``;  their coupling stays in the diagonal;
* **mirrored Dirichlet ghosts**, Eq. 22 (MODELS-REFERENCE 4.6): a ghost ``j'`` of the real
  particle ``j`` with pressure ``p_j' = 2 p_w - p_j`` adds ``a_ij' (p_i - 2 p_w + p_j)`` to row
  ``i``: in the operator form ``diag += a_ij'``, ``coef(i, j) += a_ij'``, ``b_i += 2 p_w a_ij'``;
  in the sign-flipped form stored here ``A_ii -= a_ij'``, ``A_ij -= a_ij'`` (``A_ii`` again when
  ``j == i``; the right-hand side when ``j`` is fixed) and ``rhs_offset_i -= 2 p_w a_ij'``.  The
  ghost coefficients ``a_ij'`` are computed by the caller, e.g. with :func:`ghost_coefficients`
  (the same Eq. 18 coefficient); they are passed as :class:`GhostPairs`.

The CSR pattern is the neighbour list itself, built in numba: one fill pass into slots of each
row's pair count (+ its ghosts), visiting the pairs in column order given by a counting-sort
transpose; a compaction only when entries were left out, a count pass only when a row has no self
pair. The self pair, fixed columns and exact zeros (``a_ij == 0``: pairs at the edge of the
support, neighbours excluded from a corrected sum) are left out; every row stores its diagonal.
Columns are sorted, there are no duplicates (canonical CSR). A row whose diagonal is exactly 0 (an
isolated particle with no neighbour) gets ``A_ii = 1`` (so ``p_i = rhs_i``, which is 0 for a zero
source); ``PPESystem.n_isolated`` counts them.

Null space (MODELS-REFERENCE 4.8)
---------------------------------
Without any Dirichlet contribution (no fixed neighbour and no ghost in any row: closed or
periodic boxes) ``A 1 = 0`` exactly (the rows sum to zero for any gradient); ``has_dirichlet``
says which case the system is.  The assembly leaves such a matrix singular; the projection fixes
the gauge (``porescale.projection.gauge``).  Only the global case is detected: a separate cluster
of unknowns with no Dirichlet contact while another part of the system has one stays singular;
:meth:`PPESystem.floating_components` finds such clusters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np
import scipy.sparse as sp

from porescale.errors import SimulationError
from porescale.interfaces import SolveResult  # noqa: F401  (the contract's; re-exported)

__all__ = [
    "ETA2_FACTOR",
    "GhostPairs",
    "PPESystem",
    "SolveResult",
    "SingularMatrixError",
    "assemble_ppe",
    "ghost_coefficients",
    "apply_laplacian",
    "matrix_diagonal",
    "divergence",
    "pressure_gradient_force",
]

#: eta^2 = ETA2_FACTOR * h^2, the regulariser of Eq. 18 (MODELS-REFERENCE 4.4)
ETA2_FACTOR = 0.01


class SingularMatrixError(SimulationError):
    """The PPE matrix is (numerically) singular: a direct factorisation or ILU broke down.

    Typical causes: a closed/periodic system solved without the projection's gauge, or a cluster of
    unknowns without Dirichlet contact (see ``PPESystem.floating_components``).
    """


@dataclass
class GhostPairs:
    """Mirrored Dirichlet ghosts seen by the PPE rows (Eq. 22; MODELS-REFERENCE 4.6).

    One entry per (row particle ``i``, ghost ``j'``) pair: ``row[k] = i``, ``mirror[k] = j`` (the
    real particle whose mirror image ``j'`` is), ``coef[k] = a_ij'`` (the Eq. 18 coefficient of the
    ghost pair, see :func:`ghost_coefficients`) and ``p_wall[k] = p_w`` (the pressure prescribed on
    the plane that made the ghost).  Entries whose row is not an unknown are ignored.
    """

    row: np.ndarray
    mirror: np.ndarray
    coef: np.ndarray
    p_wall: np.ndarray

    def __post_init__(self):
        self.row = np.ascontiguousarray(self.row, dtype=np.int64).ravel()
        self.mirror = np.ascontiguousarray(self.mirror, dtype=np.int64).ravel()
        self.coef = np.ascontiguousarray(self.coef, dtype=np.float64).ravel()
        self.p_wall = np.ascontiguousarray(np.broadcast_to(self.p_wall, self.row.shape), dtype=np.float64).ravel()
        m = self.row.shape[0]
        if not (self.mirror.shape[0] == m and self.coef.shape[0] == m):
            raise ValueError("GhostPairs arrays must have the same length")

    def __len__(self) -> int:
        return int(self.row.shape[0])


@dataclass
class PPESystem:
    """The assembled PPE: ``matrix @ x = rhs(b)`` for the unknown particles ``rows``.

    Attributes
    ----------
    matrix : scipy.sparse.csr_matrix, (nrows, nrows)
        The sign-flipped Eq. 18 operator ``A`` (see the module docstring); canonical CSR, or
        diagonal-first unsorted rows with ``column_order="pairs"``.
    rhs_offset : (nrows,) float64
        Known contributions (fixed particles, ghosts); the system RHS is ``rhs_offset - b[rows]``.
    rows : (nrows,) int64
        Particle index of every matrix row / unknown (ascending).
    has_dirichlet : bool
        True when some row has a fixed neighbour or a ghost (a non-singular, anchored system).
    dirichlet_rows : (nrows,) bool
        Rows with such a contribution.
    weights : (nrows,) float64
        ``V_i`` of the rows (the left null vector of a closed system for plain gradients).
    n_isolated : int
        Rows whose diagonal was 0 (set to 1).
    """

    matrix: sp.csr_matrix
    rhs_offset: np.ndarray
    rows: np.ndarray
    has_dirichlet: bool = True
    dirichlet_rows: np.ndarray | None = None
    weights: np.ndarray | None = None
    n_isolated: int = 0
    n_particles: int = 0
    p_fixed: np.ndarray | None = field(default=None, repr=False)
    row_of: np.ndarray | None = field(default=None, repr=False)
    #: rows replaced by boundary equations (``boundary_terms.apply_row_replacements``) and their scale
    replaced_rows: np.ndarray | None = field(default=None, repr=False)
    row_scale: float = 1.0
    #: the gauge row of a closed system and its scale (``porescale.projection.gauge.pin_first``)
    pin_row: int = -1
    pin_scale: float | None = None

    @property
    def nrows(self) -> int:
        return int(self.rows.shape[0])

    def rhs(self, source: np.ndarray) -> np.ndarray:
        """System right-hand side for the particle source ``b`` of Eq. 17.

        ``source`` is per particle, shape ``(n_particles,)`` (only ``source[rows]`` is read) or
        already per row, shape ``(nrows,)``.
        """
        b = np.asarray(source, dtype=np.float64)
        if b.shape == (self.n_particles,) and self.n_particles != self.nrows:
            b = b[self.rows]
        elif b.shape != (self.nrows,):
            raise ValueError(f"source must have shape ({self.n_particles},) or ({self.nrows},), got {b.shape}")
        return self.rhs_offset - b

    def pressure(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Per-particle pressure from the solution ``x`` (nrows,): fixed particles get ``p_fixed``."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.nrows,):
            raise ValueError(f"x must have shape ({self.nrows},), got {x.shape}")
        if out is None:
            out = np.zeros(self.n_particles) if self.p_fixed is None else self.p_fixed.astype(np.float64, copy=True)
        if self.nrows == self.n_particles:  # rows are 0..n-1 (ascending unknowns, all particles)
            out[:] = x
        else:
            out[self.rows] = x
        return out

    def floating_components(self) -> list[np.ndarray]:
        """Row-index arrays of the connected clusters of unknowns with no Dirichlet row.

        Empty for a well-posed anchored system; one cluster (all rows) for a closed system (the
        projection's gauge, ``porescale.projection.gauge``, covers exactly that case); more
        clusters mean a singular matrix.
        """
        from scipy.sparse.csgraph import connected_components

        ncomp, labels = connected_components(self.matrix, directed=True, connection="weak")
        anchored = np.zeros(ncomp, dtype=bool)
        if self.dirichlet_rows is not None:
            anchored[labels[self.dirichlet_rows]] = True
        return [np.flatnonzero(labels == c) for c in range(ncomp) if not anchored[c]]


# ---------------------------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------------------------
#: unsigned casts of array indices: numba adds a negative-index wrap-around test to every access
#: with a signed index, which blocks vectorisation of the pair loops (2x on a CSR sum here)
_u = nb.uint64


@nb.njit(cache=True, inline="always")
def _pair_mean_density(rhoi, rhoj):
    """(rho_i + rho_j) / 2, where a NaN density (a wall particle, see :func:`wall_pair_density`)
    takes its partner's: a fluid particle then sees the wall with its own density, as in a
    single-phase flow.  Two NaNs (a wall-wall pair) give 1; such rows are replaced by the walls'
    own equations."""
    if rhoj != rhoj:
        rhoj = rhoi
    if rhoi != rhoi:
        rhoi = rhoj
    if rhoi != rhoi:
        return 1.0
    return 0.5 * (rhoi + rhoj)


@nb.njit(cache=True, inline="always")
def _coef(rx, ry, gx, gy, r, vj, rhoi, rhoj, eta2):
    """a_ij of Eq. 18 (4 / (rho_i + rho_j) = 2 / the pair mean)."""
    return vj * (2.0 / _pair_mean_density(rhoi, rhoj)) * (rx * gx + ry * gy) / (r * r + eta2)


@nb.njit(cache=True)
def _in_row(ptr, idx, rij, r, grad, volume, density, eta2, i, j):
    """True when j is a neighbour of i with a nonzero coefficient."""
    for p in range(ptr[i], ptr[i + 1]):
        if idx[p] == j:
            return _coef(rij[p, 0], rij[p, 1], grad[p, 0], grad[p, 1], r[p], volume[j],
                         density[i], density[j], eta2) != 0.0
    return False


@nb.njit(cache=True, parallel=True)
def _count_rows(rows, row_of, ptr, idx, rij, r, grad, volume, density, eta2,
                gptr, gmirror, gcoef, counts, dirichlet):
    """Entries per matrix row (diagonal included) and whether the row has a Dirichlet contribution."""
    nrows = rows.shape[0]
    for k in nb.prange(nrows):
        i = rows[k]
        c = 1
        d = False
        rho_i = density[i]
        for p in range(_u(ptr[i]), _u(ptr[i + 1])):
            j = idx[p]
            if j == i:
                continue
            ju = _u(j)
            a = _coef(rij[p, 0], rij[p, 1], grad[p, 0], grad[p, 1], r[p], volume[ju], rho_i, density[ju], eta2)
            if a == 0.0:
                continue
            cj = row_of[ju]
            if cj < 0:
                d = True  # a fixed neighbour
            else:
                c += 1
        for g in range(gptr[k], gptr[k + 1]):
            if gcoef[g] == 0.0:
                continue
            d = True
            j = gmirror[g]
            cj = row_of[j]
            if cj < 0 or cj == k:
                continue
            found = _in_row(ptr, idx, rij, r, grad, volume, density, eta2, i, j)
            if not found:
                for g2 in range(gptr[k], g):
                    if gcoef[g2] != 0.0 and gmirror[g2] == j:
                        found = True
                        break
            if not found:
                c += 1
        counts[k] = c
        dirichlet[k] = d


#: row chunks of the parallel counting sort (fixed, so the result does not depend on the threads)
_SORT_CHUNKS = 8


@nb.njit(cache=True, parallel=True)
def _row_sort_order(ptr, idx, ncols, order, cnt, trow, tpair):
    """``order[ptr[i]:ptr[i+1]]`` = the pair indices of row i sorted by column ``idx`` (stable).

    Two counting-sort transposes (O(npairs)): scattering the pairs into column buckets in row
    order and back into their rows in column order leaves every row sorted.  Each transpose runs
    in parallel over ``C`` fixed chunks (rows, then columns) with per-chunk counts and offsets,
    so the result is the serial one.  Measured for 2500 rows of 55 neighbours in cell order:
    0.75 ms serial, against 3.1 ms for sorting the rows one by one (insertion sort).  ``cnt``
    (C, max(ncols, nrows) + 1) int64, ``trow`` and ``tpair`` (>= npairs) are scratch.
    """
    n = ptr.shape[0] - 1
    C = cnt.shape[0]
    # -- transpose 1: pairs into column buckets, rows in ascending order within each bucket
    rb = (n + C - 1) // C
    for c in nb.prange(C):
        for j in range(ncols):
            cnt[c, j] = 0
        for i in range(c * rb, min(n, (c + 1) * rb)):
            for p in range(ptr[i], ptr[i + 1]):
                cnt[c, idx[p]] += 1
    run = 0
    for j in range(ncols):
        for c in range(C):
            t = cnt[c, j]
            cnt[c, j] = run
            run += t
    cstart = np.empty(ncols + 1, dtype=np.int64)
    for j in range(ncols):
        cstart[j] = cnt[0, j]
    cstart[ncols] = run
    for c in nb.prange(C):
        for i in range(c * rb, min(n, (c + 1) * rb)):
            for p in range(ptr[i], ptr[i + 1]):
                j = idx[p]
                q = cnt[c, j]
                trow[q] = i
                tpair[q] = p
                cnt[c, j] = q + 1
    # -- transpose 2: buckets back into rows, columns in ascending order within each row
    cb = (ncols + C - 1) // C
    for c in nb.prange(C):
        for i in range(n):
            cnt[c, i] = 0
        for j in range(c * cb, min(ncols, (c + 1) * cb)):
            for q in range(cstart[j], cstart[j + 1]):
                cnt[c, trow[q]] += 1
    for i in range(n):
        run = ptr[i]
        for c in range(C):
            t = cnt[c, i]
            cnt[c, i] = run
            run += t
    for c in nb.prange(C):
        for j in range(c * cb, min(ncols, (c + 1) * cb)):
            for q in range(cstart[j], cstart[j + 1]):
                i = trow[q]
                t = cnt[c, i]
                order[t] = tpair[q]
                cnt[c, i] = t + 1


@nb.njit(cache=True, parallel=True)
def _fill_rows(rows, row_of, ptr, idx, rij, r, grad, volume, density, eta2, p_fixed,
               gptr, gmirror, gcoef, gpw, order, out_ptr, out_idx, out_val, rhs_offset, isolated,
               counts, dirichlet, overflow, sort_rows):
    """Write every row into its slot ``out_ptr[k]:out_ptr[k+1]`` (diagonal first), visiting its
    pairs in ``order`` (column-sorted, see :func:`_row_sort_order`), then insertion-sort the row:
    linear for the already sorted rows, it only moves the diagonal and the entries ghosts
    appended.  ``counts[k]`` receives the entries written (diagonal included), ``dirichlet[k]``
    whether the row has a fixed neighbour or a ghost.  With
    ``sort_rows`` False the row is left in visiting order (diagonal first: ``order`` is not read
    and no sort is done).  A slot
    may be longer than its row (an upper bound: the entries left out are not written); a row that
    does not fit sets ``overflow[k]`` (its slot content is then invalid)."""
    nrows = rows.shape[0]
    for k in nb.prange(nrows):
        i = rows[k]
        s = out_ptr[k]
        limit = out_ptr[k + 1]
        e = s + 1
        over = False
        d = False
        diag = 0.0
        rhs = 0.0
        rho_i = density[i]
        for q0 in range(_u(ptr[i]), _u(ptr[i + 1])):
            p = _u(order[q0]) if sort_rows else q0
            j = idx[p]
            if j == i:
                continue
            ju = _u(j)
            a = _coef(rij[p, 0], rij[p, 1], grad[p, 0], grad[p, 1], r[p], volume[ju], rho_i, density[ju], eta2)
            if a == 0.0:
                continue
            diag -= a
            cj = row_of[ju]
            if cj < 0:
                rhs -= a * p_fixed[ju]
                d = True
            else:
                if e < limit:
                    out_idx[e] = cj
                    out_val[e] = a
                else:
                    over = True
                e += 1
        for g in range(gptr[k], gptr[k + 1]):
            a = gcoef[g]
            if a == 0.0:
                continue
            d = True
            # a_ij' (p_i - 2 p_w + p_j), sign-flipped
            diag -= a
            rhs -= 2.0 * a * gpw[g]
            j = gmirror[g]
            cj = row_of[j]
            if cj == k:
                diag -= a
            elif cj < 0:
                rhs += a * p_fixed[j]
            else:
                found = False
                for q in range(s + 1, min(e, limit)):
                    if out_idx[q] == cj:
                        out_val[q] -= a
                        found = True
                        break
                if not found:
                    if e < limit:
                        out_idx[e] = cj
                        out_val[e] = -a
                    else:
                        over = True
                    e += 1
        if diag == 0.0:
            diag = 1.0
            isolated[k] = True
        else:
            isolated[k] = False
        counts[k] = e - s
        dirichlet[k] = d
        overflow[k] = over
        if s >= limit:
            overflow[k] = True
            continue
        out_idx[s] = k
        out_val[s] = diag
        rhs_offset[k] = rhs
        if over or not sort_rows:
            continue
        # insertion sort of the row by column
        for q in range(s + 1, e):
            cq = out_idx[q]
            vq = out_val[q]
            t = q - 1
            while t >= s and out_idx[t] > cq:
                out_idx[t + 1] = out_idx[t]
                out_val[t + 1] = out_val[t]
                t -= 1
            out_idx[t + 1] = cq
            out_val[t + 1] = vq


@nb.njit(cache=True)
def _compact_rows(src_ptr, counts, idx, val, dst_ptr):
    """Move the first ``counts[k]`` entries of every slot down to the exact CSR layout ``dst_ptr``,
    in place: every row moves towards the front (dst_ptr[k] <= src_ptr[k]) and the rows go in
    order, so no entry is overwritten before it is read (serial; one pass over the entries, no
    second copy of the matrix)."""
    for k in range(counts.shape[0]):
        s = src_ptr[k]
        t = dst_ptr[k]
        if s != t:
            for q in range(counts[k]):
                idx[t + q] = idx[s + q]
                val[t + q] = val[s + q]


@nb.njit(cache=True, parallel=True)
def _laplacian(ptr, idx, rij, r, grad, volume, density, eta2, p, out):
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        acc = 0.0
        for q in range(ptr[i], ptr[i + 1]):
            j = idx[q]
            a = _coef(rij[q, 0], rij[q, 1], grad[q, 0], grad[q, 1], r[q], volume[j], density[i], density[j], eta2)
            acc += a * (p[i] - p[j])
        out[i] = acc


@nb.njit(cache=True, parallel=True)
def _divergence(ptr, idx, grad, volume, vel, out):
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        acc = 0.0
        ui = vel[i, 0]
        wi = vel[i, 1]
        for q in range(_u(ptr[i]), _u(ptr[i + 1])):
            j = _u(idx[q])
            acc += volume[j] * ((vel[j, 0] - ui) * grad[q, 0] + (vel[j, 1] - wi) * grad[q, 1])
        out[i] = acc


@nb.njit(cache=True, parallel=True)
def _pressure_force(ptr, idx, grad, volume, density, p, pair_density, out):
    """Eq. 6, -(1/rho_i) sum_j V_j (p_i + p_j) g_ij, or with ``pair_density``
    -sum_j V_j (p_j - p_i) (2 / (rho_i + rho_j)) g_ij (the pair coefficient of Eq. 18)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        ax = 0.0
        ay = 0.0
        pi = p[i]
        ri = density[i]
        for q in range(_u(ptr[i]), _u(ptr[i + 1])):
            j = _u(idx[q])
            if pair_density:
                s = volume[j] * (p[j] - pi) / _pair_mean_density(ri, density[j])
            else:
                s = volume[j] * (pi + p[j])
            ax += s * grad[q, 0]
            ay += s * grad[q, 1]
        scale = 1.0 if pair_density else (1.0 / ri if ri == ri else 0.0)  # NaN: a wall row (unused)
        out[i, 0] = -ax * scale
        out[i, 1] = -ay * scale


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------
_SCRATCH: dict[str, np.ndarray] = {}


def _scratch(npairs: int, n: int):
    """Scratch arrays of the assembly, kept between calls: fresh memory is page-faulted in at a
    few GB/s on small VMs, which costs as much as the sort pass itself (docs/performance.md)."""
    out = []
    for name, size, dtype in (("order", npairs, np.int64), ("trow", npairs, np.int32), ("tpair", npairs, np.int64)):
        buf = _SCRATCH.get(name)
        if buf is None or buf.shape[0] < size or buf.shape[0] > 2 * size + 1024:
            buf = np.empty(size + size // 32 + 64, dtype=dtype)
            _SCRATCH[name] = buf
        out.append(buf[:size] if name == "order" else buf)
    cnt = _SCRATCH.get("cnt")
    if cnt is None or cnt.shape[1] < n + 1:
        cnt = np.empty((_SORT_CHUNKS, n + 1 + n // 32 + 64), dtype=np.int64)
        _SCRATCH["cnt"] = cnt
    order, trow, tpair = out
    return order, cnt, trow, tpair


def _per_particle(values, n: int, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {a.shape}")
    return np.ascontiguousarray(a)


def _gradient(pairs, use_corrected: bool) -> np.ndarray:
    g = pairs.grad_corr if use_corrected else pairs.grad_w
    if g is None:
        raise ValueError("the pair cache has no gradient filled")
    return g


def ghost_coefficients(rij, grad, volume_ghost, density_row, density_ghost, h: float) -> np.ndarray:
    """Eq. 18 coefficients ``a_ij'`` of ghost pairs, from their geometry (vectorised numpy).

    ``rij`` (m, 2) = ``r_i - r_j'``, ``grad`` (m, 2) = the gradient of the pair (e.g.
    ``dW/dr(|rij|) rij/|rij|``), ``volume_ghost`` = ``V_j' = V_j``, densities ``rho_i`` and
    ``rho_j' = rho_j`` (scalars or (m,)).
    """
    rij = np.asarray(rij, dtype=np.float64).reshape(-1, 2)
    grad = np.asarray(grad, dtype=np.float64).reshape(-1, 2)
    r2 = np.einsum("ij,ij->i", rij, rij)
    dot = np.einsum("ij,ij->i", rij, grad)
    eta2 = ETA2_FACTOR * float(h) ** 2
    return np.asarray(volume_ghost) * 4.0 / (np.asarray(density_row) + np.asarray(density_ghost)) * dot / (r2 + eta2)


def assemble_ppe(pairs, volume, density, h: float | None = None, unknown=None, p_fixed=None,
                 ghosts: GhostPairs | None = None, use_corrected: bool = False,
                 column_order: str = "sorted") -> PPESystem:
    """Assemble the sign-flipped PPE matrix of Kunz Eq. 17-18 (with Eq. 22 ghosts) as scipy CSR.

    Parameters
    ----------
    pairs : PairCache
        ``ptr``, ``idx``, ``rij``, ``r`` and the gradient (``grad_w``, or ``grad_corr`` when
        ``use_corrected``).
    volume, density : (n,) float64 or scalars
        ``V_j`` and ``rho_i`` per particle.
    h : float, optional
        Smoothing length for ``eta^2 = 0.01 h^2`` (default ``pairs.h``).
    unknown : (n,) bool, optional
        Particles that are unknowns (matrix rows, in ascending particle order); default all.
        The others are fixed at ``p_fixed``: their columns move to the right-hand side.
    p_fixed : (n,) float64, optional
        Pressures of the fixed particles (entries of unknowns are ignored); default 0.
    ghosts : GhostPairs, optional
        Mirrored Dirichlet ghosts (Eq. 22), eliminated as in the module docstring.
    use_corrected : bool
        Use ``pairs.grad_corr`` (Bonet–Lok, Eq. 13-16; the matrix is then non-symmetric).
    column_order : "sorted" | "pairs"
        "sorted": canonical CSR (columns ascending; two counting-sort transposes of the pair
        lists, about a third of the assembly time).  "pairs": each row holds its diagonal first,
        then its neighbours in the pair-cache order and the ghost entries; no sort, no
        duplicates, ``has_sorted_indices`` False.  Every solver here, scipy's products and
        :func:`matrix_diagonal` accept it; the time-stepping schemes use it.

    Returns
    -------
    PPESystem
        ``matrix``, ``rhs_offset``, ``rows`` (+ ``has_dirichlet``, ...); solve
        ``matrix @ x = system.rhs(b)`` and get the particle pressures with ``system.pressure(x)``.
    """
    n = pairs.n
    h = pairs.h if h is None else float(h)
    eta2 = ETA2_FACTOR * h * h
    vol = _per_particle(volume, n, "volume")
    rho = _per_particle(density, n, "density")
    grad = np.ascontiguousarray(_gradient(pairs, use_corrected))
    if unknown is None:
        rows = np.arange(n, dtype=np.int64)
        row_of = rows.copy()
    else:
        unknown = np.asarray(unknown, dtype=bool)
        if unknown.shape != (n,):
            raise ValueError(f"unknown must have shape ({n},), got {unknown.shape}")
        rows = np.flatnonzero(unknown).astype(np.int64)
        row_of = np.full(n, -1, dtype=np.int64)
        row_of[rows] = np.arange(rows.shape[0], dtype=np.int64)
    pf = np.zeros(n) if p_fixed is None else _per_particle(p_fixed, n, "p_fixed")
    nrows = rows.shape[0]

    # ghosts, grouped by matrix row
    if ghosts is not None and len(ghosts):
        if ghosts.row.min() < 0 or ghosts.row.max() >= n or ghosts.mirror.min() < 0 or ghosts.mirror.max() >= n:
            raise ValueError("GhostPairs.row / mirror must be particle indices in [0, n)")
        grow = row_of[ghosts.row]
        keep = grow >= 0
        order = np.argsort(grow[keep], kind="stable")
        gk = grow[keep][order]
        gmirror = np.ascontiguousarray(ghosts.mirror[keep][order])
        gcoef = np.ascontiguousarray(ghosts.coef[keep][order])
        gpw = np.ascontiguousarray(ghosts.p_wall[keep][order])
        gptr = np.zeros(nrows + 1, dtype=np.int64)
        np.cumsum(np.bincount(gk, minlength=nrows), out=gptr[1:])
    else:
        gmirror = np.zeros(0, np.int64)
        gcoef = np.zeros(0)
        gpw = np.zeros(0)
        gptr = np.zeros(nrows + 1, dtype=np.int64)

    if column_order not in ("sorted", "pairs"):
        raise ValueError(f"column_order must be 'sorted' or 'pairs', got {column_order!r}")
    sort_rows = column_order == "sorted"
    args = (rows, row_of, pairs.ptr, pairs.idx, pairs.rij, pairs.r, grad, vol, rho, eta2)
    # visiting order (sort_rows False): the pair index itself, no order array is read
    order = getattr(pairs, "column_order", None) if sort_rows else np.zeros(0, dtype=np.int64)
    if sort_rows and (order is None or order.shape[0] != pairs.idx.shape[0]):
        # depends on the neighbour lists only: kept on the pair cache until its next fill
        order, cnt, trow, tpair = _scratch(pairs.idx.shape[0], n)
        _row_sort_order(pairs.ptr, pairs.idx, n, order, cnt, trow, tpair)
        order = order.copy()
        try:
            pairs.column_order = order
        except AttributeError:  # a pairs-like object without the slot
            pass
    counts = np.empty(nrows, dtype=np.int64)
    dirichlet = np.empty(nrows, dtype=np.bool_)
    overflow = np.empty(nrows, dtype=np.bool_)
    rhs_offset = np.empty(nrows)
    isolated = np.empty(nrows, dtype=np.bool_)
    gcount = np.diff(gptr)
    big = int(pairs.idx.shape[0]) + int(gcount.sum()) >= np.iinfo(np.int32).max
    itype = np.int64 if big else np.int32

    def fill(slots):
        """One fill pass into the slots ``slots`` (an upper bound or the exact row lengths)."""
        out_ptr = np.zeros(nrows + 1, dtype=np.int64)
        np.cumsum(slots, out=out_ptr[1:])
        out_idx = np.empty(int(out_ptr[-1]), dtype=itype)
        out_val = np.empty(int(out_ptr[-1]), dtype=np.float64)
        _fill_rows(*args, pf, gptr, gmirror, gcoef, gpw, order, out_ptr, out_idx, out_val, rhs_offset,
                   isolated, counts, dirichlet, overflow, sort_rows)
        return out_ptr, out_idx, out_val

    # one pass into slots of the row's pair count (+ its ghosts): the self pair's slot holds the
    # diagonal, so every row fits unless it has no self pair; then the exact two-pass layout
    slots = (pairs.ptr[rows + 1] - pairs.ptr[rows]) + gcount
    out_ptr, out_idx, out_val = fill(slots)
    has_dirichlet = bool(dirichlet.any())
    if overflow.any():
        _count_rows(*args, gptr, gmirror, gcoef, counts, dirichlet)
        out_ptr, out_idx, out_val = fill(counts.copy())
    nnz = int(counts.sum())
    if nnz != int(out_ptr[-1]):
        dst_ptr = np.zeros(nrows + 1, dtype=np.int64)
        np.cumsum(counts, out=dst_ptr[1:])
        _compact_rows(out_ptr, counts, out_idx, out_val, dst_ptr)
        out_ptr, out_idx, out_val = dst_ptr, out_idx[:nnz], out_val[:nnz]

    indptr = out_ptr.astype(itype, copy=False)
    matrix = sp.csr_matrix((out_val, out_idx, indptr), shape=(nrows, nrows))
    matrix.has_sorted_indices = sort_rows
    matrix.has_canonical_format = sort_rows
    matrix.porescale_diagonal_first = not sort_rows  # unique columns, the diagonal first in every row
    return PPESystem(
        matrix=matrix, rhs_offset=rhs_offset, rows=rows, has_dirichlet=has_dirichlet,
        dirichlet_rows=dirichlet, weights=vol[rows].copy(),
        n_isolated=int(np.count_nonzero(isolated)), n_particles=n,
        p_fixed=None if p_fixed is None else pf, row_of=row_of,
    )


@nb.njit(cache=True)
def _csr_diagonal(indptr, indices, data, out):
    """Diagonal of a canonical (sorted, duplicate-free) CSR matrix by binary search per row."""
    for i in range(out.shape[0]):
        end = indptr[i + 1]
        lo = lower_bound(indices, indptr[i], end, i)
        out[i] = data[lo] if lo < end and indices[lo] == i else 0.0


@nb.njit(cache=True, inline="always")
def lower_bound(sorted_values, lo, hi, value):
    """The first position in ``sorted_values[lo:hi]`` (ascending) whose entry is not below
    ``value`` (``hi`` when there is none)."""
    while lo < hi:
        mid = (lo + hi) // 2
        if sorted_values[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo


@nb.njit(cache=True)
def _csr_diagonal_scan(indptr, indices, data, out):
    """Diagonal of any CSR matrix (unsorted columns, duplicates summed) by a scan of each row."""
    for i in range(out.shape[0]):
        d = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] == i:
                d += data[k]
        out[i] = d


def is_diagonal_first(matrix) -> bool:
    """Whether ``matrix`` is a PPE matrix of ``column_order="pairs"`` (unique columns, the diagonal
    first in every row): the flag ``porescale_diagonal_first`` that the assembly sets on it."""
    return bool(matrix.__dict__.get("porescale_diagonal_first", False))


def matrix_diagonal(matrix) -> np.ndarray:
    """``matrix.diagonal()`` of a square CSR matrix; compiled binary search when it is canonical
    (as :func:`assemble_ppe` returns it: 0.025 ms against 0.13 ms for the Taylor-Green PPE)."""
    if sp.isspmatrix_csr(matrix) and matrix.has_canonical_format and matrix.shape[0] == matrix.shape[1]:
        out = np.empty(matrix.shape[0])
        _csr_diagonal(matrix.indptr, matrix.indices, matrix.data, out)
        return out
    if is_diagonal_first(matrix) and sp.isspmatrix_csr(matrix):
        return matrix.data[matrix.indptr[:-1]].copy()
    if sp.isspmatrix_csr(matrix) and matrix.shape[0] == matrix.shape[1] and matrix.dtype == np.float64:
        out = np.empty(matrix.shape[0])
        _csr_diagonal_scan(matrix.indptr, matrix.indices, matrix.data, out)
        return out
    return np.asarray(matrix.diagonal())


def apply_laplacian(pairs, volume, density, pressure, h: float | None = None, use_corrected: bool = False,
                    out: np.ndarray | None = None) -> np.ndarray:
    """Matrix-free Eq. 18 on every particle: ``out_i = sum_j a_ij (p_i - p_j)`` (n,).

    This is the operator itself (not sign-flipped), over all neighbours; a reference for the
    assembled matrix (for all-unknown rows ``A p = -out``).
    """
    n = pairs.n
    h = pairs.h if h is None else float(h)
    p = _per_particle(pressure, n, "pressure")
    out = np.empty(n) if out is None else out
    _laplacian(pairs.ptr, pairs.idx, pairs.rij, pairs.r, np.ascontiguousarray(_gradient(pairs, use_corrected)),
               _per_particle(volume, n, "volume"), _per_particle(density, n, "density"),
               ETA2_FACTOR * h * h, p, out)
    return out


def divergence(pairs, volume, velocity, use_corrected: bool = False, out: np.ndarray | None = None) -> np.ndarray:
    """Velocity divergence of Eq. 19: ``(div v)_i = sum_j V_j (v_j - v_i) . g_ij`` (n,).

    With the first-order corrected gradient (``use_corrected``, Eq. 15-16) it is exact for
    linear velocity fields, truncated supports included.  The PPE source of the divergence-free
    projection is ``b = div v* / dt`` (Eq. 17 left).
    """
    n = pairs.n
    vel = np.ascontiguousarray(velocity, dtype=np.float64)
    if vel.shape != (n, 2):
        raise ValueError(f"velocity must have shape ({n}, 2), got {vel.shape}")
    out = np.empty(n) if out is None else out
    _divergence(pairs.ptr, pairs.idx, np.ascontiguousarray(_gradient(pairs, use_corrected)),
                _per_particle(volume, n, "volume"), vel, out)
    return out


def wall_pair_density(density: np.ndarray, solid: np.ndarray) -> np.ndarray:
    """The density array for the pair coefficients of Eq. 18 and of the pair-density pressure
    force, with NaN at the wall particles: in a fluid-wall pair the wall then takes the fluid
    particle's density (``_pair_mean_density``).  With the wall particles' own density (the
    scene assigns them one of the fluids'), a fluid of another density sees its wall through
    2 / (rho_f + rho_wall) instead of 1 / rho_f.  Measured on the five-pillar drainage at rest
    (water 1000, FC-43 and the walls 1800): the pressure-increment map of the incremental
    projection then has a mode growing by 1.0224 a step along the plates in the water, against
    1.0003 with this array (docs/validation/30-drainage.md, section 5)."""
    out = np.array(density, dtype=np.float64, copy=True)
    out[np.asarray(solid, dtype=bool)] = np.nan
    return out


def pressure_gradient_force(pairs, volume, density, pressure, use_corrected: bool = False,
                            out: np.ndarray | None = None, form: str = "eq6") -> np.ndarray:
    """Pressure acceleration -(grad p / rho)_i (n, 2); the velocity update of Eq. 21 is ``v += dt * out``.

    ``form="eq6"``: Kunz Eq. 6 (Morris 2000, symmetric sum), ``-(1/rho_i) sum_j V_j (p_i + p_j) g_ij``.
    With a plain gradient a constant pressure offset acts on truncated supports
    (MODELS-REFERENCE 4.5); with the corrected gradient (``sum_j V_j g_ij = 0``) it does not.

    ``form="pair_density"``: ``-sum_j V_j (p_j - p_i) 2 / (rho_i + rho_j) g_ij``, the same pair
    coefficient 2 / (rho_i + rho_j) (the harmonic mean of 1/rho) as the Eq. 18 Laplacian.  Across a
    density jump Eq. 6 divides by the particle's own density while the PPE assumed the pair mean,
    so the correction of a light particle next to a heavy one overshoots by up to
    (rho_i + rho_j) / (2 rho_i) (measured: a water drop in air, ratio 1000, blows up in 4 steps
    with Eq. 6).  At one density and with the corrected gradient both forms are identical.
    """
    n = pairs.n
    out = np.empty((n, 2)) if out is None else out
    if form not in ("eq6", "pair_density"):
        raise ValueError(f"form must be 'eq6' or 'pair_density', got {form!r}")
    _pressure_force(pairs.ptr, pairs.idx, np.ascontiguousarray(_gradient(pairs, use_corrected)),
                    _per_particle(volume, n, "volume"), _per_particle(density, n, "density"),
                    _per_particle(pressure, n, "pressure"), form == "pair_density", out)
    return out
