"""``df_euler``: the divergence-free ISPH projection with a first-order (end-velocity) drift.

Each step: v* from the predictor (Kunz Eq. 20) at r^n, the divergence-free projection of the
core (Eq. 17-19, 21) gives p^{n+1} and v^{n+1}, the selected shifting model (if any) acts on the
pairs of r^n, then r^{n+1} = r^n + dt v^{n+1} (explicit Euler with the end velocity) and the pairs
of r^{n+1}.  One PPE solve and one pair update per step.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import SchemeBase
from porescale.predictor import Predictor
from porescale.projection import PressureProjection


class DFEulerParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    corrected: bool = Field(True, description="use the corrected gradient (Bonet-Lok) in the predictor and PPE")
    viscous_eta2: float = Field(1e-4, gt=0.0, le=0.1, description="Morris viscous regulariser eta^2 / h^2")
    max_ppe_failures: int = Field(0, ge=0, description="non-converged PPE solves tolerated before the run stops")


class DFEuler(SchemeBase):
    """Divergence-free ISPH projection with an end-velocity Euler drift r += dt v^{n+1}."""

    name = "df_euler"
    Params = DFEulerParams

    @property
    def uses_corrected_gradient(self) -> bool:
        return bool(self.params.corrected)

    def viscous_regulariser(self, h: float) -> float:
        return self.params.viscous_eta2 * h ** 2

    def stages(self) -> list[str]:
        return ["predictor (Eq. 20)", "ppe_divergence_free (Eq. 17-19)", "corrector (Eq. 21)",
                "position_update (r += dt v^{n+1})"]

    def setup(self, sim) -> None:
        P = self.params
        self.predictor = Predictor(P.corrected, P.viscous_eta2, "euler")
        self.projection = PressureProjection.for_simulation(sim, corrected=P.corrected,
                                                            max_failures=P.max_ppe_failures)
        self.shifting = next(iter(sim.selected("shifting")), None)

    def advance(self, sim, dt: float) -> None:
        v_star = self.predictor.velocity(sim, dt)
        self.projection.project(sim, v_star, dt)
        if self.shifting is not None:  # on the pairs of r^n, before the drift
            self.shifting.shift(sim, dt)
        p = sim.particles
        sim.move_fluid(dt * p.velocity[p.real_fluid_rows])

    def max_dt(self, sim) -> dict[str, float]:
        return self.predictor.max_dt(sim)

    def diagnostics(self, sim) -> dict[str, float]:
        return self.projection.diagnostics("ppe")


@hookimpl
def porescale_schemes():
    return [DFEuler]
