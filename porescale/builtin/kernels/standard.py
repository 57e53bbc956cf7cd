"""Smoothing kernels (2D).  The reference is Wendland C2, Kunz et al. (2015) Eq. 4.

Each kernel owns one ``@njit`` function that fills W and dW/dr for a flat array of pair
distances; the pair cache calls it once per step over all pairs.  Normalisation constants are the
2D ones (integral of W over the plane = 1); see MODELS-REFERENCE.md section 1.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from porescale.hooks import hookimpl
from porescale.interfaces import KernelBase

_PI = math.pi


@nb.njit(cache=True, parallel=True, fastmath=False)
def _wendland_c2(r, h, w, dwdr):
    a = 7.0 / (4.0 * _PI * h * h)
    for k in nb.prange(r.shape[0]):
        q = r[k] / h
        if q < 2.0:
            t = 1.0 - 0.5 * q
            t3 = t * t * t
            w[k] = a * t3 * t * (2.0 * q + 1.0)
            dwdr[k] = -5.0 * a * q * t3 / h
        else:
            w[k] = 0.0
            dwdr[k] = 0.0


@nb.njit(cache=True, parallel=True, fastmath=False)
def _wendland_c4(r, h, w, dwdr):
    a = 9.0 / (4.0 * _PI * h * h)
    for k in nb.prange(r.shape[0]):
        q = r[k] / h
        if q < 2.0:
            t = 1.0 - 0.5 * q
            t2 = t * t
            t5 = t2 * t2 * t
            w[k] = a * t5 * t * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)
            # d/dq: -(14/3) q (1 + 5q/2) t^5, times a  (checked against finite differences in tests)
            dwdr[k] = -a * (14.0 / 3.0) * q * (1.0 + 2.5 * q) * t5 / h
        else:
            w[k] = 0.0
            dwdr[k] = 0.0


@nb.njit(cache=True, parallel=True, fastmath=False)
def _cubic_spline(r, h, w, dwdr):
    a = 10.0 / (7.0 * _PI * h * h)
    for k in nb.prange(r.shape[0]):
        q = r[k] / h
        if q < 1.0:
            w[k] = a * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
            dwdr[k] = a * (-3.0 * q + 2.25 * q * q) / h
        elif q < 2.0:
            t = 2.0 - q
            w[k] = a * 0.25 * t * t * t
            dwdr[k] = -a * 0.75 * t * t / h
        else:
            w[k] = 0.0
            dwdr[k] = 0.0


@nb.njit(cache=True, parallel=True, fastmath=False)
def _quintic_spline(r, h, w, dwdr):
    a = 7.0 / (478.0 * _PI * h * h)
    for k in nb.prange(r.shape[0]):
        q = r[k] / h
        if q < 3.0:
            t3 = 3.0 - q
            t3_4 = t3 * t3 * t3 * t3
            val = t3_4 * t3
            der = -5.0 * t3_4
            if q < 2.0:
                t2 = 2.0 - q
                t2_4 = t2 * t2 * t2 * t2
                val -= 6.0 * t2_4 * t2
                der += 30.0 * t2_4
                if q < 1.0:
                    t1 = 1.0 - q
                    t1_4 = t1 * t1 * t1 * t1
                    val += 15.0 * t1_4 * t1
                    der -= 75.0 * t1_4
            w[k] = a * val
            dwdr[k] = a * der / h
        else:
            w[k] = 0.0
            dwdr[k] = 0.0


class WendlandC2(KernelBase):
    """Wendland (1995) C2, support 2h: Kunz et al. (2015) Eq. 4, the reference kernel."""

    name = "wendland_c2"
    support_factor = 2.0
    _fill = staticmethod(_wendland_c2)


class WendlandC4(KernelBase):
    """Wendland C4, support 2h (MODELS-REFERENCE.md section 1)."""

    name = "wendland_c4"
    support_factor = 2.0
    _fill = staticmethod(_wendland_c4)


class CubicSpline(KernelBase):
    """Cubic B-spline (Monaghan & Lattanzio 1985), support 2h."""

    name = "cubic_spline"
    support_factor = 2.0
    _fill = staticmethod(_cubic_spline)


class QuinticSpline(KernelBase):
    """Quintic spline (Morris et al. 1997), support 3h."""

    name = "quintic_spline"
    support_factor = 3.0
    _fill = staticmethod(_quintic_spline)


@hookimpl
def porescale_kernels():
    return [WendlandC2, WendlandC4, CubicSpline, QuinticSpline]
