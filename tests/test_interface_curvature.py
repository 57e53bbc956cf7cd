"""The curvature at the interface (``csf.at_interface``).

A CSF particle at signed distance s from the interface (positive on the n side) carries the
curvature of the level set through it; for a drop of radius R that is 1/(R - s) on the drop
side, not 1/R.  With the density-scaled delta of a large density ratio the force sits on the heavy
side of the band only, so the jump comes out high by about <s>/R (water in air at R/dx = 12.5:
<s> = 0.42 h, h/R = 0.17, +7 %).  ``at_interface`` moves each particle's curvature to the
interface, kappa / (1 + s kappa), with s read from the particle's smoothed colour through the
kernel's straight-interface profile c~(s) (:func:`flat_colour_profile`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["cubic_spline", "quintic_spline", "wendland_c2", "wendland_c4"])
def test_flat_profile_is_the_cumulative_of_the_kernel(name):
    """c~(s) of a straight interface is the kernel's mass on the n side: 1/2 at s = 0, c~(s) +
    c~(-s) = 1 (W is even), strictly increasing from 0 at -r_s to 1 at r_s.  Tolerance 1e-6: the
    quadrature of an 801-point trapezoid rule of a smooth marginal is far more accurate than that;
    the bound only has to be tight against a wrong side or a missing factor (errors of order 1)."""
    from porescale.interface_fields import flat_colour_profile
    from porescale.registry import get_registry

    kernel = get_registry().create("kernel", name)
    h = 1.3e-4
    s, c = flat_colour_profile(kernel, h)
    rs = kernel.support_radius(h)
    assert s[0] == pytest.approx(-rs) and c[0] == 0.0 and c[-1] == 1.0
    assert np.all(np.diff(c) > 0.0) and np.all(np.diff(s) > 0.0)
    assert np.interp(0.0, s, c) == pytest.approx(0.5, abs=1e-6)
    probe = np.linspace(-0.9 * rs, 0.9 * rs, 37)
    np.testing.assert_allclose(np.interp(probe, s, c) + np.interp(-probe, s, c), 1.0, atol=1e-6)


def _flat_sim():
    """The flat-interface box (40 across): the middle interface at y = 1/2, midway between two rows."""
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.particles import Phase

    res = load_config(ROOT / "configs" / "two_phase" / "flat_interface.yaml", ["output.every=100000"])
    sim = Simulation(res, out_dir=Path("/tmp/porescale_test_flat_offset"))
    p = sim.particles
    y0 = 0.5
    fluid = p.phase != Phase.SOLID
    assert np.all(p.phase[fluid & (np.abs(p.position[:, 1] - y0) < 0.3)] ==
                  np.where(p.position[fluid & (np.abs(p.position[:, 1] - y0) < 0.3), 1] > y0,
                           Phase.NONWETTING, Phase.WETTING))
    return sim, y0


def test_distance_from_the_smoothed_colour_on_a_lattice():
    """On the lattice with a straight interface at y0 = 1/2 (midway between two rows, where the
    colours put it), the distance read from the particles' smoothed colour is the true y - y0
    within 0.1 h for the particles within h of the interface (those that carry most of the
    force).  0.1 h: the continuous profile replaces the particle sum, whose quadrature error on a
    lattice of h/dx = 2.1 is a few per cent of the profile's slope; the first-order bias the
    correction removes is <s> ~ 0.4 h, so an error of 0.1 h still leaves three quarters removed."""
    from porescale.interface_fields import colour, flat_colour_profile, smoothed_colour

    sim, y0 = _flat_sim()
    p, pairs = sim.particles, sim.pairs
    rows = np.abs(p.position[:, 1] - y0) < sim.h
    ct = np.empty(p.count)
    smoothed_colour(pairs.ptr, pairs.idx, pairs.w, p.volume, colour(p), p.fluid_mask, rows, ct)
    s, c = flat_colour_profile(sim.kernel, sim.h)
    est = np.interp(ct[rows], c, s)
    true = p.position[rows, 1] - y0
    assert np.max(np.abs(est - true)) < 0.1 * sim.h


def _drop_force_jump(at_interface: bool) -> float:
    """The jump that the CSF force of the water drop in air carries on its lattice: the inward
    radial force sum_i m_i a_i.(-r^_i) over the circumference 2 pi R, relative to sigma / R."""
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.particles import Phase

    res = load_config(ROOT / "configs" / "two_phase" / "static_drop_water_air.yaml",
                      ["output.every=100000", f"models.params.csf.at_interface={str(at_interface).lower()}"])
    sim = Simulation(res, out_dir=Path("/tmp/porescale_test_drop_force"))
    p = sim.particles
    csf = sim.selected("surface_tension")[0]
    acc = np.zeros((p.count, 2))
    csf.add_acceleration(sim, acc)
    drop = p.phase == Phase.NONWETTING
    centre = np.full(2, 2.0e-3)  # the drop is centred in the 4 mm box
    d = p.position - centre
    r = np.hypot(d[:, 0], d[:, 1])
    R = math.sqrt(np.sum(p.volume[drop]) / math.pi)
    inward = -np.sum(p.volume * p.density * np.sum(acc * d, axis=1) / np.maximum(r, 1e-30))
    return inward / (2.0 * math.pi * R) / (0.072 / R) - 1.0


def test_at_interface_lowers_the_water_drop_force_by_its_first_order_bias():
    """Moving the curvature to the interface lowers the force-carried jump of the water drop by
    <s> kappa = 0.42 h / R ~ 7 % (the heavy side's mean distance from the interface, measured
    from the particles' true radii): between 4 % and 10 %.  The bounds leave 40 % of the expected
    change either way; a correction of the wrong sign, or none, fails.  (What the pressure jump of
    a run at rest then is: docs/stability.md, "Water in air".)"""
    before = _drop_force_jump(False)
    after = _drop_force_jump(True)
    assert 0.04 < before - after < 0.10
