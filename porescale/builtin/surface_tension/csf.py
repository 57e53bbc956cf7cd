"""Built-in surface tension: ``csf`` — the continuum surface force (Brackbill et al. 1992; Morris
2000), Kunz Eq. 7-11, the reference model.

    F_wn,i = sigma_wn kappa_i n_wn,i            (Eq. 7, delta_wn = |n_wn| inside n_wn)
    n_wn,i = sum_{j fluid} V_j (c_j - c_i) grad_i W_ij        (Eq. 9, field ``colour_normal``)
    kappa_i = -div n^_wn                         (Eq. 10)

Only particles with a valid normal, |n_wn,i| > eps / h (Morris 2000 Eq. 20-21; Kunz Fig. 3c),
get a curvature and a force, and the curvature sums run over valid neighbours only.  Three
discretisations of Eq. 10 are selectable (``curvature``):

* ``reproducing``: the reproducing divergence of Adami et al. (2010b), exact for a linear n^
  field on the truncated neighbour set of the interface band;
* ``morris`` (default): Morris (2000) Eq. 22-24, normalised by sum_j N_j V_j W_ij;
* ``kunz``: Eq. 11 as printed (no normalisation; it under-estimates kappa where the band cuts
  the support).

Next to walls (``contact_line_normals``, default on) the CSF uses the normals of the selected
contact-line model (``clf.contact_normals``: the wall-colour normals with ``angle: wall_colour``,
the fluid-only ``colour_normal`` with ``local``), so that CSF and CLF see the same interface at
the line.  With the fluid-only normals the curvature next to a wall is not zero on a straight
interface (the normals splay where the wall cuts the support) and gives a spurious line force of
up to 0.13 sigma that pulls contact angles towards 90 deg (docs/models.md, "Contact-line force").

With n_wn pointing from w into n and kappa = -div n^, the force pushes towards the n side of a
drop of n, giving p_n - p_w = sigma kappa (2D Laplace: sigma / R).  The constant vertical
curvature of the Hele-Shaw reduction (Eq. 29-30) enters as ``curvature_offset`` of the selected
dimension-reduction terms: kappa_tot = kappa + 2 cos(theta) / a.  The acceleration is F / rho_i,
or with the density-scaled delta of Brackbill et al. (1992) (``density_weighting``, the default)
sigma kappa n_wn 2 / (rho_w + rho_n) — the same at equal densities.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interface_fields import (MORRIS, PLAIN, REPRODUCING, colour, curvature, curvature_at_interface,
                                        curvature_weighted, flat_colour_profile, mixing_index, shepard_average,
                                        shepard_average_weighted, smoothed_colour, unit_normals)
from porescale.interfaces import SurfaceTensionBase


class CSFParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    curvature: Literal["reproducing", "morris", "kunz"] = Field(
        "morris", description="discretisation of kappa = -div n^ (Eq. 10-11)")
    normal_threshold: float = Field(0.01, gt=0.0, lt=1.0,
                                    description="valid normal where |n_wn| > normal_threshold / h (Morris 2000)")
    density_weighting: bool = Field(True, description="Brackbill et al. (1992) density-scaled delta: acceleration "
                                                      "sigma kappa n 2 / (rho_w + rho_n)")
    contact_line_normals: bool = Field(True, description="next to walls use the selected contact-line model's "
                                                         "contact_normals (the CLF's normals)")
    curvature_smoothing: int = Field(0, ge=0, le=4, description="passes of a Shepard average of kappa over the "
                                                               "valid neighbours (0: none)")
    normal_ramp: float = Field(0.0, ge=0.0, le=1.0,
                               description="width in |n_wn| h of a linear validity ramp psi above normal_threshold "
                                           "(0: Morris' hard switch)")
    ramp_force: bool = Field(False, description="with normal_ramp: scale the force by psi_i too (False: psi weights "
                                                "only the curvature sums)")
    at_interface: bool = Field(False, description="move each particle's curvature to the interface: kappa / (1 + s kappa), "
                                                  "s its distance from colour 1/2")


class CSF(SurfaceTensionBase):
    """Continuum surface force sigma kappa n_wn (Kunz Eq. 7-11; Morris 2000)."""

    name = "csf"
    Params = CSFParams
    requires = ("colour_normal",)
    #: laplace_tolerance: the kit's static-drop run (50 across, R/dx = 12.5, t = 0.1) measured
    #: 1.53 %; the settled jump drifts to +2.0 % over 1e4 steps (docs/validation/20-two-phase.md)
    capabilities = SurfaceTensionBase.capabilities.replace(laplace_tolerance=0.03, conserves_momentum=False)

    def __init__(self, params=None):
        super().__init__(params)
        self._psi = None  # the validity ramp of the last interface_state (normal_ramp > 0)
        self._profile = None  # (h, s, c~(s)) of at_interface
        # (interface particles, median curvature, total force x, y) of the last force evaluation
        self._last = (0, 0.0, 0.0, 0.0)

    def interface_curvature(self, sim):
        _, valid, _, kappa = self.interface_state(sim)
        return np.where(valid, kappa, 0.0)

    def interface_state(self, sim):
        """(n_wn, valid, n^, kappa) at the current pairs (kappa includes the curvature offsets)."""
        p = sim.particles
        pairs = sim.pairs
        normal = sim.fields["colour_normal"]
        if self.params.contact_line_normals and sim.setup.contact_angle is not None:
            for cl in sim.selected("contact_line"):
                cn = cl.contact_normals(sim)
                if cn is not None:
                    normal = cn
                    break
        valid = np.empty(p.count, dtype=np.bool_)
        unit = np.empty((p.count, 2))
        unit_normals(normal, self.params.normal_threshold / sim.h, valid, unit)
        kappa = np.empty(p.count)
        grad = sim.fields["colour_gradient"]
        form = {"reproducing": REPRODUCING, "morris": MORRIS, "kunz": PLAIN}[self.params.curvature]
        # Eq. 11 as printed uses the configured (corrected) gradient, the normalised forms the kernel's
        g = grad if form == PLAIN else pairs.grad_w
        ramp = self.params.normal_ramp
        if ramp > 0.0:
            mag = np.hypot(normal[:, 0], normal[:, 1]) * sim.h
            psi = np.clip((mag - self.params.normal_threshold) / ramp, 0.0, 1.0)
            psi[~valid] = 0.0
            self._psi = psi
            curvature_weighted(pairs.ptr, pairs.idx, pairs.rij, g, pairs.w, p.volume, psi, unit, form, kappa)
        else:
            self._psi = None
            curvature(pairs.ptr, pairs.idx, pairs.rij, g, pairs.w, p.volume, valid, unit, form, kappa)
        for _ in range(self.params.curvature_smoothing):
            smoothed = np.empty_like(kappa)
            if ramp > 0.0:
                shepard_average_weighted(pairs.ptr, pairs.idx, pairs.w, p.volume, self._psi, kappa, smoothed)
            else:
                shepard_average(pairs.ptr, pairs.idx, pairs.w, p.volume, valid, kappa, smoothed)
            kappa = smoothed
        if self.params.at_interface:
            kappa = self._at_interface(sim, valid, kappa)
        offset = sum(d.curvature_offset(sim) for d in sim.selected("dimension_reduction"))
        if offset:
            kappa[valid] += offset
        return normal, valid, unit, kappa

    def _at_interface(self, sim, valid, kappa):
        """kappa / (1 + s kappa) with s the distance of each valid particle from the interface,
        from its smoothed colour through the straight-interface profile of the kernel."""
        p, pairs = sim.particles, sim.pairs
        if self._profile is None or self._profile[0] != sim.h:
            self._profile = (sim.h, *flat_colour_profile(sim.kernel, sim.h))
        ct = np.empty(p.count)
        smoothed_colour(pairs.ptr, pairs.idx, pairs.w, p.volume, colour(p), p.fluid_mask, valid, ct)
        s = np.where(valid, np.interp(ct, self._profile[2], self._profile[1]), 0.0)
        moved = np.empty_like(kappa)
        curvature_at_interface(kappa, s, moved)
        return moved

    def add_acceleration(self, sim, acc: np.ndarray) -> None:
        p = sim.particles
        normal, valid, _, kappa = self.interface_state(sim)
        rows = valid & p.real_fluid_mask
        sigma = float(sim.setup.sigma)
        kf = kappa if self._psi is None or not self.params.ramp_force else kappa * self._psi  # force ramps with psi
        rho = self._mean_density(p) if self.params.density_weighting else p.density[rows]
        a = (sigma * kf[rows] / rho)[:, None] * normal[rows]
        acc[rows] += a
        force = (p.density[rows] * p.volume[rows]) @ a if rows.any() else np.zeros(2)
        self._last = (int(rows.sum()), float(np.median(kappa[rows])) if rows.any() else 0.0,
                      float(force[0]), float(force[1]))

    @staticmethod
    def _mean_density(p) -> float:
        """(rho_w + rho_n) / 2 from the particles of the two phases."""
        from porescale.particles import Phase

        rho = []
        for ph in (Phase.WETTING, Phase.NONWETTING):
            m = p.phase == ph
            if m.any():
                rho.append(float(p.density[m][0]))
        return float(np.mean(rho))

    def diagnostics(self, sim) -> dict[str, float]:
        """``surface_force_x/y``: the total force sum_i m_i a_i on the fluid [N per unit depth]; it
        vanishes for a free interface (momentum conservation) and equals the wall's pull next to
        walls (capillary rise: 2 sigma cos theta0 together with the contact-line force)."""
        n, k, *force = self._last  # a checkpoint of an earlier version holds (n, k) only
        fx, fy = force if force else (0.0, 0.0)
        return {"interface_particles": float(n), "curvature_median": k, "mixing_index": mixing_index(sim),
                "surface_force_x": fx, "surface_force_y": fy}


@hookimpl
def porescale_surface_tension_models():
    return [CSF]
