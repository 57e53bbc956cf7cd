"""Bonet & Lok (1999) kernel and gradient correction, Kunz et al. (2015) Eq. 13-16.

Per particle i, over the neighbours j that the sum being corrected includes (``include[j]``):

* Shepard (zeroth order), Eq. 13-14:
  ``S_i = sum_j V_j W_ij``, ``gamma_i = sum_j V_j grad_i W_ij / S_i``,
  ``W~_ij = W_ij / S_i``, ``grad W~_ij = (grad_i W_ij - W_ij gamma_i) / S_i`` (quotient rule);
  then ``sum_j V_j grad W~_ij = 0`` exactly.
* First order, Eq. 15-16: ``M_i = sum_j V_j grad W~_ij (x) (r_j - r_i)`` (row = gradient
  component, column = position component), ``L_i = M_i^-1``, corrected gradient
  ``L_i grad W~_ij``.  Gradients of linear fields are then exact, also on truncated supports.

A near-singular ``M_i`` (isolated particles, filaments one particle thick, one-sided supports)
falls back to ``L_i = I`` (the Shepard gradient); such rows are counted and flagged, never NaN.
The criterion is the smallest singular value of ``M_i`` (``M_i`` is the identity for a full
support, so the threshold is relative by construction).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def _zero_row(ptr, i, grad_out):
    """Zero corrected gradients of row i (no included neighbour)."""
    for k in range(ptr[i], ptr[i + 1]):
        grad_out[k, 0] = 0.0
        grad_out[k, 1] = 0.0


@nb.njit(cache=True, parallel=True)
def shepard_kernel_values(ptr, idx, w, shepard, include, rows, w_out):
    """The Shepard kernel W_ij / S_i (Eq. 13) of the rows i with ``rows[i]`` and ``S_i > 0``, over
    the neighbours in ``include``; 0 elsewhere.  The corrections store S_i, not these values."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        s = shepard[i]
        inv = 1.0 / s if (rows[i] and s > 0.0) else 0.0
        for k in range(ptr[i], ptr[i + 1]):
            w_out[k] = w[k] * inv if include[idx[k]] else 0.0


@nb.njit(cache=True, parallel=True)
def shepard_kernel(ptr, idx, w, grad_w, volume, include, grad_out, shepard_out, rows):
    """Fill the Shepard-corrected gradient (Eq. 13-14) and S_i of the rows i with ``rows[i]``;
    returns nothing (the kernel values W_ij / S_i: :func:`shepard_kernel_values`).

    Pairs whose neighbour is not in ``include`` get zero corrected values (they take no part in
    the corrected sum).  Rows with S_i == 0 (no included neighbour) get zeros; rows left out are
    not written (the caller passes zeroed outputs).
    """
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        if not rows[i]:
            continue
        s = 0.0
        gx = 0.0
        gy = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if include[j]:
                v = volume[j]
                s += v * w[k]
                gx += v * grad_w[k, 0]
                gy += v * grad_w[k, 1]
        shepard_out[i] = s
        if s > 0.0:
            gx /= s
            gy /= s
            inv = 1.0 / s
            for k in range(ptr[i], ptr[i + 1]):
                if include[idx[k]]:
                    grad_out[k, 0] = (grad_w[k, 0] - w[k] * gx) * inv
                    grad_out[k, 1] = (grad_w[k, 1] - w[k] * gy) * inv
                else:
                    grad_out[k, 0] = 0.0
                    grad_out[k, 1] = 0.0
        else:
            _zero_row(ptr, i, grad_out)


@nb.njit(cache=True, inline="always")
def _checked_inverse(m00, m01, m10, m11, min_singular):
    """(ok, L = M^-1) of the 2 x 2 matrix M (Eq. 16); ok is False (and L the identity) when M is
    not finite, singular, or its smallest singular value is below ``min_singular``."""
    det = m00 * m11 - m01 * m10
    fro2 = m00 * m00 + m01 * m01 + m10 * m10 + m11 * m11
    disc = fro2 * fro2 - 4.0 * det * det
    if disc < 0.0:
        disc = 0.0
    smin2 = 0.5 * (fro2 - math.sqrt(disc))
    if math.isfinite(det) and math.isfinite(fro2) and smin2 >= min_singular * min_singular and det != 0.0:
        inv = 1.0 / det
        return True, m11 * inv, -m01 * inv, -m10 * inv, m00 * inv
    return False, 1.0, 0.0, 0.0, 1.0


@nb.njit(cache=True, parallel=True)
def bonet_lok_fused(ptr, idx, w, grad_w, rij, volume, include, min_singular, grad_out, shepard_out,
                    matrix_out, fallback_out, rows):
    """:func:`shepard_kernel` followed by the first-order correction L_i = M_i^-1 (Eq. 15-16), in one
    read of each row, for the rows i with ``rows[i]`` (the others are not written: the caller passes
    zeroed outputs).

    With S = sum V W, g = sum V grad W / S and the Shepard gradient (grad W - W g) / S, the
    matrix of Eq. 15 is M = -(1/S) (sum V grad W (x) r_ij - g (x) sum V W r_ij), so one pass over
    the row gives every sum, and a second pass (the row is then in cache) writes the corrected
    values.  Same results as the two kernels to rounding (tests/test_correction.py); ~40 % less
    memory traffic (the two kernels read each pair's data twice and write the gradient twice).
    """
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        if not rows[i]:
            continue
        s = 0.0
        gx = 0.0
        gy = 0.0
        a00 = 0.0
        a01 = 0.0
        a10 = 0.0
        a11 = 0.0
        bx = 0.0
        by = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if include[j]:
                v = volume[j]
                vw = v * w[k]
                vgx = v * grad_w[k, 0]
                vgy = v * grad_w[k, 1]
                rx = rij[k, 0]
                ry = rij[k, 1]
                s += vw
                gx += vgx
                gy += vgy
                a00 += vgx * rx
                a01 += vgx * ry
                a10 += vgy * rx
                a11 += vgy * ry
                bx += vw * rx
                by += vw * ry
        shepard_out[i] = s
        l00 = 1.0
        l01 = 0.0
        l10 = 0.0
        l11 = 1.0
        fallback = True
        if s > 0.0:
            inv = 1.0 / s
            gx *= inv
            gy *= inv
            # M_ab = sum_j V_j G_a (r_j - r_i)_b with G the Shepard gradient, r_j - r_i = -r_ij
            m00 = -(a00 - gx * bx) * inv
            m01 = -(a01 - gx * by) * inv
            m10 = -(a10 - gy * bx) * inv
            m11 = -(a11 - gy * by) * inv
            ok, n00, n01, n10, n11 = _checked_inverse(m00, m01, m10, m11, min_singular)
            if ok:
                l00, l01, l10, l11 = n00, n01, n10, n11
                fallback = False
            for k in range(ptr[i], ptr[i + 1]):
                if include[idx[k]]:
                    wk = w[k]
                    hx = (grad_w[k, 0] - wk * gx) * inv
                    hy = (grad_w[k, 1] - wk * gy) * inv
                    grad_out[k, 0] = l00 * hx + l01 * hy
                    grad_out[k, 1] = l10 * hx + l11 * hy
                else:
                    grad_out[k, 0] = 0.0
                    grad_out[k, 1] = 0.0
        else:
            _zero_row(ptr, i, grad_out)
        fallback_out[i] = fallback
        matrix_out[i, 0, 0] = l00
        matrix_out[i, 0, 1] = l01
        matrix_out[i, 1, 0] = l10
        matrix_out[i, 1, 1] = l11


class CorrectionResult:
    """What a correction computed: corrected gradient per pair, plus per-particle data.

    ``w``, the corrected kernel W_ij / S_i, is made on first access from the pair cache's kernel
    values and ``shepard`` (8 bytes a pair that no built-in model reads); ``corrected_kernel`` is
    that function, for ``pairs.w_corr``.  Read it before the pair cache is refilled.
    """

    def __init__(self, grad, shepard, matrix=None, fallback=None, pairs=None, include=None, rows=None):
        self.grad = grad
        self.shepard = shepard
        self.matrix = matrix
        self.fallback = fallback
        self._source = (pairs, include, rows)
        self._w = None

    def corrected_kernel(self) -> np.ndarray:
        if self._w is None:
            pairs, include, rows = self._source
            self._w = np.empty_like(pairs.w)
            shepard_kernel_values(pairs.ptr, pairs.idx, pairs.w, self.shepard, include, rows, self._w)
        return self._w

    @property
    def w(self) -> np.ndarray:
        return self.corrected_kernel()

    @property
    def n_fallback(self) -> int:
        return 0 if self.fallback is None else int(np.count_nonzero(self.fallback))


def sparse_zeros(shape, dtype=np.float64) -> np.ndarray:
    """``np.zeros`` whose untouched pages stay unmapped: numpy asks the kernel for 2 MB pages on
    large arrays, so that one written row maps 2 MB; an array of which only some rows are written
    (the colour band's corrected gradient: ~2 % of the rows, spread over the whole array) is
    allocated with that advice off and holds ~4 kB a written row instead.  Plain ``np.zeros``
    where numpy has no such switch."""
    toggle = getattr(getattr(np, "_core", None), "multiarray", None)
    toggle = getattr(toggle, "_set_madvise_hugepage", None)
    if toggle is None:
        return np.zeros(shape, dtype=dtype)
    previous = toggle(False)
    try:
        return np.zeros(shape, dtype=dtype)
    finally:
        toggle(previous)


def correct(pairs, volume: np.ndarray, order: int, include: np.ndarray | None = None,
            min_singular: float = 0.1, rows: np.ndarray | None = None,
            grad_out: np.ndarray | None = None) -> CorrectionResult:
    """Corrected kernel values and gradients over the pair cache ``pairs``.

    ``order`` 0: Shepard only; 1: Shepard + first-order (Bonet–Lok) gradient correction.
    ``include`` (bool per particle) restricts the neighbour set of the corrected sums (for
    example fluid particles only for the colour normal, Kunz Fig. 3b).  ``rows`` (bool per
    particle; None: all) restricts the rows computed; the others are zero.  ``grad_out``: the
    (npairs, 2) array to write the corrected gradient into (all rows only; None: a new one).
    """
    n = pairs.ptr.shape[0] - 1
    if include is None:
        include = np.ones(n, dtype=np.bool_)
    volume = np.ascontiguousarray(volume, dtype=np.float64)
    if rows is None:
        rows = np.ones(n, dtype=np.bool_)
        alloc = np.empty
    else:  # rows left out stay zero (fresh zeroed pages: no write pass over them, no memory)
        alloc = sparse_zeros
    if grad_out is None or alloc is sparse_zeros:
        grad_out = alloc(pairs.grad_w.shape)
    elif grad_out.shape != pairs.grad_w.shape or grad_out.dtype != np.float64:
        raise ValueError(f"grad_out must be float64 of shape {pairs.grad_w.shape}, got {grad_out.dtype} {grad_out.shape}")
    shep = alloc(n)
    if order == 0:
        shepard_kernel(pairs.ptr, pairs.idx, pairs.w, pairs.grad_w, volume, include, grad_out, shep, rows)
        return CorrectionResult(grad_out, shep, pairs=pairs, include=include, rows=rows)
    matrix = alloc((n, 2, 2))
    fallback = alloc(n, dtype=np.bool_)
    bonet_lok_fused(pairs.ptr, pairs.idx, pairs.w, pairs.grad_w, pairs.rij, volume, include, float(min_singular),
                    grad_out, shep, matrix, fallback, rows)
    return CorrectionResult(grad_out, shep, matrix, fallback, pairs=pairs, include=include, rows=rows)


@nb.njit(cache=True, parallel=True)
def velocity_gradient(ptr, idx, grad, volume, vel, out):
    """(grad v)_i[a, b] = d v_a / d x_b = sum_j V_j (v_j,a - v_i,a) grad_ij,b (MODELS-REFERENCE 5.4)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        g00 = 0.0
        g01 = 0.0
        g10 = 0.0
        g11 = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            v = volume[j]
            du = v * (vel[j, 0] - vel[i, 0])
            dv = v * (vel[j, 1] - vel[i, 1])
            g00 += du * grad[k, 0]
            g01 += du * grad[k, 1]
            g10 += dv * grad[k, 0]
            g11 += dv * grad[k, 1]
        out[i, 0, 0] = g00
        out[i, 0, 1] = g01
        out[i, 1, 0] = g10
        out[i, 1, 1] = g11
