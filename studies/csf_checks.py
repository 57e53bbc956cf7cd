"""Two static checks of the CSF surface force on the lattice drop of ``configs/two_phase/static_drop.yaml``
(R = 0.25 = 12.5 dx, h = 2.1 dx, sigma = 1), quoted in docs/models.md:

1. ``curvature``: for each curvature form of ``csf`` (reproducing, morris, kunz), the
   delta-weighted mean kappa R over the valid normals and the integrated radial force
   sum_i F_i . e_r V_i / (2 pi sigma) (exact: -1, inward) on the initial lattice.
2. ``one_step``: the largest speed after one step from rest (standard projection, no shifting),
   with the CSF curvature and with kappa replaced by the exact 1 / R (a force that is an exact
   discrete gradient of sigma c / R), for the standard and the incremental projection.

    PYTHONPATH=. .venv/bin/python studies/csf_checks.py [curvature] [one_step]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from porescale.config import load_config  # noqa: E402
from porescale.engine import Simulation  # noqa: E402

CONFIG = ROOT / "configs" / "two_phase" / "static_drop.yaml"


def _sim(overrides):
    return Simulation(load_config(CONFIG, overrides), out_dir=Path("/tmp/porescale_csf_checks"))


def curvature() -> None:
    for form in ("reproducing", "morris", "kunz"):
        sim = _sim([f"models.params.csf.curvature={form}"])
        sim.update_pairs()
        p = sim.particles
        n, valid, _, kappa = sim.models["surface_tension"].interface_state(sim)
        R = sim.scene.radius()
        rel = p.position - 0.5 * sim.scene.params.box
        er = rel / np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 1e-300)[:, None]
        delta = np.hypot(n[:, 0], n[:, 1])
        k_mean = np.sum(kappa[valid] * delta[valid]) / np.sum(delta[valid])
        fr = np.sum((kappa[:, None] * n * er).sum(axis=1)[valid] * p.volume[valid])
        print(f"curvature {form:12s}: valid normals {int(valid.sum())}, delta-weighted kappa R = {k_mean * R:.4f}, "
              f"sum F.e_r V / (2 pi sigma) = {fr / (2 * math.pi):.4f}")


def one_step() -> None:
    for projection in ("standard", "incremental"):
        for kappa_mode in ("csf", "exact 1/R"):
            sim = _sim(["models.shifting=null", f"models.params.dfdi.projection={projection}"])
            st = sim.models["surface_tension"]
            if kappa_mode != "csf":
                orig = st.interface_state

                def exact(s, orig=orig):
                    n, valid, unit, kappa = orig(s)
                    return n, valid, unit, np.where(valid, 1.0 / s.scene.radius(), 0.0)

                st.interface_state = exact
            sim.update_pairs()
            sim.dt = sim.choose_dt()
            sim.scheme.advance(sim, sim.dt)
            f = sim.particles.real_fluid_mask
            vmax = float(np.max(np.linalg.norm(sim.particles.velocity[f], axis=1)))
            mu = sim.scene.params.mu_w
            print(f"one step, {projection:11s} projection, kappa {kappa_mode:9s}: max |v| = {vmax:.4g} m/s, "
                  f"Ca = {mu * vmax / sim.scene.params.sigma:.3g}")


if __name__ == "__main__":
    which = sys.argv[1:] or ["curvature", "one_step"]
    for name in which:
        {"curvature": curvature, "one_step": one_step}[name]()
