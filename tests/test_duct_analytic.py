"""Analytic duct references (Kunz et al. 2015, Sect. 4.2.1, Eq. 25-30, Table 1) and the
dimension-reduction plugins.  Fast: no simulation."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from porescale.references import duct
from porescale.particles import ParticleSet, Phase
from porescale.registry import get_registry

A = 100e-6  # Kunz: micromodel depth


@pytest.mark.parametrize("b, a, printed", [(80e-6, A, 2.748e-10), (160e-6, A, 5.093e-10), (500e-6, A, 7.283e-10)])
def test_tuller_or_reproduces_table1_kappa_duct(b, a, printed):
    # Eq. 26 with 1000 terms, as in the paper; printed to 4 digits
    assert duct.kappa_duct(b, a, 1000) == pytest.approx(printed, rel=1e-3)
    # the literal form (a = height in the a^2 prefactor, even when a > b) gives the same number
    assert duct.kappa_duct_as_printed(b, a, 1000) == pytest.approx(duct.kappa_duct(b, a, 1000), rel=1e-12)


def test_kappa_duct_symmetric_and_plate_limits():
    b = 160e-6
    assert duct.kappa_duct(b, 3 * b) == pytest.approx(duct.kappa_duct(3 * b, b), rel=1e-12)
    assert duct.kappa_duct(b, math.inf) == pytest.approx(b * b / 12, rel=1e-15)
    # approaches the plate value as the aspect ratio grows (deficit ~ 0.63 b/a)
    k = duct.kappa_duct(b, 100 * b)
    assert 1 - k / (b * b / 12) == pytest.approx(0.630 / 100, rel=0.01)
    # square duct: kappa = 0.0351 a^2 (classical 0.4217 a^2/12)
    assert duct.kappa_duct(b, b) / (b * b) == pytest.approx(0.035144, rel=1e-4)


def test_mean_velocity_is_kappa_times_gradient():
    b, a, mu, dpdx = 160e-6, A, 1e-3, -10 / (160e-6 / 3)
    assert duct.tuller_or_mean_velocity(b, a, mu, dpdx) == pytest.approx(duct.kappa_duct(b, a) * -dpdx / mu)


def test_reduced_model_limits():
    b = 160e-6
    # no drag: plates
    assert duct.kappa_reduced(b, None) == pytest.approx(b * b / 12, rel=1e-15)
    assert duct.kappa_reduced(b, math.inf) == pytest.approx(b * b / 12, rel=1e-15)
    assert duct.kappa_reduced(b, 1e3 * b) == pytest.approx(b * b / 12, rel=1e-5)
    # very deep: 1 - tanh(x)/x ~ x^2/3 - 2x^4/15 continues smoothly across the series switch
    assert duct.kappa_reduced(b, 1.0) == pytest.approx(b * b / 12 * (1 - 0.4 * 3 * b * b), rel=1e-9)
    # very wide: Hele-Shaw / Darcy value a^2/12
    assert duct.kappa_reduced(math.inf, A) == pytest.approx(A * A / 12)
    assert duct.kappa_reduced(1.0, A) == pytest.approx(A * A / 12, rel=1e-3)
    # reduced model above the 3D duct for every Table 1 row (it has no side-wall boundary layer in z)
    for row in duct.table1():
        if math.isfinite(row.height):
            assert row.kappa_reduced > row.kappa_duct


def test_reduced_values_match_paper_simulations():
    # Kunz's kappa_sim (rows with drag) is the reduced model to <= 0.25 %: the paper solved it well
    for row in duct.table1()[:3]:
        assert abs(row.sim_vs_reduced) < 2.5e-3
    # the plate row is 2.9 % below b^2/12 (see docs/models.md)
    assert duct.table1()[3].sim_vs_reduced == pytest.approx(-0.0292, abs=5e-4)


@pytest.mark.parametrize("a", [A, None])
def test_reduced_profile_solves_its_ode(a):
    b, mu, dpdx = 160e-6, 1e-3, -1.875e5
    y = np.linspace(-b / 2, b / 2, 4001)
    u = duct.reduced_velocity_profile(y, b, a, mu, dpdx)
    hy = y[1] - y[0]
    upp = (u[2:] - 2 * u[1:-1] + u[:-2]) / hy ** 2
    drag = 0.0 if a is None else 12 * mu / a ** 2
    resid = mu * upp - drag * u[1:-1] - dpdx
    assert np.max(np.abs(resid)) < 1e-5 * abs(dpdx)
    assert u[0] == pytest.approx(0.0, abs=1e-15) and u[-1] == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(u, u[::-1])
    # its mean (trapezoid) is kappa_reduced (-dp/dx)/mu
    mean = np.sum(0.5 * (u[1:] + u[:-1])) * hy / b
    assert mean == pytest.approx(duct.reduced_mean_velocity(b, a, mu, dpdx), rel=1e-6)


@pytest.mark.parametrize("a", [A, None])
def test_reduced_transient(a):
    b, mu, rho, dpdx = 160e-6, 1e-3, 1000.0, -1.875e5
    u_s = duct.reduced_mean_velocity(b, a, mu, dpdx)
    assert duct.reduced_mean_velocity_transient(0.0, b, a, mu, rho, dpdx)[0] == pytest.approx(0.0, abs=2e-6 * u_s)
    # initially the fluid accelerates freely: d u_mean / dt = -dp/dx / rho
    t = 1e-8
    assert duct.reduced_mean_velocity_transient(t, b, a, mu, rho, dpdx)[0] == pytest.approx(-dpdx / rho * t, rel=0.02)
    T = duct.time_to_steady(b, a, mu / rho, 1e-3)
    assert abs(duct.reduced_mean_velocity_transient(T, b, a, mu, rho, dpdx)[0] / u_s - 1) < 1e-3


def _sim_with(ps):
    return SimpleNamespace(particles=ps, step_count=0, time=0.0)


def _particles():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]) * 1e-6
    phase = np.array([Phase.WETTING, Phase.NONWETTING, Phase.SOLID, Phase.NONWETTING], dtype=np.int8)
    ps = ParticleSet.from_arrays(pos, phase, 1e-12, {0: 1000.0, 1: 1850.0, 2: 1000.0}, {0: 1e-3, 1: 4.7e-3, 2: 1e-3})
    ps.ghost_of[3] = 1  # a mirrored ghost
    ps.velocity[:] = [[1.0, -2.0], [0.5, 0.25], [3.0, 3.0], [0.5, 0.25]]
    return ps


def test_hele_shaw_implicit_and_explicit_agree():
    reg = get_registry()
    ps = _particles()
    sim = _sim_with(ps)
    implicit = reg.create("dimension_reduction", "hele_shaw", {"depth": A, "implicit": True})
    explicit = reg.create("dimension_reduction", "hele_shaw", {"depth": A, "implicit": False})
    c = implicit.implicit_damping(sim)
    expected = np.array([12 * 1e-3 / (1000 * A * A), 12 * 4.7e-3 / (1850 * A * A), 0.0, 0.0])
    assert np.allclose(c, expected, rtol=1e-14)
    assert c[0] == pytest.approx(1200.0)  # water, a = 100 um (MODELS-REFERENCE 11.1)
    assert c[1] == pytest.approx(3048.6, rel=1e-4)
    acc = np.zeros((4, 2))
    implicit.add_acceleration(sim, acc)
    assert np.all(acc == 0.0)
    assert explicit.implicit_damping(sim) is None
    explicit.add_acceleration(sim, acc)
    assert np.allclose(acc, -c[:, None] * ps.velocity, rtol=1e-14)
    assert acc[2].tolist() == [0.0, 0.0] and acc[3].tolist() == [0.0, 0.0]
    # the implicit predictor (v + dt acc)/(1 + dt c) and explicit Euler agree to O(dt^2)
    dt = 1e-7
    v = ps.velocity
    v_imp = v / (1 + dt * c)[:, None]
    v_exp = v + dt * acc
    assert np.max(np.abs(v_imp - v_exp)) <= np.max((dt * c) ** 2) * np.max(np.abs(v)) * 1.01
    # explicit limit 1/c_max, half the stability bound 2/c (the suite's duct fails at 2/c); none for the implicit one
    assert explicit.max_dt(sim)["hele_shaw_explicit"] == pytest.approx(1 / c.max())
    assert implicit.max_dt(sim) == {}
    # 'auto' (the default): explicit while c_max dt <= 0.5, implicit beyond
    auto = reg.create("dimension_reduction", "hele_shaw", {"depth": A})
    sim.dt = 0.4 / c.max()
    assert auto.implicit_damping(sim) is None
    sim.dt = 0.6 / c.max()
    assert np.allclose(auto.implicit_damping(sim), c, rtol=1e-14)
    assert auto.max_dt(sim) == {}


def test_vertical_curvature_paper_value():
    reg = get_registry()
    vc = reg.create("dimension_reduction", "vertical_curvature", {"depth": 100e-6, "theta0_deg": 45.0,
                                                                  "treatment": "force"})
    k = vc.curvature_offset(None)
    assert k == pytest.approx(2 * math.cos(math.pi / 4) / 100e-6)
    assert k == pytest.approx(778.0 / 0.055, rel=1e-3)  # Kunz Eq. 30: 778 Pa for sigma = 0.055 N/m
    assert vc.pressure_jump(0.055) == pytest.approx(777.8, abs=0.05)
    # the default treatment carries the same jump as a pressure offset of the non-wetting phase
    # instead of a curvature offset
    po = reg.create("dimension_reduction", "vertical_curvature", {"depth": 100e-6, "theta0_deg": 45.0})
    assert po.curvature_offset(None) == 0.0
    assert po.phase_pressure_offsets(0.055) == {1: pytest.approx(vc.pressure_jump(0.055), rel=1e-15)}
    assert reg.create("dimension_reduction", "vertical_curvature",
                      {"theta0_deg": 90.0, "treatment": "force"}).curvature_offset(None) == \
        pytest.approx(0.0, abs=1e-9)
    # neither plugin touches the other's channel
    hs = reg.create("dimension_reduction", "hele_shaw")
    assert hs.curvature_offset(None) == 0.0 and vc.implicit_damping(None) is None


def test_duct_scene_wall_distance():
    reg = get_registry()
    scene = reg.create("scene", "duct_permeability", {"width": 160e-6})
    pts = np.array([[0.0, 2e-6], [1e-5, 150e-6], [0.0, -3e-6], [0.0, 163e-6], [0.0, 80e-6 - 1e-9]])
    d, n = scene.wall_distance(pts)
    assert np.allclose(d, [2e-6, 10e-6, -3e-6, -3e-6, 80e-6 - 1e-9])
    assert np.allclose(n, [[0, 1], [0, -1], [0, 1], [0, -1], [0, 1]])
    assert scene.length == pytest.approx(160e-6 / 3)
    assert scene.body_force == pytest.approx(10 / (1000 * 160e-6 / 3))


def test_duct_scene_rejects_inconsistent_depth(tmp_path):
    from pathlib import Path

    import yaml

    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.errors import ConfigError

    cfg = Path(__file__).resolve().parents[1] / "configs" / "kunz2015" / "duct_permeability.yaml"
    small = ["scene.params.particles_across=10"]
    with pytest.raises(ConfigError, match="differs"):
        Simulation(load_config(cfg, small + ["models.params.hele_shaw.depth=50e-6"]), out_dir=tmp_path)
    with pytest.raises(ConfigError, match="plates"):
        Simulation(load_config(cfg, small + ["scene.params.depth=null"]), out_dir=tmp_path)
    raw = yaml.safe_load(cfg.read_text())
    raw["models"]["dimension_reduction"] = []
    del raw["models"]["params"]["hele_shaw"]
    with pytest.raises(ConfigError, match="needs models.dimension_reduction"):
        Simulation(load_config(raw=raw, overrides=small), out_dir=tmp_path)
    with pytest.raises(ConfigError, match="whole spacings"):
        Simulation(load_config(cfg, ["resolution.dx=3e-6"]), out_dir=tmp_path)
