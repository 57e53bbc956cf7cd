"""What the ISPH projection schemes ``df``, ``di`` and ``dfdi`` share: their parameters, a
predictor (``porescale.predictor.Predictor``, Eq. 20) and a pressure projection
(``porescale.projection.PressureProjection``, Eq. 17-22, 6).  Each scheme is then only its
``advance``: the order of drifts, solves and corrections that makes it the scheme it is."""

from __future__ import annotations

import logging
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.interfaces import SchemeBase
from porescale.predictor import Predictor
from porescale.projection import PressureProjection

log = logging.getLogger(__name__)


class ISPHParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    corrected: bool = Field(True, description="use the corrected gradient (Kunz: Bonet-Lok everywhere)")
    position_update: Literal["end_velocity", "trapezoidal"] = Field(
        "trapezoidal", description="df: r += dt v^{n+1}, or dt (v^n + v^{n+1}) / 2 (Cummins & Rudman)")
    max_ppe_failures: int = Field(0, ge=0, description="non-converged PPE solves tolerated before the run stops")
    projection: Literal["standard", "incremental", "auto"] = Field(
        "standard", description="solve for p^{n+1} (Eq. 17-21), for its increment over p^n, or auto: the "
                                "increment where it is stable (incremental_is_stable), else standard")
    operator: Literal["approximate", "exact"] = Field(
        "approximate", description="divergence-free PPE: the Eq. 18 Laplacian, or the divergence of the adjoint pressure force")
    increment_weight: float = Field(
        1.0, ge=0.0, le=1.0, description="lambda of the incremental projection (1: pure increment)")
    pressure_force: Literal["auto", "eq6", "pair_density"] = Field(
        "auto", description="pressure force: Kunz Eq. 6, the Eq. 18 pair density, or auto (by density jump)")
    wall_density: Literal["particle", "fluid"] = Field(
        "particle", description="wall density in the pair coefficients: its own, or its fluid partner's")
    viscous_time: Literal["euler", "ab2"] = Field(
        "euler", description="viscous term in the predictor: Euler (Eq. 20) or Adams-Bashforth 2")
    viscous_eta2: float = Field(1e-4, gt=0.0, le=0.1, description="Morris viscous regulariser eta^2 / h^2")


#: the largest fluid density ratio at which ``projection: auto`` uses the increment
INCREMENTAL_DENSITY_RATIO = 10.0


def incremental_is_stable(sim) -> tuple[bool, str]:
    """Whether the incremental projection is inside its measured stable range for this scene, and
    why not.  Measured (docs/stability.md, "The incremental projection"): with surface tension, a
    density jump and walls together the pressure map has a growing mode next to the walls (the
    five-pillar drainage diverges at step 116); with walls it was measured stable only at equal
    densities, so ``auto`` keeps the standard projection next to any wall; without walls it runs up
    to the density ratio ``INCREMENTAL_DENSITY_RATIO`` (at 1000 the spurious currents triple)."""
    from porescale.particles import Phase

    p = sim.particles
    fluid = p.real_fluid_mask
    if not fluid.any():
        return True, ""
    rho = p.density[fluid]
    ratio = float(rho.max() / rho.min())
    walls = bool(np.any(p.phase[:p.count] == Phase.SOLID))
    capillary = bool(sim.setup.sigma) and bool(sim.selected("surface_tension"))
    if walls and capillary and ratio > 1.0 + 1e-9:
        return False, (f"surface tension with a density jump (ratio {ratio:.3g}) next to walls, where the "
                       "incremental projection grows a wall mode")
    if walls:
        return False, "walls (the increment is measured stable only on periodic scenes and at equal densities)"
    if ratio > INCREMENTAL_DENSITY_RATIO:
        return False, (f"density ratio {ratio:.3g} above {INCREMENTAL_DENSITY_RATIO:g} (water in air: Ca 3e-3 "
                       "with the increment, against 1e-3 without)")
    return True, ""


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
        return self.params.increment_weight if self._projection == "incremental" else None

    _projection = "standard"

    def setup(self, sim) -> None:
        P = self.params
        if P.operator == "exact" and P.projection != "standard":
            from porescale.errors import ConfigError

            raise ConfigError([f"models.params.{self.name}.operator: exact solves for p^(n+1) only; "
                               f"projection must be standard, got {P.projection!r}"])
        self._projection = P.projection
        if P.projection != "standard":
            stable, why = incremental_is_stable(sim)
            if P.projection == "auto":
                self._projection = "incremental" if stable else "standard"
                note = f"{self.name}: projection auto -> {self._projection}" + (f" ({why})" if why else "")
            elif not stable:
                note = (f"{self.name}: projection incremental outside its measured stable range: {why} "
                        "(docs/stability.md); projection auto would use standard")
                log.warning(note)
            else:
                note = ""
            if note:
                sim.setup.notes.append(note)
        self.predictor = Predictor(P.corrected, P.viscous_eta2, P.viscous_time)
        self.projection = PressureProjection.for_simulation(
            sim, corrected=P.corrected, pressure_force=P.pressure_force, wall_density=P.wall_density,
            max_failures=P.max_ppe_failures, operator=P.operator)
        self.shifting = next(iter(sim.selected("shifting")), None)

    def divergence_free_stage(self) -> str:
        """The plan's name of the divergence-free solve: Kunz's Eq. 17-19, or the exact projection."""
        if self.params.operator == "exact":
            return "ppe_divergence_free (exact: adjoint Eq. 19 / Eq. 6, wall no-flux rows)"
        return "ppe_divergence_free (Eq. 17-19)"

    def max_dt(self, sim) -> dict[str, float]:
        return self.predictor.max_dt(sim)

    def diagnostics(self, sim) -> dict[str, float]:
        return self.projection.diagnostics("ppe")
