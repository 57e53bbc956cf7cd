"""Throats (narrowest gaps) of the pore space: segments and widths for pillars, widths for an image."""

from __future__ import annotations

import numpy as np


def _segment_blocked(a, b, centres, radii, skip) -> bool:
    """True if the segment a-b passes through a disk other than those in ``skip``."""
    ab = b - a
    L2 = float(ab @ ab)
    if L2 == 0.0:
        return False
    t = np.clip(((centres - a) @ ab) / L2, 0.0, 1.0)
    closest = a + t[:, None] * ab
    d = np.hypot(*(centres - closest).T) - radii
    d[list(skip)] = np.inf
    return bool(np.any(d < 0.0))


def _pillar_throats(centres: np.ndarray, radii: np.ndarray, width: float) -> np.ndarray:
    """Widths of the pillar model's throats, ascending (see :func:`pillar_throat_segments`)."""
    seg = pillar_throat_segments(centres, radii, width)
    return np.sort(seg[:, 4]) if seg.shape[0] else np.array([width])


def pillar_throat_segments(centres: np.ndarray, radii: np.ndarray, width: float) -> np.ndarray:
    """The throats of a pillar model as segments, (m, 5): x_a, y_a, x_b, y_b, width.

    A throat is the segment between two surfaces along the line of centres: two pillars adjacent
    in the Delaunay triangulation of the centres whose segment no third pillar blocks, or a
    pillar and a wall where the pillar is a Delaunay neighbour of its own mirror image in that
    wall (the segment then runs straight to the wall)."""
    from scipy.spatial import Delaunay

    k = centres.shape[0]
    rows = []
    if k == 0:
        return np.zeros((0, 5))
    if k < 2:
        c, r = centres[0], radii[0]
        return np.array([[c[0], c[1] - r, c[0], 0.0, c[1] - r],
                         [c[0], c[1] + r, c[0], width, width - c[1] - r]])
    # the pillars and their mirror images in both walls: a pillar adjacent to its own mirror image
    # has a throat to that wall
    pts = np.vstack([centres, centres * (1, -1), centres * (1, -1) + (0.0, 2.0 * width)])
    tri = Delaunay(pts)
    s = tri.simplices
    edges = np.vstack([s[:, [0, 1]], s[:, [1, 2]], s[:, [0, 2]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    for a, b in edges:
        if a >= k:
            continue  # no real pillar in the edge (a < b)
        if b < k:
            ca, cb = centres[a], centres[b]
            d = float(np.hypot(*(cb - ca)))
            ua = (cb - ca) / d
            pa = ca + radii[a] * ua
            pb = cb - radii[b] * ua
            if not _segment_blocked(pa, pb, centres, radii, (a, b)):
                rows.append((*pa, *pb, d - radii[a] - radii[b]))
        elif b % k == a:  # a pillar and its own mirror: the wall throat
            wall_y = 0.0 if b < 2 * k else width
            pa = np.array([centres[a, 0], centres[a, 1] + (radii[a] if wall_y > 0 else -radii[a])])
            pb = np.array([centres[a, 0], wall_y])
            if not _segment_blocked(pa, pb, centres, radii, (a,)):
                rows.append((*pa, *pb, abs(centres[a, 1] - wall_y) - radii[a]))
    return np.asarray(rows, dtype=float).reshape(-1, 5)


def mask_throat_widths(mask: np.ndarray, pixel: float) -> np.ndarray:
    """Throats of an image: the solids (8-connected components; the top and the bottom wall as two
    more) partition the fluid by nearest solid pixel (the discrete Voronoi diagram of the distance
    transform); the boundary between the cells of two solids runs across the gap between them, and
    the gap is narrowest at the throat: width = min over axis-adjacent fluid pixels p, q of the two
    cells of r_p + r_q + 1 pixel (r the distance of a centre to the solid edge).  Accurate to about
    one pixel."""
    from scipy.ndimage import distance_transform_edt, label

    ny, nx = mask.shape
    m = np.ones((ny + 2, nx), dtype=bool)
    m[1:-1] = mask
    lab, n = label(m, structure=np.ones((3, 3)))
    lab[0, :] = n + 1  # the walls are solids of their own even where a pillar touches them
    lab[-1, :] = n + 2
    d, (ir, ic) = distance_transform_edt(~m, return_indices=True)
    owner = lab[ir, ic]
    r = d - 0.5
    fluid = ~m
    base = n + 3
    keys, widths = [], []
    for sa, sb in (((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
                   ((slice(0, -1), slice(None)), (slice(1, None), slice(None)))):
        oa, ob = owner[sa], owner[sb]
        sel = fluid[sa] & fluid[sb] & (oa != ob)
        keys.append(np.minimum(oa[sel], ob[sel]).astype(np.int64) * base + np.maximum(oa[sel], ob[sel]))
        widths.append((r[sa] + r[sb])[sel] + 1.0)
    key = np.concatenate(keys)
    w = np.concatenate(widths)
    walls = (n + 1) * base + (n + 2)  # wall to wall: only across a model without pillars there
    if n > 0:
        w, key = w[key != walls], key[key != walls]
    if key.size == 0:
        return np.zeros(0)
    uk, inv = np.unique(key, return_inverse=True)
    best = np.full(uk.size, np.inf)
    np.minimum.at(best, inv, w)
    return np.sort(best * pixel)
