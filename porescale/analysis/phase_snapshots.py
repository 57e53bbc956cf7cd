"""Figure of the phase distribution in snapshots of a run (one panel per snapshot).

    python -m porescale.analysis.phase_snapshots RUN.h5 OUT.png [--snapshots 0,3,-1] [--scale 1e3]

Wetting, non-wetting and wall particles in three colours; positions in mm by default.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

COLOURS = {0: "#2c3e8f", 1: "#4fc04f", 2: "#8c8c8c"}  # wetting, non-wetting, solid (porescale.particles.Phase)
NAMES = {0: "wetting", 1: "non-wetting", 2: "wall"}


def figure(run_path, out_png, snapshots=(-1,), scale: float = 1e3, unit: str = "mm") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from porescale.io import open_run

    run = open_run(run_path)
    n = len(run.snapshots)
    idx = [k % n for k in snapshots]
    first = run.snapshots[idx[0]]["position"]
    span = np.ptp(first, axis=0)
    w = 10.0
    h = max(1.5, w * span[1] / max(span[0], 1e-300)) + 0.6
    fig, axs = plt.subplots(len(idx), 1, figsize=(w, h * len(idx)), squeeze=False)
    for ax, k in zip(axs[:, 0], idx):
        s = run.snapshots[k]
        x = np.asarray(s["position"]) * scale
        ph = np.asarray(s["phase"])
        for code, colour in COLOURS.items():
            m = ph == code
            if m.any():
                ax.scatter(x[m, 0], x[m, 1], s=5.0, c=colour, label=NAMES[code], linewidths=0)
        ax.set_aspect("equal")
        ax.set_title(f"step {s.step}, t = {s.time * 1e3:.3f} ms")
        ax.set_xlabel(f"x [{unit}]")
        ax.set_ylabel(f"y [{unit}]")
    axs[0, 0].legend(loc="upper right", markerscale=3, fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("out_png")
    ap.add_argument("--snapshots", default="-1", help="comma-separated snapshot indices (negative from the end)")
    ap.add_argument("--scale", type=float, default=1e3)
    args = ap.parse_args(argv)
    figure(args.run, args.out_png, [int(k) for k in args.snapshots.split(",")], args.scale)
    return 0


if __name__ == "__main__":
    sys.exit(main())
