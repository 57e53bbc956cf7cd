"""How a run that blows up says what went wrong first: one message with the step, the time, the
cause and the worst particles.

Every check that stops a run (the engine's non-finite, time-step and escape checks, the PPE of
``porescale.projection``, a model's ``check(sim)`` returning a ``porescale.interfaces.CheckFailure``)
builds its ``SimulationError`` with :func:`simulation_failure`, so that every failure reads alike::

    step 25, t = 0.0392699 s: non-finite velocity: 1 of 1257 particles; worst particles:
    #3 (id 3, w) at (0.0025, 0) m: |v| = nan m/s

(one line).  ``SimulationError.particles`` holds the same particles as dicts (``index``: the row
in the particle arrays at the failure, ``ident``, ``phase``: ``w`` / ``n`` / ``solid``, with
`` ghost`` for a mirrored ghost, ``position`` [m] or None when not finite, ``value`` or None),
which the run's ``summary.json`` records in its failure entry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from porescale.errors import SimulationError

#: how many particles a failure names at most
MAX_PARTICLES = 3

_PHASE_NAMES = {0: "w", 1: "n", 2: "solid"}


def phase_name(phase: int) -> str:
    """``w``, ``n`` or ``solid`` for a phase id (porescale.particles.Phase)."""
    return _PHASE_NAMES.get(int(phase), str(int(phase)))


def _finite_or_none(value) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def describe_particles(particles, rows: Sequence[int], values: Sequence[float] | None = None) -> list[dict]:
    """Up to :data:`MAX_PARTICLES` of ``rows`` (the worst first) as dicts: ``index``, ``ident``,
    ``phase``, ``position`` (a list [x, y] [m], or None when not finite) and ``value`` (the
    matching entry of ``values``, or None when not finite or not given).  Rows outside the live
    particles are left out."""
    out = []
    n = particles.count
    for k, row in enumerate(list(rows)[:MAX_PARTICLES]):
        row = int(row)
        if not 0 <= row < n:
            continue
        pos = np.asarray(particles.position[row], dtype=float)
        phase = phase_name(particles.phase[row])
        if int(particles.ghost_of[row]) >= 0:
            phase += " ghost"
        out.append({"index": row, "ident": int(particles.ident[row]), "phase": phase,
                    "position": [float(pos[0]), float(pos[1])] if np.all(np.isfinite(pos)) else None,
                    "value": None if values is None else _finite_or_none(values[k])})
    return out


def _number(v: float) -> str:
    return f"{v:.4g}"


def particles_text(described: list[dict], quantity: str = "", raw: Sequence[float] | None = None) -> str:
    """``#3 (id 3, w) at (0.0025, 0) m: |v| = 12.5 m/s; ...`` for :func:`describe_particles`'s
    dicts; ``quantity`` names the value (e.g. ``"|v| [m/s]"``: the text before `` [`` is the
    name, the bracket the unit); ``raw`` gives the values as computed (NaN and infinities shown)."""
    name, unit = quantity, ""
    if quantity.endswith("]") and " [" in quantity:
        name, unit = quantity[:-1].split(" [", 1)
    parts = []
    for k, d in enumerate(described):
        where = ("at (" + ", ".join(_number(c) for c in d["position"]) + ") m") if d["position"] is not None \
            else "at a non-finite position"
        text = f"#{d['index']} (id {d['ident']}, {d['phase']}) {where}"
        value = raw[k] if raw is not None and k < len(raw) else d["value"]
        if quantity and value is not None:
            text += f": {name} = {_number(float(value))}" + (f" {unit}" if unit and unit != "-" else "")
        parts.append(text)
    return "; ".join(parts)


def simulation_failure(sim, cause: str, detail: str = "", rows: Sequence[int] = (),
                       values: Sequence[float] | None = None, quantity: str = "", label: str = "worst particles",
                       step: int | None = None, time: float | None = None) -> SimulationError:
    """The ``SimulationError`` of a failed check: ``step S, t = T s: CAUSE: DETAIL; LABEL: PARTICLES``.

    ``rows``: particle rows, the worst first (at most :data:`MAX_PARTICLES` are named); ``values``:
    the quantity of each row that makes it the worst, named by ``quantity`` (``"name [unit]"``).
    ``step`` / ``time`` default to the run's ``step_count`` and ``time``."""
    step = sim.step_count if step is None else int(step)
    time = sim.time if time is None else float(time)
    rows = [int(r) for r in list(rows)[:MAX_PARTICLES]]
    raw = None if values is None else [float(v) for v in list(values)[:MAX_PARTICLES]]
    described = describe_particles(sim.particles, rows, raw)
    message = f"step {step}, t = {time:.6g} s: {cause}"
    if detail:
        message += f": {detail}"
    if described:
        message += f"; {label}: " + particles_text(described, quantity, raw)
    err = SimulationError(message, step, time, cause)
    err.particles = described
    return err


def largest(values: np.ndarray, k: int = MAX_PARTICLES, among: np.ndarray | None = None) -> np.ndarray:
    """Rows of the ``k`` largest ``values`` (largest first; NaN counts as largest), optionally only
    among the rows of the boolean mask ``among``."""
    v = np.asarray(values, dtype=float)
    rows = np.arange(v.shape[0]) if among is None else np.flatnonzero(among)
    if rows.size == 0:
        return rows
    key = np.where(np.isnan(v[rows]), np.inf, v[rows])
    if rows.size > k:
        part = np.argpartition(-key, k - 1)[:k]
    else:
        part = np.arange(rows.size)
    order = part[np.argsort(-key[part], kind="stable")]
    return rows[order]
