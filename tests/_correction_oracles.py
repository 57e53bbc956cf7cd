"""Reference implementations the correction tests compare the package's kernels with: the
first-order (Bonet-Lok) pass on its own (the package fuses it with the Shepard pass) and the two
gradient forms of a scalar field over a corrected gradient."""

import numba as nb

from porescale.correction import _checked_inverse


@nb.njit(cache=True, parallel=True)
def first_order_correction(ptr, idx, rij, volume, include, min_singular, grad, matrix_out, fallback_out):
    """Multiply the (Shepard) gradient ``grad`` in place by L_i = M_i^-1 (Eq. 15-16).

    ``matrix_out[i]`` receives L_i (the identity where the row fell back); ``fallback_out[i]`` is
    True where the smallest singular value of M_i is below ``min_singular`` or M_i is not finite.
    Returns the number of fallback rows.
    """
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        m00 = 0.0
        m01 = 0.0
        m10 = 0.0
        m11 = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if include[j]:
                v = volume[j]
                # r_j - r_i = -r_ij
                m00 -= v * grad[k, 0] * rij[k, 0]
                m01 -= v * grad[k, 0] * rij[k, 1]
                m10 -= v * grad[k, 1] * rij[k, 0]
                m11 -= v * grad[k, 1] * rij[k, 1]
        ok, l00, l01, l10, l11 = _checked_inverse(m00, m01, m10, m11, min_singular)
        if ok:
            for k in range(ptr[i], ptr[i + 1]):
                gx = grad[k, 0]
                gy = grad[k, 1]
                grad[k, 0] = l00 * gx + l01 * gy
                grad[k, 1] = l10 * gx + l11 * gy
        fallback_out[i] = not ok  # L is the identity then
        matrix_out[i, 0, 0] = l00
        matrix_out[i, 0, 1] = l01
        matrix_out[i, 1, 0] = l10
        matrix_out[i, 1, 1] = l11
    count = 0
    for i in range(n):
        if fallback_out[i]:
            count += 1
    return count


@nb.njit(cache=True, parallel=True)
def gradient_difference(ptr, idx, grad, volume, phi, out):
    """(grad phi)_i = sum_j V_j (phi_j - phi_i) grad_ij — the difference form used throughout."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        gx = 0.0
        gy = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            d = volume[j] * (phi[j] - phi[i])
            gx += d * grad[k, 0]
            gy += d * grad[k, 1]
        out[i, 0] = gx
        out[i, 1] = gy


@nb.njit(cache=True, parallel=True)
def gradient_sum(ptr, idx, grad, volume, phi, out):
    """(grad phi)_i = sum_j V_j phi_j grad_ij (exact for linear phi only with a corrected gradient)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        gx = 0.0
        gy = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            d = volume[j] * phi[j]
            gx += d * grad[k, 0]
            gy += d * grad[k, 1]
        out[i, 0] = gx
        out[i, 1] = gy


