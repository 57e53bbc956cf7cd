"""The pressure projection of the ISPH schemes, in one place (Kunz et al. 2015 Eq. 17-22, 6).

A scheme owns one :class:`PressureProjection` and calls it with a source; the projection
assembles the Eq. 18 matrix with the boundaries' terms (``BoundaryBase.ppe_terms``:
unknowns, fixed pressures, Eq. 22 ghosts, replaced wall rows), fixes the gauge of a closed
system (``porescale.projection.gauge``), warm-starts and runs the selected pressure solver, stops
the run after too many failed solves, lets the boundaries follow the solution (``after_solve``,
``fill_ghosts_homogeneous``) and computes the pressure force (Eq. 6 or its pair-density form).
Its report (:meth:`diagnostics`) is the scheme's PPE diagnostics.

The route of a solve: scheme -> :meth:`PressureProjection.solve` -> solver, with boundary
callbacks only.  :meth:`project` is the divergence-free projection (Eq. 17 left, 19, 21) that
the ``df`` and ``dfdi`` schemes share; ``di`` and ``dfdi`` call :meth:`solve` with a
density-invariance source.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from porescale.errors import SimulationError
from porescale.particles import Phase
from porescale.projection import gauge
from porescale.projection.boundary_terms import PPETerms, apply_row_replacements, boundary_offset
from porescale.projection.ppe_matrix import assemble_ppe, divergence, pressure_gradient_force, wall_pair_density

__all__ = ["PressureProjection"]


class PressureProjection:
    """Assembly, gauge, solve and pressure force of the ISPH projection.

    Parameters
    ----------
    solver : PressureSolverBase
        The selected pressure solver.
    corrected : bool
        Use the corrected gradient (``pairs.grad_corr``) in Eq. 18, 19 and 6.
    pressure_force : "auto" | "eq6" | "pair_density"
        Kunz Eq. 6, or the Eq. 18 pair density 2 / (rho_i + rho_j) (consistent with the PPE across
        a density jump); "auto": Eq. 6 when all fluid particles have one density, else pair_density.
    wall_density : "particle" | "fluid"
        Density of a wall particle in the pair coefficients: its own, or its fluid partner's.
    max_failures : int
        Non-converged solves tolerated before the run stops.
    operator : "approximate" | "exact"
        The divergence-free projection with the Eq. 18 Laplacian (Kunz), or with the divergence of
        the adjoint pressure force (``porescale.projection.exact``): the projected velocity then
        has zero discrete divergence and conserves volume.
    """

    def __init__(self, solver, corrected: bool = True,
                 pressure_force: Literal["auto", "eq6", "pair_density"] = "auto",
                 wall_density: Literal["particle", "fluid"] = "particle", max_failures: int = 0,
                 operator: Literal["approximate", "exact"] = "approximate"):
        self.solver = solver
        self.operator = operator
        self._exact_solver = None
        self.corrected = bool(corrected)
        self.pressure_force = pressure_force
        self.wall_density = wall_density
        self.max_failures = int(max_failures)
        self.form = pressure_force
        self.failures = 0
        self.last: dict[str, object] = {}  # the last SolveResult of each label
        self._system_cache = None

    def __getstate__(self):
        """A checkpoint drops the assembled system: the next solve is on new pairs anyway."""
        return dict(self.__dict__, _system_cache=None)

    @classmethod
    def for_simulation(cls, sim, **options) -> "PressureProjection":
        """The projection with the run's selected pressure solver (a ConfigError lists the
        installed ones when none is selected); ``options`` as for the constructor."""
        solvers = sim.selected("pressure_solver")
        if not solvers:
            from porescale.errors import ConfigError

            names = ", ".join(sim.registry.names("pressure_solver"))
            raise ConfigError([f"models.pressure_solver: scheme {sim.scheme.name!r} needs a PPE solver; "
                               f"available: {names}"])
        proj = cls(solvers[0], **options)
        proj.setup(sim)
        return proj

    def setup(self, sim) -> None:
        """Resolve ``pressure_force: auto`` from the fluid densities of the initial state."""
        form = self.pressure_force
        if form == "auto":
            f = sim.particles.fluid_mask
            rho = sim.particles.density[f]
            form = "eq6" if rho.size == 0 or np.ptp(rho) == 0.0 else "pair_density"
        self.form = form

    # -- operators --------------------------------------------------------------------------
    def pair_density(self, p) -> np.ndarray:
        """The density array of the PPE and pressure-force pair coefficients (``wall_density``)."""
        if self.wall_density == "particle":
            return p.density
        return wall_pair_density(p.density, p.phase == Phase.SOLID)

    def divergence(self, sim, velocity: np.ndarray) -> np.ndarray:
        """div v of Eq. 19 per particle, with every boundary's ``adjust_divergence``."""
        div = divergence(sim.pairs, sim.particles.volume, velocity, use_corrected=self.corrected)
        for b in sim.selected("boundary"):
            b.adjust_divergence(sim, velocity, div)
        return div

    def pressure_acceleration(self, sim, pressure: np.ndarray) -> np.ndarray:
        """-grad p / rho per particle (Eq. 6, or its pair-density form) [m/s^2]."""
        p = sim.particles
        return pressure_gradient_force(sim.pairs, p.volume, self.pair_density(p), pressure,
                                       use_corrected=self.corrected, form=self.form)

    def correct_velocity(self, sim, v_star: np.ndarray, pressure: np.ndarray, dt: float) -> None:
        """v^{n+1} = v* - dt grad p / rho (Eq. 21) on the real fluid particles."""
        acc = self.pressure_acceleration(sim, pressure)
        fluid = sim.particles.real_fluid_rows
        sim.particles.velocity[fluid] = v_star[fluid] + dt * acc[fluid]

    # -- the divergence-free projection -------------------------------------------------------
    def project(self, sim, v_star: np.ndarray, dt: float, increment_weight: float | None = None) -> None:
        """Solve Eq. 17 with the divergence-free source (Eq. 19) for the pressure and correct the
        velocity (Eq. 21).

        ``increment_weight`` (lambda; None: the standard projection): the incremental projection,
        whose predictor carries -lambda grad p^n / rho, so the PPE solves for the increment and a
        steady state satisfies div(v* - dt grad p / rho) = 0 in the discrete divergence of Eq. 19."""
        if self.operator == "exact":
            self._project_exact(sim, v_star, dt)
            return
        p = sim.particles
        sim.fields["v_star"] = v_star
        v_src = v_star
        if increment_weight is not None:
            acc = self.pressure_acceleration(sim, p.pressure)
            fluid = p.real_fluid_mask
            v_src = v_star.copy()
            v_src[fluid] += increment_weight * dt * acc[fluid]
            ghost = p.is_ghost
            if ghost.any():
                v_src[ghost] = v_src[p.ghost_of[ghost]]
        div = self.divergence(sim, v_src)
        self.solve(sim, div / dt, dt, out=p.pressure, increment_weight=increment_weight)
        self.correct_velocity(sim, v_star, p.pressure, dt)

    def _project_exact(self, sim, v_star: np.ndarray, dt: float) -> None:
        """The exact projection (``porescale.projection.exact``): solve dt B M^-1 B^T y = dt B g_w - B v*
        for y = V p on the fluid and the wall particles next to it, then v = v* - dt G p.  The
        solve has its own solver instance (its setup is not the Eq. 18 matrix's); an unanchored
        system (no open plane) has its first unknown pinned to 0.  The ghosts follow the pressure
        as after any solve (``after_solve``)."""
        import copy

        from porescale.projection.exact import ExactSystem

        p = sim.particles
        sim.fields["v_star"] = v_star
        system = ExactSystem(sim, self.corrected, dt)
        if self._exact_solver is None:
            self._exact_solver = copy.deepcopy(self.solver)
        matrix, rhs = system.matrix, system.rhs(v_star[system.fluid], dt)
        x0 = p.pressure[system.unknowns] * system.volume
        if not system.anchored:  # the gauge: y_0 = 0, row and column 0 replaced (stays symmetric)
            matrix = matrix.tolil()
            matrix[0, :] = 0.0
            matrix[:, 0] = 0.0
            matrix[0, 0] = 1.0
            matrix = matrix.tocsr()
            rhs[0] = 0.0
            x0[0] = 0.0
        matrix.porescale_row_ids = p.ident[system.unknowns]
        res = self._exact_solver.solve(matrix, rhs, x0=x0)
        self.last["ppe"] = res
        if not res.converged:
            self.failures += 1
            if self.failures > self.max_failures:
                from porescale.failures import simulation_failure

                raise simulation_failure(sim, "PPE did not converge", f"exact projection: residual "
                                         f"{res.residual:.3g} after {res.iterations} iterations", [], [], "",
                                         step=sim.step_count + 1, time=sim.time + dt)
        pressure = res.x / system.volume
        if not system.anchored:
            f = system.fluid
            pressure -= np.sum(p.volume[f] * pressure[:f.size]) / np.sum(p.volume[f])
        p.pressure[system.unknowns] = pressure
        for b in sim.selected("boundary"):
            b.after_solve(sim)
        acc = system.acceleration(res.x)
        p.velocity[system.fluid] = v_star[system.fluid] - dt * acc

    # -- one solve ----------------------------------------------------------------------------
    def _system(self, sim, terms):
        """The assembled system for ``terms``: a second solve on the same pairs (dfdi: the
        density-invariance multiplier, then the pressure) reuses the matrix; only the boundary
        data are new."""
        p = sim.particles
        key = (sim.counters["pair_updates"], p.count)
        cached = self._system_cache
        offset = None
        if cached is not None and cached[0] == key:
            offset = boundary_offset(cached[1], terms)
        if offset is not None:
            system = cached[1]
            system.rhs_offset = offset
            return system
        # release the previous step's matrix before the new one is assembled (one matrix at the peak)
        self._system_cache = cached = None
        system = assemble_ppe(sim.pairs, terms.assembly_volume, self.pair_density(p), sim.h, unknown=terms.unknown,
                              p_fixed=terms.p_fixed, ghosts=terms.merged_ghosts(), use_corrected=self.corrected,
                              column_order="pairs")
        apply_row_replacements(system, terms.row_replacements, terms.p_fixed)
        self._system_cache = (key, system)
        return system

    def solve(self, sim, source: np.ndarray, dt: float, out: np.ndarray, auxiliary: bool = False,
              increment_weight: float | None = None, label: str = "ppe", tol: float | None = None):
        """Solve Eq. 17 with Eq. 18 and the boundaries' terms for ``source`` and write the result to ``out``.

        ``source`` is per particle (the right-hand side of Eq. 17; zeroed off the fluid rows);
        ``out`` receives the unknowns, and the fixed particles and ghosts follow.  ``auxiliary``:
        the unknown is a Lagrange multiplier (the density-invariance correction of ``dfdi``), not
        the pressure, so the boundaries give homogeneous data (p_w = 0 at open planes, no body
        force or v* at walls) and the ghosts take the homogeneous mirror values.

        ``increment_weight`` lambda: ``source`` is div(v* - lambda dt grad p^n / rho) / dt and the
        fluid rows solve L p^{n+1} = lambda L p^n + source; with A = -L and the known ghost / fixed
        contributions c of the assembled rows (A x = c - b), L p^n = c - A p^n.  The solve is for the
        increment p^{n+1} - p^n, so the relative tolerance applies to the size of the update.
        Boundary rows (walls, the gauge row) keep their own equations for the full pressure.

        ``tol``: the relative residual of this solve (None: the solver's own tolerance).

        Returns the solver's ``SolveResult`` (also kept under ``label`` for :meth:`diagnostics`).
        """
        p = sim.particles
        terms = PPETerms.default(p, p.is_ghost)
        terms.auxiliary = auxiliary
        for b in sim.selected("boundary"):
            b.ppe_terms(sim, terms)
        system = self._system(sim, terms)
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
            gauge.compatible_source(source, fluid, p.volume)
        rhs = system.rhs(source)
        x_old = None
        if increment_weight is not None:
            x_old = out[rows].copy()
            ap = system.matrix @ x_old
            rhs[f_rows] += increment_weight * (ap[f_rows] - system.rhs_offset[f_rows])
            rhs -= ap
        pinned = -1
        if not terms.dirichlet:
            pinned = gauge.pin_first(system, terms.source_mask)
            rhs[pinned] = 0.0

        def gauged(x0):
            # the pinned row reads x_k = 0: shift the warm start to it, or the first iteration only
            # removes the offset (measured: a start residual of 5.3 ||b|| on Taylor-Green)
            if pinned >= 0:
                x0 -= x0[pinned]
            return x0

        extra = {} if tol is None else {"tol": tol}
        # the particle of every row, by identity: a solver that reuses its setup across steps
        # (``reuse: remap``) carries it over to inserted and removed unknowns with it
        system.matrix.porescale_row_ids = p.ident[system.rows]
        if increment_weight is not None:  # warm start: the last step's increment, kept per particle
            last = p.ensure_field("pressure_increment")
            x0 = gauged(last[rows].copy())
            res = self.solver.solve(system.matrix, rhs, x0=x0, **extra)
            if not every:
                last[:] = 0.0
            last[rows] = res.x
            x_solved = res.x
            res.x = res.x + x_old
        else:
            x0 = gauged(out[rows].copy())
            res = self.solver.solve(system.matrix, rhs, x0=x0, **extra)
            x_solved = res.x
        self.last[label] = res
        if not res.converged:
            self.failures += 1
            if self.failures > self.max_failures:
                raise self._failure(sim, dt, label, system, rhs, x0, x_solved, res, tol)
        system.pressure(res.x, out=out)
        if pinned >= 0:  # closed system: pressure defined up to a constant; zero fluid mean
            gauge.remove_mean(out, slice(None) if every else terms.unknown, fluid, p.volume)
        if not auxiliary:  # ``out`` is the pressure field: ghosts and boundaries follow
            for b in sim.selected("boundary"):
                b.after_solve(sim)
        else:
            ghost = np.flatnonzero(p.is_ghost)
            if ghost.size:  # homogeneous mirror: Eq. 22 with p_w = 0
                out[ghost] = -out[p.ghost_of[ghost]]
                for b in sim.selected("boundary"):
                    b.fill_ghosts_homogeneous(sim, out)
        return res

    def _failure(self, sim, dt, label, system, rhs, x0, x, res, tol) -> SimulationError:
        """The failure of a solve that missed its tolerance: whether the residual grew from the
        warm start's (diverged) or fell too little (stagnated), and the particles of the rows with
        the largest residual |b - A x|_i / ||b||.  Two products with the matrix, on failure only."""
        from porescale.failures import largest, simulation_failure

        step = sim.step_count + 1
        normb = float(np.linalg.norm(rhs))
        scale = normb if normb > 0.0 else 1.0
        with np.errstate(all="ignore"):
            r0 = float(np.linalg.norm(rhs - system.matrix @ x0)) / scale
            r = np.abs(rhs - system.matrix @ np.asarray(x, dtype=float)) / scale
        final = float(res.residual)
        target = self.solver.tolerance() if tol is None else tol
        target_text = f"; tol {target:.3g}" if target is not None else ""
        if not np.isfinite(final) or not final < r0:
            how = (f"the residual diverged (grew from {r0:.3g} at the warm start to {final:.3g} after "
                   f"{res.iterations} iterations{target_text})")
        else:
            how = (f"the residual stagnated (fell from {r0:.3g} at the warm start to only {final:.3g} after "
                   f"{res.iterations} iterations{target_text})")
        k = largest(r)
        return simulation_failure(sim, "PPE did not converge", f"{label} solve: {how}", system.rows[k], r[k],
                                  "row residual [-]", label="worst rows", step=step, time=sim.time + dt)

    # -- report -------------------------------------------------------------------------------
    def diagnostics(self, label: str = "ppe", timing: bool = True) -> dict[str, float]:
        """``{label}_iterations``, ``_residual`` (+ ``_setup_time``, ``_solve_time``) of the last solve
        of ``label``, and ``{label}_fallback`` where the solver reports one."""
        r = self.last.get(label)
        if r is None:
            return {}
        out = {f"{label}_iterations": float(r.iterations), f"{label}_residual": float(r.residual)}
        if timing:
            out.update({f"{label}_setup_time": float(r.setup_time), f"{label}_solve_time": float(r.solve_time)})
        if self.solver.reports_fallback():
            out[f"{label}_fallback"] = float(r.fallback)
        return out
