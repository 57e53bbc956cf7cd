"""The plugin's own checks: registration through the entry point, porescale's conformance kit for
surface tension, and physics of its own against analytic references."""

import numpy as np
import pytest

import porescale.testing
from porescale.registry import get_registry
from porescale.testing import _runs
from porescale.testing.surface_tension import _config
from porescale_hu_adams.plugin import HuAdams


def test_registered_through_entry_point():
    entry = get_registry().entry("surface_tension", "hu_adams")
    assert entry.package == "porescale-hu-adams"
    assert entry.cls is HuAdams


@porescale.testing.parametrize_with_checks([HuAdams])
def test_conformance(plugin, check):
    check(plugin)


def _drop_forces(params=None, **scene):
    reg = _runs.registry_with(HuAdams)
    cfg = _config("static_drop", HuAdams, reg)
    if scene:
        cfg["scene"]["params"] = scene
    if params:
        cfg["models"]["params"] = {"hu_adams": params}
    sim = _runs.simulation(cfg, reg)
    sim.update_pairs()
    acc = np.zeros((sim.particles.count, 2))
    sim.selected("surface_tension")[0].add_acceleration(sim, acc)
    return sim, acc


@pytest.mark.parametrize("gradient", ["hu_adams", "colour_normal"])
def test_full_stress_drop_force_integrates_to_two_pi_sigma(gradient):
    """With Pi = sigma |grad C| (I - n n), div Pi integrated over a circular drop's interface band gives
    the inward radial force 2 pi sigma (per unit depth; the radial component of div Pi integrates to
    -sigma / R across the interface, times the perimeter 2 pi R).  On the 50-across lattice drop
    (R/dx = 12.5) the measured ratio is 0.989 (hu_adams) / 0.99 (colour_normal); 3 % fails a
    missing factor, a wrong sign or a stress built from the wrong phase's gradient."""
    sim, acc = _drop_forces({"gradient": gradient, "isotropic": "full"})
    p = sim.particles
    d = p.position - 0.5
    r = np.hypot(d[:, 0], d[:, 1])
    f = (p.density * p.volume)[:, None] * acc
    fr = np.sum(np.sum(f * d, axis=1) / np.maximum(r, 1e-12))
    ratio = -fr / (2.0 * np.pi * sim.setup.sigma)
    assert abs(ratio - 1.0) < 0.03, f"integrated inward force {ratio:.4f} of 2 pi sigma"


def test_full_stress_exerts_no_force_on_a_flat_interface():
    """Pi = sigma |grad C| (I - n n) on the lattice-aligned flat interface: Pi_yy = Pi_xy = 0 and
    Pi_xx depends on y only, so the pair sum vanishes to round-off (measured 3e-15 of
    sigma / (rho h^2); the kit's default bound is 1e-6)."""
    reg = _runs.registry_with(HuAdams)
    cfg = _config("flat_interface", HuAdams, reg)
    cfg["models"]["params"] = {"hu_adams": {"isotropic": "full"}}
    sim = _runs.simulation(cfg, reg)
    sim.update_pairs()
    acc = np.zeros((sim.particles.count, 2))
    sim.selected("surface_tension")[0].add_acceleration(sim, acc)
    assert np.max(np.abs(acc)) < 1e-12 * sim.setup.sigma / sim.h ** 2


def test_traceless_stress_is_a_pure_gradient_on_a_flat_interface():
    """The paper's traceless stress sigma |grad C| (I/2 - n n) differs from the default by
    sigma |grad C| I / 2, whose divergence on a flat interface is the normal gradient
    d/dy (sigma |grad C| / 2): the force is normal (x-part at round-off) and sums to zero over
    the periodic column (its integral across each interface vanishes), so the projection absorbs
    it into the pressure with no jump."""
    reg = _runs.registry_with(HuAdams)
    cfg = _config("flat_interface", HuAdams, reg)
    cfg["models"]["params"] = {"hu_adams": {"isotropic": "traceless"}}
    sim = _runs.simulation(cfg, reg)
    sim.update_pairs()
    acc = np.zeros((sim.particles.count, 2))
    sim.selected("surface_tension")[0].add_acceleration(sim, acc)
    scale = sim.setup.sigma / sim.h ** 2
    assert np.max(np.abs(acc[:, 1])) > 1e-2 * scale          # there is a normal force ...
    assert np.max(np.abs(acc[:, 0])) < 1e-12 * scale         # ... and no tangential one
    upper = sim.particles.position[:, 1] > 0.25
    lower = sim.particles.position[:, 1] < 0.75
    band = upper & lower                                     # the interface at y = 0.5 only
    assert abs(acc[band, 1].sum()) < 1e-10 * np.abs(acc[band, 1]).sum()


def test_laplace_jump_settled_static_drop():
    """The static drop with the reference set of configs/two_phase/static_drop.yaml (50 across,
    R/dx = 12.5; dfdi with the incremental projection + xu2009) to t = 0.1: the mean jump over
    t >= 0.05 (the kit checks the last value) against sigma / R = 4.  Measured 4.06 (1.49 %; csf
    1.68 % on the same run; 3.983 with the earlier plain projection).  Bound 2.5 %: it fails a
    missing factor or a wrong sign; the issue's 2 % is for R/dx >= 20, this drop has 12.5."""
    reg = _runs.registry_with(HuAdams)
    cfg = _config("static_drop", HuAdams, reg)
    cfg["models"]["shifting"] = "xu2009"
    cfg["time"] = {"t_end": 0.1, "max_steps": 400}
    s = _runs.run(cfg, reg)
    err = s["reference_errors"]["laplace_error_mean_late"]
    assert err < 0.025, f"late-mean Laplace error {err:.3g}"
