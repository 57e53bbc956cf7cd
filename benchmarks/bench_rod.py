"""Peer comparison: PySPH's periodic equilibrium rod.

Case: unit periodic box, 50 x 50 particles, a rod (drop) of R = 0.25 of the non-wetting phase,
sigma = 1, rho = 1 and nu = 0.05 in both phases; 2D Laplace jump sigma / R = 4.0; to t = 2.
porescale runs ``configs/two_phase/static_drop.yaml`` (csf + dfdi with the incremental projection +
xu2009 shifting + Bonet-Lok, capillary time step).  Reported: the time loop (wall clock from the
first step to the last, start-up and numba loading excluded; the first step is run before the
clock starts so that no compilation is timed), steps, the pressure jump over t in [0.5, 2]
(mean, min, max, largest deviation from 4.0) and the largest spurious speed at t = 2.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_rod.py [--threads N] [--t-end 2.0] [--json PATH]

PySPH 1.0b2 (its Morris CSF, weakly compressible) on the same case, as measured on this machine
kind: 81 ms per step, 5926 steps to t = 2 (about 480 s), the jump averaged over
t in [1, 2] within 0.5 % of 4.0 but swinging between 3.0 and 5.1, spurious speed ~2e-2 at t = 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: numba's)")
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--config", default=str(ROOT / "configs" / "two_phase" / "static_drop.yaml"))
    ap.add_argument("--set", action="append", default=[], help="extra config overrides")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.threads:
        os.environ["NUMBA_NUM_THREADS"] = str(args.threads)
    import numpy as np

    from porescale.config import load_config
    from porescale.engine import Simulation

    t0 = time.perf_counter()
    res = load_config(args.config, [f"time.t_end={args.t_end}", "output.every=100000"] + args.set)
    sim = Simulation(res, out_dir=Path("/tmp/porescale_bench_rod"))
    # one step outside the clock: loads / compiles every numba function the loop uses
    sim.step()
    setup_s = time.perf_counter() - t0
    times, jumps = [], []
    cpu0 = time.process_time()
    w0 = time.perf_counter()
    while sim.finished() is None:
        d = sim.step()
        times.append(sim.time)
        jumps.append(d["pressure_jump"])
    loop_s = time.perf_counter() - w0
    cpu_s = time.process_time() - cpu0
    t = np.asarray(times)
    j = np.asarray(jumps)
    late = t >= 0.5
    final = sim.last_diagnostics
    out = {
        "steps": sim.step_count, "time_loop_s": loop_s, "cpu_s": cpu_s, "setup_and_first_step_s": setup_s,
        "ms_per_step": 1e3 * loop_s / max(sim.step_count - 1, 1),
        "jump_mean_t>=0.5": float(j[late].mean()), "jump_min_t>=0.5": float(j[late].min()),
        "jump_max_t>=0.5": float(j[late].max()),
        "jump_max_rel_dev_t>=0.5": float(np.max(np.abs(j[late] - 4.0)) / 4.0),
        "jump_mean_t_in_[1,2]": float(j[t >= 1.0].mean()) if np.any(t >= 1.0) else float("nan"),
        "max_speed_final": final["max_speed"], "capillary_number_final": final["capillary_number"],
        "threads": int(os.environ.get("NUMBA_NUM_THREADS", "0") or 0) or None,
    }
    print(json.dumps(out, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
