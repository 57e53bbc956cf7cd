"""The ``wall_drop`` scene (Kunz Sect. 3.1.2 Eq. 12).

``wall_drop``
    a drop (phase ``drop_phase``, default the wetting phase w) on the bottom wall of a closed box
    (wall particles on all four sides, ``morris_wall``), no gravity.  It starts as a circular cap
    of angle ``theta_init`` (default theta0) with the area of a half disk of radius ``radius``;
    area is conserved, so at equilibrium it is the circular cap with Young's angle theta0 (through
    w).  The equilibrium angle is measured geometrically: a circle is fitted (orthogonal least
    squares, started from the algebraic fit of Kasa 1976) to the points where the colour changes
    (1/2 crossings of the Shepard-smoothed colour between axis neighbours) more than
    ``fit_exclusion`` h above the wall, and cos(theta_drop) = -y_c / r for a circle centred at
    height y_c above the wall surface.  ``max_speed`` is over all fluid particles; it is dominated
    by a spurious flow in the corners of the box (single phase, far from the drop).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.builtin.scenes.basic import box_wall_distance
from porescale.builtin.scenes.wetting_common import _materials, cap_radius, fit_circle, interface_points
from porescale.hooks import hookimpl
from porescale.interfaces import SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase


class WallDropParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    radius: float = Field(0.25, gt=0.0, description="the drop has the area of a half disk of this radius [m]")
    theta0: float = Field(90.0, gt=0.0, lt=180.0, description="static (Young) contact angle through w [deg]")
    theta_init: float | None = Field(None, gt=0.0, lt=180.0,
                                     description="contact angle of the initial cap through the drop [deg] "
                                                 "(default: the equilibrium one)")
    drop_phase: Literal["w", "n"] = Field("w", description="phase of the drop")
    sigma: float = Field(1.0, gt=0.0, description="surface tension sigma_wn [N/m] (2D: per unit depth)")
    rho_w: float = Field(1.0, gt=0.0, description="density of the wetting phase [kg/m^3]")
    rho_n: float = Field(1.0, gt=0.0, description="density of the non-wetting phase [kg/m^3]")
    mu_w: float = Field(0.2, gt=0.0, description="dynamic viscosity of the wetting phase [Pa s]")
    mu_n: float = Field(0.2, gt=0.0, description="dynamic viscosity of the non-wetting phase [Pa s]")
    box: tuple[float, float] | None = Field(None, description="box (width, height) [m]; default: fits both caps "
                                                              "with a margin of R/2 + 3 h")
    particles_across: int = Field(20, ge=8, description="particles across 2 R when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="layers of wall particles")
    fit_exclusion: float = Field(1.0, ge=0.0, description="interface points closer than this many h to the wall "
                                                          "are left out of the circle fit")


class WallDrop(SceneBase):
    """A drop on a flat wall relaxes to the circular cap of Young's angle theta0 (circle fit)."""

    name = "wall_drop"
    Params = WallDropParams
    capabilities = SceneBase.capabilities.replace(scene_provides=("wall_distance",))
    diagnostic_names = ("contact_angle_fit_deg", "contact_angle_error_deg", "max_speed", "drop_height")

    def __init__(self, params=None):
        super().__init__(params)
        self._W: float | None = None  # the box as built (build)
        self._H: float | None = None
        self._history: list[tuple[float, float]] = []  # (t, fitted angle) of every diagnostics call

    def default_dx(self) -> float:
        return 2.0 * self.params.radius / self.params.particles_across

    def drop_angle(self, theta_w_deg: float) -> float:
        """Angle through the drop [rad] for an angle through w."""
        t = math.radians(theta_w_deg)
        return t if self.params.drop_phase == "w" else math.pi - t

    def box_size(self) -> tuple[float, float]:
        """(W, H) [m] of the fluid box as built (whole spacings)."""
        return self._W, self._H

    def area(self) -> float:
        return 0.5 * math.pi * self.params.radius ** 2

    def _box(self, h: float) -> tuple[float, float]:
        P = self.params
        if P.box is not None:
            return P.box
        half, top = 0.0, 0.0
        for th in {P.theta0, P.theta_init or P.theta0}:
            a = self.drop_angle(th)
            r = cap_radius(self.area(), a)
            half = max(half, r * math.sin(a) if a <= 0.5 * math.pi else r)
            top = max(top, r * (1.0 - math.cos(a)))
        m = 0.5 * P.radius + 3.0 * h
        return 2.0 * (half + m), top + m

    def build(self, sim) -> SceneSetup:
        from porescale.builtin.scenes.basic import box_with_walls

        P = self.params
        W, H = self._box(sim.h)
        # round the box to whole spacings so the lattice fills it
        W = max(round(W / sim.dx), 4) * sim.dx
        H = max(round(H / sim.dx), 4) * sim.dx
        self._W, self._H = W, H
        fluid, wall = box_with_walls(W, H, sim.dx, P.wall_layers)
        a = self.drop_angle(P.theta_init if P.theta_init is not None else P.theta0)
        r = cap_radius(self.area(), a)
        cy = -r * math.cos(a)
        inside = np.hypot(fluid[:, 0] - 0.5 * W, fluid[:, 1] - cy) < r
        drop = Phase.WETTING if P.drop_phase == "w" else Phase.NONWETTING
        other = Phase.NONWETTING if drop == Phase.WETTING else Phase.WETTING
        phase = np.where(inside, int(drop), int(other)).astype(np.int8)
        rho, mu = _materials(P)
        ps = ParticleSet.from_arrays(fluid, phase, sim.dx ** 2, rho, mu)
        ps.add(wall, Phase.SOLID, sim.dx ** 2, rho, mu)
        t = (P.wall_layers + 1) * sim.dx
        self._history: list[tuple[float, float]] = []
        notes = [f"drop of the {'wetting' if drop == Phase.WETTING else 'non-wetting'} phase, "
                 f"{int(inside.sum())} particles, initial cap {math.degrees(a):.1f} deg through the drop; "
                 f"box {W:.4g} x {H:.4g} m; equilibrium cap radius "
                 f"{cap_radius(self.area(), self.drop_angle(P.theta0)):.4g} m"]
        return SceneSetup(ps, (-t, -t), (W + t, H + t), sigma=P.sigma, contact_angle=P.theta0, notes=notes)

    def wall_distance(self, position: np.ndarray):
        return box_wall_distance(position, self._W, self._H)

    def measure_angle(self, sim) -> dict[str, float]:
        """Circle fit of the interface points away from the wall -> contact angle through w [deg]."""
        pts = interface_points(sim)
        pts = pts[pts[:, 1] > self.params.fit_exclusion * sim.h]
        if pts.shape[0] < 5:
            return {"contact_angle_fit_deg": float("nan"), "fit_points": float(pts.shape[0])}
        xc, yc, r = fit_circle(pts)
        c_drop = max(-1.0, min(1.0, -yc / r))
        theta_drop = math.degrees(math.acos(c_drop))
        theta_w = theta_drop if self.params.drop_phase == "w" else 180.0 - theta_drop
        resid = float(np.sqrt(np.mean((np.hypot(pts[:, 0] - xc, pts[:, 1] - yc) - r) ** 2)))
        return {"contact_angle_fit_deg": theta_w, "fit_radius": r, "fit_residual_over_dx": resid / sim.dx,
                "fit_points": float(pts.shape[0])}

    def diagnostics(self, sim) -> dict[str, float]:
        d = self.measure_angle(sim)
        p = sim.particles
        f = p.real_fluid_mask
        drop = f & (p.phase == (Phase.WETTING if self.params.drop_phase == "w" else Phase.NONWETTING))
        d["drop_height"] = float(np.max(p.position[drop, 1]) + 0.5 * sim.dx) if drop.any() else 0.0
        d["max_speed"] = float(np.max(np.linalg.norm(p.velocity[f], axis=1)))
        th = d["contact_angle_fit_deg"]
        if not np.isfinite(th):  # keep the diagnostics finite (the engine stops on non-finite values)
            d["contact_angle_fit_deg"] = th = -1.0
        d["contact_angle_error_deg"] = th - self.params.theta0
        self._history.append((sim.time, th))
        return d

    def reference_errors(self, sim) -> dict[str, float]:
        d = self.measure_angle(sim)
        t = np.array([h[0] for h in self._history])
        th = np.array([h[1] for h in self._history])
        late = (t >= 0.7 * sim.time) & (th > 0)
        mean_late = float(np.mean(th[late])) if late.any() else d["contact_angle_fit_deg"]
        return {"contact_angle_error_deg": abs(d["contact_angle_fit_deg"] - self.params.theta0),
                "contact_angle_error_mean_late_deg": abs(mean_late - self.params.theta0),
                "contact_angle_fit_deg": d["contact_angle_fit_deg"]}


@hookimpl
def porescale_scenes():
    return [WallDrop]
