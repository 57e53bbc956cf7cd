"""Spurious currents on the static drop (configs/two_phase/static_drop.yaml: dfdi + bonet_lok +
xu2009, 50 across, R = 0.25, sigma = 1, mu = 0.05) for several surface-tension models:
Ca = mu |v|max / sigma and the Laplace jump over time.

    NUMBA_NUM_THREADS=1 .venv/bin/python studies/surface_tension_currents.py csf hu_adams pairwise \
        [--t-end 0.5] [--set models.params.hu_adams.isotropic=traceless]

Needs the plugin packages installed (``make install``).  Prints one Markdown row per model.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

TIMES = (0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("models", nargs="+")
    ap.add_argument("--t-end", type=float, default=0.5)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out", default="out/st_currents")
    a = ap.parse_args()
    from porescale.io import open_run

    times = [t for t in TIMES if t <= a.t_end + 1e-12]
    print("| model | " + " | ".join(f"Ca(t={t:g})" for t in times) + " | jump error (final) | wall s |")
    print("|---|" + "---|" * (len(times) + 2))
    for m in a.models:
        out = Path(a.out) / m
        cmd = [sys.executable, "-m", "porescale", "run", "configs/two_phase/static_drop.yaml", "--set",
               f"models.surface_tension={m}", "--set", f"time.t_end={a.t_end}", "--set", f"output.dir={out}"]
        for s in a.set:
            cmd += ["--set", s]
        t0 = time.time()
        rc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.time() - t0
        if rc.returncode != 0:
            print(f"| {m} | failed: {(rc.stderr or rc.stdout).strip().splitlines()[-1]} |")
            continue
        d = open_run(out / "run.h5").diagnostics
        t = d["time"]
        ca = [f"{d['capillary_number'][np.argmin(np.abs(t - x))]:.2e}" for x in times]
        err = d["laplace_error"][-1]
        print(f"| {m} | " + " | ".join(ca) + f" | {100 * err:.2f} % | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
