"""The kinds of model a plugin can provide, as base classes and Protocols.

Every implementation is a small class with

* ``name``: the name a config selects it by (unique across all installed packages);
* ``Params``: a pydantic model of its parameters (validated by name from the config);
* ``requires``: the shared per-particle fields it reads (see ``porescale.fields``), so the engine's
  plan computes only what the selected models need;
* the kind-specific methods below, which call the implementation's own ``@numba.njit`` kernels.

The engine knows no model by name: it only calls these methods.
"""

from __future__ import annotations

from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from pydantic import BaseModel, ConfigDict


class NoParams(BaseModel):
    """Parameters of a model that has none."""

    model_config = ConfigDict(extra="forbid")


class ModelBase:
    """Common part of every plugin implementation."""

    name: ClassVar[str] = ""
    kind: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel]] = NoParams
    requires: ClassVar[tuple[str, ...]] = ()
    #: what the scene must have for the model to run ("two_phase", "walls"); the engine leaves a
    #: selected model out, with a note in the run log, when the scene lacks one
    scene_needs: ClassVar[tuple[str, ...]] = ()

    def __init__(self, params: BaseModel | dict | None = None):
        if params is None:
            params = self.Params()
        elif isinstance(params, dict):
            params = self.Params(**params)
        self.params = params

    @classmethod
    def describe(cls) -> str:
        doc = (cls.__doc__ or "").strip().splitlines()
        return doc[0] if doc else ""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, params={self.params!r})"


# ---------------------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------------------
class KernelBase(ModelBase):
    """A radial 2D smoothing kernel W(r, h) with compact support ``support_factor * h``.

    Subclasses set ``_fill``: an ``@njit`` function ``_fill(r, h, w_out, dwdr_out)`` over flat
    float64 arrays (W and dW/dr for each distance).  ``evaluate`` is what the pair cache calls.
    """

    kind = "kernel"
    support_factor: ClassVar[float] = 2.0
    _fill: ClassVar[Any] = None

    def support_radius(self, h: float) -> float:
        return self.support_factor * h

    def evaluate(self, r: np.ndarray, h: float, w_out: np.ndarray, dwdr_out: np.ndarray) -> None:
        type(self)._fill(r, float(h), w_out, dwdr_out)

    def w(self, r, h: float) -> np.ndarray:
        r = np.ascontiguousarray(np.atleast_1d(np.asarray(r, dtype=np.float64)).ravel())
        w = np.empty_like(r)
        d = np.empty_like(r)
        self.evaluate(r, h, w, d)
        return w

    def dwdr(self, r, h: float) -> np.ndarray:
        r = np.ascontiguousarray(np.atleast_1d(np.asarray(r, dtype=np.float64)).ravel())
        w = np.empty_like(r)
        d = np.empty_like(r)
        self.evaluate(r, h, w, d)
        return d


@runtime_checkable
class Kernel(Protocol):
    name: str
    support_factor: float

    def support_radius(self, h: float) -> float: ...
    def evaluate(self, r: np.ndarray, h: float, w_out: np.ndarray, dwdr_out: np.ndarray) -> None: ...


# ---------------------------------------------------------------------------------------------
# the other kinds: base classes carry the kind tag; the methods are the contract
# ---------------------------------------------------------------------------------------------
class CorrectionBase(ModelBase):
    """Kernel / gradient correction (Bonet & Lok 1999; Kunz Eq. 13-16).

    ``apply(particles, pairs, fields)`` fills ``pairs.w_corr`` and ``pairs.grad_corr`` (the
    kernel and gradient every model reads) and returns the number of particles whose
    correction fell back to the uncorrected form.
    """

    kind = "correction"

    def apply(self, particles, pairs, fields) -> int:  # pragma: no cover - contract
        raise NotImplementedError


class SchemeBase(ModelBase):
    """A time-integration / projection scheme: advances the state by one step."""

    kind = "scheme"

    def setup(self, sim) -> None:
        pass

    def stages(self) -> list[str]:
        """Names of the stages this scheme runs each step (for the printed plan)."""
        return []

    def max_dt(self, sim) -> dict[str, float]:
        """Time-step limits this scheme imposes, by name (CFL, viscous, ...)."""
        return {}

    def advance(self, sim, dt: float) -> None:  # pragma: no cover - contract
        raise NotImplementedError

    def diagnostics(self, sim) -> dict[str, float]:
        """Scalars of the last step the scheme wants recorded (PPE iterations, residual, ...)."""
        return {}


class SurfaceTensionBase(ModelBase):
    """Surface tension between the wetting (w) and non-wetting (n) phase (Kunz Sect. 3.1.2).

    ``add_acceleration(sim, acc)`` adds the surface-tension acceleration of every real fluid
    particle to ``acc`` (n, 2) [m/s^2]; it is called inside the predictor (Eq. 20), after the
    pair cache and the ``requires`` fields of the current positions are computed.  The physical
    inputs come from the scene: ``sim.setup.sigma`` [N/m] (2D: per unit depth) and
    ``sim.setup.contact_angle`` [deg, through w].  ``max_dt(sim)`` returns the model's time-step
    limits (the capillary limit).  Conformance attributes (``porescale.testing``):
    ``laplace_tolerance`` (relative error of the Laplace jump the model promises on the kit's
    static drop) and ``conserves_momentum``.
    """

    kind = "surface_tension"
    scene_needs = ("two_phase",)
    laplace_tolerance: float = 0.05
    conserves_momentum: bool = False

    def add_acceleration(self, sim, acc: np.ndarray) -> None:  # pragma: no cover - contract
        raise NotImplementedError

    def max_dt(self, sim) -> dict[str, float]:
        return capillary_dt(sim)

    def diagnostics(self, sim) -> dict[str, float]:
        return {}


class ContactLineBase(ModelBase):
    """A force at the wns contact line (Kunz Eq. 12); only selected for scenes with walls."""

    kind = "contact_line"
    scene_needs = ("two_phase", "walls")

    def add_acceleration(self, sim, acc: np.ndarray) -> None:  # pragma: no cover - contract
        raise NotImplementedError

    def max_dt(self, sim) -> dict[str, float]:
        return {}

    def diagnostics(self, sim) -> dict[str, float]:
        return {}


def capillary_dt(sim) -> dict[str, float]:
    """Morris (2000) capillary limit dt <= 0.25 sqrt(rho_min h^3 / (2 pi sigma)) (MODELS-REFERENCE 6)."""
    import math

    sigma = float(getattr(sim.setup, "sigma", 0.0) or 0.0)
    p = sim.particles
    f = p.real_fluid_mask
    if sigma <= 0.0 or not f.any():
        return {}
    rho_min = float(np.min(p.density[f]))
    return {"capillary": 0.25 * math.sqrt(rho_min * sim.h ** 3 / (2.0 * math.pi * sigma))}


class PressureSolverBase(ModelBase):
    kind = "pressure_solver"

    def solve(self, matrix, rhs: np.ndarray, x0: np.ndarray | None = None):  # pragma: no cover
        raise NotImplementedError


class BoundaryBase(ModelBase):
    """A boundary handler (walls, open pressure boundaries).  Every hook is optional.

    The ISPH schemes call, each step:

    * ``before_pairs(sim)``: change the particle set before the neighbour search (remove outflow
      particles, insert inflow particles, refresh mirrored ghosts);
    * ``add_viscous(sim, acc)``: add the boundary's part of the viscous acceleration (e.g. the
      Morris no-slip wall with artificial wall velocities); the scheme's own viscous sum skips
      solid and ghost neighbours;
    * ``ppe_terms(sim, terms)``: contribute to the PPE (``porescale.projection.boundary_terms.PPETerms``: unknown
      mask, fixed pressures, ghost pairs, replacement rows);
    * ``after_solve(sim)``: after the pressure is known (e.g. set ghost pressures p_j' = 2 p_w - p_j);
    * ``after_move(sim)``: after the position update.
    """

    kind = "boundary"

    def setup(self, sim) -> None:
        pass

    def before_pairs(self, sim) -> None:
        pass

    def add_viscous(self, sim, acc: np.ndarray) -> None:
        pass

    def ppe_terms(self, sim, terms) -> None:
        pass

    def after_solve(self, sim) -> None:
        pass

    def after_move(self, sim) -> None:
        pass


class DimensionReductionBase(ModelBase):
    """A 2D dimension-reduction term (Kunz Sect. 4.2.1).

    ``add_acceleration(sim, acc)`` adds an explicit acceleration; ``implicit_damping(sim)``
    returns per-particle ``c_i`` [1/s] (or None) for a linear drag treated implicitly in the
    predictor: ``v* = (v + dt acc) / (1 + dt c)``.  ``curvature_offset(sim)`` returns a constant
    added to the interface curvature (Eq. 29-30), or 0.
    """

    kind = "dimension_reduction"

    def add_acceleration(self, sim, acc: np.ndarray) -> None:
        pass

    def implicit_damping(self, sim):
        return None

    def curvature_offset(self, sim) -> float:
        return 0.0


class ShiftingBase(ModelBase):
    """Particle shifting, applied by the ISPH schemes at the end of a step (Kunz Sect. 3.3).

    ``shift(sim, dt)`` moves ``sim.particles.position`` (fluid particles only) and corrects the
    fields it must (velocity by a Taylor expansion, Xu et al. 2009 Eq. 34).  The pair cache of
    the positions before the shift is current when it is called.
    """

    kind = "shifting"

    def shift(self, sim, dt: float) -> None:  # pragma: no cover - contract
        raise NotImplementedError


class SceneBase(ModelBase):
    """A scene builds the initial particles and knows its analytic reference, if any.

    * ``default_dx()``: the spacing used when the config gives none;
    * ``build(sim)`` returns an ``engine.SceneSetup`` (particles, box, periodicity, gravity, ...)
      using ``sim.dx`` and ``sim.h``;
    * ``diagnostics(sim)``: the scene's own scalars after each step (names in ``diagnostic_names``);
    * ``reference_errors(sim)``: error metrics against the scene's reference at the end of the
      run (an empty dict when it has none);
    * ``snapshot_fields(sim)``: extra per-particle arrays written with each snapshot.
    """

    kind = "scene"
    diagnostic_names: ClassVar[tuple[str, ...]] = ()

    def default_dx(self) -> float:  # pragma: no cover - contract
        raise NotImplementedError

    def build(self, sim):  # pragma: no cover - contract
        raise NotImplementedError

    def diagnostics(self, sim) -> dict[str, float]:
        return {}

    def reference_errors(self, sim) -> dict[str, float]:
        return {}

    def snapshot_fields(self, sim) -> dict[str, np.ndarray]:
        return {}


class DiagnosticBase(ModelBase):
    """A diagnostic computes named scalars from the state after a step."""

    kind = "diagnostic"

    def compute(self, sim) -> dict[str, float]:  # pragma: no cover - contract
        raise NotImplementedError


class ControllerBase(ModelBase):
    """A controller changes the inputs of a run between steps (e.g. the PI control of the inlet
    pressure in Kunz's quasistatic drainage, Sect. 4.2.3) or ends it when a condition is met.

    The engine calls, in this order each step: ``before_step(sim)`` (before the time step is
    chosen), the scheme's step, ``after_step(sim)`` (the new state is known; change inputs for the
    next step, or call ``sim.request_stop(reason)``), then the diagnostics, which include the
    controller's ``diagnostics(sim)``.  ``summary(sim)`` goes into ``summary.json`` under
    ``controllers``.  A controller must not change the particles' state; it changes boundary
    data or parameters only.
    """

    kind = "controller"

    def setup(self, sim) -> None:
        pass

    def before_step(self, sim) -> None:
        pass

    def after_step(self, sim) -> None:
        pass

    def diagnostics(self, sim) -> dict[str, float]:
        return {}

    def summary(self, sim) -> dict:
        return {}


#: kind -> (hook name, base class); the order is the order of ``porescale plugins``
KINDS: dict[str, tuple[str, type[ModelBase]]] = {
    "kernel": ("porescale_kernels", KernelBase),
    "correction": ("porescale_corrections", CorrectionBase),
    "scheme": ("porescale_schemes", SchemeBase),
    "pressure_solver": ("porescale_pressure_solvers", PressureSolverBase),
    "surface_tension": ("porescale_surface_tension_models", SurfaceTensionBase),
    "contact_line": ("porescale_contact_line_models", ContactLineBase),
    "boundary": ("porescale_boundaries", BoundaryBase),
    "dimension_reduction": ("porescale_dimension_reduction_terms", DimensionReductionBase),
    "shifting": ("porescale_shifting_models", ShiftingBase),
    "scene": ("porescale_scenes", SceneBase),
    "diagnostic": ("porescale_diagnostics", DiagnosticBase),
    "controller": ("porescale_controllers", ControllerBase),
}
