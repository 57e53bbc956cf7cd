"""Signed distance fields of a micro-model: exact for pillars (numba), from the distance transform
for an image mask."""

from __future__ import annotations

import math

import numba as nb
import numpy as np


# ---------------------------------------------------------------------------------------------
# exact distance to the union of disks and the two walls (numba, brute force over the pillars)
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def _pillar_distance(points, centres, radii, width, dist, normal):
    """Signed distance (positive in the fluid) and unit normal into the fluid for every point:
    the minimum over the disks (|x - c| - r, normal (x - c)/|x - c|) and the walls y = 0
    (distance y, normal +e_y) and y = width (width - y, -e_y).  O(points x pillars): the model has
    at most a few hundred pillars."""
    n = points.shape[0]
    k = centres.shape[0]
    for i in nb.prange(n):
        x = points[i, 0]
        y = points[i, 1]
        best = y
        nx = 0.0
        ny = 1.0
        if width - y < best:
            best = width - y
            ny = -1.0
        for j in range(k):
            dxj = x - centres[j, 0]
            dyj = y - centres[j, 1]
            rr = math.sqrt(dxj * dxj + dyj * dyj)
            d = rr - radii[j]
            if d < best:
                best = d
                if rr > 0.0:
                    nx = dxj / rr
                    ny = dyj / rr
                else:
                    nx = 1.0
                    ny = 0.0
        dist[i] = best
        normal[i, 0] = nx
        normal[i, 1] = ny


def _mask_grids(mask: np.ndarray) -> dict:
    """Signed distance at the pixel centres (pixels; positive in the fluid, +-1/2 at the pixel next
    to the boundary, i.e. the boundary is the pixel edge) of the mask padded with ``pad`` fluid
    columns at both open ends (half the image height: beyond, the top or bottom wall is nearer
    than any solid of the image, so the distance there is exact), and the gradient (gx along +x,
    gy along +y) of its Gaussian-smoothed version (sigma = 1 pixel)."""
    from scipy.ndimage import distance_transform_edt, gaussian_filter

    ny, nx = mask.shape
    pad = max(8, ny // 2 + 2)  # beyond it a wall is nearer than any pillar of the image
    m = np.zeros((ny, nx + 2 * pad), dtype=bool)
    m[:, pad:pad + nx] = mask
    if m.any():
        d_f = distance_transform_edt(~m)  # fluid pixels: distance to the nearest solid pixel centre
        d_s = distance_transform_edt(m)  # solid pixels: distance to the nearest fluid pixel centre
        sd = np.where(m, -(d_s - 0.5), d_f - 0.5)
    else:
        sd = np.full(m.shape, float(pad + nx))
    sm = gaussian_filter(sd, 1.0, mode="nearest")
    g_row, g_col = np.gradient(sm)
    from scipy.ndimage import label

    components = label(mask, structure=np.ones((3, 3)))[1]
    return {"sd": sd, "gx": g_col, "gy": -g_row, "pad": pad, "components": components}
