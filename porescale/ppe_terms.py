"""What boundary plugins contribute to the PPE of an ISPH step (the contract between schemes and
boundaries).

The scheme creates one ``PPETerms`` per solve, lets every selected boundary plugin add to it
(``BoundaryBase.ppe_terms(sim, terms)``), then assembles with ``porescale.ppe.assemble_ppe``:

* ``unknown`` (n,) bool: particles that are PPE unknowns.  Default: every particle that is not a
  ghost (fluid and solid); a boundary may clear entries (e.g. solid particles far from fluid).
* ``p_fixed`` (n,) float: pressures of the particles that are not unknowns (default 0).
* ``assembly_volume`` (n,) float: the volumes the assembly uses.  Ghost particles get 0 here so
  that their pairs drop out of the ordinary rows; their effect enters through ``ghost_pairs``
  (Eq. 22 elimination).  Every other operator (divergence, pressure force, viscous, number
  density) uses the true volumes.
* ``ghost_pairs``: list of ``porescale.ppe.GhostPairs`` (row particle i, mirrored real particle j,
  coefficient a_ij', wall pressure p_w), concatenated by ``merged_ghosts()``.
* ``row_replacements``: list of ``RowReplacement``: rows of particles whose PPE row is not the
  Eq. 18 Laplacian (e.g. wall particles whose pressure is extrapolated from the fluid).  Each
  gives, for particle ``i``, the entries ``sum_k coef_k p_{col_k} = rhs_i`` in particle indices.
* ``source_mask`` (n,) bool: where the projection source of Eq. 17 applies (fluid rows); other
  unknown rows get source 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RowReplacement:
    """Rows ``rows[r]``: ``sum_k coef[k] * p[cols[k]] = rhs[r]`` for ``k`` in ``ptr[r]:ptr[r+1]``."""

    rows: np.ndarray  # (m,) particle indices
    ptr: np.ndarray  # (m + 1,)
    cols: np.ndarray  # particle indices
    coef: np.ndarray
    rhs: np.ndarray  # (m,)


@dataclass
class PPETerms:
    unknown: np.ndarray
    p_fixed: np.ndarray
    assembly_volume: np.ndarray
    source_mask: np.ndarray
    ghost_pairs: list = field(default_factory=list)
    row_replacements: list = field(default_factory=list)

    @classmethod
    def default(cls, particles, is_ghost: np.ndarray | None = None) -> "PPETerms":
        n = particles.count
        ghost = np.zeros(n, dtype=bool) if is_ghost is None else is_ghost
        vol = particles.volume.copy()
        vol[ghost] = 0.0
        fluid = particles.fluid_mask & ~ghost
        return cls(unknown=~ghost, p_fixed=np.zeros(n), assembly_volume=vol, source_mask=fluid)

    def merged_ghosts(self):
        from porescale.ppe import GhostPairs

        if not self.ghost_pairs:
            return None
        return GhostPairs(
            row=np.concatenate([g.row for g in self.ghost_pairs]),
            mirror=np.concatenate([g.mirror for g in self.ghost_pairs]),
            coef=np.concatenate([g.coef for g in self.ghost_pairs]),
            p_wall=np.concatenate([np.broadcast_to(g.p_wall, g.row.shape) for g in self.ghost_pairs]),
        )
