"""Markdown rows of the spurious-current table from static-drop runs:
Ca = mu |v|max / sigma at given steps, the largest Ca over each stretch between them, the jump and
the mixing index at the last step.

    PYTHONPATH=. .venv/bin/python studies/spurious_table.py NAME=out/run/run.h5 [NAME=...]

The runs come from ``porescale run configs/two_phase/static_drop.yaml --set time.t_end=100
--set time.max_steps=10000 [--set models.surface_tension=MODEL] --set output.dir=...``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STEPS = (100, 500, 1000, 2000, 5000, 10000)


def main(argv=None) -> int:
    from porescale.io import open_run

    args = argv if argv is not None else sys.argv[1:]
    print("| model | " + " | ".join(f"Ca at {s}" for s in STEPS) + " | largest Ca in "
          + " / ".join(f"({a},{b}]" for a, b in zip((0,) + STEPS[:-1], STEPS)) + " | jump at 1e4 (mean over 5e3-1e4) | mixing at 1e4 |")
    print("|---|" + "---:|" * (len(STEPS) + 3))
    for arg in args:
        name, path = arg.split("=", 1)
        d = open_run(path).diagnostics
        step = np.asarray(d["step"]).astype(int)
        ca = np.asarray(d["capillary_number"])
        jump = np.asarray(d["pressure_jump"])
        at, seg = [], []
        lo = 0
        for s in STEPS:
            k = np.flatnonzero(step == s)
            at.append(f"{ca[k[0]]:.2e}" if k.size else "-")
            m = (step > lo) & (step <= s)
            seg.append(f"{ca[m].max():.1e}" if m.any() else "-")
            lo = s
        late = (step > 5000)
        mix = d["mixing_index"][-1] if "mixing_index" in d else float("nan")
        print(f"| {name} | " + " | ".join(at) + " | " + " / ".join(seg)
              + f" | {jump[-1]:.3f} ({jump[late].mean():.3f}) | {mix:.1e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
