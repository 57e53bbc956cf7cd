"""How far the particles of a drop's band sit from its interface, three ways (quoted in
docs/stability.md, "Water in air"): the true distance R - r from the drop's circle (R from its
area), the distance read from the smoothed colour through the kernel's straight-interface profile
(``csf.at_interface``), and the linear estimate (c~ - 1/2) / |n_wn|.  Each is the mean over the
valid particles on the drop side, weighted by |n_wn| (the weight the CSF force carries), in units
of h, on the last snapshot of a static-drop run.

    PYTHONPATH=. .venv/bin/python studies/interface_offset.py RUN_FOLDER
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.config import validate_config  # noqa: E402
from porescale.engine import Simulation  # noqa: E402
from porescale.interface_fields import colour, flat_colour_profile, smoothed_colour  # noqa: E402
from porescale.io import open_run  # noqa: E402
from porescale.particles import Phase  # noqa: E402
from porescale.registry import get_registry  # noqa: E402


def main(folder: str) -> None:
    run = open_run(Path(folder) / "run.h5")
    sim = Simulation(validate_config(run.config, get_registry()), out_dir=Path("/tmp/porescale_interface_offset"))
    snap = run.snapshots[-1]
    order = np.argsort(snap.ident)
    p = sim.particles
    if len(order) != p.count:
        sys.exit(f"{folder}: the last snapshot has {len(order)} particles, the config builds {p.count}")
    p.position[:] = snap.position[order]
    p.phase[:] = snap.fields["phase"][order]
    sim.wrap_periodic()
    sim.update_pairs()
    csf = sim.selected("surface_tension")[0]
    normal, valid, _, _ = csf.interface_state(sim)
    mag = np.hypot(normal[:, 0], normal[:, 1])
    drop = p.phase == Phase.NONWETTING
    box = float(sim.scene.params.box)
    centre = [math.atan2(np.mean(np.sin(2 * np.pi * p.position[drop, k] / box)),
                         np.mean(np.cos(2 * np.pi * p.position[drop, k] / box))) * box / (2 * np.pi) % box
              for k in range(2)]
    d = p.position - centre
    d -= box * np.round(d / box)
    R = math.sqrt(float(np.sum(p.volume[drop])) / math.pi)
    ct = np.empty(p.count)
    smoothed_colour(sim.pairs.ptr, sim.pairs.idx, sim.pairs.w, p.volume, colour(p), p.fluid_mask, valid, ct)
    s_grid, c_grid = flat_colour_profile(sim.kernel, sim.h)
    estimates = {"true R - r": R - np.hypot(d[:, 0], d[:, 1]),
                 "profile": np.interp(ct, c_grid, s_grid),
                 "linear (c~ - 1/2) / |n|": np.clip((ct - 0.5) / np.where(mag > 0, mag, 1.0), -2 * sim.h, 2 * sim.h)}
    band = valid & drop
    w = mag[band]
    print(f"{folder}: step {snap.step}, R/dx = {R / sim.dx:.2f}, {int(band.sum())} valid particles on the drop side")
    for name, s in estimates.items():
        print(f"  {name}: |n|-weighted mean s = {np.sum(w * s[band]) / np.sum(w) / sim.h:+.3f} h")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: studies/interface_offset.py RUN_FOLDER")
    main(sys.argv[1])
