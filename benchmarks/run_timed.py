"""Run ``porescale run CONFIG --set ...`` in a child process and record its wall time, its CPU time
(``resource.getrusage(RUSAGE_CHILDREN)``: user + system of the child) and the reference errors of
its ``summary.json``, as one JSON line appended to ``--log``.

The child gets ``NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1`` unless
``--threads`` says otherwise: on a shared machine the single-thread CPU time is the number that
does not depend on what else runs (wall time does).

    PYTHONPATH=. .venv/bin/python benchmarks/run_timed.py --log out.jsonl --out /tmp/run1 \
        configs/kunz2015/poiseuille.yaml --set scene.params.particles_across=25
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--out", required=True, help="output folder of the run")
    ap.add_argument("--log", type=Path, required=True, help="JSON-lines file the record is appended to")
    ap.add_argument("--label", default="")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--nice", type=int, default=0)
    args = ap.parse_args(argv)
    env = dict(os.environ)
    for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        env[k] = str(args.threads)
    root = Path(__file__).resolve().parents[1]
    env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")
    cmd = [sys.executable, "-m", "porescale", "run", args.config, "--out", args.out]
    for o in args.overrides:
        cmd += ["--set", o]
    if args.nice:
        cmd = ["nice", "-n", str(args.nice)] + cmd
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=root, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    rec = dict(label=args.label, config=args.config, overrides=args.overrides, threads=args.threads,
               rc=proc.returncode, wall_s=wall, cpu_s=cpu, stdout_tail=proc.stdout[-600:],
               stderr_tail=proc.stderr[-600:])
    summ = Path(args.out) / "summary.json"
    if summ.exists():
        s = json.loads(summ.read_text())
        rec.update(steps=s.get("steps"), status=s.get("status"), particles=s.get("particles"),
                   engine_wall_s=s.get("wall_time_s"), reference_errors=s.get("reference_errors"),
                   timers_s=s.get("timers_s"), final_diagnostics=s.get("final_diagnostics"))
    with args.log.open("a") as f:
        f.write(json.dumps(rec) + "\n")
    print(json.dumps({k: rec.get(k) for k in ("label", "rc", "wall_s", "cpu_s", "steps", "reference_errors")}))
    return proc.returncode


if __name__ == "__main__":
    raise SystemExit(main())
