"""``df``: the ISPH divergence-free projection (Cummins & Rudman 1999; Kunz Eq. 17 left, 19-21).

Each step: v* from Eq. 20 at r^n; the divergence-free projection (PPE with the Eq. 19 source,
Eq. 21 corrector) gives p^{n+1} and v^{n+1}; shifting, if selected, on the pairs of r^n; then
r^{n+1} = r^n + dt (v^n + v^{n+1}) / 2 (``position_update: trapezoidal``) or r^n + dt v^{n+1},
and the pairs of r^{n+1}.  One PPE solve and one pair update per step.
"""

from __future__ import annotations

from porescale.builtin.schemes.isph import ISPHScheme
from porescale.hooks import hookimpl


class DivergenceFree(ISPHScheme):
    """ISPH divergence-free projection (Cummins & Rudman 1999; Kunz Eq. 17 left, 19-21)."""

    name = "df"

    def stages(self) -> list[str]:
        return ["viscous_force (Morris, Eq. 5)", "predictor (Eq. 20)", self.divergence_free_stage(),
                "corrector (Eq. 21)", "position_update"]

    def advance(self, sim, dt: float) -> None:
        p = sim.particles
        fluid = p.real_fluid_mask
        v_old = p.velocity[fluid].copy()
        v_star = self.predictor.velocity(sim, dt)
        self.projection.project(sim, v_star, dt, increment_weight=self.increment_weight)
        if self.shifting is not None:
            # shift while the pair cache of the start-of-step positions is current, so that one
            # pair update per step serves everything (measured: 801 -> 401 updates on Taylor-Green)
            self.shifting.shift(sim, dt)
        fluid = p.real_fluid_mask
        if self.params.position_update == "trapezoidal":
            sim.move_fluid(0.5 * dt * (v_old + p.velocity[fluid]))
        else:
            sim.move_fluid(dt * p.velocity[fluid])


@hookimpl
def porescale_schemes():
    return [DivergenceFree]
