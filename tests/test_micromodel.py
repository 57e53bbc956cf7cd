"""Micro-model geometry (Kunz Sect. 2.1, Fig. 1) and the drainage scene (Kunz Sect. 4.2).

Tolerances are justified per test; measured values are quoted.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from porescale.config import load_config, load_raw
from porescale.engine import Simulation
from porescale.errors import ConfigError
from porescale.micromodel import MicroModel, load_layout, random_micromodel, resolve_layout, write_layout
from porescale.particles import Phase

ROOT = Path(__file__).resolve().parents[1]
DRAINAGE = ROOT / "configs" / "kunz2015" / "dynamic_drainage.yaml"

#: a small micro-model for the scene tests: 24 spacings across (dx = 25 um), ~1,300 fluid particles
SMALL = ["scene.params.width=0.6e-3", "scene.params.length=1.0e-3", "scene.params.inflow_length=0.3e-3",
         "scene.params.radius_min=60e-6", "scene.params.radius_max=120e-6", "scene.params.min_throat=60e-6",
         "scene.params.porosity=0.7", "scene.params.particles_across=24", "output.every=1000"]


@pytest.fixture(scope="module")
def model():
    return random_micromodel(seed=3)


def _pair_gaps(m: MicroModel) -> np.ndarray:
    c, r = m.centres, m.radii
    i, j = np.triu_indices(len(r), 1)
    return np.hypot(c[i, 0] - c[j, 0], c[i, 1] - c[j, 1]) - r[i] - r[j]


def test_seeded_determinism():
    """The layout is a function of the seed alone (numpy default_rng): bitwise equal for the same
    seed, different for another."""
    a, b = random_micromodel(seed=7), random_micromodel(seed=7)
    c = random_micromodel(seed=8)
    assert np.array_equal(a.centres, b.centres) and np.array_equal(a.radii, b.radii)
    assert a.centres.shape != c.centres.shape or not np.allclose(a.centres, c.centres)


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_no_overlap_and_min_throat(seed):
    """Every gap (all pillar pairs, pillars to the top/bottom walls and to the open ends) is
    >= min_throat: an exact check over all pairs, no tolerance (the separation pushes to
    min_throat (1 + 1e-3) before it stops).  The radii stay in range and the porosity is the
    target to round-off (the solid area is hit exactly by construction)."""
    m = random_micromodel(seed=seed)
    t = m.min_throat
    assert m.n_pillars > 10
    assert np.all(_pair_gaps(m) >= t)
    c, r = m.centres, m.radii
    assert np.all(c[:, 1] - r >= t) and np.all(m.width - c[:, 1] - r >= t)
    assert np.all(c[:, 0] - r >= t) and np.all(m.length - c[:, 0] - r >= t)
    assert np.all((r >= 80e-6 * (1 - 1e-12)) & (r <= 160e-6 * (1 + 1e-12)))
    assert m.porosity() == pytest.approx(0.6, abs=1e-12)
    assert m.min_gap() >= t


def test_unreachable_porosity_names_the_field():
    """A porosity the pillars cannot be separated at (0.4 with the default radii and throat) and
    one outside (0, 1) are errors naming ``porosity``."""
    with pytest.raises(ConfigError, match=r"^porosity: 0.4 is too dense"):
        random_micromodel(seed=3, porosity=0.4, max_iter=500, restarts=2)
    with pytest.raises(ConfigError, match=r"^porosity: 1.2 must lie in"):
        random_micromodel(porosity=1.2)


def test_mask_porosity_matches_circle_areas(model):
    """Pixel counting vs the exact sum of circle areas.  The count of pixel centres inside a
    randomly placed circle of radius r deviates from pi r^2 / dx^2 by O(sqrt(r/dx)) pixels (the
    lattice-point discrepancy of a randomly shifted circle, Kendall 1948), independently per
    pillar, so the porosity error is O(sqrt(sum_k r_k/dx)) / N_pixels: we allow 3x that (measured
    0.1 ... 0.6x on six seeds at 5 and 10 um)."""
    for dx in (5e-6, 10e-6):
        mask = model.to_mask(dx)
        bound = 3.0 * math.sqrt(float(np.sum(model.radii / dx))) / mask.size
        assert abs((1.0 - mask.mean()) - model.porosity()) < bound
        # and every pixel agrees with is_solid at its centre (orientation: row 0 at the top)
        i, j = 3, int(round(model.centres[0, 0] / dx - 0.5))
        y = model.width - (i + 0.5) * dx
        assert mask[i, j] == model.is_solid([[(j + 0.5) * dx, y]])[0]
    top_row = model.to_mask(5e-6)[0]
    assert not top_row.any()  # min_throat keeps the pillars off the wall rows


def test_wall_distance_exact_and_against_dense_sampling(model):
    """(a) Against the same formula evaluated independently in numpy over all pillars and both
    walls: the numba kernel is exact, 1e-12 relative (round-off of the hypot).  (b) Against a
    dense sampling of the surfaces (4096 points per circle, 2.5e-7 m apart on the walls): the
    distance to the nearest sample exceeds the true one by at most the chord sag r (1 - cos(pi /
    4096)) and the sampling step / 2, i.e. < 2e-7 m; the normal points from the nearest sample
    to the point within 1e-2 rad where d > 20 um (the nearest sample is off the foot point by at
    most half a sample spacing, 0.13 um, i.e. 0.006 rad at 20 um).  Inside a solid the distance is negative and is_solid agrees."""
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-1e-4, model.length + 1e-4, 3000), rng.uniform(-5e-5, model.width + 5e-5, 3000)])
    d, n = model.wall_distance(pts)
    c, r = model.centres, model.radii
    dc = np.hypot(pts[:, None, 0] - c[None, :, 0], pts[:, None, 1] - c[None, :, 1]) - r[None, :]
    ref = np.min(np.column_stack([dc, pts[:, 1], model.width - pts[:, 1]]), axis=1)
    assert np.allclose(d, ref, rtol=1e-12, atol=1e-12 * model.width)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    assert np.array_equal(model.is_solid(pts), d <= 0.0)
    # (b) dense sampling of the surfaces, fluid points only
    fl = d > 0
    q, dq, nq = pts[fl], d[fl], n[fl]
    a = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
    samples = [np.column_stack([cx + rr * np.cos(a), cy + rr * np.sin(a)]) for (cx, cy), rr in zip(c, r)]
    xw = np.arange(-2e-4, model.length + 2e-4, 2.5e-7)
    samples += [np.column_stack([xw, np.zeros_like(xw)]), np.column_stack([xw, np.full_like(xw, model.width)])]
    tree = cKDTree(np.vstack(samples))
    dist, k = tree.query(q)
    assert np.all(dist >= dq - 1e-12) and np.all(dist - dq < 2e-7)
    far = dq > 20e-6
    u = (q - tree.data[k]) / dist[:, None]
    assert np.all(np.sum(u[far] * nq[far], axis=1) > math.cos(1e-2))


def test_png_round_trip(model, tmp_path):
    """write_png then from_png gives back the same mask, length and width exactly.  The mask
    geometry's distance (distance transform to pixel edges, bilinear) is within one pixel of the
    exact one (measured 0.8 px max) and its normals (gradient of the smoothed distance) within 20
    deg of the exact ones near the surfaces (measured 15 deg max, a staircase effect; 3 deg mean
    allowed, measured about 1 deg)."""
    dx = 5e-6
    png = tmp_path / "mm.png"
    written = model.write_png(png, dx)
    img = MicroModel.from_png(png, dx)
    assert np.array_equal(img.mask, written)
    assert img.length == pytest.approx(model.length, rel=1e-12) and img.width == pytest.approx(model.width, rel=1e-12)
    assert img.porosity() == pytest.approx(float(1 - written.mean()), abs=1e-15)
    assert img.n_pillars == model.n_pillars
    rng = np.random.default_rng(2)
    # also beyond the open ends (the inflow channel of the scene): the padding keeps it exact there
    pts = np.column_stack([rng.uniform(-1e-3, model.length + 1e-3, 20000), rng.uniform(0, model.width, 20000)])
    d0, n0 = model.wall_distance(pts)
    d1, n1 = img.wall_distance(pts)
    assert np.max(np.abs(d1 - d0)) < dx
    near = (np.abs(d0) < 20e-6) & (d0 > 0)
    ang = np.degrees(np.arccos(np.clip(np.sum(n0[near] * n1[near], axis=1), -1, 1)))
    assert ang.max() < 20.0 and ang.mean() < 3.0
    # the statistics of the image agree with the exact ones to about a pixel
    t0, t1 = model.throat_widths(), img.throat_widths()
    assert abs(t1.min() - t0.min()) < 1.5 * dx and abs(np.median(t1) - np.median(t0)) < 1.5 * dx


def test_throats_and_pores_in_the_papers_range(model):
    """Kunz Sect. 4.2.1: channel widths 80 ... 500 um, mean 160 um, mean pore diameter 160 um.
    The default model (porosity 0.6, radii 80 ... 160 um, min throat 60 um) has throats 60 ...
    248 um (median 76) and a mean pore-body diameter of 176 um: the ranges checked are loose
    (+-40 %) because the real layout is not published; the checks fail if the statistics are
    wrong by a factor (e.g. radii for diameters)."""
    t = model.throat_widths()
    assert t.min() >= model.min_throat * (1 - 1e-12)
    assert 50e-6 < np.median(t) < 160e-6 and 150e-6 < t.max() < 600e-6
    d = model.pore_diameters()
    assert 100e-6 < d.mean() < 230e-6
    assert model.n_pillars <= d.size <= 3 * model.n_pillars  # ~2 pore bodies per pillar (Euler)


# ---------------------------------------------------------------------------------------------
# the scene
# ---------------------------------------------------------------------------------------------
def _sim(tmp_path, extra=(), name="s"):
    return Simulation(load_config(DRAINAGE, SMALL + list(extra)), out_dir=tmp_path / name)


@pytest.mark.parametrize("across", [24, 48])
def test_scene_builds_phases_walls_and_open_planes(tmp_path, across):
    """Counts, phases by region and wall coverage at 24 and 48 spacings across.

    Coverage: on the full lattice (fluid and solid alike), every solid lattice point within the
    kernel support of a fluid particle must be a wall particle, so no fluid particle's solid
    neighbourhood is incomplete; the pillar cores (deeper than support + dx; only at 48 across,
    where R + dx = 65 um < the radii) stay empty.  Exact lattice bookkeeping: no tolerance."""
    sim = _sim(tmp_path, [f"scene.params.particles_across={across}"])
    sc = sim.scene
    p = sim.particles
    dx, R = sim.dx, sim.support_radius
    assert dx == pytest.approx(0.6e-3 / across, rel=1e-12)
    fluid = p.real_fluid_mask  # the mirrored ghosts of the open planes exist from the start
    solid = p.phase == Phase.SOLID
    x = p.position[:, 0]
    lo, hi = sc.porous_region()
    assert sc.inflow_channel() == (0.0, 0.3e-3) and lo == 0.3e-3 and hi == pytest.approx(1.3e-3, abs=dx)
    assert np.all(p.phase[fluid & (x < lo)] == Phase.NONWETTING)
    assert np.all(p.phase[fluid & (x >= lo)] == Phase.WETTING)
    assert np.sum(fluid & (x < lo)) == across * across // 2  # 0.3 mm / dx columns, all fluid
    d_f, _ = sc.wall_distance(p.position[fluid])
    assert np.all(d_f > 0.0)
    # full lattice around the domain
    ext = int(math.ceil(R / dx)) + 1
    layers = int(math.ceil(R / dx + 0.5))
    nx = int(round(hi / dx))
    ii, jj = np.meshgrid(np.arange(-ext, nx + ext), np.arange(-layers, across + layers), indexing="ij")
    lat = np.column_stack([(ii.ravel() + 0.5) * dx, (jj.ravel() + 0.5) * dx])
    d_lat, _ = sc.wall_distance(lat)
    solid_lat = lat[d_lat <= 0.0]
    key = lambda a: set(map(tuple, np.round(a / dx - 0.5).astype(np.int64)))  # noqa: E731
    walls = key(p.position[solid])
    tree = cKDTree(solid_lat)
    need = set()
    for nb in tree.query_ball_point(p.position[fluid], R):
        need.update(nb)
    assert key(solid_lat[sorted(need)]) <= walls
    deep = solid_lat[-sc.wall_distance(solid_lat)[0] > R + dx]
    assert (deep.shape[0] > 0) == (across == 48) and not (key(deep) & walls)
    assert len(walls) == int(np.sum(solid))  # no duplicated wall particle
    # open planes: inlet at p_in, outlet at p_out, both reservoirs (either may take in fluid)
    inlet, outlet = sc.open_boundaries(sim)
    assert inlet.inflow and outlet.inflow
    assert inlet.pressure == pytest.approx(2860.0) and outlet.pressure == pytest.approx(1000.0)
    assert outlet.point[0] == pytest.approx(hi)
    d = sc.diagnostics(sim)
    assert d["S_w"] == 1.0 and d["inflow_velocity"] == 0.0 and d["p_in"] - d["p_out"] == pytest.approx(1860.0)


@pytest.mark.parametrize("override, field", [
    ("scene.params.porosity=1.5", "scene.params.porosity"),
    ("scene.params.dp=-10", "scene.params.dp"),
    ("scene.params.min_throat=40e-6", "scene.params.min_throat"),
    ("resolution.dx=2.6e-5", "resolution.dx"),
    ("scene.params.geometry=image", "scene.params"),
    ("scene.params.pillars_file=kunz2015_reference", "scene.params"),
    ("scene.params.geometry=pillars", "scene.params"),
])
def test_scene_unphysical_input_names_the_field(tmp_path, override, field):
    """One line per error, starting with the field at fault (min_throat 40 um < 2 dx = 50 um;
    dx = 26 um does not divide the 0.6 mm width; an image geometry without its image; a
    pillars_file with the random geometry; geometry: pillars with neither pillars nor a file)."""
    with pytest.raises(ConfigError) as exc:
        _sim(tmp_path, [override])
    assert len(exc.value.lines) == 1 and exc.value.lines[0].startswith(field)


def test_smoke_run_finite(tmp_path):
    """Eight steps of the full reference model set (dfdi, CSF + CLF, Morris walls, mirrored
    Dirichlet inlet/outlet, Hele-Shaw drag, vertical curvature) at 24 across: the run finishes,
    the state is finite and nothing leaves the domain yet.  No accuracy claim (a smoke test)."""
    sim = _sim(tmp_path, ["time.max_steps=8"])
    s = sim.run()
    assert s["status"] == "max_steps" and s["steps"] == 8
    p = sim.particles
    assert np.all(np.isfinite(p.position)) and np.all(np.isfinite(p.velocity)) and np.all(np.isfinite(p.pressure))
    fd = s["final_diagnostics"]
    assert 0.99 < fd["S_w"] <= 1.0 and np.isfinite(fd["inflow_velocity"])


def test_config_parses_with_dimension_reduction():
    raw = load_raw(DRAINAGE)
    r = load_config(DRAINAGE)
    assert r.config.scene.name == "micromodel_drainage"
    assert raw["models"]["dimension_reduction"] == ["hele_shaw", "vertical_curvature"]
    assert r.model_params["vertical_curvature"].theta0_deg == r.scene_params.theta0


def test_cli_geometry(cli, tmp_path):
    """`porescale geometry micromodel` writes the PNG and prints one line per statistic; bad input
    is one error line and exit status 2."""
    png = tmp_path / "mm.png"
    res = cli(["geometry", "micromodel", "--seed", "3", "--png", str(png)])
    assert res.returncode == 0, res.stderr
    assert png.is_file()
    for key in ("pillars: 22", "porosity: 0.6000", "throat width min: 60.0 um", "throat width median",
                "throat width max", "mean pore diameter"):
        assert key in res.stdout
    bad = cli(["geometry", "micromodel", "--porosity", "1.5"])
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == ["error: --porosity: 1.5 must lie in (0, 1)"]


def test_cli_geometry_layout_files(cli, tmp_path):
    """``--json`` writes the layout (the same pillars as random_micromodel, bit for bit, and the
    generator's arguments), ``--from-json`` reads it back with the same statistics; a missing
    layout is one error line naming --from-json."""
    out = tmp_path / "mm.json"
    res = cli(["geometry", "micromodel", "--seed", "3", "--json", str(out)])
    assert res.returncode == 0, res.stderr
    mm, ref = load_layout(out), random_micromodel(seed=3)
    assert np.array_equal(mm.centres, ref.centres) and np.array_equal(mm.radii, ref.radii)
    assert mm.generator == ref.generator
    back = cli(["geometry", "micromodel", "--from-json", str(out)])
    assert back.returncode == 0, back.stderr
    stat = lambda text: [ln for ln in text.splitlines() if ln.startswith(("pillars", "porosity", "throat", "mean", "median"))]  # noqa: E731
    assert stat(back.stdout) == stat(res.stdout) and len(stat(res.stdout)) == 8
    bad = cli(["geometry", "micromodel", "--from-json", str(tmp_path / "none.json")])
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert bad.stderr.startswith("error: --from-json: ") and "kunz2015_reference" in bad.stderr


MINI = ROOT / "configs" / "kunz2015" / "mini_drainage.yaml"


def test_pillar_list_geometry_builds_the_stated_layout(tmp_path):
    """``geometry: pillars`` (the user's own circles): the mini config's five pillars give the
    porosity of the circle areas, 1 - pi sum r^2 / (L W) = 0.8125 exactly, its narrowest gap is
    the 70 um top gap of column B, and every fluid particle lies outside every pillar."""
    sim = Simulation(load_config(MINI, ["time.max_steps=1"]), out_dir=tmp_path / "m")
    mm = sim.scene.micromodel()
    r = np.array([100, 60, 55, 65, 55]) * 1e-6
    assert mm.porosity() == pytest.approx(1.0 - np.pi * np.sum(r ** 2) / (0.8e-3 * 0.5e-3), rel=1e-12)
    assert mm.min_throat == pytest.approx(70e-6, rel=1e-9)
    p = sim.particles
    local = p.position[p.real_fluid_mask] - np.array([0.3e-3, 0.0])
    gap = np.hypot(local[:, None, 0] - mm.centres[None, :, 0], local[:, None, 1] - mm.centres[None, :, 1]) - mm.radii
    assert gap.min() > 0.0


@pytest.mark.parametrize("pillars, fragment", [
    ("[[170.0e-6, 250.0e-6, 100.0e-6], [300.0e-6, 250.0e-6, 100.0e-6]]", "overlap"),
    ("[[170.0e-6, 30.0e-6, 40.0e-6]]", "overlap"),
    ("[[400.0e-6, 250.0e-6, 240.0e-6]]", "narrowest gap"),
    ("[[170.0e-6, 250.0e-6, -1.0e-6]]", "radius"),
    ("[]", "non-empty"),
])
def test_pillar_list_mistakes_are_one_line_errors(tmp_path, pillars, fragment):
    """Overlapping pillars, a pillar through a wall, a 10 um gap (< 2 dx = 20 um), a negative
    radius, an empty list: one line naming scene.params (.pillars where the list alone is at
    fault; the empty list is wrong only with geometry: pillars)."""
    with pytest.raises(ConfigError) as exc:
        Simulation(load_config(MINI, [f"scene.params.pillars={pillars}", "time.max_steps=1"]),
                   out_dir=tmp_path / "m")
    line = exc.value.lines[0]
    assert len(exc.value.lines) == 1 and line.startswith("scene.params") and "pillar" in line and fragment in line


def test_throat_segments_and_occupancy_of_the_initial_state(tmp_path):
    """The throat segments carry the widths of ``throat_widths`` (same construction), each
    segment's length is its width (surface to surface), the entry pressure is Eq. 29-30 by hand
    for the 70 um throat, sigma cos 45 (2/70 um + 2/100 um) = 1889.2 Pa, and in the initial state
    (water only in the inflow channel) no throat is invaded."""
    from porescale.analysis.throat_occupancy import occupancy

    sim = Simulation(load_config(MINI, ["time.max_steps=1", "output.every=1"]), out_dir=tmp_path / "m")
    sim.run()
    mm = sim.scene.micromodel()
    seg = mm.throat_segments()
    assert np.allclose(np.sort(seg[:, 4]), mm.throat_widths(), rtol=0, atol=1e-15)
    assert np.allclose(np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]), seg[:, 4], rtol=1e-12)
    r = occupancy(tmp_path / "m", snapshot=0)
    t = r["throats"]
    assert len(t) == seg.shape[0] and t[0]["width_um"] == pytest.approx(70.0)
    assert t[0]["entry_pressure_Pa"] == pytest.approx(0.055 * math.cos(math.pi / 4) * (2 / 70e-6 + 2 / 100e-6), rel=1e-12)
    assert not t[0]["passable_at_dp"] and t[-1]["passable_at_dp"]  # 1889 Pa > 1860 Pa > 1174 Pa
    assert all(x["particles"] > 0 and x["nonwetting_fraction"] == 0.0 and not x["invaded"] for x in t)


def test_scene_throats_reads_the_state_it_is_given(tmp_path):
    """``MicromodelDrainage.throats(sim)`` (the scene capability the quasistatic protocol records at
    each relaxed state): widths and Eq. 29-30 entry pressures as the throat table of the config, a
    non-wetting fraction 0 in every throat of the initial state (the porous part is all FC-43), and
    1 once every fluid particle is made non-wetting -- exact counts, no tolerance."""
    from porescale.analysis.throat_occupancy import entry_pressures

    sim = Simulation(load_config(MINI, ["time.max_steps=1"]), out_dir=tmp_path / "m")
    assert sim.scene.provides("throats")
    t = sim.scene.throats(sim)
    table = entry_pressures(MINI)["throats"]  # narrowest first
    order = np.argsort(t["width"], kind="stable")
    assert np.allclose(t["width"][order] * 1e6, [x["width_um"] for x in table], rtol=1e-9)
    assert np.allclose(t["entry_pressure"][order], [x["entry_pressure_Pa"] for x in table], rtol=1e-9)
    assert np.all(t["nonwetting_fraction"] == 0.0)
    p = sim.particles
    p.phase[p.fluid_mask] = Phase.NONWETTING
    assert np.all(sim.scene.throats(sim)["nonwetting_fraction"] == 1.0)


def test_breakthrough_errors_against_a_reference_run(tmp_path):
    """The drainage comparison's measures: with the breakthrough distance set beyond the domain the
    run breaks through after its first step, so t_bt is that step's time and S_w the porous part's
    (all FC-43: 1 to within the first step's motion); against a reference (2 t_bt, S_w - 0.1) the
    errors must be exactly 1/2 and 0.1.  Without a breakthrough there are no breakthrough errors."""
    over = ["time.max_steps=1", "models.params.breakthrough_stop.distance=1000.0"]
    s = Simulation(load_config(MINI, over), out_dir=tmp_path / "a").run()
    e = s["reference_errors"]
    t, sw = e["breakthrough_time"], e["breakthrough_saturation"]
    assert t == pytest.approx(s["time"], rel=1e-12) and sw == pytest.approx(s["final_diagnostics"]["S_w"], rel=1e-12)
    assert sw > 0.99 and "breakthrough_time_error" not in e
    ref = [f"scene.params.reference_breakthrough=[{2 * t!r}, {sw - 0.1!r}]"]
    e2 = Simulation(load_config(MINI, over + ref), out_dir=tmp_path / "b").run()["reference_errors"]
    assert e2["breakthrough_time_error"] == pytest.approx(0.5, rel=1e-9)
    assert e2["breakthrough_saturation_error"] == pytest.approx(0.1, rel=1e-9)
    e3 = Simulation(load_config(MINI, ["time.max_steps=1"] + ref), out_dir=tmp_path / "c").run()["reference_errors"]
    assert "breakthrough_time" not in e3 and "breakthrough_time_error" not in e3


# ---------------------------------------------------------------------------------------------
# pillar layout files and the shipped reference layout (docs/validation/31-micromodel-geometry.md)
# ---------------------------------------------------------------------------------------------
#: the pixel at which the docs state the reference's pore diameters (studies/micromodel_reference.py)
REF_PIXEL = 2.5e-6


@pytest.fixture(scope="module")
def reference():
    return load_layout(resolve_layout("kunz2015_reference"))


def test_reference_layout_has_the_papers_statistics(reference):
    """The shipped ``kunz2015_reference`` against what docs/validation/31-micromodel-geometry.md
    states, all computed from the file:

    * Kunz's 2.5 mm x 1 mm void and the generator's target porosity (recorded in the file) to
      round-off (1e-12): the generator hits the solid area exactly and the file keeps every digit;
    * every throat (exact gaps of the Delaunay pillar-pillar and pillar-wall throats) within the
      paper's channel widths 80 ... 500 um (Sect. 4.2.1); the generator separates to min_throat
      (1 + 1e-3), so 80 um holds without tolerance beyond 1e-12 relative round-off;
    * mean pore diameter (maximal inscribed disks at 2.5 um pixels) 160 um within 5 %, the target
      the layout was chosen for (the paper's 160 um is a round figure); the method's own pixel
      dependence on this layout is about 2 % (157 ... 163 um at 5 ... 1.25 um pixels), inside it;
    * about 1.6 pore bodies per pillar, as for every random layout (between 1 and 3: Euler)."""
    raw = json.loads(resolve_layout("kunz2015_reference").read_text())
    gen = reference.generator
    assert raw["generator"]["function"] == "porescale.micromodel.random_micromodel"
    assert (reference.length, reference.width) == (2.5e-3, 1.0e-3) == (gen["length"], gen["width"])
    assert reference.n_pillars == len(raw["pillars"])
    assert reference.porosity() == pytest.approx(gen["porosity"], abs=1e-12)
    t = reference.throat_widths()
    assert t.min() >= 80e-6 * (1 - 1e-12) and t.max() <= 500e-6
    assert reference.min_throat == pytest.approx(t.min(), rel=1e-12)  # a wall or pillar gap: the same 80 um
    d = reference.pore_diameters(REF_PIXEL)
    assert abs(d.mean() / 160e-6 - 1.0) <= 0.05
    assert reference.n_pillars <= d.size <= 3 * reference.n_pillars


def test_reference_layout_regenerates_from_its_generator(reference):
    """The file is reproducible: random_micromodel with the recorded arguments gives the same
    pillars.  The file holds every digit (repr), numpy's default_rng and the numba separation are
    deterministic, so on one platform the result is bitwise equal; 1e-12 of the width (1 fm)
    only allows for round-off of another compiler's floating-point code."""
    mm = random_micromodel(**reference.generator)
    assert mm.n_pillars == reference.n_pillars
    assert np.allclose(mm.centres, reference.centres, rtol=0.0, atol=1e-12 * reference.width)
    assert np.allclose(mm.radii, reference.radii, rtol=0.0, atol=1e-12 * reference.width)


def test_layout_file_round_trip(model, tmp_path):
    """write_layout then load_layout gives back the pillars, the void and the generator's
    arguments exactly (numbers written with repr); min_throat becomes the smallest gap."""
    back = load_layout(write_layout(model, tmp_path / "m.json", name="seed 3"))
    assert np.array_equal(back.centres, model.centres) and np.array_equal(back.radii, model.radii)
    assert (back.length, back.width, back.seed) == (model.length, model.width, 3)
    assert back.generator == model.generator and back.min_throat == model.min_gap()


@pytest.mark.parametrize("text, fragment", [
    (None, "is not a file"),
    ("{not json", "not JSON (line 1"),
    ("[1, 2]", "the top level must be an object"),
    ('{"length": 1e-3, "width": 0, "pillars": [[5e-4, 5e-4, 1e-4]]}', "'width' must be a positive length"),
    ('{"length": 1e-3, "width": 1e-3}', "'pillars' must be a non-empty list"),
    ('{"length": 1e-3, "width": 1e-3, "pillars": [[5e-4, 5e-4]]}', "pillar 0 is [0.0005, 0.0005], not [x, y, r]"),
    ('{"length": 1e-3, "width": 1e-3, "pillars": [[5e-4, 5e-4, -1e-5]]}', "pillar 0: radius -1e-05 m must be"),
    ('{"length": 1e-3, "width": 1e-3, "pillars": [[4e-4, 5e-4, 1e-4], [5e-4, 5e-4, 1e-4]]}', "pillars overlap"),
])
def test_bad_layout_file_is_one_line_naming_the_field(tmp_path, text, fragment):
    """A missing file, not JSON, not an object, a non-positive width, no pillars, a pillar that is
    not [x, y, r], a negative radius, overlapping pillars: one line, from load_layout naming
    pillars_file and from the scene naming scene.params.pillars_file, never a traceback."""
    path = tmp_path / "layout.json"
    if text is not None:
        path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_layout(path)
    assert len(exc.value.lines) == 1 and exc.value.lines[0].startswith("pillars_file: ") and fragment in str(exc.value)
    with pytest.raises(ConfigError) as exc:
        _sim(tmp_path, ["scene.params.geometry=pillars", f"scene.params.pillars_file={path}"])
    (line,) = exc.value.lines
    assert line.startswith("scene.params.pillars_file: ") and fragment in line


def test_scene_builds_on_the_reference_layout(tmp_path):
    """``geometry: pillars, pillars_file: kunz2015_reference`` in the drainage config at 40 across
    (dx = 25 um, the 80 um throats 3.2 dx): the porous part is the file's, every fluid particle
    lies outside every pillar, and every throat's Eq. 29-30 entry pressure (depth 100 um) is
    below the config's dp = 1.86 kPa (all throats passable, the narrowest at 1750 Pa).  A
    config length or width that differs from the file's is one line naming it."""
    sim = Simulation(load_config(DRAINAGE, ["scene.params.geometry=pillars", "scene.params.pillars_file=kunz2015_reference",
                                            "scene.params.particles_across=40", "output.every=1000"]),
                     out_dir=tmp_path / "ref")
    sc = sim.scene
    mm = sc.micromodel()
    ref = load_layout(resolve_layout("kunz2015_reference"))
    assert np.array_equal(mm.centres, ref.centres) and np.array_equal(mm.radii, ref.radii)
    p = sim.particles
    local = p.position[p.real_fluid_mask] - np.array([sc.params.inflow_length, 0.0])
    gap = np.hypot(local[:, None, 0] - mm.centres[None, :, 0], local[:, None, 1] - mm.centres[None, :, 1]) - mm.radii
    assert gap.min() > 0.0
    widths = sc.throat_segments()[:, 4]
    assert np.all(sc.entry_pressures(widths, 100e-6) < sc.params.dp)
    with pytest.raises(ConfigError) as exc:
        _sim(tmp_path, ["scene.params.geometry=pillars", "scene.params.pillars_file=kunz2015_reference"])
    (line,) = exc.value.lines
    assert line.startswith("scene.params.length: 0.001 m differs from the 0.0025 m of pillars_file")


# ---------------------------------------------------------------------------------------------
# the single-phase flux (Kunz Sect. 5)
# ---------------------------------------------------------------------------------------------
FLUX = ROOT / "configs" / "kunz2015" / "single_phase_flux.yaml"


def test_single_phase_fills_with_water_and_computes_no_interface(tmp_path):
    """``single_phase``: every fluid particle is water, the scene sets no surface tension, the plan
    has no colour field and no surface model, and ``volume_flux`` is the inflow channel's mean
    velocity times the width times the Hele-Shaw depth (the depth-averaged 2D velocity) after a
    few steps of the shipped config at 30 across, whose first steps the open planes' pressure-drive
    limit bounds.  Exact bookkeeping: no tolerance beyond round-off."""
    sim = Simulation(load_config(FLUX, ["scene.params.particles_across=30", "time.max_steps=3",
                                        "output.every=100000"]), out_dir=tmp_path / "flux")
    p = sim.particles
    assert np.all(p.phase[p.fluid_mask] == Phase.NONWETTING)
    assert sim.setup.sigma == 0.0 and sim.setup.contact_angle is None
    stages = " ".join(s.name for s in sim.plan)
    assert "colour" not in stages and not sim.selected("surface_tension")
    s = sim.run()
    # the open planes' drive 0.25 sqrt(h / a), a = dp / (rho L): without it the first step is the
    # viscous limit, 3e-4 s here, and the run stops at step 2 on the number-density bound
    L = float(np.linalg.norm(np.subtract(*[b.point for b in sim.scene.open_boundaries(sim)])))
    drive = 0.25 * math.sqrt(sim.h / (1860.0 / (1000.0 * L)))
    assert sim.dt_limits["open_plane_drive"] == pytest.approx(drive, rel=1e-12)
    assert s["steps"] == 3
    d = s["final_diagnostics"]
    assert "S_w" not in d and d["inflow_velocity"] > 0.0
    assert d["volume_flux"] == pytest.approx(d["inflow_velocity"] * 1.0e-3 * 100.0e-6, rel=1e-12)
    assert "invaded_above_entry_pressure" not in s["reference_errors"]


def test_single_phase_with_a_surface_model_is_one_line(tmp_path):
    with pytest.raises(ConfigError) as exc:
        Simulation(load_config(FLUX, ["scene.params.particles_across=30", "models.surface_tension=csf"]),
                   out_dir=tmp_path / "bad")
    assert len(exc.value.lines) == 1
    assert exc.value.lines[0].startswith("scene.params.single_phase:") and "surface_tension: csf" in exc.value.lines[0]


def _barrier(mask, x0, slits):
    """A 5-pixel-thick solid barrier across the image at columns x0..x0+4 with open slits (row0, row1)."""
    mask[:, x0:x0 + 5] = True
    for a, b in slits:
        mask[a:b, x0:x0 + 5] = False


def test_breakthrough_width_takes_the_widest_path_and_its_narrowest_throat():
    """Barriers across a 100-pixel channel (pixel 1 um, open ends): parallel slits of 12 and 25 px
    in the first barrier, then one 18 px slit: the widest path passes 25 then 18, so b* = 18 um;
    with the second slit at 30 px the first barrier's 25 decides; with no slit in the second
    barrier nothing crosses (0).  The inscribed-disk radius on the pixel centres resolves a slit
    of w pixels to half a pixel (b* = 2 r + 1/2 px: w + 1/2 for odd w, w - 1/2 for even w)."""
    from porescale.micromodel.percolation import mask_breakthrough_width

    m = np.zeros((100, 300), dtype=bool)
    _barrier(m, 80, [(10, 22), (60, 85)])
    _barrier(m, 200, [(40, 58)])
    assert mask_breakthrough_width(m, 1e-6) == pytest.approx(17.5e-6, abs=1e-12)
    m2 = np.zeros((100, 300), dtype=bool)
    _barrier(m2, 80, [(10, 22), (60, 85)])
    _barrier(m2, 200, [(30, 60)])
    assert mask_breakthrough_width(m2, 1e-6) == pytest.approx(25.5e-6, abs=1e-12)
    m3 = np.zeros((100, 300), dtype=bool)
    _barrier(m3, 80, [(10, 22), (60, 85)])
    _barrier(m3, 200, [])
    assert mask_breakthrough_width(m3, 1e-6) == 0.0
    assert mask_breakthrough_width(np.zeros((40, 60), dtype=bool), 1e-6) == pytest.approx(39.5e-6)


def test_reference_layout_breaks_through_between_the_papers_two_lowest_drives(reference):
    """The easiest path through ``kunz2015_reference`` (2.5 um pixels) is held by an 80 um throat
    (one pixel of tolerance: the image resolves the exact 80 um gap to about a pixel), so its
    Eq. 29-30 entry pressure sigma cos(theta0) (2/b + 2/a) (sigma 0.055 N/m, 45 deg, depth a =
    100 um) is ~1750 Pa: between Kunz's 1.678 kPa run, which stopped at a barrier, and his
    1.86 kPa run, which broke through (Sect. 4.2.2)."""
    b = reference.breakthrough_width(REF_PIXEL)
    assert abs(b - 80e-6) <= REF_PIXEL
    p_e = 0.055 * math.cos(math.radians(45.0)) * (2.0 / b + 2.0 / 100e-6)
    assert 1678.0 < p_e < 1860.0
