"""Three third-party plugin packages written against the documented contract only
(``tests/example_plugins/``): a free-slip wall, a Darcy-Brinkman drag and a first-order
divergence-free scheme.  Each is a distribution as a third party would ship it (``pyproject.toml``
with its ``porescale`` entry point, the package with ``plugin.py``); here it is loaded from its
folder on ``sys.path`` and registered with ``build_registry(extra_plugins=[module])``.

What is checked: the packages import only modules of ``porescale.PUBLIC_API``; each passes the
conformance kit on its own class; each does its physics on a real scene against an analytic
reference (bounds in each test's docstring, from the values measured on 2026-12-19 plus margin).

The runs are tiny (100-900 particles); they use one numba thread (``_one_numba_thread``): on a
shared two-core machine the parallel loops' thread hand-offs cost more than the work (measured:
Taylor-Green 20 x 20, 20 steps, 7.5 s with two threads while another process ran, 0.21 s with one).
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import porescale
import porescale.testing
from porescale.config import load_config
from porescale.engine import Simulation
from porescale.registry import build_registry

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = Path(__file__).resolve().parent / "example_plugins"
DISTS = {"porescale-free-slip": "porescale_free_slip", "porescale-darcy-drag": "porescale_darcy_drag",
         "porescale-df-euler": "porescale_df_euler"}
POISEUILLE = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"
TAYLOR_GREEN = ROOT / "configs" / "validation" / "taylor_green.yaml"


def _entry_point_module(dist: str) -> str:
    """The module named by the distribution's ``[project.entry-points.porescale]`` (exactly one)."""
    meta = tomllib.loads((EXAMPLES / dist / "pyproject.toml").read_text())
    assert meta["project"]["name"] == dist
    eps = meta["project"]["entry-points"]["porescale"]
    assert len(eps) == 1, eps
    return next(iter(eps.values()))


def _load_plugins():
    """Each package folder on ``sys.path`` (as ``pip install`` would make it importable), then the
    module of its entry point."""
    mods = []
    for dist in DISTS:
        folder = str(EXAMPLES / dist)
        if folder not in sys.path:
            sys.path.insert(0, folder)
        mods.append(importlib.import_module(_entry_point_module(dist)))
    return mods


PLUGIN_MODULES = _load_plugins()
REGISTRY = build_registry(extra_plugins=PLUGIN_MODULES)
FreeSlipWall = PLUGIN_MODULES[0].FreeSlipWall
DarcyBrinkman = PLUGIN_MODULES[1].DarcyBrinkman
DFEuler = PLUGIN_MODULES[2].DFEuler


@pytest.fixture(scope="module", autouse=True)
def _one_numba_thread():
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def _run(config: Path, overrides: list[str], out: Path) -> tuple[Simulation, dict]:
    sim = Simulation(load_config(config, overrides + ["output.every=100000"], registry=REGISTRY), REGISTRY,
                     out_dir=out)
    return sim, sim.run()


# ---------------------------------------------------------------------------------------------
# the packages: layout, registration, imports
# ---------------------------------------------------------------------------------------------
def _non_public_imports(source: str) -> list[str]:
    """Every ``porescale...`` module that ``source`` imports and that is not in ``PUBLIC_API``
    (``from porescale import x`` counts as importing ``porescale.x`` when that is a module)."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
            if node.module.split(".")[0] == "porescale" and hasattr(importlib.import_module(node.module), "__path__"):
                # a package: ``from porescale.projection import core`` imports the module ``...core``
                names += [f"{node.module}.{a.name}" for a in node.names
                          if importlib.util.find_spec(f"{node.module}.{a.name}") is not None]
        else:
            continue
        bad += [n for n in names if n.split(".")[0] == "porescale" and n not in porescale.PUBLIC_API]
    return bad


def test_import_check_flags_internal_modules():
    """The checker of the next test can fail: internal modules are flagged, public ones not."""
    src = ("import porescale.registry\nfrom porescale.projection.core import PressureProjection\n"
           "from porescale import engine\nfrom porescale.projection import RowReplacement\n"
           "from porescale import Phase\nimport numpy\n")
    assert _non_public_imports(src) == ["porescale.registry", "porescale.projection.core", "porescale.engine"]


def test_packages_import_only_the_public_api():
    """Every ``.py`` file of the three packages imports only modules in ``porescale.PUBLIC_API``."""
    files = sorted(p for dist in DISTS for p in (EXAMPLES / dist).rglob("*.py"))
    assert len(files) >= 6
    for path in files:
        assert _non_public_imports(path.read_text()) == [], path


def test_packages_registered_through_their_entry_points():
    """Each distribution's entry point names ``<pkg>.plugin``, and the registry built from those
    modules holds each class under its name."""
    for dist, pkg in DISTS.items():
        assert _entry_point_module(dist) == f"{pkg}.plugin"
        assert (EXAMPLES / dist / pkg / "__init__.py").is_file()
    assert REGISTRY.get("boundary", "free_slip_wall") is FreeSlipWall
    assert REGISTRY.get("dimension_reduction", "darcy_brinkman") is DarcyBrinkman
    assert REGISTRY.get("scheme", "df_euler") is DFEuler


@porescale.testing.parametrize_with_checks([FreeSlipWall, DarcyBrinkman, DFEuler], registry=REGISTRY)
def test_conformance(plugin, check):
    """The kit's checks for each class: interface and defaults for all three.  The kit's wall
    channel is the no-slip Table 1 duct, which a free-slip wall cannot reproduce (measured: kappa
    8.318e-10 m^2, the pure Hele-Shaw a^2/12 within 0.2 %, 55 % above the no-slip reduced model), so
    ``free_slip_wall`` declares ``conformance_case = "none"`` (skipped with the reason); the kit's
    drag check needs a ``cell_depth()`` (a Hele-Shaw gap), which a porous-medium drag does not have
    (skipped with the reason); there are no scheme checks beyond the generic ones.  The physics of
    all three is checked by the tests below."""
    check(plugin)


# ---------------------------------------------------------------------------------------------
# free_slip_wall: plug flow in the Kunz Poiseuille channel
# ---------------------------------------------------------------------------------------------
def _channel(tmp_path, wall: str):
    sim, summary = _run(POISEUILLE, [f"models.boundaries=[{wall}, mirrored_dirichlet]",
                                     "scene.params.particles_across=10", "time.t_end=0.001", "output.times=[]"],
                        tmp_path / wall)
    P = sim.scene.params
    p = sim.particles
    f = p.real_fluid_mask
    u = p.velocity[f, 0]
    plug = P.dp / (P.rho * 3.0 * P.D) * sim.time  # u(t) = F t, F = dp / (rho L), L = 3 D
    return summary, u.mean() / plug, (u.max() - u.min()) / u.mean(), np.abs(p.velocity[f, 1]).max() / plug


def test_free_slip_wall_gives_plug_flow(tmp_path):
    """Kunz's Poiseuille channel (D = 160 um, L = 3D, dp = 9.964 Pa, from rest; 10 particles across,
    8 steps to t = 1 ms, the config's PPE tolerance 1e-8) with ``free_slip_wall`` and the
    ``mirrored_dirichlet`` inlet/outlet.  Without wall shear nothing resists the uniform pressure
    gradient and the viscous term of a uniform flow vanishes: the flow is a plug, u(t) = dp/(rho L) t
    everywhere, p = dp (1 - x/L).

    Measured over every fluid particle (open ends included): mean u / (F t) - 1 = -3.3e-7, spread
    (max - min) / mean = 7.5e-6, max |v| / (F t) = 6.4e-6, pressure error (the scene's,
    max |p - p_lin| / dp) = 1.5e-5.  Bounds 1e-3 each: the wall rows without the open-boundary ghosts
    in their average (a first version) gave a mean 0.5 % low, a spread of 6.7 %, v 6 % and a
    pressure error of 0.55 % at the corners, all caught.

    ``morris_wall`` in the same setting (no-slip) is clearly not a plug: spread 0.87 (bound > 0.3),
    mean 0.74 F t (bound < 0.9)."""
    summary, mean, spread, vmax = _channel(tmp_path, "free_slip_wall")
    assert abs(mean - 1.0) < 1e-3, mean
    assert spread < 1e-3, spread
    assert vmax < 1e-3, vmax
    assert summary["reference_errors"]["pressure_error_max"] < 1e-3, summary["reference_errors"]
    _, mean_ns, spread_ns, _ = _channel(tmp_path, "morris_wall")
    assert spread_ns > 0.3, spread_ns
    assert mean_ns < 0.9, mean_ns


def test_free_slip_walls_with_darcy_drag_give_uniform_darcy_flow(tmp_path):
    """Both plugins together in the periodic duct of Kunz Table 1 (``configs/kunz2015/
    duct_permeability.yaml``: b = 160 um, body force F = -dp / (rho l) = 187.5 m/s^2 along the
    walls, Xu shifting) with plates (``depth: null``, no Hele-Shaw term), ``free_slip_wall`` and
    ``darcy_brinkman`` at k = a^2 / 12 = 8.33e-10 m^2 (c = mu / (rho k) = 1200 1/s); 10 across,
    to t = 5 ms (c t = 6, 80 steps).  Without wall shear the flow is uniform Darcy flow from rest,
    u(t) = (F / c) (1 - exp(-c t)) = 0.1559 m/s at t_end.

    Measured: mean u / u(t) - 1 = -3.0e-4, spread (max - min) / mean = 6.5e-3 (1.7e-5 without
    shifting: the shifting's velocity correction near the walls), max |v| / u = 7.9e-5.  Bounds:
    mean 5e-3 (a 1 % error in k or c fails), spread 2e-2 (three times the measured; no-slip
    ``morris_wall`` in the same case: 0.87), max |v| 1e-3."""
    k = 100.0e-6 ** 2 / 12.0
    sim, _ = _run(ROOT / "configs" / "kunz2015" / "duct_permeability.yaml",
                  ["scene.params.depth=null", "scene.params.particles_across=10", "models.boundaries=[free_slip_wall]",
                   "models.dimension_reduction=[darcy_brinkman]", "models.params.hele_shaw=null",
                   "models.params.morris_wall=null", f"models.params.darcy_brinkman.permeability={k!r}"], tmp_path)
    p = sim.particles
    f = p.real_fluid_mask
    u = p.velocity[f, 0]
    c = sim.scene.params.mu / (sim.scene.params.rho * k)
    expected = sim.setup.gravity[0] / c * (1.0 - math.exp(-c * sim.time))
    assert abs(u.mean() / expected - 1.0) < 5e-3, (u.mean(), expected)
    assert (u.max() - u.min()) / u.mean() < 2e-2, (u.min(), u.max())
    assert np.abs(p.velocity[f, 1]).max() < 1e-3 * expected


# ---------------------------------------------------------------------------------------------
# darcy_brinkman and df_euler: the Taylor-Green vortex
# ---------------------------------------------------------------------------------------------
LAMBDA = 8.0 * math.pi ** 2 / 100.0  # viscous decay rate of max |v| at Re = 100 [1/s]
TG = ["scene.params.particles_per_side=20", "time.t_end=1.0", "time.dt=0.01"]


def _max_speed(tmp_path, name: str, extra: list[str], steps: int = 100) -> tuple[float, dict]:
    sim, summary = _run(TAYLOR_GREEN, TG + extra, tmp_path / name)
    assert summary["steps"] == steps and abs(sim.time - 1.0) < 1e-12
    return summary["final_diagnostics"]["max_speed"], summary["final_diagnostics"]


def test_darcy_brinkman_taylor_green_decay(tmp_path):
    """The Taylor-Green vortex of ``configs/validation/taylor_green.yaml`` (dfdi, Xu shifting,
    Re = 100) at 20 x 20, dt = 0.01, 100 steps to t = 1, with ``darcy_brinkman`` at
    k = mu / (rho lambda) = 0.01267 m^2, so the drag rate c = mu / (rho k) equals the viscous rate
    lambda = 8 pi^2 / Re = 0.790 1/s.  A uniform linear drag commutes with the incompressible
    dynamics of this solution: max |v| = U exp(-(lambda + c) t), 0.2062 at t = 1 (0.4540 without).

    Measured (max |v| against its reference): without the drag +0.91 % (the coarse resolution's
    own decay error), with it +2.56 %; their ratio against exp(-c t): +1.64 %.  The excess is the
    O(c dt) error of a drag that the predictor damps while the projection's pressure step is not
    damped (the same documented for ``hele_shaw``, MODELS-REFERENCE 11.1): the same ratio from the
    mode amplitudes (sum v . e / sum e . e) is +2.5 % at dt = 0.01, +0.9 % at 0.005, +0.5 % at
    0.0025 (first order); with negligible pressure (U = 0.01, Re = 1) it is +0.6 % (the backward
    Euler drag alone: N (c dt)^2 / 2 = +0.31 %).  Bounds: the ratio within 4 % of exp(-c t)
    (1.6 x the larger of the two measures of the splitting error, 2.5 %); the drag run within
    |no-drag error| + 4 %.  A 10 % error in c moves the ratio by 7.6 %, a missing drag by 120 %."""
    k = 1.0e-2 / LAMBDA  # mu = rho nu = 1 * U L / Re = 0.01 Pa s
    free, _ = _max_speed(tmp_path, "free", [])
    damped, diag = _max_speed(tmp_path, "darcy", ["models.dimension_reduction=[darcy_brinkman]",
                                                  f"models.params.darcy_brinkman.permeability={k!r}"])
    assert diag["darcy_rate_max"] == pytest.approx(LAMBDA, rel=1e-12)
    err_free = free / math.exp(-LAMBDA) - 1.0
    err_damped = damped / math.exp(-2.0 * LAMBDA) - 1.0
    ratio_err = (damped / free) / math.exp(-LAMBDA) - 1.0
    assert abs(ratio_err) < 0.04, (ratio_err, err_free, err_damped)
    assert abs(err_damped) < abs(err_free) + 0.04, (err_damped, err_free)


DF = ["models.params.dfdi=null", "models.params.pyamg_bicgstab.tol=1.0e-8"]


def test_df_euler_matches_builtin_df_with_end_velocity_drift(tmp_path):
    """``df_euler`` is the built-in ``df`` with ``position_update: end_velocity``, rebuilt from the
    public predictor and projection: on the Taylor-Green vortex (20 x 20, Re = 100, Xu shifting,
    dt = 0.01 to t = 1, PPE tolerance 1e-8) the two give the same final max |v| and L1 error.
    Measured: relative differences 5e-11 - 5e-10 in both (pyamg's randomised setup changes the
    solutions within the tolerance); bound 1e-7.  The trapezoidal drift of ``df`` differs by 1.0 %
    in max |v| (next test)."""
    mine, d_mine = _max_speed(tmp_path, "df_euler", DF + ["models.scheme=df_euler"])
    ref, d_ref = _max_speed(tmp_path, "df", DF + ["models.scheme=df", "models.params.df.position_update=end_velocity"])
    assert mine == pytest.approx(ref, rel=1e-7)
    assert d_mine["velocity_l1_error"] == pytest.approx(d_ref["velocity_l1_error"], rel=1e-7)


def test_df_euler_taylor_green_decay_converges_in_time(tmp_path):
    """``df_euler`` on the Taylor-Green vortex (20 x 20, Re = 100, Xu shifting, t = 1; the
    reference max |v| = exp(-8 pi^2 t / Re) = 0.4540).

    Measured at dt = 0.01: decay error 3.7 % (max |v| low), L1 velocity error 5.1 % (the built-in
    ``df`` with its trapezoidal drift: 2.6 % and 5.2 %); at dt = 0.005: 0.49 % and 1.7 %.  The time
    error is first order for both schemes (the Euler predictor and the projection splitting dominate
    the drift's order): the change of max |v| per halving of dt, 0.02 -> 0.01 -> 0.005 -> 0.0025, is
    2.7 %, 1.4 %, 0.83 % of the reference for ``df_euler`` (ratios 1.9, 1.7) and 2.8 %, 1.2 %,
    0.76 % for ``df``; at dt <= 0.0025 the +1.3-1.7 % spatial error of 20 x 20 remains.
    Bounds: at dt = 0.01 decay error < 5 % and L1 < 7 %; halving dt shrinks the L1 error below 0.6
    of its value (measured 0.33; first order alone gives 0.5 with the spatial floor on top, so a
    drift with an error that does not vanish with dt fails) and the decay error too."""
    e1, d1 = _max_speed(tmp_path, "dt1", DF + ["models.scheme=df_euler"])
    e2, d2 = _max_speed(tmp_path, "dt2", DF + ["models.scheme=df_euler", "time.dt=0.005"], steps=200)
    assert d1["decay_error"] < 0.05, d1
    assert d1["velocity_l1_error"] < 0.07, d1
    assert d2["velocity_l1_error"] < 0.6 * d1["velocity_l1_error"], (d1, d2)
    assert d2["decay_error"] < d1["decay_error"], (d1, d2)
