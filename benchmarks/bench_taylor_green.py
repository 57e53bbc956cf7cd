"""Taylor–Green vortex, ISPH ``df`` + particle shifting, against PySPH's ISPH (issue 3).

Case: periodic unit box, U = 1, Re = 100, 50 x 50 particles, dt = 0.005, 400 steps to t = 2
(``configs/validation/taylor_green.yaml``).  Reference: max |v| = U exp(-8 pi^2 t / Re).  Errors at
the end (the scene's ``reference_errors``):

* ``decay_error`` = |max_i |v_i| - U exp(-8 pi^2 t/Re)| / (U exp(-8 pi^2 t/Re));
* ``velocity_l1_error`` = sum_i |v_i - v_exact(r_i)| / sum_i |v_exact(r_i)| (vector difference).
  PySPH's example reports the L1 error of the speed instead, mean | |v_i| - |v_e,i| | / mean |v_e,i|,
  which ignores direction errors and is never larger; both are printed for both codes.

Timed, in this process:

* ``import``: importing porescale and building the plugin registry;
* ``startup``: building a throwaway run (config, scene, first neighbour search) and advancing it two
  steps, which loads (or, with an empty numba cache, compiles) every numba kernel of the loop and
  imports pyamg; it is reported separately and is *not* in the time loop;
* ``time loop``: ``Simulation.run()`` of a fresh run: all 400 steps, per-step diagnostics and the
  HDF5 output (every ``output.every`` steps), what a user waits for;
* per-stage times inside the loop from ``sim.timers`` (neighbours, pair cache, kernel correction)
  and from wrappers the benchmark puts around the scheme's stages and the solver (no change to
  what they compute).

``--scheme as_is`` runs the repository's ``df`` scheme.  If that scheme does not call the shifting
model yet, the benchmark adds the call the scheme is meant to make at the end of each step
(``shift(sim, dt)`` then ``sim.update_pairs()``) by a subclass here, not in the repository.
``--scheme recommended`` runs a subclass with the changes recommended for the scheme in
docs/performance.md ("Taylor–Green against PySPH"), to measure their effect.

``--pysph PYTHON`` also runs PySPH's own example (pysph/examples/taylor_green.py, ``--scheme isph``,
Xu shifting with velocity correction, --nx 50 --re 100 --tf 2, dt = 0.005 from its own limits) with
that interpreter, reads its "Run took" (time loop) and "Setup took" (start-up, Cython compile
included) lines, and evaluates the same two errors on its last output file.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_taylor_green.py [--scheme as_is|recommended|both]
        [--set PATH=VALUE ...] [--pysph /tmp/pysph/bin/python] [--repeat N] [--json OUT]
"""

from __future__ import annotations

import argparse
import contextlib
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

#: the settings the benchmark runs with on top of the config (each justified in docs/performance.md)
DEFAULT_SET = [
    "models.shifting=xu2009",
    "output.every=50",
]


# ---------------------------------------------------------------------------------------------
# scheme variants (subclasses live here, never in the repository's scheme)
# ---------------------------------------------------------------------------------------------
def _scheme_calls_shifting(scheme) -> bool:
    """True when the repository's df scheme already applies the selected shifting model."""
    import inspect

    src = inspect.getsource(type(scheme))
    return "shift(sim" in src or ".shift(" in src


def _add_shifting_call(sim) -> None:
    """Make the scheme call ``shift(sim, dt)`` + ``update_pairs()`` at the end of each step."""
    scheme = sim.scheme
    shifting = sim.models.get("shifting")
    if shifting is None or _scheme_calls_shifting(scheme):
        return
    advance = scheme.advance

    def advance_with_shift(sim_, dt):
        advance(sim_, dt)
        shifting.shift(sim_, dt)
        sim_.update_pairs()

    scheme.advance = advance_with_shift


def _make_recommended(sim) -> None:
    """The recommended scheme changes (docs/performance.md), applied to this instance only."""
    from recommended_scheme import install  # benchmarks/recommended_scheme.py

    install(sim)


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
    import porescale.ppe as ppe

    sch = sim.scheme
    for stage in ("predictor", "project", "move"):
        timers.wrap(sch, stage, f"scheme.{stage}")
    timers.wrap(sch.solver, "solve", "ppe solve (solver plugin)")
    if sim.models.get("shifting") is not None:
        timers.wrap(sim.models["shifting"], "shift", "shifting.shift")
    timers.wrap(sim, "update_pairs", "update_pairs (all calls)")
    timers.wrap(sim, "compute_diagnostics", "diagnostics")
    # module-level functions the scheme imports at call time
    for fname in ("assemble_ppe",):
        orig = getattr(ppe, fname)
        if getattr(orig, "_bench_wrapped", False):
            continue

        def make(orig=orig, label=f"ppe.{fname}"):
            def timed(*a, **k):
                t0 = time.perf_counter()
                try:
                    return orig(*a, **k)
                finally:
                    timers.t[label] = timers.t.get(label, 0.0) + time.perf_counter() - t0
                    timers.n[label] = timers.n.get(label, 0) + 1
            timed._bench_wrapped = True
            timed._orig = orig
            return timed

        setattr(ppe, fname, make())


def _uninstrument() -> None:
    import porescale.ppe as ppe

    for fname in ("assemble_ppe",):
        f = getattr(ppe, fname)
        if getattr(f, "_bench_wrapped", False):
            setattr(ppe, fname, f._orig)


# ---------------------------------------------------------------------------------------------
# our run
# ---------------------------------------------------------------------------------------------
def _build(overrides, variant, out_dir):
    resolved = load_config(CONFIG, overrides)
    sim = Simulation(resolved, get_registry(), out_dir=out_dir)
    if variant == "recommended":
        _make_recommended(sim)
    else:
        _add_shifting_call(sim)
    return sim


def run_ours(overrides: list[str], variant: str, stages: bool = True, profile: str | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_tg_") as tmp:
        t0 = time.perf_counter()
        warm = _build(overrides + ["time.max_steps=2"], variant, Path(tmp) / "warm")
        warm.run()
        startup = time.perf_counter() - t0
        del warm
        t0 = time.perf_counter()
        sim = _build(overrides, variant, Path(tmp) / "run")
        build = time.perf_counter() - t0
        timers = StageTimers()
        if stages:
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
    shifting = sim.models.get("shifting")
    diag = summary["final_diagnostics"]
    p = sim.particles
    ve = sim.scene.exact_velocity(p.position, sim.time)
    speed, speed_e = np.linalg.norm(p.velocity, axis=1), np.linalg.norm(ve, axis=1)
    return {
        "code": "porescale",
        "variant": variant,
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
print(json.dumps({"t": t, "steps": int(d["solver_data"]["count"]), "particles": int(len(x)),
                  "decay_error": float(abs(vm.max() - f) / f),
                  "speed_l1_error": float(np.mean(np.abs(vm - vme)) / np.mean(vme)),
                  "velocity_l1_error": float(np.sum(np.hypot(u - ue, v - ve)) / np.sum(vme))}))
"""


def pysph_example(python: str) -> Path:
    out = subprocess.run([python, "-c", "import pysph.examples, os; print(os.path.dirname(pysph.examples.__file__))"],
                         capture_output=True, text=True, check=True)
    return Path(out.stdout.strip()) / "taylor_green.py"


def run_pysph(python: str, shift_kind: str = "simple", extra: list[str] | None = None) -> dict:
    example = pysph_example(python)
    with tempfile.TemporaryDirectory(prefix="bench_tg_pysph_") as tmp:
        cmd = [python, str(example), "--scheme", "isph", "--nx", "50", "--re", "100", "--tf", "2",
               "--shift-freq", "1", "--shift-kind", shift_kind, "--shift-correct-vel", "-d", tmp, *(extra or [])]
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
    return {"code": "pysph", "variant": f"isph + {shift_kind} shift", "status": "finished",
            "time_loop_s": float(took.group(1)), "startup_s": float(setup.group(1)) if setup else float("nan"),
            "process_wall_s": wall, **errs, "command": " ".join(cmd[1:])}


# ---------------------------------------------------------------------------------------------
def _print_result(r: dict) -> None:
    if r.get("status") == "failed":
        print(f"{r['code']}: FAILED\n{r.get('error', '')}")
        return
    print(f"{r['code']} [{r.get('variant', '')}]: {r['steps']} steps to t = {r['t']:.4g}, {r['particles']} particles")
    print(f"  time loop {r['time_loop_s']:.2f} s ({r['steps'] / r['time_loop_s']:.1f} steps/s); "
          f"startup/compile {r['startup_s']:.2f} s")
    print(f"  decay error {100 * r['decay_error']:.3f} %, L1 velocity error {100 * r['velocity_l1_error']:.3f} %, "
          f"L1 speed error {100 * r['speed_l1_error']:.3f} %")
    st = r.get("stage_timers_s")
    if st:
        print("  inside the loop (s; nested: project contains solve and assembly, move contains update_pairs "
              "and shifting):")
        for k, v in sorted(st.items(), key=lambda kv: -kv[1]):
            print(f"    {k:<32s} {v:7.3f}  ({r['stage_calls'][k]} calls)")
        et = r["engine_timers_s"]
        print("    engine timers: " + ", ".join(f"{k} {v:.3f}" for k, v in et.items()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheme", choices=("as_is", "recommended", "both"), default="both")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="extra config overrides (after the benchmark's defaults)")
    ap.add_argument("--repeat", type=int, default=1, help="time-loop repeats per variant (best reported)")
    ap.add_argument("--no-stages", action="store_true", help="no stage wrappers (pure loop time)")
    ap.add_argument("--profile", metavar="FILE", help="cProfile the (last) time loop into FILE")
    ap.add_argument("--pysph", metavar="PYTHON", help="also run PySPH's example with this interpreter")
    ap.add_argument("--pysph-shift", choices=("simple", "fickian"), default="simple")
    ap.add_argument("--json", metavar="OUT", help="write all results as JSON")
    args = ap.parse_args(argv)

    get_registry()
    t_import = time.perf_counter() - _T0
    import numba

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numba threads {numba.get_num_threads()}, Python {platform.python_version()}, "
          f"numpy {np.__version__}, numba {numba.__version__}")
    print(f"import porescale + registry: {t_import:.2f} s")
    overrides = DEFAULT_SET + args.set
    variants = ("as_is", "recommended") if args.scheme == "both" else (args.scheme,)
    results = []
    for v in variants:
        best = None
        for _ in range(max(args.repeat, 1)):
            r = run_ours(overrides, v, stages=not args.no_stages, profile=args.profile)
            if best is None or r["time_loop_s"] < best["time_loop_s"]:
                best = r
        best["import_s"] = t_import
        _print_result(best)
        results.append(best)
    if args.pysph:
        r = run_pysph(args.pysph, args.pysph_shift)
        if r.get("status") == "failed":
            _print_result(r)
        else:
            print(f"pysph [{r['variant']}]: {r['steps']} steps to t = {r['t']:.4g}, {r['particles']} particles")
            print(f"  time loop ('Run took') {r['time_loop_s']:.2f} s; setup ('Setup took', Cython compile "
                  f"included when not cached) {r['startup_s']:.2f} s")
            print(f"  decay error {100 * r['decay_error']:.3f} %, L1 velocity error "
                  f"{100 * r['velocity_l1_error']:.3f} %, L1 speed error {100 * r['speed_l1_error']:.3f} %")
        results.append(r)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=float))
    return 0 if all(r.get("status") == "finished" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
