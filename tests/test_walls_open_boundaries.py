"""Walls (Morris no-slip, implicit extrapolated wall pressure) and open pressure boundaries.

Tolerances are justified per test; the measured values are quoted.
"""

from pathlib import Path

import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation

ROOT = Path(__file__).resolve().parents[1]
HYDRO = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"
POIS = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"


def _run(cfg, overrides, tmp_path):
    sim = Simulation(load_config(cfg, overrides), out_dir=tmp_path)
    return sim, sim.run()


def test_hydrostatic_column_at_rest(tmp_path):
    """Closed box under gravity, 16 x 16 particles, 200 steps.

    With the wall-pressure rows p_b = mean_f p_f + rho (g + (v*/dt - g).n n) . r_bf (Neumann
    dp/dn = rho v*.n/dt) and walls absent from the Eq. 19 source, the discrete hydrostatic field is
    an exact solution on the lattice: we measured pressure errors ~1e-13 rho g H and speeds ~1e-13
    sqrt(gH).  The issue's bounds (0.5 % and 1e-3 sqrt(gH)) are used; the variant with
    ``divergence_wall_velocity: zero`` (Kunz's Eq. 19 with v_wall = 0 next to these Neumann rows)
    accelerates the fluid at 0.5 g after one step, so the test can fail.
    """
    ov = ["scene.params.particles_across=16", "time.max_steps=200"]
    sim, s = _run(HYDRO, ov, tmp_path / "a")
    err = s["reference_errors"]
    assert err["pressure_error"] < 5e-3
    assert err["max_speed_ratio"] < 1e-3
    _, bad = _run(HYDRO, ov[:1] + ["time.max_steps=5", "models.params.morris_wall.divergence_wall_velocity=zero"],
                  tmp_path / "b")
    assert bad["reference_errors"]["max_speed_ratio"] > 1e-2


def test_poiseuille_plan_has_no_two_phase_stages():
    sim = Simulation(load_config(POIS, ["scene.params.particles_across=10"]), out_dir=None)
    names = " ".join(f"{s.name} {s.provider}" for s in sim.plan).lower()
    for absent in ("colour", "color", "curvature", "contact", "shift", "surface"):
        assert absent not in names


def test_poiseuille_coarse_against_series(tmp_path):
    """16 particles across D, t* = 1.66 (73 steps): a coarse check of walls + Dirichlet ghosts.

    Measured at this resolution: mean velocity error 1.09 % of the centreline velocity, pressure
    within 0.074 % of dp of the linear profile pointwise (1.5 % with the mirror-image ghosts used
    before), and the volume fluxes through inlet and outlet equal within 0.01 % (1 % before).
    Bounds: 2 %, 0.5 %, 1 %.  The pressure linearity has its own test below; docs/validation.md
    has the 7500-particle numbers.
    """
    sim, s = _run(POIS, ["scene.params.particles_across=16", "time.t_end=0.004",
                         ], tmp_path)
    err = s["reference_errors"]
    assert err["velocity_error_mean"] < 0.02
    assert err["pressure_error_max"] < 0.005
    d = s["final_diagnostics"]
    assert abs(d["flux_outlet"] + d["flux_inlet"]) < 0.01 * abs(d["flux_outlet"])


def test_ghosts_mirror_positions_velocities_and_pressures(tmp_path):
    """ghost_layout = mirror (Kunz Fig. 4b): mirror images, velocities copied, p' = 2 p_w - p."""
    sim = Simulation(load_config(POIS, ["scene.params.particles_across=10",
                                        "models.params.mirrored_dirichlet={ghost_layout: mirror, ghost_depth: 1.0}"]),
                     out_dir=None)
    p = sim.particles
    p.pressure[p.real_fluid_mask] = 3.0
    ob = sim.open_boundary_handler
    ob.before_pairs(sim)
    ob.after_solve(sim)
    g = np.flatnonzero(p.is_ghost)
    src = p.ghost_of[g]
    L = 3 * 160e-6
    inlet = p.position[src, 0] < 0.5 * L
    np.testing.assert_allclose(p.position[g[inlet], 0], -p.position[src[inlet], 0])
    np.testing.assert_allclose(p.position[g[~inlet], 0], 2 * L - p.position[src[~inlet], 0])
    np.testing.assert_array_equal(p.velocity[g], p.velocity[src])
    np.testing.assert_allclose(p.pressure[g[inlet]], 2 * 9.964 - 3.0)
    np.testing.assert_allclose(p.pressure[g[~inlet]], -3.0)
    assert np.all(np.abs(p.position[src, 0] - np.where(inlet, 0.0, L)) < sim.support_radius)


def test_lattice_ghosts_continue_the_slots_with_the_dirichlet_extension(tmp_path):
    """ghost_layout = lattice (default): after the particles moved by different amounts per row,
    every row continues through the plane with spacing dx, the ghost pressure is the antisymmetric
    extension 2 p_w - p(mirror point) (exact for a linear field) and the velocity is copied."""
    sim = Simulation(load_config(POIS, ["scene.params.particles_across=10"]), out_dir=None)
    p = sim.particles
    dx, L, dp = sim.dx, 3 * 160e-6, 9.964
    f = p.real_fluid_mask
    p.position[f, 0] += 0.37 * dx * np.sin(40.0 * p.position[f, 1] / 160e-6) ** 2  # row-dependent shift
    p.velocity[f, 0] = p.position[f, 1]
    ob = sim.open_boundary_handler
    ob.before_pairs(sim)
    f = p.real_fluid_mask
    p.pressure[f] = dp * (1.0 - p.position[f, 0] / L)
    ob.after_solve(sim)
    g = np.flatnonzero(p.is_ghost)
    x, y = p.position[g, 0], p.position[g, 1]
    np.testing.assert_allclose(p.pressure[g], dp * (1.0 - x / L), atol=1e-12 * dp)
    np.testing.assert_allclose(p.velocity[g, 0], y)
    for gi in g[:50]:  # each ghost continues the lattice row of its neighbour in the slot
        row = f & (np.abs(p.position[:, 1] - p.position[gi, 1]) < 1e-3 * dx)
        step = np.abs(p.position[row, 0] - p.position[gi, 0]) / dx
        assert np.min(np.abs(step - np.round(step))) < 1e-9
    assert np.all((x < 0) | (x > L))
    assert np.all(np.minimum(np.abs(x), np.abs(x - L)) < 2.0 * sim.support_radius)


def _pressure_profile_errors_from_steady(overrides, steps=40):
    """16 across, started from the exact steady profile; the slab-mean pressure error of every step."""
    from porescale.references.poiseuille import steady_centreline  # noqa: F401  (scene reference)

    sim = Simulation(load_config(POIS, ["scene.params.particles_across=16"] + overrides), out_dir=None)
    p = sim.particles
    sc = sim.scene
    P = sc.params
    F, nu = sc._force(), P.mu / P.rho
    f = p.real_fluid_mask
    y = p.position[f, 1]
    p.velocity[f, 0] = F / (2 * nu) * y * (P.D - y)
    g = p.is_ghost
    p.velocity[g] = p.velocity[p.ghost_of[g]]
    sim.update_pairs()
    errs = []
    for _ in range(steps):
        sim.step()
        errs.append(sc._errors(sim)["pressure_profile_error"])
    return np.array(errs)


def test_poiseuille_pressure_stays_linear_from_the_steady_profile():
    """Regression test of the pressure linearity (docs/validation.md "Poiseuille flow").

    Started from the exact steady profile, 16 across, 40 steps (t* ~ 0.9, ~10 s): the steady flow
    needs a linear pressure, so any deviation is discretisation error of the boundaries.
    Measured (slab means, max over the 40 steps): 0.13 % of dp with the lattice ghosts and the
    ghosts in the wall-pressure rows; 1.67 % with Kunz's mirror images; 2.3 % before the wall
    rows saw the ghosts.  On the starting lattice the linear pressure is exact (3e-14 with a direct
    solve, 5e-8 with the configured BiCGStab tolerance).  Bound:
    0.3 % (2x the measured value, 5x below the mirror layout)."""
    errs = _pressure_profile_errors_from_steady([])
    assert errs[0] < 1e-6  # first step: exact up to the PPE tolerance (measured 5e-8)
    assert errs.max() < 3e-3


def test_lattice_ghosts_stay_beyond_the_plane_of_a_thinned_column():
    """At an outflow plane a slot whose first particle lies deeper than one spacing (its last
    particles left, or moved into a neighbouring slot) gets no ghosts inside the fluid domain (they
    would fill the hole in the number density), and the pressure extrapolation of a ghost is
    bounded by one spacing of its slot's pair even where two particles of the slot lie at nearly
    the same depth (theta in [-1, 1])."""
    from porescale.builtin.boundaries.mirrored_dirichlet import _lattice_ghosts

    dx, radius = 1.0, 8.4
    n = np.array([0.0, 1.0])  # plane y = 0, fluid below
    regular = 0.3 + np.arange(11.0)  # slot 0: an ordered column
    thinned = 2.44 + np.arange(8.0)  # slot 1: the first two rows gone
    paired = np.r_[0.95, 0.97, 1.95 + np.arange(8.0)]  # slot 2: two particles at nearly one depth
    deps = [regular, thinned, paired]
    pos = np.vstack([np.c_[np.full(d.size, k + 0.5), -d] for k, d in enumerate(deps)])
    dep = np.concatenate(deps)
    idx = np.arange(dep.size)
    starts = np.r_[0, np.cumsum([d.size for d in deps])]
    gpos, src, a, b, th = _lattice_ghosts(pos, idx, dep, starts, n, dx, radius)
    e = gpos[:, 1]  # depth beyond the plane
    assert np.all(e > 0.0) and np.all(e < radius)
    assert np.all((th >= -1.0) & (th <= 1.0))
    slot = np.floor(gpos[:, 0]).astype(int)
    # the ordered column: ghosts at 0.7, 1.7, ... continue it, each mirror point at its depth
    np.testing.assert_allclose(np.sort(e[slot == 0]), 0.7 + np.arange(8.0))
    mirror = (1.0 - th) * dep[a] + th * dep[b]
    np.testing.assert_allclose(mirror[slot == 0], e[slot == 0])
    # the thinned column: the lattice points at depths 1.44 and 0.44 inside stay empty
    np.testing.assert_allclose(np.sort(e[slot == 1]), 0.56 + np.arange(8.0))
    assert np.all(np.isin(a[slot == 1], idx[starts[1]:starts[2]]))
