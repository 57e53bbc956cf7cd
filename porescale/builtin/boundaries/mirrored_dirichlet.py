"""Open boundaries with a prescribed pressure: ``mirrored_dirichlet`` (Kunz Sect. 3.4.2, Eq. 22-23).

The scene describes its open boundaries with ``scene.open_boundaries(sim)``: a list of
``OpenBoundary`` (a point on the plane, the unit normal pointing *out* of the fluid domain, the
lateral extent of the opening, the pressure p_w, whether particles flow in there).

Each step, before the neighbour search (``before_pairs``):

1. the ghosts of the previous step are removed;
2. real fluid particles that crossed a boundary plane are removed (outflow);
3. at inflow boundaries a new particle is inserted one spacing behind the first particle of each
   lattice slot along the opening whenever the gap to the plane has grown beyond one spacing
   while that particle moves inward (v . n < 0; velocity, phase and material copied from it), so
   a plane with ``inflow`` passes the flow both ways: it refills where the flow comes in and
   removes where it goes out;
4. every real fluid particle within the kernel support of a plane gets a mirrored ghost
   j' (Kunz Fig. 4b): position reflected in the plane, velocity copied unchanged (homogeneous
   Neumann for the velocity, div v = 0 at the boundary, Eq. 23), same phase, volume and density.

In the PPE the ghosts are not unknowns; their pressure p_j' = 2 p_w - p_j (Eq. 22) is eliminated
into the rows of their neighbours (``porescale.projection.ppe_matrix.GhostPairs``), which anchors the pressure level
(a Dirichlet system).  After the solve the ghosts get that pressure, so the pressure force (Eq. 6)
sees it.  Volume fluxes through each plane are recorded as diagnostics.

Check (``check``), the volume balance of the open planes: every real fluid particle that crosses
a plane is removed and the inflow planes refill their openings, so in an incompressible run the
region between the planes stays full and the real fluid volume V = sum_i V_i (real fluid
particles; all of them lie between the planes) keeps its initial value V_0 up to the granularity
of the planes: a plane's last lattice row is removed or inserted as a whole, one row of slots
|extent| / dx, i.e. |extent| dx of volume per plane.  A step with

    |V - V_0| > checks.volume_drift_max * V_0 + sum over the planes of |extent| dx

stops the run (default bound 0.1), naming V, V_0, the inserted and removed volume and the current
flux of each plane, and the particles moving fastest through a plane (within one spacing of it).
V - V_0 is the sum over the planes of inserted minus removed volume, so a drift past the bound is
an imbalance of the plane fluxes: particles lost or created elsewhere, an opening that does not
refill, or a run that is no longer incompressible.
"""

from __future__ import annotations

import math
from typing import Literal

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import BoundaryBase, OpenBoundary  # noqa: F401  (OpenBoundary: the contract's)


class MirroredDirichletParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    ghost_depth: float = Field(2.0, gt=0.0, le=2.0, description="ghost layer depth [kernel support radii]")
    ghost_layout: Literal["lattice", "mirror"] = Field(
        "lattice", description="ghost positions: mirror images (Kunz Fig. 4b) or lattice slots through the plane")


class MirroredDirichlet(BoundaryBase):
    """Dirichlet pressure inlet/outlet by mirrored ghost particles, with inflow and outflow (Eq. 22-23)."""

    name = "mirrored_dirichlet"
    Params = MirroredDirichletParams
    capabilities = BoundaryBase.capabilities.replace(open_boundary_pressures=True)

    def setup(self, sim) -> None:
        from porescale.errors import ConfigError

        if not sim.scene.provides("open_boundaries"):
            raise ConfigError([f"models.boundaries: mirrored_dirichlet needs a scene with open boundaries; "
                               f"scene {sim.scene.name!r} has none"])
        self.planes: list[OpenBoundary] = list(sim.scene.open_boundaries(sim))
        self.ghost_pw = np.zeros(0)
        self.ghost_a = None
        self._ghost_rows = None  # (key, i, g, coef, theta) of the ghost pairs at the current pairs
        self._solved_at = None
        self._dx = float(sim.dx)
        self.stats = {f"{b.name}_{k}": 0.0 for b in self.planes for k in ("inserted", "removed")}
        p = sim.particles
        self.volume0 = float(np.sum(p.volume[p.real_fluid_mask]))  # V_0 of the volume balance [m^2]

    def __getstate__(self):
        """A checkpoint drops the cached ghost pairs (the next solve is on new pairs)."""
        return dict(self.__dict__, _ghost_rows=None)

    def max_dt(self, sim) -> dict[str, float]:
        """``open_plane_drive``: 0.25 sqrt(h / a) with the acceleration a = |p_i - p_j| / (rho_min d_ij)
        that the pressures of two open planes a distance d_ij apart impose on the lightest fluid,
        for the pair with the largest a: the body-force limit of a pressure-driven flow.  At the
        start of a pressure-driven run from rest nothing else may bound dt (no velocity yet for the
        CFL limit); the first steps then carry the fluid several spacings at once."""
        p = sim.particles
        fluid = p.real_fluid_mask
        if len(self.planes) < 2 or not fluid.any():
            return {}
        rho = float(np.min(p.density[fluid]))
        a = 0.0
        for i, bi in enumerate(self.planes):
            for bj in self.planes[i + 1:]:
                d = float(np.linalg.norm(np.subtract(bi.point, bj.point)))
                if d > 0.0:
                    a = max(a, abs(float(bi.pressure) - float(bj.pressure)) / (rho * d))
        return {"open_plane_drive": 0.25 * math.sqrt(sim.h / a)} if a > 0.0 else {}

    # -- boundary data (controllers change the pressures between steps: ``set_pressure``) --------
    def open_planes(self) -> list[OpenBoundary]:
        return self.planes

    def solved_at(self):
        """(ident, position) of the real fluid particles where the last pressure was solved."""
        return self._solved_at

    def open_plane_volumes(self) -> dict[str, tuple[float, float]]:
        v0 = float(self._dx ** 2)
        return {b.name: (self.stats[f"{b.name}_inserted"] * v0, self.stats[f"{b.name}_removed"] * v0)
                for b in self.planes}

    # -- geometry --------------------------------------------------------------------------
    @staticmethod
    def _frame(b: OpenBoundary):
        n = np.asarray(b.normal, dtype=float)
        n = n / np.linalg.norm(n)
        t = np.array([-n[1], n[0]])
        return np.asarray(b.point, dtype=float), n, t

    def before_pairs(self, sim) -> None:
        p = sim.particles
        if np.any(p.is_ghost):
            p.remove(p.is_ghost)
        dx = sim.dx
        # outflow (and any particle that left through an open plane)
        for b in self.planes:
            x0, n, _ = self._frame(b)
            out = p.real_fluid_mask & ((p.position - x0) @ n > 0.0)
            k = int(out.sum())
            if k:
                p.remove(out)
                self.stats[f"{b.name}_removed"] += k
        # inflow
        for b in self.planes:
            if not b.inflow:
                continue
            x0, n, t = self._frame(b)
            fluid = np.flatnonzero(p.real_fluid_mask)
            rel = p.position[fluid] - x0
            depth = -(rel @ n)  # >= 0 inside
            lat = rel @ t
            lo, hi = b.extent
            nslots = max(int(round((hi - lo) / dx)), 1)
            slot = np.floor((lat - lo) / dx).astype(np.int64)
            ok = (slot >= 0) & (slot < nslots) & (depth < 3.0 * dx)
            best = np.full(nslots, np.inf)
            np.minimum.at(best, slot[ok], depth[ok])
            owner = np.full(nslots, -1, dtype=np.int64)
            sel = np.flatnonzero(ok)
            hit = depth[sel] == best[slot[sel]]
            owner[slot[sel[hit]]] = fluid[sel[hit]]
            # only where the flow comes in: the slot's first particle moves away from the plane
            # (v . n < 0).  A gap at a plane the fluid leaves is the lateral disorder of the
            # particles (a neighbouring slot holds its particle), and a particle put there would
            # sit next to that one
            inward = np.zeros(nslots, dtype=bool)
            has = owner >= 0
            inward[has] = p.velocity[owner[has]] @ n < 0.0
            new = np.flatnonzero((best >= dx) & inward)
            if new.size:
                src = owner[new]
                pos = p.position[src] + dx * n  # one spacing closer to the plane
                s = p.add(pos, p.phase[src].copy(), p.volume[src].copy(),
                          velocity=p.velocity[src].copy())
                p.field("density")[s] = p.density[src]
                p.field("viscosity")[s] = p.viscosity[src]
                p.field("pressure")[s] = p.pressure[src]
                self.stats[f"{b.name}_inserted"] += int(new.size)
        # ghosts
        self._make_ghosts(sim)

    def _make_ghosts(self, sim) -> None:
        """Ghost layer of every plane; per ghost g: ``ghost_of`` (velocity source), and the pressure
        extension p_g = 2 p_w - [(1 - theta) p_a + theta p_b] (``ghost_a``, ``ghost_b``,
        ``ghost_theta``, ``ghost_pw``; per-particle arrays, zero / -1 off the ghosts)."""
        p = sim.particles
        dx = sim.dx
        radius = self.params.ghost_depth * sim.support_radius
        gpos, gsrc, ga, gb, gth, gpw = [], [], [], [], [], []
        for b in self.planes:
            x0, n, t = self._frame(b)
            fluid = np.flatnonzero(p.real_fluid_mask)
            d = -((p.position[fluid] - x0) @ n)
            if self.params.ghost_layout == "mirror":
                near = fluid[(d >= 0.0) & (d < radius)]
                if near.size:
                    rel = p.position[near] - x0
                    gpos.append(p.position[near] - 2.0 * np.outer(rel @ n, n))
                    gsrc.append(near)
                    ga.append(near)
                    gb.append(near)
                    gth.append(np.zeros(near.size))
                    gpw.append(float(b.pressure) - self._offset(sim, near))
                continue
            # "lattice": continue every lattice slot (row of particles normal to the plane) through
            # the plane with the slot's spacing dx, starting from the slot's particle nearest the
            # plane; the mirror point of a ghost at depth -e lies at depth e inside, between two
            # particles of the slot (or before the first: linear extrapolation from the first two)
            sel = (d >= 0.0) & (d < radius + 2.0 * dx)
            idx, dep = fluid[sel], d[sel]
            lo, hi = b.extent
            nslots = max(int(round((hi - lo) / dx)), 1)
            slot = np.floor(((p.position[idx] - x0) @ t - lo) / dx).astype(np.int64)
            ok = (slot >= 0) & (slot < nslots)
            idx, dep, slot = idx[ok], dep[ok], slot[ok]
            order = np.lexsort((dep, slot))
            idx, dep, slot = idx[order], dep[order], slot[order]
            starts = np.searchsorted(slot, np.arange(nslots + 1))
            pos, src, a_, b_, th = _lattice_ghosts(p.position, idx, dep, starts, n, dx, radius)
            if src.size:
                gpos.append(pos)
                gsrc.append(src)
                ga.append(a_)
                gb.append(b_)
                gth.append(th)
                gpw.append(float(b.pressure) - self._offset(sim, src))
        if gpos:
            src = np.concatenate(gsrc)
            s = p.add(np.vstack(gpos), p.phase[src].copy(), p.volume[src].copy(), velocity=p.velocity[src].copy())
            p.field("density")[s] = p.density[src]
            p.field("viscosity")[s] = p.viscosity[src]
            p.field("ghost_of")[s] = src
            self.ghost_pw = np.zeros(p.count)
            self.ghost_pw[s] = np.concatenate(gpw)
            self.ghost_a = np.full(p.count, -1, dtype=np.int64)
            self.ghost_b = np.full(p.count, -1, dtype=np.int64)
            self.ghost_theta = np.zeros(p.count)
            self.ghost_a[s] = np.concatenate(ga)
            self.ghost_b[s] = np.concatenate(gb)
            self.ghost_theta[s] = np.concatenate(gth)
            self._set_ghost_pressure(p)
        else:
            self.ghost_pw = np.zeros(p.count)
            self.ghost_a = np.full(p.count, -1, dtype=np.int64)
            self.ghost_b = np.full(p.count, -1, dtype=np.int64)
            self.ghost_theta = np.zeros(p.count)

    @staticmethod
    def _offset(sim, src: np.ndarray) -> np.ndarray:
        """Per ghost, the pressure offset of its phase (``sim.pressure_offsets``): the Dirichlet
        value of the reduced pressure is p_w - offset[phase] (0 when there are no offsets)."""
        return sim.pressure_offsets[sim.particles.phase[src]]

    def _set_ghost_pressure(self, p) -> None:
        g = np.flatnonzero(p.is_ghost)
        if g.size:
            th = self.ghost_theta[g]
            p.pressure[g] = 2.0 * self.ghost_pw[g] - ((1.0 - th) * p.pressure[self.ghost_a[g]]
                                                     + th * p.pressure[self.ghost_b[g]])

    def fill_ghosts_homogeneous(self, sim, values: np.ndarray) -> None:
        """Ghost values of an auxiliary field with p_w = 0 (the dfdi multiplier)."""
        g = np.flatnonzero(sim.particles.is_ghost)
        if g.size:
            th = self.ghost_theta[g]
            values[g] = -((1.0 - th) * values[self.ghost_a[g]] + th * values[self.ghost_b[g]])

    def ghost_pressure_map(self, n: int):
        """(a, b, theta, p_w) per particle: p_g = 2 p_w - (1 - theta) p_a - theta p_b for ghosts."""
        if self.ghost_a is None or self.ghost_a.shape != (n,):
            return None
        return self.ghost_a, self.ghost_b, self.ghost_theta, self.ghost_pw

    def _ghost_pairs(self, sim):
        """(i, g, coef, theta) of the pairs of real fluid rows i with a ghost neighbour g: the
        Eq. 22 coefficients, kept while the pairs are the same (``dfdi`` solves twice on them)."""
        from porescale.projection.ppe_matrix import ghost_coefficients

        p = sim.particles
        pairs = sim.pairs
        key = (sim.counters["pair_updates"], p.count)
        if self._ghost_rows is not None and self._ghost_rows[0] == key:
            return self._ghost_rows[1:]
        sel, i = _ghost_pair_rows(pairs.ptr, pairs.idx, p.is_ghost, p.real_fluid_mask)
        g = pairs.idx[sel]
        coef = ghost_coefficients(pairs.rij[sel], sim.gradient[sel], p.volume[g], p.density[i], p.density[g], sim.h)
        self._ghost_rows = (key, i, g, coef, self.ghost_theta[g])
        return self._ghost_rows[1:]

    def ppe_terms(self, sim, terms) -> None:
        from porescale.projection.ppe_matrix import GhostPairs

        terms.dirichlet = True
        i, g, coef, th = self._ghost_pairs(sim)
        if g.size == 0:
            return
        p_wall = np.zeros(g.size) if terms.auxiliary else self.ghost_pw[g]
        # p_g = 2 p_w - (1 - theta) p_a - theta p_b: one GhostPairs entry per interpolation point
        # (weights summing to 1, so the diagonal and the 2 p_w term come out as for a mirror)
        terms.ghost_pairs.append(GhostPairs(row=np.concatenate([i, i]),
                                            mirror=np.concatenate([self.ghost_a[g], self.ghost_b[g]]),
                                            coef=np.concatenate([coef * (1.0 - th), coef * th]),
                                            p_wall=np.concatenate([p_wall, p_wall])))

    def after_solve(self, sim) -> None:
        p = sim.particles
        self._set_ghost_pressure(p)
        # where the pressure was solved: the PPE is assembled at the start-of-step positions, the
        # particles then move by ~dt v (at 50 across 0.05 % of dp along the channel on average);
        # a pressure diagnostic compares with a reference at these positions (scene_poiseuille)
        f = p.real_fluid_mask
        self._solved_at = (p.ident[f].copy(), p.position[f].copy())

    def check(self, sim):
        """The volume balance of the open planes (module docstring)."""
        p = sim.particles
        f = p.real_fluid_mask
        volume = float(np.sum(p.volume[f]))
        v0 = getattr(self, "volume0", volume)
        slack = sum(abs(b.extent[1] - b.extent[0]) for b in self.planes) * sim.dx
        bound = sim.checks.volume_drift_max
        if not abs(volume - v0) > bound * v0 + slack:
            return None
        from porescale.failures import largest
        from porescale.interfaces import CheckFailure

        diag = self.diagnostics(sim)
        planes = ", ".join(f"{b.name} (in {diag[f'{b.name}_inserted_volume']:.3g} m^2, out "
                           f"{diag[f'{b.name}_removed_volume']:.3g} m^2, flux {diag[f'flux_{b.name}']:.3g} m^2/s)"
                           for b in self.planes)
        through = np.zeros(p.count)  # |v . n| within one spacing of a plane
        for b in self.planes:
            x0, n, _ = self._frame(b)
            near = f & (-((p.position - x0) @ n) < sim.dx)
            through = np.where(near, np.maximum(through, np.abs(p.velocity @ n)), through)
        rows = largest(through, among=through > 0.0)
        change = (volume - v0) / v0 if v0 > 0.0 else np.inf
        return CheckFailure(
            "open-boundary volume imbalance",
            f"real fluid volume {volume:.4g} m^2 is {100 * abs(change):.3g} % {'above' if change > 0 else 'below'} its "
            f"initial {v0:.4g} m^2 (bound: checks.volume_drift_max = {bound:g} + one row per plane, "
            f"{slack:.3g} m^2); planes: {planes}", rows, through[rows], "|v . n| [m/s]",
            label="fastest particles through the planes")

    def diagnostics(self, sim) -> dict[str, float]:
        """Cumulative inserted / removed particle volumes and the current volume flux through each
        plane, sum_i V_i (v_i . n) / dx over the real particles within one spacing of it [m^2/s]."""
        p = sim.particles
        out = {}
        v0 = float(sim.dx ** 2)
        for b in self.planes:
            x0, n, _ = self._frame(b)
            f = p.real_fluid_mask
            d = -((p.position[f] - x0) @ n)
            band = d < sim.dx
            out[f"flux_{b.name}"] = float(np.sum(p.volume[f][band] * (p.velocity[f][band] @ n)) / sim.dx)
            out[f"{b.name}_inserted_volume"] = self.stats[f"{b.name}_inserted"] * v0
            out[f"{b.name}_removed_volume"] = self.stats[f"{b.name}_removed"] * v0
        return out


@nb.njit(cache=True)
def _lattice_ghosts(position, idx, dep, starts, n, dx, radius):
    """The ghosts of the "lattice" layout for the slots of one plane (particles ``idx`` sorted by
    slot, then by depth ``dep`` inside; slot k is ``starts[k]:starts[k+1]``): ghost m of a slot sits
    at the slot's first particle + m dx n, at depth e = m dx - dep_first outside (0 < e < radius);
    its mirror point at depth e inside lies between particles a and b of the slot at fraction theta
    (before the first two: linear extrapolation from them; a = b, theta = 0 for a one-particle
    slot); its velocity source is the nearer of a and b.  Returns (position, source, a, b, theta).

    Only lattice points beyond the plane get a ghost (m > dep_first / dx): where the slot's first
    particle lies deeper than one spacing (a column thinned by lateral motion at an outflow plane),
    the points between it and the plane stay empty instead of holding ghosts inside the fluid
    domain, which would fill the hole in the number density (the density-invariance correction
    would not refill it) and extrapolate their pressure over several spacings.  The extrapolation
    is limited to one spacing of the slot's first pair (theta >= -1), and beyond the slot's last
    particle to that particle's value (theta <= 1): with disordered particles two of a slot can
    lie at nearly the same depth, and 1 / (dep_b - dep_a) would amplify the pressure noise."""
    nslots = starts.shape[0] - 1
    count = 0
    for k in range(nslots):
        s0 = starts[k]
        if starts[k + 1] == s0:
            continue
        m0 = int(math.floor(dep[s0] / dx)) + 1  # the first lattice point beyond the plane
        mmax = int(math.ceil((radius + dep[s0]) / dx))
        for m in range(m0, mmax + 1):
            if 0.0 < m * dx - dep[s0] < radius:
                count += 1
    pos = np.empty((count, 2))
    src = np.empty(count, dtype=np.int64)
    ga = np.empty(count, dtype=np.int64)
    gb = np.empty(count, dtype=np.int64)
    th = np.empty(count)
    q = 0
    for k in range(nslots):
        s0 = starts[k]
        s1 = starts[k + 1]
        if s1 == s0:
            continue
        first = idx[s0]
        m0 = int(math.floor(dep[s0] / dx)) + 1
        mmax = int(math.ceil((radius + dep[s0]) / dx))
        for m in range(m0, mmax + 1):
            e = m * dx - dep[s0]
            if e >= radius or e <= 0.0:
                continue
            pos[q, 0] = position[first, 0] + m * dx * n[0]
            pos[q, 1] = position[first, 1] + m * dx * n[1]
            if s1 - s0 == 1:
                ga[q] = idx[s0]
                gb[q] = idx[s0]
                th[q] = 0.0
                src[q] = idx[s0]
            else:
                # j = clip(searchsorted(dep[s0:s1], e) - 1, 0, len - 2): the last depth below e
                j = np.searchsorted(dep[s0:s1], e) - 1
                j = min(max(j, 0), s1 - s0 - 2)
                a = idx[s0 + j]
                b = idx[s0 + j + 1]
                gap = dep[s0 + j + 1] - dep[s0 + j]
                t = min(max((e - dep[s0 + j]) / gap, -1.0), 1.0) if gap > 1e-9 * dx else 0.0
                ga[q] = a
                gb[q] = b
                th[q] = t
                src[q] = a if t < 0.5 else b
            q += 1
    return pos, src, ga, gb, th


@nb.njit(cache=True)
def _ghost_pair_rows(ptr, idx, is_ghost, is_row):
    """(pair index k, row i) of every pair of a row with ``is_row[i]`` whose neighbour is a ghost."""
    n = ptr.shape[0] - 1
    count = 0
    for i in range(n):
        if is_row[i]:
            for k in range(ptr[i], ptr[i + 1]):
                if is_ghost[idx[k]]:
                    count += 1
    sel = np.empty(count, dtype=np.int64)
    rows = np.empty(count, dtype=np.int64)
    m = 0
    for i in range(n):
        if is_row[i]:
            for k in range(ptr[i], ptr[i + 1]):
                if is_ghost[idx[k]]:
                    sel[m] = k
                    rows[m] = i
                    m += 1
    return sel, rows


@hookimpl
def porescale_boundaries():
    return [MirroredDirichlet]
