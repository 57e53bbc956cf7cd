"""Checks of a run before any work: every bad input is one ``ConfigError`` line naming the field.

Three moments, each with what it can see:

* :func:`check_output_dir` / :func:`check_output_file` - before anything is built: the output
  folder (or file) can be made and written (not an existing file, not under a file, not in a
  read-only place).  Nothing is created; a probe file is written in the nearest existing folder
  and removed.
* :func:`check_config` - after the config is validated, before the scene builds anything: the
  estimated particle count and memory (:func:`estimate_particles`) against the memory available.
* :func:`check_built` - right after ``scene.build``: a domain without fluid particles, a
  two-phase scene with a surface tension but no surface-tension model.
* :func:`check_run` - once the simulation is set up (pairs and fields at t = 0): a fixed
  ``time.dt`` against the stability limits of every model at t = 0, computed as
  ``Simulation.choose_dt`` does; ``time.allow_unstable_dt: true`` turns the error into a warning.
  ``check_run`` runs :func:`check_built` first and is idempotent (a second call on the same
  simulation returns the first call's warnings without checking again).

The ``check_*`` functions return warning lines (to log and to put into the summary) and raise
``ConfigError`` for an input that cannot give a meaningful run.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import weakref
from dataclasses import dataclass
from pathlib import Path

from porescale.errors import ConfigError

log = logging.getLogger("porescale")

#: memory a particle costs in a run, measured 12-19 kB for the drainage (docs/performance.md):
#: particle arrays, neighbour lists and pair cache (~ 40 pairs a particle), the PPE matrix and
#: its AMG hierarchy
BYTES_PER_PARTICLE = 20_000

#: scene parameters that set the resolution when ``resolution.dx`` is not given: particles (or
#: spacings) across the scene's reference length, dx = default_dx()
COUNT_PARAMS = ("particles_across", "particles_per_side", "particles_per_radius")

#: a fixed time.dt may exceed a limit by this relative margin (round-off of a dt written as the limit)
DT_TOLERANCE = 1e-9


# ---------------------------------------------------------------------------------------------
# output paths
# ---------------------------------------------------------------------------------------------
def _nearest_existing(path: Path) -> Path:
    anc = path
    while not (anc.exists() or anc.is_symlink()) and anc.parent != anc:
        anc = anc.parent
    return anc


def _probe_write(folder: Path) -> str | None:
    """None when a file can be created in ``folder``, else the reason."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".porescale-write-test-", dir=folder)
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    try:
        os.unlink(tmp)
    except OSError:
        pass
    return None


def check_output_dir(path: str | Path, name: str = "--out") -> Path:
    """The output folder ``path`` can be made (or exists as a folder) and written into; a
    ``ConfigError`` naming ``name`` (``--out``, ``output.dir``) otherwise.  Creates nothing."""
    p = Path(path)
    ap = p.absolute()
    if ap.is_symlink() and not ap.exists():
        raise ConfigError([f"{name}: {p} is a broken link"])
    if ap.exists() and not ap.is_dir():
        raise ConfigError([f"{name}: {p} exists and is a file, not a folder"])
    anc = _nearest_existing(ap)
    if not anc.is_dir():
        raise ConfigError([f"{name}: {p} is under {anc}, which is a file, not a folder"])
    why = _probe_write(anc)
    if why is not None:
        where = "" if anc == ap else f" (cannot create it in {anc})"
        raise ConfigError([f"{name}: {p} is not writable{where}: {why}"])
    return p


def check_output_file(path: str | Path, name: str) -> Path:
    """The file ``path`` can be written (its folder made): a ``ConfigError`` naming ``name`` otherwise."""
    p = Path(path)
    ap = p.absolute()
    if ap.is_dir():
        raise ConfigError([f"{name}: {p} is a folder, not a file"])
    if not p.name:
        raise ConfigError([f"{name}: {str(path)!r} names no file"])
    check_output_dir(ap.parent, name)
    if ap.exists():
        if not os.access(ap, os.W_OK):
            raise ConfigError([f"{name}: {p} exists and is not writable"])
    return p


# ---------------------------------------------------------------------------------------------
# size of a run before it is built
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Estimate:
    """The estimated size of a run: ``particles`` (about), ``bytes`` (at BYTES_PER_PARTICLE) and
    the config field that sets the resolution (``field``, its value ``value``, and the largest
    value, or smallest dx, that fits ``limit_for(memory)``)."""

    particles: float
    across: float          # particles across the scene's reference length
    length: float          # that length [m]
    field: str             # resolution.dx or scene.params.<count parameter>
    value: float

    @property
    def bytes(self) -> float:
        return self.particles * BYTES_PER_PARTICLE

    def limit_for(self, memory: float) -> float:
        """The value of ``field`` at which the estimate is ``memory`` bytes."""
        across = math.sqrt(max(memory, 0.0) / BYTES_PER_PARTICLE)
        if self.field == "resolution.dx":
            return self.length / across if across > 0 else math.inf
        return math.floor(across * self.value / self.across) if self.across > 0 else 0.0


def _length_params(params) -> list[float]:
    """The in-plane lengths [m] among a scene's parameters (their description says ``[m]``)."""
    out = []
    for fname, field in type(params).model_fields.items():
        desc = (field.description or "").lower()
        value = getattr(params, fname, None)
        if "[m]" in desc and "depth" not in fname and isinstance(value, (int, float)) and not isinstance(value, bool):
            if math.isfinite(value) and value > 0:
                out.append(float(value))
    return out


def estimate_particles(resolved, registry=None, scene=None) -> Estimate | None:
    """The particle count of a run from its config alone, before the scene builds anything.

    The count across the scene's reference length L: the scene's count parameter
    (``particles_across``, ``particles_per_side`` or ``particles_per_radius``; L = its value times
    ``default_dx()``) when ``resolution.dx`` is not given, else L / dx.  The count is that
    squared (a square of side L): within a factor ~3 for the built-in scenes (duct: 3x above,
    micro-models: 2-4x below, a disk: pi below), which is what a refusal at the memory limit
    needs.  A scene without a count parameter: L is its largest length parameter (``[m]`` in the
    description).  None when the scene gives no length at all."""
    cfg = resolved.config
    params = resolved.scene_params
    if scene is None:
        if registry is None:
            from porescale.registry import get_registry

            registry = get_registry()
        scene = registry.get("scene", cfg.scene.name)(params)
    count_param = next((n for n in COUNT_PARAMS if n in type(params).model_fields), None)
    dx = cfg.resolution.dx
    if count_param is not None:
        try:
            dx_default = float(scene.default_dx())
        except ConfigError:
            raise
        except Exception:  # noqa: BLE001 - the build will report it
            return None
        count = float(getattr(params, count_param))
        length = dx_default * count
    else:
        lengths = _length_params(params)
        if not lengths or dx is None:
            return None
        length = max(lengths)
        count = math.nan
    if dx is None:
        across, field, value = count, f"scene.params.{count_param}", count
    else:
        across, field, value = length / dx, "resolution.dx", dx
    if not (math.isfinite(across) and across > 0):
        return None
    return Estimate(across * across, across, length, field, value)


def available_memory() -> int | None:
    """Bytes of memory this process can still use: /proc/meminfo MemAvailable, the cgroup limit
    (v2 memory.max - memory.current, v1 limit_in_bytes - usage_in_bytes) when lower; None when
    unknown."""
    candidates = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                candidates.append(int(line.split()[1]) * 1024)
                break
    except (OSError, ValueError, IndexError):
        pass
    if not candidates:
        try:
            candidates.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"))
        except (ValueError, OSError, AttributeError):
            pass
    for limit_f, usage_f in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                             ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                              "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            limit = Path(limit_f).read_text().strip()
            if limit != "max" and int(limit) < 2 ** 60:
                candidates.append(int(limit) - int(Path(usage_f).read_text().strip()))
        except (OSError, ValueError):
            pass
    return max(min(candidates), 0) if candidates else None


def _gib(b: float) -> str:
    return f"{b / 2 ** 30:.3g} GiB"


def check_config(resolved, registry=None, scene=None, memory: int | None = None) -> list[str]:
    """Checks of a validated config before the scene builds anything: the estimated memory of the
    run (:func:`estimate_particles` at BYTES_PER_PARTICLE) against ``memory`` (default:
    :func:`available_memory`).  Raises ``ConfigError`` naming the resolution field when it does
    not fit; returns a warning when it takes more than half of it."""
    est = estimate_particles(resolved, registry, scene)
    if est is None:
        return []
    if memory is None:
        memory = available_memory()
    if memory is None:
        return []
    value = f"{est.value:g}" + (" m" if est.field == "resolution.dx" else "")
    if est.bytes > memory:
        lim = est.limit_for(memory)
        fix = (f"a dx of at least {lim:.3g} m" if est.field == "resolution.dx" else f"at most {lim:.0f}")
        raise ConfigError([f"{est.field}: {value} gives about {est.particles:.3g} particles ({est.across:.0f} across "
                           f"{est.length:.4g} m), about {_gib(est.bytes)} at ~{BYTES_PER_PARTICLE // 1000} kB a "
                           f"particle, more than the {_gib(memory)} of memory available; use {fix}"])
    if est.bytes > 0.5 * memory:
        return [f"{est.field}: {value} gives about {est.particles:.3g} particles, about {_gib(est.bytes)}: more than "
                f"half the {_gib(memory)} of memory available"]
    return []


def memory_error_line(resolved, exc: BaseException, registry=None) -> str:
    """One line for a ``MemoryError`` while a scene is built, naming the resolution field."""
    field = "resolution.dx"
    try:
        est = estimate_particles(resolved, registry)
        if est is not None:
            field = est.field
    except Exception:  # noqa: BLE001 - the line is what matters here
        pass
    detail = " ".join(str(exc).split())
    return (f"{field}: out of memory while building the scene{(' (' + detail + ')') if detail else ''}: "
            f"use a coarser resolution")


# ---------------------------------------------------------------------------------------------
# the built scene and the state at t = 0
# ---------------------------------------------------------------------------------------------
def check_built(sim) -> list[str]:
    """Right after ``scene.build``: the scene has fluid particles; a scene with both fluid phases
    and a surface tension sigma > 0 has a surface-tension model selected."""
    import numpy as np

    from porescale.particles import Phase

    cfg = sim.config
    p = sim.particles
    n_fluid = int(np.count_nonzero(p.real_fluid_mask)) if p.count else 0
    if n_fluid == 0:
        dx = cfg.resolution.dx
        which = f"{dx:g} m" if dx is not None else f"the scene's default {sim.dx:g} m"
        raise ConfigError([f"resolution.dx: {which} gives 0 fluid particles in scene {sim.scene.name!r} "
                           f"({p.count} particles in all): the spacing is coarser than the fluid region; "
                           f"use a smaller dx"])
    phases = p.phases_present()
    sigma = float(sim.setup.sigma or 0.0)
    if (Phase.WETTING in phases and Phase.NONWETTING in phases and sigma > 0.0
            and not sim.selected("surface_tension")):
        installed = sim.registry.names("surface_tension")
        raise ConfigError([f"models.surface_tension: scene {sim.scene.name!r} has both fluid phases and a surface "
                           f"tension sigma = {sigma:g} N/m, but no surface-tension model is selected (installed: "
                           f"{', '.join(installed) or 'none'})"])
    return []


def dt_limits(sim) -> dict[str, float]:
    """The stability limits [s] at the current state, as ``Simulation.choose_dt`` takes them: every
    model's ``max_dt(sim)``, "cfl" scaled by ``time.cfl``."""
    limits: dict[str, float] = {}
    for m in sim.all_models():
        limits.update(m.max_dt(sim))
    cfl = sim.config.time.cfl
    return {k: float(cfl * v if k == "cfl" else v) for k, v in limits.items()}


_CHECKED: "weakref.WeakKeyDictionary[object, list[str]]" = weakref.WeakKeyDictionary()


def check_run(sim) -> list[str]:
    """Once the simulation is set up (pairs and fields at t = 0, before the first step):
    :func:`check_built`, then ``time.dt`` against the stability limits at t = 0.

    A fixed ``time.dt`` above a limit is a ``ConfigError`` naming ``time.dt`` and the limit it
    breaks (name and value), unless ``time.allow_unstable_dt: true``: then the same text is a
    warning, logged and returned (for the summary).  Without a fixed dt, limits that give no
    finite positive step are an error naming ``time.dt``.  Idempotent per simulation."""
    if sim in _CHECKED:
        return list(_CHECKED[sim])
    warnings = list(check_built(sim))
    tcfg = sim.config.time
    scaled = dt_limits(sim)
    finite = {k: v for k, v in scaled.items() if math.isfinite(v)}
    shown = ", ".join(f"{k} {v:.3g} s" for k, v in sorted(scaled.items(), key=lambda kv: kv[1]))
    if tcfg.dt is None:
        if not finite or not min(finite.values()) > 0.0:
            raise ConfigError([f"time.dt: the models give no finite positive time-step limit at t = 0 "
                               f"({shown or 'no limits'}): set time.dt"])
    else:
        broken = {k: v for k, v in finite.items() if tcfg.dt > v * (1.0 + DT_TOLERANCE)}
        if broken:
            name, limit = min(broken.items(), key=lambda kv: kv[1])
            scale = f" (time.cfl {tcfg.cfl:g} x h / |v|max)" if name == "cfl" else ""
            text = (f"time.dt: {tcfg.dt:g} s exceeds the stability limit {name} = {limit:.3g} s{scale} at t = 0 by "
                    f"{tcfg.dt / limit:.3g}x (limits: {shown})")
            if not tcfg.allow_unstable_dt:
                raise ConfigError([text + "; leave time.dt out to follow the limits, or set "
                                          "time.allow_unstable_dt: true to run anyway"])
            text += "; running anyway (time.allow_unstable_dt: true)"
            log.warning(text)
            warnings.append(text)
    warnings += _outside_measured_range(sim)
    _CHECKED[sim] = list(warnings)
    return warnings


#: the largest fluid density ratio next to walls at which the two-phase models were measured
#: stable with any viscosity ratio (docs/stability.md, "Two fluids of very different density next to walls")
WALL_DENSITY_RATIO = 2.0


def _outside_measured_range(sim) -> list[str]:
    """Warnings (logged, and in the summary) for a scene outside the measured range of the two-phase
    models: a fluid density ratio above a surface-tension model's ``density_ratio_max``, and surface
    tension with walls at a density ratio above ``WALL_DENSITY_RATIO``."""
    import numpy as np

    from porescale.particles import Phase

    p = sim.particles
    fluid = p.real_fluid_mask
    if not (sim.setup.sigma and fluid.any()):
        return []
    rho = p.density[fluid]
    ratio = float(rho.max() / rho.min())
    out = []
    for m in sim.selected("surface_tension"):
        limit = m.capabilities.density_ratio_max
        if limit is not None and ratio > limit * (1.0 + 1e-9):
            text = (f"surface tension {m.name!r} at a fluid density ratio {ratio:.3g}: outside the range it was "
                    f"measured usable in (ratio <= {limit:g}; docs/stability.md)")
            log.warning(text)
            out.append(text)
    if ratio <= WALL_DENSITY_RATIO or not np.any(p.phase[:p.count] == Phase.SOLID):
        return out
    text = (f"two fluids of density ratio {ratio:.3g} with surface tension next to walls: outside the measured "
            f"stable range (ratio <= {WALL_DENSITY_RATIO:g}; at 10 stable only with equal viscosities, at 10-1000 "
            f"with a viscosity ratio of 100 the wall drop fails within 75 steps; docs/stability.md)")
    log.warning(text)
    return out + [text]
