"""``darcy_brinkman``: a uniform linear (Darcy) drag a = -(mu / (rho k)) v on the real fluid.

The momentum equation becomes the Brinkman equation Dv/Dt = -grad p / rho + nu lap v - c v with
c = mu / (rho k) [1/s] for a medium of permeability k [m^2].  The drag is stiff for small k, so it
is treated implicitly: ``implicit_damping`` returns c_i and the predictor (Eq. 20) divides v* by
1 + dt c_i (backward Euler in the drag, unconditionally stable; no time-step limit).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import DimensionReductionBase


class DarcyBrinkmanParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    permeability: float = Field(1.0e-10, gt=0.0, description="permeability k of the medium [m^2]")


class DarcyBrinkman(DimensionReductionBase):
    """Darcy-Brinkman drag -mu v / (rho k) on the real fluid particles, implicit in the predictor."""

    name = "darcy_brinkman"
    Params = DarcyBrinkmanParams

    def coefficients(self, sim) -> np.ndarray:
        """c_i = mu_i / (rho_i k) [1/s] on the real fluid particles, 0 on wall and ghost particles."""
        p = sim.particles
        c = np.zeros(p.count)
        f = p.real_fluid_mask
        c[f] = p.viscosity[f] / (p.density[f] * self.params.permeability)
        return c

    def implicit_damping(self, sim) -> np.ndarray:
        return self.coefficients(sim)

    def diagnostics(self, sim) -> dict[str, float]:
        c = self.coefficients(sim)
        return {"darcy_rate_max": float(c.max()) if c.size else 0.0}


@hookimpl
def porescale_dimension_reduction_terms():
    return [DarcyBrinkman]
