"""The drives and pauses of a quasistatic drainage run, one line each (quoted in
docs/validation/33-pressure-sweep.md).

    PYTHONPATH=. .venv/bin/python studies/quasistatic_stages.py RUN_FOLDER

Per drive (set point on): its time span, S_w at its ends, the means of the controller's inflow
measure (``pi_inflow_velocity``) and of the inflow channel's mean x-velocity (``inflow_velocity``),
and the range of dp = p_in - p_out.  Per pause (``qs_relaxing``): the S_w drop, and over its last
20 % (where p_c is averaged) the two inflow means and the mean dp.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.io import open_run  # noqa: E402


def main(argv=None) -> None:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        raise SystemExit(__doc__)
    with open_run(Path(args[0]) / "run.h5") as run:
        g = run.diagnostics
        t, relax, s_w = (np.asarray(g[k], dtype=float) for k in ("time", "qs_relaxing", "S_w"))
        dp, measure, vel = (np.asarray(g[k], dtype=float) for k in ("pi_dp", "pi_inflow_velocity", "inflow_velocity"))
    for seg in np.split(np.arange(t.size), np.flatnonzero(np.diff(relax) != 0) + 1):
        span = f"{t[seg[0]] * 1e3:6.1f}-{t[seg[-1]] * 1e3:6.1f} ms: S_w {s_w[seg[0]]:.4f} -> {s_w[seg[-1]]:.4f}"
        if relax[seg[0]] == 1:
            last = seg[int(0.8 * seg.size):]
            print(f"pause {span} (drop {s_w[seg[0]] - s_w[seg[-1]]:.4f}); last 20 %: measure "
                  f"{measure[last].mean() * 100:.3f} cm/s, velocity {vel[last].mean() * 100:.3f} cm/s, "
                  f"dp {dp[last].mean():.0f} Pa")
        else:
            print(f"drive {span}; measure {measure[seg].mean() * 100:.3f} cm/s, velocity "
                  f"{vel[seg].mean() * 100:.3f} cm/s, dp {dp[seg].min():.0f}-{dp[seg].max():.0f} Pa")


if __name__ == "__main__":
    main()
