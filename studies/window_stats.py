"""Mean, smallest and largest value of one diagnostic of a run over a window of steps or times
(quoted in docs/stability.md, "Water in air", and docs/validation/32-single-phase-flux.md).

    PYTHONPATH=. .venv/bin/python studies/window_stats.py RUN_FOLDER NAME --steps A B [--ref X] [--scale F]
    PYTHONPATH=. .venv/bin/python studies/window_stats.py RUN_FOLDER NAME --times A B [--ref X] [--scale F]

With ``--ref X`` the values are the relative error NAME / X - 1; ``--scale F`` multiplies them
(e.g. 6e7 for m^3/s -> ml/min).  Also prints the largest capillary number over the window where
the run has one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.io import open_run  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("name")
    window = ap.add_mutually_exclusive_group(required=True)
    window.add_argument("--steps", nargs=2, type=float, metavar=("A", "B"))
    window.add_argument("--times", nargs=2, type=float, metavar=("A", "B"))
    ap.add_argument("--ref", type=float, default=None)
    ap.add_argument("--scale", type=float, default=1.0)
    a = ap.parse_args(argv)
    d = open_run(Path(a.run) / "run.h5").diagnostics
    axis, (lo, hi) = (d["step"], a.steps) if a.steps else (d["time"], a.times)
    m = (axis >= lo) & (axis <= hi)
    v = np.asarray(d[a.name][m], dtype=float)
    if a.ref is not None:
        v = v / a.ref - 1.0
    v = v * a.scale
    print(f"{a.name}{' / ref - 1' if a.ref is not None else ''} over {int(m.sum())} rows: "
          f"mean {v.mean():+.4g}, min {v.min():+.4g}, max {v.max():+.4g}")
    if "capillary_number" in d:
        print(f"largest capillary_number over the window: {np.nanmax(d['capillary_number'][m]):.3g}")


if __name__ == "__main__":
    main()
