"""Taylor–Green vortex, ISPH with particle shifting, against PySPH's ISPH.

Case: periodic unit box, U = 1, Re = 100, 50 x 50 particles, dt = 0.005, 400 steps to t = 2
(``configs/validation/taylor_green.yaml`` + ``models.shifting=xu2009``).  Reference:
max |v| = U exp(-8 pi^2 t / Re).  Errors at the end, for both codes:

* ``decay_error`` = |max_i |v_i| - U exp(-8 pi^2 t/Re)| / (U exp(-8 pi^2 t/Re));
* ``velocity_l1_error`` = sum_i |v_i - v_exact(r_i)| / sum_i |v_exact(r_i)| (vector difference);
* ``speed_l1_error`` = mean | |v_i| - |v_e,i| | / mean |v_e,i| (what PySPH's example calls its L1
  error: it ignores direction errors and is never larger);
* ``pressure_l1_error`` = mean |p - mean p - (p_e - mean p_e)| / max |p_e| (PySPH's definition);
* ``energy_error`` = sum |v_i|^2 / sum |v_e,i|^2 - 1.

Timed, in this process:

* ``import``: importing porescale and building the plugin registry;
* ``startup``: building a throwaway run (config, scene, first neighbour search) and advancing it two
  steps, which loads (or, with an empty numba cache, compiles) every numba kernel of the loop and
  imports pyamg; it is reported separately and is *not* in the time loop;
* ``time loop``: ``Simulation.run()`` of a fresh run: all 400 steps, per-step diagnostics and the
  HDF5 output (every ``output.every`` steps), what a user waits for;
* per-stage times inside the loop from ``sim.timers`` (neighbours, pair cache, kernel correction)
  and from wrappers the benchmark puts around the predictor, the projection, the solver, the
  moves and the shifting (no change to what they compute).

Rows (``--rows``, default all): ``config`` runs the config as it is (``dfdi`` with the
incremental projection and the AB2 viscous predictor); ``solver`` the same scheme with the
recommended solver settings (``FAST_SOLVER``).

``--pysph PYTHON`` also runs PySPH's own example (pysph/examples/taylor_green.py, ``--scheme isph``,
Xu shifting with and/or without its velocity correction, --nx 50 --re 100 --tf 2, dt = 0.005 from
its own limits) with that interpreter, reads its "Run took" (time loop) and "Setup took"
(start-up, Cython compile included) lines, and evaluates the same errors on its last output file.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_taylor_green.py [--rows config solver recommended]
        [--set PATH=VALUE ...] [--pysph /tmp/pysph/bin/python] [--repeat N] [--json OUT]

Timings need an otherwise idle machine: numba's parallel loops wait for their slowest thread.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_T0 = time.perf_counter()
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from porescale.config import load_config  # noqa: E402
from porescale.engine import Simulation  # noqa: E402
from porescale.registry import get_registry  # noqa: E402

CONFIG = ROOT / "configs" / "validation" / "taylor_green.yaml"

#: the settings every run of the benchmark adds to the config
DEFAULT_SET = [
    "models.shifting=xu2009",
    "output.every=50",
]

#: the PPE solver settings recommended for this case (justified in docs/performance.md)
FAST_SOLVER = [
    "models.params.pyamg_bicgstab.tol=1e-2",
    "models.params.pyamg_bicgstab.reuse=same_shape",
    "models.params.pyamg_bicgstab.backend=numba",
]

#: the rows of the comparison table: (label, extra overrides)
ROWS = {
    "config": ("the config as is (its scheme and solver settings)", []),
    "solver": ("the config's scheme, recommended solver settings", FAST_SOLVER),
}


# ---------------------------------------------------------------------------------------------
# stage timers (wrappers; they change nothing that is computed)
# ---------------------------------------------------------------------------------------------
class StageTimers:
    def __init__(self):
        self.t: dict[str, float] = {}
        self.n: dict[str, int] = {}

    def wrap(self, obj, name: str, label: str | None = None) -> None:
        fn = getattr(obj, name, None)
        if fn is None:
            return
        label = label or name
        t, n = self.t, self.n

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                t[label] = t.get(label, 0.0) + time.perf_counter() - t0
                n[label] = n.get(label, 0) + 1

        setattr(obj, name, timed)


def _instrument(sim, timers: StageTimers) -> None:
    import porescale.projection.core as core

    sch = sim.scheme
    timers.wrap(sch.predictor, "velocity", "predictor (Eq. 20)")
    timers.wrap(sch.projection, "project", "projection.project")
    timers.wrap(sch.projection, "solve", "projection.solve (all solves)")
    timers.wrap(sch.projection.solver, "solve", "ppe solve (solver plugin)")
    if sch.shifting is not None:
        timers.wrap(sch.shifting, "shift", "shifting.shift")
    timers.wrap(sim, "move_fluid", "move_fluid (+ update_pairs)")
    timers.wrap(sim, "update_pairs", "update_pairs (all calls)")
    timers.wrap(sim, "compute_diagnostics", "diagnostics")
    orig = core.assemble_ppe
    if not getattr(orig, "_bench_wrapped", False):
        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return orig(*a, **k)
            finally:
                label = "assemble_ppe"
                timers.t[label] = timers.t.get(label, 0.0) + time.perf_counter() - t0
                timers.n[label] = timers.n.get(label, 0) + 1
        timed._bench_wrapped = True
        timed._orig = orig
        core.assemble_ppe = timed


def _uninstrument() -> None:
    import porescale.projection.core as core

    f = core.assemble_ppe
    if getattr(f, "_bench_wrapped", False):
        core.assemble_ppe = f._orig


# ---------------------------------------------------------------------------------------------
# our run
# ---------------------------------------------------------------------------------------------
def _build(overrides, out_dir):
    return Simulation(load_config(CONFIG, overrides), get_registry(), out_dir=out_dir)


def run_ours(overrides: list[str], stages: bool = True, profile: str | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_tg_") as tmp:
        t0 = time.perf_counter()
        warm = _build(overrides + ["time.max_steps=2"], Path(tmp) / "warm")
        warm.run()
        startup = time.perf_counter() - t0
        del warm
        t0 = time.perf_counter()
        sim = _build(overrides, Path(tmp) / "run")
        build = time.perf_counter() - t0
        timers = StageTimers()
        if stages:
            sim.write_checkpoint = lambda *a, **k: None  # a checkpoint would pickle the stage wrappers
            _instrument(sim, timers)
        prof = None
        if profile:
            import cProfile

            prof = cProfile.Profile()
            prof.enable()
        t0 = time.perf_counter()
        summary = sim.run()
        loop = time.perf_counter() - t0
        if prof is not None:
            prof.disable()
            prof.dump_stats(profile)
        _uninstrument()
    shifting = sim.scheme.shifting
    diag = summary["final_diagnostics"]
    p = sim.particles
    ve = sim.scene.exact_velocity(p.position, sim.time)
    speed, speed_e = np.linalg.norm(p.velocity, axis=1), np.linalg.norm(ve, axis=1)
    pe = sim.scene.exact_pressure(p.position, sim.time)
    dp = (p.pressure - p.pressure.mean()) - (pe - pe.mean())
    return {
        "code": "porescale",
        "status": summary["status"],
        "steps": summary["steps"],
        "t": summary["time"],
        "particles": summary["particles"],
        "time_loop_s": loop,
        "startup_s": startup,
        "build_s": build,
        "decay_error": summary["reference_errors"].get("decay_error", float("nan")),
        "velocity_l1_error": summary["reference_errors"].get("velocity_l1_error", float("nan")),
        "speed_l1_error": float(np.mean(np.abs(speed - speed_e)) / np.mean(speed_e)),
        "pressure_l1_error": float(np.mean(np.abs(dp)) / np.abs(pe).max()),
        "energy_error": float(np.sum(speed ** 2) / np.sum(speed_e ** 2) - 1.0),
        "ppe_iterations_last": diag.get("ppe_iterations"),
        "shift_last": getattr(shifting, "last", {}) if shifting is not None else {},
        "engine_timers_s": summary["timers_s"],
        "stage_timers_s": timers.t,
        "stage_calls": timers.n,
        "overrides": overrides,
    }


# ---------------------------------------------------------------------------------------------
# PySPH
# ---------------------------------------------------------------------------------------------
_PYSPH_POST = r"""
import sys, json, glob, numpy as np
from pysph.solver.utils import load
files = sorted(glob.glob(sys.argv[1] + "/taylor_green_*.hdf5"),
               key=lambda f: int(f.rsplit("_", 1)[1].split(".")[0]))
re_ = float(sys.argv[2])
d = load(files[-1]); t = float(d["solver_data"]["t"]); a = d["arrays"]["fluid"]
x, y, u, v = a.get("x"), a.get("y"), a.get("u"), a.get("v")
f = np.exp(-8 * np.pi ** 2 / re_ * t)
ue = -f * np.cos(2 * np.pi * x) * np.sin(2 * np.pi * y)
ve = f * np.sin(2 * np.pi * x) * np.cos(2 * np.pi * y)
vm, vme = np.hypot(u, v), np.hypot(ue, ve)
p = a.get("p")
pe = -0.25 * f * f * (np.cos(4 * np.pi * x) + np.cos(4 * np.pi * y))
dp = (p - p.mean()) - (pe - pe.mean())
print(json.dumps({"t": t, "steps": int(d["solver_data"]["count"]), "particles": int(len(x)),
                  "pressure_l1_error": float(np.mean(np.abs(dp)) / np.abs(pe).max()),
                  "energy_error": float(np.sum(vm ** 2) / np.sum(vme ** 2) - 1.0),
                  "decay_error": float(abs(vm.max() - f) / f),
                  "speed_l1_error": float(np.mean(np.abs(vm - vme)) / np.mean(vme)),
                  "velocity_l1_error": float(np.sum(np.hypot(u - ue, v - ve)) / np.sum(vme))}))
"""


def pysph_example(python: str) -> Path:
    out = subprocess.run([python, "-c", "import pysph.examples, os; print(os.path.dirname(pysph.examples.__file__))"],
                         capture_output=True, text=True, check=True)
    return Path(out.stdout.strip()) / "taylor_green.py"


def run_pysph(python: str, shift_kind: str = "simple", correct_velocity: bool = True,
              extra: list[str] | None = None) -> dict:
    example = pysph_example(python)
    with tempfile.TemporaryDirectory(prefix="bench_tg_pysph_") as tmp:
        cmd = [python, str(example), "--scheme", "isph", "--nx", "50", "--re", "100", "--tf", "2",
               "--shift-freq", "1", "--shift-kind", shift_kind,
               *(["--shift-correct-vel"] if correct_velocity else []), "-d", tmp, *(extra or [])]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp)
        wall = time.perf_counter() - t0
        text = proc.stdout + proc.stderr
        # the example's post_process needs matplotlib and may fail after the run: the run is done
        took = re.search(r"Run took: ([0-9.]+) secs", text)
        setup = re.search(r"Setup took: ([0-9.]+) secs", text)
        if took is None:
            return {"code": "pysph", "status": "failed", "error": text[-2000:], "command": " ".join(cmd)}
        post = Path(tmp) / "_post.py"
        post.write_text(_PYSPH_POST)
        res = subprocess.run([python, str(post), tmp, "100"], capture_output=True, text=True)
        if res.returncode != 0:
            return {"code": "pysph", "status": "failed", "error": res.stderr[-2000:], "command": " ".join(cmd)}
        errs = json.loads(res.stdout.strip().splitlines()[-1])
    label = f"isph + {shift_kind} shift" + (" + velocity correction" if correct_velocity else "")
    return {"code": "pysph", "variant": label, "label": label, "status": "finished",
            "time_loop_s": float(took.group(1)), "startup_s": float(setup.group(1)) if setup else float("nan"),
            "process_wall_s": wall, **errs, "command": " ".join(cmd[1:])}


# ---------------------------------------------------------------------------------------------
def _print_result(r: dict) -> None:
    if r.get("status") == "failed":
        print(f"{r['code']}: FAILED\n{r.get('error', '')}")
        return
    print(f"{r['code']} [{r.get('label', '')}]: {r['steps']} steps to t = {r['t']:.4g}, "
          f"{r['particles']} particles")
    print(f"  time loop {r['time_loop_s']:.2f} s ({r['steps'] / r['time_loop_s']:.1f} steps/s); "
          f"startup/compile {r['startup_s']:.2f} s")
    print(f"  decay error {100 * r['decay_error']:.3f} %, L1 velocity error {100 * r['velocity_l1_error']:.3f} %, "
          f"L1 speed error {100 * r['speed_l1_error']:.3f} %, L1 pressure error "
          f"{100 * r.get('pressure_l1_error', float('nan')):.3f} %, kinetic energy error "
          f"{100 * r.get('energy_error', float('nan')):+.3f} %")
    st = r.get("stage_timers_s")
    if st:
        print("  inside the loop (s; nested: project contains solve and assembly, move_fluid contains "
              "update_pairs):")
        for k, v in sorted(st.items(), key=lambda kv: -kv[1]):
            print(f"    {k:<32s} {v:7.3f}  ({r['stage_calls'][k]} calls)")
        et = r["engine_timers_s"]
        print("    engine timers: " + ", ".join(f"{k} {v:.3f}" for k, v in et.items()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", nargs="+", choices=tuple(ROWS), default=list(ROWS),
                    help="which configurations to run (default: all, the table of docs/performance.md)")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="extra config overrides (after the benchmark's defaults)")
    ap.add_argument("--repeat", type=int, default=1, help="time-loop repeats per variant (best reported)")
    ap.add_argument("--no-stages", action="store_true", help="no stage wrappers (pure loop time)")
    ap.add_argument("--profile", metavar="FILE", help="cProfile the (last) time loop into FILE")
    ap.add_argument("--pysph", metavar="PYTHON", help="also run PySPH's example with this interpreter")
    ap.add_argument("--pysph-shift", choices=("simple", "fickian"), default="simple")
    ap.add_argument("--pysph-correct-vel", choices=("yes", "no", "both"), default="both",
                    help="PySPH's --shift-correct-vel (Taylor velocity correction, as ours does)")
    ap.add_argument("--json", metavar="OUT", help="write all results as JSON")
    args = ap.parse_args(argv)

    get_registry()
    t_import = time.perf_counter() - _T0
    import numba

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numba threads {numba.get_num_threads()}, Python {platform.python_version()}, "
          f"numpy {np.__version__}, numba {numba.__version__}")
    print(f"import porescale + registry: {t_import:.2f} s")
    results = []
    for row in args.rows:
        label, extra = ROWS[row]
        overrides = DEFAULT_SET + extra + args.set
        best = None
        for _ in range(max(args.repeat, 1)):
            r = run_ours(overrides, stages=not args.no_stages, profile=args.profile)
            if best is None or r["time_loop_s"] < best["time_loop_s"]:
                best = r
        best["import_s"] = t_import
        best["row"] = row
        best["label"] = label
        _print_result(best)
        results.append(best)
    if args.pysph:
        flags = {"yes": (True,), "no": (False,), "both": (True, False)}[args.pysph_correct_vel]
        for cv in flags:
            r = run_pysph(args.pysph, args.pysph_shift, cv)
            if r.get("status") == "failed":
                _print_result(r)
            else:
                print(f"pysph [{r['variant']}]: {r['steps']} steps to t = {r['t']:.4g}, {r['particles']} particles")
                print(f"  time loop ('Run took') {r['time_loop_s']:.2f} s; setup ('Setup took', Cython compile "
                      f"included when not cached) {r['startup_s']:.2f} s")
                print(f"  decay error {100 * r['decay_error']:.3f} %, L1 velocity error "
                      f"{100 * r['velocity_l1_error']:.3f} %, L1 speed error {100 * r['speed_l1_error']:.3f} %, "
                      f"L1 pressure error {100 * r['pressure_l1_error']:.3f} %, kinetic energy error "
                      f"{100 * r['energy_error']:+.3f} %")
            results.append(r)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=float))
    return 0 if all(r.get("status") == "finished" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
