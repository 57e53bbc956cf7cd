"""A Gaussian kernel truncated at 3h, shifted so that W is continuous at the cut-off.

W(q) = alpha (exp(-q^2) - exp(-9)) for q < 3, 0 beyond, with q = r/h and
alpha = 1 / (pi h^2 (1 - 10 exp(-9))) so that the integral over the plane is exactly 1
(integral of (exp(-q^2) - exp(-9)) 2 pi q dq from 0 to 3 = pi (1 - 10 exp(-9))).
"""

import math

import numba as nb

from porescale.hooks import hookimpl
from porescale.interfaces import KernelBase

PORESCALE_PLUGIN_API = 2  # the porescale plugin API (porescale.PLUGIN_API) this module is written for
_E9 = math.exp(-9.0)


@nb.njit(cache=True, parallel=True)
def _gaussian(r, h, w, dwdr):
    a = 1.0 / (math.pi * h * h * (1.0 - 10.0 * _E9))
    for k in nb.prange(r.shape[0]):
        q = r[k] / h
        if q < 3.0:
            e = math.exp(-q * q)
            w[k] = a * (e - _E9)
            dwdr[k] = -2.0 * a * q * e / h
        else:
            w[k] = 0.0
            dwdr[k] = 0.0


class Gaussian(KernelBase):
    """Gaussian kernel truncated (and shifted to continuity) at 3h."""

    name = "gaussian"
    support_factor = 3.0
    _fill = staticmethod(_gaussian)


@hookimpl
def porescale_kernels():
    return [Gaussian]
