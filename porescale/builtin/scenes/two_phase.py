"""Two-phase scenes without walls (Kunz Sect. 4.1.2 preliminaries):

``laplace``
    a square of the non-wetting phase (side ``side``) in a periodic box of the wetting phase
    relaxes to a circle of the same area, radius R = side / sqrt(pi); the 2D Laplace pressure jump
    is p_n - p_w = sigma / R.
``static_drop``
    a circular drop of radius ``radius`` at rest in a periodic box: the exact solution is rest with
    the Laplace jump sigma / R; every velocity is a spurious current, reported as the capillary
    number Ca = mu |v|max / sigma (mu of the drop phase unless ``mu_w`` is larger).  The defaults
    are PySPH's periodic equilibrium rod (unit box, R = 0.25, sigma = 1, rho = 1, nu = 0.05 in
    both phases, 50 x 50 particles; jump 4.0).
``flat_interface``
    a periodic box, wetting phase below y = height / 2, non-wetting above: the interface is flat,
    so a surface-tension model must give no net force and no pressure jump (conformance kit).

The drop is the non-wetting phase n (colour 1) unless ``drop_phase: w``.  The pressure jump is
measured from the mean pressures of the two phases away from the interface: the drop particles
with r < R - 2 h and the outer particles farther than R + 2 h from the drop centre (the centre is
the drop's mean position on the periodic box).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase


class _TwoPhaseParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    box: float = Field(1.0, gt=0.0, description="side of the periodic box [m]")
    particles_across: int = Field(50, ge=10, description="particles across the box when resolution.dx is not given")
    sigma: float = Field(1.0, gt=0.0, description="surface tension sigma_wn [N/m] (2D: per unit depth)")
    rho_w: float = Field(1.0, gt=0.0, description="density of the wetting phase [kg/m^3]")
    rho_n: float = Field(1.0, gt=0.0, description="density of the non-wetting phase [kg/m^3]")
    mu_w: float = Field(0.05, gt=0.0, description="dynamic viscosity of the wetting phase [Pa s]")
    mu_n: float = Field(0.05, gt=0.0, description="dynamic viscosity of the non-wetting phase [Pa s]")


def _materials(P):
    return ({Phase.WETTING: P.rho_w, Phase.NONWETTING: P.rho_n},
            {Phase.WETTING: P.mu_w, Phase.NONWETTING: P.mu_n})


def periodic_mean(x: np.ndarray, length: float) -> float:
    """Mean of coordinates on a periodic interval (circular mean), in [0, length)."""
    a = 2.0 * math.pi * x / length
    return float((math.atan2(np.mean(np.sin(a)), np.mean(np.cos(a))) % (2.0 * math.pi)) * length / (2.0 * math.pi))


def periodic_offset(x: np.ndarray, centre: float, length: float) -> np.ndarray:
    d = x - centre
    return d - length * np.round(d / length)


class _DropScene(SceneBase):
    """Common part of ``laplace`` and ``static_drop``: periodic box, one drop, jump and currents."""

    Params = _TwoPhaseParams
    diagnostic_names = ("pressure_jump", "laplace_error", "capillary_number", "max_speed", "drop_radius")

    def default_dx(self) -> float:
        return self.params.box / self.params.particles_across

    def radius(self) -> float:  # pragma: no cover - per scene
        raise NotImplementedError

    def drop_phase(self) -> Phase:
        return Phase.WETTING if self.params.drop_phase == "w" else Phase.NONWETTING

    def in_drop(self, pos: np.ndarray) -> np.ndarray:  # pragma: no cover - per scene
        raise NotImplementedError

    def build(self, sim) -> SceneSetup:
        from porescale.geometry import square_lattice

        P = self.params
        L = P.box
        pos = square_lattice((0.0, 0.0), (L, L), sim.dx)
        inside = self.in_drop(pos)
        drop, outer = self.drop_phase(), (Phase.WETTING if self.drop_phase() == Phase.NONWETTING else Phase.NONWETTING)
        phase = np.where(inside, int(drop), int(outer)).astype(np.int8)
        rho, mu = _materials(P)
        ps = ParticleSet.from_arrays(pos, phase, sim.dx ** 2, rho, mu)
        self._history: list[tuple[float, float]] = []
        self._vmax_history: list[tuple[float, float]] = []
        notes = [f"drop of the {'non-wetting' if drop == Phase.NONWETTING else 'wetting'} phase, "
                 f"{int(inside.sum())} particles; reference jump sigma / R = {P.sigma / self.radius():.6g} Pa"]
        return SceneSetup(ps, (0.0, 0.0), (L, L), periodic=(True, True), sigma=P.sigma, notes=notes)

    def _measure(self, sim) -> dict[str, float]:
        P = self.params
        p = sim.particles
        f = p.real_fluid_mask
        pos = p.position[f]
        ph = p.phase[f]
        pr = sim.physical_pressure()[f]
        drop = ph == int(self.drop_phase())
        cx = periodic_mean(pos[drop, 0], P.box)
        cy = periodic_mean(pos[drop, 1], P.box)
        r = np.hypot(periodic_offset(pos[:, 0], cx, P.box), periodic_offset(pos[:, 1], cy, P.box))
        R = math.sqrt(np.sum(p.volume[f][drop]) / math.pi)  # radius of the drop's area
        inner = drop & (r < R - 2.0 * sim.h)
        outer = ~drop & (r > R + 2.0 * sim.h)
        jump = float(np.mean(pr[inner]) - np.mean(pr[outer])) if inner.any() and outer.any() else float("nan")
        ref = P.sigma / self.radius()
        vmax = float(np.max(np.linalg.norm(p.velocity[f], axis=1)))
        mu = max(P.mu_w, P.mu_n)
        return {"pressure_jump": jump, "laplace_error": abs(jump - ref) / ref, "max_speed": vmax,
                "capillary_number": mu * vmax / P.sigma, "drop_radius": R}

    def diagnostics(self, sim) -> dict[str, float]:
        d = self._measure(sim)
        self._history.append((sim.time, d["pressure_jump"]))
        return d

    def reference_errors(self, sim) -> dict[str, float]:
        d = self._measure(sim)
        ref = self.params.sigma / self.radius()
        t = np.array([h[0] for h in self._history])
        j = np.array([h[1] for h in self._history])
        late = t >= 0.5 * sim.time
        mean_jump = float(np.mean(j[late])) if late.any() else d["pressure_jump"]
        return {"laplace_error": d["laplace_error"], "laplace_error_mean_late": abs(mean_jump - ref) / ref,
                "capillary_number": d["capillary_number"]}


class LaplaceParams(_TwoPhaseParams):
    side: float = Field(0.6, gt=0.0, description="side of the initial square drop [m]; R = side / sqrt(pi)")
    drop_phase: Literal["n", "w"] = Field("n", description="phase of the drop")


class Laplace(_DropScene):
    """A square drop relaxes to a circle, R = side / sqrt(pi); jump sigma / R."""

    name = "laplace"
    Params = LaplaceParams

    def radius(self) -> float:
        return self.params.side / math.sqrt(math.pi)

    def in_drop(self, pos: np.ndarray) -> np.ndarray:
        c = 0.5 * self.params.box
        a = 0.5 * self.params.side
        return (np.abs(pos[:, 0] - c) < a) & (np.abs(pos[:, 1] - c) < a)


class StaticDropParams(_TwoPhaseParams):
    radius: float = Field(0.25, gt=0.0, description="drop radius R [m]")
    drop_phase: Literal["n", "w"] = Field("n", description="phase of the drop")


class StaticDrop(_DropScene):
    """A circular drop at rest: Laplace jump sigma / R; every velocity is a spurious current."""

    name = "static_drop"
    Params = StaticDropParams

    def radius(self) -> float:
        return self.params.radius

    def in_drop(self, pos: np.ndarray) -> np.ndarray:
        c = 0.5 * self.params.box
        return np.hypot(pos[:, 0] - c, pos[:, 1] - c) < self.params.radius


class FlatInterfaceParams(_TwoPhaseParams):
    pass


class FlatInterface(SceneBase):
    """Periodic box, w below y = box / 2 and n above: a flat interface, zero curvature."""

    name = "flat_interface"
    Params = FlatInterfaceParams
    diagnostic_names = ("pressure_jump", "max_speed")

    def default_dx(self) -> float:
        return self.params.box / self.params.particles_across

    def build(self, sim) -> SceneSetup:
        from porescale.geometry import square_lattice

        P = self.params
        pos = square_lattice((0.0, 0.0), (P.box, P.box), sim.dx)
        # the periodic box has two interfaces: y = box / 2 and y = 0 (= box)
        phase = np.where(pos[:, 1] > 0.5 * P.box, int(Phase.NONWETTING), int(Phase.WETTING)).astype(np.int8)
        rho, mu = _materials(P)
        ps = ParticleSet.from_arrays(pos, phase, sim.dx ** 2, rho, mu)
        return SceneSetup(ps, (0.0, 0.0), (P.box, P.box), periodic=(True, True), sigma=P.sigma)

    def _measure(self, sim) -> dict[str, float]:
        P = self.params
        p = sim.particles
        f = p.real_fluid_mask
        y = p.position[f, 1]
        band = 2.0 * sim.h
        core_n = (y > 0.5 * P.box + band) & (y < P.box - band)
        core_w = (y > band) & (y < 0.5 * P.box - band)
        pr = sim.physical_pressure()[f]
        jump = float(np.mean(pr[core_n]) - np.mean(pr[core_w])) if core_n.any() and core_w.any() else 0.0
        return {"pressure_jump": jump, "max_speed": float(np.max(np.linalg.norm(p.velocity[f], axis=1)))}

    def diagnostics(self, sim) -> dict[str, float]:
        return self._measure(sim)

    def reference_errors(self, sim) -> dict[str, float]:
        d = self._measure(sim)
        return {"pressure_jump_over_sigma_per_dx": abs(d["pressure_jump"]) * sim.dx / self.params.sigma}


@hookimpl
def porescale_scenes():
    return [Laplace, StaticDrop, FlatInterface]
