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

    PYTHONPATH=. .venv/bin/python benchmarks/bench_ppe.py [--sizes 1e4,1e5,4.3e5] [--markdown PATH]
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

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from porescale.builtin.kernels import WendlandC2  # noqa: E402
from porescale.geometry import jittered, square_lattice  # noqa: E402
from porescale.neighbours import build_neighbours  # noqa: E402
from porescale.pairs import PairCache  # noqa: E402
from porescale.ppe import assemble_ppe  # noqa: E402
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
    cold = solver.solve(A, b)
    out.append(dict(setup=cold.setup_time, solve=cold.solve_time, iters=cold.iterations, res=cold.residual,
                    conv=cold.converged, reused=cold.reused_hierarchy))
    warm = solver.solve(A, b2, x0=cold.x)
    out.append(dict(setup=warm.setup_time, solve=warm.solve_time, iters=warm.iterations, res=warm.residual,
                    conv=warm.converged, reused=warm.reused_hierarchy))
    return out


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
    args = ap.parse_args(argv)
    sizes = [int(float(s)) for s in args.sizes.split(",") if s.strip()]
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    mem_limit = int(args.mem_limit_gb * 2**30) if args.mem_limit_gb > 0 else 0

    # JIT warm-up (numba compile / cache load) so the timings are steady-state
    build_problem(400, repeat=1)

    asm_rows, solve_rows, notes = [], [], []
    ref_cold, ref_warm, asm_times, ns = [], [], [], []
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
                continue
            cold, warm = res
            row = dict(N=N, solver=name, cold=cold, warm=warm)
            solve_rows.append(row)
            if name == REFERENCE:
                ref_cold.append(cold["setup"] + cold["solve"])
                ref_warm.append(warm["setup"] + warm["solve"])
            print(f"  {name:15s} cold setup {cold['setup']:.3f} s solve {cold['solve']:.3f} s "
                  f"({cold['iters']} it, res {cold['res']:.1e}, conv {cold['conv']}) | warm {warm['setup'] + warm['solve']:.3f} s "
                  f"({warm['iters']} it, res {warm['res']:.1e}, reused {warm['reused']})", flush=True)
        del A, b, b2

    lines = []
    lines.append(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
                 f"numba threads {os.environ.get('NUMBA_NUM_THREADS', 'default')}; tol {args.tol:g} relative residual "
                 f"(cold and warm), warm = RHS perturbed by 1e-3 relative, x0 = previous solution, setup reused.")
    lines.append("")
    lines.append("| N unknowns | particles | nnz(A) | neighbours+pairs s | assembly s | assembly us/unknown |")
    lines.append("|---:|---:|---:|---:|---:|---:|")
    for r in asm_rows:
        lines.append(f"| {r['N']} | {r['particles']} | {r['nnz']} | {r['pairs_s']:.3f} | {r['assembly_s']:.3f} | "
                     f"{1e6 * r['assembly_s'] / r['N']:.2f} |")
    lines.append("")
    lines.append("| N unknowns | solver | setup s | solve s | iters | cold total s | cold us/unknown | "
                 "warm s | warm iters | warm us/unknown | warm reused |")
    lines.append("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in solve_rows:
        if "skipped" in r:
            lines.append(f"| {r['N']} | {r['solver']} | skipped: {r['skipped']} | | | | | | | | |")
            continue
        c, w = r["cold"], r["warm"]
        ct = c["setup"] + c["solve"]
        wt = w["setup"] + w["solve"]
        flag = "" if c["conv"] and w["conv"] else " (NOT converged)"
        lines.append(f"| {r['N']} | {r['solver']}{flag} | {c['setup']:.3f} | {c['solve']:.3f} | {c['iters']} | {ct:.3f} | "
                     f"{1e6 * ct / r['N']:.2f} | {wt:.3f} | {w['iters']} | {1e6 * wt / r['N']:.2f} | {w['reused']} |")
    lines.append("")
    lines.append(f"Fitted exponent (time ~ N^alpha over N = {', '.join(map(str, ns))}): "
                 f"{REFERENCE} cold alpha = {fit_exponent(ns, ref_cold):.2f}, warm alpha = {fit_exponent(ns, ref_warm):.2f}; "
                 f"assembly alpha = {fit_exponent(ns, asm_times):.2f}.")
    for note in notes:
        lines.append(f"- {note}")
    text = "\n".join(lines)
    print()
    print(text)
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
