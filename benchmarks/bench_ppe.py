"""Benchmark of the PPE assembly (Kunz Eq. 18) and of the pressure-solver plugins.

Problem, per size N (number of unknowns): a square m x m block of unknowns (m = round(sqrt N))
on a lattice jittered by +-0.1 dx, surrounded by 5 lattice layers (5 dx > 2h = 4.2 dx) of fixed
particles at p = 0 (Dirichlet anchor); h/dx = 2.1, Wendland C2 (support 2h), V = dx^2,
rho = 1000, plain kernel gradient; source b uniform random in [-1, 1] (seeded).

Timed:
* neighbours + pair cache (context only), PPE assembly (best of --repeat, after a JIT warm-up);
* per solver, a *cold* solve (fresh plugin: setup + solve to --tol, relative residual
  ||b - A x|| / ||b||) and a *warm* one: the source perturbed by 1e-3 relative
  (b' = b + 1e-3 rms(b) xi, xi ~ N(0, 1)) solved again to the same relative tolerance from the
  previous solution, with the kept hierarchy / preconditioner / LU factors (the amortised cost
  of a step in a simulation where the matrix changes little).
Every solver except the reference runs in a forked child killed after --timeout seconds (cold
solve); a killed or failed run is reported as skipped with the reason.  The fitted exponent is
the least-squares slope of log(time) vs log(N).

Amortised in-simulation cost (``--amortised``): what a time step sees.  The unknowns of the
same block are moved every step by a smooth divergence-free field (max displacement
``--move`` dx per step, a Taylor-Green cell over the block, zero normal velocity at its edge)
plus a random part (``--move-noise`` dx rms), the neighbour list and pair cache are rebuilt
(reuse of their buffers, as the engine does), the matrix re-assembled (plain gradient, or the
Bonet-Lok corrected one with ``use_corrected=True``: the non-symmetric matrix of the real runs),
and the PPE solved with the solution of the previous step as x0 and the solver object kept (so
its reuse policy decides about the hierarchy).  The source is a smooth field
sin(2 pi xi) sin(2 pi eta) (decaying 1 % per step) plus fresh noise of ``--noise`` relative rms
each step: that sets the warm-start residual, which is reported (median of ||b - A x0|| / ||b||)
so that it can be compared with the one measured inside real runs (docs/performance.md).  All
solver settings run in lockstep on the same sequence of matrices; the first solve (cold, from
zero) is reported separately, the amortised figure is the mean over the ``--steps`` steps after
it (rebuilds of a stale hierarchy included), in wall time and in process CPU time.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_ppe.py [--sizes 1e4,1e5,4.3e5] [--markdown PATH]
    NUMBA_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python benchmarks/bench_ppe.py --amortised --no-cold \
        [--amortised-tol 1e-4] [--steps 10] [--matrices plain,corrected] [--markdown PATH]
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

# The non-reference solvers run in forked children; a process that has used numba's GNU OpenMP
# threading layer cannot fork ("fork() called from a process already using GNU OpenMP" kills the
# child), so the benchmark uses numba's own thread pool unless told otherwise.
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from porescale.builtin.kernels.standard import WendlandC2  # noqa: E402
from porescale.correction import correct  # noqa: E402
from porescale.geometry import jittered, square_lattice  # noqa: E402
from porescale.neighbours import build_neighbours  # noqa: E402
from porescale.pairs import PairCache  # noqa: E402
from porescale.projection.ppe_matrix import assemble_ppe  # noqa: E402
from porescale.registry import get_registry  # noqa: E402

REFERENCE = "pyamg_bicgstab"
SOLVERS = ("pyamg_bicgstab", "pyamg", "ilu_bicgstab", "direct")
LAYERS = 5
H_OVER_DX = 2.1
RHO = 1000.0


def build_problem(n_unknowns: int, seed: int = 0, repeat: int = 3):
    m = max(int(round(math.sqrt(n_unknowns))), 1)
    side = m + 2 * LAYERS
    dx = 1.0
    lattice = square_lattice((0.0, 0.0), (side * dx, side * dx), dx)
    pts = jittered(lattice, dx, 0.1, seed)
    h = H_OVER_DX * dx
    kernel = WendlandC2()
    lo, hi = (-dx, -dx), ((side + 1) * dx, (side + 1) * dx)
    t0 = time.perf_counter()
    nl = build_neighbours(pts, kernel.support_radius(h), lo, hi, (False, False))
    pairs = PairCache.build(pts, nl, kernel, h, lo, hi, (False, False))
    t_pairs = time.perf_counter() - t0
    edge = np.min(np.minimum(lattice, side * dx - lattice), axis=1)
    unknown = edge > LAYERS * dx
    best = math.inf
    for _ in range(max(repeat, 1)):
        t0 = time.perf_counter()
        system = assemble_ppe(pairs, dx * dx, RHO, h, unknown=unknown, p_fixed=np.zeros(len(pts)))
        best = min(best, time.perf_counter() - t0)
    rng = np.random.default_rng(seed)
    source = rng.uniform(-1.0, 1.0, size=len(pts))
    b = system.rhs(source)
    b2 = b + 1e-3 * np.sqrt(np.mean(b * b)) * rng.normal(size=b.shape)
    info = dict(N=system.nrows, particles=len(pts), nnz=system.matrix.nnz, pairs_s=t_pairs, assembly_s=best)
    return system.matrix, b, b2, info


def run_solver(name: str, A, b, b2, tol: float, maxiter: int) -> list[dict]:
    solver = get_registry().create("pressure_solver", name, {"tol": tol, "maxiter": maxiter})
    out = []
    c0 = time.process_time()
    cold = solver.solve(A, b)
    c1 = time.process_time()
    out.append(dict(setup=cold.setup_time, solve=cold.solve_time, iters=cold.iterations, res=cold.residual,
                    conv=cold.converged, reused=cold.reused_hierarchy, cpu=c1 - c0, **hierarchy_info(solver)))
    warm = solver.solve(A, b2, x0=cold.x)
    out.append(dict(setup=warm.setup_time, solve=warm.solve_time, iters=warm.iterations, res=warm.residual,
                    conv=warm.converged, reused=warm.reused_hierarchy, cpu=time.process_time() - c1))
    return out


def hierarchy_info(solver) -> dict:
    """Levels, size of the coarsest level and operator complexity of an AMG solver's kept hierarchy
    (empty for the other solvers)."""
    ml = getattr(getattr(solver, "_setup", None), "ml", None)
    if ml is None or not hasattr(ml, "levels"):
        return {}
    return dict(levels=len(ml.levels), coarse=int(ml.levels[-1].A.shape[0]),
                op_complexity=float(ml.operator_complexity()))


def _child(conn, name, A, b, b2, tol, maxiter, mem_limit):
    try:
        if mem_limit:
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (mem_limit, mem_limit))
        conn.send(("ok", run_solver(name, A, b, b2, tol, maxiter)))
    except MemoryError:
        conn.send(("error", "out of memory"))
    except Exception as exc:  # noqa: BLE001 - reported in the table
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def run_isolated(name, A, b, b2, tol, maxiter, timeout, mem_limit):
    """run_solver in a forked child; (results, None) or (None, reason)."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, name, A, b, b2, tol, maxiter, mem_limit))
    t0 = time.perf_counter()
    proc.start()
    child.close()
    try:
        if parent.poll(timeout):
            status, payload = parent.recv()
        else:
            status, payload = "error", f"cold solve not done after {timeout:.0f} s (killed)"
    except EOFError:
        status, payload = "error", "child died (likely out of memory)"
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
    if status != "ok":
        return None, payload
    return payload, None


def fit_exponent(ns, ts) -> float:
    ns = np.asarray(ns, float)
    ts = np.asarray(ts, float)
    ok = np.isfinite(ts) & (ts > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(ns[ok]), np.log(ts[ok]), 1)[0])


# ---------------------------------------------------------------------------------------------
# amortised in-simulation cost (module docstring)
# ---------------------------------------------------------------------------------------------
def amortised_configs(tols) -> list[tuple[str, str, dict, int]]:
    """(label, solver, params, largest N it runs at) of the amortised comparison: the plugin defaults
    at 1e-8; per tolerance in ``tols`` the kept-hierarchy settings (SA / Ruge-Stuben, symmetric or
    forward/backward Gauss-Seidel); at the first tolerance also AMG alone, ILU and LU."""
    kept = {"reuse": "same_shape", "backend": "numba"}
    out = [("pyamg_bicgstab, tol 1e-8, plugin defaults (same_pattern, pyamg back end)", "pyamg_bicgstab",
            {"tol": 1e-8}, 10**9)]
    for tol in tols:
        out += [
            (f"pyamg_bicgstab, tol {tol:g}, same_shape, numba, SA", "pyamg_bicgstab", {"tol": tol, **kept}, 10**9),
            (f"pyamg_bicgstab, tol {tol:g}, same_shape, numba, RS", "pyamg_bicgstab",
             {"tol": tol, "amg": "rs", **kept}, 10**9),
            (f"pyamg_bicgstab, tol {tol:g}, same_shape, numba, SA, gs_fb", "pyamg_bicgstab",
             {"tol": tol, "smoother": "gs_fb", **kept}, 10**9),
            (f"pyamg_bicgstab, tol {tol:g}, same_shape, numba, RS, gs_fb", "pyamg_bicgstab",
             {"tol": tol, "amg": "rs", "smoother": "gs_fb", **kept}, 10**9),
        ]
    tol = tols[0]
    out += [
        (f"pyamg (AMG alone), tol {tol:g}, same_shape, numba, SA", "pyamg", {"tol": tol, **kept}, 10**9),
        (f"ilu_bicgstab, tol {tol:g}, same_shape", "ilu_bicgstab", {"tol": tol, "reuse": "same_shape"}, 200_000),
        (f"direct (LU every step), tol {tol:g}", "direct", {"tol": tol}, 20_000),
    ]
    return out


class MovingBlock:
    """The bench problem's lattice with the unknowns moving from step to step (module docstring)."""

    def __init__(self, n_unknowns: int, corrected: bool, move: float, move_noise: float, noise: float,
                 seed: int = 0):
        m = max(int(round(math.sqrt(n_unknowns))), 1)
        side = m + 2 * LAYERS
        self.dx = dx = 1.0
        lattice = square_lattice((0.0, 0.0), (side * dx, side * dx), dx)
        self.pos = jittered(lattice, dx, 0.1, seed)
        self.h = H_OVER_DX * dx
        self.kernel = WendlandC2()
        self.lo, self.hi = (-dx, -dx), ((side + 1) * dx, (side + 1) * dx)
        edge = np.min(np.minimum(lattice, side * dx - lattice), axis=1)
        self.unknown = edge > LAYERS * dx
        self.a, self.b = LAYERS * dx, (side - LAYERS) * dx  # block of unknowns [a, b]^2
        self.corrected = corrected
        self.move, self.move_noise, self.noise = move, move_noise, noise
        self.rng = np.random.default_rng(seed + 1)
        self.vol = np.full(len(self.pos), dx * dx)
        self.nl = None
        self.pairs = None
        self.k = 0

    def _xi(self, p):
        return (p - self.a) / (self.b - self.a)

    def advance(self) -> None:
        """Move the unknowns by one step of the smooth field + noise."""
        u = self.unknown
        xi = self._xi(self.pos[u])
        vx = np.sin(np.pi * xi[:, 0]) * np.cos(np.pi * xi[:, 1])
        vy = -np.cos(np.pi * xi[:, 0]) * np.sin(np.pi * xi[:, 1])
        disp = self.move * self.dx * np.column_stack([vx, vy])
        disp += self.move_noise * self.dx * self.rng.normal(size=disp.shape)
        self.pos[u] = np.clip(self.pos[u] + disp, self.a, self.b)
        self.k += 1

    def system(self):
        """Neighbours, pairs (+ Bonet-Lok), assembly and the right-hand side at the current step.
        Returns (matrix, rhs, rows, seconds spent)."""
        t0 = time.perf_counter()
        radius = self.kernel.support_radius(self.h)
        self.nl = build_neighbours(self.pos, radius, self.lo, self.hi, (False, False), reuse=self.nl)
        if self.pairs is None:
            self.pairs = PairCache.build(self.pos, self.nl, self.kernel, self.h, self.lo, self.hi, (False, False))
        else:
            self.pairs.refill(self.pos, self.nl)
        if self.corrected:
            res = correct(self.pairs, self.vol, order=1, min_singular=0.1)
            self.pairs.w_corr = res.w
            self.pairs.grad_corr = res.grad
        system = assemble_ppe(self.pairs, self.vol, RHO, self.h, unknown=self.unknown,
                              p_fixed=np.zeros(len(self.pos)), use_corrected=self.corrected)
        xi = self._xi(self.pos)
        smooth = np.sin(2 * np.pi * xi[:, 0]) * np.sin(2 * np.pi * xi[:, 1]) * 0.99 ** self.k
        source = smooth + self.noise * np.sqrt(0.25) * self.rng.normal(size=len(self.pos))
        rhs = system.rhs(source)
        return system.matrix, rhs, system.rows, time.perf_counter() - t0


def _rel_res(A, b, x) -> float:
    return float(np.linalg.norm(b - A @ x) / np.linalg.norm(b))


def run_amortised(n_req: int, matrix: str, configs, steps: int, args) -> tuple[dict, list[dict]]:
    """Lockstep run of all configs on one moving block; returns (problem info, one row per config)."""
    prob = MovingBlock(n_req, matrix == "corrected", args.move, args.move_noise, args.noise)
    reg = get_registry()
    active = []
    for label, name, params, nmax in configs:
        row = dict(label=label, solver=name, params=params, steps=0, wall=[], cpu=[], iters=[], rebuilds=0,
                   unconverged=0, skipped=None, r0=[])
        if prob.unknown.sum() > nmax:
            row["skipped"] = f"not run above N = {nmax} (its cold solve alone exceeds the time box; see the cold table)"
        else:
            row["solver_obj"] = reg.create("pressure_solver", name, params)
            row["x"] = None
        active.append(row)
    geom = []
    for k in range(steps + 1):
        if k > 0:
            prob.advance()
        A, b, rows, t_geom = prob.system()
        geom.append(t_geom)
        for row in active:
            if row["skipped"] or "solver_obj" not in row:
                continue
            x0 = row["x"]
            if x0 is not None:
                row["r0"].append(_rel_res(A, b, x0))
            c0, t0 = time.process_time(), time.perf_counter()
            res = row["solver_obj"].solve(A, b, x0=x0)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            row["x"] = res.x
            if k == 0:
                row["cold"] = dict(wall=wall, cpu=cpu, iters=res.iterations, conv=res.converged)
            else:
                row["steps"] += 1
                row["wall"].append(wall)
                row["cpu"].append(cpu)
                row["iters"].append(res.iterations)
                row["rebuilds"] += int(not res.reused_hierarchy)
                row["unconverged"] += int(not res.converged)
            if cpu > args.amortised_budget and k < steps:
                row["skipped"] = f"stopped after step {k}: one solve took {cpu:.1f} s CPU (> --amortised-budget)"
                del row["solver_obj"]
        del A, b
        print(f"  {matrix} N={int(prob.unknown.sum())} step {k}: geometry+assembly {t_geom:.2f} s; " + ", ".join(
            f"{r['wall'][-1] if r['wall'] else r.get('cold', {}).get('wall', float('nan')):.3f}"
            for r in active if not r["skipped"] or r["steps"]), flush=True)
    for row in active:
        row.pop("solver_obj", None)
        row.pop("x", None)
    info = dict(N=int(prob.unknown.sum()), matrix=matrix, geometry_s=float(np.mean(geom[1:])) if steps else geom[0])
    return info, active


def amortised_markdown(results, args) -> list[str]:
    lines = ["", f"Amortised in-simulation cost per PPE ({args.steps} moving steps after a cold first solve; "
                 f"move {args.move} dx/step smooth + {args.move_noise} dx rms noise; source noise {args.noise}; "
                 f"numba threads {os.environ.get('NUMBA_NUM_THREADS', 'default')}). Wall and process CPU time "
                 f"per solve (setup + solve, rebuilds of a stale hierarchy included); r0 = median warm-start "
                 f"relative residual.", "",
             "| N | matrix | solver settings | cold first solve s (wall) | amortised s/PPE wall | amortised s/PPE CPU | "
             "max s | iterations (mean) | rebuilds | r0 | not converged |",
             "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for info, rows in results:
        for r in rows:
            if r["skipped"] and not r["steps"]:
                lines.append(f"| {info['N']} | {info['matrix']} | {r['label']} | skipped: {r['skipped']} | | | | | | | |")
                continue
            note = f" ({r['skipped']})" if r["skipped"] else ""
            lines.append(
                f"| {info['N']} | {info['matrix']} | {r['label']}{note} | {r['cold']['wall']:.3f} | "
                f"**{np.mean(r['wall']):.3f}** | {np.mean(r['cpu']):.3f} | {np.max(r['wall']):.3f} | "
                f"{np.mean(r['iters']):.1f} | {r['rebuilds']}/{r['steps']} | {np.median(r['r0']):.1e} | "
                f"{r['unconverged']} |")
    # growth exponents per (matrix, settings)
    lines.append("")
    by = {}
    for info, rows in results:
        for r in rows:
            if r["steps"] == args.steps:
                by.setdefault((info["matrix"], r["label"]), []).append((info["N"], float(np.mean(r["cpu"]))))
    for (matrix, label), pts in by.items():
        if len(pts) >= 2:
            ns, ts = zip(*pts)
            lines.append(f"- growth of the amortised CPU time, {matrix}, {label}: N^{fit_exponent(ns, ts):.2f} "
                         f"over N = {', '.join(map(str, ns))}")
    lines.append("- geometry + assembly per step (not in the solver times): " + "; ".join(
        f"{info['matrix']} N={info['N']}: {info['geometry_s']:.2f} s" for info, _ in results))
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e4,1e5,4.3e5", help="comma-separated numbers of unknowns")
    ap.add_argument("--solvers", default=",".join(SOLVERS))
    ap.add_argument("--tol", type=float, default=1e-8, help="relative residual target (cold and warm)")
    ap.add_argument("--maxiter", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3, help="assembly repetitions (best is reported)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds before a non-reference solver is killed")
    ap.add_argument("--mem-limit-gb", type=float, default=16.0, help="address-space limit of the solver children")
    ap.add_argument("--markdown", type=Path, default=None, help="also write the tables to this file")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold/warm table")
    ap.add_argument("--amortised", action="store_true", help="run the amortised in-simulation measurement")
    ap.add_argument("--amortised-tol", default="1e-4",
                    help="comma-separated tolerances of the kept-hierarchy settings (the first also for AMG alone, "
                         "ILU, LU)")
    ap.add_argument("--steps", type=int, default=10, help="moving steps after the cold first solve")
    ap.add_argument("--matrices", default="plain,corrected", help="plain and/or corrected (Bonet-Lok) gradient")
    ap.add_argument("--move", type=float, default=0.1, help="max smooth displacement per step (dx)")
    ap.add_argument("--move-noise", type=float, default=0.005, help="random displacement per step (dx rms)")
    ap.add_argument("--noise", type=float, default=0.02, help="fresh source noise per step (relative rms)")
    ap.add_argument("--amortised-budget", type=float, default=30.0,
                    help="drop a solver setting once one of its solves took more CPU time than this (s)")
    ap.add_argument("--configs", default="", help="comma-separated indices into amortised_configs (default all)")
    args = ap.parse_args(argv)
    sizes = [int(float(s)) for s in args.sizes.split(",") if s.strip()]
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    mem_limit = int(args.mem_limit_gb * 2**30) if args.mem_limit_gb > 0 else 0

    # JIT warm-up (numba compile / cache load) so the timings are steady-state; also one solve per
    # solver on the small problem, so that a "cold" solve below is a fresh setup, not first imports
    A0, b0, b20, _ = build_problem(400, repeat=1)
    for name in solvers:
        run_solver(name, A0, b0, b20, args.tol, args.maxiter)
    del A0, b0, b20

    lines = []
    if args.amortised:
        configs = amortised_configs([float(t) for t in args.amortised_tol.split(",")])
        if args.configs:
            configs = [configs[int(i)] for i in args.configs.split(",")]
        print("settings:", "; ".join(c[0] for c in configs), flush=True)
        run_amortised(400, "corrected", configs, 1, args)  # JIT warm-up (numba cache load, first calls)
        run_amortised(400, "plain", configs, 1, args)
        results = []
        for n_req in sizes:
            for matrix in [m.strip() for m in args.matrices.split(",") if m.strip()]:
                results.append(run_amortised(n_req, matrix, configs, args.steps, args))
        lines += amortised_markdown(results, args)
        print("\n".join(lines), flush=True)
        if args.no_cold:
            sizes = []
    asm_rows, solve_rows, notes = [], [], []
    ref_cold, ref_warm, asm_times, ns = [], [], [], []
    ref_cold_cpu, ref_warm_cpu = [], []
    for n_req in sizes:
        A, b, b2, info = build_problem(n_req, repeat=args.repeat)
        N = info["N"]
        ns.append(N)
        asm_times.append(info["assembly_s"])
        asm_rows.append(info)
        print(f"N={N}: particles {info['particles']}, nnz {info['nnz']}, neighbours+pairs {info['pairs_s']:.3f} s, "
              f"assembly {info['assembly_s']:.3f} s", flush=True)
        for name in solvers:
            if name == REFERENCE:
                res, why = run_solver(name, A, b, b2, args.tol, args.maxiter), None
            else:
                res, why = run_isolated(name, A, b, b2, args.tol, args.maxiter, args.timeout, mem_limit)
            if res is None:
                solve_rows.append(dict(N=N, solver=name, skipped=why))
                notes.append(f"{name} at N={N} skipped: {why}")
                print(f"  {name:15s} skipped: {why}", flush=True)
                if name == REFERENCE:
                    ref_cold.append(math.nan)
                    ref_warm.append(math.nan)
                    ref_cold_cpu.append(math.nan)
                    ref_warm_cpu.append(math.nan)
                continue
            cold, warm = res
            row = dict(N=N, solver=name, cold=cold, warm=warm)
            solve_rows.append(row)
            if name == REFERENCE:
                ref_cold.append(cold["setup"] + cold["solve"])
                ref_warm.append(warm["setup"] + warm["solve"])
                ref_cold_cpu.append(cold["cpu"])
                ref_warm_cpu.append(warm["cpu"])
            print(f"  {name:15s} cold setup {cold['setup']:.3f} s solve {cold['solve']:.3f} s "
                  f"({cold['iters']} it, res {cold['res']:.1e}, conv {cold['conv']}, CPU {cold['cpu']:.3f} s, "
                  f"levels {cold.get('levels', '-')}, op. complexity {cold.get('op_complexity', float('nan')):.2f}) | warm {warm['setup'] + warm['solve']:.3f} s "
                  f"({warm['iters']} it, res {warm['res']:.1e}, reused {warm['reused']})", flush=True)
        del A, b, b2

    if args.no_cold:
        _write(args.markdown, "\n".join(lines))
        return 0
    head = []
    head.append(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
                 f"numba threads {os.environ.get('NUMBA_NUM_THREADS', 'default')}; tol {args.tol:g} relative residual "
                 f"(cold and warm), warm = RHS perturbed by 1e-3 relative, x0 = previous solution, setup reused.")
    lines = head + lines
    lines.append("")
    lines.append("| N unknowns | particles | nnz(A) | neighbours+pairs s | assembly s | assembly us/unknown |")
    lines.append("|---:|---:|---:|---:|---:|---:|")
    for r in asm_rows:
        lines.append(f"| {r['N']} | {r['particles']} | {r['nnz']} | {r['pairs_s']:.3f} | {r['assembly_s']:.3f} | "
                     f"{1e6 * r['assembly_s'] / r['N']:.2f} |")
    lines.append("")
    lines.append("| N unknowns | solver | setup s (wall) | solve s (wall) | iters | cold total s (wall) | "
                 "**cold CPU s** | cold CPU us/unknown | AMG levels / coarsest / op. complexity | "
                 "warm s (wall) | warm CPU s | warm iters | warm reused |")
    lines.append("|---:|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---|")
    for r in solve_rows:
        if "skipped" in r:
            lines.append(f"| {r['N']} | {r['solver']} | skipped: {r['skipped']} | | | | | | | | | | |")
            continue
        c, w = r["cold"], r["warm"]
        ct = c["setup"] + c["solve"]
        wt = w["setup"] + w["solve"]
        flag = "" if c["conv"] and w["conv"] else " (NOT converged)"
        amg = (f"{c['levels']} / {c['coarse']} / {c['op_complexity']:.2f}" if "levels" in c else "-")
        lines.append(f"| {r['N']} | {r['solver']}{flag} | {c['setup']:.3f} | {c['solve']:.3f} | {c['iters']} | {ct:.3f} | "
                     f"**{c['cpu']:.3f}** | {1e6 * c['cpu'] / r['N']:.2f} | {amg} | {wt:.3f} | {w['cpu']:.3f} | "
                     f"{w['iters']} | {w['reused']} |")
    lines.append("")
    lines.append(f"Fitted exponent (time ~ N^alpha over N = {', '.join(map(str, ns))}): "
                 f"{REFERENCE} cold alpha = {fit_exponent(ns, ref_cold):.2f} (wall), "
                 f"{fit_exponent(ns, ref_cold_cpu):.2f} (CPU); warm alpha = {fit_exponent(ns, ref_warm):.2f} (wall), "
                 f"{fit_exponent(ns, ref_warm_cpu):.2f} (CPU); "
                 f"assembly alpha = {fit_exponent(ns, asm_times):.2f}.")
    for note in notes:
        lines.append(f"- {note}")
    text = "\n".join(lines)
    print()
    print(text)
    _write(args.markdown, text)
    return 0


def _write(path, text) -> None:
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
