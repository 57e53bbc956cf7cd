"""``free_slip_wall``: solid walls that exert no shear.

* Viscous term: nothing.  The predictor's viscous sum already skips solid neighbours, so a
  shear-free wall adds no wall part (``add_viscous`` keeps the base class's no-op).
* Divergence (Eq. 19): the wall particles take the velocity of the fluid row itself, so they drop
  out of the projection source and act only through their pressure rows
  (``porescale.operators.wall_fluid_divergence``).
* Pressure: every wall particle b with real fluid neighbours f is a PPE unknown whose row
  extrapolates the fluid pressure (Shepard average) with the gradient that makes the corrected
  velocity tangential, dp/dn = rho (v*/dt) . n, and the hydrostatic part along the wall:

      p_b - sum_f p_f W_bf / S_b = sum_f rho_f [g . r_bf + (a_f . n)(n . r_bf)] W_bf / S_b,

  S_b = sum_f W_bf, r_bf = r_b - r_f, a_f = v*_f / dt - g, n the wall normal of b (the scene's
  ``wall_distance``).  The mirrored ghosts of open boundaries are in the average too, with their
  eliminated pressure p_g = 2 p_w - (1 - theta) p_a - theta p_b (Eq. 22, ``ghost_pressure_map`` of
  the boundary that owns them), so that the average stays two-sided next to an open plane.  For
  an auxiliary solve (homogeneous data) the right-hand side and p_w are zero.  Wall particles
  without fluid neighbours are not unknowns.
"""

from __future__ import annotations

import numpy as np

from porescale.errors import ConfigError
from porescale.hooks import hookimpl
from porescale.interfaces import BoundaryBase
from porescale.operators import wall_fluid_divergence
from porescale.particles import Phase
from porescale.projection import RowReplacement


class FreeSlipWall(BoundaryBase):
    """Free-slip solid walls: no wall shear, pressure extrapolated from the fluid (Neumann rows)."""

    name = "free_slip_wall"
    # the kit's only wall case is the no-slip Table 1 duct, which a shear-free wall cannot match
    capabilities = BoundaryBase.capabilities.replace(handles_walls=True, conformance_case="none")

    def setup(self, sim) -> None:
        if not sim.scene.provides("wall_distance"):
            raise ConfigError([f"models.boundaries: free_slip_wall needs a scene with wall geometry "
                               f"(wall_distance); scene {sim.scene.name!r} has none"])

    def adjust_divergence(self, sim, velocity: np.ndarray, div: np.ndarray) -> None:
        p, pairs = sim.particles, sim.pairs
        wall_fluid_divergence(pairs.ptr, pairs.idx, sim.gradient, p.volume, velocity, p.real_fluid_mask,
                              p.phase == Phase.SOLID, div)

    def ppe_terms(self, sim, terms) -> None:
        p, pairs = sim.particles, sim.pairs
        n_all = p.count
        solid, fluid = p.phase == Phase.SOLID, p.real_fluid_mask
        # open-boundary ghosts g enter the average with their eliminated pressure (Eq. 22)
        # p_g = 2 p_w - (1 - theta) p_a - theta p_b, from the boundaries' ghost_pressure_map
        ga, gb, th, pw = np.full(n_all, -1), np.full(n_all, -1), np.zeros(n_all), np.zeros(n_all)
        for other in sim.selected("boundary"):
            gm = other.ghost_pressure_map(n_all)
            if gm is not None:
                use = gm[0] >= 0
                ga[use], gb[use], th[use], pw[use] = (np.asarray(a)[use] for a in gm)
        if terms.auxiliary:
            pw[:] = 0.0
        row = np.repeat(np.arange(n_all), np.diff(pairs.ptr))  # row particle of every pair
        k = np.flatnonzero(solid[row] & (fluid | (ga >= 0))[pairs.idx] & (pairs.w > 0.0))
        b, f, w = row[k], pairs.idx[k], pairs.w[k]
        has_fluid = np.zeros(n_all, dtype=bool)
        has_fluid[b[fluid[f]]] = True
        keep = has_fluid[b]  # walls with real fluid neighbours only
        k, b, f, w = k[keep], b[keep], f[keep], w[keep]
        walls, local = np.unique(b, return_inverse=True)
        s = np.bincount(local, weights=w, minlength=walls.size)  # Shepard sums S_b
        g = np.zeros(2) if terms.auxiliary else np.asarray(sim.setup.gravity, dtype=float)
        v_star = None if terms.auxiliary else sim.fields.get("v_star")
        a = np.zeros((f.size, 2)) if v_star is None else v_star[f] / sim.dt - g
        n = sim.scene.wall_distance(p.position[b])[1]
        r = pairs.rij[k]
        gain = p.density[f] * (r @ g + np.sum(a * n, axis=1) * np.sum(r * n, axis=1)) * w
        gain += np.where(ga[f] >= 0, 2.0 * pw[f] * w, 0.0)
        # entries of each row: p_b (coefficient 1), then per neighbour -W/S on p_f (real fluid),
        # or +(1 - theta) W/S on p_a and +theta W/S on p_b (ghost)
        ghost = ga[f] >= 0
        e_row = np.concatenate([np.arange(walls.size), local, local[ghost]])
        e_col = np.concatenate([walls, np.where(ghost, ga[f], f), gb[f][ghost]])
        e_val = np.concatenate([np.ones(walls.size), np.where(ghost, 1.0 - th[f], -1.0) * w / s[local],
                                th[f][ghost] * w[ghost] / s[local[ghost]]])
        order = np.argsort(e_row, kind="stable")
        ptr = np.concatenate([[0], np.cumsum(np.bincount(e_row, minlength=walls.size))])
        inactive = solid.copy()
        inactive[walls] = False
        terms.unknown[inactive] = False  # deep wall particles: no fluid neighbour
        terms.p_fixed[inactive] = 0.0
        terms.row_replacements.append(RowReplacement(walls, ptr, e_col[order].astype(np.int64), e_val[order],
                                                     np.bincount(local, weights=gain, minlength=walls.size) / s))


@hookimpl
def porescale_boundaries():
    return [FreeSlipWall]
