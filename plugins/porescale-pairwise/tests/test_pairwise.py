"""The plugin's own checks: registration through the entry point, porescale's conformance kit for
surface tension, and physics of its own (calibration, flat-interface balance, Laplace jump)."""

import math

import numpy as np
import pytest

import porescale.testing
from porescale.errors import ConfigError
from porescale.registry import get_registry
from porescale.testing import _runs
from porescale.testing.surface_tension import _config
from porescale_pairwise.plugin import Pairwise, bond_energy, continuum_energy, cosine_energy


def test_registered_through_entry_point():
    entry = get_registry().entry("surface_tension", "pairwise")
    assert entry.package == "porescale-pairwise"
    assert entry.cls is Pairwise


@porescale.testing.parametrize_with_checks([Pairwise])
def test_conformance(plugin, check):
    check(plugin)


@pytest.mark.parametrize("h_over_dx, expected", [(2.0, 0.93), (4.2, 0.97), (6.0, 0.99)])
def test_lattice_surface_energy_against_mean_field(h_over_dx, expected):
    """The lattice sum of the crossing-pair energies tends to the mean-field 2 n0^2 |I3| / 3,
    I3 = -0.1427 H^4 (MODELS-REFERENCE 9.2 quotes 0.93, 0.97, 0.99 at H / dx = 2, 4.2, 6; 0.005 is
    the rounding of those quotes)."""
    H = h_over_dx
    ratio = bond_energy(cosine_energy(H), H, 1.0) / continuum_energy(H, 1.0)
    assert abs(ratio - expected) < 0.006
    a = 1.5 * math.pi
    assert abs(continuum_energy(1.0, 1.0) * 1.5 - 0.1427) < 5e-4   # |I3| / H^4


def _state(scene, params=None, **scene_params):
    reg = _runs.registry_with(Pairwise)
    cfg = _config(scene, Pairwise, reg)
    if params is not None:
        cfg["models"]["params"] = {"pairwise": params}
    if scene_params:
        cfg["scene"]["params"] = scene_params
    sim = _runs.simulation(cfg, reg)
    sim.update_pairs()
    acc = np.zeros((sim.particles.count, 2))
    sim.selected("surface_tension")[0].add_acceleration(sim, acc)
    return sim, acc


@pytest.mark.parametrize("smoothing", [0, 4])
def test_flat_interface_force_is_a_normal_band_force(smoothing):
    """Flat interfaces at y = 0.5 and y = 0 (periodic): the force is normal (x at round-off), zero
    farther than H from the interfaces (plain; each smoothing pass widens the band by 2h), and sums to zero over the
    band of each interface (Newton's third law: the projection turns it into a band-local pressure
    with no jump)."""
    sim, acc = _state("flat_interface", {"smoothing": smoothing})
    scale = sim.setup.sigma / sim.h ** 2
    y = sim.particles.position[:, 1]
    assert np.max(np.abs(acc[:, 0])) < 1e-12 * scale
    reach = sim.support_radius * (1 + smoothing)
    far = np.minimum(np.abs(y - 0.5), np.minimum(y, 1.0 - y)) > reach
    if smoothing == 0:
        assert far.any() and np.max(np.abs(acc[far])) == 0.0
    band = (y > 0.25) & (y < 0.75)
    assert abs(acc[band, 1].sum()) < 1e-10 * np.abs(acc[band, 1]).sum()
    assert np.max(np.abs(acc[band, 1])) > 0.1 * scale                  # the band force is there


def test_plain_pair_forces_conserve_momentum():
    """smoothing: 0 is a sum of antisymmetric central pair forces: the net force on the drop is
    round-off (1e-10 of sum |m a|, the kit's bound for conserving models)."""
    sim, acc = _state("static_drop", {"smoothing": 0})
    p = sim.particles
    f = (p.density * p.volume)[:, None] * acc
    assert np.linalg.norm(f.sum(axis=0)) <= 1e-10 * np.sum(np.linalg.norm(f, axis=1))


def test_no_force_in_single_phase_bulk_even_when_disordered():
    """With like_strength 0 only unlike pairs interact: particles of one phase farther than H from
    the other feel nothing, on a jittered arrangement too (net-zero bulk by construction)."""
    reg = _runs.registry_with(Pairwise)
    sim = _runs.simulation(_config("static_drop", Pairwise, reg), reg)
    rng = np.random.default_rng(3)
    sim.particles.position[:] += rng.uniform(-0.2, 0.2, sim.particles.position.shape) * sim.dx
    sim.update_pairs()
    acc = np.zeros((sim.particles.count, 2))
    sim.selected("surface_tension")[0].params.smoothing = 0
    sim.selected("surface_tension")[0].add_acceleration(sim, acc)
    r = np.hypot(*(sim.particles.position - 0.5).T)
    far = np.abs(r - 0.25) > sim.support_radius + 0.3 * sim.dx
    assert np.all(acc[far] == 0.0) and np.any(acc[~far] != 0.0)


def test_walls_without_contact_angle_is_a_one_line_error():
    """Young's law needs theta0: a scene with walls and no angle ends with one line naming the parameter."""
    reg = _runs.registry_with(Pairwise)
    sim = _runs.simulation(_config("static_drop", Pairwise, reg), reg)
    sim.particles.phase[0] = 2
    with pytest.raises(ConfigError, match="contact_angle") as exc:
        sim.selected("surface_tension")[0].strengths(sim)
    assert "\n" not in str(exc.value)


def test_young_law_strengths():
    """cos theta0 = (s_ws - s_ns) / (s - s_wn) (MODELS-REFERENCE 9.2) for the strengths built from
    a given angle, and sigma = Delta E by construction."""
    reg = _runs.registry_with(Pairwise)
    cfg = _config("static_drop", Pairwise, reg)
    cfg["models"]["params"] = {"pairwise": {"contact_angle": 60.0, "like_strength": 0.5}}
    sim = _runs.simulation(cfg, reg)
    sim.particles.phase[0] = 2
    S = sim.selected("surface_tension")[0].strengths(sim)
    assert abs((S[0, 2] - S[1, 2]) / (S[0, 0] - S[0, 1]) - 0.5) < 1e-12
    H = sim.support_radius
    assert abs((S[0, 0] - S[0, 1]) * bond_energy(cosine_energy(H), H, sim.dx) - sim.setup.sigma) < 1e-12


def test_laplace_jump_centre_to_outside():
    """Static drop with the kit's reference set (50 across, R/dx = 12.5; dfdi with the incremental
    projection + xu2009) to t = 0.1: the jump between the drop's centre (r < R / 2) and the far
    outside (r > 0.4) against sigma / R = 4.

    The pressure is read there, not in the scene's windows (r < R - 2h, r > R + 2h): the pairwise
    band pressure (the virial dip of about -4 sigma / R at the interface) is spread by the smoothing
    to roughly R - 5 dx ... R + 8 dx, inside the scene's inner window, whose mean it pulls to 3.36
    (-16 %).  Measured here 3.998 (-0.06 %); with the earlier plain projection and no shifting 4.19
    (+4.7 %).  At the first step the jump is 4.109, the same as csf's (the scene's start-up value),
    so the lattice-energy calibration needs no factor.  Bound 5 %: a few times the step-to-step
    scatter of the jump (std 0.02-0.07, 0.5-2 %); it fails the factor 2 of sigma = Delta E vs
    2 Delta E or a wrong sign (the mean-field instead of the lattice energy, 3 %, it cannot resolve)."""
    reg = _runs.registry_with(Pairwise)
    cfg = _config("static_drop", Pairwise, reg)
    cfg["time"] = {"t_end": 0.1, "max_steps": 400}
    sim = _runs.simulation(cfg, reg)
    sim.run()
    p = sim.particles
    r = np.hypot(*(p.position[: p.count] - 0.5).T)
    jump = np.mean(p.pressure[r < 0.125]) - np.mean(p.pressure[r > 0.4])
    assert abs(jump / 4.0 - 1.0) < 0.05, f"centre-to-outside jump {jump:.4g}, sigma / R = 4"


def test_flat_interface_projected_pressure_has_no_jump():
    """Five steps of the flat interface (dfdi): the band force is absorbed as a band-local pressure;
    bulk to bulk the projected pressure does not jump.  The scene reports |p_n - p_w| dx / sigma;
    measured 2.5e-4 after five steps of the reference set (incremental projection solved to a
    relative 1e-2; 7e-6 with the earlier plain projection solved to 1e-6).  Bound 2e-3: the band
    pressure is ~ sigma / h = 0.5 sigma / dx and the solve is accurate to ~1e-2 of it, while the band force itself
    is 0.34 sigma / (rho h^2), i.e. a pressure scale of order sigma / h (a wrong, unbalanced model
    gives O(1) here)."""
    reg = _runs.registry_with(Pairwise)
    cfg = _config("flat_interface", Pairwise, reg)
    cfg["time"] = {"t_end": 1.0, "max_steps": 5}
    s = _runs.run(cfg, reg)
    assert s["reference_errors"]["pressure_jump_over_sigma_per_dx"] < 2e-3
