"""The drainage diagnostics ``interfacial_areas`` (Kunz Eq. 31-36 and the interface capillary
pressure, porescale/builtin/diagnostics_interfaces.py).  Every scene is built on the start lattice
(no time stepping) except the capillary-pressure checks, which run a few steps of the static drop;
the tolerances are justified per test and the measured values are quoted."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import pytest

from porescale import fields as field_defs
from porescale.builtin.diagnostics.interfacial_areas import (InterfacialAreas, interface_capillary_pressure,
                                                      vertical_interface_length)
from porescale.config import load_config
from porescale.engine import Simulation
from porescale.particles import Phase

ROOT = Path(__file__).resolve().parents[1]
DROP = ROOT / "configs" / "two_phase" / "static_drop.yaml"
FLAT = ROOT / "configs" / "two_phase" / "flat_interface.yaml"
DUCT = ROOT / "configs" / "kunz2015" / "duct_permeability.yaml"
POISEUILLE = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"
SELECT = ["output.every=100000", "models.diagnostics=[interfacial_areas]"]


def _built(config, overrides, tmp_path):
    sim = Simulation(load_config(config, SELECT + list(overrides)), out_dir=tmp_path)
    sim.update_pairs()
    return sim


def _compute_fields(sim, diag):
    """The fields ``diag`` requires, for a sim whose plan does not hold them (a one-phase scene made
    two-phase after it was built)."""
    for f in field_defs.resolve(list(diag.requires)):
        if f.compute is not None:
            sim.fields[f.name] = f.compute(sim)


def _step(sim, steps):
    for _ in range(steps):
        sim.step()


# ---------------------------------------------------------------------------------------------
# Eq. 32: the interface length
# ---------------------------------------------------------------------------------------------
def test_flat_interface_length_and_saturation(tmp_path):
    """flat_interface: two straight interfaces across the periodic box (y = 1/2 and y = 0), so
    L_wn_h = 2 x box width.  sum_i |n_wn,i| V_i over both phases is the integral of |grad c~|, which
    is one per unit length across a straight interface; on the lattice the first-order corrected
    sum over a column is exact (measured error 7e-16 at 20 and 1e-15 at 40 across), so the bound
    1e-9 only allows round-off.  S_w is half the box exactly (the volumes are equal)."""
    for n in (20, 40):
        sim = _built(FLAT, [f"scene.params.particles_across={n}"], tmp_path / str(n))
        assert [d.name for d in sim.diagnostics] == ["interfacial_areas"]
        assert any(s.name == "field:colour_normal" for s in sim.plan)
        d = sim.diagnostics[0].compute(sim)
        assert abs(d["L_wn_h"] / 2.0 - 1.0) < 1e-9
        assert d["S_w_region"] == 0.5
        assert all(np.isfinite(v) for v in d.values())
        # Eq. 31 with A_ws = the wetted plates only (no walls), Young's law sigma_ns - sigma_ws = sigma cos 45
        a, sigma = 100e-6, sim.setup.sigma
        assert math.isclose(d["A_wn"], d["L_wn_h"] * vertical_interface_length(a, 45.0), rel_tol=1e-14)
        assert math.isclose(d["A_ws"], 2.0 * 0.5, rel_tol=1e-12)  # 2 sum_w V_i: box area 1, half wetted
        assert math.isclose(d["F"], d["A_wn"] * sigma - d["A_ws"] * sigma * math.cos(math.pi / 4), rel_tol=1e-12)
        assert math.isclose(d["a_wn"], d["A_wn"] / (1.0 * a), rel_tol=1e-12)


def test_drop_interface_length_converges(tmp_path):
    """static_drop (R = 0.25, start lattice) at R / dx = 6.25 and 12.5 (h = 2.1 dx): L_wn_h vs 2 pi R.

    Two errors (docs/models.md, "Drainage diagnostics"): the smoothing, since the smoothed colour of a
    disk has E[r^2] = R^2 under the weight -dc~/dr, so the mean radius is R (1 - s^2 / (2 R^2)) with
    s^2 = <r^2>_W / 2 = (5/18) h^2 for Wendland C2, i.e. -0.139 (h / R)^2: -1.57 % and -0.39 %; and
    the staircase of the lattice drop (its area is not pi R^2; |grad c~| of a smoothed staircase
    exceeds that of a smoothed circle), which does not shrink at fixed h / dx: measured between
    +0.3 and +0.7 % against 2 pi R_area (R_area from the drop's volume) from R / dx = 5 to 25.  Bound:
    the smoothing term plus 0.8 % against 2 pi R_area, and 0.8 % + 1.2 x the smoothing term
    against 2 pi R.  Measured: -1.91 % / -0.67 % against 2 pi R, -1.22 % / +0.03 % against 2 pi R_area;
    the error must shrink from the coarse to the fine drop."""
    errs = []
    for n in (25, 50):
        sim = _built(DROP, [f"scene.params.particles_across={n}"], tmp_path / str(n))
        d = sim.diagnostics[0].compute(sim)
        R = sim.scene.params.radius
        n_drop = int(np.count_nonzero(sim.particles.phase == Phase.NONWETTING))
        R_area = math.sqrt(n_drop * sim.dx ** 2 / math.pi)
        smoothing = 5.0 / 36.0 * (sim.h / R) ** 2
        err = d["L_wn_h"] / (2.0 * math.pi * R) - 1.0
        err_area = d["L_wn_h"] / (2.0 * math.pi * R_area) - 1.0
        assert abs(err_area + smoothing) < 0.008, (n, err_area, smoothing)
        assert abs(err) < 0.008 + 1.2 * smoothing, (n, err)
        assert d["S_w_region"] == pytest.approx(1.0 - n_drop / sim.particles.count, rel=1e-14)
        errs.append(abs(err))
    assert errs[1] < 0.5 * errs[0]


# ---------------------------------------------------------------------------------------------
# Eq. 33 and Eq. 35
# ---------------------------------------------------------------------------------------------
def test_vertical_interface_length_is_the_papers_111_um():
    """Eq. 33 with a = 100 um, theta0 = 45 deg: a (pi/2) / sqrt(2) = 111.07 um; the paper prints
    111 um (rounded).  At 90 deg the meniscus is flat across the depth: the limit a."""
    L = vertical_interface_length(100e-6, 45.0)
    assert L == pytest.approx(100e-6 * math.pi / (2.0 * math.sqrt(2.0)), rel=1e-14)
    assert round(L * 1e6) == 111 and abs(L * 1e6 - 111.07) < 0.005
    assert vertical_interface_length(100e-6, 90.0) == pytest.approx(100e-6)
    assert vertical_interface_length(100e-6, 89.999) == pytest.approx(100e-6, rel=1e-4)
    defaults = InterfacialAreas().params  # the plugin's defaults are the paper's values
    assert (defaults.depth, defaults.theta0) == (100e-6, 45.0)


def test_wetted_channel_area(tmp_path):
    """A periodic channel between two walls (duct_permeability geometry, b = 160 um, cell length
    L = 400 um, 8 wall layers), wetting fluid in x < L/2 and non-wetting in x > L/2: each wall is
    wetted over L/2, so the contact length is L_ws_h = 2 (L/2) = L and Eq. 35 gives
    A_ws = L a + 2 (L/2) b (side walls times the depth plus the wetted top and bottom plates).
    The wn interfaces are the two across the channel (x = L/2 and the periodic x = 0): L_wn_h = 2 b.

    L_ws_h = 2 sum_w |grad s~| V: on the fluid side of a wall s~ falls from 1/2 to 0, and on the
    lattice, which is mirror-symmetric about the wall surface (half a spacing from either layer), the
    corrected sum is exactly one half per unit length (measured to 1e-15 at 20 and 40 across;
    the plain kernel gradient gives 0.99935).  Bound 1e-9 for L_ws_h and A_ws.  The wn interfaces meet
    the walls, where the colour gradient is corrected over the fluid neighbours: measured +1.9e-5
    (20 across) and +9.7e-6 (40), bound 1e-4 (the corner region near each wall is a few particles)."""
    a = 100e-6
    for n in (20, 40):
        sim = Simulation(load_config(DUCT, ["output.every=100000", f"scene.params.particles_across={n}",
                                            "scene.params.wall_layers=8", "scene.params.length=4.0e-4"]),
                         out_dir=tmp_path / str(n))
        p = sim.particles
        L, b = sim.scene.cell_length, sim.scene.params.width
        p.phase[(p.phase != Phase.SOLID) & (p.position[:, 0] < 0.5 * L)] = Phase.WETTING
        sim.update_pairs()
        diag = InterfacialAreas({"depth": a})
        _compute_fields(sim, diag)
        d = diag.compute(sim)
        assert abs(d["L_ws_h"] / L - 1.0) < 1e-9
        assert d["A_ws"] == pytest.approx(L * a + 2.0 * (0.5 * L) * b, rel=1e-9)
        assert abs(d["L_wn_h"] / (2.0 * b) - 1.0) < 1e-4
        assert d["S_w_region"] == 0.5
        assert d["n_wetted_wall_particles"] > 0
        # a region of whole columns in the wetted half, x in [0, L/5]: both walls wetted over L/5
        part = InterfacialAreas({"depth": a, "region": (0.0, 0.2 * L)}).compute(sim)
        assert part["S_w_region"] == 1.0
        assert part["L_ws_h"] == pytest.approx(0.4 * L, rel=1e-9)


# ---------------------------------------------------------------------------------------------
# p_c at the interfaces between the continuous phases
# ---------------------------------------------------------------------------------------------
def _drop_with_blobs(tmp_path, blobs: bool, steps: int = 10):
    """static_drop R = 0.35 at 60 across (R = 21 dx, h = 2.1 dx), optionally with a non-wetting
    blob of radius 7 dx in the corner of the wetting region (an isolated ganglion) and a wetting
    blob of radius 6 dx at the centre of the drop (an intrusion), both farther than the pressure
    bands of the main interface; ``steps`` steps of the reference model set from rest."""
    sim = Simulation(load_config(DROP, SELECT + ["scene.params.particles_across=60", "scene.params.radius=0.35"]),
                     out_dir=tmp_path)
    p = sim.particles
    if blobs:
        x, y = p.position[:, 0], p.position[:, 1]
        corner = np.hypot(np.minimum(x, 1.0 - x), np.minimum(y, 1.0 - y))
        p.phase[corner < 7.0 * sim.dx] = Phase.NONWETTING
        p.phase[np.hypot(x - 0.5, y - 0.5) < 6.0 * sim.dx] = Phase.WETTING
    sim.update_pairs()
    _step(sim, steps)
    return sim


def test_capillary_pressure_of_the_drop_ignores_blobs(tmp_path):
    """p_c_interfaces of a static drop against the 2D Laplace jump sigma / R, and isolated blobs.

    The pressure comes from the run (10 steps of csf + dfdi from rest; nothing sets it), so the
    check includes the CSF jump error at R = 21 dx: measured p_c R / sigma = 1.0038 at step 10
    (0.990 - 1.006 over steps 5 - 20, the start-up oscillation); bound 2 %.  The bands are one to two
    kernel supports from the interface: on the R = 12.5 dx drop (step 20) the particles inside the
    smeared jump (level 0) read p_c 5.5 % low, the first band +2.7 % (the scene's core means +2.0 %).

    With a non-wetting blob in the wetting region and a wetting intrusion in the drop, the blobs
    are separate components and their neighbours are inside their own smeared jumps, so the bands
    of the main interface are unchanged (the same particle counts) and p_c moves by 0.12 % (measured
    1.0025 vs 1.0038; bound 1 %).  Counting every component instead (``continuous: all``) takes in
    the blobs' cores at their own Laplace pressures: measured +4.3 % (bound: more than 2.5 %), so the
    component selection is what keeps the blobs out."""
    sigma_R = None
    res = {}
    for blobs in (False, True):
        sim = _drop_with_blobs(tmp_path / str(blobs), blobs)
        sigma_R = sim.setup.sigma / sim.scene.params.radius
        d = sim.compute_diagnostics()
        assert all(np.isfinite(v) for v in d.values())
        res[blobs] = (d, interface_capillary_pressure(sim, continuous="all"))
    clean, blobbed = res[False][0], res[True][0]
    assert abs(clean["p_c_interfaces"] / sigma_R - 1.0) < 0.02
    assert clean["n_components_n"] == 1 and clean["n_components_w"] == 1
    assert blobbed["n_components_n"] == 2 and blobbed["n_components_w"] == 2
    assert (blobbed["n_pc_band_n"], blobbed["n_pc_band_w"]) == (clean["n_pc_band_n"], clean["n_pc_band_w"])
    assert abs(blobbed["p_c_interfaces"] - clean["p_c_interfaces"]) < 0.01 * sigma_R
    every = res[True][1]
    assert every["p_c_interfaces"] - blobbed["p_c_interfaces"] > 0.025 * sigma_R


def test_capillary_pressure_sides_and_missing_phase(tmp_path):
    """The ``sides`` selection (the drainage set-up: n connected to the inflow edge x_lo, w to the
    outflow edge x_hi) on the channel with w in x > L/2 and n in x < L/2 (periodic cell) and a
    wetting blob (radius 8 dx) trapped in the n half, with pressures set by hand (a check of the
    selection, not of physics): p = 1 in n, 0 in w, 5 in the blob.  With ``sides`` the blob is not
    connected to x_hi and p_c = 1 exactly; counting every component takes the blob's core into
    the wetting mean.  Then a one-phase state gives zeros and no NaN."""
    sim = Simulation(load_config(DUCT, ["output.every=100000", "scene.params.particles_across=20",
                                        "scene.params.length=8.0e-4"]), out_dir=tmp_path)
    p = sim.particles
    L, b = sim.scene.cell_length, sim.scene.params.width
    fluid = p.phase != Phase.SOLID
    x, y = p.position[:, 0], p.position[:, 1]
    p.phase[fluid & (x >= 0.5 * L)] = Phase.WETTING
    blob = fluid & (np.hypot(x - 0.25 * L, y - 0.5 * b) < 8.0 * sim.dx)
    p.phase[blob] = Phase.WETTING
    p.pressure[:] = np.where(p.phase == Phase.NONWETTING, 1.0, 0.0)
    p.pressure[blob] = 5.0
    sim.update_pairs()
    sides = interface_capillary_pressure(sim, region=(0.0, L))
    assert sides["n_components_w"] == 2 and sides["n_pc_band_w"] > 0 and sides["n_pc_band_n"] > 0
    assert sides["p_c_interfaces"] == pytest.approx(1.0, abs=1e-12)
    every = interface_capillary_pressure(sim, region=(0.0, L), continuous="all")
    assert every["p_c_interfaces"] < 0.99
    # one phase only: every quantity finite, p_c and its counts 0
    p.phase[fluid] = Phase.WETTING
    sim.update_pairs()
    diag = InterfacialAreas({"region": (0.0, L)})
    _compute_fields(sim, diag)
    d = diag.compute(sim)
    assert all(np.isfinite(v) for v in d.values())
    assert d["p_c_interfaces"] == 0.0 and d["n_pc_band_n"] == 0.0 and d["n_components_n"] == 0.0
    assert d["L_wn_h"] == 0.0 and d["S_w_region"] == 1.0


# ---------------------------------------------------------------------------------------------
# the plan: nothing two-phase in a one-phase run
# ---------------------------------------------------------------------------------------------
def test_single_phase_run_leaves_the_plugin_out(tmp_path, caplog):
    """Poiseuille (one fluid phase) with ``interfacial_areas`` selected: the engine leaves it out
    with a note in the run log, so the plan has no colour-gradient, colour-normal or solid-gradient
    stage, and a two-step run records none of its quantities."""
    with caplog.at_level(logging.INFO, logger="porescale"):
        sim = Simulation(load_config(POISEUILLE, SELECT + ["scene.params.particles_across=10", "time.max_steps=2"]),
                         out_dir=tmp_path)
    note = "diagnostic 'interfacial_areas' left out: the scene has one fluid phase"
    assert note in sim.setup.notes and note in caplog.text
    assert sim.diagnostics == []
    names = [s.name for s in sim.plan]
    assert not any(n in names for n in ("field:colour_gradient", "field:colour_normal", "field:solid_gradient"))
    summary = sim.run()
    assert summary["status"] == "max_steps"
    assert "L_wn_h" not in summary["final_diagnostics"]
