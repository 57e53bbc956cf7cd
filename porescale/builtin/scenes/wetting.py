"""Two-phase scenes with wetting walls (Kunz Sect. 3.1.2 Eq. 12 and Sect. 4.1.2; issue 4).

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
``capillary_rise``
    Kunz Sect. 4.1.2 (Fig. 6-7): two vertical plates d = 1.55 mm apart, H = 9.3 mm, water
    (non-wetting, above) and Fluorinert FC-43 (wetting, 1800 kg/m^3, 4.7e-3 Pa s, below), theta0 =
    45 deg, sigma = 0.055 N/m, gravity, Dirichlet pressures p_bottom = 91.2 Pa (inflow, w) and
    p_top = 0 (outflow) through mirrored ghosts.  Diagnostics: the mean wetting level h_w = A_w / d,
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

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.builtin.boundaries.mirrored_dirichlet import OpenBoundary, open_boundary_handler
from porescale.builtin.scenes.basic import box_wall_distance
from porescale.engine import SceneSetup
from porescale.geometry import square_lattice
from porescale.hooks import hookimpl
from porescale.interfaces import SceneBase
from porescale.particles import ParticleSet, Phase


# ---------------------------------------------------------------------------------------------
# geometry helpers (also used by the tests)
# ---------------------------------------------------------------------------------------------
def cap_radius(area: float, theta: float) -> float:
    """Radius of the circular cap of contact angle ``theta`` [rad] (through the drop) and ``area``."""
    return math.sqrt(area / (theta - math.sin(theta) * math.cos(theta)))


def fit_circle(points: np.ndarray, geometric: bool = True) -> tuple[float, float, float]:
    """Least-squares circle (x_c, y_c, r): the algebraic fit (Kasa 1976) as the start, then, with
    ``geometric``, the orthogonal-distance fit (Gauss-Newton on |x - c| - r), which has no bias
    towards small radii on short arcs (the Kasa fit alone was 12 deg off on a 30 deg cap)."""
    x, y = points[:, 0], points[:, 1]
    A = np.column_stack([x, y, np.ones_like(x)])
    b = -(x * x + y * y)
    (D, E, F), *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = -0.5 * D, -0.5 * E
    r = math.sqrt(max(xc * xc + yc * yc - F, 0.0))
    if geometric:
        from scipy.optimize import least_squares

        res = least_squares(lambda q: np.hypot(x - q[0], y - q[1]) - q[2], [xc, yc, r])
        xc, yc, r = res.x
    return float(xc), float(yc), float(abs(r))


@nb.njit(cache=True, parallel=True)
def _shepard_colour(ptr, idx, w, volume, colour, is_fluid, out):
    """out_i = sum_j V_j c_j W_ij / sum_j V_j W_ij over fluid j, for every row (0 without fluid j)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        num = 0.0
        den = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if is_fluid[j]:
                a = volume[j] * w[k]
                num += a * colour[j]
                den += a
        out[i] = num / den if den > 0.0 else 0.0


@nb.njit(cache=True, parallel=True)
def _half_crossings(ptr, idx, r, position, cs, real, r_max, start, out):
    """Pass 1 (``out`` of length 0): per-row count of the pairs (i, j) of real fluid particles with
    r_ij < r_max, cs_i < 1/2 <= cs_j, into ``start[i + 1]``.  Pass 2: the linearly interpolated 1/2
    crossings r_i + t (r_j - r_i), t = (1/2 - cs_i) / (cs_j - cs_i), written from ``start[i]``."""
    n = ptr.shape[0] - 1
    fill = out.shape[0] > 0
    for i in nb.prange(n):
        if not real[i] or not cs[i] < 0.5:
            continue
        m = start[i] if fill else 0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if real[j] and r[k] < r_max and cs[j] >= 0.5:
                if fill:
                    t = (0.5 - cs[i]) / (cs[j] - cs[i])
                    out[m, 0] = position[i, 0] + t * (position[j, 0] - position[i, 0])
                    out[m, 1] = position[i, 1] + t * (position[j, 1] - position[i, 1])
                m += 1
        if not fill:
            start[i + 1] = m


def smoothed_colour(sim) -> np.ndarray:
    """Shepard-smoothed colour sum_j V_j c_j W_ij / sum_j V_j W_ij over fluid j (c = 1 for n)."""
    p = sim.particles
    pairs = sim.pairs
    out = np.empty(p.count)
    _shepard_colour(pairs.ptr, pairs.idx, pairs.w, np.ascontiguousarray(p.volume, dtype=np.float64),
                    (p.phase == Phase.NONWETTING).astype(np.float64), p.fluid_mask, out)
    return out


def interface_points(sim, max_dist: float = 1.01) -> np.ndarray:
    """The points where the colour changes: on every pair of fluid neighbours closer than
    ``max_dist`` dx (default: the axis neighbours of the lattice) whose Shepard-smoothed colours
    straddle 1/2, the linearly interpolated 1/2 crossing.  On the initial lattice caps (which are
    themselves staircases) the geometric circle fit of these points, more than h above the wall,
    recovers the cap angle within 2.7 deg at 2R/dx = 20 and 2.2 deg at 30 (30 ... 150 deg).
    Points in pair order (row by row, neighbours in cache order)."""
    p = sim.particles
    pairs = sim.pairs
    cs = smoothed_colour(sim)
    real = p.real_fluid_mask
    pos = np.ascontiguousarray(p.position, dtype=np.float64)
    start = np.zeros(p.count + 1, dtype=np.int64)
    r_max = max_dist * sim.dx
    _half_crossings(pairs.ptr, pairs.idx, pairs.r, pos, cs, real, r_max, start, np.empty((0, 2)))
    np.cumsum(start, out=start)
    out = np.empty((int(start[-1]), 2))
    if out.shape[0]:
        _half_crossings(pairs.ptr, pairs.idx, pairs.r, pos, cs, real, r_max, start, out)
    return out


def meniscus_angle(points: np.ndarray, gap: float) -> float:
    """Apparent contact angle [deg, through the phase below] of a meniscus between walls at x = 0
    and x = gap: a circle centred on the mid-plane x = gap / 2 is fitted (orthogonal distances;
    start from a parabola), cos(theta) = (gap / 2) / r, positive when the centre lies above the
    meniscus (concave towards the phase above, i.e. the phase below wets)."""
    from scipy.optimize import least_squares

    x = points[:, 0] - 0.5 * gap
    y = points[:, 1]
    b, a = np.polyfit(x * x, y, 1)  # y = a + b x^2: apex curvature 2 b
    if abs(b) < 1e-9 / gap:
        return 90.0
    r0 = 1.0 / (2.0 * b)  # signed: > 0 for a centre above
    res = least_squares(lambda q: np.hypot(x, y - q[0]) - abs(q[1]), [a + r0, abs(r0)])
    yc, r = res.x[0], abs(res.x[1])
    apex = float(np.mean(y[np.argsort(np.abs(x))[:2]]))
    c = (0.5 * gap / r) * (1.0 if yc > apex else -1.0)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _materials(P, phases=(Phase.WETTING, Phase.NONWETTING, Phase.SOLID)):
    rho = {Phase.WETTING: P.rho_w, Phase.NONWETTING: P.rho_n, Phase.SOLID: P.rho_w}
    mu = {Phase.WETTING: P.mu_w, Phase.NONWETTING: P.mu_n, Phase.SOLID: P.mu_w}
    return rho, mu


# ---------------------------------------------------------------------------------------------
# wall_drop
# ---------------------------------------------------------------------------------------------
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
    box: tuple[float, float] | None = Field(None, description="box (width, height) [m]; default: fits the initial "
                                                               "and the equilibrium cap with a margin of R/2 + 3 h")
    particles_across: int = Field(20, ge=8, description="particles across 2 R when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="layers of wall particles")
    fit_exclusion: float = Field(1.0, ge=0.0, description="interface points closer than this many h to the wall "
                                                          "are left out of the circle fit")


class WallDrop(SceneBase):
    """A drop on a flat wall relaxes to the circular cap of Young's angle theta0 (circle fit)."""

    name = "wall_drop"
    Params = WallDropParams
    diagnostic_names = ("contact_angle_fit_deg", "contact_angle_error_deg", "max_speed", "drop_height")

    def default_dx(self) -> float:
        return 2.0 * self.params.radius / self.params.particles_across

    def _drop_angle(self, theta_w_deg: float) -> float:
        """Angle through the drop [rad] for an angle through w."""
        t = math.radians(theta_w_deg)
        return t if self.params.drop_phase == "w" else math.pi - t

    def area(self) -> float:
        return 0.5 * math.pi * self.params.radius ** 2

    def _box(self, h: float) -> tuple[float, float]:
        P = self.params
        if P.box is not None:
            return P.box
        half, top = 0.0, 0.0
        for th in {P.theta0, P.theta_init or P.theta0}:
            a = self._drop_angle(th)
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
        a = self._drop_angle(P.theta_init if P.theta_init is not None else P.theta0)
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
                 f"{cap_radius(self.area(), self._drop_angle(P.theta0)):.4g} m"]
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


# ---------------------------------------------------------------------------------------------
# capillary_rise
# ---------------------------------------------------------------------------------------------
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
    p_bottom: float | None = Field(None, description="pressure at the bottom plane [Pa]; default rho_n g H (91.2 Pa)")
    initial_meniscus: Literal["flat", "static"] = Field(
        "static", description="initial interface: flat, or the static arc of radius d / (2 cos theta0)")
    particles_across: int = Field(15, ge=6, description="particles across the gap when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="layers of wall particles")
    xi_reference: float = Field(0.041, gt=0.0, description="contact-line friction of the reduced model the run is "
                                                           "compared with [Pa s] (Kunz: 0.041)")


class CapillaryRise(SceneBase):
    """Capillary rise of the wetting phase between two plates (Kunz Sect. 4.1.2, Fig. 6-7)."""

    name = "capillary_rise"
    Params = CapillaryRiseParams
    diagnostic_names = ("h_w", "contact_angle_fit_deg", "contact_line_height", "h_eq")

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
        return SceneSetup(ps, (-t - dx, -pad), (d + t + dx, H + pad), gravity=(0.0, -P.g), sigma=P.sigma,
                          contact_angle=P.theta0, notes=notes)

    def open_boundaries(self, sim):
        P = self.params
        # extent: the range of the lateral coordinate (r - point) . t, t = (-n_y, n_x)
        return [OpenBoundary("bottom", (0.0, 0.0), (0.0, -1.0), (0.0, P.gap), self.p_bottom(), inflow=True),
                OpenBoundary("top", (0.0, P.height), (0.0, 1.0), (-P.gap, 0.0), P.p_top, inflow=False)]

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
        if not hasattr(self, "_h0"):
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
        h_ref = self.reduced_model_level(sim.time) if hasattr(self, "_h0") else float("nan")
        return {"h_w": d["h_w"], "h_w_over_h_eq": d["h_w"] / self.h_eq(),
                "h_w_reduced_model": h_ref,
                "h_w_error_over_rise": abs(d["h_w"] - h_ref) / max(abs(h_ref - self._h0), sim.dx)
                if hasattr(self, "_h0") else float("nan"),
                "contact_angle_fit_deg": d["contact_angle_fit_deg"]}


# ---------------------------------------------------------------------------------------------
# static_meniscus: the entry pressure of a throat (Kunz Eq. 27-30)
# ---------------------------------------------------------------------------------------------
class StaticMeniscusParams(CapillaryRiseParams):
    height: float = Field(640e-6, gt=0.0, description="length of the throat between the open planes [m]")
    gap: float = Field(160e-6, gt=0.0, description="throat width b [m] (Kunz: mean pore size 160 um)")
    h_w0: float = Field(320e-6, gt=0.0, description="initial mean level of the wetting phase [m]")
    g: float = Field(0.0, ge=0.0, description="gravity [m/s^2] (0: the micro-model is horizontal)")
    p_bottom: float | None = Field(-600.0, description="initial pressure of the wetting-side plane [Pa]; a "
                                                       "controller (inlet_velocity_pi on 'bottom') then finds "
                                                       "the one that holds the meniscus")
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
        for d in sim.model_lists.get("dimension_reduction", []):
            jump = getattr(d, "pressure_jump", None)
            if jump is not None:
                pc += float(jump(P.sigma))
        return pc

    def _plane_pressures(self, sim) -> tuple[float, float]:
        handler = open_boundary_handler(sim, required=False)
        if handler is not None:
            return float(handler.plane("top").pressure), float(handler.plane("bottom").pressure)
        return self.params.p_top, self.p_bottom()

    def diagnostics(self, sim) -> dict[str, float]:
        d = super().diagnostics(sim)
        p_top, p_bot = self._plane_pressures(sim)
        pc = p_top - p_bot  # non-wetting side (top) minus wetting side (bottom)
        t0 = self.params.average_after if self.params.average_after is not None else 0.6 * sim.config.time.t_end
        if not hasattr(self, "_pc_sum"):
            self._pc_sum, self._pc_time = 0.0, 0.0
        if sim.time > t0 and sim.dt > 0.0:
            self._pc_sum += pc * sim.dt
            self._pc_time += sim.dt
        d.update({"p_c_planes": pc, "p_c_mean": self._pc_sum / self._pc_time if self._pc_time > 0 else pc,
                  "p_c_reference": self.p_c_reference(sim)})
        return d

    def reference_errors(self, sim) -> dict[str, float]:
        """p_c averaged over t > average_after against Eq. 29-30, and the in-plane contact angle it
        implies, arccos((p_c - vertical term) b / (2 sigma))."""
        P = self.params
        ref = self.p_c_reference(sim)
        in_plane_ref = P.sigma * math.cos(math.radians(P.theta0)) * 2.0 / P.gap
        out = {"p_c_reference": ref, "contact_angle_fit_deg": self._measure(sim)["contact_angle_fit_deg"]}
        n = getattr(self, "_pc_time", 0.0)
        if n > 0:
            mean = self._pc_sum / n
            cos_app = (mean - (ref - in_plane_ref)) * P.gap / (2.0 * P.sigma)
            out.update({"p_c_mean": mean, "p_c_rel_error": abs(mean - ref) / abs(ref), "p_c_averaged_over_s": n,
                        "apparent_angle_deg": math.degrees(math.acos(max(-1.0, min(1.0, cos_app))))})
        # the relaxed states of a quasistatic protocol (controller quasistatic_drainage): in a
        # straight throat each must carry the same p_c, whatever S_w (|p_c|: the controlled plane
        # may be either side)
        for c in getattr(sim, "controllers", []):
            states = c.summary(sim).get("relaxed_states") if hasattr(c, "summary") else None
            if states:
                errs = [abs(abs(r["p_c"]) - ref) / abs(ref) for r in states]
                out.update({"relaxed_states": float(len(states)), "p_c_relaxed_rel_error_max": max(errs),
                            "p_c_relaxed_spread": (max(abs(r["p_c"]) for r in states)
                                                   - min(abs(r["p_c"]) for r in states)) / abs(ref)})
        return out


@hookimpl
def porescale_scenes():
    return [WallDrop, CapillaryRise, StaticMeniscus]
