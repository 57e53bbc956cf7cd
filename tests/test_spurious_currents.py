"""CSF validity ramp (``csf.normal_ramp``), the option measured for the static drop's spurious
currents over 1e4 steps (docs/validation/20-two-phase.md, "Spurious currents over 1e4 steps").

The ramp replaces Morris' indicator N_j (|n_j| > eps / h) by psi_j = clip((|n_j| h - eps) / ramp, 0, 1)
in the curvature sums (and, with ``ramp_force``, scales the force by psi_i).  In the limit ramp -> 0 it
must be the hard switch exactly (every valid particle has |n| h - eps > 0, so psi = 1 once the ramp is
narrower than the smallest such margin); with ``ramp_force`` a particle at the band's edge carries a
force that vanishes continuously with |n| h - eps; without it (the default, what the drop configs use)
the integral of the force, which sets the Laplace jump, is that of the hard switch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "two_phase" / "static_drop.yaml"


def _acc(ramp: float, jitter: float = 0.1, ramp_force: bool = True):
    from porescale.config import load_config
    from porescale.engine import Simulation

    res = load_config(CONFIG, ["output.every=100000", f"models.params.csf.normal_ramp={ramp}",
                               f"models.params.csf.ramp_force={str(ramp_force).lower()}"])
    sim = Simulation(res, out_dir=Path("/tmp/porescale_test_ramp"))
    p = sim.particles
    rng = np.random.default_rng(7)
    if jitter:
        p.position[:] += jitter * sim.dx * rng.uniform(-1.0, 1.0, p.position.shape)  # a disordered band
    sim.wrap_periodic()
    sim.update_pairs()
    csf = sim.selected("surface_tension")[0]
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


def test_ramp_in_the_sums_keeps_the_integrated_force():
    """On the start lattice (R / dx = 12.5) the integrated radial force sum F.(-e_r) V / (2 pi sigma)
    is 0.9984 with the hard switch; the ramp in the curvature sums only (default) must keep it within
    0.5 % (a quarter of the issue's 2 % Laplace target; measured 0.9985), while scaling the force by
    psi (``ramp_force``) removes the fringe's share (measured 0.9768: the Laplace case at 60 across
    then reads -1.8 %, docs/validation/20-two-phase.md)."""

    def integrated(ramp, ramp_force):
        return _acc(ramp, jitter=0.0, ramp_force=ramp_force)[0]

    def radial(acc):
        pos = _positions()
        o = pos - 0.5
        r = np.hypot(o[:, 0], o[:, 1])
        er = o / np.maximum(r, 1e-12)[:, None]
        return float(-np.sum(acc * er, axis=1).sum() * 0.02 ** 2 / (2.0 * np.pi))

    hard = radial(integrated(0.0, False))
    sums = radial(integrated(0.1, False))
    scaled = radial(integrated(0.1, True))
    assert abs(hard - 1.0) < 0.005
    assert abs(sums - hard) < 0.005 * hard
    assert scaled < hard - 0.01  # the ramped force is a different model: the check can tell them apart


def _positions():
    from porescale.config import load_config
    from porescale.engine import Simulation

    sim = Simulation(load_config(CONFIG, ["output.every=100000"]), out_dir=Path("/tmp/porescale_test_ramp"))
    return sim.particles.position.copy()


def _jittered_run(overrides=(), steps=600, jitter=0.15):
    """The static-drop config from a lattice jittered by up to ``jitter`` dx (seeded), ``steps``
    capillary-limited steps; returns (Ca per step, smallest pair distance / dx at the end)."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    res = load_config(CONFIG, ["time.t_end=1e9", f"time.max_steps={steps}", "output.every=100000", *overrides])
    sim = Simulation(res, out_dir=Path("/tmp/porescale_test_jitter"))
    p = sim.particles
    rng = np.random.default_rng(12345)
    p.position[:] += jitter * sim.dx * rng.uniform(-1.0, 1.0, p.position.shape)
    sim.wrap_periodic()
    sim.update_pairs()
    ca = []
    while sim.step_count < steps:
        ca.append(sim.step()["capillary_number"])
    return np.asarray(ca), float(np.min(sim.pairs.r[sim.pairs.r > 0])) / sim.dx


def test_drop_config_restores_a_disordered_arrangement():
    """The cause of the late growth over 1e4 steps was the disorder of the band (the shift C |v|max dt
    is as weak as the spurious speed) plus particles switching into the curvature band.  From a lattice
    jittered by 0.15 dx (smallest pair distance 0.71 dx) the drop config (xu2009 C = 0.3, csf
    normal_ramp = 0.1) restores the arrangement to 0.90 dx in 600 steps and its Ca over steps 400-600
    is 5.7e-4; the old set (C = 0.04, no ramp) reaches only 0.79 dx and 8.6e-4 (measured on this
    machine, one thread).  Bounds halfway: 0.85 dx and 7e-4 (the issue's 1e-3 would not tell the two
    apart this early)."""
    ca, rmin = _jittered_run()
    assert rmin > 0.85
    assert ca[400:].max() < 7e-4
