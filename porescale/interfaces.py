"""The plugin contract: base classes of every kind, what a plugin may read, what it may declare.

This module and ``porescale.hookspecs`` are the whole contract.  Every implementation is a small
class with

* ``name``: the name a config selects it by (unique across all installed packages);
* ``Params``: a pydantic model of its parameters (validated by name from the config);
* ``requires``: the shared per-particle fields it reads (``porescale.fields``), so the plan
  computes only what the selected models need;
* ``capabilities``: what it declares about itself (:class:`Capabilities`; the engine and the
  conformance kit decide by these, never by a model's name);
* the kind's methods below.  Every optional method has a no-op default; a plugin overrides what
  it does.  Methods receive ``sim``, the :class:`SimulationView` of the run: the only state a
  plugin may read (no private members, no other plugin's ``Params``).

Units are SI throughout (m, s, kg, Pa; 2D quantities per unit depth).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from pydantic import BaseModel, ConfigDict

#: version of this contract; a plugin package may check it (``porescale.PLUGIN_API``)
PLUGIN_API = 2


@dataclass(frozen=True)
class Capabilities:
    """What a model declares about itself, in one place (like scikit-learn's estimator tags).

    Each kind's base class sets its defaults; an implementation changes them with
    ``capabilities = SomeBase.capabilities.replace(field=value)``.  Fields that do not apply to a
    kind keep their defaults there.
    """

    #: every kind: what the scene must have for the model to run ("two_phase", "walls"); a
    #: selected model whose need the scene lacks is left out, with a note in the run log
    scene_needs: tuple[str, ...] = ()
    #: correction: whether it changes the kernel and gradient (False: ``none``; the plan omits it)
    corrects_kernel: bool = True
    #: boundary: it handles solid wall particles (a scene with walls needs one such boundary)
    handles_walls: bool = False
    #: boundary: it owns the scene's open planes and their pressures (``open_planes``,
    #: ``set_pressure``); controllers that drive an inlet need one
    open_boundary_pressures: bool = False
    #: boundary: the conformance channel the kit runs it in ("wall_channel", "open_channel",
    #: "none": no channel case applies; None: chosen from ``handles_walls``)
    conformance_case: str | None = None
    #: dimension reduction: it models the viscous drag of the top/bottom plates of a cell of
    #: depth ``cell_depth()`` (a scene with a depth needs one)
    plate_drag: bool = False
    #: surface tension: relative error of the Laplace jump it promises on the kit's static drop
    laplace_tolerance: float = 0.05
    #: surface tension: the kit checks that the interface force sums to zero
    conserves_momentum: bool = False
    #: surface tension: largest speed / (sigma / mu) on the kit's flat interface
    flat_interface_tolerance: float = 1e-6
    #: surface tension: the largest fluid density ratio at which the model was measured to give a
    #: usable Laplace jump (None: none declared); a run above it warns (porescale.preflight)
    density_ratio_max: float | None = None
    #: scene: what its geometry offers (``wall_distance``, ``velocity``, ``open_boundaries``,
    #: ``porous_region``, ``throats``); each named method is implemented when listed
    scene_provides: tuple[str, ...] = ()

    def replace(self, **changes) -> "Capabilities":
        return dataclasses.replace(self, **changes)


#: the scene properties a model may name in ``Capabilities.scene_needs``, with the note written
#: when the scene lacks it
SCENE_NEEDS: dict[str, str] = {"two_phase": "the scene has one fluid phase", "walls": "the scene has no walls"}
#: the geometry methods a scene may declare in ``Capabilities.scene_provides``
SCENE_PROVIDES = ("wall_distance", "velocity", "open_boundaries", "porous_region", "throats")


@dataclass
class OpenBoundary:
    """An open plane of a scene with a prescribed pressure (Kunz Sect. 3.4.2)."""

    name: str
    point: tuple[float, float]  # a point on the plane [m]
    normal: tuple[float, float]  # unit, pointing out of the fluid domain
    extent: tuple[float, float]  # lateral range of the opening along the tangent (-n_y, n_x) [m]
    pressure: float  # p_w [Pa]
    inflow: bool = False  # particles are inserted there


@dataclass
class SceneSetup:
    """What a scene's ``build`` returns."""

    particles: Any  # porescale.particles.ParticleSet
    box_lo: tuple[float, float]
    box_hi: tuple[float, float]
    periodic: tuple[bool, bool] = (False, False)
    gravity: tuple[float, float] = (0.0, 0.0)  # [m/s^2]
    requires: tuple[str, ...] = ()
    notes: list[str] = field(default_factory=list)
    #: surface tension sigma_wn [N/m] between the wetting and the non-wetting phase (0: none)
    sigma: float = 0.0
    #: static contact angle theta_0 through the wetting phase [deg] (None: no wetting walls)
    contact_angle: float | None = None


@dataclass
class SolveResult:
    """What a pressure solver returns."""

    x: np.ndarray
    iterations: int
    residual: float  # ||b - A x|| / ||b||
    converged: bool
    setup_time: float = 0.0  # [s]
    solve_time: float = 0.0  # [s]
    reused_hierarchy: bool = False  # an AMG hierarchy / factorisation of an earlier call was reused
    #: the solve missed its tolerance and was redone by the solver's fallback
    fallback: bool = False


@dataclass
class CheckFailure:
    """What a model's ``check(sim)`` returns when a quantity it watches is past its bound: the
    engine stops the run at that step with ``step S, t = T s: CAUSE: DETAIL; LABEL: PARTICLES``
    (``porescale.failures``)."""

    cause: str  # a few words, e.g. "density error past its bound"
    detail: str = ""  # the numbers and the bound
    particles: Any = ()  # rows of the worst particles in ``sim.particles``, the worst first (3 are named)
    values: Any = None  # the quantity of each row that makes it the worst, or None
    quantity: str = ""  # its name and unit, "name [unit]"
    label: str = "worst particles"


@runtime_checkable
class SimulationView(Protocol):
    """What a plugin may read of the run (``porescale.engine.Simulation`` implements it).

    State: ``particles`` (``porescale.particles.ParticleSet``), ``pairs`` (the pair cache of the
    current positions, aligned with a CSR neighbour list that includes the self pair: the pairs of
    particle i are ``ptr[i]:ptr[i+1]``, with ``idx`` the neighbour j, ``rij = r_i - r_j``, ``r``,
    ``w`` = W_ij, ``grad_w`` = grad_i W_ij, ``w_corr`` / ``grad_corr`` the corrected ones),
    ``fields`` (the shared fields of ``requires``, by name, plus ``v_star``
    [m/s] during a projection), ``dx``, ``h``, ``support_radius`` [m], ``dt`` [s] (the step being
    taken), ``t_end`` [s] (the configured end time), ``capillary_factor`` (the coefficient of the
    capillary time-step limit), ``time`` [s] and ``step_count`` (completed steps; at the start of a step), ``setup`` (:class:`SceneSetup`),
    ``scene`` (the scene model), ``pressure_offsets`` (per phase [Pa], see ``physical_pressure``),
    ``counters`` (``pair_updates``, ``correction_fallbacks``).
    Models: ``kernel``, ``correction``, ``scheme``, ``selected(kind)`` (every selected model of a
    kind, a list), ``open_boundary_handler`` (the boundary with ``open_boundary_pressures``, or
    None), ``registry`` (every installed model).
    The configured gradient: ``gradient`` (``pairs.grad_corr`` when the scheme uses the corrected
    gradient, else ``pairs.grad_w``) and ``viscous_regulariser`` (eta^2 [m^2] of the Morris
    viscous term).
    ``last_diagnostics``: the scalars of the last step (what the ``after_step`` hooks see).
    ``checks``: the bounds past which a model's ``check`` stops the run (the config's ``checks``
    section: ``density_error_max``, ``volume_drift_max``).
    Actions: ``update_pairs()``, ``move_fluid(displacement)``, ``wrap_periodic()``,
    ``request_stop(reason)``, ``physical_pressure()`` (the pressure with the per-phase offsets).
    """

    particles: Any
    pairs: Any
    fields: dict
    dx: float
    h: float
    support_radius: float
    dt: float
    t_end: float
    capillary_factor: float
    time: float
    step_count: int
    setup: SceneSetup
    scene: Any
    pressure_offsets: np.ndarray
    counters: dict
    last_diagnostics: dict
    checks: Any
    kernel: Any
    correction: Any
    scheme: Any
    registry: Any

    @property
    def gradient(self) -> np.ndarray: ...
    @property
    def viscous_regulariser(self) -> float: ...
    @property
    def open_boundary_handler(self) -> Any: ...
    def selected(self, kind: str) -> list: ...
    def physical_pressure(self) -> np.ndarray: ...
    def update_pairs(self) -> None: ...
    def move_fluid(self, displacement: np.ndarray, new_pairs: bool = True) -> None: ...
    def wrap_periodic(self) -> None: ...
    def request_stop(self, reason: str) -> None: ...


class NoParams(BaseModel):
    """Parameters of a model that has none."""

    model_config = ConfigDict(extra="forbid")


class ModelBase:
    """Common part of every plugin implementation.

    Every model may report time-step limits (``max_dt``, collected at the start of each step),
    scalars of the last step (``diagnostics``, collected after each step) and a failure of a
    bound it watches (``check``, after each step's state checks).
    """

    name: ClassVar[str] = ""
    kind: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel]] = NoParams
    requires: ClassVar[tuple[str, ...]] = ()
    capabilities: ClassVar[Capabilities] = Capabilities()

    def __init__(self, params: BaseModel | dict | None = None):
        if params is None:
            params = self.Params()
        elif isinstance(params, dict):
            params = self.Params(**params)
        self.params = params

    def max_dt(self, sim) -> dict[str, float]:
        """Time-step limits [s] by name ("cfl" is scaled by ``time.cfl``, every other limit
        carries its own coefficient)."""
        return {}

    def diagnostics(self, sim) -> dict[str, float]:
        """Named scalars of the last step, recorded in the run's diagnostics table."""
        return {}

    def check(self, sim) -> CheckFailure | None:
        """After each step's state checks: a :class:`CheckFailure` when a quantity the model
        watches is past its bound (``sim.checks``), which stops the run at that step; None while
        all is well (default)."""
        return None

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
    correction fell back to the uncorrected form.  ``gradient_over(particles, pairs, include,
    rows)`` is the same correction with the sums restricted to the neighbours in ``include`` (e.g.
    the fluid next to walls for the colour normal, Kunz Fig. 3b), needed only on the particles
    with ``rows`` (None: all; the other rows may be left zero); default: ``pairs.grad_corr``.
    """

    kind = "correction"

    def apply(self, particles, pairs, fields) -> int:  # pragma: no cover - contract
        raise NotImplementedError

    def gradient_over(self, particles, pairs, include: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        return pairs.grad_corr


class SchemeBase(ModelBase):
    """A time-integration / projection scheme: advances the state by one step.

    ``advance(sim, dt)`` moves the particles from t to t + dt; it leaves the pair cache of the
    new positions current (``sim.move_fluid`` / ``sim.update_pairs``) or states in its
    ``stages`` that the next step makes them.  ``uses_corrected_gradient`` tells the models
    which gradient ``sim.gradient`` is; ``viscous_regulariser(h)`` the eta^2 [m^2] of the Morris
    viscous term that boundaries must use for their wall part.  ``max_dt`` returns the scheme's
    own limits (CFL, viscous, body force); other models report theirs.
    """

    kind = "scheme"
    uses_corrected_gradient: bool = False

    def setup(self, sim) -> None:
        pass

    def stages(self) -> list[str]:
        """Names of the stages this scheme runs each step (for the printed plan)."""
        return []

    def viscous_regulariser(self, h: float) -> float:
        return 0.0

    def advance(self, sim, dt: float) -> None:  # pragma: no cover - contract
        raise NotImplementedError


class SurfaceTensionBase(ModelBase):
    """Surface tension between the wetting (w) and non-wetting (n) phase (Kunz Sect. 3.1.2).

    ``add_acceleration(sim, acc)`` adds the surface-tension acceleration of every real fluid
    particle to ``acc`` (n, 2) [m/s^2]; it is called inside the predictor (Eq. 20), after the
    pair cache and the ``requires`` fields of the current positions are computed.  The physical
    inputs come from the scene: ``sim.setup.sigma`` [N/m] (2D: per unit depth) and
    ``sim.setup.contact_angle`` [deg, through w].  ``max_dt(sim)``: the capillary limit;
    ``implicit_velocity(sim, v_star, dt)``: an implicit part of the force, applied to v*.
    Conformance: ``capabilities.laplace_tolerance``, ``conserves_momentum``,
    ``flat_interface_tolerance``.
    """

    kind = "surface_tension"
    capabilities = Capabilities(scene_needs=("two_phase",))

    def add_acceleration(self, sim, acc: np.ndarray) -> None:  # pragma: no cover - contract
        raise NotImplementedError

    def max_dt(self, sim) -> dict[str, float]:
        return capillary_dt(sim)

    def implicit_velocity(self, sim, v_star: np.ndarray, dt: float) -> None:
        """The implicit part of the surface force, if any: update the predicted velocity ``v_star``
        (n, 2) in place, after the explicit predictor and the implicit drag (default: nothing)."""

    def interface_curvature(self, sim) -> np.ndarray | None:
        """The curvature kappa [1/m] the model applies per particle at the current pairs (0 off the
        interface), for output; None when the model has no such field."""
        return None


class ContactLineBase(ModelBase):
    """A force at the wns contact line (Kunz Eq. 12); only selected for scenes with walls.

    ``contact_normals(sim)``: the corrected interface normal at the contact line (n, 2) that a
    surface-tension model may use in place of its own colour normal there, or None.
    """

    kind = "contact_line"
    capabilities = Capabilities(scene_needs=("two_phase", "walls"))

    def add_acceleration(self, sim, acc: np.ndarray) -> None:  # pragma: no cover - contract
        raise NotImplementedError

    def contact_normals(self, sim) -> np.ndarray | None:
        return None

    def contact_line_particles(self, sim) -> np.ndarray | None:
        """Bool per particle: where the last force evaluation acted (the wns line), for output;
        None when the model does not record it."""
        return None


def capillary_dt(sim) -> dict[str, float]:
    """Morris (2000) capillary limit dt <= C sqrt(rho_min h^3 / (2 pi sigma)) (MODELS-REFERENCE 6), with
    C = ``time.capillary_factor`` (Morris: 0.25)."""
    import math

    sigma = float(sim.setup.sigma or 0.0)
    p = sim.particles
    f = p.real_fluid_mask
    if sigma <= 0.0 or not f.any():
        return {}
    rho_min = float(np.min(p.density[f]))
    factor = float(sim.capillary_factor)
    return {"capillary": factor * math.sqrt(rho_min * sim.h ** 3 / (2.0 * math.pi * sigma))}


class PressureSolverBase(ModelBase):
    """A linear solver for the PPE: ``solve(matrix, rhs, x0, tol) -> SolveResult``.

    ``tol``: the relative residual this solve has to meet (None: the solver's own ``tolerance()``);
    a scheme asks for a looser one where the solution needs less (the density-invariance
    correction of ``dfdi``: ``density_tol``).  ``tolerance()``: the relative residual ||b - A x|| / ||b|| a converged solve meets (None: the
    solver is direct and promises round-off); ``reports_fallback()``: whether
    ``SolveResult.fallback`` can be True (a fallback solve is configured); the projection then
    records it as a diagnostic.
    """

    kind = "pressure_solver"

    def solve(self, matrix, rhs: np.ndarray, x0: np.ndarray | None = None,
              tol: float | None = None) -> SolveResult:  # pragma: no cover
        raise NotImplementedError

    def tolerance(self) -> float | None:
        return None

    def reports_fallback(self) -> bool:
        return False


class BoundaryBase(ModelBase):
    """A boundary handler (walls, open pressure boundaries).  Every hook is optional.

    The engine calls ``setup(sim)`` once, then, around every move of the particles
    (``sim.move_fluid``): ``after_move(sim)`` and ``before_pairs(sim)`` (remove outflow
    particles, insert inflow particles, refresh mirrored ghosts) before the neighbour search.
    The predictor calls ``add_viscous(sim, acc)`` (the boundary's part of the viscous
    acceleration; the predictor's own viscous sum skips solid neighbours, ghosts included).  The core
    projection (``porescale.projection``) calls, for each solve:

    * ``adjust_divergence(sim, velocity, div)``: how the boundary enters the Eq. 19 source;
    * ``ppe_terms(sim, terms)``: contribute to the PPE (``porescale.projection.PPETerms``:
      unknown mask, fixed pressures, ghost pairs, replacement rows);
    * ``after_solve(sim)``: after the pressure is known (e.g. ghost pressures p_j' = 2 p_w - p_j);
    * ``fill_ghosts_homogeneous(sim, values)``: ghost values of an auxiliary field with p_w = 0;
    * ``ghost_pressure_map(n)``: (a, b, theta, p_w) per particle, p_g = 2 p_w - (1 - theta) p_a -
      theta p_b for the boundary's ghosts (entries -1 elsewhere), or None; other boundaries read it
      through ``sim.selected("boundary")`` (a wall row next to an open plane).

    A boundary with ``capabilities.open_boundary_pressures`` owns the scene's open planes:
    ``open_planes()`` and ``set_pressure(name, value)`` (controllers change p_w between steps);
    ``open_plane_volumes()``: {plane name: (inserted, removed)} cumulative particle volumes [m^2];
    ``solved_at()``: (ident, position) of the real fluid particles where the last pressure was
    solved, or None.
    """

    kind = "boundary"

    def setup(self, sim) -> None:
        pass

    def before_pairs(self, sim) -> None:
        pass

    def after_move(self, sim) -> None:
        pass

    def add_viscous(self, sim, acc: np.ndarray) -> None:
        pass

    def adjust_divergence(self, sim, velocity: np.ndarray, div: np.ndarray) -> None:
        pass

    def ppe_terms(self, sim, terms) -> None:
        pass

    def after_solve(self, sim) -> None:
        pass

    def fill_ghosts_homogeneous(self, sim, values: np.ndarray) -> None:
        pass

    def ghost_pressure_map(self, n: int):
        return None

    def open_planes(self) -> list[OpenBoundary]:
        return []

    def plane(self, name: str) -> OpenBoundary:
        """The open plane called ``name``; a ConfigError lists the planes when there is none."""
        from porescale.errors import ConfigError

        for b in self.open_planes():
            if b.name == name:
                return b
        raise ConfigError([f"no open boundary {name!r}; the scene has: "
                           f"{', '.join(b.name for b in self.open_planes()) or 'none'}"])

    def set_pressure(self, name: str, value: float) -> None:
        """Prescribe p_w [Pa] of plane ``name`` from the next ghost refresh on."""
        self.plane(name).pressure = float(value)

    def open_plane_volumes(self) -> dict[str, tuple[float, float]]:
        return {}

    def solved_at(self):
        return None


def require_open_boundary_handler(sim, who: str):
    """``sim.open_boundary_handler``, or a ConfigError that says ``who`` needs one."""
    handler = sim.open_boundary_handler
    if handler is None:
        from porescale.errors import ConfigError

        raise ConfigError([f"{who} needs an open-boundary handler with set_pressure "
                           f"(e.g. models.boundaries: [..., mirrored_dirichlet])"])
    return handler


class DimensionReductionBase(ModelBase):
    """A 2D dimension-reduction term (Kunz Sect. 4.2.1).

    * ``add_acceleration(sim, acc)`` adds an explicit acceleration [m/s^2];
    * ``implicit_damping(sim)``: per-particle ``c_i`` [1/s] (or None) of a linear drag treated
      implicitly in the predictor, ``v* = (v + dt acc) / (1 + dt c)``; the projection that follows
      is not damped, so the split carries an O(c dt) error (MODELS-REFERENCE 11.1);
    * ``curvature_offset(sim)``: a constant added to the interface curvature [1/m] (Eq. 29-30);
    * ``phase_pressure_offsets(sigma)``: {phase: offset [Pa]} of the reduced pressure
      p' = p - offset[phase] the projection solves for (a constant jump between the phases);
    * ``pressure_jump(sigma)``: the capillary pressure [Pa] the term adds across an interface;
    * ``cell_depth()``: the depth a [m] of the cell the term models, or None;
    * ``plate_contact_angle()``: the static angle on the top/bottom plates [deg], or None.
    """

    kind = "dimension_reduction"

    def add_acceleration(self, sim, acc: np.ndarray) -> None:
        pass

    def implicit_damping(self, sim):
        return None

    def curvature_offset(self, sim) -> float:
        return 0.0

    def phase_pressure_offsets(self, sigma: float) -> dict[int, float]:
        return {}

    def pressure_jump(self, sigma: float) -> float:
        return 0.0

    def cell_depth(self) -> float | None:
        return None

    def plate_contact_angle(self) -> float | None:
        return None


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
    * ``build(sim)`` returns a :class:`SceneSetup` using ``sim.dx``, ``sim.h`` and
      ``sim.support_radius`` (the models are selected, ``sim.selected(kind)`` works);
    * ``diagnostics(sim)``: the scene's own scalars after each step (names in ``diagnostic_names``);
    * ``reference_errors(sim)``: error metrics against the scene's reference at the end of the
      run (an empty dict when it has none);
    * ``snapshot_fields(sim)``: extra per-particle arrays written with each snapshot;
    * ``summary(sim)``: extra entries of ``summary.json`` under ``scene_summary``.

    Geometry, each declared in ``capabilities.scene_provides`` when implemented:
    ``wall_distance(position) -> (d, n)`` (signed distance to the wall surface, positive in the
    fluid [m], and the unit wall normal into the fluid), ``velocity(position, t)`` (a prescribed
    velocity field [m/s]), ``open_boundaries(sim) -> list[OpenBoundary]``, ``porous_region()``
    (``(x_lo, x_hi)`` [m] of the porous part, where the interfacial areas are measured).
    ``validation_cases``: cases of ``porescale validate`` the scene contributes (mapping form of
    ``configs/validation/cases.yaml``).
    """

    kind = "scene"
    diagnostic_names: ClassVar[tuple[str, ...]] = ()
    validation_cases: ClassVar[tuple[dict, ...]] = ()

    def provides(self, what: str) -> bool:
        return what in self.capabilities.scene_provides

    def default_dx(self) -> float:  # pragma: no cover - contract
        raise NotImplementedError

    def build(self, sim):  # pragma: no cover - contract
        raise NotImplementedError

    def reference_errors(self, sim) -> dict[str, float]:
        return {}

    def snapshot_fields(self, sim) -> dict[str, np.ndarray]:
        return {}

    def summary(self, sim) -> dict:
        return {}

    def wall_distance(self, position: np.ndarray):  # pragma: no cover - declared by scene_provides
        raise NotImplementedError(f"scene {self.name!r} has no wall geometry")

    def velocity(self, position: np.ndarray, t: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError(f"scene {self.name!r} has no prescribed velocity")

    def open_boundaries(self, sim) -> list[OpenBoundary]:  # pragma: no cover
        raise NotImplementedError(f"scene {self.name!r} has no open boundaries")

    def porous_region(self):  # pragma: no cover
        raise NotImplementedError(f"scene {self.name!r} has no porous region")

    def throats(self, sim) -> dict | None:  # pragma: no cover
        """The throats in the current state: ``width`` [m], ``entry_pressure`` [Pa] and
        ``nonwetting_fraction`` arrays, one entry a throat (None: the geometry has none)."""
        raise NotImplementedError(f"scene {self.name!r} has no throats")


class DiagnosticBase(ModelBase):
    """A diagnostic computes named scalars from the state after a step (``compute``)."""

    kind = "diagnostic"

    def compute(self, sim) -> dict[str, float]:  # pragma: no cover - contract
        raise NotImplementedError

    def diagnostics(self, sim) -> dict[str, float]:
        return self.compute(sim)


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
