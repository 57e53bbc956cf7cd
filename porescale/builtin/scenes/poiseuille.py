"""Scene ``poiseuille``: pressure-driven flow between plates, Kunz Sect. 4.1.1 (Fig. 5).

D = 160 um, L = 3D, rho = 1000 kg/m^3, mu = 1e-3 Pa s, from rest.  The paper gives Re = 7.1 and
dp* = dp / (rho u_avg^2) = 5.06, i.e. dp = 9.964 Pa (u_avg = 0.0444 m/s), and 7500 particles
(50 across D).  Driven by Dirichlet pressures at the inlet (x = 0, p = dp) and the outlet (x = L,
p = 0) through mirrored ghosts (boundary ``mirrored_dirichlet``), no-slip plates (``morris_wall``).
Reference: the transient series (porescale.references.poiseuille), with F = dp / (rho L), and the
linear pressure p = dp (1 - x / L).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.references.poiseuille import poiseuille_velocity, steady_centreline
from porescale.geometry import square_lattice
from porescale.hooks import hookimpl
from porescale.interfaces import OpenBoundary, SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase


class PoiseuilleParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    D: float = Field(160e-6, gt=0.0, description="plate distance [m]")
    length: float | None = Field(None, gt=0.0, description="channel length L [m]; default 3 D")
    rho: float = Field(1000.0, gt=0.0, description="density [kg/m^3]")
    mu: float = Field(1.0e-3, gt=0.0, description="dynamic viscosity [Pa s]")
    dp: float = Field(9.964, description="pressure difference inlet - outlet [Pa]")
    particles_across: int = Field(50, ge=8, description="particles across D when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="layers of wall particles")


class Poiseuille(SceneBase):
    """Pressure-driven channel flow from rest between no-slip plates (Kunz Sect. 4.1.1)."""

    name = "poiseuille"
    Params = PoiseuilleParams
    capabilities = SceneBase.capabilities.replace(scene_provides=("wall_distance", "open_boundaries"))
    diagnostic_names = ("velocity_error_mean", "pressure_error_max", "pressure_profile_error", "t_star")

    def _L(self) -> float:
        return self.params.length if self.params.length is not None else 3.0 * self.params.D

    def default_dx(self) -> float:
        return self.params.D / self.params.particles_across

    def build(self, sim) -> SceneSetup:
        P = self.params
        L, D, dx = self._L(), P.D, sim.dx
        fluid = square_lattice((0.0, 0.0), (L, D), dx)
        ext = int(np.ceil(sim.support_radius / dx)) + 1
        t = P.wall_layers * dx
        xs = (-ext * dx, L + ext * dx)
        below = square_lattice((xs[0], -t), (xs[1], 0.0), dx)
        above = square_lattice((xs[0], D), (xs[1], D + t), dx)
        ps = ParticleSet.from_arrays(fluid, Phase.NONWETTING, dx * dx, {Phase.NONWETTING: P.rho},
                                     {Phase.NONWETTING: P.mu}, capacity=int(1.5 * (len(fluid) + 2 * len(below))))
        ps.add(np.vstack([below, above]), Phase.SOLID, dx * dx, {Phase.SOLID: P.rho}, {Phase.SOLID: P.mu})
        ps.pressure[:] = 0.0
        pad = (ext + 2) * dx
        return SceneSetup(ps, (-pad, -t - dx), (L + pad, D + t + dx))

    def open_boundaries(self, sim):
        L, D = self._L(), self.params.D
        return [OpenBoundary("inlet", (0.0, 0.0), (-1.0, 0.0), (-D, 0.0), self.params.dp, inflow=True),
                OpenBoundary("outlet", (L, 0.0), (1.0, 0.0), (0.0, D), 0.0, inflow=False)]

    def wall_distance(self, position: np.ndarray):
        D = self.params.D
        y = position[:, 1]
        lower = y < 0.5 * D
        d = np.where(lower, y, D - y)
        n = np.zeros_like(position)
        n[:, 1] = np.where(lower, 1.0, -1.0)
        return d, n

    # -- reference ---------------------------------------------------------------------
    def _force(self) -> float:
        return self.params.dp / (self.params.rho * self._L())

    def u_max(self) -> float:
        P = self.params
        return steady_centreline(P.D, self._force(), P.mu / P.rho)

    def exact_u(self, y, t):
        P = self.params
        return poiseuille_velocity(y, t, P.D, self._force(), P.mu / P.rho)

    def _errors(self, sim) -> dict[str, float]:
        P = self.params
        p = sim.particles
        f = p.real_fluid_mask
        pos = p.position[f]
        u_ex = self.exact_u(pos[:, 1], sim.time)
        umax_t = float(np.max(self.exact_u(np.array([0.5 * P.D]), sim.time)))
        verr = float(np.mean(np.abs(p.velocity[f, 0] - u_ex)) / umax_t) if umax_t > 0 else 0.0
        # the pressure p^{n+1} belongs to the positions at which the PPE was solved (start of the
        # step); compare it there, over the particles that took part in that solve (not those
        # inserted at the inlet afterwards, which carry a copied pressure until the next solve)
        xs = self._solved_x(sim)
        ok = np.isfinite(xs)
        perr, pprof = self._pressure_errors(sim, xs[ok], p.pressure[f][ok])
        _, pprof_end = self._pressure_errors(sim, pos[:, 0], p.pressure[f])
        return {"velocity_error_mean": verr, "pressure_error_max": perr, "pressure_profile_error": pprof,
                "pressure_profile_error_end_positions": pprof_end,
                "t_star": sim.time * self.u_max() / P.D, "v_y_max": float(np.max(np.abs(p.velocity[f, 1])))}

    def _solved_x(self, sim) -> np.ndarray:
        """x at which each real fluid particle's pressure was solved (NaN: not in the last solve)."""
        p = sim.particles
        f = p.real_fluid_mask
        handler = sim.open_boundary_handler
        rec = handler.solved_at() if handler is not None else None
        if rec is None or len(rec[0]) == 0:
            return p.position[f, 0].copy()
        ids, xs = rec
        order = np.argsort(ids)
        k = np.clip(np.searchsorted(ids[order], p.ident[f]), 0, len(ids) - 1)
        ok = ids[order][k] == p.ident[f]
        return np.where(ok, xs[order][k][:, 0], np.nan)

    def _pressure_errors(self, sim, x, pressure) -> tuple[float, float]:
        """max |p - p_linear| / dp over particles, and over cross-section means in slabs two
        spacings wide (Kunz Fig. 5b)."""
        P = self.params
        if not P.dp or x.size == 0:
            return 0.0, 0.0
        dev = pressure - P.dp * (1.0 - x / self._L())
        nb = max(int(self._L() / (2.0 * sim.dx)), 1)
        k = np.clip((x / self._L() * nb).astype(np.int64), 0, nb - 1)
        cnt = np.bincount(k, minlength=nb)
        prof = np.bincount(k, weights=dev, minlength=nb)[cnt > 0] / cnt[cnt > 0]
        return float(np.max(np.abs(dev)) / abs(P.dp)), float(np.max(np.abs(prof)) / abs(P.dp))

    def diagnostics(self, sim) -> dict[str, float]:
        return self._errors(sim)

    def reference_errors(self, sim) -> dict[str, float]:
        e = self._errors(sim)
        return {k: e[k] for k in ("velocity_error_mean", "pressure_error_max", "pressure_profile_error", "t_star")}

    def snapshot_fields(self, sim) -> dict[str, np.ndarray]:
        p = sim.particles
        xs = np.full(p.count, np.nan)
        xs[p.real_fluid_mask] = self._solved_x(sim)
        return {"u_exact": self.exact_u(p.position[:, 1], sim.time), "x_solved": xs}


@hookimpl
def porescale_scenes():
    return [Poiseuille]
