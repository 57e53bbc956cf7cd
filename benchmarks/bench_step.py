"""Microseconds per particle-step of the full single-phase ISPH step, with each stage's share.

Case (default): the Taylor–Green vortex of ``configs/validation/taylor_green.yaml`` (periodic unit
box, Re = 100, Wendland C2, h/dx = 2.1, Bonet–Lok, ``df``, ``xu2009`` shifting, ``pyamg_bicgstab``
with the config's settings) at ``--per-side`` 316 particles a side (99 856 particles), dt fixed
at ``--dt`` (5e-4: below the viscous limit 0.125 h^2/nu = 5.5e-4 at this resolution).  The run does
``--warmup`` steps (hierarchy build, first calls), then ``--steps`` measured steps; ``--set``
overrides any config field (e.g. another PPE solver setting, or another scene such as Poiseuille).

Timing: each stage is timed by a wrapper the benchmark puts around the function that does it
(nothing that is computed changes, and no source file is edited).  Wrappers nest; each stage
gets its *exclusive* time (the time of the stages called inside it is subtracted), wall time
(``perf_counter``) and process CPU time (``process_time``), so the shares add up to the whole
measured window.  The window runs from the end of step ``warmup`` to the end of the last step
(``porescale_after_step`` hook), so it contains whole steps: dt choice, the scheme's step,
wrap/checks, diagnostics, the HDF5 diagnostics row and the snapshots due (``output.every``).
Stages:

* neighbours / pair cache / kernel correction / fields: ``Simulation.update_pairs`` split by
  the engine's own timers (``sim.timers``);
* viscous force + predictor: ``scheme.predictor.velocity`` (Morris viscous term, v*; ``porescale.predictor``);
* PPE assembly: ``porescale.projection.ppe_matrix.assemble_ppe`` + ``porescale.projection.boundary_terms.apply_row_replacements``
  + ``PPETerms.default``;
* PPE solve: the solver plugin's ``solve``;
* divergence (source) and pressure force: ``porescale.projection.ppe_matrix.divergence`` /
  ``pressure_gradient_force``; "projection, rest" is what else the core projection
  (``porescale.projection.PressureProjection``: ``project`` and ``solve``) does (source masking,
  gauge pin, pressure scatter, corrector);
* shifting: the shifting plugin's ``shift``;
* boundaries: every method of the boundary plugins;
* diagnostics: ``Simulation.compute_diagnostics``; output: ``RunWriter.append_diagnostics`` and
  ``write_snapshot``;
* engine rest: whatever is left of the window (dt choice, position update, periodic wrap,
  finite checks, hooks).

The warm-start residual of every PPE solve (||b - A x0|| / ||b||) is recorded outside the timed
window (its cost is excluded from all stages).

    NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python \\
        benchmarks/bench_step.py [--per-side 316] [--steps 30] [--warmup 5] [--set PATH=VALUE ...] [--json OUT]

Two-phase with walls and contact lines (docs/performance.md): ``--config
configs/two_phase/wall_drop.yaml --size-param scene.params.particles_across --per-side 260 --dt 0``
(99 864 particles, 7 450 of them wall).  ``us_per_particle_step_*`` divide by all particles, fluid
and solid; ``us_per_fluid_particle_step_cpu`` by the fluid ones.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.config import load_config  # noqa: E402
from porescale.engine import Simulation  # noqa: E402
from porescale.hooks import hookimpl  # noqa: E402
from porescale.registry import get_registry  # noqa: E402

CONFIG = ROOT / "configs" / "validation" / "taylor_green.yaml"

STAGE_ORDER = ["neighbours", "pair cache", "kernel correction (Bonet-Lok)", "fields", "viscous force + predictor",
               "PPE assembly", "PPE solve", "divergence (PPE source)", "pressure force", "projection, rest",
               "shifting", "boundaries", "diagnostics", "output (HDF5)", "engine rest"]


class Timers:
    """Exclusive wall and CPU time per label; active only while ``on``."""

    def __init__(self):
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self.stack: list[list[float]] = []  # [wall child time, cpu child time] per open frame
        self.on = False
        self._undo: list = []

    def wrap(self, obj, name: str, label: str) -> None:
        fn = getattr(obj, name, None)
        if fn is None or getattr(fn, "_bench_wrapped", False):
            return
        timers = self

        def timed(*a, **k):
            if not timers.on:
                return fn(*a, **k)
            timers.stack.append([0.0, 0.0])
            w0, c0 = time.perf_counter(), time.process_time()
            try:
                return fn(*a, **k)
            finally:
                dw, dc = time.perf_counter() - w0, time.process_time() - c0
                child = timers.stack.pop()
                timers.wall[label] = timers.wall.get(label, 0.0) + dw - child[0]
                timers.cpu[label] = timers.cpu.get(label, 0.0) + dc - child[1]
                timers.calls[label] = timers.calls.get(label, 0) + 1
                if timers.stack:
                    timers.stack[-1][0] += dw
                    timers.stack[-1][1] += dc

        timed._bench_wrapped = True
        raw = getattr(obj, "__dict__", {}).get(name)  # the class/module entry itself (classmethods stay so)
        self._undo.append((obj, name, raw))
        setattr(obj, name, timed)

    def exclude(self, seconds_wall: float, seconds_cpu: float) -> None:
        """Time spent by the benchmark itself inside an open frame: not charged to that frame."""
        if self.stack:
            self.stack[-1][0] += seconds_wall
            self.stack[-1][1] += seconds_cpu

    def unwrap(self) -> None:
        for obj, name, orig in reversed(self._undo):
            if orig is None:
                try:
                    delattr(obj, name)
                except AttributeError:
                    pass
            else:
                setattr(obj, name, orig)
        self._undo.clear()


class Window:
    """after_step hook: opens the measured window after ``warmup`` steps, closes it at the end."""

    def __init__(self, timers: Timers, warmup: int, steps: int):
        self.timers, self.warmup, self.last = timers, warmup, warmup + steps
        self.t0 = self.c0 = self.t1 = self.c1 = None
        self.pairs_at_open = None
        self.contact_line = None

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count == self.warmup:
            self.pairs_at_open = dict(sim.timers)
            self.timers.on = True
            self.t0, self.c0 = time.perf_counter(), time.process_time()
        elif sim.step_count == self.last:
            self.t1, self.c1 = time.perf_counter(), time.process_time()
            self.timers.on = False
            self.pairs_at_close = dict(sim.timers)
            cl = sim.selected("contact_line")  # after the window: is there a contact line doing work?
            self.contact_line = cl[0].diagnostics(sim) if cl else None
            self.timers.unwrap()  # the run's final checkpoint pickles the models: no wrappers left on them


def _gauge_shift(matrix, rhs, x0):
    """x0 minus its value at the gauge-pinned unknown (a row with only its diagonal and rhs 0), so
    that the pinned row starts with zero residual (experiment ``--gauge-x0``; the scheme's warm start
    is the zero-mean pressure, whose pinned entry is not 0)."""
    A = matrix.tocsr()
    cand = [k for k in np.flatnonzero(np.asarray(rhs) == 0.0)[:1000]
            if np.count_nonzero(A.data[A.indptr[k]:A.indptr[k + 1]]) == 1]
    if len(cand) != 1:
        return x0
    return np.asarray(x0, dtype=np.float64) - float(x0[cand[0]])


def instrument(sim, timers: Timers, residuals: list, gauge_x0: bool = False, solve_iters: list | None = None) -> None:
    import porescale.io as io
    import porescale.projection.core as core

    sch = sim.scheme
    timers.wrap(sim, "update_pairs", "update_pairs")
    timers.wrap(sch.predictor, "velocity", "viscous force + predictor")
    timers.wrap(sch.projection, "project", "projection, rest")
    timers.wrap(sch.projection, "solve", "projection, rest")
    timers.wrap(core, "assemble_ppe", "PPE assembly")
    timers.wrap(core, "apply_row_replacements", "PPE assembly")
    timers.wrap(core.PPETerms, "default", "PPE assembly")
    timers.wrap(core, "divergence", "divergence (PPE source)")
    timers.wrap(core, "pressure_gradient_force", "pressure force")
    solver = sch.projection.solver
    if solver is not None:
        timers.wrap(solver, "solve", "PPE solve")
        timed_solve = solver.solve

        def solve_with_r0(matrix, rhs, x0=None, **options):
            # warm-start residual, outside every stage's time
            w0, c0 = time.perf_counter(), time.process_time()
            if gauge_x0 and x0 is not None:
                x0 = _gauge_shift(matrix, rhs, x0)
            if timers.on and x0 is not None:
                b = np.asarray(rhs, dtype=np.float64)
                nb = float(np.linalg.norm(b))
                if nb > 0:
                    residuals.append(float(np.linalg.norm(b - matrix @ np.asarray(x0, dtype=np.float64)) / nb))
            timers.exclude(time.perf_counter() - w0, time.process_time() - c0)
            res = timed_solve(matrix, rhs, x0=x0, **options)
            if timers.on and solve_iters is not None:
                solve_iters.append(int(res.iterations))
            return res

        solver.solve = solve_with_r0
    for shifting in sim.selected("shifting"):
        timers.wrap(shifting, "shift", "shifting")
    for kind, label in (("surface_tension", "surface tension"), ("contact_line", "contact line")):
        for model in sim.selected(kind):
            timers.wrap(model, "add_acceleration", label)
    if sch.name in ("di", "dfdi"):
        timers.wrap(sch, "density_source", "number density (DI source)")
    timers.wrap(sim, "move_fluid", "drift (move_fluid)")
    for b in sim.selected("boundary"):
        for m in ("before_pairs", "after_move", "ppe_terms", "add_viscous", "after_solve", "adjust_divergence",
                  "diagnostics"):
            timers.wrap(b, m, "boundaries")
    timers.wrap(sim, "compute_diagnostics", "diagnostics")
    timers.wrap(io.RunWriter, "append_diagnostics", "output (HDF5)")
    timers.wrap(io.RunWriter, "write_snapshot", "output (HDF5)")
    timers.wrap(sim, "choose_dt", "engine rest")


def run(args) -> dict:
    config = Path(args.config) if args.config else CONFIG
    size = args.size_param
    dt_set = [f"time.dt={args.dt}"] if args.dt > 0 else []
    overrides = [f"{size}={args.per_side}"] + dt_set + [
                 f"time.max_steps={args.warmup + args.steps}", "time.t_end=1000.0",
                 f"output.every={args.output_every}", "output.progress='off'"] + list(args.set)
    reg = get_registry()
    with tempfile.TemporaryDirectory(prefix="bench_step_") as tmp:
        # numba cache load / first calls on a small copy of the case
        small = [o for o in overrides if not o.startswith((size, "time.max_steps"))]
        warm = Simulation(load_config(config, small + [f"{size}=40", "time.max_steps=3"],
                                      registry=reg), reg, out_dir=Path(tmp) / "warm")
        warm.run()
        del warm
        t0 = time.perf_counter()
        timers = Timers()
        window = Window(timers, args.warmup, args.steps)
        sim = Simulation(load_config(config, overrides, registry=reg), reg, out_dir=Path(tmp) / "run",
                         observers=[window])
        build_s = time.perf_counter() - t0
        residuals: list[float] = []
        solve_iters: list[int] = []
        instrument(sim, timers, residuals, args.gauge_x0, solve_iters)
        iters: list[int] = []
        rebuilds = [0]
        solver = sim.scheme.projection.solver

        class Counter:
            @hookimpl
            def porescale_after_step(self, sim):
                r = sim.scheme.projection.last.get("ppe")
                if timers.on and r is not None:
                    iters.append(int(r.iterations))
                    rebuilds[0] += int(not r.reused_hierarchy)

        counter = Counter()
        sim.pm.register(counter)
        try:
            summary = sim.run()
        finally:
            sim.pm.unregister(counter)
            timers.unwrap()
    from porescale.particles import Phase

    n_fluid = int(np.count_nonzero(sim.particles.fluid_mask))
    n_solid = int(np.count_nonzero(sim.particles.phase == Phase.SOLID))
    if window.t1 is None:
        raise SystemExit(f"run ended before the measured window closed: {summary['status']}")
    wall, cpu = window.t1 - window.t0, window.c1 - window.c0
    # split update_pairs by the engine's own timers (wall); CPU in the same proportions
    up_w, up_c = timers.wall.pop("update_pairs", 0.0), timers.cpu.pop("update_pairs", 0.0)
    parts = {k: window.pairs_at_close.get(k, 0.0) - window.pairs_at_open.get(k, 0.0)
             for k in ("neighbours", "pair_cache", "kernel_correction", "fields")}
    tot = sum(parts.values()) or 1.0
    names = {"neighbours": "neighbours", "pair_cache": "pair cache",
             "kernel_correction": "kernel correction (Bonet-Lok)", "fields": "fields"}
    for k, v in parts.items():
        timers.wall[names[k]] = up_w * v / tot
        timers.cpu[names[k]] = up_c * v / tot
    timers.wall["engine rest"] = timers.wall.get("engine rest", 0.0) + wall - sum(timers.wall.values())
    timers.cpu["engine rest"] = timers.cpu.get("engine rest", 0.0) + cpu - sum(timers.cpu.values())
    n = int(summary["particles"])
    ps = n * args.steps
    return {
        "case": str(config), "overrides": overrides, "gauge_x0": args.gauge_x0, "particles": n, "steps": args.steps,
        "warmup": args.warmup, "status": summary["status"], "build_s": build_s,
        "wall_s": wall, "cpu_s": cpu, "us_per_particle_step_wall": 1e6 * wall / ps,
        "us_per_particle_step_cpu": 1e6 * cpu / ps, "us_per_fluid_particle_step_cpu": 1e6 * cpu / (n_fluid * args.steps),
        "stages_wall_s": timers.wall, "stages_cpu_s": timers.cpu, "calls": timers.calls,
        "ppe_iterations_mean": float(np.mean(iters)) if iters else None,  # of the last solve of each step
        "ppe_solves": len(solve_iters), "ppe_iterations_per_solve": float(np.mean(solve_iters)) if solve_iters else None,
        "ppe_iterations_per_step": float(np.sum(solve_iters)) / args.steps if solve_iters else None,
        "particles_fluid": n_fluid, "particles_solid": n_solid, "contact_line_at_end": window.contact_line,
        "ppe_rebuilds": rebuilds[0], "ppe_r0_median": float(np.median(residuals)) if residuals else None,
        "ppe_r0_max": float(np.max(residuals)) if residuals else None,
        "solver": type(solver).__name__ if solver is not None else None,
        "solver_params": solver.params.model_dump() if solver is not None else None,
        "reference_errors": summary.get("reference_errors"),
        "threads": os.environ.get("NUMBA_NUM_THREADS", "default"), "machine": platform.processor() or platform.machine(),
    }


def markdown(r: dict) -> str:
    ps = r["particles"] * r["steps"]
    lines = [f"{r['particles']} particles ({r['particles_fluid']} fluid, {r['particles_solid']} solid), {r['steps']} steps after {r['warmup']} warm-up steps, numba threads "
             f"{r['threads']}; overrides: `{' '.join(r['overrides'])}`"
             + ("; warm start shifted to the gauge (--gauge-x0)" if r["gauge_x0"] else ""), "",
             f"**{r['us_per_particle_step_cpu']:.2f} us per particle-step (CPU)**, "
             f"{r['us_per_particle_step_wall']:.2f} us (wall) per particle (fluid and solid); "
             f"{r['us_per_fluid_particle_step_cpu']:.2f} us (CPU) per fluid particle-step; "
             f"{r['cpu_s'] / r['steps']:.3f} s CPU per step; "
             + (f"PPE: {r['ppe_iterations_mean']:.2f} iterations in the last solve of a step "
                f"({r['ppe_solves']} solves, {r['ppe_iterations_per_solve']:.2f} iterations a solve, "
                f"{r['ppe_iterations_per_step']:.2f} a step), {r['ppe_rebuilds']} hierarchy builds in the "
                f"window, warm-start residual median {r['ppe_r0_median']:.2g} (max {r['ppe_r0_max']:.2g})."
                if r["ppe_solves"] else "no PPE solve.")
             + (f" Contact line at the end: {r['contact_line_at_end']}." if r["contact_line_at_end"] else ""), "",
             "| stage | CPU s | CPU share | us per particle-step (CPU) | wall s | calls |",
             "|---|---:|---:|---:|---:|---:|"]
    for k in STAGE_ORDER + sorted(set(r["stages_cpu_s"]) - set(STAGE_ORDER)):
        if k not in r["stages_cpu_s"]:
            continue
        c = r["stages_cpu_s"][k]
        lines.append(f"| {k} | {c:.3f} | {100 * c / r['cpu_s']:.1f} % | {1e6 * c / ps:.2f} | "
                     f"{r['stages_wall_s'].get(k, 0.0):.3f} | {r['calls'].get(k, '')} |")
    lines.append(f"| **total** | {r['cpu_s']:.3f} | 100 % | {r['us_per_particle_step_cpu']:.2f} | {r['wall_s']:.3f} | |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--per-side", type=int, default=316)
    ap.add_argument("--dt", type=float, default=5e-4, help="fixed time step (<= 0: the run's own limits)")
    ap.add_argument("--config", default=None, help="run config (default: the Taylor-Green validation config)")
    ap.add_argument("--size-param", default="scene.params.particles_per_side",
                    help="config path of the resolution (e.g. scene.params.particles_across)")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--output-every", type=int, default=50)
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE")
    ap.add_argument("--gauge-x0", action="store_true",
                    help="experiment: shift the warm start so that the gauge-pinned unknown starts at 0")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args(argv)
    r = run(args)
    text = markdown(r)
    print(text)
    if args.json is not None:
        args.json.write_text(json.dumps(r, indent=2, default=float) + "\n")
    if args.markdown is not None:
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
