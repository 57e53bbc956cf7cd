"""``hu_adams``: the momentum-conserving surface stress of Hu & Adams (2006, JCP 213:844);
MODELS-REFERENCE section 8.

Colour gradient (``gradient: hu_adams``, the paper's form; V = particle volume)::

    grad C_i = 1 / V_i  sum_{j fluid, phase(j) != phase(i)} V_j^2 grad_i W_ij

or (``gradient: colour_normal``) porescale's shared field n_wn (Kunz Eq. 9 with the corrected
gradient).  On equal volumes both are the same vector up to its orientation, which the stress does
not see.  Surface stress (Lafaurie et al. 1994 in traceless form, d = 2)::

    Pi_i = sigma |grad C_i| (I / d - n_i n_i),   n_i = grad C_i / |grad C_i|,
    Pi_i = 0 where |grad C_i| <= normal_threshold / h

Acceleration, a pair-symmetric sum over every neighbour j (solid neighbours carry Pi_j = 0)::

    a_i = 1 / m_i  sum_j (V_i^2 Pi_i + V_j^2 Pi_j) . grad_i W_ij

The pair term uses the *uncorrected* kernel gradient ``pairs.grad_w``: it is exactly antisymmetric
(grad_i W_ij = -grad_j W_ji bit for bit), so the force particle j exerts on i is minus the force i
exerts on j and the total force vanishes to round-off whatever Pi is (linear momentum is conserved;
angular momentum is not, Pi . grad W is not central).  The term approximates V_i (div Pi)_i, whose
radial integral across the interface of a circular drop is -sigma / R: the force points into the
drop and the projection builds the Laplace jump p_in - p_out = sigma / R.  The isotropic part I / d
only shifts the pressure.  A flat interface has n n constant along it and |grad C| a function of
the normal coordinate only; on a lattice-aligned interface the tangential stress is uniform in
the tangential direction and the normal stress is zero, so div Pi vanishes to round-off.

Isotropic part (``isotropic``).  Default ``traceless`` (I / d, the paper's form).  ``full`` (I,
Lafaurie et al. 1994) gives exactly no force on a flat interface but doubles the tangential tension
in the band, and in the SPH pair sum a tensile stress attracts particles (the tensile instability):
on the static drop (static_drop.yaml) its spurious currents reach Ca = 1e-2 by t = 1 (traceless
4.6e-3, csf 9e-4); with the earlier plain projection they reached 5e-2 by t = 0.3 with the jump
degrading to 3.9, and without shifting ``full`` blew up before t = 0.2
(docs/validation/22-surface-tension-models.md).  ``traceless`` pays with a normal band force on a flat interface,
d/dy (sigma |grad C| / 2): a gradient that sums to zero across the interface, absorbed by the
projection into a band-local pressure (the bulk pressures do not jump).
"""

from __future__ import annotations

import math
from typing import Literal

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import SurfaceTensionBase
PORESCALE_PLUGIN_API = 2  # the porescale plugin API (porescale.PLUGIN_API) this module is written for


@nb.njit(cache=True, parallel=True)
def colour_gradient_hu_adams(ptr, idx, grad, volume, phase, rows, out):
    """grad C_i = sum_{j fluid, other phase} V_j^2 grad_i W_ij / V_i for ``rows[i]``, else 0."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        gx = 0.0
        gy = 0.0
        if rows[i]:
            pi = phase[i]
            for k in range(ptr[i], ptr[i + 1]):
                j = idx[k]
                pj = phase[j]
                if (pj == 0 or pj == 1) and pj != pi:
                    v2 = volume[j] * volume[j]
                    gx += v2 * grad[k, 0]
                    gy += v2 * grad[k, 1]
            gx /= volume[i]
            gy /= volume[i]
        out[i, 0] = gx
        out[i, 1] = gy


@nb.njit(cache=True, parallel=True)
def surface_stress(gradc, sigma, eps, iso, volume, out):
    """out[i] = V_i^2 Pi_i as (xx, xy, yy), Pi = sigma |g| (iso I - n n); 0 where |g| <= eps."""
    n = gradc.shape[0]
    for i in nb.prange(n):
        gx = gradc[i, 0]
        gy = gradc[i, 1]
        m2 = gx * gx + gy * gy
        m = math.sqrt(m2)
        if m > eps:
            c = sigma / m * volume[i] * volume[i]
            out[i, 0] = c * (iso * m2 - gx * gx)
            out[i, 1] = -c * gx * gy
            out[i, 2] = c * (iso * m2 - gy * gy)
        else:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            out[i, 2] = 0.0


@nb.njit(cache=True, parallel=True)
def stress_divergence(ptr, idx, grad, vpi, mass, rows, acc):
    """acc[i] += sum_j (V_i^2 Pi_i + V_j^2 Pi_j) . grad_i W_ij / m_i for ``rows[i]``."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        if not rows[i]:
            continue
        ax = 0.0
        ay = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            sxx = vpi[i, 0] + vpi[j, 0]
            sxy = vpi[i, 1] + vpi[j, 1]
            syy = vpi[i, 2] + vpi[j, 2]
            ax += sxx * grad[k, 0] + sxy * grad[k, 1]
            ay += sxy * grad[k, 0] + syy * grad[k, 1]
        acc[i, 0] += ax / mass[i]
        acc[i, 1] += ay / mass[i]


class HuAdamsParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    gradient: Literal["hu_adams", "colour_normal"] = Field(
        "hu_adams", description="colour gradient: the paper's other-phase sum or porescale's shared colour_normal "
                                "field")
    isotropic: Literal["full", "traceless"] = Field(
        "traceless", description="isotropic part of Pi: full sigma |grad C| I (Lafaurie et al. 1994) or the paper's "
                                 "traceless I / d")
    normal_threshold: float = Field(0.01, gt=0.0, lt=1.0,
                                    description="Pi = 0 where |grad C| <= normal_threshold / h")


class HuAdams(SurfaceTensionBase):
    """Hu & Adams (2006) surface stress sigma |grad C| (I - n n) (or traceless I/2), pair-symmetric, conserves momentum."""

    name = "hu_adams"
    Params = HuAdamsParams
    requires = ("colour_normal",)
    #: laplace_tolerance: the kit's static drop (50 across, R/dx = 12.5; dfdi with the incremental
    #: projection + xu2009 to t = 0.1): measured 1.45 % (jump 4.058; csf 1.53 % on the same run).
    #: 3 % as csf declares: it fails a missing factor, a wrong sign or the full form's drift.
    #: flat_interface_tolerance: the default traceless stress exerts the normal band force
    #: d/dy (sigma |grad C| / 2) on a flat interface: 0.216 of sigma / (rho h^2) on the kit's
    #: lattice (measured; it depends on h / dx only), declared 0.25.  The check then proves no
    #: force beyond that gradient; the package's tests prove it is exactly normal and sums to zero
    #: across the interface, and that isotropic: full gives zero (1e-15) on the same scene
    #: density_ratio_max: measured at equal densities; in water in air (ratio 1000) the jump is off by
    #: a factor of several (porescale's docs/stability.md); ratios in between are not measured
    capabilities = SurfaceTensionBase.capabilities.replace(laplace_tolerance=0.03, flat_interface_tolerance=0.25,
                                                           conserves_momentum=True,
                                                           density_ratio_max=1.0)

    def __init__(self, params=None):
        super().__init__(params)
        self._interface = 0  # particles with a non-zero stress at the last force evaluation

    def stress(self, sim) -> np.ndarray:
        """V_i^2 Pi_i as (n, 3) = (xx, xy, yy) at the current pairs."""
        p = sim.particles
        pairs = sim.pairs
        if self.params.gradient == "hu_adams":
            g = np.empty((p.count, 2))
            colour_gradient_hu_adams(pairs.ptr, pairs.idx, pairs.grad_w, p.volume, p.phase, p.fluid_mask, g)
        else:
            g = sim.fields["colour_normal"]
        vpi = np.empty((p.count, 3))
        iso = 1.0 if self.params.isotropic == "full" else 0.5
        surface_stress(g, float(sim.setup.sigma), self.params.normal_threshold / sim.h, iso, p.volume, vpi)
        return vpi

    def add_acceleration(self, sim, acc: np.ndarray) -> None:
        p = sim.particles
        vpi = self.stress(sim)
        rows = p.real_fluid_mask
        stress_divergence(sim.pairs.ptr, sim.pairs.idx, sim.pairs.grad_w, vpi, p.density * p.volume, rows, acc)
        self._interface = int(np.count_nonzero(np.any(vpi != 0.0, axis=1)))

    def diagnostics(self, sim) -> dict[str, float]:
        return {"interface_particles": float(self._interface)}


@hookimpl
def porescale_surface_tension_models():
    return [HuAdams]
