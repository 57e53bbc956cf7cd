"""Solid walls: ``morris_wall`` — no-slip after Morris et al. (1997) / Morris (2000), Kunz Sect. 3.4.1.

Wall particles (phase SOLID) fill the solid with the fluid spacing, in at least as many layers as
the kernel support is wide.  The scene provides the geometry as ``scene.wall_distance(position)
-> (d, n)``: signed distance to the wall surface (positive in the fluid) and the unit wall normal
pointing into the fluid.

* **Viscous term** (Kunz Fig. 4a): artificial wall-particle velocities, only in the viscous sum
  (``porescale.operators.morris_wall_viscous``).
* **Projection**: wall particles carry no projected velocity in the divergence source of Eq. 19
  (the scheme sets their v* = 0, Sect. 3.4.1).
* **Wall pressure** (our choice; Kunz does not state one, see docs/models.md): every wall
  particle b with fluid neighbours is a PPE unknown whose row is the extrapolation of Adami, Hu &
  Adams (2012) written implicitly,

      p_b - sum_f p_f W_bf / sum_f W_bf = (g - a_b) . sum_f rho_f r_bf W_bf / sum_f W_bf,

  with r_bf = r_b - r_f and a fixed wall (a_b = 0).  It makes the wall pressure consistent with the
  Neumann condition dp/dn = rho g . n (hydrostatics), keeps the repulsion of the wall in the
  pressure force (Eq. 6), and is solved together with the fluid rows, so there is no lag.  Wall
  particles without fluid neighbours are not unknowns (they touch no fluid row).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import BoundaryBase
from porescale.operators import morris_wall_viscous, wall_fluid_divergence
from porescale.particles import Phase
from porescale.projection.boundary_terms import RowReplacement


class MorrisWallParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    beta_max: float = Field(10.0, ge=1.0, description="clamp of 1 + d_B/d_A in the artificial wall velocity")
    divergence_wall_velocity: Literal["zero", "fluid"] = Field(
        "fluid", description="wall velocity in the Eq. 19 source: zero (Kunz as printed) or the fluid particle's")


@nb.njit(cache=True)
def _extrapolation_rows(ptr, idx, rij, w, density, is_solid, is_fluid, ghost_a, ghost_b, ghost_theta, ghost_pw,
                        gx, gy, extra_acc, wall_normal, rows_out, ptr_out, cols_out, coef_out, rhs_out):
    """Rows p_b - sum_f p_f W_bf / S_b = sum_f rho_f [g . r_bf + (a_f . n_b)(n_b . r_bf)] W_bf / S_b
    for solid b with real fluid neighbours (a_f = v*_f / dt - g); returns the number of rows written.

    The sums run over the real fluid neighbours *and* the Dirichlet ghosts g of the open boundaries
    (ghost_a[g] >= 0) with their eliminated pressure p_g = 2 p_w - (1 - theta) p_a - theta p_b
    (Eq. 22; a = b, theta = 0 for a mirror image): coefficients +(1 - theta) W/S on p_a, +theta W/S
    on p_b, 2 p_w W / S on the right-hand side.  Without the ghosts a wall particle next to an open plane
    averages the fluid on one side only and its pressure is biased (by ~8 % of dp at the Poiseuille
    corners, 16 across), which bends the whole pressure profile."""
    n = ptr.shape[0] - 1
    m = 0
    nnz = 0
    ptr_out[0] = 0
    for b in range(n):
        if not is_solid[b]:
            continue
        s = 0.0
        s_real = 0.0
        for k in range(ptr[b], ptr[b + 1]):
            f = idx[k]
            if is_fluid[f]:
                s += w[k]
                s_real += w[k]
            elif ghost_a[f] >= 0:
                s += w[k]
        if s_real <= 0.0:
            continue
        rows_out[m] = b
        cols_out[nnz] = b
        coef_out[nnz] = 1.0
        nnz += 1
        acc = 0.0
        pw = 0.0
        for k in range(ptr[b], ptr[b + 1]):
            f = idx[k]
            if w[k] <= 0.0:
                continue
            gh = ghost_a[f] >= 0
            if not (is_fluid[f] or gh):
                continue
            if gh:
                th = ghost_theta[f]
                cols_out[nnz] = ghost_a[f]
                coef_out[nnz] = (1.0 - th) * w[k] / s
                nnz += 1
                if th != 0.0:
                    cols_out[nnz] = ghost_b[f]
                    coef_out[nnz] = th * w[k] / s
                    nnz += 1
                pw += 2.0 * ghost_pw[f] * w[k]
            else:
                cols_out[nnz] = f
                coef_out[nnz] = -w[k] / s
                nnz += 1
            an = extra_acc[f, 0] * wall_normal[b, 0] + extra_acc[f, 1] * wall_normal[b, 1]
            rn = rij[k, 0] * wall_normal[b, 0] + rij[k, 1] * wall_normal[b, 1]
            acc += density[f] * (gx * rij[k, 0] + gy * rij[k, 1] + an * rn) * w[k]
        rhs_out[m] = (acc + pw) / s
        m += 1
        ptr_out[m] = nnz
    return m


class MorrisWall(BoundaryBase):
    """No-slip walls: Morris artificial velocities (viscous term), implicit extrapolated wall pressure."""

    name = "morris_wall"
    Params = MorrisWallParams
    capabilities = BoundaryBase.capabilities.replace(handles_walls=True)

    def setup(self, sim) -> None:
        from porescale.errors import ConfigError

        if not sim.scene.provides("wall_distance"):
            raise ConfigError([f"models.boundaries: morris_wall needs a scene with wall geometry "
                               f"(wall_distance); scene {sim.scene.name!r} has none"])
        self._normals = None

    def _wall_normals(self, sim) -> np.ndarray:
        """Unit normal of the wall each solid particle belongs to, per particle row.

        Walls do not move; the normals are computed once per wall particle and looked up by
        particle identifier, so that open boundaries may reorder the rows."""
        p = sim.particles
        solid = p.phase == Phase.SOLID
        if self._normals is None:
            table = np.zeros((int(p.ident.max()) + 1, 2))
            table[p.ident[solid]] = sim.scene.wall_distance(p.position[solid])[1]
            self._normals = table
        nrm = np.zeros((p.count, 2))
        nrm[solid] = self._normals[p.ident[solid]]
        return nrm

    def adjust_divergence(self, sim, v_star: np.ndarray, div: np.ndarray) -> None:
        if self.params.divergence_wall_velocity == "zero":
            return
        p = sim.particles
        pairs = sim.pairs
        grad = sim.gradient
        wall_fluid_divergence(pairs.ptr, pairs.idx, grad, p.volume, v_star, p.real_fluid_mask,
                              p.phase == Phase.SOLID, div)

    def add_viscous(self, sim, acc: np.ndarray) -> None:
        p = sim.particles
        pairs = sim.pairs
        rows = p.real_fluid_mask
        d = np.zeros(p.count)
        nrm = np.zeros((p.count, 2))
        dd, nn = sim.scene.wall_distance(p.position[rows])
        d[rows] = dd
        nrm[rows] = nn
        morris_wall_viscous(pairs.ptr, pairs.idx, pairs.rij, sim.gradient, p.volume, p.density, p.viscosity,
                            p.velocity, sim.viscous_regulariser, rows, p.phase == Phase.SOLID, d, nrm, self.params.beta_max,
                            1e-3 * sim.dx, acc)

    def ppe_terms(self, sim, terms) -> None:
        p = sim.particles
        pairs = sim.pairs
        solid = p.phase == Phase.SOLID
        fluid = p.real_fluid_mask
        n = p.count
        nsolid = int(solid.sum())
        rows = np.empty(nsolid, dtype=np.int64)
        ptr = np.empty(nsolid + 1, dtype=np.int64)
        cap = 2 * pairs.idx.shape[0] + nsolid  # a ghost neighbour may take two columns
        cols = np.empty(cap, dtype=np.int64)
        coef = np.empty(cap)
        rhs = np.empty(nsolid)
        g = (0.0, 0.0) if terms.auxiliary else sim.setup.gravity
        v_star = None if terms.auxiliary else sim.fields.get("v_star")
        extra = np.zeros((n, 2)) if v_star is None else v_star / sim.dt - np.asarray(g)
        ghost = p.is_ghost
        extra[~(fluid | ghost)] = 0.0
        # pressures of the open-boundary ghosts in terms of the unknowns (mirrored_dirichlet)
        ga = np.full(n, -1, dtype=np.int64)
        gb = np.full(n, -1, dtype=np.int64)
        gth = np.zeros(n)
        gpw = np.zeros(n)
        for b in sim.selected("boundary"):
            gm = b.ghost_pressure_map(n)
            if gm is not None:
                use = gm[0] >= 0
                ga[use], gb[use], gth[use], gpw[use] = gm[0][use], gm[1][use], gm[2][use], gm[3][use]
        if terms.auxiliary:  # homogeneous data: p_w = 0 at the open planes too
            gpw[:] = 0.0
        m = _extrapolation_rows(pairs.ptr, pairs.idx, pairs.rij, pairs.w, p.density, solid, fluid, ga, gb, gth, gpw,
                                float(g[0]), float(g[1]), extra, self._wall_normals(sim), rows, ptr, cols, coef, rhs)
        active = np.zeros(n, dtype=bool)
        active[rows[:m]] = True
        terms.unknown[solid & ~active] = False  # deep wall particles: no fluid neighbour
        terms.p_fixed[solid & ~active] = 0.0
        nnz = ptr[m]
        terms.row_replacements.append(RowReplacement(rows[:m].copy(), ptr[:m + 1].copy(), cols[:nnz].copy(),
                                                     coef[:nnz].copy(), rhs[:m].copy()))


@hookimpl
def porescale_boundaries():
    return [MorrisWall]
