"""The easiest path of the non-wetting phase through an image: the width of its narrowest throat."""

from __future__ import annotations

import numpy as np

from porescale.micromodel.pores import solid_edge_distance


def mask_breakthrough_width(mask: np.ndarray, pixel: float) -> float:
    """Width b* [m] of the narrowest throat on the widest path from the left end to the right end
    of an image (True = solid; the rows just above and below it are the walls, the ends are open).

    A meniscus with in-plane curvature 2 cos(theta) / b passes a throat of width b once the
    pressure difference exceeds its entry pressure (Kunz Eq. 29-30), so the invasion can cross
    the model only along a path whose throats are all wider than the one it is held at: the
    smallest pressure that lets the front break through is the entry pressure of b*, the largest
    b such that the fluid pixels whose inscribed-disk radius r (distance of the centre to the solid
    edge, as for :func:`porescale.micromodel.pores.mask_pore_diameters`) is at least b / 2 connect
    the two ends (8-connected).  Found by bisection over the distinct values of r.  Across a gap of
    w pixels the largest r is w / 2 (w odd: a pixel on the centre line) or w / 2 - 1/2 (w even), so
    b* = 2 r* + 1/2 pixel is within half a pixel of the gap.  0 when the ends are not connected."""
    from scipy.ndimage import label

    r = solid_edge_distance(mask)
    fluid = ~np.asarray(mask, dtype=bool)
    eight = np.ones((3, 3), dtype=bool)

    def crosses(level: float) -> bool:
        lab, n = label(fluid & (r >= level), structure=eight)
        if n == 0:
            return False
        left = np.unique(lab[:, 0])
        right = np.unique(lab[:, -1])
        return bool(np.intersect1d(left[left > 0], right[right > 0]).size)

    levels = np.unique(r[fluid])
    if levels.size == 0 or not crosses(float(levels[0])):
        return 0.0
    lo, hi = 0, levels.size - 1  # crosses(levels[lo]) holds
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if crosses(float(levels[mid])):
            lo = mid
        else:
            hi = mid - 1
    return float((2.0 * levels[lo] + 0.5) * pixel)
