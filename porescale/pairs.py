"""Per-step pair cache aligned with the CSR neighbour list.

For every stored pair ``p`` (row ``i``, column ``j = idx[p]``) the cache holds

* ``rij[p] = r_i - r_j`` (minimum image in periodic directions), ``r[p] = |rij[p]|``;
* ``w[p] = W(r, h)`` from ``kernel.evaluate``;
* ``grad_w[p] = grad_i W(r_ij, h) = dW/dr * rij / r`` (exactly zero where ``r == 0``, i.e. the
  self pair, so no NaN appears).

``dW/dr`` itself is not stored (no model reads it; 8 bytes a pair): ``dwdr`` evaluates it on
access.

``w_corr`` and ``grad_corr`` are what models read; by default they *are* ``w`` and ``grad_w``
(the same array objects); a kernel-correction model (Bonet & Lok 1999; Kunz et al. 2015
Eq. 13-16) replaces them with corrected copies.

The fill is a geometry pass (parallel over rows, gathering ``position[j]``: rij and r), then,
in blocks of ``_BLOCK`` pairs, ``kernel.evaluate(r, h, w, dwdr)`` (the kernel's own parallel
loop) into a block-sized ``dwdr`` scratch and a vectorised gradient pass
``grad_w = dwdr / r * rij`` (parallel over pairs) while the block is in cache.  The
arrays are views of buffers with ~3 % headroom, so ``refill`` after a neighbour-list rebuild
that changed the pair count a little allocates nothing (fresh memory is page-faulted in at a
few GB/s, which on small VMs can cost as much as the fill itself; see docs/performance.md).

Minimum image: ``d - L * rint(d / L)`` on the raw positions, valid for any offset.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from porescale.neighbours import NeighbourList, _capacity, min_image

__all__ = ["PairCache", "row_of_pair", "pair_sum_scalar", "pair_sum_vector"]

#: pairs per block of the kernel / gradient pass (1 MB of dW/dr scratch)
_BLOCK = 1 << 17


# ---------------------------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True, error_model="numpy")
def _fill_geometry(position, ptr, idx, lx, ly, inv_lx, inv_ly, rij, r):
    """rij = r_i - r_j (minimum image where ``lx``/``ly`` != 0), r = |rij|; parallel over rows.

    The periodic test is hoisted out of the loops: the minimum image costs a rint per
    component, about a third of this pass, and is the identity when nothing is periodic.
    """
    n = ptr.shape[0] - 1
    if lx != 0.0 or ly != 0.0:
        for i in nb.prange(n):
            xi = position[i, 0]
            yi = position[i, 1]
            for p in range(ptr[i], ptr[i + 1]):
                j = idx[p]
                dx = min_image(xi - position[j, 0], lx, inv_lx)
                dy = min_image(yi - position[j, 1], ly, inv_ly)
                rij[p, 0] = dx
                rij[p, 1] = dy
                r[p] = np.sqrt(dx * dx + dy * dy)
    else:
        for i in nb.prange(n):
            xi = position[i, 0]
            yi = position[i, 1]
            for p in range(ptr[i], ptr[i + 1]):
                j = idx[p]
                dx = xi - position[j, 0]
                dy = yi - position[j, 1]
                rij[p, 0] = dx
                rij[p, 1] = dy
                r[p] = np.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _fill_gradient(rij, r, dwdr, grad):
    """grad[p] = dwdr[p] / r[p] * rij[p], exactly 0 where r[p] == 0 (parallel over pairs).

    ``error_model="numpy"`` drops Python's zero-division check so the loop vectorises; the
    ``r > 0`` select keeps the self pair at 0 (no NaN).
    """
    for p in nb.prange(r.shape[0]):
        rr = r[p]
        s = dwdr[p] / rr if rr > 0.0 else 0.0
        grad[p, 0] = rij[p, 0] * s
        grad[p, 1] = rij[p, 1] * s


@nb.njit(cache=True, parallel=True)
def _row_of_pair(ptr, out):
    for i in nb.prange(ptr.shape[0] - 1):
        for p in range(ptr[i], ptr[i + 1]):
            out[p] = i


def row_of_pair(ptr: np.ndarray) -> np.ndarray:
    """Row index ``i`` of every pair ``p`` of a CSR structure, (npairs,) int32."""
    ptr = np.ascontiguousarray(ptr, dtype=np.int64)
    out = np.empty(int(ptr[-1]), dtype=np.int32)
    _row_of_pair(ptr, out)
    return out


@nb.njit(cache=True, parallel=True)
def pair_sum_scalar(ptr, values_per_pair):
    """Per-row sums ``out[i] = sum_{p in row i} values_per_pair[p]``, (n,) float64 (parallel over rows)."""
    n = ptr.shape[0] - 1
    out = np.empty(n, dtype=np.float64)
    for i in nb.prange(n):
        acc = 0.0
        for p in range(ptr[i], ptr[i + 1]):
            acc += values_per_pair[p]
        out[i] = acc
    return out


@nb.njit(cache=True, parallel=True)
def pair_sum_vector(ptr, values_per_pair):
    """Per-row sums of an (npairs, 2) array, (n, 2) float64 (parallel over rows)."""
    n = ptr.shape[0] - 1
    out = np.empty((n, 2), dtype=np.float64)
    for i in nb.prange(n):
        ax = 0.0
        ay = 0.0
        for p in range(ptr[i], ptr[i + 1]):
            ax += values_per_pair[p, 0]
            ay += values_per_pair[p, 1]
        out[i, 0] = ax
        out[i, 1] = ay
    return out


# ---------------------------------------------------------------------------------------------
# the cache
# ---------------------------------------------------------------------------------------------
class PairCache:
    """Pair geometry and kernel values for every entry of a CSR neighbour list.

    Attributes
    ----------
    ptr, idx : the CSR structure (shared with the ``NeighbourList``, not copied)
    rij : (npairs, 2) float64, ``r_i - r_j`` (minimum image)
    r : (npairs,) float64, ``|rij|``
    w : (npairs,) float64, kernel value
    dwdr : (npairs,) float64, radial derivative, evaluated on access (not stored)
    grad_w : (npairs, 2) float64, ``dW/dr * rij / r`` (0 where ``r == 0``)
    w_corr, grad_corr : the kernel and gradient models read; ``w`` and ``grad_w`` by default.
        A correction may set ``w_corr`` to a function of no arguments: it is then evaluated on
        the first access after the correction (the corrected kernel values are 8 bytes a pair
        that no built-in model reads)
    h : smoothing length; kernel : the kernel object
    """

    def __init__(self, nlist: NeighbourList, kernel, h: float, box_lo, box_hi, periodic):
        self.nlist = nlist
        self.ptr = nlist.ptr
        self.idx = nlist.idx
        self.kernel = kernel
        self.h = float(h)
        lo = (float(box_lo[0]), float(box_lo[1]))
        hi = (float(box_hi[0]), float(box_hi[1]))
        per = (bool(periodic[0]), bool(periodic[1]))
        self.box_lo, self.box_hi, self.periodic = lo, hi, per
        self._lx = hi[0] - lo[0] if per[0] else 0.0
        self._ly = hi[1] - lo[1] if per[1] else 0.0
        for d, length in enumerate((self._lx, self._ly)):
            if per[d] and not length > 0.0:
                raise ValueError(f"periodic direction {'xy'[d]} needs box_hi > box_lo")
        self._bufs = None
        self._corrected_buf = None
        self._allocate(nlist.npairs)

    # -- construction --------------------------------------------------------------------------
    @classmethod
    def build(
        cls,
        position,
        nlist: NeighbourList,
        kernel,
        h: float,
        box_lo=(0.0, 0.0),
        box_hi=(1.0, 1.0),
        periodic=(False, False),
    ) -> "PairCache":
        """Allocate the arrays for ``nlist`` and fill them for ``position``."""
        cache = cls(nlist, kernel, h, box_lo, box_hi, periodic)
        cache._fill(position)
        return cache

    def refill(self, position, nlist: NeighbourList | None = None) -> "PairCache":
        """Refill for new positions (and optionally a new neighbour list, of any number of rows).

        The buffers are reused when the pairs fit (same count, or up to the ~3 % headroom they
        were allocated with), otherwise reallocated; the public arrays are views of the first
        ``npairs`` rows.  ``w_corr`` / ``grad_corr`` are reset to ``w`` / ``grad_w`` (a
        correction model must re-apply itself after a refill).
        """
        if nlist is not None:  # any number of rows: particles may have been inserted or removed
            self.nlist = nlist
            self.ptr = nlist.ptr
            self.idx = nlist.idx
            self._allocate(nlist.npairs)
        self._fill(position)
        return self

    def _allocate(self, npairs: int) -> None:
        """Point the arrays at buffers of at least ``npairs`` rows (reused when they fit)."""
        bufs = self._bufs
        if bufs is None or not (npairs <= bufs[1].shape[0] <= 2 * _capacity(npairs)):
            # drop the old buffers first so the peak is one set, not two
            self._bufs = bufs = None
            self._corrected_buf = None
            self.rij = self.r = self.w = self.grad_w = self.w_corr = self.grad_corr = None
            cap = _capacity(npairs)
            bufs = (np.empty((cap, 2)), np.empty(cap), np.empty(cap), np.empty((cap, 2)))
            self._bufs = bufs
        self.rij = bufs[0][:npairs]
        self.r = bufs[1][:npairs]
        self.w = bufs[2][:npairs]
        self.grad_w = bufs[3][:npairs]
        self.w_corr = self.w
        self.grad_corr = self.grad_w

    def _fill(self, position) -> None:
        position = np.ascontiguousarray(position, dtype=np.float64)
        if position.ndim != 2 or position.shape != (self.n, 2):
            raise ValueError(f"position must have shape ({self.n}, 2), got {position.shape}")
        lx, ly = self._lx, self._ly
        _fill_geometry(
            position, self.ptr, self.idx, lx, ly, 1.0 / lx if lx else 0.0, 1.0 / ly if ly else 0.0,
            self.rij, self.r,
        )
        n = self.r.shape[0]
        scratch = np.empty(min(n, _BLOCK))
        for s in range(0, n, _BLOCK):
            e = min(n, s + _BLOCK)
            d = scratch[: e - s]
            self.kernel.evaluate(self.r[s:e], self.h, self.w[s:e], d)
            _fill_gradient(self.rij[s:e], self.r[s:e], d, self.grad_w[s:e])
        self.w_corr = self.w
        self.grad_corr = self.grad_w
        #: per-row column sort of the pairs, made by the first PPE assembly on these pairs
        self.column_order = None

    def corrected_gradient_buffer(self) -> np.ndarray:
        """An (npairs, 2) float64 array for a correction to write ``grad_corr`` into: the same
        buffer every fill (allocated on first use, with the cache's headroom), so that a step
        does not fault in fresh pages for it.  Its content is invalid after the next refill."""
        cap = self._bufs[1].shape[0]
        if self._corrected_buf is None or self._corrected_buf.shape[0] != cap:
            self._corrected_buf = np.empty((cap, 2))
        return self._corrected_buf[: self.npairs]

    # -- derived on access ----------------------------------------------------------------------
    @property
    def dwdr(self) -> np.ndarray:
        """dW/dr of every pair (a fresh array: the cache does not store it)."""
        w = np.empty_like(self.r)
        d = np.empty_like(self.r)
        self.kernel.evaluate(self.r, self.h, w, d)
        return d

    @property
    def w_corr(self) -> np.ndarray:
        v = self._w_corr
        if callable(v):
            v = self._w_corr = v()
        return v

    @w_corr.setter
    def w_corr(self, value) -> None:
        self._w_corr = value

    # -- sizes ---------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return int(self.ptr.shape[0] - 1)

    @property
    def npairs(self) -> int:
        return int(self.idx.shape[0])

    def nbytes(self) -> int:
        """Bytes of the pair arrays as views (ptr, idx, rij, r, w, grad_w; corrected copies
        counted when distinct and made).  The buffers behind them carry ~3 % untouched headroom."""
        w_corr = self._w_corr if isinstance(self._w_corr, np.ndarray) else None
        views = (self.ptr, self.idx, self.rij, self.r, self.w, self.grad_w, w_corr, self.grad_corr)
        arrays = {id(a): a for a in views if a is not None}
        return int(sum(a.nbytes for a in arrays.values()))

    def __repr__(self) -> str:
        name = getattr(self.kernel, "name", self.kernel)
        return f"PairCache(n={self.n}, npairs={self.npairs}, h={self.h}, kernel={name!r})"
