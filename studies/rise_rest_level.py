"""The level and the angle a capillary rise settles to, from its run folders (docs/validation/21-contact-line.md).

For each run folder: the resolution, the steps and wall time, and over the window [t0, t_end] of
its diagnostics the mean level h_w / h_eq (its range over 0.05-s sub-windows), the mean lift of
the surface forces (surface_force_y + contact_line_force_y) / (2 sigma cos theta0) (in the
continuum 1 in every state, so the level at rest is h_eq times it: docs/models.md, "Capillary
rise"), the meniscus circle-fit angle (median of the per-step values, which scatter by ~15 deg
with outliers, and the range of the sub-window medians) and
the contact-line force's own estimate clf_angle_deg.  With ``--series`` also the 0.05-s windows.

    PYTHONPATH=. .venv/bin/python studies/rise_rest_level.py RUN_FOLDER... [--from T0] [--series]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.io.reader import open_run  # noqa: E402

WINDOW = 0.05  # s, the sub-windows of the ranges


def _windows(t, values, t0):
    """Per 0.05-s window from t0: the mean of each series, the median of the last (the fit angle)."""
    edges = np.arange(t0, t[-1] + 1e-12, WINDOW)
    out = []
    for a in edges:
        m = (t >= a) & (t < a + WINDOW)
        if m.sum() >= 5:
            *head, last = values
            out.append((a, *(float(np.mean(v[m])) for v in head), float(np.nanmedian(last[m]))))
    return out


def _fmt(x: float) -> str:
    return f"{x:.4f}" if np.isfinite(x) else "-"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders of porescale run configs/two_phase/capillary_rise.yaml")
    ap.add_argument("--from", dest="t0", type=float, default=None,
                    help="start of the averaging window [s] (default: the second half of each run)")
    ap.add_argument("--series", action="store_true", help="print the 0.05-s windows too")
    args = ap.parse_args(argv)
    print("| run | across | steps | t_end [s] | wall [s] | window [s] | h_w / h_eq (0.05-s range) | lift | "
          "fit angle, median [deg] (0.05-s range) | CLF estimate [deg] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for folder in args.runs:
        folder = Path(folder)
        cfg = json.loads((folder / "summary.json").read_text()) if (folder / "summary.json").exists() else {}
        with open_run(folder / "run.h5") as run:
            d = run.diagnostics
            attrs = run.config
        t = np.asarray(d["time"])
        h_eq = float(np.asarray(d["h_eq"])[-1])
        level = np.asarray(d["h_w"]) / h_eq
        params = (attrs or {}).get("scene", {}).get("params", {}) if isinstance(attrs, dict) else {}
        sigma = float(params.get("sigma", 0.055))
        theta0 = float(params.get("theta0", 45.0))
        pull = 2.0 * sigma * math.cos(math.radians(theta0))
        if "surface_force_y" in d:
            lift = (np.asarray(d["surface_force_y"]) + np.asarray(d["contact_line_force_y"])) / pull
        else:  # a run of a version without the force diagnostics
            lift = np.full(t.shape, np.nan)
        fit = np.asarray(d["contact_angle_fit_deg"])
        est = np.asarray(d["clf_angle_deg"])
        t0 = args.t0 if args.t0 is not None else 0.5 * t[-1]
        m = t >= t0
        fit = np.where(fit > 0.0, fit, np.nan)  # -1: too few interface points for a fit
        wins = _windows(t, (level, lift, est, fit), t0)
        lv = [w[1] for w in wins]
        fv = [w[4] for w in wins]
        across = params.get("particles_across", "?")
        wall = cfg.get("wall_time_s", float("nan"))
        print(f"| {folder.name} | {across} | {len(t) - 1} | {t[-1]:.3f} | {wall:.0f} | {t0:.2f}-{t[-1]:.2f} | "
              f"{level[m].mean():.4f} ({min(lv):.4f}-{max(lv):.4f}) | {_fmt(lift[m].mean())} | "
              f"{np.nanmedian(fit[m]):.1f} ({min(fv):.1f}-{max(fv):.1f}) | {est[m].mean():.1f} |")
        if args.series:
            for a, lw, li, ew, fw in _windows(t, (level, lift, est, fit), 0.0):
                print(f"|  | | | | | {a:.2f}-{a + WINDOW:.2f} | {lw:.4f} | {_fmt(li)} | {fw:.1f} | {ew:.1f} |")


if __name__ == "__main__":
    main()
