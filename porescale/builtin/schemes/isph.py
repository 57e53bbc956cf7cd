"""What the ISPH projection schemes ``df``, ``di`` and ``dfdi`` share: their parameters, a
predictor (``porescale.predictor.Predictor``, Eq. 20) and a pressure projection
(``porescale.projection.PressureProjection``, Eq. 17-22, 6).  Each scheme is then only its
``advance``: the order of drifts, solves and corrections that makes it the scheme it is."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from porescale.interfaces import SchemeBase
from porescale.predictor import Predictor
from porescale.projection import PressureProjection


class ISPHParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    corrected: bool = Field(True, description="use the corrected gradient (Kunz: Bonet-Lok everywhere)")
    position_update: Literal["end_velocity", "trapezoidal"] = Field(
        "trapezoidal", description="df: r += dt v^{n+1}, or dt (v^n + v^{n+1}) / 2 (Cummins & Rudman)")
    max_ppe_failures: int = Field(0, ge=0, description="non-converged PPE solves tolerated before the run stops")
    projection: Literal["standard", "incremental"] = Field(
        "standard", description="solve for p^{n+1} (Eq. 17-21), or for its increment over p^n")
    increment_weight: float = Field(
        1.0, ge=0.0, le=1.0, description="lambda of the incremental projection (1: pure increment)")
    pressure_force: Literal["auto", "eq6", "pair_density"] = Field(
        "auto", description="pressure force: Kunz Eq. 6, the Eq. 18 pair density, or auto (by density jump)")
    wall_density: Literal["particle", "fluid"] = Field(
        "particle", description="wall density in the pair coefficients: its own, or its fluid partner's")
    viscous_time: Literal["euler", "ab2"] = Field(
        "euler", description="viscous term in the predictor: Euler (Eq. 20) or Adams-Bashforth 2")
    viscous_eta2: float = Field(1e-4, gt=0.0, le=0.1, description="Morris viscous regulariser eta^2 / h^2")


class ISPHScheme(SchemeBase):
    """Base of the ISPH projection schemes: predictor + projection from the parameters."""

    Params = ISPHParams

    @property
    def uses_corrected_gradient(self) -> bool:
        return bool(self.params.corrected)

    def viscous_regulariser(self, h: float) -> float:
        return self.params.viscous_eta2 * h ** 2

    @property
    def increment_weight(self) -> float | None:
        """lambda of the incremental projection, None for the standard one."""
        return self.params.increment_weight if self.params.projection == "incremental" else None

    def setup(self, sim) -> None:
        P = self.params
        self.predictor = Predictor(P.corrected, P.viscous_eta2, P.viscous_time)
        self.projection = PressureProjection.for_simulation(
            sim, corrected=P.corrected, pressure_force=P.pressure_force, wall_density=P.wall_density,
            max_failures=P.max_ppe_failures)
        self.shifting = next(iter(sim.selected("shifting")), None)

    def max_dt(self, sim) -> dict[str, float]:
        return self.predictor.max_dt(sim)

    def diagnostics(self, sim) -> dict[str, float]:
        return self.projection.diagnostics("ppe")
