"""Poiseuille validation figure: velocity profiles against the transient series (Kunz Fig. 5a)
and the pressure along the channel against the linear profile (Fig. 5b).

    python -m porescale.analysis.poiseuille_report RUN [OUT.png]      (or: porescale report poiseuille RUN)

RUN is the folder of a ``poiseuille`` run (``porescale run configs/kunz2015/poiseuille.yaml``) or its
``run.h5``; the figure goes to OUT.png (default RUN/poiseuille_report.png).  The profiles are those
of the snapshots at the config's ``output.times`` (the last snapshot when there are none); one line
per profile with its mean velocity error is printed.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def profiles(run_path: str, out_png: str) -> list[dict]:
    from porescale.io import open_run
    from porescale.plotting import label_axis, new_figure, save
    from porescale.references.poiseuille import poiseuille_velocity, steady_centreline

    run = open_run(run_path)
    prm = run.config["scene"]["params"]
    D = prm["D"]
    L = prm["length"] or 3 * D
    rho, mu, dp = prm["rho"], prm["mu"], prm["dp"]
    F, nu = dp / (rho * L), mu / rho
    umax = steady_centreline(D, F, nu)
    targets = run.config["output"]["times"] or [run.snapshots[-1].time]
    snaps = []
    for t in targets:
        snaps.append(min((s for s in run.snapshots if s.time >= t * (1 - 1e-9)), key=lambda s: s.time,
                         default=run.snapshots[-1]))
    fig, axes = new_figure(1, 2, width=11, height=4.2)
    ax1, ax2 = axes[0]
    yy = np.linspace(0, D, 200)
    rows = []
    for s in snaps:
        f = (s.phase != 2) & (s.fields["ghost_of"] < 0)
        x, y = s.position[f, 0], s.position[f, 1]
        u = s.velocity[f, 0]
        ue = poiseuille_velocity(y, s.time, D, F, nu)
        ts = s.time * umax / D
        err = float(np.mean(np.abs(u - ue)) / np.max(poiseuille_velocity(np.array([D / 2]), s.time, D, F, nu)))
        rows.append({"t_star": ts, "time": s.time, "velocity_error_mean": err})
        mid = (x > 0.25 * L) & (x < 0.75 * L)
        ax1.plot(u[mid] / umax, y[mid] / D, ".", ms=2, alpha=0.4)
        ax1.plot(poiseuille_velocity(yy, s.time, D, F, nu) / umax, yy / D, "k-", lw=1)
        ax1.text(float(np.max(u[mid]) / umax), 0.5, f" t*={ts:.2f}", va="center", fontsize=8)
    last = snaps[-1]
    f = (last.phase != 2) & (last.fields["ghost_of"] < 0)
    x, p = last.position[f, 0], last.pressure[f]
    if "x_solved" in last.fields:
        # the pressure belongs to the positions of its PPE solve (the start of the last step);
        # particles inserted after that solve have none
        xs = last.fields["x_solved"][f]
        ok = np.isfinite(xs)
        x, p = xs[ok], p[ok]
    nb = max(int(L / (2.0 * run.metadata["dx"])), 4)
    k = np.clip((x / L * nb).astype(int), 0, nb - 1)
    cnt = np.bincount(k, minlength=nb)
    dev = np.bincount(k, weights=p - dp * (1 - x / L), minlength=nb) / np.maximum(cnt, 1)
    ax2.plot((np.arange(nb) + 0.5) / nb * L / D, dev / dp * 100, "o-", ms=3)
    ax2.axhline(0, color="k", lw=0.8)
    label_axis(ax1, x=("u / u_max (steady centreline)", "-"), y=("y / D", "-"))
    ax1.set_title("velocity: SPH (dots, 0.25 L < x < 0.75 L) vs series (lines)")
    label_axis(ax2, x=("x / D", "-"), y=("(p - p_linear) / dp, cross-section means", "%"))
    ax2.set_title(f"pressure along the channel at t* = {rows[-1]['t_star']:.2f}")
    save(fig, out_png)
    return rows


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m porescale.analysis.poiseuille_report",
                                 description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="folder of a poiseuille run (or its run.h5)")
    ap.add_argument("out_png", nargs="?", default=None, help="figure to write (default: RUN/poiseuille_report.png)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    run = Path(args.run)
    h5 = run / "run.h5" if run.is_dir() else run
    if not h5.is_file():
        print(f"error: {args.run}: no run.h5 (a run folder made by porescale run)", file=sys.stderr)
        return 2
    out = Path(args.out_png) if args.out_png else h5.parent / "poiseuille_report.png"
    try:
        rows = profiles(str(h5), str(out))
    except KeyError as exc:
        print(f"error: {args.run}: not a poiseuille run (no {exc} in its config or snapshots)", file=sys.stderr)
        return 2
    for row in rows:
        print(json.dumps(row))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
