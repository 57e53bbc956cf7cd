"""The pressure projection of the ISPH schemes (Kunz et al. 2015 Eq. 17-22, 6).

* :mod:`porescale.projection.core`: :class:`PressureProjection`, the one place where a scheme's
  source becomes a pressure (assembly with the boundaries' terms, gauge, warm start, solve,
  fallback report, pressure force);
* :mod:`porescale.projection.ppe_matrix`: the Eq. 18 matrix in CSR (numba), the Eq. 19 divergence,
  the Eq. 6 pressure force, Eq. 22 ghost coefficients;
* :mod:`porescale.projection.boundary_terms`: :class:`PPETerms`, what a boundary contributes to a
  solve (unknowns, fixed pressures, ghost pairs, replaced rows);
* :mod:`porescale.projection.gauge`: the gauge of a closed system.
"""

from porescale.projection.boundary_terms import PPETerms, RowReplacement
from porescale.projection.core import PressureProjection
from porescale.projection.ppe_matrix import GhostPairs, SingularMatrixError, ghost_coefficients

__all__ = ["PressureProjection", "PPETerms", "RowReplacement", "GhostPairs", "ghost_coefficients",
           "SingularMatrixError"]
