"""Built-in diagnostics selectable in ``models.diagnostics``."""

from __future__ import annotations

import numpy as np

from porescale.hooks import hookimpl
from porescale.interfaces import DiagnosticBase


class KineticEnergy(DiagnosticBase):
    """Total kinetic energy per unit depth, sum_i m_i |v_i|^2 / 2 (fluid particles) [J/m]."""

    name = "kinetic_energy"

    def compute(self, sim) -> dict[str, float]:
        p = sim.particles
        f = p.fluid_mask
        m = p.density[f] * p.volume[f]
        return {"kinetic_energy": float(0.5 * np.sum(m * np.sum(p.velocity[f] ** 2, axis=1)))}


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
