"""Random pillar layouts (Kunz Fig. 1): :func:`random_micromodel`."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from porescale.micromodel.errors import GeometryError
from porescale.micromodel.model import MicroModel


@nb.njit(cache=True)
def _separate(centres, radii, gap, length, width, max_iter):
    """Push overlapping pillars apart until every surface-to-surface gap is >= ``gap`` and every
    pillar keeps ``gap`` from the walls y = 0, y = width and the ends x = 0, x = length: each
    iteration moves both pillars of every pair closer than r_i + r_j + gap by half the shortfall
    (plus 1e-3 gap, so that it ends after finitely many iterations) along their centre line, then
    puts every centre back into its allowed box.  Returns the iterations used (max_iter + 1: not
    separated)."""
    k = centres.shape[0]
    disp = np.zeros((k, 2))
    extra = 1e-3 * gap
    for it in range(max_iter):
        disp[:] = 0.0
        clash = False
        for i in range(k):
            for j in range(i + 1, k):
                dx = centres[j, 0] - centres[i, 0]
                dy = centres[j, 1] - centres[i, 1]
                d = math.sqrt(dx * dx + dy * dy)
                need = radii[i] + radii[j] + gap
                if d < need:
                    clash = True
                    if d > 0.0:
                        ux = dx / d
                        uy = dy / d
                    else:
                        ux = 1.0
                        uy = 0.0
                    push = 0.5 * (need + extra - d)
                    disp[i, 0] -= push * ux
                    disp[i, 1] -= push * uy
                    disp[j, 0] += push * ux
                    disp[j, 1] += push * uy
        if not clash:
            return it
        for i in range(k):
            m = radii[i] + gap + extra
            centres[i, 0] = min(max(centres[i, 0] + disp[i, 0], m), length - m)
            centres[i, 1] = min(max(centres[i, 1] + disp[i, 1], m), width - m)
    return max_iter + 1


def random_micromodel(seed: int = 3, length: float = 2.5e-3, width: float = 1.0e-3, porosity: float = 0.6,
                      radius_min: float = 80e-6, radius_max: float = 160e-6, min_throat: float = 60e-6,
                      spread: float = 0.9, spread_sweeps: int = 300, max_iter: int = 5000,
                      restarts: int = 8) -> MicroModel:
    """Random non-overlapping round pillars in a ``length`` x ``width`` void (Kunz Fig. 1).

    1. Radii are drawn uniformly from [radius_min, radius_max] until their disks cover the solid
       area (1 - ``porosity``) L W; the last one is trimmed to hit it exactly, or, when that would
       make it smaller than radius_min, it is dropped and its area given to other pillars (up to
       radius_max), so the porosity is the target to round-off.
    2. Centres are drawn uniformly in the void (each at least its radius + min_throat from the
       walls and the ends), larger pillars first.
    3. Overlaps are removed by :func:`_separate` (every gap, pillar-pillar, pillar-wall and
       pillar-end, >= ``min_throat``), which also spreads the pillars.  A random sequential
       addition (no moves) jammed near porosity 0.61 ... 0.66 for the default sizes and throat; the
       separation reaches 0.6 for every seed we tried (40).  When it does not converge in
       ``max_iter`` sweeps, the centres are drawn again (up to ``restarts`` times, from the same
       generator: still a function of the seed); then the target is too dense
       (:class:`GeometryError` on ``porosity``).

    The result is checked exactly (all pairs) before it is returned; its ``generator`` holds every
    argument of this call (the defaults filled in), so that a layout file can record them."""
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise GeometryError("seed", f"{seed!r} must be a non-negative integer")
    rng = np.random.default_rng(seed)
    for name, v in (("length", length), ("width", width), ("radius_min", radius_min), ("min_throat", min_throat)):
        if not (v > 0.0 and math.isfinite(v)):
            raise GeometryError(name, f"{v!r} must be a positive length [m]")
    if not 0.0 < porosity < 1.0:
        raise GeometryError("porosity", f"{porosity!r} must lie in (0, 1)")
    if not radius_max >= radius_min:
        raise GeometryError("radius_max", f"{radius_max:g} m is below radius_min {radius_min:g} m")
    if 2.0 * (radius_max + min_throat) > width or 2.0 * (radius_max + min_throat) > length:
        raise GeometryError("radius_max", f"a pillar of radius {radius_max:g} m with the gap min_throat "
                                          f"{min_throat:g} m to both walls does not fit the {width:g} x "
                                          f"{length:g} m void")
    generator = {"seed": int(seed), "length": float(length), "width": float(width), "porosity": float(porosity),
                 "radius_min": float(radius_min), "radius_max": float(radius_max), "min_throat": float(min_throat),
                 "spread": float(spread), "spread_sweeps": int(spread_sweeps), "max_iter": int(max_iter),
                 "restarts": int(restarts)}
    target = (1.0 - porosity) * length * width
    radii = []
    area = 0.0
    while area < target:
        r = rng.uniform(radius_min, radius_max)
        if area + math.pi * r * r > target:
            r = math.sqrt((target - area) / math.pi)
            if r < radius_min:
                break
        radii.append(r)
        area += math.pi * r * r
        if len(radii) > 100000:
            raise GeometryError("radius_min", f"{radius_min:g} m makes more than 1e5 pillars")
    r = np.asarray(radii)
    short = target - area  # > 0 when the last radius would have been below radius_min
    for i in rng.permutation(r.size):  # absorb it into the first pillars (in random order) below radius_max
        if short <= 0.0:
            break
        grow = min(radius_max, math.sqrt(r[i] ** 2 + short / math.pi))
        short -= math.pi * (grow * grow - r[i] * r[i])
        r[i] = grow
    r = np.sort(r)[::-1].copy()
    m = r + min_throat
    s_hex = math.sqrt(2.0 * length * width / (math.sqrt(3.0) * r.size))
    g_soft = max(spread * (s_hex - 2.0 * float(np.mean(r))), min_throat)
    for _attempt in range(max(int(restarts), 1)):
        c = np.column_stack([rng.uniform(m, length - m), rng.uniform(m, width - m)])
        # spread: separate to the gap of a hexagonal packing of the same number and mean size,
        # without insisting on convergence (it evens out the gaps; a hard separation alone leaves
        # most throats at exactly min_throat)
        if g_soft > min_throat:
            _separate(c, r, float(g_soft), float(length), float(width), int(spread_sweeps))
        used = _separate(c, r, float(min_throat), float(length), float(width), int(max_iter))
        mm = MicroModel(length=float(length), width=float(width), centres=c, radii=r,
                        min_throat=float(min_throat), seed=seed, generator=generator)
        if used <= max_iter and mm.min_gap() >= min_throat:
            return mm
    raise GeometryError("porosity", f"{porosity:g} is too dense for radii {radius_min:g} ... {radius_max:g} m "
                                    f"and min_throat {min_throat:g} m (the pillars could not be separated in "
                                    f"{max_iter} sweeps from {max(int(restarts), 1)} random starts); raise the "
                                    f"porosity or lower min_throat")
