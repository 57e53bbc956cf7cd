"""cProfile of a config's time step (the stage shares quoted in the closing notes and docs).

    PYTHONPATH=. NUMBA_NUM_THREADS=1 .venv/bin/python studies/profile_step.py CONFIG [--set PATH=VALUE ...]
        [--warmup 10] [--steps 40] [--sort cumulative|tottime] [--rows 45]

Builds the run without output, takes ``--warmup`` steps (compilation, the first hierarchy), then
profiles ``--steps`` steps and prints the wall time per step and the profile table.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from porescale import preflight  # noqa: E402
from porescale.config import load_config  # noqa: E402
from porescale.engine import Simulation  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE")
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--sort", choices=["cumulative", "tottime"], default="cumulative")
    ap.add_argument("--rows", type=int, default=45)
    args = ap.parse_args(argv)
    sim = Simulation(load_config(args.config, args.set), out_dir=None)
    sim.update_pairs()
    sim.dt_scaled = preflight.dt_limits(sim)
    for _ in range(args.warmup):
        sim.step()
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    for _ in range(args.steps):
        sim.step()
    prof.disable()
    print(f"wall per step {(time.perf_counter() - t0) / args.steps:.4f} s, {sim.particles.count} particles")
    pstats.Stats(prof).sort_stats(args.sort).print_stats(args.rows)


if __name__ == "__main__":
    main()
