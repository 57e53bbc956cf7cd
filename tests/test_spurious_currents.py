"""CSF validity ramp (``csf.normal_ramp``), the option measured for the static drop's spurious
currents over 1e4 steps (docs/validation/20-two-phase.md, "Spurious currents over 1e4 steps").

The ramp replaces Morris' indicator N_j (|n_j| > eps / h) by psi_j = clip((|n_j| h - eps) / ramp, 0, 1)
in the curvature sums and scales the force by psi_i.  In the limit ramp -> 0 it must be the hard
switch exactly (every valid particle has |n| h - eps > 0, so psi = 1 once the ramp is narrower than the
smallest such margin); with a finite ramp a particle at the band's edge carries a force that vanishes
continuously with |n| h - eps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "two_phase" / "static_drop.yaml"


def _acc(ramp: float, jitter: float = 0.1):
    from porescale.config import load_config
    from porescale.engine import Simulation

    res = load_config(CONFIG, ["output.every=100000", f"models.params.csf.normal_ramp={ramp}"])
    sim = Simulation(res, out_dir=Path("/tmp/porescale_test_ramp"))
    p = sim.particles
    rng = np.random.default_rng(7)
    p.position[:] += jitter * sim.dx * rng.uniform(-1.0, 1.0, p.position.shape)  # a disordered band
    sim._wrap_periodic()
    sim.update_pairs()
    csf = sim.models["surface_tension"]
    acc = np.zeros((p.count, 2))
    csf.add_acceleration(sim, acc)
    n = sim.fields["colour_normal"]
    return acc, np.hypot(n[:, 0], n[:, 1]) * sim.h, csf


def test_ramp_limit_is_the_hard_switch():
    """ramp = 1e-12 (far below the smallest margin |n| h - eps of a valid particle on this
    arrangement) reproduces the hard switch to round-off."""
    hard, mag, csf = _acc(0.0)
    eps = csf.params.normal_threshold
    margin = mag[mag > eps] - eps
    assert margin.min() > 1e-9  # the limit below is then exact: psi = 1 on every valid particle
    soft, _, _ = _acc(1e-12)
    assert np.max(np.abs(soft - hard)) <= 1e-12 * np.max(np.abs(hard))


def test_ramp_force_vanishes_at_the_band_edge():
    """With ramp = 0.1 the force of a particle within the ramp is at most psi_i times the largest
    force it could have, so it goes to 0 continuously as |n| h -> eps; the hard switch has no such
    bound (its edge particles carry the full sigma kappa n)."""
    soft, mag, csf = _acc(0.1)
    eps = csf.params.normal_threshold
    edge = (mag > eps) & (mag < eps + 0.01)  # psi < 0.1
    assert edge.any()
    a_soft = np.hypot(soft[:, 0], soft[:, 1])
    hard, _, _ = _acc(0.0)
    a_hard = np.hypot(hard[:, 0], hard[:, 1])
    psi = np.clip((mag - eps) / 0.1, 0.0, 1.0)
    # kappa of an edge particle changes with the ramp only through its neighbours' weights: allow a
    # factor 3 on its hard-switch kappa (measured on this arrangement: 1.15 at most, 14 edge particles)
    assert np.all(a_soft[edge] <= 3.0 * psi[edge] * a_hard[edge] + 1e-300)
    assert np.all(a_soft[mag <= eps] == 0.0)
