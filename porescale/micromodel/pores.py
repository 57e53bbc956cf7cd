"""Pore bodies of an image: diameters of the maximal inscribed disks."""

from __future__ import annotations

import numpy as np


def solid_edge_distance(mask: np.ndarray) -> np.ndarray:
    """Per pixel of an image (True = solid): the distance of its centre to the nearest solid
    pixel's edge [pixels] (Euclidean distance transform minus half a pixel), with the rows just
    above and below the image solid (the walls) and nothing solid beyond the open ends."""
    from scipy.ndimage import distance_transform_edt

    ny, nx = mask.shape
    m = np.ones((ny + 2, nx), dtype=bool)
    m[1:-1] = mask
    return distance_transform_edt(~m)[1:-1] - 0.5


def mask_pore_diameters(mask: np.ndarray, pixel: float) -> np.ndarray:
    """Pore bodies of an image, each measured by its maximal inscribed disk; returns the disk
    diameters 2 r [m], one per pore body.

    1. r: for every fluid pixel, the Euclidean distance transform (distance of its centre to the
       nearest solid pixel centre) minus half a pixel, i.e. the distance to the solid's pixel
       edge.  The rows just above and below the image are solid (the walls); beyond the open
       left and right ends nothing is solid.
    2. Candidate centres: the fluid pixels whose r is the largest within the square window of
       half-size ceil(r_hi) pixels around them, r_hi the upper edge of r's band (the band edges
       are the distinct integer parts of 24 geometric steps from 1 pixel to the largest r; r
       below 1 pixel is no pore body), so the window holds the pixel's own inscribed disk: a
       candidate is a local maximum of r over that disk.
    3. 8-connected candidates (a plateau of r) count once, at their largest r.
    4. In order of decreasing r, a candidate whose centre lies inside a disk already kept is
       dropped (the same pore body seen twice); the rest are the pore bodies.

    Needs about 20 pixels across the narrowest throat: coarser images show spurious ridge
    maxima (on the seed-3 model of :func:`random_micromodel` the mean was 176, 174, 160, 149 um
    and the count 38, 38, 43, 49 at 2.5, 5, 7.5, 10 um pixels)."""
    from scipy.ndimage import label, maximum, maximum_filter, maximum_position

    r = solid_edge_distance(mask)
    rmax = float(r.max()) if r.size else 0.0
    if rmax < 1.0:
        return np.zeros(0)
    los = np.unique(np.floor(np.geomspace(1.0, rmax, 24)))
    peaks = np.zeros(mask.shape, dtype=bool)
    for i, lo in enumerate(los):
        hi = los[i + 1] if i + 1 < los.size else np.inf
        half = int(np.ceil(min(hi, rmax)))
        mf = maximum_filter(r, size=2 * half + 1, mode="constant", cval=-1.0)
        peaks |= (r >= lo) & (r < hi) & (r >= mf) & ~mask
    lab, n = label(peaks, structure=np.ones((3, 3)))
    if n == 0:
        return np.zeros(0)
    idx = np.arange(1, n + 1)
    val = np.asarray(maximum(r, lab, index=idx))
    pos = np.asarray(maximum_position(r, lab, index=idx), dtype=float).reshape(-1, 2)
    # a peak whose centre lies inside a larger inscribed disk is part of that pore body
    order = np.argsort(-val, kind="stable")
    kept: list[int] = []
    for i in order:
        if kept:
            kp = pos[kept]
            if np.any(np.hypot(kp[:, 0] - pos[i, 0], kp[:, 1] - pos[i, 1]) < val[kept]):
                continue
        kept.append(int(i))
    return 2.0 * val[kept] * pixel
