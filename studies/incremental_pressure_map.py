"""Growth factor of the incremental projection's pressure map at rest, by power iteration.

With v* = 0 and homogeneous boundary data one step of the incremental projection maps
p -> p' with  L p' = L p + D(-dt lambda G p) / dt  (L: Eq. 18 with the boundaries' rows,
D: the divergence of Eq. 19, G: the pressure force of Eq. 6 in the scheme's form).  A factor
above 1 is a mode that grows by itself, whatever the flow.  The config is built and run for one
step (pairs, fields, walls and ghosts in place); then the map is applied ITERS times to a random
fluid pressure, normalising each time.

    PYTHONPATH=. .venv/bin/python studies/incremental_pressure_map.py CONFIG [--iters 400] [--set K=V ...]

The plane pressures must be zero for the map to be linear (e.g. micromodel_drainage:
--set scene.params.dp=0.0 --set scene.params.p_out=0.0); the vertical-curvature offset must be
off.  Prints the last growth factors and where the dominant mode is largest.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def main(argv=None) -> int:
    from porescale.config import load_config
    from porescale.engine import Simulation

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--iters", type=int, default=400)
    ap.add_argument("--out", default="/tmp/incremental_pressure_map")
    args = ap.parse_args(argv)
    sim = Simulation(load_config(args.config, ["time.max_steps=1", "output.every=1000"] + args.overrides),
                     out_dir=args.out)
    sim.run()
    sch = sim.scheme
    p = sim.particles
    dt = sim.dt
    sim.fields["v_star"] = np.zeros((p.count, 2))
    fluid = p.real_fluid_mask
    rng = np.random.default_rng(0)
    p.pressure[:] = 0.0
    p.pressure[fluid] = rng.standard_normal(int(fluid.sum()))
    proj = sch.projection
    for b in sim.selected("boundary"):
        b.after_solve(sim)
    lam = sch.params.increment_weight
    growth = []
    for _ in range(args.iters):
        before = float(np.linalg.norm(p.pressure[fluid]))
        acc = proj.pressure_acceleration(sim, p.pressure)
        v_src = np.zeros((p.count, 2))
        v_src[fluid] = lam * dt * acc[fluid]
        g = p.is_ghost
        if g.any():
            v_src[g] = v_src[p.ghost_of[g]]
        div = proj.divergence(sim, v_src)
        proj.solve(sim, div / dt, dt, out=p.pressure, increment_weight=lam)
        after = float(np.linalg.norm(p.pressure[fluid]))
        growth.append(after / before)
        p.pressure[:] /= after
        for b in sim.selected("boundary"):
            b.after_solve(sim)
    print("growth factor a step (last 5 iterations):", " ".join(f"{g:.5f}" for g in growth[-5:]))
    amp = np.where(fluid, np.abs(p.pressure), 0.0)
    top = np.argsort(amp)[::-1][:5]
    print("dominant mode largest at (x, y) [mm], phase:",
          "; ".join(f"({p.position[i, 0] * 1e3:.3f}, {p.position[i, 1] * 1e3:.3f}) {int(p.phase[i])}" for i in top))
    return 0


if __name__ == "__main__":
    sys.exit(main())
