"""Contact line (clf, Kunz Eq. 12), wetting scenes, the vertical curvature and the reduced
capillary-rise model.  Tolerances are justified per test; the measured values are quoted."""

import math
from pathlib import Path

import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation
from porescale.particles import Phase

ROOT = Path(__file__).resolve().parents[1]
DROP = ROOT / "configs" / "two_phase" / "static_drop.yaml"
WALL_DROP = ROOT / "configs" / "two_phase" / "wall_drop.yaml"
RISE = ROOT / "configs" / "two_phase" / "capillary_rise.yaml"


# ---------------------------------------------------------------------------------------------
# plan: no contact line without walls (item 4)
# ---------------------------------------------------------------------------------------------
def test_plan_without_walls_has_no_contact_line_stage(tmp_path):
    """A two-phase run without walls (periodic static drop) with ``contact_line: clf`` selected: the
    engine leaves the model out with a note, and no stage of the plan (or field it alone needs,
    ``wall_normal``) refers to it.  With walls (wall_drop) the same selection is in the plan."""
    sim = Simulation(load_config(DROP, ["models.contact_line=clf", "scene.params.particles_across=16"]),
                     out_dir=tmp_path)
    assert "contact_line" not in sim.models
    assert not any(s.name == "contact_line" or s.provider == "clf" for s in sim.plan)
    assert not any(s.name == "field:wall_normal" for s in sim.plan)
    assert any("contact_line 'clf' left out: the scene has no walls" in n for n in sim.setup.notes)
    assert "surface_tension" in sim.models  # only the contact line goes
    walls = Simulation(load_config(WALL_DROP, ["scene.params.particles_across=10"]), out_dir=tmp_path / "w")
    assert any(s.name == "contact_line" and s.provider == "clf" for s in walls.plan)
    assert any(s.name == "field:wall_normal" for s in walls.plan)


# ---------------------------------------------------------------------------------------------
# clf on a straight interface meeting a flat wall (MODELS-REFERENCE 7.3, 7.5)
# ---------------------------------------------------------------------------------------------
def _straight(theta_deg, mode, offsets=4, theta0=None, n=20, overrides=()):
    from porescale.analysis.contact_line_bias import straight_interface

    return straight_interface(theta_deg, mode, theta0=theta0, across=n, offsets=offsets, overrides=overrides)


def test_clf_delta_integrates_to_one_and_angle_bias():
    """delta_wns integrates to one per contact point (MODELS-REFERENCE 7.3: 0.999 measured there;
    here 0.994-0.999, bound 2 %).  The angle the force sees, averaged over four sub-spacing
    positions of the contact point (the lattice aliasing is +-3 deg per position): with the
    Young-consistent wall colours it is within 1.5 deg of the true angle (measured 30.5 and
    149.5 deg at R/dx = 10 resolution, h = 2.1 dx), while the local fluid-only normals are biased
    towards 90 deg by more than 3 deg (measured 34.7 and 145.3) -- the pitfall of 7.5, so the test
    can fail on either side."""
    for theta, sign in ((30.0, 1.0), (150.0, -1.0)):
        wc = _straight(theta, "wall_colour")
        loc = _straight(theta, "local")
        assert np.all(np.abs(wc[:, 1] - 1.0) < 0.02)
        assert np.all(np.abs(loc[:, 1] - 1.0) < 0.02)
        assert abs(wc[:, 0].mean() - theta) < 1.5
        assert sign * (loc[:, 0].mean() - theta) > 3.0


def test_clf_force_direction_and_magnitude():
    """Interface at 60 deg, theta0 = 45 deg: the force points along the wall towards n (w advances,
    MODELS-REFERENCE 7.1).  Its size is sigma (cos theta0 - cos theta_est) per contact point with the
    estimated angle between theta and theta0 (wall colours pull the estimate towards theta0), so
    0 < F < sigma (cos 45 - cos 60) = 0.207 N/m.  At theta = theta0 the mean force is < 5 % of that
    (lattice aliasing; measured 0 on the 45-deg diagonal)."""
    r = _straight(60.0, "wall_colour", theta0=45.0)
    bound = math.cos(math.radians(45.0)) - math.cos(math.radians(60.0))
    assert np.all(r[:, 2] > 0.0) and np.all(r[:, 2] < 1.05 * bound)
    r0 = _straight(45.0, "wall_colour", theta0=45.0)
    assert abs(r0[:, 2].mean()) < 0.05 * bound


@pytest.mark.parametrize("theta", [30.0, 45.0, 120.0, 150.0])
def test_csf_has_no_spurious_line_force_at_young_angle(theta):
    """A straight interface has no curvature, so the exact CSF force on it is zero; at theta =
    theta0 the CLF force is zero too.  Any net tangential force of CSF + CLF next to the wall is
    then a spurious line force, and it shifts the equilibrium angle by about Delta cos theta = F /
    sigma.  With the fluid-only colour normals the CSF curvature next to the wall is not zero (the
    normals splay across the band where the wall cuts the support) and gives F = -0.131 / -0.086 /
    +0.082 / +0.131 sigma at 30 / 45 / 120 / 150 deg, pushing every angle towards 90 deg: the
    long-time drift of the 45-deg sessile drop to 50-51 deg (docs/validation/21-contact-line.md).
    With the reference set (clf ``wall_colour``, csf ``contact_line_normals``: both models see the
    wall-colour normals) measured |CSF + CLF| <= 0.0051 sigma (CSF alone <= 0.013).  Bound 0.025 sigma: a shift of
    at most 0.025 / sin 30 rad = 2.9 deg at 30 and 150 deg (2.0 deg at 45 and 135, 1.4 deg at 90),
    inside the issue's 3-deg budget.  The second assertion shows that the probe sees the
    fault: with the fluid-only CSF the same sum is 0.086-0.127 sigma (measured)."""
    fixed = _straight(theta, "wall_colour")
    total = fixed[:, 2] + fixed[:, 3]
    assert abs(total.mean()) < 0.025, total
    old = _straight(theta, "wall_colour", overrides=("models.params.csf.contact_line_normals=false",))
    assert abs((old[:, 2] + old[:, 3]).mean()) > 0.06


# ---------------------------------------------------------------------------------------------
# wall_drop: the equilibrium angle (item 2)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("theta0,phase", [(30.0, "w"), (45.0, "w"), (90.0, "w"), (120.0, "n"), (150.0, "n")])
def test_wall_drop_stays_at_young_angle(tmp_path, theta0, phase):
    """The cap of Young's angle is kept: a drop started as the theta0 cap (2R/dx = 20; a drop of n
    for theta0 > 90 deg, i.e. 60 and 30 deg through the drop, which resolves the cap better).  Two
    checks.  (1) The circle fit of the start cap is within 3 deg of theta0 (the issue's bound; the
    fit alone is good to 2.7 deg on these lattice caps: 92.7 deg at 90).  (2) After 40 steps
    (t = 0.05 = mu R / sigma) the fitted angle has moved by less than 1.5 deg; measured with the
    reference set of wall_drop.yaml +0.36 / +0.10 / +0.43 / +0.28 / -0.36 deg at 30 / 45 / 90 /
    120 / 150 deg.  The change, not the absolute error, is bounded after the steps because the
    fit's own lattice error at 90 deg (2.7 deg) leaves no room for the first relaxation of the
    lattice (93.1 deg after 40 steps at 90 deg, 89.7 deg averaged over t = 2.1-3).  What this can
    catch: a wrong sign or a wrong reference angle in the CLF, a blow-up at the contact line, and
    any fast departure (a drop driven 45 deg off moves by 6.8 deg in 70 steps, see the next test,
    i.e. about 4 deg in 40).  What it cannot catch in 40 steps: a bias of a few degrees (the old
    drift was 2-3 deg per unit time, 0.1-0.15 deg over the test); that is what
    test_clf_delta_integrates_to_one_and_angle_bias and
    test_csf_has_no_spurious_line_force_at_young_angle measure for straight interfaces.  The
    long-time angles (t = 3) are in docs/validation/21-contact-line.md."""
    ov = [f"scene.params.theta0={theta0}", f"scene.params.drop_phase={phase}", "scene.params.particles_across=20",
          "time.max_steps=40", "time.t_end=1.0"]
    sim = Simulation(load_config(WALL_DROP, ov), out_dir=tmp_path)
    sim.update_pairs()
    start = sim.scene.measure_angle(sim)["contact_angle_fit_deg"]
    assert abs(start - theta0) < 3.0
    s = sim.run()
    assert s["status"] == "max_steps"
    assert abs(s["reference_errors"]["contact_angle_fit_deg"] - start) < 1.5, (start, s["reference_errors"])


@pytest.mark.parametrize("theta0,direction", [(45.0, -1.0), (135.0, 1.0)])
def test_wall_drop_moves_towards_young_angle(tmp_path, theta0, direction):
    """A drop of w started as a half disk (90 deg) with theta0 = 45 deg spreads (the fitted angle
    falls) and with theta0 = 135 deg retracts (it rises): MODELS-REFERENCE 7.1's direction check on
    the whole model.  2R/dx = 16, 70 steps (t = 0.12), the reference set of wall_drop.yaml (clf
    'wall_colour', csf with the contact normals): measured 90.3 -> 83.5 deg (theta0 = 45; 84.7 with
    'local', 86.5 with the fluid-only CSF) and 90.3 -> 100.1 deg (theta0 = 135);
    bound: at least 2 deg in the right direction (a wrong sign moves it the other way, no force
    leaves it within ~1 deg, the lattice noise of the fit)."""
    ov = [f"scene.params.theta0={theta0}", "scene.params.theta_init=90", "scene.params.particles_across=16",
          "time.max_steps=70", "time.t_end=1.0"]
    sim = Simulation(load_config(WALL_DROP, ov), out_dir=tmp_path)
    sim.update_pairs()
    start = sim.scene.measure_angle(sim)["contact_angle_fit_deg"]
    s = sim.run()
    end = s["reference_errors"]["contact_angle_fit_deg"]
    assert direction * (end - start) > 2.0, (start, end)


def test_circle_fit_recovers_lattice_caps():
    """The geometric circle fit of the colour-change points (1/2 crossings of the smoothed colour,
    more than h above the wall) recovers the angle of the initial lattice caps at 2R/dx = 20 within
    3 deg (measured max 2.7 deg at 90 deg: the lattice cap itself is a staircase of that size).
    This is the resolution floor of the angle measurement; the validation table uses 2R/dx = 30."""
    for theta in (30.0, 45.0, 90.0, 120.0, 150.0):
        sim = Simulation(load_config(WALL_DROP, [f"scene.params.theta0={theta}", "scene.params.particles_across=20"]),
                         out_dir=None)
        sim.update_pairs()
        got = sim.scene.measure_angle(sim)["contact_angle_fit_deg"]
        assert abs(got - theta) < 3.0, (theta, got)


# ---------------------------------------------------------------------------------------------
# vertical curvature (Kunz Eq. 29-30, MODELS-REFERENCE 11.2)
# ---------------------------------------------------------------------------------------------
def test_vertical_curvature_constant():
    """2 cos(theta)/a = 1.4142e4 1/m and sigma 2 cos(theta)/a = 777.8 Pa (sigma 0.055, 45 deg, 100 um)."""
    from porescale.builtin.dimension_reduction.depth_averaged import VerticalCurvature

    v = VerticalCurvature({"depth": 100e-6, "theta0_deg": 45.0})
    assert v.curvature() == pytest.approx(2.0 * math.cos(math.pi / 4) / 100e-6, rel=1e-12)
    assert v.pressure_jump(0.055) == pytest.approx(777.82, abs=0.01)


@pytest.mark.parametrize("treatment", ["pressure_offset", "force"])
def test_flat_interface_jump_is_vertical_capillary_pressure(tmp_path, treatment):
    """Flat interface at rest (periodic box 1 mm, 40 across, sigma = 0.055 N/m, Fluorinert / water)
    with csf + vertical_curvature: the in-plane curvature is zero, so p_n - p_w = 2 sigma cos(theta)
    / a = 777.8 Pa (MODELS-REFERENCE 11.2 test).  Bound 2 %: the cores where the phase pressures are
    averaged start 2 h from the interface, inside the tail of the smeared pressure rise; measured
    -4.0 % (20 across: cores 1.6 dx wide), -1.0 % (30 across), and at 40 across the value quoted in
    docs/validation/21-contact-line.md.  A sign error of the offset gives -778 Pa.  Both treatments:
    the jump as a CSF force (Kunz) and as a pressure offset of the non-wetting phase (the default;
    the measured jump is then the physical pressure, reduced pressure plus offset)."""
    import yaml

    cfg = {
        "scene": {"name": "flat_interface", "params": {"box": 1.0e-3, "particles_across": 40, "sigma": 0.055,
                                                         "rho_w": 1800.0, "rho_n": 1000.0, "mu_w": 4.7e-3,
                                                         "mu_n": 1.0e-3}},
        "resolution": {"h_over_dx": 2.1},
        "models": {"kernel": "wendland_c2", "correction": "bonet_lok", "scheme": "dfdi",
                   "pressure_solver": "pyamg_bicgstab", "surface_tension": "csf",
                   "dimension_reduction": ["vertical_curvature"],
                   "params": {"vertical_curvature": {"depth": 100e-6, "theta0_deg": 45.0,
                                                     "treatment": treatment}}},
        "time": {"t_end": 1.0, "max_steps": 5},
        "output": {"dir": str(tmp_path), "every": 100},
    }
    path = tmp_path / "flat.yaml"
    path.write_text(yaml.safe_dump(cfg))
    sim = Simulation(load_config(path, []), out_dir=tmp_path)
    sim.run()
    jump = sim.scene.diagnostics(sim)["pressure_jump"]
    assert jump == pytest.approx(777.82, rel=0.02)


# ---------------------------------------------------------------------------------------------
# capillary rise: scene and reduced model (item 3)
# ---------------------------------------------------------------------------------------------
def test_reduced_model_static_limit_and_friction_fit():
    """The reduced model (docs/models.md) at long times rests at h_eq = 2 sigma cos(theta0) /
    (Delta rho g d) = 6.394 mm (Kunz's parameters; tolerance 1e-4 relative after 3 s, the decay
    time is ~0.05 s); and fit_friction returns the xi of synthetic Blake-Haynes data exactly."""
    from porescale.references.capillary_rise import RiseParams, dynamic_angle, fit_friction, solve

    P = RiseParams()
    assert P.h_eq == pytest.approx(6.394e-3, rel=1e-3)
    t, h, U, th = solve(P, 3.1e-3, 3.0)
    assert h[-1] == pytest.approx(P.h_eq, rel=1e-4)
    assert abs(U[-1]) < 1e-6
    u = np.linspace(-0.05, 0.08, 20)
    assert fit_friction(u, dynamic_angle(u, P), 45.0, P.sigma) == pytest.approx(0.041, rel=1e-9)


def test_capillary_rise_initial_state():
    """The built scene: mean wetting level = h_w0 within one spacing; open planes at the bottom
    (p = rho_n g H = 91.2 Pa) and top (p = 0), both passing the flow either way (inflow); contact
    angle and sigma handed to the models."""
    sim = Simulation(load_config(RISE, ["scene.params.particles_across=8"]), out_dir=None)
    sim.update_pairs()
    d = sim.scene.diagnostics(sim)
    assert abs(d["h_w"] - 3.1e-3) < sim.dx
    assert d["h_eq"] == pytest.approx(6.394e-3, rel=1e-3)
    planes = sim.scene.open_boundaries(sim)
    assert [b.name for b in planes] == ["bottom", "top"]
    assert planes[0].pressure == pytest.approx(91.23, abs=0.01) and planes[0].inflow
    assert planes[1].pressure == 0.0 and planes[1].inflow  # the level falls back after its overshoot
    assert sim.setup.contact_angle == 45.0 and sim.setup.sigma == 0.055
    # the static arc it starts from (mid-plane circle fit; 15 across: 46.2 deg, 8 across is too coarse)
    sim15 = Simulation(load_config(RISE, ["scene.params.particles_across=15"]), out_dir=None)
    sim15.update_pairs()
    assert abs(sim15.scene.diagnostics(sim15)["contact_angle_fit_deg"] - 45.0) < 3.0



def test_surface_forces_carry_the_wall_pull_of_a_rise():
    """The vertical force balance of the capillary rise (Kunz Sect. 4.1.2): in the continuum the CSF
    over the meniscus pulls with sigma cos(theta) at each wall and the contact-line force adds
    sigma (cos theta0 - cos theta), so together they lift the column with 2 sigma cos(theta0) in
    every state, and the level at rest is h_eq times their ratio to it (the "lift").  Here the
    diagnostics ``surface_force_y`` and ``contact_line_force_y`` (sum_i m_i a_i of each model) on
    the lattice start at 20 across (meniscus radius 14 dx), averaged over four sub-spacing
    positions of the level: measured 1.015 (0.988-1.031 per position; the staircase of the lattice
    arc moves the contact-line estimate by a few degrees).  Bound: 3 % on the mean, the size of the
    resting level's discretisation error at 12-16 across (docs/validation/21-contact-line.md).  The
    CSF alone carries ~0.90, so a contact-line force that is lost or doubled is far outside."""
    lifts, csf_only = [], []
    for k in range(4):
        dx = 1.55e-3 / 20
        sim = Simulation(load_config(RISE, ["scene.params.particles_across=20", "models.params.clf.angle=wall_colour",
                                            f"scene.params.h_w0={3.1e-3 + 0.25 * k * dx}"]), out_dir=None)
        sim.update_pairs()
        p = sim.particles
        d = {}
        for kind in ("surface_tension", "contact_line"):
            model = sim.selected(kind)[0]
            model.add_acceleration(sim, np.zeros((p.count, 2)))
            d.update(model.diagnostics(sim))
        pull = 2.0 * 0.055 * math.cos(math.radians(45.0))
        lifts.append((d["surface_force_y"] + d["contact_line_force_y"]) / pull)
        csf_only.append(d["surface_force_y"] / pull)
        assert abs(d["surface_force_x"] + d["contact_line_force_x"]) < 0.05 * pull  # symmetric about the mid-plane
    assert abs(np.mean(lifts) - 1.0) < 0.03, lifts
    assert np.mean(csf_only) < 0.95, csf_only

# ---------------------------------------------------------------------------------------------
# the interface points of the angle measurement (numba) against the numpy formulation
# ---------------------------------------------------------------------------------------------
def _interface_points_numpy(sim, max_dist=1.01):
    """The former numpy implementation of scenes_wetting.smoothed_colour / interface_points."""
    p, pairs = sim.particles, sim.pairs
    rows = np.repeat(np.arange(p.count), np.diff(pairs.ptr))
    j = pairs.idx
    m = p.fluid_mask[j]
    a = p.volume[j] * pairs.w
    c = (p.phase == Phase.NONWETTING).astype(np.float64)
    num = np.bincount(rows[m], weights=(a * c[j])[m], minlength=p.count)
    den = np.bincount(rows[m], weights=a[m], minlength=p.count)
    cs = np.where(den > 0.0, num / np.maximum(den, 1e-300), 0.0)
    real = p.real_fluid_mask
    sel = real[rows] & real[j] & (pairs.r < max_dist * sim.dx) & (cs[rows] < 0.5) & (cs[j] >= 0.5)
    i, k = rows[sel], j[sel]
    t = (0.5 - cs[i]) / (cs[k] - cs[i])
    return cs, p.position[i] + t[:, None] * (p.position[k] - p.position[i])


@pytest.mark.parametrize("max_dist", [1.01, 2.5])
def test_interface_points_match_numpy_formulation(tmp_path, max_dist):
    """The numba kernels of the wall-drop angle measurement give the same smoothed colour (every
    row, walls included) and the same colour-change points, in the same order, as the direct numpy
    formulation, on a drop that has moved off the lattice (15 steps, 2R/dx = 20).  Same sums in the
    same order, so the only admissible difference is rounding (bound 1e-12 relative / 1e-12 dx;
    measured: identical).  max_dist 2.5 also takes diagonal and second neighbours."""
    from porescale.builtin.scenes.wetting_common import interface_points, smoothed_colour

    sim = Simulation(load_config(WALL_DROP, ["scene.params.particles_across=20", "time.max_steps=15",
                                             "time.t_end=1.0"]), out_dir=tmp_path)
    sim.run()
    cs_ref, pts_ref = _interface_points_numpy(sim, max_dist)
    np.testing.assert_allclose(smoothed_colour(sim), cs_ref, rtol=1e-12, atol=1e-14)
    pts = interface_points(sim, max_dist)
    assert pts.shape == pts_ref.shape and pts.shape[0] > 20
    np.testing.assert_allclose(pts, pts_ref, rtol=0.0, atol=1e-12 * sim.dx)
