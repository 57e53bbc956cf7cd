"""Scene ``duct_permeability``: Kunz et al. (2015) Sect. 4.2.1 / Table 1, the dimension-reduction check.

A straight channel of width b (in the simulated plane, y direction) between two solid walls, flow
along x, periodic in x.  The reduced depth a of the micromodel enters through the Hele-Shaw drag
(Kunz Eq. 25, plugin ``hele_shaw``); ``depth: null`` means no drag (flow between two plates, the
last row of Table 1).

Geometry (spacing dx, b = N dx with N an integer):

* fluid particles (phase NONWETTING) at y = (j + 1/2) dx, j = 0..N-1, i.e. in 0 < y < b;
* ``wall_layers`` rows of wall particles (phase SOLID) at y = -(k + 1/2) dx and b + (k + 1/2) dx,
  so the wall surfaces y = 0 and y = b lie half a spacing from the first particle rows on either
  side (the usual Morris placement);
* periodic in x with the cell length l rounded to whole spacings (and made at least two kernel
  supports long so the minimum image is unique); fully developed flow is x-invariant, so the cell
  length does not affect the answer.

Driving: the pressure difference ``dp`` over the length l (Kunz: dp = -10 Pa, b/l = 3, so l = b/3
by default) is applied as the equivalent body force g_x = -dp/(rho l).  For periodic, fully
developed flow the two are identical: the pressure splits into the linear part p = (dp/l) x,
whose gradient -(1/rho) dp/dx = g_x is exactly the body force, and a periodic remainder, which
vanishes for parallel flow (u = u(y), v = 0 solves Stokes + drag with constant pressure).  Only
the gradient dp/l enters the permeability.

Reference: the reduced model the simulation solves (2D Stokes across the width + Hele-Shaw drag),
``porescale.references.duct.kappa_reduced`` = a^2/12 [1 - tanh(x)/x], x = sqrt(3) b/a (b^2/12 for
plates).  The simulated permeability is kappa_sim = mean fluid velocity * mu / (-dp/l) (Kunz
Eq. 26 read backwards); ``kappa_rel_error`` = |kappa_sim - kappa_reduced| / kappa_reduced.  The
3D duct value of Eq. 26 (Tuller & Or 2001) is reported as ``kappa_duct`` for comparison: its
difference from kappa_reduced is the modelling error of the dimension reduction, not a
discretisation error.

Wall geometry for the Morris no-slip walls: :meth:`DuctPermeability.wall_distance`.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.references import duct as duct_ref
from porescale.builtin.diagnostics.basic import kinetic_energy
from porescale.geometry import check_wall_layers, spacings_across
from porescale.hooks import hookimpl
from porescale.interfaces import SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase


class DuctParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    width: float = Field(160e-6, gt=0.0, description="channel width b between the walls [m]")
    depth: float | None = Field(100e-6, gt=0.0, description="reduced depth a [m] of the Hele-Shaw drag; "
                                                               "null: no drag (plates)")
    length: float | None = Field(None, gt=0.0, description="length l over which dp acts [m]; null: b/3")
    dp: float = Field(-10.0, description="pressure difference over the length, p(l) - p(0) [Pa]")
    rho: float = Field(1000.0, gt=0.0, description="density [kg/m^3]")
    mu: float = Field(1.0e-3, gt=0.0, description="dynamic viscosity [Pa s]")
    particles_across: int = Field(40, ge=4, description="b / dx when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="rows of wall particles on each side")


class DuctPermeability(SceneBase):
    """Periodic channel between walls, body-force driven, with or without Hele-Shaw drag (Kunz Table 1)."""

    name = "duct_permeability"
    Params = DuctParams
    capabilities = SceneBase.capabilities.replace(scene_provides=("wall_distance",))
    diagnostic_names = ("mean_velocity", "kappa_sim", "kappa_rel_error", "transient_rel_error", "kinetic_energy")

    # ---- the physical set-up ------------------------------------------------------------
    def default_dx(self) -> float:
        return self.params.width / self.params.particles_across

    @property
    def length(self) -> float:
        P = self.params
        return P.length if P.length is not None else P.width / 3.0

    @property
    def dpdx(self) -> float:
        """Pressure gradient dp/l [Pa/m] represented by the body force."""
        return self.params.dp / self.length

    @property
    def body_force(self) -> float:
        """g_x = -dp / (rho l) [m/s^2]."""
        return -self.dpdx / self.params.rho

    def kappa_reduced(self) -> float:
        P = self.params
        return duct_ref.kappa_reduced(P.width, P.depth)

    def kappa_duct(self) -> float:
        P = self.params
        return duct_ref.kappa_duct(P.width, math.inf if P.depth is None else P.depth)

    def time_scale(self) -> float:
        """1/s_1: the slowest relaxation time of the reduced model from rest [s]."""
        P = self.params
        return 1.0 / float(duct_ref.reduced_decay_rates(P.width, P.depth, P.mu / P.rho, 1)[0])

    def _check_models(self, sim) -> None:
        from porescale.errors import ConfigError

        P = self.params
        # the plate drag: the dimension-reduction terms that declare capabilities.plate_drag
        hs = [m for m in sim.selected("dimension_reduction") if m.capabilities.plate_drag]
        if P.depth is None and hs:
            raise ConfigError([f"scene.params.depth: null (plates) but models.dimension_reduction selects "
                               f"{hs[0].name} (a plate drag); give the depth or drop the drag"])
        if P.depth is not None and not hs:
            raise ConfigError([f"scene.params.depth: {P.depth:g} m needs models.dimension_reduction: a plate-drag "
                               f"term such as [hele_shaw] (or depth: null for plates)"])
        for m in hs:
            d = m.cell_depth()
            if d is not None and not math.isclose(d, P.depth, rel_tol=1e-12):
                raise ConfigError([f"models.params.{m.name}.depth: {d:g} m differs from scene.params.depth "
                                   f"{P.depth:g} m (the reference would not match the simulated model)"])

    def build(self, sim) -> SceneSetup:
        P = self.params
        self._check_models(sim)
        dx = sim.dx
        b = P.width
        ny = spacings_across(b, dx)
        support = sim.support_radius
        check_wall_layers(P.wall_layers, dx, support)
        nx_min = int(math.floor(2.0 * support / dx)) + 1
        nx = max(int(round(self.length / dx)), nx_min)
        L = nx * dx
        x = (np.arange(nx) + 0.5) * dx
        y_f = (np.arange(ny) + 0.5) * dx
        y_w = np.concatenate([-(np.arange(P.wall_layers) + 0.5) * dx, b + (np.arange(P.wall_layers) + 0.5) * dx])
        fx, fy = np.meshgrid(x, y_f, indexing="xy")
        wx, wy = np.meshgrid(x, y_w, indexing="xy")
        pos = np.concatenate([np.column_stack([fx.ravel(), fy.ravel()]), np.column_stack([wx.ravel(), wy.ravel()])])
        phase = np.concatenate([np.full(fx.size, Phase.NONWETTING, dtype=np.int8),
                                np.full(wx.size, Phase.SOLID, dtype=np.int8)])
        rho = {Phase.NONWETTING: P.rho, Phase.SOLID: P.rho}
        mu = {Phase.NONWETTING: P.mu, Phase.SOLID: P.mu}
        ps = ParticleSet.from_arrays(pos, phase, dx * dx, rho, mu)
        self.cell_length = L
        notes = [
            f"channel b = {b:g} m ({ny} particles across), periodic cell {L:g} m ({nx} columns), "
            f"{P.wall_layers} wall layers per side",
            f"pressure gradient dp/l = {self.dpdx:.6g} Pa/m (dp = {P.dp:g} Pa over l = {self.length:g} m) "
            f"applied as body force g_x = {self.body_force:.6g} m/s^2",
            f"reference kappa_reduced = {self.kappa_reduced():.6e} m^2 "
            f"({'plates b^2/12' if P.depth is None else f'Hele-Shaw depth a = {P.depth:g} m'}); "
            f"3D duct (Eq. 26) {self.kappa_duct():.6e} m^2; relaxation time 1/s_1 = {self.time_scale():.4g} s",
        ]
        if nx != int(round(self.length / dx)):
            notes.append(f"periodic cell lengthened to {nx} spacings (two kernel supports); the flow is x-invariant")
        pad = 0.5 * dx
        return SceneSetup(ps, (0.0, -P.wall_layers * dx - pad), (L, b + P.wall_layers * dx + pad),
                          periodic=(True, False), gravity=(self.body_force, 0.0), notes=notes)

    # ---- wall geometry (Morris no-slip walls) -------------------------------------------
    def wall_distance(self, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance to the nearest wall surface (y = 0 or y = b) and the unit normal into the fluid.

        d > 0 in the fluid (0 < y < b), d < 0 in the solid; the normal is +e_y for the lower wall
        (points with y < b/2) and -e_y for the upper one.
        """
        y = np.asarray(position, dtype=float).reshape(-1, 2)[:, 1]
        b = self.params.width
        lower = y < 0.5 * b
        d = np.where(lower, y, b - y)
        n = np.zeros((y.size, 2))
        n[:, 1] = np.where(lower, 1.0, -1.0)
        return d, n

    # ---- diagnostics and reference ------------------------------------------------------
    def mean_velocity(self, sim) -> float:
        p = sim.particles
        m = p.real_fluid_mask
        return float(np.average(p.velocity[m, 0], weights=p.volume[m])) if m.any() else 0.0

    def kappa_sim(self, sim) -> float:
        return self.mean_velocity(sim) * self.params.mu / (-self.dpdx)

    def profile_error(self, sim) -> float:
        """Relative L2 error of u(y) against the steady reduced profile."""
        P = self.params
        p = sim.particles
        m = p.real_fluid_mask
        u_ref = duct_ref.reduced_velocity_profile(p.position[m, 1] - 0.5 * P.width, P.width, P.depth, P.mu, self.dpdx)
        return float(np.linalg.norm(p.velocity[m, 0] - u_ref) / np.linalg.norm(u_ref))

    def _values(self, sim) -> dict[str, float]:
        P = self.params
        k_sim = self.kappa_sim(sim)
        k_ref = self.kappa_reduced()
        u_t = float(duct_ref.reduced_mean_velocity_transient(sim.time, P.width, P.depth, P.mu, P.rho, self.dpdx)[0])
        u = self.mean_velocity(sim)
        return {"mean_velocity": u, "kappa_sim": k_sim, "kappa_rel_error": abs(k_sim - k_ref) / k_ref,
                "transient_rel_error": abs(u - u_t) / abs(u_t) if u_t != 0 else abs(u)}

    def diagnostics(self, sim) -> dict[str, float]:
        return {**self._values(sim), "kinetic_energy": kinetic_energy(sim.particles)}

    def reference_errors(self, sim) -> dict[str, float]:
        v = self._values(sim)
        return {"kappa_rel_error": v["kappa_rel_error"], "transient_rel_error": v["transient_rel_error"],
                "profile_rel_l2_error": self.profile_error(sim), "kappa_sim": v["kappa_sim"],
                "kappa_reduced": self.kappa_reduced(), "kappa_duct": self.kappa_duct()}

    def snapshot_fields(self, sim) -> dict[str, np.ndarray]:
        P = self.params
        p = sim.particles
        u_ref = np.zeros(p.count)
        m = p.real_fluid_mask
        u_ref[m] = duct_ref.reduced_velocity_profile(p.position[m, 1] - 0.5 * P.width, P.width, P.depth, P.mu,
                                                     self.dpdx)
        return {"u_reference": u_ref}


@hookimpl
def porescale_scenes():
    return [DuctPermeability]
