"""Helpers of the two-phase scenes with wetting walls (Kunz Sect. 3.1.2 Eq. 12 and Sect. 4.1.2):
cap geometry, circle fits, the Shepard-smoothed colour and its 1/2 crossings, materials.

The scenes: ``wall_drop`` (:mod:`.wall_drop`), ``capillary_rise`` (:mod:`.capillary_rise`) and
``static_meniscus`` (:mod:`.static_meniscus`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from porescale.interface_fields import smoothed_colour as shepard_colour
from porescale.particles import Phase


# ---------------------------------------------------------------------------------------------
# geometry helpers (also used by the tests)
# ---------------------------------------------------------------------------------------------
def cap_radius(area: float, theta: float) -> float:
    """Radius of the circular cap of contact angle ``theta`` [rad] (through the drop) and ``area``."""
    return math.sqrt(area / (theta - math.sin(theta) * math.cos(theta)))


def fit_circle(points: np.ndarray, geometric: bool = True) -> tuple[float, float, float]:
    """Least-squares circle (x_c, y_c, r): the algebraic fit (Kasa 1976) as the start, then, with
    ``geometric``, the orthogonal-distance fit (Gauss-Newton on |x - c| - r), which has no bias
    towards small radii on short arcs (the Kasa fit alone was 12 deg off on a 30 deg cap)."""
    x, y = points[:, 0], points[:, 1]
    A = np.column_stack([x, y, np.ones_like(x)])
    b = -(x * x + y * y)
    (D, E, F), *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = -0.5 * D, -0.5 * E
    r = math.sqrt(max(xc * xc + yc * yc - F, 0.0))
    if geometric:
        from scipy.optimize import least_squares

        res = least_squares(lambda q: np.hypot(x - q[0], y - q[1]) - q[2], [xc, yc, r])
        xc, yc, r = res.x
    return float(xc), float(yc), float(abs(r))


@nb.njit(cache=True, parallel=True)
def _half_crossings(ptr, idx, r, position, cs, real, r_max, start, out):
    """Pass 1 (``out`` of length 0): per-row count of the pairs (i, j) of real fluid particles with
    r_ij < r_max, cs_i < 1/2 <= cs_j, into ``start[i + 1]``.  Pass 2: the linearly interpolated 1/2
    crossings r_i + t (r_j - r_i), t = (1/2 - cs_i) / (cs_j - cs_i), written from ``start[i]``."""
    n = ptr.shape[0] - 1
    fill = out.shape[0] > 0
    for i in nb.prange(n):
        if not real[i] or not cs[i] < 0.5:
            continue
        m = start[i] if fill else 0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if real[j] and r[k] < r_max and cs[j] >= 0.5:
                if fill:
                    t = (0.5 - cs[i]) / (cs[j] - cs[i])
                    out[m, 0] = position[i, 0] + t * (position[j, 0] - position[i, 0])
                    out[m, 1] = position[i, 1] + t * (position[j, 1] - position[i, 1])
                m += 1
        if not fill:
            start[i + 1] = m


def smoothed_colour(sim) -> np.ndarray:
    """Shepard-smoothed colour sum_j V_j c_j W_ij / sum_j V_j W_ij over fluid j (c = 1 for n)."""
    p = sim.particles
    pairs = sim.pairs
    out = np.empty(p.count)
    shepard_colour(pairs.ptr, pairs.idx, pairs.w, np.ascontiguousarray(p.volume, dtype=np.float64),
                   (p.phase == Phase.NONWETTING).astype(np.float64), p.fluid_mask,
                   np.ones(p.count, dtype=np.bool_), out)
    return out


def interface_points(sim, max_dist: float = 1.01) -> np.ndarray:
    """The points where the colour changes: on every pair of fluid neighbours closer than
    ``max_dist`` dx (default: the axis neighbours of the lattice) whose Shepard-smoothed colours
    straddle 1/2, the linearly interpolated 1/2 crossing.  On the initial lattice caps (which are
    themselves staircases) the geometric circle fit of these points, more than h above the wall,
    recovers the cap angle within 2.7 deg at 2R/dx = 20 and 2.2 deg at 30 (30 ... 150 deg).
    Points in pair order (row by row, neighbours in cache order)."""
    p = sim.particles
    pairs = sim.pairs
    cs = smoothed_colour(sim)
    real = p.real_fluid_mask
    pos = np.ascontiguousarray(p.position, dtype=np.float64)
    start = np.zeros(p.count + 1, dtype=np.int64)
    r_max = max_dist * sim.dx
    _half_crossings(pairs.ptr, pairs.idx, pairs.r, pos, cs, real, r_max, start, np.empty((0, 2)))
    np.cumsum(start, out=start)
    out = np.empty((int(start[-1]), 2))
    if out.shape[0]:
        _half_crossings(pairs.ptr, pairs.idx, pairs.r, pos, cs, real, r_max, start, out)
    return out


def meniscus_angle(points: np.ndarray, gap: float) -> float:
    """Apparent contact angle [deg, through the phase below] of a meniscus between walls at x = 0
    and x = gap: a circle centred on the mid-plane x = gap / 2 is fitted (orthogonal distances;
    start from a parabola), cos(theta) = (gap / 2) / r, positive when the centre lies above the
    meniscus (concave towards the phase above, i.e. the phase below wets)."""
    from scipy.optimize import least_squares

    x = points[:, 0] - 0.5 * gap
    y = points[:, 1]
    b, a = np.polyfit(x * x, y, 1)  # y = a + b x^2: apex curvature 2 b
    if abs(b) < 1e-9 / gap:
        return 90.0
    r0 = 1.0 / (2.0 * b)  # signed: > 0 for a centre above
    res = least_squares(lambda q: np.hypot(x, y - q[0]) - abs(q[1]), [a + r0, abs(r0)])
    yc, r = res.x[0], abs(res.x[1])
    apex = float(np.mean(y[np.argsort(np.abs(x))[:2]]))
    c = (0.5 * gap / r) * (1.0 if yc > apex else -1.0)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _materials(P, phases=(Phase.WETTING, Phase.NONWETTING, Phase.SOLID)):
    rho = {Phase.WETTING: P.rho_w, Phase.NONWETTING: P.rho_n, Phase.SOLID: P.rho_w}
    mu = {Phase.WETTING: P.mu_w, Phase.NONWETTING: P.mu_n, Phase.SOLID: P.mu_w}
    return rho, mu
