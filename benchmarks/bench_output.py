"""Cost of the run file, the restart checkpoints and the file discipline on a real scene.

Builds ``configs/kunz2015/mini_drainage.yaml`` (or ``--config``), advances it ``--steps`` steps,
then times, on that state:

* ``snapshot``: ``RunWriter.write_snapshot`` of the particle set (+ the engine's extra fields);
* ``diagnostics row``: ``append_diagnostics`` with the run's diagnostics, written a row at a time
  (``diagnostics_buffer = 1``; the default buffers 50);
* ``checkpoint``: ``porescale.checkpoint.write`` (pickle of the whole state, fsync, rename);
* ``step``: the mean wall time of a step of this run (the denominator of the fractions).

The fractions printed are the cost per step of each at the config's output settings and at the
default checkpoint interval (``output.checkpoint_interval``).  Run it from the repository root:

    .venv/bin/python benchmarks/bench_output.py [--config CFG] [--steps 40] [--repeat 20] [--json OUT]

To compare with another checkout, run the same script with ``PYTHONPATH=<that checkout>`` (the
script only uses ``RunWriter`` and, when present, ``porescale.checkpoint``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "kunz2015" / "mini_drainage.yaml"))
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    import porescale
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.io import RunWriter

    tmp = Path(tempfile.mkdtemp(prefix="bench_output_"))
    sim = Simulation(load_config(args.config, args.set + [f"time.max_steps={args.steps}", "output.progress='off'"]),
                     out_dir=tmp / "run")
    t0 = time.perf_counter()
    sim.run()
    step_s = (time.perf_counter() - t0) / max(args.steps, 1)
    cfg = sim.config
    diag = sim.compute_diagnostics()
    w = RunWriter(tmp / "w.h5", sim.resolved.to_dict(), sim.metadata(), diagnostics_buffer=1)
    extras = sim.snapshot_extras()
    t0 = time.perf_counter()
    for k in range(args.repeat):
        w.write_snapshot(sim.time, k, sim.particles, extras)
    snap_s = (time.perf_counter() - t0) / args.repeat
    t0 = time.perf_counter()
    for k in range(10 * args.repeat):
        w.append_diagnostics(sim.time, k, diag)
    row_s = (time.perf_counter() - t0) / (10 * args.repeat)
    w.close()
    out = {"porescale": str(Path(porescale.__file__).parent), "particles": int(sim.particles.count),
           "step_s": step_s, "snapshot_s": snap_s, "diagnostics_row_s": row_s,
           "output_every": cfg.output.every, "diagnostics_buffer": cfg.output.diagnostics_buffer}
    out["output_fraction"] = (snap_s / cfg.output.every + row_s / cfg.output.diagnostics_buffer) / step_s
    if hasattr(sim, "checkpoint_state"):  # a checkout with restart checkpoints
        from porescale import checkpoint

        t0 = time.perf_counter()
        for _ in range(5):
            size = checkpoint.write(sim, tmp / "c.pkl")
        ck_s = (time.perf_counter() - t0) / 5
        out.update(checkpoint_s=ck_s, checkpoint_bytes=size, checkpoint_interval_s=cfg.output.checkpoint_interval,
                   checkpoint_fraction=ck_s / cfg.output.checkpoint_interval)
    print(json.dumps(out, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
