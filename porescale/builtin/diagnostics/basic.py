"""Built-in diagnostics selectable in ``models.diagnostics``."""

from __future__ import annotations

import numpy as np

from porescale.hooks import hookimpl
from porescale.interfaces import DiagnosticBase


def kinetic_energy(particles) -> float:
    """sum_i m_i |v_i|^2 / 2 over the fluid particles, per unit depth [J/m]."""
    f = particles.fluid_mask
    m = particles.density[f] * particles.volume[f]
    return float(0.5 * np.sum(m * np.sum(particles.velocity[f] ** 2, axis=1)))


class KineticEnergy(DiagnosticBase):
    """Total kinetic energy per unit depth, sum_i m_i |v_i|^2 / 2 (fluid particles) [J/m]."""

    name = "kinetic_energy"

    def compute(self, sim) -> dict[str, float]:
        return {"kinetic_energy": kinetic_energy(sim.particles)}


class MaxSpeed(DiagnosticBase):
    """Largest fluid particle speed [m/s]."""

    name = "max_speed"

    def compute(self, sim) -> dict[str, float]:
        p = sim.particles
        v = p.velocity[p.fluid_mask]
        return {"max_speed": float(np.max(np.linalg.norm(v, axis=1))) if v.size else 0.0}


@hookimpl
def porescale_diagnostics():
    return [KineticEnergy, MaxSpeed]
