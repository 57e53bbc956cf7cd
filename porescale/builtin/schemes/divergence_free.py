"""Built-in time-integration schemes.

``prescribed_motion``: particles follow the scene's prescribed velocity field v(r, t) (classical
RK4 for the trajectories).  It solves no momentum equation; it is the kinematic scheme that tests
the pipeline and the scenes' kinematic references.  The ISPH projection schemes (DF, DI, DFDI)
are ``df`` here and ``di`` / ``dfdi`` in ``porescale.builtin.schemes.density_invariant``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import SchemeBase


class PrescribedMotion(SchemeBase):
    """Particles move with the scene's prescribed velocity field (RK4); no dynamics."""

    name = "prescribed_motion"

    def setup(self, sim) -> None:
        if not hasattr(sim.scene, "velocity"):
            from porescale.errors import ConfigError

            raise ConfigError([f"models.scheme: prescribed_motion needs a scene with a prescribed velocity; "
                               f"scene {sim.scene.name!r} has none"])

    def stages(self) -> list[str]:
        return ["prescribed_velocity", "position_update_rk4"]

    def max_dt(self, sim) -> dict[str, float]:
        vmax = float(np.max(np.linalg.norm(sim.particles.velocity, axis=1))) if sim.particles.count else 0.0
        return {"cfl": sim.h / vmax} if vmax > 0 else {"cfl": np.inf}

    def advance(self, sim, dt: float) -> None:
        p = sim.particles
        vel = sim.scene.velocity
        t = sim.time
        x = p.position.copy()
        k1 = vel(x, t)
        k2 = vel(x + 0.5 * dt * k1, t + 0.5 * dt)
        k3 = vel(x + 0.5 * dt * k2, t + 0.5 * dt)
        k4 = vel(x + dt * k3, t + dt)
        p.position[:] = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        p.velocity[:] = vel(p.position, t + dt)
        sim.update_pairs()


class DFParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    corrected: bool = Field(True, description="use the configured corrected gradient (Kunz: Bonet-Lok everywhere)")
    position_update: Literal["end_velocity", "trapezoidal"] = Field(
        "trapezoidal", description="r += dt v^{n+1}, or r += dt (v^n + v^{n+1}) / 2 (Cummins & Rudman)")
    max_ppe_failures: int = Field(0, ge=0, description="non-converged PPE solves tolerated before the run stops")
    projection: Literal["standard", "incremental"] = Field(
        "standard", description="'standard': solve for p^{n+1} (Eq. 17-21 as printed); 'incremental': the "
                                "predictor carries -grad p^n / rho and the PPE solves for the increment, so a steady "
                                "state satisfies the consistent balance div(v* - dt grad p / rho) = 0 "
                                "(see DivergenceFree.project)")
    increment_weight: float = Field(
        1.0, ge=0.0, le=1.0,
        description="lambda of the incremental projection: L p^{n+1} = lambda L p^n + div(v* - lambda dt grad p^n / rho) "
                    "/ dt; 1 is the pure pressure-increment scheme (modes with div grad p = 0 are then never damped; "
                    "measured: 22 % pointwise pressure error near a Poiseuille inlet, 16 across), lambda < 1 damps them by (1 - lambda) a step "
                    "and leaves (1 - lambda) / lambda of the standard scheme's Eq. 18 / Eq. 19 mismatch")
    pressure_force: Literal["auto", "eq6", "pair_density"] = Field(
        "auto", description="pressure acceleration: Kunz Eq. 6, or with the Eq. 18 pair density 2/(rho_i + rho_j) "
                            "(consistent with the PPE across a density jump); 'auto': Eq. 6 when all fluid particles "
                            "have one density, else pair_density (porescale.projection.ppe_matrix.pressure_gradient_force)")
    wall_density: Literal["particle", "fluid"] = Field(
        "particle", description="density of a wall particle in the pair coefficients of Eq. 18 and of the pair-density "
                                "pressure force: 'particle' (the density the scene gave it, one of the fluids') or "
                                "'fluid' (the fluid partner's own, so that each fluid sees its wall as in a "
                                "single-phase flow; porescale.projection.ppe_matrix.wall_pair_density). 'fluid' removes the fastest "
                                "growing mode of the incremental projection next to walls (1.0224 -> 1.0007 a step, "
                                "docs/validation/30-drainage.md section 5) but does not make it stable; in the "
                                "standard projection the two agree within run-to-run scatter (throat p_c)")
    viscous_time: Literal["euler", "ab2"] = Field(
        "euler", description="time integration of the viscous acceleration in the predictor: 'euler' (Eq. 20 as "
                             "printed, first order: a decaying mode loses (nu k^2 dt)^2 / 2 a step) or 'ab2' "
                             "(second-order Adams-Bashforth with the particle's previous viscous acceleration; its "
                             "real-axis stability interval is half of Euler's, so the viscous limit is halved)")
    viscous_eta2: float = Field(1e-4, gt=0.0, le=0.1,
                                description="regulariser eta^2 / h^2 of the Morris viscous term (Morris: 0.01, which "
                                            "weakens the operator by ~1.5 % at h/dx = 2.1; PySPH: 1e-4)")


class DivergenceFree(SchemeBase):
    """ISPH divergence-free projection (Cummins & Rudman 1999; Kunz Eq. 17 left, 19-21)."""

    name = "df"
    Params = DFParams

    def setup(self, sim) -> None:
        from porescale.errors import ConfigError
        from porescale.particles import Phase

        self.solver = sim.models.get("pressure_solver")
        if self.solver is None:
            names = ", ".join(sim.registry.names("pressure_solver"))
            raise ConfigError([f"models.pressure_solver: scheme {self.name!r} needs a PPE solver; available: {names}"])
        self.boundaries = sim.model_lists.get("boundary", [])
        self.dim_red = sim.model_lists.get("dimension_reduction", [])
        self.shifting = sim.models.get("shifting")
        self.interface_forces = [m for m in (sim.models.get("surface_tension"), sim.models.get("contact_line"))
                                 if m is not None]
        if np.any(sim.particles.phase == Phase.SOLID) and not any(getattr(b, "handles_walls", False)
                                                                  for b in self.boundaries):
            walls = [e.name for e in sim.registry.entries("boundary") if getattr(e.cls, "handles_walls", False)]
            raise ConfigError([f"models.boundaries: scene {sim.scene.name!r} has wall particles; select a wall "
                               f"boundary (available: {', '.join(walls) or 'none'})"])
        for b in self.boundaries:
            b.setup(sim)
        form = self.params.pressure_force
        if form == "auto":
            f = sim.particles.fluid_mask
            rho = sim.particles.density[f]
            form = "eq6" if rho.size == 0 or np.ptp(rho) == 0.0 else "pair_density"
        self.pressure_form = form
        self.last_solve = None
        self.ppe_failures = 0
        for b in self.boundaries:
            b.before_pairs(sim)
        sim.update_pairs()

    def stages(self) -> list[str]:
        out = ["viscous_force (Morris, Eq. 5)", "predictor (Eq. 20)", "ppe_divergence_free (Eq. 17-19)",
               "corrector (Eq. 21)", "position_update"]
        return out

    def max_dt(self, sim) -> dict[str, float]:
        p = sim.particles
        fluid = p.real_fluid_mask
        vmax = float(np.max(np.linalg.norm(p.velocity[fluid], axis=1))) if fluid.any() else 0.0
        nu = float(np.max(p.viscosity[fluid] / p.density[fluid]))
        out = {"viscous": (0.0625 if self.params.viscous_time == "ab2" else 0.125) * sim.h ** 2 / nu}
        if vmax > 0:
            out["cfl"] = sim.h / vmax
        g = float(np.hypot(*sim.setup.gravity))
        if g > 0:
            out["body_force"] = 0.25 * float(np.sqrt(sim.h / g))  # MODELS-REFERENCE 4.9
        for m in getattr(self, "interface_forces", []):
            out.update(m.max_dt(sim))  # the capillary limit
        return out

    def pair_density(self, p) -> np.ndarray:
        """The density array of the PPE and pressure-force pair coefficients (``wall_density``)."""
        if self.params.wall_density == "particle":
            return p.density
        from porescale.particles import Phase
        from porescale.projection.ppe_matrix import wall_pair_density

        return wall_pair_density(p.density, p.phase == Phase.SOLID)

    # -- the step ------------------------------------------------------------------------
    def predictor(self, sim, dt: float) -> np.ndarray:
        """v* of Eq. 20 for real fluid particles; 0 for walls; ghosts copy their real particle."""
        from porescale.operators import morris_viscous_masked
        from porescale.particles import Phase

        p = sim.particles
        pairs = sim.pairs
        fluid = p.real_fluid_mask
        grad = pairs.grad_corr if self.params.corrected else pairs.grad_w
        acc = np.zeros((p.count, 2))
        morris_viscous_masked(pairs.ptr, pairs.idx, pairs.rij, grad, p.volume, p.density, p.viscosity,
                              p.velocity, self.params.viscous_eta2 * sim.h ** 2, fluid, p.phase != Phase.SOLID, acc)
        for b in self.boundaries:
            b.add_viscous(sim, acc)
        if self.params.viscous_time == "ab2":
            self._adams_bashforth_viscous(p, fluid, acc, dt)
        acc[fluid] += np.asarray(sim.setup.gravity)
        for m in self.interface_forces:  # surface tension (Eq. 7), contact line (Eq. 12)
            m.add_acceleration(sim, acc)
        for d in self.dim_red:
            d.add_acceleration(sim, acc)
        v_star = p.velocity + dt * acc
        damping = None
        for d in self.dim_red:
            c = d.implicit_damping(sim)
            if c is not None:
                damping = c if damping is None else damping + c
        if damping is not None:
            v_star /= (1.0 + dt * np.asarray(damping))[:, None]
        v_star[p.phase == Phase.SOLID] = 0.0
        ghost = p.is_ghost
        if ghost.any():
            v_star[ghost] = v_star[p.ghost_of[ghost]]
        return v_star

    def project(self, sim, v_star: np.ndarray, dt: float) -> None:
        """Solve Eq. 17 (divergence-free source Eq. 19) and correct the velocity (Eq. 21)."""
        from porescale.projection.ppe_matrix import divergence

        p = sim.particles
        sim.fields["v_star"] = v_star
        incremental = self.params.projection == "incremental"
        v_src = v_star
        if incremental:
            from porescale.projection.ppe_matrix import pressure_gradient_force

            acc = pressure_gradient_force(sim.pairs, p.volume, self.pair_density(p), p.pressure,
                                          use_corrected=self.params.corrected, form=self.pressure_form)
            fluid = p.real_fluid_mask
            v_src = v_star.copy()
            v_src[fluid] += self.params.increment_weight * dt * acc[fluid]
            ghost = p.is_ghost
            if ghost.any():
                v_src[ghost] = v_src[p.ghost_of[ghost]]
        div = divergence(sim.pairs, p.volume, v_src, use_corrected=self.params.corrected)
        for b in self.boundaries:
            adjust = getattr(b, "adjust_divergence", None)
            if adjust is not None:
                adjust(sim, v_src, div, self.params.corrected)
        self.solve_pressure(sim, div / dt, dt, out=p.pressure, incremental=incremental)
        self.correct_velocity(sim, v_star, p.pressure, dt)

    def _adams_bashforth_viscous(self, p, fluid, acc, dt: float) -> None:
        """Replace the viscous acceleration ``acc`` (n, 2) of v^n by its second-order Adams-Bashforth
        value over the step, a^n + dt / (2 dt_prev) (a^n - a^{n-1}) (variable step), with each
        particle's own previous value (Lagrangian history, ``viscous_acc_prev``).  Particles with no
        history yet (the first step, inserted particles) keep the Euler value a^n."""
        prev = p.ensure_field("viscous_acc_prev", (2,))
        have = p.ensure_field("viscous_acc_valid")  # 1 where prev holds last step's value, else 0
        dt_prev = getattr(self, "_viscous_dt_prev", None)
        change = acc - prev  # a^n - a^{n-1}
        prev[:] = acc
        if dt_prev:
            acc += ((0.5 * dt / dt_prev) * have)[:, None] * change
        np.copyto(have, fluid)
        self._viscous_dt_prev = float(dt)

    def correct_velocity(self, sim, v_star: np.ndarray, pressure: np.ndarray, dt: float) -> None:
        """v^{n+1} = v* - dt (grad p / rho) (Eq. 21 with the force form of Eq. 6) on real fluid particles."""
        from porescale.projection.ppe_matrix import pressure_gradient_force

        p = sim.particles
        acc = pressure_gradient_force(sim.pairs, p.volume, self.pair_density(p), pressure,
                                      use_corrected=self.params.corrected, form=self.pressure_form)
        fluid = p.real_fluid_rows
        p.velocity[fluid] = v_star[fluid] + dt * acc[fluid]

    def solve_pressure(self, sim, source: np.ndarray, dt: float, out: np.ndarray, auxiliary: bool = False,
                       incremental: bool = False) -> None:
        """Assemble Eq. 18 with the boundaries' terms, solve it for ``source`` (per particle: the
        right-hand side of Eq. 17, zeroed off the fluid rows) and write the result to ``out``
        (unknowns; fixed particles and ghosts follow).  ``auxiliary``: the unknown is a Lagrange
        multiplier (the density-invariance correction of ``dfdi``), not the pressure, so the
        boundaries give homogeneous data (p_w = 0 at open planes, no body force or v* at walls).

        ``incremental``: ``source`` is div(v* - lambda dt grad p^n / rho) / dt and the fluid rows solve
        L p^{n+1} = lambda L p^n + source (lambda = ``increment_weight``; 1: the pressure-increment
        projection L (p^{n+1} - p^n) = source): with A = -L and the known ghost / fixed
        contributions c of the assembled rows (A x = c - b), L p^n = c - A p^n.  The solve is for
        the increment p^{n+1} - p^n.
        Boundary rows (walls, pinned gauge) keep their own equations for the full pressure.  For lambda = 1 a
        fixed point p^{n+1} = p^n has zero source: the corrected velocity is divergence-free in the
        discrete divergence of Eq. 19, not only up to the mismatch of Eq. 18 with it."""
        from porescale.errors import SimulationError
        from porescale.projection.ppe_matrix import assemble_ppe
        from porescale.projection.boundary_terms import PPETerms, apply_row_replacements

        p = sim.particles
        pairs = sim.pairs
        terms = PPETerms.default(p, p.is_ghost)
        terms.auxiliary = auxiliary
        for b in self.boundaries:
            b.ppe_terms(sim, terms)
        # a second solve on the same pairs (dfdi: the density-invariance multiplier, then the
        # pressure) reuses the assembled matrix; only the boundary data are new
        key = (sim.counters["pair_updates"], p.count)
        cached = getattr(self, "_system_cache", None)
        offset = None
        if cached is not None and cached[0] == key:
            from porescale.projection.boundary_terms import boundary_offset

            offset = boundary_offset(cached[1], terms)
        if offset is not None:
            system = cached[1]
            system.rhs_offset = offset
        else:
            system = assemble_ppe(pairs, terms.assembly_volume, self.pair_density(p), sim.h, unknown=terms.unknown,
                                  p_fixed=terms.p_fixed, ghosts=terms.merged_ghosts(),
                                  use_corrected=self.params.corrected, gauge="none", column_order="pairs")
            apply_row_replacements(system, terms.row_replacements, terms.p_fixed)
            self._system_cache = (key, system)
        # selectors of the fluid particles, the unknowns and the fluid rows: whole-array slices
        # when every particle is a fluid unknown (periodic boxes), so that indexing gives views
        # instead of masked gathers (same values; the gathers cost ~0.3 ms a solve)
        f = terms.source_mask
        every = system.nrows == p.count and bool(f.all())
        fluid = slice(None) if every else f
        rows = slice(None) if every else system.rows
        f_rows = slice(None) if every else f[system.rows]
        source = np.array(source, dtype=float, copy=True)
        if not every:
            source[~f] = 0.0
        if not terms.dirichlet:
            # closed system: make the source compatible (left null vector ~ V on the fluid rows,
            # MODELS-REFERENCE 4.8); the small remainder lands in the pinned row
            source[fluid] -= np.average(source[fluid], weights=p.volume[fluid])
        rhs = system.rhs(source)
        x_old = None
        if incremental:
            # solve for the increment d = p^{n+1} - p^n: fluid rows A d = -source, the other rows
            # (walls, ...) A d = their residual at p^n; the relative tolerance then applies to the
            # size of the update, not to the large known boundary terms
            lam = float(getattr(self.params, "increment_weight", 1.0))
            x_old = out[rows].copy()
            ap = system.matrix @ x_old
            rhs[f_rows] += lam * (ap[f_rows] - system.rhs_offset[f_rows])
            rhs -= ap
        pinned = -1
        if not terms.dirichlet:
            pinned = _pin_first(system, terms.source_mask)
            rhs[pinned] = 0.0
        def _gauged(x0):
            # the pinned row reads x_k = 0: shift the warm start to it, or the first iteration only
            # removes the offset (measured: a start residual of 5.3 ||b|| on Taylor-Green)
            if pinned >= 0:
                x0 -= x0[pinned]
            return x0

        if incremental:  # warm start: the last step's increment, kept per particle
            last = p.ensure_field("pressure_increment")
            res = self.solver.solve(system.matrix, rhs, x0=_gauged(last[rows].copy()))
            if not every:
                last[:] = 0.0
            last[rows] = res.x
            res.x = res.x + x_old
        else:
            res = self.solver.solve(system.matrix, rhs, x0=_gauged(out[rows].copy()))
        self.last_solve = res
        if not res.converged:
            self.ppe_failures += 1
            if self.ppe_failures > self.params.max_ppe_failures:
                raise SimulationError(
                    f"step {sim.step + 1}, t = {sim.time + dt:.6g} s: PPE did not converge "
                    f"(residual {res.residual:.3g} after {res.iterations} iterations)",
                    sim.step + 1, sim.time + dt, "PPE not converged")
        system.pressure(res.x, out=out)
        if pinned >= 0:  # closed system: pressure defined up to a constant; zero fluid mean
            out[slice(None) if every else terms.unknown] -= np.average(out[fluid], weights=p.volume[fluid])
        if not auxiliary:  # ``out`` is the pressure field: ghosts and boundaries follow
            for b in self.boundaries:
                b.after_solve(sim)
        else:
            ghost = np.flatnonzero(p.is_ghost)
            if ghost.size:  # homogeneous mirror: Eq. 22 with p_w = 0
                out[ghost] = -out[p.ghost_of[ghost]]
                for b in self.boundaries:
                    fill = getattr(b, "fill_ghosts_homogeneous", None)
                    if fill is not None:
                        fill(sim, out)

    def advance(self, sim, dt: float) -> None:
        p = sim.particles
        fluid = p.real_fluid_mask
        v_old = p.velocity[fluid].copy()
        v_star = self.predictor(sim, dt)
        self.project(sim, v_star, dt)
        if self.shifting is not None:
            # shift while the pair cache of the start-of-step positions is current, so that one
            # pair update per step serves everything (measured: 801 -> 401 updates on Taylor-Green)
            self.shifting.shift(sim, dt)
        self.move(sim, v_old, dt)

    def move(self, sim, v_old: np.ndarray, dt: float) -> None:
        p = sim.particles
        fluid = p.real_fluid_mask
        if self.params.position_update == "trapezoidal":
            self.drift(sim, 0.5 * dt * (v_old + p.velocity[fluid]))
        else:
            self.drift(sim, dt * p.velocity[fluid])

    def drift(self, sim, displacement: np.ndarray) -> None:
        """Move the real fluid particles by ``displacement`` (rows of the real fluid mask), then
        boundaries (outflow, inflow, ghosts) and new pairs."""
        p = sim.particles
        p.position[p.real_fluid_rows] += displacement
        sim._wrap_periodic()
        for b in self.boundaries:
            b.after_move(sim)
        for b in self.boundaries:
            b.before_pairs(sim)
        sim.update_pairs()

    def diagnostics(self, sim) -> dict[str, float]:
        out = {}
        for b in getattr(self, "boundaries", []):
            diag = getattr(b, "diagnostics", None)
            if diag is not None:
                out.update(diag(sim))
        for m in getattr(self, "interface_forces", []):
            out.update(m.diagnostics(sim))
        r = self.last_solve
        if r is not None:
            out.update({"ppe_iterations": float(r.iterations), "ppe_residual": float(r.residual),
                        "ppe_setup_time": float(r.setup_time), "ppe_solve_time": float(r.solve_time)})
            if self.direct_fallback:
                out["ppe_fallback"] = float(getattr(r, "fallback", False))
        return out

    @property
    def direct_fallback(self) -> bool:
        """Whether the PPE solver falls back to a direct solve (its ``fallback: direct``)."""
        return getattr(getattr(getattr(self, "solver", None), "params", None), "fallback", "none") == "direct"


def _pin_first(system, fluid_mask: np.ndarray) -> int:
    """Replace the row of the first fluid unknown by p = 0 (gauge of a closed system)."""
    import scipy.sparse as sp

    rows = system.rows
    cand = np.flatnonzero(fluid_mask[rows])
    k = int(cand[0]) if cand.size else 0
    from porescale.projection.ppe_matrix import matrix_diagonal

    A = system.matrix.tocsr()
    scale = getattr(system, "pin_scale", None)
    if scale is None or getattr(system, "pin_row", None) != k:
        d = np.abs(matrix_diagonal(A))
        scale = float(np.median(d[d > 0])) if np.any(d > 0) else 1.0  # same size as the other rows
    system.pin_scale, system.pin_row = scale, k
    s, e = int(A.indptr[k]), int(A.indptr[k + 1])
    hit = np.flatnonzero(A.indices[s:e] == k)
    if hit.size:  # edit the row in place: p_k = 0
        A.data[s:e] = 0.0
        A.data[s + int(hit[0])] = scale
        system.matrix = A
        return k
    keep = np.ones(A.shape[0])
    keep[k] = 0.0
    E = sp.csr_matrix(([scale], ([k], [k])), shape=A.shape)
    system.matrix = (sp.diags(keep) @ A + E).tocsr()
    return k


@hookimpl
def porescale_schemes():
    return [PrescribedMotion, DivergenceFree]
