"""Per-step trace of the spurious currents of the static drop ("Spurious currents over 1e4
steps"): where the fastest particle sits, how disordered the particles are, what the PPE and the
shifting do.  Writes an .npz with one row per step and prints a summary every ``--every`` steps.

    NUMBA_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python studies/spurious_trace.py --steps 5000 \
        --out /tmp/trace.npz [--set models.shifting=xu2009_interface ...]

Columns: step, t, dt, Ca (mu |v|max / sigma), Ca over the interface band |r - R| < 2h and over the
bulk, the radial offset (r - R) / dx of the fastest particle, its |n_wn| h, the kinetic energy
sum V |v|^2 / 2, the drop centroid offset from the box centre / dx, the smallest pair distance / dx,
the rms relative number-density error, the largest shift / dx, the PPE iterations and residual,
the pressure jump, and the rms of the (r - R) of the interface particles (roughness, / dx).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

COLS = ("step", "t", "dt", "ca", "ca_band", "ca_bulk", "rmax_off", "nmax_h", "ke", "cx", "cy", "rmin",
        "sigma_rms", "shift_max", "ppe_it", "ppe_res", "jump", "rough", "p_rms_inner")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=str(ROOT / "configs" / "two_phase" / "static_drop.yaml"))
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--every", type=int, default=500)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out", default="/tmp/spurious_trace.npz")
    ap.add_argument("--snap", type=int, nargs="*", default=[], help="steps at which to store full states")
    ap.add_argument("--restart", default=None, help="NPZ:STEP: start from a stored state (positions, velocities, "
                                                   "pressures of that step)")
    ap.add_argument("--zero", nargs="*", default=[], choices=["velocity", "pressure"],
                    help="with --restart: set these fields to 0 instead")
    a = ap.parse_args(argv)

    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.operators import number_density
    from porescale.builtin.scenes.two_phase import periodic_mean, periodic_offset

    res = load_config(a.config, ["time.t_end=1e9", f"time.max_steps={a.steps}", "output.every=100000"] + a.set)
    sim = Simulation(res, out_dir=Path("/tmp/porescale_trace"))
    if a.restart:
        path, st = a.restart.rsplit(":", 1)
        z = np.load(path)
        p = sim.particles
        assert p.count == z[f"pos_{st}"].shape[0] and np.all(p.phase == z[f"phase_{st}"])
        p.position[:] = z[f"pos_{st}"]
        p.velocity[:] = 0.0 if "velocity" in a.zero else z[f"vel_{st}"]
        p.pressure[:] = 0.0 if "pressure" in a.zero else z[f"p_{st}"]
    sim.update_pairs()
    P = sim.scene.params
    mu = max(P.mu_w, P.mu_n)
    rows = []
    snaps = {}
    cpu0 = time.process_time()
    sigma0 = getattr(sim.scheme, "sigma0", None)
    while sim.step_count < a.steps:
        d = sim.step()
        p = sim.particles
        f = p.real_fluid_mask
        pos = p.position[f]
        vel = p.velocity[f]
        drop = p.phase[f] == int(sim.scene.drop_phase())
        cx = periodic_mean(pos[drop, 0], P.box)
        cy = periodic_mean(pos[drop, 1], P.box)
        ox = periodic_offset(pos[:, 0], cx, P.box)
        oy = periodic_offset(pos[:, 1], cy, P.box)
        r = np.hypot(ox, oy)
        R = math.sqrt(np.sum(p.volume[f][drop]) / math.pi)
        speed = np.hypot(vel[:, 0], vel[:, 1])
        k = int(np.argmax(speed))
        band = np.abs(r - R) < 2.0 * sim.h
        n = sim.fields.get("colour_normal")
        nmag = np.hypot(n[f, 0], n[f, 1]) * sim.h if n is not None else np.zeros(int(f.sum()))
        # interface roughness: drop particles with a non-drop neighbour within 1.5 dx
        iface = drop & (nmag > 0.3)
        rough = float(np.sqrt(np.mean((r[iface] - R) ** 2))) / sim.dx if iface.any() else float("nan")
        sig = np.empty(p.count)
        number_density(sim.pairs.ptr, sim.pairs.w, sig)
        srms = float(np.sqrt(np.mean(((sig[f] - sigma0) / sigma0) ** 2))) if sigma0 else float("nan")
        sh = getattr(sim.scheme.shifting, "last", {}) if sim.scheme.shifting is not None else {}
        ls = sim.scheme.projection.last.get("ppe")
        inner = drop & (r < R - 2 * sim.h)
        pin = p.pressure[f][inner]
        rows.append((sim.step_count, sim.time, sim.dt, mu * speed.max() / P.sigma,
                     mu * speed[band].max() / P.sigma if band.any() else 0.0,
                     mu * speed[~band].max() / P.sigma if (~band).any() else 0.0,
                     (r[k] - R) / sim.dx, nmag[k], 0.5 * float(np.sum(p.volume[f] * speed ** 2)),
                     periodic_offset(np.array([cx]), 0.5 * P.box, P.box)[0] / sim.dx,
                     periodic_offset(np.array([cy]), 0.5 * P.box, P.box)[0] / sim.dx,
                     float(np.min(sim.pairs.r[sim.pairs.r > 0])) / sim.dx, srms, sh.get("shift_max", 0.0),
                     float(ls.iterations) if ls else 0.0, float(ls.residual) if ls else 0.0, d["pressure_jump"],
                     rough, float(np.std(pin)) if pin.size else 0.0))
        if sim.step_count in a.snap:
            snaps[f"pos_{sim.step_count}"] = p.position[f].copy()
            snaps[f"vel_{sim.step_count}"] = vel.copy()
            snaps[f"phase_{sim.step_count}"] = p.phase[f].copy()
            snaps[f"p_{sim.step_count}"] = p.pressure[f].copy()
        if sim.step_count % a.every == 0:
            w = np.array(rows[-a.every:])
            print(f"step {sim.step_count:6d} t {sim.time:7.3f} Ca {w[-1, 3]:.2e} max {w[:, 3].max():.2e} "
                  f"band {w[:, 4].max():.2e} bulk {w[:, 5].max():.2e} (r-R)/dx@max {w[-1, 6]:+.2f} "
                  f"ke {w[-1, 8]:.2e} c ({w[-1, 9]:+.3f},{w[-1, 10]:+.3f}) rmin {w[:, 11].min():.3f} "
                  f"srms {w[-1, 12]:.2e} shift {w[:, 13].max():.1e} it {w[:, 14].mean():.1f} "
                  f"jump {w[:, 16].mean():.4f} rough {w[-1, 17]:.3f} cpu {time.process_time() - cpu0:.0f}",
                  flush=True)
    np.savez(a.out, cols=np.array(COLS), data=np.array(rows), **snaps)
    print(f"cpu_s {time.process_time() - cpu0:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
