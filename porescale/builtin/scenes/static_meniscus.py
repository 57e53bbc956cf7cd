"""The ``static_meniscus`` scene: the entry pressure of a throat (Kunz Eq. 27-30, Sect. 4.2)."""

from __future__ import annotations

import math

import numpy as np

from pydantic import Field

from porescale.builtin.scenes.capillary_rise import CapillaryRise, CapillaryRiseParams
from porescale.hooks import hookimpl
from porescale.interfaces import OpenBoundary


# ---------------------------------------------------------------------------------------------
# static_meniscus: the entry pressure of a throat (Kunz Eq. 27-30)
# ---------------------------------------------------------------------------------------------
class StaticMeniscusParams(CapillaryRiseParams):
    height: float = Field(640e-6, gt=0.0, description="length of the throat between the open planes [m]")
    gap: float = Field(160e-6, gt=0.0, description="throat width b [m]")
    h_w0: float = Field(320e-6, gt=0.0, description="initial mean level of the wetting phase [m]")
    g: float = Field(0.0, ge=0.0, description="gravity [m/s^2] (0: the micro-model is horizontal)")
    p_bottom: float | None = Field(-600.0, description="initial pressure of the wetting-side plane [Pa] (a "
                                                       "controller may then find the holding one)")
    particles_across: int = Field(16, ge=6, description="particles across the throat when resolution.dx is not given")
    average_after: float | None = Field(None, ge=0.0, description="time after which p_c is averaged [s]; "
                                                                  "default 0.6 t_end")


class StaticMeniscus(CapillaryRise):
    """A meniscus held at rest in a throat of width b between the wetting (bottom) and the
    non-wetting (top) reservoir: its p_c = p_n - p_w against Kunz Eq. 29-30,
    p_c = sigma cos(theta0) 2/b (in-plane) + the vertical term of the dimension reduction (Eq. 30:
    2 sigma cos(theta0)/a, when ``vertical_curvature`` is selected).

    The bottom-plane pressure is found by a controller that holds the flow through it at zero
    (``inlet_velocity_pi`` with ``boundary: bottom, reference: top, setpoint: 0``): the held
    pressure difference is the capillary pressure the discrete interface and contact line carry.
    This is the entry pressure that decides which throat a drainage invades (Kunz Sect. 4.2)."""

    name = "static_meniscus"
    Params = StaticMeniscusParams
    diagnostic_names = CapillaryRise.diagnostic_names + ("p_c_planes", "p_c_mean", "p_c_reference")

    def __init__(self, params=None):
        super().__init__(params)
        self._pc_sum = 0.0  # integral of p_c dt over t > average_after [Pa s]
        self._pc_time = 0.0  # the time it covers [s]
        self._vmax_sum = 0.0  # integral of the largest fluid speed dt over the same window [m]

    def p_bottom(self) -> float:
        return float(self.params.p_bottom) if self.params.p_bottom is not None else 0.0

    def open_boundaries(self, sim):
        """Both planes are reservoirs: either may take in fluid (the wetting phase below, the
        non-wetting above), so the meniscus can be pushed either way (imbibition or drainage)."""
        return [OpenBoundary(b.name, b.point, b.normal, b.extent, b.pressure, inflow=True)
                for b in super().open_boundaries(sim)]

    def p_c_reference(self, sim) -> float:
        """sigma cos(theta0) 2/b + the dimension-reduction terms' pressure jumps (Eq. 29-30)."""
        P = self.params
        pc = P.sigma * math.cos(math.radians(P.theta0)) * 2.0 / P.gap
        for d in sim.selected("dimension_reduction"):
            pc += float(d.pressure_jump(P.sigma))
        return pc

    def _plane_pressures(self, sim) -> tuple[float, float]:
        handler = sim.open_boundary_handler
        if handler is not None:
            return float(handler.plane("top").pressure), float(handler.plane("bottom").pressure)
        return self.params.p_top, self.p_bottom()

    def diagnostics(self, sim) -> dict[str, float]:
        d = super().diagnostics(sim)
        p_top, p_bot = self._plane_pressures(sim)
        pc = p_top - p_bot  # non-wetting side (top) minus wetting side (bottom)
        t0 = self.params.average_after if self.params.average_after is not None else 0.6 * sim.t_end
        if sim.time > t0 and sim.dt > 0.0:
            self._pc_sum += pc * sim.dt
            self._pc_time += sim.dt
            p = sim.particles
            v = p.velocity[p.real_fluid_mask]
            self._vmax_sum += float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v)))) * sim.dt if len(v) else 0.0
        d.update({"p_c_planes": pc, "p_c_mean": self._pc_sum / self._pc_time if self._pc_time > 0 else pc,
                  "p_c_reference": self.p_c_reference(sim)})
        return d

    def reference_errors(self, sim) -> dict[str, float]:
        """p_c averaged over t > average_after against Eq. 29-30, the in-plane contact angle it
        implies, arccos((p_c - vertical term) b / (2 sigma)), and the spurious speed of the meniscus
        at rest as a capillary number, Ca = max(mu_w, mu_n) <max |v|> / sigma (the largest fluid
        speed, time-averaged over the same window; the exact state is at rest)."""
        P = self.params
        ref = self.p_c_reference(sim)
        in_plane_ref = P.sigma * math.cos(math.radians(P.theta0)) * 2.0 / P.gap
        out = {"p_c_reference": ref, "contact_angle_fit_deg": self._measure(sim)["contact_angle_fit_deg"]}
        n = self._pc_time
        if n > 0:
            mean = self._pc_sum / n
            cos_app = (mean - (ref - in_plane_ref)) * P.gap / (2.0 * P.sigma)
            out.update({"p_c_mean": mean, "p_c_rel_error": abs(mean - ref) / abs(ref), "p_c_averaged_over_s": n,
                        "apparent_angle_deg": math.degrees(math.acos(max(-1.0, min(1.0, cos_app)))),
                        "capillary_number": max(P.mu_w, P.mu_n) * (self._vmax_sum / n) / P.sigma})
        # the relaxed states of a quasistatic protocol (controller quasistatic_drainage): in a
        # straight throat each must carry the same p_c, whatever S_w (|p_c|: the controlled plane
        # may be either side)
        for c in sim.selected("controller"):
            states = c.summary(sim).get("relaxed_states")
            if states:
                errs = [abs(abs(r["p_c"]) - ref) / abs(ref) for r in states]
                out.update({"relaxed_states": float(len(states)), "p_c_relaxed_rel_error_max": max(errs),
                            "p_c_relaxed_spread": (max(abs(r["p_c"]) for r in states)
                                                   - min(abs(r["p_c"]) for r in states)) / abs(ref)})
        return out


@hookimpl
def porescale_scenes():
    return [StaticMeniscus]
