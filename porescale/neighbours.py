"""Cell-list neighbour search in 2D, producing CSR neighbour lists.

``build_neighbours`` returns, for every particle ``i``, the indices ``j`` of all particles with
``|r_i - r_j| < radius`` (``j == i`` included), as a CSR structure: row ``i`` is
``idx[ptr[i]:ptr[i + 1]]``.  Distances use the minimum image in periodic directions.

Algorithm (linked-cell / cell-list search, e.g. Allen & Tildesley, *Computer Simulation of
Liquids*, section 5.3, with the CSR layout of a sorted cell list):

1. bin the particles on a uniform grid of cells ``radius / 3`` wide (positions are wrapped into
   ``[lo, hi)`` in periodic directions; in non-periodic directions the grid covers the actual
   particle extent, clipped to the box plus a margin, and stray particles are clamped into the
   edge cells, which keeps the search exact because the clamped binning is monotone);
2. counting-sort the particles by cell (cell-major, ``cell = cy * ncx + cx``, stable), so each
   cell row of the 7 x 7 block of cells around a cell is one contiguous run of sorted particles;
3. a *count* pass and a *fill* pass, both parallel over cell rows, test every candidate of the
   block (about 1.7x the true neighbours; the distance test is vectorised in the count pass and
   branch-free in the fill pass).  A periodic row wrapping around the box splits into two runs;
   in a periodic direction with fewer than 7 cells every row / column is scanned once, so no
   pair is ever listed twice;
4. ``ptr`` is the prefix sum of the per-particle counts **in the caller's particle order** and
   the fill pass writes each row at ``ptr[i]`` with the caller's indices: rows come out in the
   input order while the work runs in cell order (good locality whatever the input order).

The column order inside a row is the cell order of the candidates (not sorted by ``j``).  Index
arrays are int32 (``n < 2**31``), ``ptr`` is int64.  ``reuse=`` rebuilds into the buffers of a
previous list (allocated with ~3 % headroom), so a time step allocates nothing.

``spatial_order`` returns a cell-major permutation a caller can apply to its particle arrays for
memory locality; ``brute_force_neighbours`` is the O(n^2) reference used by the tests.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = [
    "NeighbourList",
    "build_neighbours",
    "brute_force_neighbours",
    "spatial_order",
]

#: at most ``_MAX_CELLS_PER_PARTICLE * n + 1024`` cells (sparse sets in huge boxes)
_MAX_CELLS_PER_PARTICLE = 4


class NeighbourList:
    """CSR neighbour list: row ``i`` is ``idx[ptr[i]:ptr[i + 1]]`` (``j == i`` included).

    Attributes
    ----------
    ptr : (n + 1,) int64
        Row pointers.
    idx : (npairs,) int32
        Neighbour indices, in the caller's particle numbering.
    radius : float
        Search radius (strict: ``|r_i - r_j| < radius``).
    box_lo, box_hi, periodic :
        The box the list was built for (used by the pair cache for the minimum image).
    """

    __slots__ = ("ptr", "idx", "radius", "box_lo", "box_hi", "periodic", "_ptr_buf", "_idx_buf")

    def __init__(
        self, ptr, idx, radius, box_lo=(0.0, 0.0), box_hi=(0.0, 0.0), periodic=(False, False), idx_buf=None
    ):
        self.ptr = ptr
        self.idx = idx
        self._ptr_buf = ptr
        self._idx_buf = idx if idx_buf is None else idx_buf
        self.radius = float(radius)
        self.box_lo = (float(box_lo[0]), float(box_lo[1]))
        self.box_hi = (float(box_hi[0]), float(box_hi[1]))
        self.periodic = (bool(periodic[0]), bool(periodic[1]))

    @property
    def n(self) -> int:
        """Number of particles (rows)."""
        return int(self.ptr.shape[0] - 1)

    @property
    def npairs(self) -> int:
        """Number of stored (i, j) entries, self pairs included."""
        return int(self.idx.shape[0])

    def counts(self) -> np.ndarray:
        """Neighbours per particle (self included), (n,) int64."""
        return np.diff(self.ptr)

    def row(self, i: int) -> np.ndarray:
        """The neighbours of particle ``i`` (a view)."""
        return self.idx[self.ptr[i] : self.ptr[i + 1]]

    def __repr__(self) -> str:
        return f"NeighbourList(n={self.n}, npairs={self.npairs}, radius={self.radius})"


# ---------------------------------------------------------------------------------------------
# small numba helpers
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def min_image(d, length, inv_length):
    """Minimum-image component: ``d - L * rint(d / L)``.

    Valid for any offset ``d``.  Non-periodic directions pass ``length = inv_length = 0``, which
    returns ``d`` exactly; the hot loops skip the call altogether when nothing is periodic (the
    rint costs about a third of a pass).
    """
    return d - length * np.rint(d * inv_length)


@nb.njit(cache=True)
def _wrap(x, lo, length, inv_length):
    """Wrap ``x`` into ``[lo, lo + L)`` (identity when ``length == 0``)."""
    return x - length * np.floor((x - lo) * inv_length)


@nb.njit(cache=True)
def _cell_1d(x, origin, inv_cs, ncell):
    """Clamped cell index of coordinate ``x`` (monotone in ``x``)."""
    f = (x - origin) * inv_cs
    if f < 1.0:  # also catches f < 0 (stray particles) before the int conversion
        return 0
    if f >= ncell - 1:  # also catches huge f
        return ncell - 1
    return int(f)


@nb.njit(cache=True)
def _extent(position):
    """(xmin, ymin, xmax, ymax, all_finite) of an (n, 2) array, one serial pass."""
    xmin = np.inf
    ymin = np.inf
    xmax = -np.inf
    ymax = -np.inf
    finite = True
    for i in range(position.shape[0]):
        x = position[i, 0]
        y = position[i, 1]
        if not (np.isfinite(x) and np.isfinite(y)):
            finite = False
            continue
        if x < xmin:
            xmin = x
        if x > xmax:
            xmax = x
        if y < ymin:
            ymin = y
        if y > ymax:
            ymax = y
    return xmin, ymin, xmax, ymax, finite


@nb.njit(cache=True, parallel=True)
def _bin(position, ox, oy, inv_csx, inv_csy, ncx, ncy, lox, loy, lx, ly, inv_lx, inv_ly, cell):
    """Clamped cell-major cell id of every particle, from wrapped coordinates (parallel)."""
    for i in nb.prange(position.shape[0]):
        x = _wrap(position[i, 0], lox, lx, inv_lx)
        y = _wrap(position[i, 1], loy, ly, inv_ly)
        cell[i] = _cell_1d(y, oy, inv_csy, ncy) * ncx + _cell_1d(x, ox, inv_csx, ncx)


@nb.njit(cache=True)
def _counting_sort(cell, ncells):
    """Stable counting sort by cell: returns (order, cell_start).

    ``order[k]`` is the particle at sorted position ``k``; the particles of cell ``c`` are
    ``order[cell_start[c]:cell_start[c + 1]]``, in increasing original index.
    """
    n = cell.shape[0]
    cell_start = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(n):
        cell_start[cell[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    order = np.empty(n, dtype=np.int32)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return order, cell_start


@nb.njit(cache=True, parallel=True)
def _gather_sorted(position, order, lox, loy, lx, ly, inv_lx, inv_ly, xs, ys):
    """Wrapped coordinates in sorted (cell-major) order: ``xs[k] = wrap(x[order[k]])``."""
    for k in nb.prange(order.shape[0]):
        j = order[k]
        xs[k] = _wrap(position[j, 0], lox, lx, inv_lx)
        ys[k] = _wrap(position[j, 1], loy, ly, inv_ly)


#: cells are ``radius / _REACH`` wide (times 1 + _CELL_SLACK), so every neighbour of a particle
#: lies within ``_REACH`` cells of its own in each direction; 3 measured fastest (the 7 x 7 block
#: of cells holds ~1.7x the true neighbours; a 3 x 3 block of ``radius`` cells holds ~2.9x)
_REACH = 3
#: relative slack on the cell size, so round-off in the binning can never separate two points
#: closer than ``radius`` by more than ``_REACH`` cells
_CELL_SLACK = 1e-6


@nb.njit(cache=True)
def _block_ranges(cx, cy, ncx, ncy, per_x, per_y, cell_start, rng):
    """Candidate ranges of cell (cx, cy): writes ``rng[2q], rng[2q + 1]``, returns their number.

    The candidates are the cells within ``_REACH`` of (cx, cy) in both directions.  Because the
    particles are sorted cell-major, each cell row of that block is one contiguous range of
    sorted positions (two where a periodic row wraps around).  Non-periodic rows/columns are
    clamped to the grid.  In a periodic direction with fewer than ``2 * _REACH + 1`` cells every
    row / column is scanned exactly once instead, so no pair is ever listed twice.
    (Indices are cast to int64: a prange index may be typed uint64, and uint64 - int64
    arithmetic would give float64.)
    """
    cx = np.int64(cx)
    cy = np.int64(cy)
    ncx = np.int64(ncx)
    ncy = np.int64(ncy)
    width = 2 * _REACH + 1
    if per_y and ncy <= width:
        row0, nrows = 0, ncy
    elif per_y:
        row0, nrows = cy - _REACH, width
    else:
        row0 = max(cy - _REACH, 0)
        nrows = min(cy + _REACH, ncy - 1) - row0 + 1
    q = 0
    for t in range(nrows):
        row = (row0 + t) % ncy if per_y else row0 + t
        base = row * ncx
        if per_x and ncx <= width:
            rng[q] = cell_start[base]
            rng[q + 1] = cell_start[base + ncx]
            q += 2
        elif per_x:
            a = (cx - _REACH) % ncx
            b = (cx + _REACH) % ncx
            if a <= b:
                rng[q] = cell_start[base + a]
                rng[q + 1] = cell_start[base + b + 1]
                q += 2
            else:  # wraps around: [a, ncx) and [0, b]
                rng[q] = cell_start[base + a]
                rng[q + 1] = cell_start[base + ncx]
                rng[q + 2] = cell_start[base]
                rng[q + 3] = cell_start[base + b + 1]
                q += 4
        else:
            a = max(cx - _REACH, 0)
            b = min(cx + _REACH, ncx - 1)
            rng[q] = cell_start[base + a]
            rng[q + 1] = cell_start[base + b + 1]
            q += 2
    return q // 2


@nb.njit(cache=True)
def _count_cell(k0, k1, rng, nr, xs, ys, order, g, periodic, counts):
    """``counts[order[k]]`` for the sorted particles ``k0 <= k < k1`` of one cell (vectorised)."""
    lx = g[0]
    ly = g[1]
    inv_lx = g[2]
    inv_ly = g[3]
    r2 = g[4]
    for k in range(k0, k1):
        xi = xs[k]
        yi = ys[k]
        cnt = 0
        for q in range(nr):
            if periodic:
                for m in range(rng[2 * q], rng[2 * q + 1]):
                    dx = min_image(xi - xs[m], lx, inv_lx)
                    dy = min_image(yi - ys[m], ly, inv_ly)
                    cnt += np.int64(dx * dx + dy * dy < r2)
            else:  # the same test without the minimum image (it is the identity there)
                for m in range(rng[2 * q], rng[2 * q + 1]):
                    dx = xi - xs[m]
                    dy = yi - ys[m]
                    cnt += np.int64(dx * dx + dy * dy < r2)
        counts[order[k]] = cnt


@nb.njit(cache=True)
def _fill_cell(k0, k1, rng, nr, xs, ys, order, g, periodic, ptr, idx):
    """Rows of the sorted particles ``k0 <= k < k1`` of one cell, written at ``ptr[order[k]]``.

    Branch-free compaction: every candidate is written at the current slot and the slot only
    advances when the candidate is inside the radius (about 60 % are, in no predictable
    pattern, so a data-dependent branch would mispredict often).  The write is guarded by
    ``p < end`` (well predicted) so it never spills into the next row.
    """
    lx = g[0]
    ly = g[1]
    inv_lx = g[2]
    inv_ly = g[3]
    r2 = g[4]
    for k in range(k0, k1):
        xi = xs[k]
        yi = ys[k]
        i = order[k]
        p = ptr[i]
        end = ptr[i + 1]
        for q in range(nr):
            if periodic:
                for m in range(rng[2 * q], rng[2 * q + 1]):
                    dx = min_image(xi - xs[m], lx, inv_lx)
                    dy = min_image(yi - ys[m], ly, inv_ly)
                    if p < end:
                        idx[p] = order[m]
                    p += np.int64(dx * dx + dy * dy < r2)
            else:
                for m in range(rng[2 * q], rng[2 * q + 1]):
                    dx = xi - xs[m]
                    dy = yi - ys[m]
                    if p < end:
                        idx[p] = order[m]
                    p += np.int64(dx * dx + dy * dy < r2)


@nb.njit(cache=True, parallel=True)
def _count_pass(xs, ys, order, cell_start, g, ncx, ncy, per_x, per_y, counts):
    """``counts[order[k]]`` = neighbours of sorted particle ``k`` (parallel over cell rows)."""
    periodic = per_x or per_y
    for cy in nb.prange(ncy):
        rng = np.empty(4 * (2 * _REACH + 1), dtype=np.int64)
        for cx in range(ncx):
            c = cy * ncx + cx
            if cell_start[c] < cell_start[c + 1]:
                nr = _block_ranges(cx, cy, ncx, ncy, per_x, per_y, cell_start, rng)
                _count_cell(cell_start[c], cell_start[c + 1], rng, nr, xs, ys, order, g, periodic, counts)


@nb.njit(cache=True, parallel=True)
def _fill_pass(xs, ys, order, cell_start, g, ncx, ncy, per_x, per_y, ptr, idx):
    """Write every row at ``ptr[order[k]]`` (same traversal as ``_count_pass``)."""
    periodic = per_x or per_y
    for cy in nb.prange(ncy):
        rng = np.empty(4 * (2 * _REACH + 1), dtype=np.int64)
        for cx in range(ncx):
            c = cy * ncx + cx
            if cell_start[c] < cell_start[c + 1]:
                nr = _block_ranges(cx, cy, ncx, ncy, per_x, per_y, cell_start, rng)
                _fill_cell(cell_start[c], cell_start[c + 1], rng, nr, xs, ys, order, g, periodic, ptr, idx)


@nb.njit(cache=True)
def _prefix_in_place(ptr):
    """``ptr[1:]`` holds per-row counts on entry; turn ``ptr`` into row pointers (ptr[0] = 0)."""
    ptr[0] = 0
    for i in range(1, ptr.shape[0]):
        ptr[i] += ptr[i - 1]


# ---------------------------------------------------------------------------------------------
# grid set-up (O(1) Python on top of one extent pass)
# ---------------------------------------------------------------------------------------------
def _check_inputs(position, radius, box_lo, box_hi, periodic):
    position = np.ascontiguousarray(position, dtype=np.float64)
    if position.ndim != 2 or position.shape[1] != 2:
        raise ValueError(f"position must have shape (n, 2), got {position.shape}")
    if position.shape[0] >= 2**31 - 1:
        raise ValueError("more than 2**31 - 2 particles: int32 neighbour indices would overflow")
    radius = float(radius)
    if not (radius > 0.0 and math.isfinite(radius)):
        raise ValueError(f"radius must be positive and finite, got {radius}")
    lo = (float(box_lo[0]), float(box_lo[1]))
    hi = (float(box_hi[0]), float(box_hi[1]))
    per = (bool(periodic[0]), bool(periodic[1]))
    for d, name in enumerate("xy"):
        if per[d]:
            length = hi[d] - lo[d]
            if not (length >= 2.0 * radius and math.isfinite(length)):
                raise ValueError(
                    f"periodic direction {name}: box length {length!r} must be >= 2 * radius "
                    f"= {2.0 * radius!r} (minimum image must be unique)"
                )
    return position, radius, lo, hi, per


class _Grid:
    """Uniform cell grid: origin, cell size and count per direction, periodic lengths.

    Periodic directions: ``ncell = floor(L / cell_min)`` cells of ``L / ncell`` over the box.
    Non-periodic directions: cells of ``cell_min`` over the particle extent, clipped to the box
    plus a margin (particles beyond are clamped into the edge cells, which stays exact).  The
    total is capped at ``4 n + 1024`` cells (bigger cells, still exact) for sparse sets.
    """

    __slots__ = ("ox", "oy", "csx", "csy", "ncx", "ncy", "lx", "ly", "per_x", "per_y", "lo")

    def __init__(self, position, cell_min, lo, hi, per):
        n = position.shape[0]
        xmin, ymin, xmax, ymax, finite = _extent(position)
        if not finite:
            raise ValueError("position contains NaN or inf")
        origin, size, count, length = [], [], [], []
        for d, (dmin, dmax) in enumerate(((xmin, xmax), (ymin, ymax))):
            if per[d]:
                L = hi[d] - lo[d]
                nc = max(1, int(L / (cell_min * (1.0 + _CELL_SLACK))))
                origin.append(lo[d])
                size.append(L / nc)
                count.append(nc)
                length.append(L)
            else:
                margin = max(0.5 * abs(hi[d] - lo[d]), 4.0 * cell_min)
                a = max(dmin, min(lo[d], hi[d]) - margin)
                b = min(dmax, max(lo[d], hi[d]) + margin)
                if not b > a:  # all particles outside the clip window, or a single coordinate
                    a, b = dmin, max(dmax, dmin)
                cs = cell_min * (1.0 + _CELL_SLACK)
                nc = max(1, int((b - a) / cs) + 1)
                origin.append(a)
                size.append(cs)
                count.append(nc)
                length.append(0.0)
        cap = _MAX_CELLS_PER_PARTICLE * n + 1024
        while count[0] * count[1] > cap:
            for d in range(2):
                if count[d] > 1:
                    extent = size[d] * count[d]
                    count[d] = max(1, count[d] // 2)
                    size[d] = extent / count[d]
        self.ox, self.oy = origin
        self.csx, self.csy = size
        self.ncx, self.ncy = count
        self.lx, self.ly = length
        self.per_x, self.per_y = per
        self.lo = lo

    @property
    def ncells(self) -> int:
        return self.ncx * self.ncy

    def params(self, radius: float) -> np.ndarray:
        """The float parameters ``g = (lx, ly, 1/lx, 1/ly, radius^2)`` of the passes (0 = not periodic)."""
        lx, ly = self.lx, self.ly
        return np.array([lx, ly, 1.0 / lx if lx else 0.0, 1.0 / ly if ly else 0.0, radius * radius])

    def sort(self, position):
        """(order, cell_start): stable counting sort of the particles by (clamped) cell."""
        n = position.shape[0]
        cell = np.empty(n, dtype=np.int32 if self.ncells < 2**31 else np.int64)
        lx, ly = self.lx, self.ly
        _bin(
            position, self.ox, self.oy, 1.0 / self.csx, 1.0 / self.csy, self.ncx, self.ncy,
            self.lo[0], self.lo[1], lx, ly, 1.0 / lx if lx else 0.0, 1.0 / ly if ly else 0.0, cell,
        )
        return _counting_sort(cell, self.ncells)


def _capacity(npairs: int) -> int:
    """Buffer size for ``npairs`` entries: ~3 % headroom so a rebuild after a small move reuses it."""
    return npairs + npairs // 32 + 64


def _reuse_buffer(buf, size: int, dtype):
    """A length-``size`` view of ``buf`` if it is big enough (and not oversized), else a new buffer."""
    if buf is not None and buf.dtype == dtype and size <= buf.shape[0] <= 2 * _capacity(size):
        return buf
    return np.empty(_capacity(size), dtype=dtype)


# ---------------------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------------------
def build_neighbours(
    position,
    radius,
    box_lo=(0.0, 0.0),
    box_hi=(1.0, 1.0),
    periodic=(False, False),
    reuse: NeighbourList | None = None,
) -> NeighbourList:
    """All pairs with ``|r_i - r_j| < radius`` (self included) by a sorted cell list.

    Parameters
    ----------
    position : (n, 2) float64
        Particle positions.  In periodic directions they may lie outside ``[lo, hi)`` (they are
        wrapped for binning and distances); in non-periodic directions anywhere.
    radius : float
        Search radius, typically the kernel support ``support_factor * h``.
    box_lo, box_hi : (2,) float
        The box; only its length matters in periodic directions (``L = hi - lo``).
    periodic : (bool, bool)
        Periodicity in x and y; requires ``L >= 2 * radius`` there.
    reuse : NeighbourList, optional
        A previous list whose buffers are overwritten when they are big enough (the previous
        list, and anything sharing its ``idx``/``ptr``, is invalidated).  Buffers carry ~3 %
        headroom so rebuilding after a small displacement allocates nothing.

    Returns
    -------
    NeighbourList
        ``ptr`` (n + 1, int64) and ``idx`` (npairs, int32), rows in the input particle order;
        inside a row the columns come in cell order.
    """
    position, radius, lo, hi, per = _check_inputs(position, radius, box_lo, box_hi, periodic)
    n = position.shape[0]
    if n == 0:
        return NeighbourList(np.zeros(1, np.int64), np.zeros(0, np.int32), radius, lo, hi, per)
    grid = _Grid(position, radius / _REACH, lo, hi, per)
    order, cell_start = grid.sort(position)
    g = grid.params(radius)
    xs = np.empty(n)
    ys = np.empty(n)
    _gather_sorted(position, order, lo[0], lo[1], g[0], g[1], g[2], g[3], xs, ys)
    old_ptr = reuse._ptr_buf if reuse is not None else None
    old_idx = reuse._idx_buf if reuse is not None else None
    ptr = old_ptr if old_ptr is not None and old_ptr.shape[0] == n + 1 else np.empty(n + 1, np.int64)
    args = (xs, ys, order, cell_start, g, grid.ncx, grid.ncy, per[0], per[1])
    _count_pass(*args, ptr[1:])
    _prefix_in_place(ptr)
    npairs = int(ptr[-1])
    buf = _reuse_buffer(old_idx, npairs, np.int32)
    idx = buf[:npairs]
    _fill_pass(*args, ptr, idx)
    return NeighbourList(ptr, idx, radius, lo, hi, per, idx_buf=buf)


@nb.njit(cache=True, parallel=True)
def _brute_count(xw, yw, lx, ly, ilx, ily, r2, counts):
    n = xw.shape[0]
    for i in nb.prange(n):
        cnt = 0
        for j in range(n):
            dx = min_image(xw[i] - xw[j], lx, ilx)
            dy = min_image(yw[i] - yw[j], ly, ily)
            if dx * dx + dy * dy < r2:
                cnt += 1
        counts[i] = cnt


@nb.njit(cache=True, parallel=True)
def _brute_fill(xw, yw, lx, ly, ilx, ily, r2, ptr, idx):
    n = xw.shape[0]
    for i in nb.prange(n):
        p = ptr[i]
        for j in range(n):
            dx = min_image(xw[i] - xw[j], lx, ilx)
            dy = min_image(yw[i] - yw[j], ly, ily)
            if dx * dx + dy * dy < r2:
                idx[p] = j
                p += 1


def brute_force_neighbours(
    position, radius, box_lo=(0.0, 0.0), box_hi=(1.0, 1.0), periodic=(False, False)
) -> NeighbourList:
    """O(n^2) reference for ``build_neighbours`` (same arguments, same output; rows sorted by j).

    It wraps coordinates and evaluates the minimum-image distance with the same functions, so
    the two agree bit for bit on which pairs are inside ``radius``: what is under test is the
    cell logic (binning, stencils, wrap-around, de-duplication).
    """
    position, radius, lo, hi, per = _check_inputs(position, radius, box_lo, box_hi, periodic)
    n = position.shape[0]
    lx = hi[0] - lo[0] if per[0] else 0.0
    ly = hi[1] - lo[1] if per[1] else 0.0
    ilx = 1.0 / lx if lx else 0.0
    ily = 1.0 / ly if ly else 0.0
    xw = np.empty(n)
    yw = np.empty(n)
    _gather_sorted(position, np.arange(n, dtype=np.int32), lo[0], lo[1], lx, ly, ilx, ily, xw, yw)
    r2 = radius * radius
    ptr = np.empty(n + 1, dtype=np.int64)
    _brute_count(xw, yw, lx, ly, ilx, ily, r2, ptr[1:])
    _prefix_in_place(ptr)
    idx = np.empty(int(ptr[-1]), dtype=np.int32)
    _brute_fill(xw, yw, lx, ly, ilx, ily, r2, ptr, idx)
    return NeighbourList(ptr, idx, radius, lo, hi, per)


def spatial_order(position, cell_size, box_lo=(0.0, 0.0), box_hi=(1.0, 1.0)) -> np.ndarray:
    """Cell-major permutation of the particles, for memory locality.

    Particles are binned on square cells of side ``cell_size`` covering the particle extent
    (clipped to the box plus a margin; stray particles go to the edge cells) and counting-sorted
    by ``cell = cy * ncx + cx``, stable inside a cell.  Apply it as ``position[perm]`` (and to
    every other per-particle array); ``np.argsort(perm)`` maps old indices to new ones.

    Returns
    -------
    (n,) int64 permutation of ``range(n)``.
    """
    position = np.ascontiguousarray(position, dtype=np.float64)
    if position.ndim != 2 or position.shape[1] != 2:
        raise ValueError(f"position must have shape (n, 2), got {position.shape}")
    cell_size = float(cell_size)
    if not (cell_size > 0.0 and math.isfinite(cell_size)):
        raise ValueError(f"cell_size must be positive and finite, got {cell_size}")
    if position.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    lo = (float(box_lo[0]), float(box_lo[1]))
    hi = (float(box_hi[0]), float(box_hi[1]))
    grid = _Grid(position, cell_size, lo, hi, (False, False))
    order, _ = grid.sort(position)
    return order.astype(np.int64)
