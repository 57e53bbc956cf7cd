"""Does the fluid move with its velocity?  Displacement rate against velocity between two snapshots
of a run, per x-band (docs/validation/30-drainage.md, section 4).

    python -m porescale.analysis.motion_consistency RUN.h5 [--bands 0,0.8e-3,1.2e-3,inf] [--speeds]

For the real fluid particles present in both of the last two snapshots (matched by ``ident``) it
prints, per x-band of their first positions, the mean displacement rate (x_b - x_a)/(t_b - t_a)
and the mean x-velocity at both snapshots.  In a projection that keeps the velocity divergence
free the rate lies between the two velocities; where the density-invariance correction does the
transport it does not.  ``--speeds`` prints, for every snapshot, the largest fluid speed and where
it is (how a blow-up starts).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from porescale.particles import Phase


def _real_fluid(s) -> np.ndarray:
    ph = np.asarray(s.phase)
    ghost = np.asarray(s.fields["ghost_of"]) >= 0 if "ghost_of" in s.fields else np.zeros(ph.size, dtype=bool)
    return (ph != Phase.SOLID) & ~ghost


def band_rates(a, b, bands) -> list[dict]:
    """Per x-band [lo, hi) of the positions at snapshot ``a``: mean dx/dt between ``a`` and ``b`` and
    the mean x-velocity at each, over the real fluid particles present in both."""
    ia, ib = np.asarray(a.ident), np.asarray(b.ident)
    _, ja, jb = np.intersect1d(ia, ib, return_indices=True)
    keep = _real_fluid(a)[ja]
    ja, jb = ja[keep], jb[keep]
    xa = np.asarray(a.position)[ja, 0]
    rate = (np.asarray(b.position)[jb, 0] - xa) / (b.time - a.time)
    va, vb = np.asarray(a.velocity)[ja, 0], np.asarray(b.velocity)[jb, 0]
    out = []
    for lo, hi in zip(bands[:-1], bands[1:]):
        m = (xa >= lo) & (xa < hi)
        if m.any():
            out.append({"x_lo": lo, "x_hi": hi, "n": int(m.sum()), "rate": float(rate[m].mean()),
                        "v_a": float(va[m].mean()), "v_b": float(vb[m].mean())})
    return out


def main(argv=None) -> int:
    from porescale.io import open_run

    ap = argparse.ArgumentParser(prog="python -m porescale.analysis.motion_consistency", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="run.h5 of a run (or its folder) with at least two snapshots")
    ap.add_argument("--bands", default="0,0.8e-3,1.2e-3,inf",
                    help="comma-separated x edges of the bands [m] (default 0,0.8e-3,1.2e-3,inf)")
    ap.add_argument("--speeds", action="store_true", help="also the largest fluid speed of every snapshot")
    args = ap.parse_args(argv)
    h5 = Path(args.run) / "run.h5" if Path(args.run).is_dir() else Path(args.run)
    if not h5.is_file():
        ap.exit(2, f"error: {args.run}: no run.h5 (a run folder made by porescale run)\n")
    try:
        bands = [float(x) for x in args.bands.split(",")]
    except ValueError:
        ap.exit(2, f"error: --bands {args.bands}: not a comma-separated list of numbers\n")
    run = open_run(h5)
    snaps = run.snapshots
    if len(snaps) < 2:
        raise SystemExit(f"error: {args.run} has {len(snaps)} snapshot(s); need two")
    a, b = snaps[len(snaps) - 2], snaps[len(snaps) - 1]
    print(f"steps {a.step}-{b.step} (t = {a.time:.6g} .. {b.time:.6g} s)")
    for r in band_rates(a, b, bands):
        print(f"x in [{r['x_lo']:.4g}, {r['x_hi']:.4g}) m: n = {r['n']}, dx/dt = {r['rate']:.4f} m/s, "
              f"v_x = {r['v_a']:.4f} .. {r['v_b']:.4f} m/s")
    if args.speeds:
        for s in snaps:
            f = _real_fluid(s)
            v = np.asarray(s.velocity)[f]
            sp = np.hypot(v[:, 0], v[:, 1])
            k = int(np.argmax(sp))
            x, y = np.asarray(s.position)[f][k]
            print(f"step {s.step}: largest speed {sp[k]:.4g} m/s at ({x * 1e3:.3f}, {y * 1e3:.3f}) mm, "
                  f"phase {int(np.asarray(s.phase)[f][k])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
