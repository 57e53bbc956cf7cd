"""The exact projection: the divergence of Eq. 19 and the pressure force of Eq. 6 as an adjoint pair.

The approximate projection (Kunz Eq. 17-18, Cummins & Rudman 1999) solves a Laplacian L p that is
not the divergence of the pressure force: next to walls the two differ at O(1), the projection
does not remove the divergence there, and a velocity field with zero Eq. 19 divergence need not
conserve volume (docs/validation/32-single-phase-flux.md).  Here the PPE is built from the two
operators themselves, so that the projected velocity has zero discrete divergence, and the pair
is chosen adjoint, so that the projection is orthogonal (it cannot add kinetic energy) and its
null space is the volume-conserving fields.

With an antisymmetric pair vector g_ij = -g_ji (the plain kernel gradient, or the Bonet-Lok
corrected one antisymmetrised, (g~_ij - g~_ji) / 2),

    D_i(v) = sum_j V_j (v_j - v_i) . g_ij                     (Eq. 19, difference form)
    G_i(p) = (1 / rho_i) sum_j V_j (p_i + p_j) g_ij           (Eq. 6, sum form)

satisfy sum_i V_i p_i D_i(v) = -sum_i V_i rho_i v_i . G_i(p) over any particle set.  The rows of
the constraint D(v) = 0 are the real fluid particles and the wall particles next to them (a wall
particle's row, with v_wall = 0, says that no volume flows into it: the no-penetration condition);
the pressures of both are the unknowns.  At an open plane the ghosts leave D (a one-sided
divergence in the plane's layer) and enter G as data only, with the pressure 2 p_w: the sum
form then reads (1 / rho_i) [sum_{j real} V_j (p_j - p_i) g_ij + sum_{ghosts} V_j (2 p_w - 2 p_i)
g_ij] up to sum_j V_j g_ij ~ 0, a ghost value 2 p_w - p_i (Eq. 22 with the row's own pressure).
The unknown part of G stays the adjoint of D.  (With the sources' velocity copied into the ghosts
of D, Eq. 23, and the mirrored ghost pressure 2 p_w - p, the pair is not adjoint, and it blew up at
the outlet: docs/validation/32-single-phase-flux.md.)

The Morris pair Laplacian among the unknowns, alpha = ``STABILISATION`` times, is added to the
matrix: G does not see the lattice checkerboard of the pressure (G p = 0 for it on a regular
lattice), the AMG-preconditioned BiCGStab then stalls at 500 iterations and the pressure is
noise of MPa; with alpha = 0.05 it converges in ~6 iterations.  It leaves a divergence of
alpha dt L_M y per step.

With B = the rows of D on the fluid velocities,
M = diag(rho V) over the fluid particles and y = V p on the unknowns, the projection
v = v* - dt (-M^-1 B^T y + g_w) (g_w: the planes' data) with B v = 0 is

    dt B M^-1 B^T y = dt B g_w - B v*,

a symmetric positive semi-definite system (definite once a plane anchors the pressure).  Its
stencil reaches second neighbours (about four times the entries of Eq. 18).

Status: experimental (``operator: exact`` of the ISPH schemes; the default stays Kunz's
approximate projection).  Measured: the micro-model's velocity flux is uniform along the model
to 2 % where the approximate projection's grows by a factor 4.35 (30 across); the Poiseuille
channel's velocity is 3.9 % off (1.1 % approximate) and its pressure noisy (217 % of dp at
worst, 0.07 % approximate); a particle leaves the hydrostatic box through its floor at step 195
(docs/validation/32-single-phase-flux.md, "The exact projection").
"""

from __future__ import annotations

import numba as nb
import numpy as np
import scipy.sparse as sp

from porescale.particles import Phase

#: alpha of the pressure stabilisation (ExactSystem)
STABILISATION = 0.05


@nb.njit(cache=True)
def _reverse_pairs(ptr, idx):
    """rev[k] = the index of pair (j, i) for pair k = (i, j), -1 where row j does not hold i."""
    n = ptr.shape[0] - 1
    rev = np.full(idx.shape[0], -1, dtype=np.int64)
    for i in range(n):
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            for m in range(ptr[j], ptr[j + 1]):
                if idx[m] == i:
                    rev[k] = m
                    break
    return rev


def antisymmetric_gradient(pairs, corrected: bool) -> np.ndarray:
    """The pair vectors g_ij = -g_ji of the pair: the plain kernel gradient, or the corrected one
    antisymmetrised, (g~_ij - g~_ji) / 2 (a pair without its reverse keeps g~_ij)."""
    if not corrected:
        return np.asarray(pairs.grad_w)
    g = np.asarray(pairs.grad_corr)
    rev = _reverse_pairs(pairs.ptr, pairs.idx)
    out = g.copy()
    ok = rev >= 0
    out[ok] = 0.5 * (g[ok] - g[rev[ok]])
    return out


class ExactSystem:
    """The assembled exact projection of one step (module docstring).

    Attributes: ``unknowns`` (particle indices of the rows: fluid, then the wall particles next to
    fluid, ascending within each), ``fluid`` (the real fluid particles, the columns of B),
    ``B`` (two CSR matrices, one per component), ``matrix`` (dt B M^-1 B^T), ``g_w`` ((n_fluid, 2),
    the planes' pressure data in G), ``volume`` (V of the unknowns)."""

    def __init__(self, sim, corrected: bool, dt: float):
        p = sim.particles
        n = p.count
        pairs = sim.pairs
        fluid = p.real_fluid_mask
        solid = p.phase[:n] == Phase.SOLID
        ghost = p.is_ghost
        g = antisymmetric_gradient(pairs, corrected)
        row = np.repeat(np.arange(n), np.diff(pairs.ptr))
        col = pairs.idx
        wall = np.zeros(n, dtype=bool)
        wall[col[fluid[row] & solid[col]]] = True
        self.fluid = np.flatnonzero(fluid)
        self.unknowns = np.r_[self.fluid, np.flatnonzero(wall)]
        nf, nu = self.fluid.size, self.unknowns.size
        upos = np.full(n, -1, dtype=np.int64)
        upos[self.unknowns] = np.arange(nu)
        fpos = np.full(n, -1, dtype=np.int64)
        fpos[self.fluid] = np.arange(nf)
        gi = np.flatnonzero(ghost)
        V = p.volume[:n]
        # the open planes' ghosts drop out of D (as if they moved with the row: a one-sided
        # divergence in the plane's layer), so no ghost column enters B and its adjoint
        use = (upos[row] >= 0) & ~(row == col) & ~ghost[col]
        r, c, w = row[use], col[use], V[col[use]][:, None] * g[use]
        nb_ = fluid[c]  # neighbour terms V_j v_j . g_ij (walls are at rest)
        self_ = fluid[r]  # -v_i . sum_j V_j g_ij (a wall row has v_i = 0)
        rows = np.r_[upos[r[nb_]], upos[r[self_]]]
        cols = np.r_[fpos[c[nb_]], fpos[r[self_]]]
        self.B = [sp.csr_matrix((np.r_[w[nb_, k], -w[self_, k]], (rows, cols)), shape=(nu, nf)) for k in (0, 1)]
        rho_v = p.density[self.fluid] * V[self.fluid]
        self._rho_v = rho_v
        minv = sp.diags(1.0 / rho_v)
        self.matrix = (dt * (self.B[0] @ minv @ self.B[0].T + self.B[1] @ minv @ self.B[1].T)).tocsr()
        if STABILISATION > 0.0:
            # alpha dt L_M y: the Morris pair Laplacian among the unknowns (Neumann at walls and
            # planes), which penalises the pressure modes that G does not see (the lattice
            # checkerboard, G p = 0) and leaves the smooth pressure nearly alone
            both = (upos[row] >= 0) & (upos[col] >= 0) & (row != col)
            rr, cc = row[both], col[both]
            rvec = np.asarray(pairs.rij)[both]
            r2 = np.sum(rvec * rvec, axis=1) + 1e-4 * sim.h ** 2
            gw = np.asarray(pairs.grad_w)[both]
            wgt = V[cc] * 2.0 / (p.density[rr] + p.density[cc]) * np.maximum(-np.sum(rvec * gw, axis=1), 0.0) / r2
            wgt = wgt / V[rr]  # on y = V p
            lap = sp.csr_matrix((np.r_[-wgt, wgt], (np.r_[upos[rr], upos[rr]], np.r_[upos[cc], upos[rr]])), shape=(nu, nu))
            lap = 0.5 * (lap + lap.T)
            self.matrix = (self.matrix + STABILISATION * dt * lap).tocsr()
        self.volume = V[self.unknowns]
        # the planes' pressure in G: (1 / rho_i) sum_{ghosts j} V_j p_w,j g_ij on the fluid rows
        self.g_w = np.zeros((nf, 2))
        handler = sim.open_boundary_handler
        if gi.size and handler is not None:
            pmap = handler.ghost_pressure_map(n)
            if pmap is not None:
                pw = pmap[3]
                sel = fluid[row] & ghost[col]
                coef = (2.0 * V[col[sel]] * pw[col[sel]] / p.density[row[sel]])[:, None] * g[sel]
                for k in (0, 1):
                    np.add.at(self.g_w[:, k], fpos[row[sel]], coef[:, k])
        self.anchored = bool(gi.size)

    def rhs(self, v_star_fluid: np.ndarray, dt: float) -> np.ndarray:
        """dt B g_w - B v* (the fluid velocities v* in the order of ``fluid``)."""
        return sum(self.B[k] @ (dt * self.g_w[:, k] - v_star_fluid[:, k]) for k in (0, 1))

    def acceleration(self, y: np.ndarray) -> np.ndarray:
        """G p on the fluid particles, -M^-1 B^T y + g_w (n_fluid, 2); v = v* - dt G p."""
        return np.c_[-(self.B[0].T @ y), -(self.B[1].T @ y)] / self._rho_v[:, None] + self.g_w
