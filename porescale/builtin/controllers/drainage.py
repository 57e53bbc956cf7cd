"""Built-in controllers: the inlet-velocity PI control and the quasistatic drainage protocol of
Kunz et al. (2015), Sect. 4.2.3, and the breakthrough stop of the dynamic drainage (Sect. 4.2.2).

``inlet_velocity_pi`` -- a PI controller of the Dirichlet pressure p_w of one open plane (Eq. 22)
that holds the mean inflow velocity through that plane at a set point:

    e = v_set - v_in,    p_in = p_ref + k_p e + k_i integral(e dt),

where v_in is the mean inflow (along -n, into the domain) of the real fluid particles within
``window`` of the plane (a band of the inflow channel) and p_ref is the pressure of the plane named
``reference`` (the outlet) or 0.  ``measure`` says what is averaged: ``velocity``, the particles'
velocity, or ``displacement``, their displacement over the last step divided by dt (the particles
in the band at both ends of the step).  The two differ by the position corrections of the scheme
(the density-invariant correction, shifting): where those carry a share of the transport the
velocity no longer measures the flux of fluid through the plane, and the displacement does
(docs/validation/32-single-phase-flux.md: at 30 across in the micro-model the particles cross the
inflow channel twice as fast as their velocity).  The output is clamped to [p_ref + p_min, p_ref + p_max]
and the integral stops growing while the output sits on a clamp (anti-windup).  Kunz: set point
v_dyn = 1e-2 m/s, outlet at 1.0 kPa.

Gains.  The plant is a column of fluid driven through a resistance: for an incompressible column
the velocity answers a pressure change after the viscous / Hele-Shaw relaxation time
tau = 1 / (12 mu / (rho a^2) + nu pi^2 / D^2) (0.3 ms for FC-43 in a 100 um gap), with the steady
gain 1 / R, R = dp / v of the flow path (Hele-Shaw alone over 3.5 mm of FC-43: ~2e4 Pa s/m).  The
defaults k_p = 2e4 Pa s/m, k_i = k_p / 2 ms give a loop gain of about one and an integral time a
few relaxation times long.  They are parameters: a scene with another resistance needs others.

``quasistatic_drainage`` -- the protocol of Sect. 4.2.3 on top of the PI control: the set point
is v_dyn until the wetting saturation S_w of the porous region has dropped by ``delta_s`` from the
last relaxed state, then 0 for ``t_relax`` (relaxation); at the end of each relaxation the
capillary pressure p_c = p_in - p_out (averaged over the last ``average_fraction`` of the
relaxation) and S_w are recorded; after ``stages`` relaxations the run stops.  The relaxed states
(the simulated p_c - S_w points) are in ``summary.json`` under ``controllers``; where the scene
provides ``throats`` (a pillar micro-model), each state also holds the non-wetting fraction of
every throat, and the summary the throats' widths and Eq. 29-30 entry pressures, so that p_c can
be set against the entry pressures of the throats invaded at each stage.

``breakthrough_stop`` -- ends a run when the non-wetting phase reaches the outflow plane (within
``distance`` of it): Kunz stop the dynamic drainage at breakthrough (Fig. 9).  With ``stall_time``
set it also ends a run whose front has stopped: when S_w of the porous region has fallen by less
than ``stall_saturation`` over the last ``stall_time`` seconds (Kunz stopped 1.678 kPa at a
barrier).  The summary says which of the two ended the run.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import ControllerBase, require_open_boundary_handler
from porescale.particles import Phase


def _frame(plane):
    n = np.asarray(plane.normal, dtype=float)
    n = n / np.linalg.norm(n)
    return np.asarray(plane.point, dtype=float), n


def wetting_saturation(sim) -> float:
    """S_w = V_w / (V_w + V_n) over the real fluid particles of the scene's porous region
    (``scene.porous_region() -> (x_lo, x_hi)``, where the scene provides one), or over all real
    fluid particles."""
    p = sim.particles
    f = p.real_fluid_mask
    if sim.scene.provides("porous_region"):
        lo, hi = sim.scene.porous_region()
        x = p.position[:, 0]
        f = f & (x >= lo) & (x <= hi)
    v = p.volume[f]
    tot = float(np.sum(v))
    return float(np.sum(v[p.phase[f] == Phase.WETTING]) / tot) if tot > 0 else 0.0


class InletVelocityPIParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    boundary: str = Field("inlet", description="open plane whose pressure is controlled")
    reference: str | None = Field("outlet", description="open plane whose pressure is the reference p_ref "
                                                        "(None: p_ref = 0)")
    setpoint: float = Field(1e-2, description="mean inflow velocity to hold [m/s]")
    kp: float = Field(2.0e4, ge=0.0, description="proportional gain [Pa s/m]")
    ki: float = Field(1.0e7, ge=0.0, description="integral gain [Pa/m]")
    window: float = Field(10.0, gt=0.0, description="depth of the band next to the plane where the inflow "
                                                    "velocity is averaged [units of dx]")
    p_min: float = Field(-1.0e4, description="lower clamp of p_in - p_ref [Pa]")
    p_max: float = Field(1.0e4, description="upper clamp of p_in - p_ref [Pa]")
    measure: Literal["velocity", "displacement"] = Field(
        "velocity", description="inflow measure: the band's mean velocity, or its particles' displacement / dt")


class InletVelocityPI(ControllerBase):
    """PI control of an open plane's pressure to hold the mean inflow velocity (Kunz Sect. 4.2.3)."""

    name = "inlet_velocity_pi"
    Params = InletVelocityPIParams

    def setup(self, sim) -> None:
        from porescale.errors import ConfigError

        P = self.params
        if P.p_min >= P.p_max:
            raise ConfigError([f"models.params.{self.name}.p_min: must be below p_max ({P.p_min} >= {P.p_max})"])
        self.handler = require_open_boundary_handler(sim, f"models.controllers: {self.name}")
        self.plane = self.handler.plane(P.boundary)
        self.ref_plane = self.handler.plane(P.reference) if P.reference is not None else None
        self.integral = (self.plane.pressure - self.p_ref()) / P.ki if P.ki > 0 else 0.0
        self.v_in = 0.0
        self.error = 0.0
        self.current_setpoint = P.setpoint
        self._band_before = None  # (sorted ident, position along -n) of the band at the last update

    def p_ref(self) -> float:
        return float(self.ref_plane.pressure) if self.ref_plane is not None else 0.0

    def inflow_velocity(self, sim) -> float:
        """The mean inflow of the real fluid particles within ``window`` dx of the plane [m/s]:
        v . (-n) (``measure: velocity``), or (r^{n+1} - r^n) . (-n) / dt over the particles in the
        band now and at the last call (``displacement``; 0 at the first call)."""
        p = sim.particles
        x0, n = _frame(self.plane)
        f = np.flatnonzero(p.real_fluid_mask)
        depth = -((p.position[f] - x0) @ n)
        inside = (depth >= 0.0) & (depth < self.params.window * sim.dx)
        band = f[inside]
        if self.params.measure == "velocity":
            return float(-(p.velocity[band] @ n).mean()) if band.size else 0.0
        ident, along = p.ident[band], depth[inside]
        order = np.argsort(ident)
        ident, along = ident[order], along[order]
        before, self._band_before = self._band_before, (ident, along)
        if before is None or ident.size == 0 or before[0].size == 0 or not sim.dt > 0.0:
            return 0.0
        k = np.minimum(np.searchsorted(before[0], ident), before[0].size - 1)
        both = before[0][k] == ident
        return float(np.mean(along[both] - before[1][k[both]]) / sim.dt) if both.any() else 0.0

    def update(self, sim, setpoint: float) -> None:
        P = self.params
        self.current_setpoint = setpoint
        self.v_in = self.inflow_velocity(sim)
        e = setpoint - self.v_in
        self.error = e
        trial = self.integral + e * sim.dt
        out = P.kp * e + P.ki * trial
        clamped = min(max(out, P.p_min), P.p_max)
        # anti-windup: integrate only while the output is not pushed further into a clamp
        if clamped == out or (out > P.p_max and e < 0.0) or (out < P.p_min and e > 0.0):
            self.integral = trial
        self.handler.set_pressure(P.boundary, self.p_ref() + clamped)

    def after_step(self, sim) -> None:
        self.update(sim, self.params.setpoint)

    def diagnostics(self, sim) -> dict[str, float]:
        return {"pi_inflow_velocity": self.v_in, "pi_setpoint": self.current_setpoint,
                "pi_p_in": float(self.plane.pressure), "pi_dp": float(self.plane.pressure) - self.p_ref()}


class QuasistaticDrainageParams(InletVelocityPIParams):
    delta_s: float = Field(0.05, gt=0.0, lt=1.0, description="drop of S_w between relaxations")
    t_relax: float = Field(1e-2, gt=0.0, description="relaxation time at set point 0 [s]")
    stages: int = Field(8, ge=1, description="relaxations before the run stops")
    average_fraction: float = Field(0.2, gt=0.0, le=1.0,
                                    description="the last fraction of each relaxation over which p_c is averaged")


class QuasistaticDrainage(InletVelocityPI):
    """Quasistatic drainage: displace at v_dyn until S_w drops by delta_s, relax at v = 0, record
    p_c = p_in - p_out and S_w, repeat (Kunz Sect. 4.2.3)."""

    name = "quasistatic_drainage"
    Params = QuasistaticDrainageParams

    def setup(self, sim) -> None:
        super().setup(sim)
        self.mode = "displace"
        self.s_start = wetting_saturation(sim)
        self.s_w = self.s_start
        self.relax_start = 0.0
        self.samples: list[tuple[float, float]] = []
        self.relaxed: list[dict] = []
        self.throat_table: dict | None = None

    def after_step(self, sim) -> None:
        P = self.params
        self.s_w = wetting_saturation(sim)
        if self.mode == "displace" and self.s_w <= self.s_start - P.delta_s:
            self.mode, self.relax_start, self.samples = "relax", sim.time, []
        if self.mode == "relax":
            elapsed = sim.time - self.relax_start
            if elapsed >= (1.0 - P.average_fraction) * P.t_relax:
                self.samples.append((sim.dt, float(self.plane.pressure) - self.p_ref()))
            if elapsed >= P.t_relax:
                w = np.array([s[0] for s in self.samples])
                pc = float(np.sum(w * np.array([s[1] for s in self.samples])) / np.sum(w)) if self.samples else \
                    float(self.plane.pressure) - self.p_ref()
                state = {"stage": len(self.relaxed) + 1, "time": sim.time, "S_w": self.s_w,
                         "p_c": pc, "inflow_velocity": self.v_in}
                throats = sim.scene.throats(sim) if sim.scene.provides("throats") else None
                if throats is not None:  # which throats hold the phases at this relaxed state
                    self.throat_table = {"width_m": throats["width"].tolist(),
                                         "entry_pressure_Pa": throats["entry_pressure"].tolist()}
                    state["throat_nonwetting_fraction"] = [None if np.isnan(f) else round(float(f), 4)
                                                           for f in throats["nonwetting_fraction"]]
                self.relaxed.append(state)
                self.mode, self.s_start = "displace", self.s_w
                if len(self.relaxed) >= P.stages:
                    sim.request_stop(f"quasistatic drainage: {P.stages} relaxed states recorded")
        self.update(sim, P.setpoint if self.mode == "displace" else 0.0)

    def diagnostics(self, sim) -> dict[str, float]:
        out = super().diagnostics(sim)
        out.update({"qs_relaxing": float(self.mode == "relax"), "qs_stage": float(len(self.relaxed)),
                    "qs_S_w": float(self.s_w)})
        return out

    def summary(self, sim) -> dict:
        out = {"relaxed_states": list(self.relaxed)}
        if getattr(self, "throat_table", None) is not None:
            out["throats"] = self.throat_table
        return out


class BreakthroughStopParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    boundary: str = Field("outlet", description="outflow plane the non-wetting phase must reach")
    distance: float = Field(3.0, ge=0.0, description="stop when a non-wetting particle is this close to the "
                                                     "plane [units of dx]")
    stall_time: float | None = Field(None, gt=0.0, description="also stop when S_w fell by less than "
                                                              "stall_saturation over this long [s]")
    stall_saturation: float = Field(2.0e-3, gt=0.0, lt=1.0, description="S_w drop below which a front counts "
                                                                        "as stopped over stall_time [-]")


class BreakthroughStop(ControllerBase):
    """Stop the run when the non-wetting phase reaches the outflow plane (Kunz Fig. 9: breakthrough)."""

    name = "breakthrough_stop"
    Params = BreakthroughStopParams

    def setup(self, sim) -> None:
        handler = require_open_boundary_handler(sim, f"models.controllers: {self.name}")
        self.plane = handler.plane(self.params.boundary)
        self.gap = np.inf
        self.reached = False
        self.stopped_front = False
        self.history: list[tuple[float, float]] = []   # (t, S_w), oldest first, spanning stall_time

    def after_step(self, sim) -> None:
        p = sim.particles
        x0, n = _frame(self.plane)
        nw = p.real_fluid_mask & (p.phase == Phase.NONWETTING)
        self.gap = float(np.min(-((p.position[nw] - x0) @ n))) if nw.any() else np.inf
        if self.gap <= self.params.distance * sim.dx:
            self.reached = True
            sim.request_stop(f"breakthrough: the non-wetting phase reached {self.params.boundary!r} "
                             f"at t = {sim.time:.6g} s")
        elif self.params.stall_time is not None:
            self._check_stall(sim)

    def _check_stall(self, sim) -> None:
        """The front counts as stopped once a full ``stall_time`` of history lies behind and S_w has
        fallen by less than ``stall_saturation`` from its value ``stall_time`` ago."""
        t, s_w = sim.time, wetting_saturation(sim)
        self.history.append((t, s_w))
        horizon = t - self.params.stall_time
        while len(self.history) > 1 and self.history[1][0] <= horizon:
            self.history.pop(0)
        t_old, s_old = self.history[0]
        if t_old <= horizon and s_old - s_w < self.params.stall_saturation:
            self.stopped_front = True
            sim.request_stop(f"stopped front: S_w fell by {s_old - s_w:.3g} (< {self.params.stall_saturation:g}) "
                             f"from t = {t_old:.6g} s to t = {t:.6g} s, S_w = {s_w:.4f}")

    def diagnostics(self, sim) -> dict[str, float]:
        return {"nonwetting_gap_to_outlet": self.gap if np.isfinite(self.gap) else -1.0}

    def summary(self, sim) -> dict:
        return {"breakthrough": self.reached, "stopped_front": self.stopped_front, "time": sim.time}


@hookimpl
def porescale_controllers():
    return [InletVelocityPI, QuasistaticDrainage, BreakthroughStop]
