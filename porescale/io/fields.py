"""What a snapshot writes: the selectable per-particle fields of ``output.fields``.

Every snapshot holds the core fields ``position``, ``velocity``, ``pressure`` (the *physical*
pressure, ``sim.physical_pressure()``), ``phase`` and ``ident``.  ``output.fields`` selects the
others by name (the core names may be listed too; they are always written):

=====================  ========  ====================================================================
name                   units     what
=====================  ========  ====================================================================
``pressure_reduced``   Pa        the reduced pressure p' = p - offset[phase] the projection solves
                                 for; written only in runs with per-phase pressure offsets
                                 (``sim.pressure_offsets``, e.g. the vertical curvature term)
``ghost_of``           -         row (in this snapshot) of the real particle a ghost mirrors, -1 else
``density``            kg/m^3    particle density
``volume``             m^2       particle volume (an area per unit depth)
``viscosity``          Pa s      dynamic viscosity
``colour``             -         colour function: 0 wetting, 1 non-wetting, NaN on walls
``colour_normal``      1/m       n_wn = sum_j V_j (c_j - c_i) grad W_ij (Kunz Eq. 9), w -> n (n, 2)
``wall_normal``        -         unit wall normal at fluid particles next to a wall, else 0 (n, 2)
``curvature``          1/m       kappa = -div n^ of the surface-tension model (``csf``: its
                                 discretisation, contact-line normals and curvature offsets; 0 off
                                 the interface); without one, Morris' form on ``colour_normal``
``contact_line``       -         True where the contact-line force acts (``clf``: delta_wns > 0;
                                 another model: a non-zero acceleration); needs a contact-line model
``scene_fields``                 every field of the scene's ``snapshot_fields`` (e.g. ``vorticity``,
                                 ``u_exact``); each of them may also be named alone
``default``                      the default selection (``OutputConfig.fields``'s default:
                                 ``[..., pressure_reduced, ghost_of, scene_fields]``)
=====================  ========  ====================================================================

The interface fields are those of the current pair cache (``sim.fields``); one that no selected
model needs (a single-phase run asking for ``colour_normal``) is computed for the snapshot and
dropped again.  The contact-line marker evaluates the model's force at the snapshot (into a
scratch array): its rows are those of the current particles.

The scene's fields are only known once it is built, so names are checked when the output starts
(:func:`resolve_selection`, called by ``HDF5Output.porescale_start``): an unknown name is one
``output.fields: ...`` line listing the available ones (``porescale.errors.ConfigError``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable

import numpy as np

from porescale.io.format import CORE_FIELDS

log = logging.getLogger("porescale")

DEFAULT = "default"
SCENE_FIELDS = "scene_fields"


def default_selection() -> list[str]:
    """The default of ``output.fields`` (porescale.config.OutputConfig)."""
    from porescale.config import OutputConfig

    return list(OutputConfig.model_fields["fields"].default_factory())


# ---- the providers: sim -> array (n,) / (n, k), or None (not written in this snapshot) --------
def _pressure_reduced(sim):
    if not np.any(sim.pressure_offsets):
        return None
    return np.array(sim.particles.pressure, copy=True)


def _particle_array(name: str) -> Callable:
    def get(sim):
        return np.array(getattr(sim.particles, name), copy=True)

    return get


def _colour(sim):
    from porescale.particles import Phase

    phase = sim.particles.phase
    c = (phase == Phase.NONWETTING).astype(np.float64)
    c[phase == Phase.SOLID] = np.nan
    return c


def _pairs_current(sim) -> bool:
    pairs = sim.pairs
    return pairs is not None and pairs.ptr.shape[0] - 1 == sim.particles.count


def _pair_field(sim, name: str):
    """``sim.fields[name]`` of the current pairs; a field no model required is computed (with the
    dependencies that are missing) and removed again, so the run's own fields stay as they are."""
    import porescale.interface_fields  # noqa: F401 - registers the interface fields
    from porescale import fields as field_defs

    have = sim.fields.get(name)
    if have is not None and np.shape(have)[:1] == (sim.particles.count,):
        return np.array(have, copy=True)
    if not _pairs_current(sim):
        log.debug("snapshot field %s not written: no pair cache of the current particles", name)
        return None
    added = []
    try:
        for fdef in field_defs.resolve([name]):
            if fdef.name not in sim.fields and fdef.compute is not None:
                sim.fields[fdef.name] = fdef.compute(sim)
                added.append(fdef.name)
        return np.array(sim.fields[name], copy=True)
    finally:
        for key in added:
            sim.fields.pop(key, None)


def _colour_normal(sim):
    return _pair_field(sim, "colour_normal")


def _wall_normal(sim):
    return _pair_field(sim, "wall_normal")


def _curvature(sim):
    from porescale.interface_fields import MORRIS, curvature, unit_normals

    if not _pairs_current(sim):
        return None
    for st in sim.selected("surface_tension"):
        kappa = st.interface_curvature(sim)
        if kappa is not None:
            return kappa
    normal = _pair_field(sim, "colour_normal")
    p, pairs = sim.particles, sim.pairs
    valid = np.empty(p.count, dtype=np.bool_)
    unit = np.empty((p.count, 2))
    unit_normals(np.ascontiguousarray(normal), 0.01 / sim.h, valid, unit)
    kappa = np.empty(p.count)
    curvature(pairs.ptr, pairs.idx, pairs.rij, pairs.grad_w, pairs.w, p.volume, valid, unit, MORRIS, kappa)
    return kappa


def _contact_line(sim):
    p = sim.particles
    marker = np.zeros(p.count, dtype=np.bool_)
    if sim.setup.contact_angle is None or not _pairs_current(sim):
        return marker
    for cl in sim.selected("contact_line"):
        acc = np.zeros((p.count, 2))
        cl.add_acceleration(sim, acc)
        where = cl.contact_line_particles(sim)
        marker |= where if where is not None else np.any(acc != 0.0, axis=1)
    return marker


#: name -> provider of the selectable fields (besides the scene's)
PROVIDERS: dict[str, Callable] = {
    "pressure_reduced": _pressure_reduced,
    "ghost_of": _particle_array("ghost_of"),
    "density": _particle_array("density"),
    "volume": _particle_array("volume"),
    "viscosity": _particle_array("viscosity"),
    "colour": _colour,
    "colour_normal": _colour_normal,
    "wall_normal": _wall_normal,
    "curvature": _curvature,
    "contact_line": _contact_line,
}


def available_fields(sim) -> list[str]:
    """Every name ``output.fields`` may hold for this run (groups included)."""
    names = list(CORE_FIELDS) + list(PROVIDERS) + [SCENE_FIELDS, DEFAULT]
    names += [n for n in sim.scene.snapshot_fields(sim) if n not in names]
    return names


def resolve_selection(sim, names: Iterable[str] | None = None, what: str = "output.fields") -> list[str]:
    """The concrete extra-field names of the selection ``names`` (None: the default), in order,
    without duplicates and without the core fields (always written).  Raises
    ``porescale.errors.ConfigError`` (one line) for unknown names, naming the available ones."""
    from porescale.errors import ConfigError

    names = default_selection() if names is None else [str(n) for n in names]
    scene = list(sim.scene.snapshot_fields(sim))
    available = available_fields(sim)
    unknown = [n for n in names if n not in available]
    if unknown:
        raise ConfigError([f"{what}: unknown field{'s' if len(unknown) > 1 else ''} "
                           f"{', '.join(map(repr, unknown))}; available: {', '.join(available)}"])
    if "contact_line" in names and not sim.selected("contact_line"):
        raise ConfigError([f"{what}: 'contact_line' needs a contact-line model (models.contact_line); "
                           f"this run has none"])
    out: list[str] = []

    def add(name: str) -> None:
        if name in CORE_FIELDS or name in out:
            return
        out.append(name)

    for name in names:
        if name == DEFAULT:
            for d in resolve_selection(sim, default_selection(), what):
                add(d)
        elif name == SCENE_FIELDS:
            for s in scene:
                add(s)
        else:
            add(name)
    return out


def snapshot_fields(sim, selection: Iterable[str] | None = None) -> dict[str, np.ndarray]:
    """The extra per-particle arrays of a snapshot of ``sim`` (what ``RunWriter.write_snapshot``
    takes as ``extra``): the fields of ``selection`` (concrete names, see
    :func:`resolve_selection`; None: the run config's ``output.fields``, checked).  The core
    fields come from the ParticleSet, except ``pressure``, which is ``sim.physical_pressure()``."""
    names = resolve_selection(sim, sim.config.output.fields) if selection is None else list(selection)
    out: dict[str, np.ndarray] = {}
    scene = None
    for name in names:
        provider = PROVIDERS.get(name)
        if provider is not None:
            value = provider(sim)
        else:
            if scene is None:
                scene = dict(sim.scene.snapshot_fields(sim))
            value = scene.get(name)
        if value is not None:
            out[name] = np.asarray(value)
    return out


def check_finite(sim, extra: dict[str, np.ndarray]) -> None:
    """Stop the run (``SimulationError`` naming the step, the time, the field and its first bad
    particles) when an extra field of a snapshot holds a non-finite value.  In the fields of
    ``porescale.io.units.NAN_MARKED_FIELDS`` a NaN marks "not defined here" (``colour`` on walls,
    ...): only their infinities count."""
    from porescale.failures import simulation_failure
    from porescale.io.units import NAN_MARKED_FIELDS

    for name, value in extra.items():
        arr = np.asarray(value)
        if arr.dtype.kind not in "fc" or arr.shape[:1] != (sim.particles.count,):
            continue
        flat = arr.reshape(arr.shape[0], -1)
        bad = np.isinf(flat) if name in NAN_MARKED_FIELDS else ~np.isfinite(flat)
        rows = np.flatnonzero(bad.any(axis=1))
        if rows.size:
            shown = [float(flat[r][bad[r]][0]) for r in rows[:3]]
            raise simulation_failure(sim, f"non-finite {name}", f"{rows.size} of {sim.particles.count} particles "
                                     f"in the snapshot's field {name}", rows, shown, name, label="first particles")
