"""The velocity flux of a micro-model run against the particles its open planes insert and remove
(quoted in docs/validation/32-single-phase-flux.md and 33-pressure-sweep.md).

    PYTHONPATH=. .venv/bin/python studies/plane_throughput.py RUN_FOLDER --times A B [--times C D ...]
    PYTHONPATH=. .venv/bin/python studies/plane_throughput.py RUN_FOLDER --fifths

Per window: the mean of ``inflow_velocity`` (mean x-velocity of the real fluid in the inflow
channel) and ``volume_flux`` (the same x width x depth), the inlet's net insertions and the
outlet's net removals differenced over the window (as a velocity over the width, and as a flux),
and the median of ``di_shift_over_advection``.  ``--fifths``: the second to the fifth fifth of the
run.  Then the signed volume balance (net in - net out) in particles, largest |value| and its time.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.analysis.phase_snapshots import _Geometry  # noqa: E402
from porescale.io import open_run  # noqa: E402

ML_PER_MIN = 6e7  # m^3/s -> ml/min


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--times", nargs=2, type=float, action="append", metavar=("A", "B"), help="window [s]")
    ap.add_argument("--fifths", action="store_true", help="the second to the fifth fifth of the run")
    a = ap.parse_args(argv)
    with open_run(Path(a.run) / "run.h5") as run:
        d = run.diagnostics
        geo = _Geometry(run)
        depth = float((run.config["models"].get("params", {}).get("hele_shaw") or {}).get("depth", 100e-6))
    t = np.asarray(d["time"])
    width, dx = geo.W, geo.dx
    net_in = d["inlet_inserted_volume"] - d["inlet_removed_volume"]
    net_out = d["outlet_removed_volume"] - d["outlet_inserted_volume"]
    windows = [tuple(w) for w in a.times or []]
    if a.fifths:
        windows += [(f * t[-1], (f + 0.2) * t[-1]) for f in (0.2, 0.4, 0.6, 0.8)]
    if not windows:
        ap.error("give --times A B or --fifths")
    print(f"{a.run}: dx = {dx:.4g} m, width = {width:.4g} m, depth = {depth:.4g} m, t_end = {t[-1]:.6g} s")
    print("window [ms] | inflow_velocity [cm/s] | inlet insertions / width [cm/s] | outlet removals / width [cm/s] "
          "| volume_flux [ml/min] | insertions [ml/min] | removals [ml/min] | di_shift_over_advection (median)")
    for lo, hi in windows:
        m = (t >= lo * (1 - 1e-9)) & (t <= hi * (1 + 1e-9))
        if m.sum() < 2:
            print(f"{lo * 1e3:.3g}-{hi * 1e3:.3g} | no rows")
            continue
        i0, i1 = np.flatnonzero(m)[[0, -1]]
        span = t[i1] - t[i0]
        q_in, q_out = (net_in[i1] - net_in[i0]) / span, (net_out[i1] - net_out[i0]) / span  # [m^2/s]
        shift = np.median(d["di_shift_over_advection"][m]) if "di_shift_over_advection" in d else float("nan")
        print(f"{lo * 1e3:.3g}-{hi * 1e3:.3g} | {np.mean(d['inflow_velocity'][m]) * 100:.3g} | "
              f"{q_in / width * 100:.3g} | {q_out / width * 100:.3g} | {np.mean(d['volume_flux'][m]) * ML_PER_MIN:.3g} | "
              f"{q_in * depth * ML_PER_MIN:.3g} | {q_out * depth * ML_PER_MIN:.3g} | {shift:.3g}")
    dn = (net_in - net_out) / dx ** 2
    k = int(np.argmax(np.abs(dn)))
    print(f"volume balance: largest |net in - net out| = {abs(dn[k]):.0f} particles at t = {t[k] * 1e3:.3g} ms; "
          f"at the end {dn[-1]:+.0f}; mean over the second half {np.mean(dn[t >= t[-1] / 2]):+.1f}")


if __name__ == "__main__":
    main()
