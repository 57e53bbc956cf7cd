"""Taylor-Green vortex with the reference scheme of the config (dfdi: density-invariant
correction + divergence-free projection, pressure-increment projection with weight 0.9, AB2
viscous predictor) and Xu (2009) shifting, to t = 2.

Reference: max |v| = U exp(-8 pi^2 t / Re) in the periodic unit box (Re = 100, 50 x 50,
dt = 0.005, 400 steps).  Measured with this config (2026-12-14, six runs): decay error
0.40-0.51 %, L1 velocity error 0.58-0.64 % (PySPH 1.0b2's ISPH with shifting on the same case,
the same day: 0.57 % and 4.8 %; docs/performance.md).  The decay error moves between runs by
~0.1 point (pyamg's randomised spectral-radius estimate changes the PPE solutions at the 1e-2
tolerance, and the particle paths follow).  Bounds 1 % and 1 %: twice the largest measured
value; the former df config gave 1.6 % / 1.7 %, and without shifting the decay error is 28 % at
t = 0.5, so the test can fail.
"""

from pathlib import Path

from porescale.config import load_config
from porescale.engine import Simulation

CFG = Path(__file__).resolve().parents[1] / "configs" / "validation" / "taylor_green.yaml"


def test_taylor_green_to_t2(tmp_path):
    r = load_config(CFG, ["output.every=400"])
    summary = Simulation(r, out_dir=tmp_path).run()
    err = summary["reference_errors"]
    assert summary["steps"] == 400
    assert err["decay_error"] < 0.01
    assert err["velocity_l1_error"] < 0.01


def _max_speed_error(tmp_path, viscous_time, dt):
    import math

    sets = ["scene.params.particles_per_side=20", "scene.params.Re=10", "models.shifting=null",
            "time.t_end=0.1", f"time.dt={dt}", "output.every=1000", "models.scheme=dfdi",
            "models.params.dfdi.projection=incremental", f"models.params.dfdi.viscous_time={viscous_time}"]
    summary = Simulation(load_config(CFG, sets), out_dir=tmp_path / f"{viscous_time}{dt}").run()
    exact = math.exp(-8 * math.pi ** 2 * summary["time"] / 10.0)
    return summary["final_diagnostics"]["max_speed"] / exact - 1.0


def test_viscous_time_integration_orders(tmp_path):
    """Time order of the viscous predictor on a viscosity-dominated Taylor-Green vortex (Re = 10,
    20 x 20, dfdi with the incremental projection, no shifting, to t = 0.1; velocity decay rate
    lambda = 8 pi^2 / Re = 7.9).

    Explicit Euler loses (lambda dt)^2 / 2 a step, a relative max-speed error of about
    -lambda^2 t dt / 2 = -3.1 dt (-1.6 % at dt = 0.005); halving dt halves it, so the difference
    e(dt) - e(dt/2) ~ -0.78 % is Euler's time error (the spatial error, +3 % at this resolution,
    is the same at both dt and cancels).  Second-order Adams-Bashforth leaves ~ (5/12) lambda^3 t
    dt^2 ~ 5e-4.  Measured (2026-12-14): Euler -0.79 % then -0.40 % for dt = 0.005 -> 0.0025 ->
    0.00125; AB2 -0.087 % then -0.044 % (a first-order remainder from the projection, 9x smaller;
    the same runs with models.params.dfdi.projection=standard leave -0.29 %).  Bounds: Euler's difference within a factor 1.5 of
    the prediction, AB2's below a quarter of Euler's.
    """
    dt = 0.005
    e_euler = [_max_speed_error(tmp_path, "euler", d) for d in (dt, dt / 2)]
    e_ab2 = [_max_speed_error(tmp_path, "ab2", d) for d in (dt, dt / 2)]
    d_euler = e_euler[0] - e_euler[1]
    d_ab2 = e_ab2[0] - e_ab2[1]
    predicted = -(8 * 3.141592653589793 ** 2 / 10) ** 2 * 0.1 * (dt / 2) / 2
    assert predicted / 1.5 > d_euler > predicted * 1.5, (d_euler, predicted)
    assert abs(d_ab2) < 0.25 * abs(d_euler), (d_ab2, d_euler)


def test_taylor_green_error_metrics_match_their_definition():
    """The compiled one-pass metrics equal the numpy definitions (docstring of the scene)."""
    import numpy as np

    from porescale.builtin.scenes.basic import _taylor_green_errors

    rng = np.random.default_rng(5)
    x = rng.uniform(0, 1, size=(300, 2))
    v = rng.normal(size=(300, 2))
    k, a = 2 * np.pi, 0.7
    ve = np.column_stack([-a * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]), a * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])])
    vmax, num, den = _taylor_green_errors(x, v, k, a)
    assert vmax == np.max(np.linalg.norm(v, axis=1))
    np.testing.assert_allclose(num / den, np.sum(np.linalg.norm(v - ve, axis=1)) / np.sum(np.linalg.norm(ve, axis=1)),
                               rtol=1e-13)
