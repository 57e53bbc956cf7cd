"""Built-in scenes.

``rotating_disk`` — the kinematic demo of the core (no dynamics yet): a disk of particles with a
free edge in rigid rotation v = Omega e_z x (r - c).  It exercises the whole pipeline (neighbours,
pair cache, kernel correction, shared fields, time loop, output) against an exact reference:

* the trajectory: a rotation by Omega t (integration error of the scheme);
* the velocity field is linear in position, so with the Bonet–Lok correction (Kunz Eq. 13-16) its
  SPH gradient is exact on every particle, including the edge where the kernel support is
  truncated: vorticity 2 Omega and divergence 0 to round-off.  Without correction the edge
  particles show O(1) errors.  The reference errors report both.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.builtin.diagnostics.basic import kinetic_energy
from porescale.geometry import disk_lattice
from porescale.hooks import hookimpl
from porescale.interfaces import SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase


class RotatingDiskParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    radius: float = Field(1.0e-4, gt=0.0, description="disk radius [m]")
    omega: float = Field(100.0, description="angular velocity [rad/s]")
    rho: float = Field(1000.0, gt=0.0, description="density [kg/m^3]")
    mu: float = Field(1.0e-3, gt=0.0, description="dynamic viscosity [Pa s]")
    particles_per_radius: float = Field(20.0, ge=3.0, description="R / dx when resolution.dx is not given")


class RotatingDisk(SceneBase):
    """Rigid rotation of a free disk: exact trajectory and exact linear velocity field."""

    name = "rotating_disk"
    Params = RotatingDiskParams
    requires = ("velocity_gradient",)
    capabilities = SceneBase.capabilities.replace(scene_provides=("velocity",))
    diagnostic_names = ("vorticity_error_max", "divergence_max", "position_error_max", "kinetic_energy")

    def default_dx(self) -> float:
        return self.params.radius / self.params.particles_per_radius

    def build(self, sim) -> SceneSetup:
        P = self.params
        pos = disk_lattice((0.0, 0.0), P.radius, sim.dx)
        ps = ParticleSet.from_arrays(pos, Phase.NONWETTING, sim.dx ** 2,
                                     {Phase.NONWETTING: P.rho}, {Phase.NONWETTING: P.mu})
        ps.velocity[:] = self.velocity(ps.position, 0.0)
        self._initial = ps.position.copy()
        pad = P.radius + 4.0 * sim.h
        return SceneSetup(ps, (-pad, -pad), (pad, pad),
                          notes=["kinematic demo: prescribed rigid rotation, no momentum equation is solved"])

    def velocity(self, position: np.ndarray, t: float) -> np.ndarray:
        w = self.params.omega
        return np.column_stack([-w * position[:, 1], w * position[:, 0]])

    def exact_position(self, t: float, ident: np.ndarray) -> np.ndarray:
        a = self.params.omega * t
        c, s = math.cos(a), math.sin(a)
        x0 = self._initial[ident]
        return np.column_stack([c * x0[:, 0] - s * x0[:, 1], s * x0[:, 0] + c * x0[:, 1]])

    def _errors(self, sim) -> dict[str, float]:
        g = sim.fields["velocity_gradient"]
        w = self.params.omega
        scale = abs(w) if w != 0 else 1.0
        vort = g[:, 1, 0] - g[:, 0, 1]
        div = g[:, 0, 0] + g[:, 1, 1]
        p = sim.particles
        pos_err = np.linalg.norm(p.position - self.exact_position(sim.time, p.ident), axis=1)
        return {
            "vorticity_error_max": float(np.max(np.abs(vort - 2.0 * w)) / (2.0 * scale)),
            "divergence_max": float(np.max(np.abs(div)) / scale),
            "position_error_max": float(np.max(pos_err) / sim.dx),
        }

    def diagnostics(self, sim) -> dict[str, float]:
        return {**self._errors(sim), "kinetic_energy": kinetic_energy(sim.particles)}

    def reference_errors(self, sim) -> dict[str, float]:
        return self._errors(sim)

    def snapshot_fields(self, sim) -> dict[str, np.ndarray]:
        g = sim.fields["velocity_gradient"]
        return {"vorticity": g[:, 1, 0] - g[:, 0, 1], "divergence": g[:, 0, 0] + g[:, 1, 1]}


class TaylorGreenParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    length: float = Field(1.0, gt=0.0, description="side of the periodic box L [m]")
    U: float = Field(1.0, gt=0.0, description="initial velocity amplitude [m/s]")
    Re: float = Field(100.0, gt=0.0, description="Reynolds number U L / nu")
    rho: float = Field(1.0, gt=0.0, description="density [kg/m^3]")
    particles_per_side: int = Field(50, ge=8, description="particles across L when resolution.dx is not given")
    perturb: float = Field(0.0, ge=0.0, le=0.3, description="random initial displacement, fraction of dx")


class TaylorGreen(SceneBase):
    """Decaying Taylor-Green vortex in a periodic box; max |v| decays as exp(-8 pi^2 t / Re)."""

    name = "taylor_green"
    Params = TaylorGreenParams
    diagnostic_names = ("max_speed", "decay_error", "velocity_l1_error", "kinetic_energy")

    def default_dx(self) -> float:
        return self.params.length / self.params.particles_per_side

    def _nu(self) -> float:
        P = self.params
        return P.U * P.length / P.Re

    def build(self, sim) -> SceneSetup:
        from porescale.geometry import jittered, square_lattice

        P = self.params
        L = P.length
        pos = square_lattice((0.0, 0.0), (L, L), sim.dx)
        if P.perturb > 0:
            pos = np.mod(jittered(pos, sim.dx, P.perturb, seed=7), L)
        mu = self._nu() * P.rho
        ps = ParticleSet.from_arrays(pos, Phase.NONWETTING, sim.dx ** 2, {Phase.NONWETTING: P.rho},
                                     {Phase.NONWETTING: mu})
        ps.velocity[:] = self.exact_velocity(ps.position, 0.0)
        ps.pressure[:] = self.exact_pressure(ps.position, 0.0)
        return SceneSetup(ps, (0.0, 0.0), (L, L), periodic=(True, True))

    def decay(self, t: float) -> float:
        k = 2.0 * math.pi / self.params.length
        return math.exp(-2.0 * self._nu() * k * k * t)

    def exact_velocity(self, x: np.ndarray, t: float) -> np.ndarray:
        k = 2.0 * math.pi / self.params.length
        a = self.params.U * self.decay(t)
        return np.column_stack([-a * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]),
                                a * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])])

    def exact_pressure(self, x: np.ndarray, t: float) -> np.ndarray:
        k = 2.0 * math.pi / self.params.length
        P = self.params
        return -0.25 * P.rho * P.U ** 2 * self.decay(t) ** 2 * (np.cos(2 * k * x[:, 0]) + np.cos(2 * k * x[:, 1]))

    def _errors(self, sim) -> dict[str, float]:
        p = sim.particles
        ref = self.params.U * self.decay(sim.time)
        vmax, num, den = _taylor_green_errors(p.position, p.velocity, 2.0 * math.pi / self.params.length, ref)
        return {"decay_error": abs(vmax - ref) / ref, "velocity_l1_error": num / den, "max_speed": vmax}

    def diagnostics(self, sim) -> dict[str, float]:
        return {**self._errors(sim), "kinetic_energy": kinetic_energy(sim.particles)}

    def reference_errors(self, sim) -> dict[str, float]:
        e = self._errors(sim)
        return {"decay_error": e["decay_error"], "velocity_l1_error": e["velocity_l1_error"]}


@nb.njit(cache=True)
def _taylor_green_errors(x, v, k, a):
    """max_i |v_i|, sum_i |v_i - v_e(x_i)| and sum_i |v_e(x_i)| for the Taylor-Green field
    v_e = a (-cos kx sin ky, sin kx cos ky) (one pass; :meth:`TaylorGreen.exact_velocity`)."""
    vmax = 0.0
    num = 0.0
    den = 0.0
    for i in range(x.shape[0]):
        cx, sx = math.cos(k * x[i, 0]), math.sin(k * x[i, 0])
        cy, sy = math.cos(k * x[i, 1]), math.sin(k * x[i, 1])
        ex = -a * cx * sy
        ey = a * sx * cy
        vmax = max(vmax, math.hypot(v[i, 0], v[i, 1]))
        num += math.hypot(v[i, 0] - ex, v[i, 1] - ey)
        den += math.hypot(ex, ey)
    return vmax, num, den


def box_with_walls(width: float, height: float, dx: float, layers: int):
    """Fluid lattice filling [0, W] x [0, H] and ``layers`` of wall particles around it."""
    from porescale.geometry import square_lattice

    fluid = square_lattice((0.0, 0.0), (width, height), dx)
    t = layers * dx
    outer = square_lattice((-t, -t), (width + t, height + t), dx)
    inside = (outer[:, 0] > 0) & (outer[:, 0] < width) & (outer[:, 1] > 0) & (outer[:, 1] < height)
    return fluid, outer[~inside]


def box_wall_distance(position: np.ndarray, width: float, height: float):
    """Distance to the nearest side of the box [0, W] x [0, H] (positive inside) and the inward normal."""
    x, y = position[:, 0], position[:, 1]
    dist = np.column_stack([x, width - x, y, height - y])
    k = np.argmin(dist, axis=1)
    normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    return dist[np.arange(len(k)), k], normals[k]


class HydrostaticParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    width: float = Field(1.0e-3, gt=0.0, description="box width [m]")
    height: float = Field(1.0e-3, gt=0.0, description="water column height H [m]")
    rho: float = Field(1000.0, gt=0.0, description="density [kg/m^3]")
    mu: float = Field(1.0e-3, gt=0.0, description="dynamic viscosity [Pa s]")
    g: float = Field(9.81, gt=0.0, description="gravity [m/s^2], acting in -y")
    particles_across: int = Field(40, ge=8, description="particles over the height when resolution.dx is not given")
    wall_layers: int = Field(5, ge=1, description="layers of wall particles (>= support / dx)")
    perturb: float = Field(0.0, ge=0.0, le=0.3, description="random displacement of the fluid particles, fraction of dx")


class Hydrostatic(SceneBase):
    """A closed box of fluid at rest under gravity: p = rho g (H - y) + const, v = 0."""

    name = "hydrostatic"
    Params = HydrostaticParams
    capabilities = SceneBase.capabilities.replace(scene_provides=("wall_distance",))
    diagnostic_names = ("pressure_error", "max_speed_ratio")

    def default_dx(self) -> float:
        return self.params.height / self.params.particles_across

    def build(self, sim) -> SceneSetup:
        P = self.params
        fluid, wall = box_with_walls(P.width, P.height, sim.dx, P.wall_layers)
        if P.perturb > 0:
            from porescale.geometry import jittered

            fluid = jittered(fluid, sim.dx, P.perturb, seed=11)
        ps = ParticleSet.from_arrays(fluid, Phase.NONWETTING, sim.dx ** 2, {Phase.NONWETTING: P.rho,
                                     Phase.SOLID: P.rho}, {Phase.NONWETTING: P.mu, Phase.SOLID: P.mu})
        ps.add(wall, Phase.SOLID, sim.dx ** 2, {Phase.SOLID: P.rho}, {Phase.SOLID: P.mu})
        t = (P.wall_layers + 1) * sim.dx
        return SceneSetup(ps, (-t, -t), (P.width + t, P.height + t), gravity=(0.0, -P.g),
                          notes=["closed box: the pressure level is fixed by a zero mean over the fluid; the "
                                 "error is measured after removing the best constant offset"])

    def wall_distance(self, position: np.ndarray):
        return box_wall_distance(position, self.params.width, self.params.height)

    def _errors(self, sim) -> dict[str, float]:
        P = self.params
        p = sim.particles
        f = p.real_fluid_mask
        pos = p.position[f]
        exact = P.rho * P.g * (P.height - pos[:, 1])
        d, _ = self.wall_distance(pos)
        away = d > 2.0 * sim.dx  # beyond the first two particle layers
        diff = p.pressure[f] - exact
        diff -= np.mean(diff[away])
        speed = np.linalg.norm(p.velocity[f], axis=1)
        return {"pressure_error": float(np.max(np.abs(diff[away])) / (P.rho * P.g * P.height)),
                "max_speed_ratio": float(np.max(speed) / np.sqrt(P.g * P.height))}

    def diagnostics(self, sim) -> dict[str, float]:
        return self._errors(sim)

    def reference_errors(self, sim) -> dict[str, float]:
        return self._errors(sim)


@hookimpl
def porescale_scenes():
    return [RotatingDisk, TaylorGreen, Hydrostatic]
