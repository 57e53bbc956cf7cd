"""Particle storage: a structure of arrays with a capacity and a live count.

Open boundaries add and remove particles during a run, so every array is allocated with
``capacity`` rows and only the first ``count`` rows are live.  The public accessors
(``position``, ``velocity``, ...) return views of the live rows; writing into them writes the
storage.  Removal compacts the live rows (order is not preserved, which is fine: the neighbour
search sorts particles anyway).

Phase ids follow the colour convention of MODELS-REFERENCE.md section 0: wetting w = 0,
non-wetting n = 1 (so the colour function c_i is the phase id for fluid particles), solid = 2.
Kunz et al. (2015) give every particle the same volume V_0 = dx^2 and a constant density per
phase, rho_i = m_i / V_0 (text after Eq. 5); the per-particle ``volume`` array keeps that
general.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class Phase(IntEnum):
    """Particle phase ids (the colour of a fluid particle is its phase id)."""

    WETTING = 0
    NONWETTING = 1
    SOLID = 2


_SOLID = np.int8(Phase.SOLID)  # compared with the int8 phase array without the enum's overhead

#: name -> (trailing shape, dtype) of every per-particle array
FIELDS: dict[str, tuple[tuple[int, ...], type]] = {
    "position": ((2,), np.float64),
    "velocity": ((2,), np.float64),
    "pressure": ((), np.float64),
    "phase": ((), np.int8),
    "volume": ((), np.float64),
    "density": ((), np.float64),
    "viscosity": ((), np.float64),
    "ident": ((), np.int64),
    "ghost_of": ((), np.int64),
}


class ParticleSet:
    """Structure-of-arrays particle storage with ``capacity`` rows, ``count`` of them live.

    ``density`` and ``viscosity`` are per particle, filled from the per-phase material
    properties (``phase_density[phase]``); solid particles carry the values of the fluid they
    interact with where a model needs one, so theirs are informational.
    """

    def __init__(self, capacity: int):
        if capacity < 0:
            raise ValueError("capacity must be >= 0")
        self._capacity = int(capacity)
        self._count = 0
        self._next_ident = 0
        self._data: dict[str, np.ndarray] = {
            name: np.zeros((self._capacity,) + shape, dtype=dtype)
            for name, (shape, dtype) in FIELDS.items()
        }

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        position: np.ndarray,
        phase: np.ndarray,
        volume: float | np.ndarray,
        phase_density: dict[int, float] | None = None,
        phase_viscosity: dict[int, float] | None = None,
        velocity: np.ndarray | None = None,
        capacity: int | None = None,
    ) -> "ParticleSet":
        position = np.asarray(position, dtype=np.float64)
        n = position.shape[0]
        ps = cls(capacity if capacity is not None else n)
        ps.add(position, phase, volume, phase_density, phase_viscosity, velocity)
        return ps

    def add(
        self,
        position: np.ndarray,
        phase: np.ndarray | int,
        volume: float | np.ndarray,
        phase_density: dict[int, float] | None = None,
        phase_viscosity: dict[int, float] | None = None,
        velocity: np.ndarray | None = None,
    ) -> slice:
        """Append particles; returns the slice of their rows.  Grows the capacity if needed."""
        position = np.asarray(position, dtype=np.float64).reshape(-1, 2)
        k = position.shape[0]
        if self._count + k > self._capacity:
            self.reserve(max(2 * self._capacity, self._count + k))
        s = slice(self._count, self._count + k)
        d = self._data
        d["position"][s] = position
        d["velocity"][s] = 0.0 if velocity is None else velocity
        d["pressure"][s] = 0.0
        ph = np.broadcast_to(np.asarray(phase, dtype=np.int8), (k,))
        d["phase"][s] = ph
        d["volume"][s] = volume
        for key, table in (("density", phase_density), ("viscosity", phase_viscosity)):
            if table is None:
                d[key][s] = 0.0
            else:
                lut = np.zeros(3)
                for p, value in table.items():
                    lut[int(p)] = value
                d[key][s] = lut[ph]
        d["ghost_of"][s] = -1
        for name in d.keys() - FIELDS.keys():  # model-owned fields start at zero
            d[name][s] = 0
        d["ident"][s] = np.arange(self._next_ident, self._next_ident + k)
        self._next_ident += k
        self._count += k
        return s

    def ensure_field(self, name: str, shape: tuple[int, ...] = (), dtype=np.float64) -> np.ndarray:
        """Add a per-particle array owned by a model (zeros for the live rows) unless it exists;
        it is kept through ``add``, ``remove`` and ``reserve`` like the built-in
        fields.  Returns the view of the live rows."""
        if name not in self._data:
            self._data[name] = np.zeros((self._capacity,) + tuple(shape), dtype=dtype)
        return self.field(name)

    def reserve(self, capacity: int) -> None:
        """Grow the storage to at least ``capacity`` rows (live rows are kept)."""
        if capacity <= self._capacity:
            return
        for name, arr in self._data.items():
            new = np.zeros((capacity,) + arr.shape[1:], dtype=arr.dtype)
            new[: self._count] = arr[: self._count]
            self._data[name] = new
        self._capacity = int(capacity)

    def remove(self, mask: np.ndarray) -> int:
        """Remove the live particles where ``mask`` is True; returns how many were removed."""
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (self._count,):
            raise ValueError("mask must have one entry per live particle")
        gone = np.flatnonzero(mask)
        if gone.size == 0:
            return 0
        # rows before the first removed one stay where they are: move only the tail (the ghosts of
        # the open boundaries, removed every step, are the last rows: nothing moves then)
        first = int(gone[0])
        keep = first + np.flatnonzero(~mask[first:])
        n_keep = self._count - gone.size
        if keep.size:
            for arr in self._data.values():
                arr[first:n_keep] = arr[keep]
        removed = gone.size
        self._count = n_keep
        return removed

    # ---- access -------------------------------------------------------------------------
    @property
    def capacity(self) -> int:
        return self._capacity

    @property
    def count(self) -> int:
        return self._count

    def __len__(self) -> int:
        return self._count

    def field(self, name: str) -> np.ndarray:
        """View of the live rows of the named field."""
        return self._data[name][: self._count]

    position = property(lambda self: self.field("position"))
    velocity = property(lambda self: self.field("velocity"))
    pressure = property(lambda self: self.field("pressure"))
    phase = property(lambda self: self.field("phase"))
    volume = property(lambda self: self.field("volume"))
    density = property(lambda self: self.field("density"))
    viscosity = property(lambda self: self.field("viscosity"))
    ident = property(lambda self: self.field("ident"))
    ghost_of = property(lambda self: self.field("ghost_of"))

    @property
    def is_ghost(self) -> np.ndarray:
        """Mirrored ghost particles of open boundaries (``ghost_of`` = index of the real particle)."""
        return self.ghost_of >= 0

    @property
    def real_fluid_mask(self) -> np.ndarray:
        """Fluid particles that are not ghosts: the ones that are integrated in time."""
        n = self._count
        return (self._data["phase"][:n] != _SOLID) & (self._data["ghost_of"][:n] < 0)

    @property
    def real_fluid_rows(self) -> np.ndarray | slice:
        """``real_fluid_mask``, or ``slice(0, count)`` when every particle is real fluid: indexing
        with it then gives views instead of copies (the same values)."""
        mask = self.real_fluid_mask
        return slice(0, self._count) if mask.all() else mask

    @property
    def fluid_mask(self) -> np.ndarray:
        return self._data["phase"][: self._count] != _SOLID

    def phases_present(self) -> set[Phase]:
        return {Phase(int(p)) for p in np.unique(self.phase)}

    def copy(self) -> "ParticleSet":
        other = ParticleSet(self._capacity)
        for name, arr in self._data.items():
            other._data[name] = arr.copy()
        other._count = self._count
        other._next_ident = self._next_ident
        return other

    def __repr__(self) -> str:
        counts = {Phase(int(p)).name.lower(): int(c) for p, c in zip(*np.unique(self.phase, return_counts=True))}
        return f"ParticleSet(count={self._count}, capacity={self._capacity}, phases={counts})"
