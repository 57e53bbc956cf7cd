"""Print the numbers that docs/validation/30-drainage.md (sections 5, 6, 6b) quotes from a run's
``run.h5`` and ``summary.json``.

    PYTHONPATH=. .venv/bin/python studies/drainage_tables.py OUT [--times 1e-3,2e-3,...] [--windows 10:50,100:150]

* particles at the start and the end (all, walls and ghosts included);
* ``di_shift_over_advection``: median and 10-90 % over steps > 10, or the median of each
  ``--windows`` step range and the largest value over their union;
* ``density_error_max`` (median, largest), PPE iterations (median, largest), direct fallbacks;
* at each of ``--times``: S_w, p_c at the continuous interfaces, a_wn, inflow velocity;
* for a quasistatic run: each relaxed state with the mean interface p_c over its last 0.8 ms.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    from porescale.io import open_run

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--times", default="")
    ap.add_argument("--windows", default="")
    args = ap.parse_args(argv)
    out = Path(args.out_dir)
    d = open_run(out / "run.h5").diagnostics
    step, t = d["step"], d["time"]
    print(f"particles: {int(d['particles'][0])} at the start, {int(d['particles'][-1])} at the end; "
          f"{int(step[-1])} steps to t = {t[-1] * 1e3:.3f} ms")
    if "di_shift_over_advection" in d:
        ds = d["di_shift_over_advection"]
        if args.windows:
            union = np.zeros(step.shape, dtype=bool)
            for w in args.windows.split(","):
                a, b = (int(v) for v in w.split(":"))
                m = (step >= a) & (step <= b)
                union |= m
                print(f"di_shift_over_advection, steps {a}-{b}: median {np.median(ds[m]):.3f}")
            print(f"di_shift_over_advection, largest over those steps: {ds[union].max():.3f}")
        else:
            m = step > 10
            print(f"di_shift_over_advection, steps > 10: median {np.median(ds[m]):.3f} "
                  f"(10-90 %: {np.percentile(ds[m], 10):.3f}-{np.percentile(ds[m], 90):.3f})")
    m = step > 0
    for k in ("density_error_max", "ppe_iterations", "di_ppe_iterations"):
        if k in d:
            print(f"{k}: median {np.nanmedian(d[k][m]):.3g}, largest {np.nanmax(d[k][m]):.3g}")
    if "p_c_interfaces" in d:
        pc = d["p_c_interfaces"][m]
        pc = pc[pc != 0]
        if pc.size:
            print(f"p_c_interfaces: median {np.median(pc):.0f} Pa, largest {pc.max():.0f} Pa, "
                  f"99th percentile {np.percentile(pc, 99):.0f} Pa")
    for k in ("ppe_fallback", "di_ppe_fallback"):
        if k in d:
            print(f"{k}: {int(np.nansum(d[k]))} steps")
    if args.times and "S_w" in d:
        print("| t [ms] | S_w | p_c interfaces [Pa] | a_wn [1/m] | inflow velocity [cm/s] |")
        for tt in (float(v) for v in args.times.split(",")):
            i = min(int(np.searchsorted(t, tt)), len(t) - 1)
            print(f"| {tt * 1e3:g} | {d['S_w'][i]:.3f} | {d['p_c_interfaces'][i]:.0f} | {d['a_wn'][i]:.0f} | "
                  f"{d['inflow_velocity'][i] * 100:.1f} |")
    summ = out / "summary.json"
    if summ.exists():
        s = json.loads(summ.read_text())
        print(f"status {s.get('status')}: {s.get('stop_reason') or ''}; reference_errors {s.get('reference_errors')}")
        states = (s.get("controllers") or {}).get("quasistatic_drainage", {}).get("relaxed_states", [])
        for r in states:
            w = (t > r["time"] - 0.8e-3) & (t <= r["time"])
            print(f"relaxed state {r['stage']}: S_w {r['S_w']:.3f}, p_c {r['p_c']:.0f} Pa, interfaces (last 0.8 ms) "
                  f"{np.mean(d['p_c_interfaces'][w]):.0f} Pa, inflow velocity {r['inflow_velocity']:.1e} m/s")
        fd = s.get("final_diagnostics", {})
        if "inlet_inserted_volume" in fd:
            v_in = fd["inlet_inserted_volume"] - fd["inlet_removed_volume"]
            v_out = fd["outlet_removed_volume"] - fd["outlet_inserted_volume"]
            print(f"net volume in at the inlet {v_in:.4e} m^2, out at the outlet {v_out:.4e} m^2 "
                  f"(outlet removed {fd['outlet_removed_volume']:.4e}, inserted {fd['outlet_inserted_volume']:.4e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
