"""SPH operators shared by the schemes: per-row numba loops over the pair cache.

Sign conventions are those of MODELS-REFERENCE.md section 0: ``rij = r_i - r_j`` and
``grad[k] = grad_i W_ij`` (points from i towards j), so ``rij . grad_i W_ij < 0``.
"""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True, parallel=True)
def morris_viscous_acceleration(ptr, idx, rij, grad, volume, density, viscosity, velocity, eta2, out):
    """Add the viscous acceleration of Morris et al. (1997), Kunz Eq. 5, into ``out`` (n, 2).

    (1/rho grad . mu grad v)_i = sum_j V_j rho_j (mu_i + mu_j) / (rho_i rho_j)
                                  * (r_ij . grad_i W_ij) / (r_ij^2 + eta^2) * v_ij

    with m_j = rho_j V_j.  Kunz prints grad_j; with grad_j the term is anti-diffusive, so grad_i is
    used (MODELS-REFERENCE section 0).  ``eta2`` regularises r -> 0 (Morris: 0.01 h^2).
    """
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        ax = 0.0
        ay = 0.0
        rho_i = density[i]
        mu_i = viscosity[i]
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if j == i:
                continue
            r2 = rij[k, 0] * rij[k, 0] + rij[k, 1] * rij[k, 1]
            f = volume[j] * (mu_i + viscosity[j]) / rho_i * (rij[k, 0] * grad[k, 0] + rij[k, 1] * grad[k, 1]) / (r2 + eta2)
            ax += f * (velocity[i, 0] - velocity[j, 0])
            ay += f * (velocity[i, 1] - velocity[j, 1])
        out[i, 0] += ax
        out[i, 1] += ay
