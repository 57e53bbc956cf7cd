"""The density-invariant ISPH schemes ``di`` and ``dfdi`` (Kunz Sect. 3.3, Eq. 17-21).

Both use the predictor (``porescale.predictor``, Eq. 20) and the core pressure projection
(``porescale.projection.PressureProjection``: Eq. 18 with the boundaries' terms, Eq. 22, Eq. 21).

Density invariance is measured by the **number density** ``sigma_i = sum_j W_ij`` over every
neighbour (both phases, wall particles, mirrored ghosts), not by ``sum_j m_j W_ij``, which would
smear a density jump between phases (MODELS-REFERENCE 4.2, after Hu & Adams 2006).  The reference
``sigma_0`` is the kernel sum over the full square lattice of spacing dx
(``porescale.operators.lattice_number_density``), the initial particle arrangement of every scene.
Free surfaces (truncated supports) are not handled by either scheme: a scene without walls or
mirrored ghosts all round would read as under-dense there.

``di`` — density-invariant projection (Shao & Lo 2003; Kunz Eq. 17 right-hand side):

1. v* from Eq. 20 at r^n;
2. drift r* = r^n + dt v* (boundaries: outflow, inflow, ghosts; new pairs);
3. solve  div(grad p / rho) = (sigma_0 - sigma*) / (sigma_0 dt^2)  at r*;
4. v^{n+1} = v* - dt grad p / rho (Eq. 21);
5. r^{n+1} = r* + dt (v^{n+1} - v*) = r^n + dt v^{n+1} (new pairs); shifting, if selected.

Sign check: compressed (sigma* > sigma_0) gives a negative source, a pressure maximum, and
-grad p pushes the particles apart; the second drift -dt^2 grad p / rho changes sigma by
sigma dt^2 div(grad p / rho) = sigma_0 - sigma* to first order.

``dfdi`` — divergence-free and density-invariant (Hu & Adams 2007, the scheme Kunz use; the step
reconstructed in MODELS-REFERENCE 4.3, tagged [U] there and validated here by test):

1. half drift r^{n+1/2,*} = r^n + dt/2 v^n (new pairs);
2. density-invariance correction: solve div(grad q / rho) = (sigma_0 - sigma*) / (sigma_0 dt^2)
   for the Lagrange multiplier q (homogeneous boundary data; q is *not* the pressure), move
   r^{n+1/2} = r^{n+1/2,*} - dt^2 grad q / rho (new pairs);
3. v* from Eq. 20 at r^{n+1/2} with v^n;
4. divergence-free projection (Eq. 17 left, 19, 21) at r^{n+1/2}: p^{n+1} (the physical pressure)
   and v^{n+1};
5. second half drift r^{n+1} = r^{n+1/2} + dt/2 v^{n+1} (new pairs);
6. shifting at the end of the step (Kunz: "ISPH_DFS" of Xu et al. 2009), if selected, on the pairs
   of step 5.

Cost: two PPE solves and three pair updates per step (``df``: one and one).

``density_tol``: the density-invariance solve may be looser than the pressure solve.  A relative
residual eps of L q = (sigma_0 - sigma*) / (sigma_0 dt^2) leaves, to first order, eps times the
density error the correction removes (the corrected positions make sigma_0 - sigma = residual
dt^2 sigma_0), i.e. a relative density error of eps * density_error_max after the step; the next
step's correction starts from it.  With density errors of ~1e-3, eps = 1e-2 leaves ~1e-5.

Diagnostic ``di_shift_over_advection``: the displacement of step 2 over the advection dt |v^n|,
summed over the real fluid particles.  It stays small while the divergence-free projection does
its job; where it approaches one the particles move with the density correction rather than with
their velocity (docs/validation/30-drainage.md reports it on an under-resolved drainage).

Check (``check``): a step whose ``density_error_max`` exceeds ``checks.density_error_max`` (default
0.5: a particle with half again or half the kernel-weighted neighbour sum of the lattice; the
shipped two-phase runs reach ~0.2 next to their open planes, e.g. 0.18 in the drainage demo and
0.19-0.22 in two runs of the capillary rise, single-phase ones ~1e-3) stops the run, naming the particles with the
largest error.  The
error is the one the density-invariance solve of the step corrects (``di``: at r*, ``dfdi``: at
the half step), so the run stops before a collapsing or tearing particle arrangement is written.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from porescale.builtin.schemes.isph import ISPHParams, ISPHScheme
from porescale.hooks import hookimpl
from porescale.operators import lattice_number_density, number_density


class _DensityInvariantScheme(ISPHScheme):
    """The number-density source of the density-invariance solve, and its diagnostics."""

    def setup(self, sim) -> None:
        super().setup(sim)
        self.sigma0 = lattice_number_density(sim.kernel, sim.h, sim.dx)
        self.density_error = 0.0
        self._worst = None  # (ident, relative error) of the worst particles of the last source

    def density_source(self, sim, dt: float) -> np.ndarray:
        """(sigma_0 - sigma_i) / (sigma_0 dt^2) per particle at the current pairs; records the
        largest relative density error of the real fluid particles."""
        p = sim.particles
        sigma = np.empty(p.count)
        number_density(sim.pairs.ptr, sim.pairs.w, sigma)
        rel = (self.sigma0 - sigma) / self.sigma0
        f = p.real_fluid_mask
        self.density_error = float(np.max(np.abs(rel[f]))) if f.any() else 0.0
        self._worst = None
        if self.density_error > sim.checks.density_error_max:  # kept for check(); rows change in the step
            from porescale.failures import largest

            rows = largest(np.abs(rel), among=f)
            self._worst = (p.ident[rows].copy(), rel[rows].copy())
        return rel / (dt * dt)

    def check(self, sim):
        """The density error of the step past ``checks.density_error_max`` (module docstring)."""
        bound = sim.checks.density_error_max
        if not self.density_error > bound:
            return None
        from porescale.interfaces import CheckFailure

        rows, values = [], []
        if self._worst is not None:
            ident = sim.particles.ident
            for i, e in zip(*self._worst):
                hit = np.flatnonzero(ident == i)
                if hit.size:  # a particle that left through an open plane since is not named
                    rows.append(int(hit[0]))
                    values.append(float(e))
        return CheckFailure("density error past its bound",
                            f"largest relative number-density error {self.density_error:.3g} > "
                            f"checks.density_error_max = {bound:g} ((sigma_0 - sigma) / sigma_0: > 0 "
                            f"under-dense, < 0 compressed)", rows, values, "(sigma_0 - sigma) / sigma_0 [-]")

    def diagnostics(self, sim) -> dict[str, float]:
        out = super().diagnostics(sim)
        out["density_error_max"] = float(self.density_error)
        out.update(self.projection.diagnostics("di_ppe", timing=False))
        return out


class DensityInvariant(_DensityInvariantScheme):
    """ISPH density-invariant projection (Shao & Lo 2003; Kunz Eq. 17 right, 20-21)."""

    name = "di"

    def stages(self) -> list[str]:
        return ["viscous_force (Morris, Eq. 5)", "predictor (Eq. 20)", "drift r* = r + dt v*",
                "number_density", "ppe_density_invariant (Eq. 17 right, 18)", "corrector (Eq. 21)",
                "position_correction r += dt (v - v*)"]

    def advance(self, sim, dt: float) -> None:
        p = sim.particles
        v_star = self.predictor.velocity(sim, dt)
        p.velocity[:] = v_star
        sim.move_fluid(dt * p.velocity[p.real_fluid_mask])
        v_star = p.velocity.copy()  # rows may have changed (outflow, inflow, ghosts)
        sim.fields["v_star"] = v_star
        source = self.density_source(sim, dt)
        res = self.projection.solve(sim, source, dt, out=p.pressure)
        self.projection.last["di_ppe"] = res  # the one solve is both the pressure and the DI solve
        self.projection.correct_velocity(sim, v_star, p.pressure, dt)
        f = p.real_fluid_mask
        sim.move_fluid(dt * (p.velocity[f] - v_star[f]))
        if self.shifting is not None:
            self.shifting.shift(sim, dt)


class DFDIParams(ISPHParams):
    pair_updates: Literal["one", "two", "every_move"] = Field(
        "one", description="pair updates a step: one (half drift), two (+ after the DI correction), every_move")
    density_tol: float | None = Field(
        None, gt=0.0, lt=1.0, description="relative residual of the density-invariance solve (None: the solver's tol)")


class DFDI(_DensityInvariantScheme):
    """ISPH with a density-invariant position correction and a divergence-free projection
    (Hu & Adams 2007; Kunz Sect. 3.3, the reference scheme)."""

    name = "dfdi"
    Params = DFDIParams

    def setup(self, sim) -> None:
        super().setup(sim)
        self.di_shift_ratio = 0.0

    def diagnostics(self, sim) -> dict[str, float]:
        out = super().diagnostics(sim)
        out["di_shift_over_advection"] = float(self.di_shift_ratio)
        return out

    def stages(self) -> list[str]:
        return ["half_drift r + dt/2 v^n", "number_density",
                "ppe_density_invariant (Eq. 17 right, 18; Lagrange multiplier)", "position_correction",
                "viscous_force (Morris, Eq. 5)", "predictor (Eq. 20)", self.divergence_free_stage(),
                "corrector (Eq. 21)", "half_drift r + dt/2 v^{n+1}"]

    def advance(self, sim, dt: float) -> None:
        p = sim.particles
        exact = self.params.pair_updates == "every_move"
        corrected_pairs = self.params.pair_updates in ("two", "every_move")
        sim.move_fluid(0.5 * dt * p.velocity[p.real_fluid_rows])
        # density-invariance correction of the half-step positions
        source = self.density_source(sim, dt)
        q = p.ensure_field("density_multiplier")  # kept per particle: the warm start of the next step
        self.projection.solve(sim, source, dt, out=q, auxiliary=True, label="di_ppe", tol=self.params.density_tol)
        acc = self.projection.pressure_acceleration(sim, q)
        fluid = p.real_fluid_rows
        # how much of the motion the density-invariance correction makes: sum |dt^2 grad q / rho|
        # over sum |dt v^n|.  Small (~1e-3) when the projection keeps the velocity divergence-free;
        # of order one when it cannot (e.g. across an under-resolved pressure jump), and then the
        # particles move with the correction, not with their velocity
        adv = float(np.sum(np.hypot(p.velocity[fluid, 0], p.velocity[fluid, 1])))
        shift = float(np.sum(np.hypot(acc[fluid, 0], acc[fluid, 1]))) * dt
        self.di_shift_ratio = shift / adv if adv > 0.0 else 0.0
        if corrected_pairs:
            sim.move_fluid(dt * dt * acc[fluid])
        else:  # ~1e-3 dx: no new pairs (and no periodic wrap) until the end of the step
            p.position[fluid] += dt * dt * acc[fluid]
        # divergence-free projection at the corrected half step
        v_star = self.predictor.velocity(sim, dt)
        self.projection.project(sim, v_star, dt, increment_weight=self.increment_weight)
        if exact:
            sim.move_fluid(0.5 * dt * p.velocity[p.real_fluid_mask])
            if self.shifting is not None:
                self.shifting.shift(sim, dt)
            return
        # shifting on the half-step pairs, added to the final half drift; the next step's half
        # drift makes the new pairs
        if self.shifting is not None:
            self.shifting.shift(sim, dt)
        sim.move_fluid(0.5 * dt * p.velocity[p.real_fluid_rows], new_pairs=False)


@hookimpl
def porescale_schemes():
    return [DensityInvariant, DFDI]
