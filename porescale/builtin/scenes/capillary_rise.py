"""The ``capillary_rise`` scene (Kunz Sect. 4.1.2).

``capillary_rise``
    Kunz Sect. 4.1.2 (Fig. 6-7): two vertical plates d = 1.55 mm apart, H = 9.3 mm, water
    (non-wetting, above) and Fluorinert FC-43 (wetting, 1800 kg/m^3, 4.7e-3 Pa s, below), theta0 =
    45 deg, sigma = 0.055 N/m, gravity, Dirichlet pressures p_bottom = 91.2 Pa (w) and p_top = 0
    (n) through mirrored ghosts; both planes pass the flow either way (the level oscillates about
    h_eq after its overshoot).  Diagnostics: the mean wetting level h_w = A_w / d,
    the apparent dynamic angle of the meniscus (circle centred on the mid-plane, fitted to the
    colour-change points more than one spacing from the walls; cos theta = (d/2)/r with the sign of
    its concavity), the CLF's local angle, and the contact-line height (highest w
    particle in the first layer next to each wall).  Reference: the reduced model of
    ``porescale.references.capillary_rise`` (docs/models.md), static height
    h_eq = 2 sigma cos(theta0) / (Delta rho g d).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.builtin.scenes.wetting_common import _materials, interface_points, meniscus_angle
from porescale.geometry import square_lattice
from porescale.hooks import hookimpl
from porescale.interfaces import OpenBoundary, SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase

# particles across the gap from which the level at rest is within 2 % of h_eq (measured at 20 and 24
# across with the wall_colour estimate; docs/validation/21-contact-line.md)
RESTING_LEVEL_ACROSS = 20


class CapillaryRiseParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    height: float = Field(9.3e-3, gt=0.0, description="height H of the plates (domain between the open planes) [m]")
    gap: float = Field(1.55e-3, gt=0.0, description="distance d between the plates [m]")
    h_w0: float = Field(3.1e-3, gt=0.0, description="initial mean level of the wetting phase [m]")
    sigma: float = Field(0.055, gt=0.0, description="surface tension sigma_wn [N/m]")
    theta0: float = Field(45.0, gt=0.0, lt=180.0, description="static contact angle through w [deg]")
    rho_w: float = Field(1800.0, gt=0.0, description="density of the wetting phase (Fluorinert FC-43) [kg/m^3]")
    rho_n: float = Field(1000.0, gt=0.0, description="density of the non-wetting phase (water) [kg/m^3]")
    mu_w: float = Field(4.7e-3, gt=0.0, description="viscosity of the wetting phase [Pa s]")
    mu_n: float = Field(1.0e-3, gt=0.0, description="viscosity of the non-wetting phase [Pa s]")
    g: float = Field(9.81, ge=0.0, description="gravity [m/s^2], acting in -y")
    p_top: float = Field(0.0, description="pressure at the top plane [Pa]")
    p_bottom: float | None = Field(None, description="pressure at the bottom plane [Pa]; default rho_n g H")
    initial_meniscus: Literal["flat", "static"] = Field(
        "static", description="initial interface: flat, or the static arc of radius d / (2 cos theta0)")
    particles_across: int = Field(15, ge=6, description="particles across the gap when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="layers of wall particles")
    xi_reference: float = Field(0.041, gt=0.0, description="contact-line friction of the reduced model the run is "
                                                           "compared with [Pa s]")


class CapillaryRise(SceneBase):
    """Capillary rise of the wetting phase between two plates (Kunz Sect. 4.1.2, Fig. 6-7)."""

    name = "capillary_rise"
    Params = CapillaryRiseParams
    capabilities = SceneBase.capabilities.replace(scene_provides=("wall_distance", "open_boundaries"))
    diagnostic_names = ("h_w", "contact_angle_fit_deg", "contact_line_height", "h_eq")

    def __init__(self, params=None):
        super().__init__(params)
        self._h0: float | None = None  # h_w at the first diagnostics (the reduced model's start)

    def default_dx(self) -> float:
        return self.params.gap / self.params.particles_across

    def p_bottom(self) -> float:
        P = self.params
        return P.p_bottom if P.p_bottom is not None else P.rho_n * P.g * P.height

    def h_eq(self) -> float:
        P = self.params
        drho = P.rho_w - P.rho_n
        return 2.0 * P.sigma * math.cos(math.radians(P.theta0)) / (drho * P.g * P.gap) if drho * P.g > 0 else math.inf

    def build(self, sim) -> SceneSetup:
        P = self.params
        dx = sim.dx
        d, H = P.gap, P.height
        fluid = square_lattice((0.0, 0.0), (d, H), dx)
        y_if = np.full(len(fluid), P.h_w0)
        if P.initial_meniscus == "static":
            c = math.cos(math.radians(P.theta0))
            if abs(c) > 1e-6:
                R = d / (2.0 * c)
                x = fluid[:, 0] - 0.5 * d
                sag = abs(R) - np.sqrt(np.maximum(R * R - x * x, 0.0))  # depth of the arc below its rim
                sag_mean = float(np.mean(np.unique(sag)))  # lattice columns are equally spaced
                # same wetting area as the flat level h_w0: the rim sits sag_mean above h_w0
                y_if = P.h_w0 + np.sign(c) * (sag - sag_mean)  # wetting: higher at the walls
        phase = np.where(fluid[:, 1] < y_if, int(Phase.WETTING), int(Phase.NONWETTING)).astype(np.int8)
        ext = int(np.ceil(sim.support_radius / dx)) + 1
        t = P.wall_layers * dx
        ys = (-ext * dx, H + ext * dx)
        left = square_lattice((-t, ys[0]), (0.0, ys[1]), dx)
        right = square_lattice((d, ys[0]), (d + t, ys[1]), dx)
        rho, mu = _materials(P)
        ps = ParticleSet.from_arrays(fluid, phase, dx * dx, rho, mu, capacity=int(1.6 * (len(fluid) + 2 * len(left))))
        ps.add(np.vstack([left, right]), Phase.SOLID, dx * dx, rho, mu)
        # hydrostatic start: p = p_top + rho_n g (H - y) above the interface, continued with rho_w below
        # and the capillary jump (the bottom then is not exactly at p_bottom: the flow starts from rest)
        y = ps.position[:, 1]
        f = ps.phase != Phase.SOLID
        pc = 2.0 * P.sigma * math.cos(math.radians(P.theta0)) / d
        pn = P.p_top + P.rho_n * P.g * (H - y)
        pw = P.p_top + P.rho_n * P.g * (H - P.h_w0) - pc + P.rho_w * P.g * (P.h_w0 - y)
        ps.pressure[:] = np.where(f & (ps.phase == Phase.WETTING), pw, np.where(f, pn, 0.0))
        pad = (ext + 2) * dx
        self._trace: list[tuple[float, float, float, float]] = []
        notes = [f"capillary rise: gap {d:.4g} m, height {H:.4g} m, h_w0 = {P.h_w0:.4g} m, "
                 f"h_eq = {self.h_eq():.4g} m, p_bottom = {self.p_bottom():.4g} Pa, p_top = {P.p_top:.4g} Pa"]
        across = d / dx
        if across < RESTING_LEVEL_ACROSS - 1e-9:
            notes.append(f"capillary rise: {across:.3g} particles across the gap; below {RESTING_LEVEL_ACROSS} the level at "
                         "rest carries the surface forces' discretisation error, +2 to +4 % at 12-16 across "
                         "(docs/validation/21-contact-line.md)")
        return SceneSetup(ps, (-t - dx, -pad), (d + t + dx, H + pad), gravity=(0.0, -P.g), sigma=P.sigma,
                          contact_angle=P.theta0, notes=notes)

    def open_boundaries(self, sim):
        P = self.params
        # extent: the range of the lateral coordinate (r - point) . t, t = (-n_y, n_x).  Both planes
        # pass the flow both ways (inflow: refilled where the flow comes in): past the overshoot
        # the level falls and oscillates about h_eq, and water then flows in through the top
        return [OpenBoundary("bottom", (0.0, 0.0), (0.0, -1.0), (0.0, P.gap), self.p_bottom(), inflow=True),
                OpenBoundary("top", (0.0, P.height), (0.0, 1.0), (-P.gap, 0.0), P.p_top, inflow=True)]

    def wall_distance(self, position: np.ndarray):
        d = self.params.gap
        x = position[:, 0]
        left = x < 0.5 * d
        n = np.zeros_like(position)
        n[:, 0] = np.where(left, 1.0, -1.0)
        return np.where(left, x, d - x), n

    def _measure(self, sim) -> dict[str, float]:
        P = self.params
        p = sim.particles
        f = p.real_fluid_mask
        inside = f & (p.position[:, 1] >= 0.0) & (p.position[:, 1] <= P.height)
        w = inside & (p.phase == Phase.WETTING)
        h_w = float(np.sum(p.volume[w]) / P.gap)
        h_eq = self.h_eq()
        out = {"h_w": h_w, "h_eq": h_eq if math.isfinite(h_eq) else -1.0}  # -1: no gravity, no equilibrium level
        x = p.position[:, 0]
        ys = []
        for near in (x < sim.dx, x > P.gap - sim.dx):
            sel = w & near
            ys.append(float(np.max(p.position[sel, 1]) + 0.5 * sim.dx) if sel.any() else 0.0)
        out["contact_line_height"] = 0.5 * (ys[0] + ys[1])
        pts = interface_points(sim)
        away = (pts[:, 0] > sim.dx) & (pts[:, 0] < P.gap - sim.dx) if pts.size else np.zeros(0, dtype=bool)
        pts = pts[away] if pts.size else pts
        theta = -1.0
        if pts.shape[0] >= 4:
            theta = meniscus_angle(pts, P.gap)
        out["contact_angle_fit_deg"] = theta
        return out

    def diagnostics(self, sim) -> dict[str, float]:
        d = self._measure(sim)
        if self._h0 is None:
            self._h0 = d["h_w"]
        return d

    def reduced_model_level(self, t: float) -> float:
        """h_w(t) of the reduced model (porescale.references.capillary_rise) from the run's first level, at rest."""
        from porescale.references.capillary_rise import RiseParams, solve

        P = self.params
        rp = RiseParams(height=P.height, gap=P.gap, sigma=P.sigma, theta0_deg=P.theta0, rho_w=P.rho_w,
                        rho_n=P.rho_n, mu_w=P.mu_w, mu_n=P.mu_n, g=P.g, p_bottom=self.p_bottom(), p_top=P.p_top,
                        xi=P.xi_reference)
        if t <= 0.0:
            return float(self._h0)
        return float(solve(rp, float(self._h0), t, n_out=2)[1][-1])

    def reference_errors(self, sim) -> dict[str, float]:
        d = self._measure(sim)
        h_ref = self.reduced_model_level(sim.time) if self._h0 is not None else float("nan")
        return {"h_w": d["h_w"], "h_w_over_h_eq": d["h_w"] / self.h_eq(),
                "h_w_reduced_model": h_ref,
                "h_w_error_over_rise": abs(d["h_w"] - h_ref) / max(abs(h_ref - self._h0), sim.dx)
                if self._h0 is not None else float("nan"),
                "contact_angle_fit_deg": d["contact_angle_fit_deg"]}


@hookimpl
def porescale_scenes():
    return [CapillaryRise]
