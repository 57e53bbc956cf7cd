"""``prescribed_motion``: particles follow the scene's prescribed velocity field v(r, t)
(classical RK4 for the trajectories).  It solves no momentum equation; it is the kinematic scheme
that tests the pipeline and the scenes' kinematic references."""

from __future__ import annotations

import numpy as np

from porescale.hooks import hookimpl
from porescale.interfaces import SchemeBase


class PrescribedMotion(SchemeBase):
    """Particles move with the scene's prescribed velocity field (RK4); no dynamics."""

    name = "prescribed_motion"

    def setup(self, sim) -> None:
        if not sim.scene.provides("velocity"):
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


@hookimpl
def porescale_schemes():
    return [PrescribedMotion]
