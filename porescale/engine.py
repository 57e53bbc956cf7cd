"""The time loop.  It knows no model by name: it asks the selected plugins what to do.

Once per run the engine builds the **plan** (which stages run, in which order, and who provides
each) from the scene and the selected models; nothing the scene does not need is in it.  The plan
is printed in the run log and stored in the HDF5 metadata.

Each step: lifecycle hook ``before_step`` -> time-step choice (the smallest of the limits the
scheme and models report, times the CFL factor, or the fixed ``time.dt``) -> ``scheme.advance``
(which calls ``sim.update_pairs()`` whenever it needs neighbours, pair cache, correction and the
required fields) -> periodic wrap and state checks -> diagnostics -> hook ``after_step`` -> output.
A non-finite state or an escaped particle stops the run with a ``SimulationError`` naming the
step, the time and the cause; the outputs written before remain readable.
"""

from __future__ import annotations

import contextlib
import json
import logging
import signal
import threading
import time as _time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from porescale import __version__
from porescale import fields as field_defs
from porescale import interface_fields as _interface_fields  # noqa: F401  (registers the two-phase fields)
from porescale.config import ResolvedConfig
from porescale import preflight
from porescale.errors import ConfigError, SimulationError
from porescale.failures import largest, simulation_failure
from porescale.interfaces import KINDS, SCENE_NEEDS, SceneSetup  # noqa: F401  (SceneSetup: the contract's)
from porescale.neighbours import build_neighbours
from porescale.pairs import PairCache

log = logging.getLogger("porescale")


@dataclass
class Stage:
    name: str
    provider: str
    detail: str = ""

    def as_dict(self) -> dict:
        return {"stage": self.name, "provider": self.provider, "detail": self.detail}



def _fill_new_attributes(restored, fresh) -> None:
    """Give a model restored from a checkpoint of an earlier porescale the attributes (and
    parameters) that this version added, with the values of the freshly built ``fresh`` of the same
    config: a parameter or a cache that the old pickle lacks takes its new default."""
    if type(restored) is not type(fresh):
        return
    for k, v in vars(fresh).items():
        vars(restored).setdefault(k, v)
    old_p, new_p = getattr(restored, "params", None), getattr(fresh, "params", None)
    if old_p is not None and type(old_p) is type(new_p) and hasattr(old_p, "__dict__"):
        for k, v in vars(new_p).items():
            vars(old_p).setdefault(k, v)

class Simulation:
    """One run: the state, the selected models, the plan, the loop."""

    def __init__(self, resolved: ResolvedConfig, registry=None, out_dir: str | Path | None = None,
                 observers: list | None = None):
        if registry is None:
            from porescale.registry import get_registry

            registry = get_registry()
        self.registry = registry
        self.resolved = resolved
        self.config = cfg = resolved.config
        self.pm = registry.pm
        for obs in observers or []:
            self.pm.register(obs)
        self._observers = list(observers or [])
        self.pm.hook.porescale_configure(config=resolved, registry=registry)

        self.out_dir = Path(out_dir or cfg.output.dir or Path("out") / cfg.scene.name)
        # models
        self.scene = registry.get("scene", cfg.scene.name)(resolved.scene_params)
        # every input checked before any work (size estimate, finite values, ...): one-line errors
        self.preflight_warnings: list[str] = preflight.check_config(resolved, registry, scene=self.scene)
        self.models: dict[str, object] = {}
        self.model_lists: dict[str, list] = {}
        for path, kind, name in cfg.selected_models():
            inst = registry.get(kind, name)(resolved.model_params[name])
            if path.endswith("]"):
                self.model_lists.setdefault(kind, []).append(inst)
            else:
                self.models[kind] = inst
        self.kernel = self.models["kernel"]
        self.correction = self.models["correction"]
        self.scheme = self.models["scheme"]
        self.diagnostics = self.model_lists.get("diagnostic", [])
        self.controllers = self.model_lists.get("controller", [])
        self._stop_reason: str | None = None

        # scene
        self.dx = cfg.resolution.dx or self.scene.default_dx()
        self.h = cfg.resolution.h_over_dx * self.dx
        self.support_radius = self.kernel.support_radius(self.h)
        try:
            self.setup: SceneSetup = self.scene.build(self)
        except MemoryError as exc:
            raise ConfigError([preflight.memory_error_line(resolved, exc, registry)]) from None
        self.particles = self.setup.particles
        preflight.check_built(self)
        self._leave_out_unneeded_models()
        self._setup_pressure_offsets()

        self.time = 0.0
        self.step_count = 0
        self.dt = 0.0
        self.dt_limits: dict[str, float] = {}
        self.dt_scaled: dict[str, float] = {}  # the limits of the last step as dt values (cfl scaled) [s]
        self.dt_limiting_steps: dict[str, int] = {}  # limit name ("fixed": time.dt) -> steps it set dt
        self._dt_which = "fixed"
        self._advancing = False  # inside scheme.advance
        self.last_good: LastGood | None = None  # the core fields before the step under way
        self.last_diagnostics: dict[str, float] = {}
        self.resumed_at: int | None = None  # the step a resumed run continues from
        self._signal: int | None = None
        self._dt_first: float | None = None
        self._dt_limit_first = np.inf
        self.nlist = None
        self.pairs: PairCache | None = None
        self.fields: dict[str, np.ndarray] = {}
        self.counters: dict[str, int] = {"correction_fallbacks": 0, "pair_updates": 0}
        self.timers: dict[str, float] = {}
        self.plan = self._build_plan()
        self._setup_boundaries()
        self.scheme.setup(self)
        for b in self.selected("boundary"):
            b.before_pairs(self)
        self.update_pairs()
        for c in self.controllers:
            c.setup(self)
        self.preflight_warnings += preflight.check_run(self)

    # ---- what plugins read (porescale.interfaces.SimulationView) ----------------------------
    def selected(self, kind: str) -> list:
        """Every selected model of ``kind`` (after the scene's needs left some out), in config order."""
        one = self.models.get(kind)
        return ([one] if one is not None else []) + list(self.model_lists.get(kind, []))

    @property
    def gradient(self) -> np.ndarray:
        """The configured gradient of the current pairs: corrected when the scheme uses it."""
        return self.pairs.grad_corr if self.scheme.uses_corrected_gradient else self.pairs.grad_w

    @property
    def t_end(self) -> float:
        """The configured end time [s]."""
        return float(self.config.time.t_end)

    @property
    def checks(self):
        """The bounds past which a model's ``check`` stops the run (the config's ``checks``)."""
        return self.config.checks

    @property
    def capillary_factor(self) -> float:
        """The configured coefficient of the capillary time-step limit (``time.capillary_factor``)."""
        return float(self.config.time.capillary_factor)

    @property
    def viscous_regulariser(self) -> float:
        """eta^2 [m^2] of the Morris viscous term (the scheme's)."""
        return float(self.scheme.viscous_regulariser(self.h))

    @property
    def open_boundary_handler(self):
        """The selected boundary that owns the open planes and their pressures, or None."""
        return next((b for b in self.selected("boundary") if b.capabilities.open_boundary_pressures), None)

    def _setup_boundaries(self) -> None:
        from porescale.errors import ConfigError
        from porescale.particles import Phase

        boundaries = self.selected("boundary")
        if np.any(self.particles.phase == Phase.SOLID) and not any(b.capabilities.handles_walls for b in boundaries):
            walls = [e.name for e in self.registry.entries("boundary") if e.cls.capabilities.handles_walls]
            raise ConfigError([f"models.boundaries: scene {self.scene.name!r} has wall particles; select a wall "
                               f"boundary (available: {', '.join(walls) or 'none'})"])
        for b in boundaries:
            b.setup(self)

    def move_fluid(self, displacement: np.ndarray, new_pairs: bool = True) -> None:
        """Move the real fluid particles by ``displacement`` (rows of the real fluid mask) and wrap
        the periodic directions; with ``new_pairs`` the boundaries then act (``after_move``,
        ``before_pairs``: outflow, inflow, ghosts) and the pairs of the new positions are made."""
        p = self.particles
        p.position[p.real_fluid_rows] += displacement
        self.wrap_periodic()
        if not new_pairs:
            return
        boundaries = self.selected("boundary")
        for b in boundaries:
            b.after_move(self)
        for b in boundaries:
            b.before_pairs(self)
        self.update_pairs()

    @property
    def stop_reason(self) -> str | None:
        """Why a controller ended the run (None while it runs on)."""
        return self._stop_reason

    def request_stop(self, reason: str) -> None:
        """Ask the loop to end after the current step (a controller's condition is met); the run
        ends with status ``stopped`` and the reason in the summary and the log."""
        if self._stop_reason is None:
            self._stop_reason = str(reason)
            log.info("stop requested: %s", reason)

    def _setup_pressure_offsets(self) -> None:
        """Per-phase offsets of the reduced pressure p' = p - offset[phase] that the scheme solves
        for (``phase_pressure_offsets(sigma)`` of the dimension-reduction terms, e.g. the vertical
        curvature as a pressure offset of the non-wetting phase).  The scene's initial pressure is
        physical; it is converted here."""
        from porescale.particles import Phase

        self.pressure_offsets = np.zeros(len(Phase))  # indexed by phase; 0 where none (always on solid)
        for d in self.selected("dimension_reduction"):
            for phase, value in d.phase_pressure_offsets(float(self.setup.sigma)).items():
                self.pressure_offsets[int(phase)] += float(value)
        if np.any(self.pressure_offsets):
            p = self.particles
            p.pressure[:] -= self.pressure_offsets[p.phase]
            note = ("reduced pressure p' = p - offset[phase] in the projection (offsets: " + ", ".join(
                f"{name} {self.pressure_offsets[i]:.6g} Pa" for i, name in ((0, "w"), (1, "n"))
                if self.pressure_offsets[i]) + "); snapshots: pressure is the physical pressure, pressure_reduced is p'")
            self.setup.notes.append(note)
            log.info(note)

    def physical_pressure(self) -> np.ndarray:
        """The pressure with the per-phase offsets added back (p itself when there are none)."""
        p = self.particles
        if not np.any(self.pressure_offsets):
            return p.pressure
        return p.pressure + self.pressure_offsets[p.phase]  # walls: offset 0, they extrapolate p'

    def _leave_out_unneeded_models(self) -> None:
        """Drop selected models the scene cannot use, each with a note in the run log and metadata.

        A model declares what it needs in ``capabilities.scene_needs`` ("two_phase": both fluid phases present
        at the start; "walls": solid particles): surface tension and the interface diagnostics need
        two phases, the contact line two phases and walls.  Single models and list entries
        (boundaries, diagnostics, ...) alike; the fields only they require then never enter the plan."""
        from porescale.particles import Phase

        phases = self.particles.phases_present()
        have = {"two_phase": Phase.WETTING in phases and Phase.NONWETTING in phases,
                "walls": Phase.SOLID in phases}

        def missing(m) -> str | None:
            for need in m.capabilities.scene_needs:
                if need not in SCENE_NEEDS:
                    raise ValueError(f"{m.kind} {m.name!r}: unknown scene_needs entry {need!r}; "
                                     f"known: {', '.join(SCENE_NEEDS)}")
                if not have[need]:
                    return SCENE_NEEDS[need]
            return None

        notes = []
        for kind in list(self.models):
            why = missing(self.models[kind])
            if why is not None:
                notes.append(f"{kind} {self.models.pop(kind).name!r} left out: {why}")
        for kind, ms in self.model_lists.items():
            keep = []
            for m in ms:
                why = missing(m)
                if why is None:
                    keep.append(m)
                else:
                    notes.append(f"{kind} {m.name!r} left out: {why}")
            ms[:] = keep  # in place: self.diagnostics is this list
        for note in notes:
            self.setup.notes.append(note)
            log.info(note)

    # ---- plan ---------------------------------------------------------------------------
    def _requirements(self) -> list[str]:
        req: list[str] = list(self.setup.requires) + list(self.scene.requires)
        for model in list(self.models.values()) + [m for ms in self.model_lists.values() for m in ms]:
            req += list(model.requires)
        out: list[str] = []
        for r in req:
            if r not in out:
                out.append(r)
        return out

    def _build_plan(self) -> list[Stage]:
        self._field_order = [f for f in field_defs.resolve(self._requirements()) if f.compute is not None]
        plan = [
            Stage("neighbours", "porescale.neighbours", f"cell list, radius {self.support_radius:.4g} m"),
            Stage("pair_cache", self.kernel.name, f"r_ij, W_ij, grad W_ij; h = {self.h:.4g} m"),
            Stage("kernel_correction", self.correction.name),
        ]
        if not self.correction.capabilities.corrects_kernel:
            plan.pop()
        plan += [Stage(f"field:{f.name}", "porescale.fields", f.description) for f in self._field_order]
        for name in self.scheme.stages():
            plan.append(Stage(name, self.scheme.name))
        for kind in KINDS:
            if kind in ("kernel", "correction", "scheme", "scene", "diagnostic"):
                continue
            inst = self.models.get(kind)
            for m in ([inst] if inst is not None else []) + self.model_lists.get(kind, []):
                plan.append(Stage(kind, m.name))
        plan.append(Stage("diagnostics", self.scene.name, ", ".join(self.scene.diagnostic_names)))
        for d in self.diagnostics:
            plan.append(Stage("diagnostics", d.name))
        return plan

    def plan_text(self) -> str:
        lines = ["plan:"]
        for i, s in enumerate(self.plan, 1):
            lines.append(f"  {i:2d}. {s.name:<20s} [{s.provider}]" + (f"  {s.detail}" if s.detail else ""))
        return "\n".join(lines)

    # ---- pairs and fields ---------------------------------------------------------------
    def update_pairs(self) -> None:
        """Neighbours -> pair cache -> kernel correction -> required fields, at current positions."""
        p = self.particles
        t0 = _time.perf_counter()
        # the previous list's and pair cache's buffers are reused also when particles were inserted
        # or removed (open planes): a fresh set beside the old one would double the pair memory
        try:
            self.nlist = build_neighbours(p.position, self.support_radius, self.setup.box_lo, self.setup.box_hi,
                                          self.setup.periodic, reuse=self.nlist)
        except ValueError:
            if not np.all(np.isfinite(p.position)):  # blown up inside a step: the failure names the particles
                self._check_finite(during_step=self._advancing)
            raise
        t1 = _time.perf_counter()
        if self.pairs is not None:
            self.fields = {}  # the previous pairs' fields (corrected gradients) go before the refill
            self.pairs.refill(p.position, self.nlist)  # reuses the buffers when the pairs fit
        else:
            self.pairs = PairCache.build(p.position, self.nlist, self.kernel, self.h, self.setup.box_lo,
                                         self.setup.box_hi, self.setup.periodic)
        t2 = _time.perf_counter()
        self.fields = {}
        n_fb = self.correction.apply(p, self.pairs, self.fields)
        self.counters["correction_fallbacks"] += int(n_fb)
        self.fields["n_correction_fallback"] = n_fb
        t3 = _time.perf_counter()
        for f in self._field_order:
            self.fields[f.name] = f.compute(self)
        t4 = _time.perf_counter()
        self.counters["pair_updates"] += 1
        for key, dt in (("neighbours", t1 - t0), ("pair_cache", t2 - t1), ("kernel_correction", t3 - t2),
                        ("fields", t4 - t3)):
            self.timers[key] = self.timers.get(key, 0.0) + dt

    # ---- time step ----------------------------------------------------------------------
    def choose_dt(self) -> float:
        cfg = self.config.time
        limits: dict[str, float] = {}
        for m in self.all_models():
            limits.update(m.max_dt(self))
        self.dt_limits = limits
        # the advective limit h / |v|max is scaled by the CFL number; every other limit comes
        # with its own coefficient from the scheme (viscous 0.125 h^2/nu, body 0.25 sqrt(h/g), ...)
        scaled = {k: (cfg.cfl * v if k == "cfl" else v) for k, v in limits.items()}
        self.dt_scaled = scaled
        dt_limit = min(scaled.values()) if scaled else np.inf
        if cfg.dt is not None:
            dt = cfg.dt
        elif limits:
            self.dt_limits = scaled
            dt = dt_limit
        else:
            raise SimulationError("no time-step limit is known: set time.dt", self.step_count, self.time, "no dt")
        if self.step_count == 0 or self._dt_first is None:
            self._dt_first = dt
            self._dt_limit_first = dt_limit
        which = min(scaled, key=scaled.get) if scaled else "fixed"
        if np.isfinite(dt) and dt < cfg.min_dt_ratio * self._dt_first:
            raise self._fastest_failure(
                "CFL breach", f"time step collapsed to {dt:.3g} s ({cfg.min_dt_ratio:g} of the first, "
                f"{self._dt_first:.3g} s; limiting: {which}) - the velocities have blown up")
        if cfg.dt is not None and np.isfinite(self._dt_limit_first) and (
                np.isnan(dt_limit) or dt_limit < cfg.min_dt_ratio * self._dt_limit_first):
            # a fixed time.dt hides the collapse of the limits: check the limits themselves
            raise self._fastest_failure(
                "CFL breach", f"the stable time step ({which}) collapsed to {dt_limit:.3g} s, "
                f"{cfg.min_dt_ratio:g} of its first value {self._dt_limit_first:.3g} s, under the fixed "
                f"time.dt = {dt:.3g} s - the velocities have blown up")
        if not (np.isfinite(dt) and dt > 0.0):
            lim = ", ".join(f"{k} = {v:.3g} s" for k, v in limits.items())
            raise self._fastest_failure("invalid time step", f"time step {dt} is not a positive number "
                                                             f"(limits: {lim})")
        self._dt_which = "fixed" if cfg.dt is not None else which
        rem = cfg.t_end - self.time
        if rem <= 1e-12 * cfg.t_end:
            return dt
        # reach t_end without a last step much shorter than the others: over the last ten steps
        # the remainder is split evenly (>= 0.9 of the limit).  A clipped step of a few percent
        # of dt showed up in the projection pressure, whose divergence part scales with
        # dt_previous / dt (Poiseuille at 16 across: 0.55 % of dp after a 1 % step; docs/validation.md)
        k = int(np.ceil(rem / dt * (1.0 - 1e-12)))
        return rem / k if k <= 10 else dt

    # ---- checks -------------------------------------------------------------------------
    def wrap_periodic(self) -> None:
        """Map the positions of the periodic directions back into the box."""
        pos = self.particles.position
        for d in range(2):
            if self.setup.periodic[d]:
                lo, hi = self.setup.box_lo[d], self.setup.box_hi[d]
                pos[:, d] = lo + np.mod(pos[:, d] - lo, hi - lo)

    def _wrap_and_check(self) -> None:
        lo = np.asarray(self.setup.box_lo)
        hi = np.asarray(self.setup.box_hi)
        self.wrap_periodic()
        pos = self.particles.position
        self._check_finite()
        margin = 2.0 * self.support_radius
        # how far each particle is outside the box plus the margin [m] (periodic directions: never)
        beyond = np.zeros(pos.shape[0])
        for d in range(2):
            if not self.setup.periodic[d]:
                beyond = np.maximum(beyond, np.maximum(lo[d] - margin - pos[:, d], pos[:, d] - hi[d] - margin))
        out = beyond > 0.0
        if np.any(out):
            rows = largest(beyond, among=out)
            raise simulation_failure(
                self, "particle escape", f"{int(out.sum())} particle(s) escaped the domain [{lo[0]:.6g}, {hi[0]:.6g}] x "
                f"[{lo[1]:.6g}, {hi[1]:.6g}] m by more than {margin:.3g} m", rows, beyond[rows],
                "distance outside [m]", label="escaped particles")

    #: the per-particle arrays of the state that must stay finite (what a snapshot writes of them)
    FINITE_FIELDS = ("position", "velocity", "pressure", "density", "volume", "viscosity")

    def _check_finite(self, during_step: bool = False) -> None:
        """``during_step``: found while the scheme advances, i.e. in step ``step_count + 1``."""
        p = self.particles
        for name in self.FINITE_FIELDS:
            arr = p.field(name)
            if not np.all(np.isfinite(arr)):
                bad = ~np.isfinite(arr).reshape(arr.shape[0], -1).all(axis=1)
                rows = np.flatnonzero(bad)
                values = arr[rows[:3]].reshape(min(rows.size, 3), -1)
                shown = [np.linalg.norm(v) if v.size > 1 else v[0] for v in values]
                quantity = {"position": "|x| [m]", "velocity": "|v| [m/s]", "pressure": "p [Pa]",
                            "density": "rho [kg/m^3]", "volume": "V [m^2]", "viscosity": "mu [Pa s]"}[name]
                raise simulation_failure(self, f"non-finite {name}", f"{rows.size} of {p.count} particles",
                                         rows, shown, quantity, label="first particles",
                                         step=self.step_count + 1 if during_step else None,
                                         time=self.time + self.dt if during_step else None)

    def _fastest_failure(self, cause: str, detail: str) -> SimulationError:
        """A failure of the time step, naming the fastest particles (|v| is what collapses dt)."""
        p = self.particles
        speed = np.hypot(p.velocity[:, 0], p.velocity[:, 1]) if p.count else np.zeros(0)
        rows = largest(speed, among=p.real_fluid_mask)
        return simulation_failure(self, cause, detail, rows, speed[rows], "|v| [m/s]", label="fastest particles")

    def _check_models(self) -> None:
        """Every selected model's ``check(sim)``: the first failure stops the run at this step."""
        for m in self.all_models():
            failure = m.check(self)
            if failure is not None:
                rows = np.asarray(failure.particles, dtype=np.int64).ravel()
                values = None if failure.values is None else np.asarray(failure.values, dtype=float).ravel()
                raise simulation_failure(self, failure.cause, failure.detail, rows, values, failure.quantity,
                                         label=failure.label)

    # ---- diagnostics --------------------------------------------------------------------
    def all_models(self) -> list:
        """Every selected model: the scheme first, then by kind in the contract's order
        (``porescale.interfaces.KINDS``), the scene among them."""
        out = [self.scheme]
        for kind in KINDS:
            if kind == "scheme":
                continue
            out += [self.scene] if kind == "scene" else self.selected(kind)
        return out

    def compute_diagnostics(self) -> dict[str, float]:
        """The scalars of the last step: dt, the particle count, the kernel-correction fallbacks, the
        time-step limits (``dt_<name>`` [s]: ``dt_cfl``, ``dt_viscous``, ``dt_capillary``, ...) and
        every model's ``diagnostics`` (the scheme's, the projection's included)."""
        values = {"dt": float(self.dt), "particles": float(self.particles.count),
                  "correction_fallbacks": float(self.fields.get("n_correction_fallback", 0))}
        # each time-step limit of the step as a dt [s] (cfl scaled by time.cfl); an infinite one
        # (no motion yet) is left out of the row
        values.update({f"dt_{k}": float(v) for k, v in self.dt_scaled.items() if np.isfinite(v)})
        for m in self.all_models():
            values.update(m.diagnostics(self))
        return values

    def check_finite(self) -> None:
        """Stop with a ``SimulationError`` (step, time, first bad particle) on a non-finite state."""
        self._check_finite()

    def close(self) -> None:
        """Unregister this run's observers (``run()`` does it at its end; a run driven by
        ``step()`` alone calls this when done)."""
        for obs in self._observers:
            if self.pm.is_registered(obs):
                self.pm.unregister(obs)

    # ---- checkpoint and restart ---------------------------------------------------------
    _ENGINE_STATE = ("time", "step_count", "dt", "dt_limits", "_dt_first", "_dt_limit_first", "counters", "timers",
                     "last_diagnostics", "dt_limiting_steps")

    def checkpoint_state(self) -> dict:
        """The run's state as one object graph (``porescale.checkpoint``)."""
        return {"particles": self.particles, "setup": self.setup, "scene": self.scene, "models": self.models,
                "model_lists": self.model_lists,
                "engine": {k: getattr(self, k) for k in self._ENGINE_STATE}}  # noqa: the engine's own fields

    def restore_state(self, state: dict) -> None:
        """Continue from ``checkpoint_state()`` of a run of the same config: the models and
        particles of the checkpoint replace the freshly built ones, and the pairs of the
        restored positions are made (the counters keep the checkpoint's values)."""
        fresh = [self.scene, *self.models.values(), *(m for ms in self.model_lists.values() for m in ms)]
        self.particles = state["particles"]
        self.setup = state["setup"]
        self.scene = state["scene"]
        self.models = state["models"]
        self.model_lists = state["model_lists"]
        restored = [self.scene, *self.models.values(), *(m for ms in self.model_lists.values() for m in ms)]
        for old, new in zip(restored, fresh):
            _fill_new_attributes(old, new)
        self.kernel = self.models["kernel"]
        self.correction = self.models["correction"]
        self.scheme = self.models["scheme"]
        self.diagnostics = self.model_lists.get("diagnostic", [])
        self.controllers = self.model_lists.get("controller", [])
        for k, v in state["engine"].items():
            setattr(self, k, v)
        counters, timers = dict(self.counters), dict(self.timers)
        self.nlist = self.pairs = None
        self.update_pairs()
        self.counters, self.timers = counters, timers
        self.resumed_at = self.step_count

    @classmethod
    def resume(cls, out_dir: str | Path, registry=None, overrides: list[str] | None = None,
               observers: list | None = None) -> "Simulation":
        """The run of ``out_dir`` rebuilt from its checkpoint, ready to ``run()`` on.  ``overrides``
        (``--set`` syntax) may change what does not alter the state, e.g. ``time.t_end``,
        ``time.max_steps`` or ``output.*``."""
        from porescale import checkpoint
        from porescale.config import apply_overrides, validate_config

        if registry is None:
            from porescale.registry import get_registry

            registry = get_registry()
        record = checkpoint.read(checkpoint.path_in(out_dir))
        raw = apply_overrides(record["config"], list(overrides or []))
        sim = cls(validate_config(raw, registry), registry, out_dir=out_dir, observers=observers)
        sim.restore_state(record["state"])
        return sim

    def write_checkpoint(self) -> None:
        """Write ``checkpoint.pkl`` in the output folder (the HDF5 output is flushed first, so the
        checkpoint never runs ahead of the file)."""
        from porescale import checkpoint

        t0 = _time.perf_counter()
        self.pm.hook.porescale_checkpoint(sim=self)
        checkpoint.write(self, checkpoint.path_in(self.out_dir))
        self.counters["checkpoints"] = self.counters.get("checkpoints", 0) + 1
        self.timers["checkpoint"] = self.timers.get("checkpoint", 0.0) + _time.perf_counter() - t0

    # ---- one step and the loop ----------------------------------------------------------
    def metadata(self) -> dict:
        from porescale.io import git_revision

        models = {kind: m.name for kind, m in self.models.items()}
        models.update({kind: [m.name for m in ms] for kind, ms in self.model_lists.items()})
        return {
            "porescale_version": __version__,
            "scene": self.scene.name,
            "models": models,
            "plugin_versions": self.registry.versions(),
            "plan": [s.as_dict() for s in self.plan],
            "git_revision": git_revision(Path(__file__).resolve().parent),
            "dx": self.dx,
            "h": self.h,
            "notes": list(self.setup.notes),
        }

    def step(self) -> dict[str, float]:
        """Advance the run by one time step and return its diagnostics.

        A copy of the state's core fields (:class:`LastGood`, ``last_good``) -> ``before_step``
        hooks and controllers -> ``dt`` (:meth:`choose_dt`) -> ``scheme.advance`` -> time and step
        count -> periodic wrap, finite-state and escape checks -> every model's ``check`` ->
        controllers' ``after_step`` -> diagnostics of every model -> ``after_step`` hooks (the
        observers: HDF5 output, progress) -> finite-state check.  A failed check raises
        ``SimulationError`` naming the step, the time, the cause and the worst particles
        (``porescale.failures``)."""
        if self.pairs is None:
            self.update_pairs()
        self.last_good = LastGood.keep(self, self.last_good)
        self.pm.hook.porescale_before_step(sim=self)
        for c in self.controllers:
            c.before_step(self)
        self.dt = self.choose_dt()
        self._advancing = True
        try:
            self.scheme.advance(self, self.dt)
        finally:
            self._advancing = False
        self.time += self.dt
        self.step_count += 1
        self._wrap_and_check()
        self._check_models()
        for c in self.controllers:
            c.after_step(self)
        diag = self.compute_diagnostics()
        for key, value in diag.items():
            if not np.isfinite(value):
                raise self._fastest_failure(f"non-finite {key}", f"diagnostic {key} is {value}")
        self.last_diagnostics = diag
        self.pm.hook.porescale_after_step(sim=self)
        self._check_finite()  # observers and controllers may have changed the state
        self.dt_limiting_steps[self._dt_which] = self.dt_limiting_steps.get(self._dt_which, 0) + 1
        return diag

    def finished(self) -> str | None:
        """Why the loop ends now ("finished": t_end reached, "max_steps", "stopped": a controller's
        request, "interrupted": SIGINT or SIGTERM), or None while it runs on."""
        cfg = self.config.time
        if self._signal is not None:
            return "interrupted"
        if self._stop_reason is not None:
            return "stopped"
        if self.time >= cfg.t_end * (1 - 1e-12):
            return "finished"
        if cfg.max_steps is not None and self.step_count >= cfg.max_steps:
            return "max_steps"
        return None

    def run(self, progress=None) -> dict:
        """The loop of :meth:`step` until :meth:`finished`, with the HDF5 output (``run.h5``) and
        ``progress`` (a ``porescale.progress.Progress``, optional) as lifecycle observers; writes
        a checkpoint every ``output.checkpoint_interval`` wall seconds (or ``checkpoint_every``
        steps) and when the run stops, then ``summary.json``, and returns the summary.

        SIGINT and SIGTERM (in the main thread) end the run after the current step with status
        ``interrupted``.  A failed step, or an I/O error while writing, raises its
        ``SimulationError`` after the summary is written; the outputs up to the last good step
        and the last checkpoint stay on disk.  A fresh run removes an earlier run's summary and
        checkpoint from the folder; a resumed one (:meth:`resume`) continues its ``run.h5``."""
        from porescale.logs import run_log

        with run_log(self.out_dir, append=self.resumed_at is not None, preamble=self.plan_text()):
            return self._run(progress)

    def _run(self, progress) -> dict:
        from porescale import checkpoint
        from porescale.io import write_summary
        from porescale.observers import HDF5Output, ProgressDisplay

        cfg = self.config
        self.out_dir.mkdir(parents=True, exist_ok=True)
        resumed = self.resumed_at is not None
        if not resumed:  # nothing of an earlier run in this folder stays beside this run's files
            for name in ("summary.json", checkpoint.NAME, checkpoint.NAME + ".tmp"):
                (self.out_dir / name).unlink(missing_ok=True)
        output = HDF5Output(self.out_dir / "run.h5", every=cfg.output.every, times=cfg.output.times,
                            diagnostics_buffer=cfg.output.diagnostics_buffer, resume_step=self.resumed_at)
        run_observers = [output] + ([ProgressDisplay(progress)] if progress is not None else [])
        wall0 = _time.perf_counter()
        status, failure = "finished", None
        for obs in run_observers:
            self.pm.register(obs)
        try:
            with _stop_on_signals(self):
                try:
                    if not resumed:
                        self.update_pairs()
                        self.dt_scaled = preflight.dt_limits(self)
                        self.last_diagnostics = self.compute_diagnostics()
                    self.pm.hook.porescale_start(sim=self)
                    last_checkpoint = _time.perf_counter()
                    every = cfg.output.checkpoint_every
                    while (reason := self.finished()) is None:
                        self.step()
                        now = _time.perf_counter()
                        if now - last_checkpoint >= cfg.output.checkpoint_interval or (
                                every is not None and self.step_count % every == 0):
                            self.write_checkpoint()
                            last_checkpoint = _time.perf_counter()
                    status = reason
                    self.write_checkpoint()  # the state the run stopped at: it can be continued
                except SimulationError as exc:
                    status, failure = "failed", exc
                except OSError as exc:  # disk full, file removed, permission lost
                    status, failure = "failed", _io_failure(self, exc)
            last_good = None
            if failure is not None and self.last_good is not None and failure.cause != "I/O error":
                try:  # the state before the failed step, as the file's last snapshot
                    last_good = output.write_last_good(self, self.last_good, failure.step)
                except (OSError, SimulationError) as exc:
                    log.error("%s: the last good state was not written (%s)", output.path, exc)
            wall = _time.perf_counter() - wall0
            summary = {
                "status": status,
                "failure": None if failure is None else _failure_entry(failure, last_good),
                "signal": self._signal,
                "resumed_from_step": self.resumed_at,
                "warnings": list(self.preflight_warnings),
                "scene": self.scene.name,
                "scene_summary": self.scene.summary(self) if failure is None else {},
                "wall_time_s": wall,
                "steps": self.step_count,
                "time": self.time,
                "particles": int(self.particles.count),
                "final_diagnostics": self.last_diagnostics,
                "reference_errors": self.scene.reference_errors(self) if failure is None else {},
                "plan": [s.as_dict() for s in self.plan],
                "stop_reason": self._stop_reason,
                "controllers": {c.name: c.summary(self) for c in self.controllers},
                "counters": dict(self.counters),
                "dt_limiting_steps": dict(self.dt_limiting_steps),
                "timers_s": dict(self.timers),
                "output": str(output.path),
            }
            try:
                write_summary(self.out_dir / "summary.json", summary)
            except OSError as exc:  # the run's own failure (a full disk) is what is reported
                log.debug("could not write %s: %s", self.out_dir / "summary.json", exc)
                if failure is None:
                    failure = _io_failure(self, exc)
            self.pm.hook.porescale_finish(sim=self, summary=summary)
        finally:
            output.close()
            for obs in run_observers + self._observers:
                if self.pm.is_registered(obs):
                    self.pm.unregister(obs)
        if failure is not None:
            raise failure
        return summary

    def snapshot_extras(self, selection=None) -> dict[str, np.ndarray]:
        """The extra per-particle fields of a snapshot (``output.fields``; porescale.io.fields); the
        snapshot's ``pressure`` is :meth:`physical_pressure`."""
        from porescale.io.fields import snapshot_fields

        return snapshot_fields(self, selection)


class LastGood:
    """The core fields of a snapshot (``position``, ``velocity``, the physical ``pressure``,
    ``phase``, ``ident``) at ``time`` and ``step``: the state before the step under way, kept by
    :meth:`Simulation.step` so that a failed run can write it (``HDF5Output.write_last_good``).
    Its buffers are reused from step to step while they are large enough."""

    __slots__ = ("time", "step", "count", "_data")

    def __init__(self):
        self.time = 0.0
        self.step = 0
        self.count = 0
        self._data: dict[str, np.ndarray] = {}

    @classmethod
    def keep(cls, sim: Simulation, previous: "LastGood | None" = None) -> "LastGood":
        """Copy ``sim``'s state into ``previous`` (or a new one) and return it."""
        out = previous if previous is not None else cls()
        p = sim.particles
        n = p.count
        sources = {"position": p.position, "velocity": p.velocity, "pressure": sim.physical_pressure(),
                   "phase": p.phase, "ident": p.ident}
        for name, src in sources.items():
            buf = out._data.get(name)
            if buf is None or buf.shape[0] < n:
                buf = out._data[name] = np.empty((max(n, 1) + n // 4,) + src.shape[1:], dtype=src.dtype)
            buf[:n] = src
        out.time, out.step, out.count = float(sim.time), int(sim.step_count), n
        return out

    def _field(self, name: str) -> np.ndarray:
        return self._data[name][: self.count]

    position = property(lambda self: self._field("position"))
    velocity = property(lambda self: self._field("velocity"))
    pressure = property(lambda self: self._field("pressure"))
    phase = property(lambda self: self._field("phase"))
    ident = property(lambda self: self._field("ident"))


def _failure_entry(failure: SimulationError, last_good: tuple[int, int] | None) -> dict:
    """The summary's failure entry: message, step, time, cause, the worst particles and where the
    last good state is in ``run.h5`` (snapshot index and step, or None when not written)."""
    return {"message": str(failure), "step": failure.step, "time": failure.time, "cause": failure.cause,
            "particles": list(getattr(failure, "particles", [])),
            "last_good_snapshot": None if last_good is None else last_good[0],
            "last_good_step": None if last_good is None else last_good[1]}


def _io_failure(sim: Simulation, exc: OSError) -> SimulationError:
    """The one-line failure of a run whose output could not be written."""
    what = exc.strerror if exc.strerror and exc.filename is None else str(exc)
    if exc.filename is not None:
        what = f"{Path(exc.filename).name}: {exc.strerror or exc}"
    return SimulationError(f"step {sim.step_count}, t = {sim.time:.6g} s: I/O error in {sim.out_dir}: {what}",
                           sim.step_count, sim.time, "I/O error")


@contextlib.contextmanager
def _stop_on_signals(sim: Simulation):
    """SIGINT and SIGTERM set ``sim``'s stop flag (the loop ends after the current step) while the
    run is in the main thread; the previous handlers come back afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if sim._signal is None:
            sim._signal = int(signum)
            log.info("%s: stopping after the current step (%d completed)", signal.Signals(signum).name, sim.step_count)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def summary_json(summary: dict) -> str:
    return json.dumps(summary, indent=2, sort_keys=True, default=float)
