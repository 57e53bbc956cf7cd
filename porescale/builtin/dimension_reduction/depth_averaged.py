"""Built-in dimension-reduction terms of Kunz et al. (2015), Sect. 4.2.1.

The micromodel is simulated in 2D; the reduced (vertical) dimension of depth ``a`` enters twice:

``hele_shaw`` -- Kunz Eq. 25, the depth-averaged wall friction of a plane Poiseuille profile across
the gap (Hele-Shaw): each plate exerts the shear 6 mu v / a, so the force per volume is
12 mu v / a^2 and

    Dv_i/Dt|_red = Dv_i/Dt - c_i v_i,     c_i = 12 mu_i / (rho_i a^2)   [1/s],

on every real fluid particle (not on solid or ghost particles).  With a = 100 um: c = 1200 1/s
for water (mu = 1e-3 Pa s, rho = 1000 kg/m^3).

* ``implicit: auto`` (default): explicit while c_max dt <= ``auto_limit`` (0.5), which is exact at
  steady state and well inside the stable range; implicit beyond, where only the implicit form is
  stable.  Each change of mode is logged.
* ``implicit: true``: ``add_acceleration`` adds nothing and ``implicit_damping`` returns
  c_i; the scheme's predictor then uses v* = (v^n + dt acc) / (1 + dt c_i) (backward Euler in the
  drag), unconditionally stable.  For a steady state driven by a body force the fixed point
  c v = acc is exact; when a pressure gradient drives the flow the projection step is not damped
  and the steady state carries a relative error O(c dt) (MODELS-REFERENCE.md section 11.1).
* ``implicit: false``: the explicit acceleration -c_i v_i is added to ``acc``.  Forward Euler of
  dv/dt = -c v is stable only for |1 - c dt| < 1, i.e. **dt < 2/c** (0.64 ms for FC-43, 1.67 ms for
  water at a = 100 um); it is monotone (no sign flip) only for dt < 1/c.  :meth:`HeleShaw.max_dt`
  reports 1/c, half that bound (as ``hele_shaw_explicit``), so a scheme can fold it into its
  time-step choice: at 2/c itself the Hele-Shaw duct of the stability suite fails in 82 steps
  (docs/stability.md).  In Kunz's runs it is far above the viscous and capillary limits.

``vertical_curvature`` -- Kunz Eq. 29-30: a meniscus spanning the gap with static contact angle
theta0 on the top and bottom plates has the constant vertical curvature 2 cos(theta0) / a, which
is added to the in-plane curvature: p_c = sigma kappa_h + 2 sigma cos(theta0)/a (778 Pa for
sigma = 0.055 N/m, theta0 = 45 deg, a = 100 um).  Sign convention (MODELS-REFERENCE.md
section 11.2): with the interface normal pointing from the wetting into the non-wetting phase and
kappa = -div(n), kappa_total = kappa_h + offset makes the non-wetting pressure higher.

Two treatments (``treatment``):

* ``force`` (Kunz as written): ``curvature_offset`` returns 2 cos(theta0)/a [1/m] and the
  surface-tension model adds it to kappa, i.e. the body force sigma kappa_v grad c.  The projection
  must then build the 778 Pa jump into its pressure, and across a jump the PPE operator (Eq. 18)
  and the divergence of the pressure force (Eq. 19 of Eq. 6) differ by O(jump / h^2): the
  corrected velocity is not divergence-free there, and the density-invariance correction moves
  the particles instead (measured on the coarse micro-model: the water column's velocity -0.8 cm/s
  while it moved at +1.1 cm/s; docs/validation/30-drainage.md).
* ``pressure_offset`` (default): since kappa_v is constant, sigma kappa_v grad c = grad(sigma
  kappa_v c) is a gradient and belongs to the pressure.  The scheme solves for the reduced pressure
  p' = p - sigma kappa_v [n] (continuous across the interface as far as this term goes): the
  Dirichlet data of a ghost of the non-wetting phase are p_w - sigma kappa_v, the engine converts
  the scene's initial pressure, and ``sim.physical_pressure()`` (the snapshots' ``pressure``, the
  interface diagnostics) adds the offset back; snapshots carry p' as ``pressure_reduced``.  Same continuum model,
  no jump for the projection to carry.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import DimensionReductionBase


def drag_coefficient(mu, rho, depth: float):
    """c = 12 mu / (rho a^2) [1/s] of Kunz Eq. 25 (scalar or per-particle arrays)."""
    return 12.0 * np.asarray(mu, dtype=float) / (np.asarray(rho, dtype=float) * depth * depth)


class HeleShawParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    depth: float = Field(100e-6, gt=0.0, description="gap (micromodel depth) a [m]")
    implicit: bool | Literal["auto"] = Field(
        "auto", description="drag treatment: true implicit, false explicit, auto: explicit while c_max dt <= auto_limit")
    auto_limit: float = Field(0.5, gt=0.0, le=1.0, description="c_max dt up to which 'auto' is explicit")


class HeleShaw(DimensionReductionBase):
    """Hele-Shaw drag -12 mu v / (rho a^2) on real fluid particles (Kunz Eq. 25)."""

    name = "hele_shaw"
    Params = HeleShawParams
    capabilities = DimensionReductionBase.capabilities.replace(plate_drag=True)

    def __init__(self, params=None):
        super().__init__(params)
        self._c_key = None  # (step, time, particle count) of the cached coefficients
        self._c = None
        self._last_implicit: bool | None = None  # the mode of the last step ('auto'), for the log

    def cell_depth(self) -> float:
        """The gap a [m] of the plates."""
        return float(self.params.depth)

    def coefficients(self, sim) -> np.ndarray:
        """Per-particle c_i = 12 mu_i / (rho_i a^2) [1/s]; 0 on solid and ghost particles."""
        p = sim.particles
        c = np.zeros(p.count)
        m = p.real_fluid_mask
        c[m] = drag_coefficient(p.viscosity[m], p.density[m], self.params.depth)
        return c

    def _step_coefficients(self, sim) -> np.ndarray:
        """:meth:`coefficients`, computed once per predictor call: ``add_acceleration`` and
        ``implicit_damping`` of the same step (same time, same particle count) share them."""
        key = (sim.step_count, sim.time, sim.particles.count)
        if self._c_key != key:
            self._c_key, self._c = key, self.coefficients(sim)
        return self._c

    def _implicit_now(self, sim, c: np.ndarray) -> bool:
        """Whether this step treats the drag implicitly ('auto': when c_max dt > auto_limit); a
        change of mode is logged."""
        mode = self.params.implicit
        if mode != "auto":
            return bool(mode)
        cmax = float(np.max(c)) if c.size else 0.0
        implicit = cmax * float(sim.dt) > self.params.auto_limit
        if implicit != self._last_implicit:
            import logging

            logging.getLogger("porescale").info(
                "hele_shaw (auto): %s drag from step %d (c_max dt = %.3g)", "implicit" if implicit else "explicit",
                sim.step_count + 1, cmax * float(sim.dt))
            self._last_implicit = implicit
        return implicit

    def add_acceleration(self, sim, acc: np.ndarray) -> None:
        c = self._step_coefficients(sim)
        if self._implicit_now(sim, c):
            return
        acc -= c[:, None] * sim.particles.velocity

    def implicit_damping(self, sim):
        c = self._step_coefficients(sim)
        if not self._implicit_now(sim, c):
            return None
        return c

    def max_dt(self, sim) -> dict[str, float]:
        """{"hele_shaw_explicit": 1 / max c_i} (half the stability bound 2 / c, the monotone limit) for
        the explicit variant; {} when implicit or auto."""
        if self.params.implicit is not False:
            return {}
        c = self.coefficients(sim)
        cmax = float(np.max(c)) if c.size else 0.0
        return {"hele_shaw_explicit": 1.0 / cmax} if cmax > 0 else {}


class VerticalCurvatureParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    depth: float = Field(100e-6, gt=0.0, description="gap (micromodel depth) a [m]")
    theta0_deg: float = Field(45.0, ge=0.0, le=180.0, description="static contact angle on the top/bottom plates [deg]")
    treatment: Literal["pressure_offset", "force"] = Field(
        "pressure_offset",
        description="the jump 2 sigma cos(theta0)/a as a non-wetting pressure offset, or a CSF curvature (Kunz)")


class VerticalCurvature(DimensionReductionBase):
    """Constant vertical curvature 2 cos(theta0) / a added to the interface curvature (Kunz Eq. 29-30)."""

    name = "vertical_curvature"
    Params = VerticalCurvatureParams
    capabilities = DimensionReductionBase.capabilities.replace(scene_needs=("two_phase",))

    def cell_depth(self) -> float:
        """The gap a [m] across which the meniscus spans."""
        return float(self.params.depth)

    def plate_contact_angle(self) -> float:
        """theta0 on the top/bottom plates [deg]."""
        return float(self.params.theta0_deg)

    def curvature(self) -> float:
        """2 cos(theta0) / a [1/m]; 1.414e4 1/m for theta0 = 45 deg, a = 100 um."""
        return 2.0 * math.cos(math.radians(self.params.theta0_deg)) / self.params.depth

    def curvature_offset(self, sim) -> float:
        """The curvature the CSF adds to kappa_h: 2 cos(theta0)/a with ``treatment: force``, else 0."""
        return self.curvature() if self.params.treatment == "force" else 0.0

    def phase_pressure_offsets(self, sigma: float) -> dict[int, float]:
        """{phase: offset} of the reduced pressure p' = p - offset (``treatment: pressure_offset``):
        the non-wetting phase carries sigma 2 cos(theta0)/a above the wetting one."""
        from porescale.particles import Phase

        if self.params.treatment != "pressure_offset":
            return {}
        return {int(Phase.NONWETTING): self.pressure_jump(sigma)}

    def pressure_jump(self, sigma: float) -> float:
        """sigma * 2 cos(theta0)/a [Pa]: the vertical contribution to p_c (778 Pa in Kunz Eq. 30)."""
        return sigma * self.curvature()


@hookimpl
def porescale_dimension_reduction_terms():
    return [HeleShaw, VerticalCurvature]
