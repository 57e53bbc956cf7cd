"""The vertical force balance of a capillary rise at its checkpoint (quoted in docs/stability.md).

At rest the column's weight above the hydrostatic level is held by the surface forces alone:
(rho_w - rho_n) g h_w d = F_y(csf) + F_y(clf), and the reduced model's h_eq takes that pull as
2 sigma cos(theta0).  This prints, for the state of the run folder's checkpoint, h_w / h_eq and
each surface model's total vertical force sum_i m_i a_y,i relative to 2 sigma cos(theta0), so the
excess of a level can be traced to the model that supplies it.

    PYTHONPATH=. .venv/bin/python studies/rise_force_balance.py RUN_FOLDER
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.engine import Simulation  # noqa: E402
from porescale.particles import Phase  # noqa: E402


def main(folder: str) -> None:
    sim = Simulation.resume(folder)
    p = sim.particles
    P = sim.scene.params
    mass = p.volume * p.density
    pull = 2.0 * P.sigma * math.cos(math.radians(P.theta0))
    w = p.real_fluid_mask & (p.phase == Phase.WETTING)
    h_w = float(np.sum(p.volume[w]) / P.gap)
    print(f"step {sim.step_count}, t = {sim.time:.4g} s, {P.particles_across} across: "
          f"h_w / h_eq = {h_w / sim.scene.h_eq():.4f}")
    total = 0.0
    for kind in ("surface_tension", "contact_line"):
        for model in sim.selected(kind):
            acc = np.zeros((p.count, 2))
            model.add_acceleration(sim, acc)
            fy, fx = float(np.sum(mass * acc[:, 1])), float(np.sum(mass * acc[:, 0]))
            total += fy
            print(f"  {model.name}: F_y / (2 sigma cos theta0) = {fy / pull:.4f}, F_x / (2 sigma cos theta0) = {fx / pull:+.4f}")
    print(f"  sum: {total / pull:.4f}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: studies/rise_force_balance.py RUN_FOLDER")
    main(sys.argv[1])
