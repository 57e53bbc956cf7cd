"""The gauge of a closed PPE (MODELS-REFERENCE 4.8): the one implementation.

Without a Dirichlet contribution (closed or periodic boxes, no open plane) the pressure is defined
up to a constant and ``A 1 = 0``.  The projection fixes it in three parts:

1. :func:`compatible_source`: the source of the fluid rows loses its volume-weighted mean.  For
   plain gradients the left null vector of ``A`` is exactly ``V`` on the fluid rows, so the
   system becomes consistent; the density-invariant source (Eq. 17 right) is not compatible by
   itself, and the shift spreads the incompatibility as a uniform source instead of dumping it
   at one particle.  With a Bonet–Lok gradient the small remainder lands in the pinned row.
2. :func:`pin_first`: the row of the first fluid unknown becomes ``s p_k = 0`` (``s`` the median
   diagonal, so the row has the size of the others), which makes the matrix non-singular for
   every solver plugin (a direct LU or an ILU breaks down on the singular one).
3. :func:`remove_mean`: the result loses its volume-weighted fluid mean, so it does not depend on
   which particle was pinned.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from porescale.projection.ppe_matrix import matrix_diagonal


def compatible_source(source: np.ndarray, fluid, volume: np.ndarray) -> None:
    """Subtract the volume-weighted mean of ``source[fluid]`` in place (``fluid``: mask or slice)."""
    source[fluid] -= np.average(source[fluid], weights=volume[fluid])


def pin_first(system, fluid_mask: np.ndarray) -> int:
    """Replace the row of the first fluid unknown of ``system`` (a ``PPESystem``) by ``s p_k = 0``
    and return ``k``; the scale ``s`` is kept on the system for the next solve of the same rows."""
    rows = system.rows
    cand = np.flatnonzero(fluid_mask[rows])
    k = int(cand[0]) if cand.size else 0
    A = system.matrix.tocsr()
    scale = system.pin_scale
    if scale is None or system.pin_row != k:
        d = np.abs(matrix_diagonal(A))
        scale = float(np.median(d[d > 0])) if np.any(d > 0) else 1.0  # same size as the other rows
    system.pin_scale, system.pin_row = scale, k
    s, e = int(A.indptr[k]), int(A.indptr[k + 1])
    hit = np.flatnonzero(A.indices[s:e] == k)
    if hit.size:  # edit the row in place: p_k = 0
        A.data[s:e] = 0.0
        A.data[s + int(hit[0])] = scale
        system.matrix = A
        return k
    keep = np.ones(A.shape[0])
    keep[k] = 0.0
    E = sp.csr_matrix(([scale], ([k], [k])), shape=A.shape)
    system.matrix = (sp.diags(keep) @ A + E).tocsr()
    return k


def remove_mean(out: np.ndarray, where, fluid, volume: np.ndarray) -> None:
    """``out[where] -= `` the volume-weighted mean of ``out[fluid]`` (in place)."""
    out[where] -= np.average(out[fluid], weights=volume[fluid])
