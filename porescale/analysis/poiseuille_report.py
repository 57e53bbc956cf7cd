"""Poiseuille validation figure: velocity profiles against the transient series (Kunz Fig. 5a)
and the pressure along the channel against the linear profile (Fig. 5b).

    python -m porescale.analysis.poiseuille_report RUN.h5 OUT.png
"""

from __future__ import annotations

import sys

import numpy as np


def profiles(run_path: str, out_png: str) -> list[dict]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from porescale.references.poiseuille import poiseuille_velocity, steady_centreline
    from porescale.io import open_run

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
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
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
    ax1.set_xlabel("u / u_max (steady centreline)")
    ax1.set_ylabel("y / D")
    ax1.set_title("velocity: SPH (dots, 0.25 L < x < 0.75 L) vs series (lines)")
    ax2.set_xlabel("x / D")
    ax2.set_ylabel("(p - p_linear) / dp  [%]  (cross-section means)")
    ax2.set_title(f"pressure along the channel at t* = {rows[-1]['t_star']:.2f}")
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    return rows


if __name__ == "__main__":
    for row in profiles(sys.argv[1], sys.argv[2]):
        print(row)
