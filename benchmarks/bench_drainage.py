"""The micro-model drainage, two code trees side by side: simulated time per wall-clock second,
the cost of each stage, PPE iterations, peak memory and the invaded fraction over the first
milliseconds of flow.

Case: ``configs/kunz2015/dynamic_drainage.yaml`` (86 across, 28 224 particles) from t = 0 to
``--flow`` (2 ms).  Each tree (``--baseline``: a checkout of an earlier commit, e.g.
``git worktree add /tmp/base 3641cf5``; and this tree) runs in its own child process with its
own ``porescale`` and plugins on ``PYTHONPATH`` and the same number of numba threads
(``--threads``, 2); the children run one after the other, ``--order`` alternating them over
``--repeat`` rounds.  Per child:

* start-up: a warm-up run of the same config at 40 across and 3 steps (numba cache load and
  first calls), then the build of the 86-across scene and its first step - reported apart;
* the window: every step after the first up to ``--flow``; simulated time / wall time of the
  window is the throughput compared;
* stages: the tree's own ``benchmarks/bench_step.py`` wrappers (exclusive wall time per stage,
  divided by particles x steps);
* PPE: iterations of every solve (the density-invariance and the divergence-free solve of
  ``dfdi``), hierarchy builds;
* peak memory: the child's maximum resident set (``ru_maxrss``), which includes the warm-up
  run's (smaller) peak, and its resident set after the warm-up run (the interpreter, numpy,
  scipy, numba, pyamg, h5py and the loaded compiled kernels), so that the part that grows with
  the particles can be told apart;
* accuracy: the diagnostics row of every step (S_w, max speed, inflow velocity), the volume
  balance of the run's summary (``volume_balance_error``) and the throats invaded at the end
  (``porescale.analysis.throat_occupancy`` of this tree, on the last snapshot of both runs).

``--segment N --across 344`` (no ``--baseline``): a timed segment of N steps of this tree alone
at the paper's resolution: cost per step, peak memory, and the projected wall time of 0.1 s of
flow at the measured cost and mean time step.

    .venv/bin/python benchmarks/bench_drainage.py --baseline /tmp/base [--flow 2e-3] [--threads 2]
        [--set PATH=VALUE ...] [--json docs/bench_drainage.json] [--plot docs/bench_drainage.png]

``--set`` applies to this tree's run only (to measure one change at a time); ``--baseline-set``
to the baseline's.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = "configs/kunz2015/dynamic_drainage.yaml"


# ------------------------------------------------------------------------------------------------
# the child: one tree, one run
# ------------------------------------------------------------------------------------------------
def _tree_path(tree: Path) -> list[str]:
    plugins = sorted(str(p) for p in (tree / "plugins").glob("*") if (p / "pyproject.toml").exists())
    return [str(tree)] + plugins


def _current_rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024.0
    return float("nan")


def _completed_steps(sim) -> int:
    """Steps done (``step_count``; the trees before the public ``Simulation.step()`` called it ``step``)."""
    n = getattr(sim, "step_count", None)
    return int(sim.step if n is None else n)


def worker(args) -> int:
    tree = Path(args.tree).resolve()
    for p in reversed(_tree_path(tree)):
        sys.path.insert(0, p)
    spec = importlib.util.spec_from_file_location("tree_bench_step", tree / "benchmarks" / "bench_step.py")
    bs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bs)  # puts the tree first on sys.path, as above
    import porescale
    import porescale.io as pio
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.hooks import hookimpl
    from porescale.particles import Phase
    from porescale.registry import get_registry

    assert Path(porescale.__file__).resolve().is_relative_to(tree), porescale.__file__
    reg = get_registry()
    config = tree / CONFIG
    out = Path(args.out)
    common = [f"time.t_end={args.flow}", "output.progress='off'", "output.every=1000000"] + list(args.set)
    t0 = time.perf_counter()
    warm = Simulation(load_config(config, common + ["scene.params.particles_across=40", "time.max_steps=3"],
                                  registry=reg), reg, out_dir=out / "warm")
    warm.run()
    del warm
    warm_s = time.perf_counter() - t0
    import gc

    gc.collect()
    import_rss_mb = _current_rss_mb()  # the interpreter, the libraries and the compiled kernels

    rows: list[tuple] = []  # (wall, time, step, S_w, max speed, inflow_velocity)
    writer_cls = pio.RunWriter
    raw_append = writer_cls.__dict__["append_diagnostics"]

    def append(self, t, step, values, *a, **k):
        rows.append((time.perf_counter(), float(t), int(step), float(values.get("S_w", np.nan)),
                     float(values.get("max_speed", values.get("v_max", np.nan))), float(values.get("inflow_velocity", np.nan))))
        return raw_append(self, t, step, values, *a, **k)

    writer_cls.append_diagnostics = append
    timers = bs.Timers()
    solves: list[tuple[int, bool]] = []
    state = {"first_end": None}

    class Window:
        @hookimpl
        def porescale_after_step(self, sim):
            if state["first_end"] is None:
                state["first_end"] = (time.perf_counter(), time.process_time(), float(sim.time))
                state["first_step"] = _completed_steps(sim)
                state["pairs_open"] = dict(getattr(sim, "timers", {}))
                timers.on = True
            elif timers.on and (sim.time >= args.flow * (1.0 - 1e-6)
                                or (args.segment and _completed_steps(sim) >= 1 + args.segment)):
                timers.on = False
                state["last_step"] = _completed_steps(sim)
                state["pairs_close"] = dict(getattr(sim, "timers", {}))
                timers.unwrap()  # a final checkpoint pickles the models

    t1 = time.perf_counter()
    size = [f"scene.params.particles_across={args.across}"]
    if args.segment:
        size.append(f"time.max_steps={1 + args.segment}")
    sim = Simulation(load_config(config, common + size, registry=reg), reg,
                     out_dir=out / "run", observers=[Window()])
    build_s = time.perf_counter() - t1
    if hasattr(sim, "write_checkpoint"):  # no restart checkpoints (~5 ms each): they would pickle the wrappers
        sim.write_checkpoint = lambda *a, **k: None
    bs.instrument(sim, timers, [], False, None)
    sch = sim.scheme
    solver = sch.projection.solver if hasattr(sch, "projection") else sch.solver
    # bench_step's solve wrapper also computes each warm-start residual (one product a solve): time
    # the plain solve instead, the same in both trees
    solver.__dict__.pop("solve", None)
    timers.wrap(solver, "solve", "PPE solve")
    raw_solve = solver.solve

    def solve(*a, **k):
        r = raw_solve(*a, **k)
        if timers.on:
            solves.append((int(r.iterations), bool(r.reused_hierarchy)))
        return r

    solver.solve = solve
    t_run = time.perf_counter()
    summary = sim.run()
    t_end = time.perf_counter()
    c_end = time.process_time()
    timers.unwrap()
    n = int(sim.particles.count)
    n_fluid = int(np.count_nonzero(sim.particles.fluid_mask))
    n_solid = int(np.count_nonzero(sim.particles.phase == Phase.SOLID))
    fe_wall, fe_cpu, fe_time = state["first_end"]
    steps = state.get("last_step", _completed_steps(sim)) - state["first_step"]
    wall = t_end - fe_wall
    sim_time = float(sim.time) - fe_time
    particle_steps = float(steps) * n
    stage_wall = dict(timers.wall)
    split = {"neighbours": "neighbours", "pair_cache": "pair cache",
             "kernel_correction": "kernel correction (Bonet-Lok)", "fields": "fields"}
    po, pc = state.get("pairs_open", {}), state.get("pairs_close", {})
    if "update_pairs" in stage_wall and all(k in pc for k in split):  # the engine's own split of update_pairs
        for k, label in split.items():
            stage_wall[label] = pc[k] - po.get(k, 0.0)
            stage_wall["update_pairs"] -= stage_wall[label]
        if abs(stage_wall["update_pairs"]) < 1e-3 * wall:
            del stage_wall["update_pairs"]
    stages = {k: 1e6 * v / particle_steps for k, v in stage_wall.items()} if particle_steps else {}
    its = [s[0] for s in solves]
    res = {
        "tree": str(tree), "status": summary.get("status"), "threads": os.environ.get("NUMBA_NUM_THREADS"),
        "particles": n, "fluid": n_fluid, "solid": n_solid, "warmup_s": warm_s, "build_s": build_s,
        "first_step_s": fe_wall - t_run, "window_wall_s": wall, "window_cpu_s": c_end - fe_cpu,
        "window_steps": steps, "window_sim_time": sim_time, "sim_time_per_wall_s": sim_time / wall,
        "wall_per_step_s": wall / max(steps, 1), "dt_mean": sim_time / max(steps, 1),
        "us_per_particle_step_wall": 1e6 * wall / particle_steps if particle_steps else float("nan"),
        "stages_us_per_particle_step": stages, "stage_order": list(bs.STAGE_ORDER),
        "ppe_solves": len(its), "ppe_iterations_mean": float(np.mean(its)) if its else float("nan"),
        "ppe_solves_per_step": len(its) / max(steps, 1),
        "hierarchy_builds": int(sum(1 for s in solves if not s[1])),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, "import_rss_mb": import_rss_mb,
        "rows": [r[1:] for r in rows], "run_dir": str(out / "run"),
        "reference_errors": {k: float(v) for k, v in (summary.get("reference_errors") or {}).items()},
    }
    Path(args.json).write_text(json.dumps(res))
    return 0


# ------------------------------------------------------------------------------------------------
# the parent: both trees, the comparison
# ------------------------------------------------------------------------------------------------
def _child(tree: Path, args, sets: list[str], out: Path, js: Path) -> dict:
    env = dict(os.environ)
    for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        env[k] = str(args.threads)
    env["PYTHONPATH"] = os.pathsep.join(_tree_path(tree))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--tree", str(tree), "--out", str(out),
           "--json", str(js), "--flow", str(args.flow), "--across", str(args.across),
           "--segment", str(args.segment)] + [x for s in sets for x in ("--set", s)]
    subprocess.run(cmd, check=True, env=env, cwd=str(tree))
    return json.loads(js.read_text())


def _invaded_throats(run_dir: str) -> list[str] | None:
    """Mid-points (mm) of the throats invaded in the last snapshot (this tree's reader; None if unreadable)."""
    from porescale.analysis.throat_occupancy import occupancy

    try:
        r = occupancy(run_dir)
    except Exception:  # noqa: BLE001 - reported as unknown
        return None
    return [f"({t['x_mid_mm']:.2f}, {t['y_mid_mm']:.2f})" for t in r["throats"] if t["invaded"]]


def _invaded(r: dict) -> tuple[np.ndarray, np.ndarray]:
    a = np.array(r["rows"], dtype=float)
    return a[:, 0], 1.0 - a[:, 2]


def report(results: dict[str, list[dict]], flow: float) -> str:
    base, new = results["baseline"], results["new"]

    def best(rs, key):
        return max(r[key] for r in rs)

    lines = []
    tb, tn = best(base, "sim_time_per_wall_s"), best(new, "sim_time_per_wall_s")
    lines.append(f"simulated time per wall-clock second over t <= {flow:g} s (best of {len(base)}): "
                 f"baseline {tb:.4g}, new {tn:.4g}, ratio {tn / tb:.2f}")
    lines.append("")
    lines.append("| | baseline | new |")
    lines.append("|---|---:|---:|")
    b, n = base[-1], new[-1]
    for key, fmt in (("particles", "{:d}"), ("threads", "{}"), ("warmup_s", "{:.1f} s"), ("build_s", "{:.1f} s"),
                     ("first_step_s", "{:.2f} s"), ("window_steps", "{:d}"), ("dt_mean", "{:.3g} s"),
                     ("window_wall_s", "{:.1f} s"), ("wall_per_step_s", "{:.3f} s"),
                     ("us_per_particle_step_wall", "{:.2f}"), ("ppe_solves_per_step", "{:.2f}"),
                     ("ppe_iterations_mean", "{:.2f}"), ("hierarchy_builds", "{:d}"), ("peak_rss_mb", "{:.0f} MB"),
                     ("import_rss_mb", "{:.0f} MB")):
        lines.append(f"| {key} | {fmt.format(b[key])} | {fmt.format(n[key])} |")
    rounds = {lab: ", ".join(f"{r['sim_time_per_wall_s']:.4g}" for r in rs) for lab, rs in results.items()}
    lines.append(f"| sim_time_per_wall_s (each round) | {rounds['baseline']} | {rounds['new']} |")
    lines.append("")
    lines.append("µs per particle-step by stage (wall, exclusive; last round):")
    lines.append("")
    lines.append("| stage | baseline | new |")
    lines.append("|---|---:|---:|")
    keys = list(dict.fromkeys(n["stage_order"] + [k for k in b["stages_us_per_particle_step"]]
                              + [k for k in n["stages_us_per_particle_step"]]))
    for k in keys:
        vb, vn = b["stages_us_per_particle_step"].get(k), n["stages_us_per_particle_step"].get(k)
        if vb is None and vn is None:
            continue
        fb = f"{vb:.2f}" if vb is not None else "-"
        fn = f"{vn:.2f}" if vn is not None else "-"
        lines.append(f"| {k} | {fb} | {fn} |")
    tb_, ib = _invaded(b)
    tn_, in_ = _invaded(n)
    grid = np.linspace(0.25 * flow, min(tb_[-1], tn_[-1]), 16)
    yb, yn = np.interp(grid, tb_, ib), np.interp(grid, tn_, in_)
    rel = np.abs(yn - yb) / np.maximum(np.abs(yb), 1e-12)
    lines.append("")
    lines.append(f"invaded fraction 1 - S_w: at t = {grid[-1]:.4g} s baseline {yb[-1]:.5f}, new {yn[-1]:.5f} "
                 f"(difference {100 * rel[-1]:.2f} %); largest relative difference over "
                 f"{grid[0]:.3g}-{grid[-1]:.3g} s: {100 * rel.max():.2f} %")
    vb_ = b["reference_errors"].get("volume_balance_error", float("nan"))
    vn_ = n["reference_errors"].get("volume_balance_error", float("nan"))
    lines.append(f"volume_balance_error at the end: baseline {vb_:.3g}, new {vn_:.3g}")
    thb, thn = _invaded_throats(b["run_dir"]), _invaded_throats(n["run_dir"])
    lines.append(f"throats invaded at the end: baseline {thb}, new {thn}")
    return "\n".join(lines)


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for label, style in (("baseline", "-"), ("new", "--")):
        t, y = _invaded(results[label][-1])
        ax.plot(1e3 * t, y, style, label=label)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("invaded fraction 1 - S_w")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def segment(args) -> int:
    """A timed segment of this tree alone: cost per step, peak memory and the projected wall time of
    0.1 s of flow at the measured cost and mean time step."""
    with tempfile.TemporaryDirectory(prefix="bench_drainage_") as tmp:
        r = _child(ROOT, args, args.set, Path(tmp) / "new", Path(tmp) / "new.json")
    steps, wall = r["window_steps"], r["window_wall_s"]
    per_step = wall / max(steps, 1)
    dt = r["dt_mean"]
    days = 0.1 / dt * per_step / 86400.0
    print(f"status {r['status']}; {r['particles']} particles ({r['fluid']} fluid, {r['solid']} solid), {args.across} across, "
          f"{r['threads']} threads: build {r['build_s']:.1f} s, first step {r['first_step_s']:.1f} s, "
          f"{steps} steps in {wall:.1f} s = {per_step:.3f} s a step "
          f"({r['us_per_particle_step_wall']:.2f} us a particle-step), dt {dt:.3g} s, "
          f"PPE {r['ppe_iterations_mean']:.2f} iterations a solve, {r['hierarchy_builds']} hierarchy builds, "
          f"peak memory {r['peak_rss_mb']:.0f} MB ({1024 * r['peak_rss_mb'] / r['particles']:.1f} kB a particle; "
          f"{1024 * (r['peak_rss_mb'] - r['import_rss_mb']) / r['particles']:.1f} kB a particle above the "
          f"{r['import_rss_mb']:.0f} MB of the interpreter, libraries and compiled kernels); "
          f"0.1 s of flow: {0.1 / dt:.3g} steps, {days:.2f} days")
    st = r["stages_us_per_particle_step"]
    for k in sorted(st, key=st.get, reverse=True):
        print(f"  {k}: {st[k]:.2f} us a particle-step")
    if args.json:
        args.json.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()}, "result": r}, indent=1))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--tree", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--baseline", type=Path, help="the earlier tree (a checkout of the commit compared against)")
    ap.add_argument("--flow", type=float, default=2e-3, help="simulated time of the run [s]")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--across", type=int, default=86, help="scene.params.particles_across (344: the paper's dx)")
    ap.add_argument("--segment", type=int, default=0,
                    help="time this many steps after the first instead of the whole --flow; this tree only "
                         "unless --baseline is given")
    ap.add_argument("--repeat", type=int, default=1, help="rounds (each runs both trees)")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="override for this tree")
    ap.add_argument("--baseline-set", action="append", default=[], metavar="PATH=VALUE")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--plot", type=Path, default=None)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    if args.segment and args.baseline is None:
        return segment(args)
    if args.baseline is None or not (args.baseline / "porescale").is_dir():
        ap.error("--baseline must be a porescale tree (e.g. git worktree add /tmp/base 3641cf5)")
    results: dict[str, list[dict]] = {"baseline": [], "new": []}
    with tempfile.TemporaryDirectory(prefix="bench_drainage_") as tmp:
        for k in range(args.repeat):
            order = [("baseline", args.baseline.resolve(), args.baseline_set), ("new", ROOT, args.set)]
            if k % 2:
                order.reverse()
            for label, tree, sets in order:
                d = Path(tmp) / f"{label}{k}"
                t0 = time.perf_counter()
                keep = (args.json.resolve().with_suffix(f".{label}{k}.json") if args.json  # the child runs in its tree
                        else Path(tmp) / f"{label}{k}.json")
                r = _child(tree, args, sets, d, keep)  # kept beside --json: a later failure loses nothing
                print(f"[{label} round {k + 1}: {time.perf_counter() - t0:.0f} s, "
                      f"{r['sim_time_per_wall_s']:.4g} simulated s per wall s]", flush=True)
                results[label].append(r)
        text = report(results, args.flow)
        print(text)
        if args.json:
            args.json.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()}, "results": results,
                                             "report": text}, indent=1))
        if args.plot:
            plot(results, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
