"""Built-in time-integration schemes.

``prescribed_motion``: particles follow the scene's prescribed velocity field v(r, t) (classical
RK4 for the trajectories).  It solves no momentum equation; it is the kinematic scheme that tests
the pipeline and the scenes' kinematic references.  The ISPH projection schemes (DF, DI, DFDI)
come with the single-phase engine.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import SchemeBase


class PrescribedMotion(SchemeBase):
    """Particles move with the scene's prescribed velocity field (RK4); no dynamics."""

    name = "prescribed_motion"

    def setup(self, sim) -> None:
        if not hasattr(sim.scene, "velocity"):
            from porescale.errors import ConfigError

            raise ConfigError([f"models.scheme: prescribed_motion needs a scene with a prescribed velocity; "
                               f"scene {sim.scene.name!r} has none"])

    def stages(self) -> list[str]:
        return ["prescribed_velocity", "position_update_rk4"]

    def max_dt(self, sim) -> dict[str, float]:
        vmax = float(np.max(np.linalg.norm(sim.particles.velocity, axis=1))) if sim.particles.count else 0.0
        return {"cfl": sim.h / vmax} if vmax > 0 else {"cfl": np.inf}

    def advance(self, sim, dt: float) -> None:
        p = sim.particles
        vel = sim.scene.velocity
        t = sim.time
        x = p.position.copy()
        k1 = vel(x, t)
        k2 = vel(x + 0.5 * dt * k1, t + 0.5 * dt)
        k3 = vel(x + 0.5 * dt * k2, t + 0.5 * dt)
        k4 = vel(x + dt * k3, t + dt)
        p.position[:] = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        p.velocity[:] = vel(p.position, t + dt)
        sim.update_pairs()


class DFParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    corrected: bool = Field(True, description="use the configured corrected gradient (Kunz: Bonet-Lok everywhere)")
    position_update: Literal["end_velocity", "trapezoidal"] = Field(
        "trapezoidal", description="r += dt v^{n+1}, or r += dt (v^n + v^{n+1}) / 2 (Cummins & Rudman)")
    max_ppe_failures: int = Field(0, ge=0, description="non-converged PPE solves tolerated before the run stops")


class DivergenceFree(SchemeBase):
    """ISPH divergence-free projection (Cummins & Rudman 1999; Kunz Eq. 17 left, 19-21)."""

    name = "df"
    Params = DFParams

    def setup(self, sim) -> None:
        from porescale.errors import ConfigError

        self.solver = sim.models.get("pressure_solver")
        if self.solver is None:
            names = ", ".join(sim.registry.names("pressure_solver"))
            raise ConfigError([f"models.pressure_solver: scheme {self.name!r} needs a PPE solver; available: {names}"])
        self.last_solve = None
        self.ppe_failures = 0
        sim.update_pairs()

    def stages(self) -> list[str]:
        return ["viscous_force (Morris, Eq. 5)", "predictor (Eq. 20)", "ppe_divergence_free (Eq. 17-19)",
                "corrector (Eq. 21)", "position_update"]

    def max_dt(self, sim) -> dict[str, float]:
        p = sim.particles
        vmax = float(np.max(np.linalg.norm(p.velocity, axis=1))) if p.count else 0.0
        nu = float(np.max(p.viscosity / p.density))
        out = {"viscous": 0.125 * sim.h ** 2 / nu}
        if vmax > 0:
            out["cfl"] = sim.h / vmax
        return out

    def advance(self, sim, dt: float) -> None:
        from porescale.errors import SimulationError
        from porescale.operators import morris_viscous_acceleration
        from porescale.ppe import assemble_ppe, divergence, pressure_gradient_force

        p = sim.particles
        pairs = sim.pairs
        grad = pairs.grad_corr if self.params.corrected else pairs.grad_w
        acc = np.zeros((p.count, 2))
        acc += np.asarray(sim.setup.gravity)
        morris_viscous_acceleration(pairs.ptr, pairs.idx, pairs.rij, grad, p.volume, p.density, p.viscosity,
                                    p.velocity, 0.01 * sim.h ** 2, acc)
        v_old = p.velocity.copy()
        v_star = v_old + dt * acc
        system = assemble_ppe(pairs, p.volume, p.density, sim.h, use_corrected=self.params.corrected)
        source = divergence(pairs, p.volume, v_star, use_corrected=self.params.corrected) / dt
        res = self.solver.solve(system.matrix, system.rhs(source), x0=p.pressure[system.rows])
        self.last_solve = res
        if not res.converged:
            self.ppe_failures += 1
            if self.ppe_failures > self.params.max_ppe_failures:
                raise SimulationError(
                    f"step {sim.step + 1}, t = {sim.time + dt:.6g} s: PPE did not converge "
                    f"(residual {res.residual:.3g} after {res.iterations} iterations)",
                    sim.step + 1, sim.time + dt, "PPE not converged")
        system.pressure(res.x, out=p.pressure)
        p.velocity[:] = v_star + dt * pressure_gradient_force(pairs, p.volume, p.density, p.pressure,
                                                              use_corrected=self.params.corrected)
        if self.params.position_update == "trapezoidal":
            p.position[:] += 0.5 * dt * (v_old + p.velocity)
        else:
            p.position[:] += dt * p.velocity
        sim._wrap_periodic()
        sim.update_pairs()

    def diagnostics(self, sim) -> dict[str, float]:
        r = self.last_solve
        if r is None:
            return {}
        return {"ppe_iterations": float(r.iterations), "ppe_residual": float(r.residual),
                "ppe_setup_time": float(r.setup_time), "ppe_solve_time": float(r.solve_time)}


@hookimpl
def porescale_schemes():
    return [PrescribedMotion, DivergenceFree]
