"""Boundary and dimension-reduction checks: coarse channel flows with analytic answers.

* **wall channel** (boundaries with ``handles_walls = True``, and Hele-Shaw-like drag terms):
  the Kunz Table 1 duct, b = 160 um between walls, a = 100 um, 20 particles across, periodic,
  body-force driven to 8 relaxation times (``configs/kunz2015/duct_permeability.yaml`` at half
  resolution): the permeability must match the reduced model (2D Stokes + Hele-Shaw drag,
  ``porescale.references.duct.kappa_reduced``).  Measured with ``morris_wall`` + ``hele_shaw``:
  +0.89 % (kappa), 1.2 % (profile, relative L2); bounds 2 % (the Table 1 target) and 3 %.  A wall
  that slips (Morris clamp 1.5: +4.8 %) or a drag off by a factor 2 fails.
* **open channel** (other boundaries, e.g. pressure inlets/outlets): Kunz Sect. 4.1.1 Poiseuille
  flow between plates with the plugin as the open boundary next to the first wall plugin, 16
  particles across, to t* = 1.66: mean velocity error against the transient series 1.04 %,
  pointwise pressure error 1.5 % of dp (measured with ``mirrored_dirichlet``); bounds 2 % and 3 %.

A plugin can choose its case with the class attribute ``conformance_case`` (``"wall_channel"``,
``"open_channel"``, or ``None`` to skip with a reason).  A dimension-reduction term is probed on
the duct state with a non-zero velocity: if it adds no acceleration and no implicit damping there
(e.g. ``vertical_curvature``, which only offsets the interface curvature), it is checked to leave
single-phase channel flow unchanged; otherwise it must reproduce the reduced duct model with the
depth ``params.depth`` (a drag term without a ``depth`` parameter is skipped with the reason).
"""

from __future__ import annotations

import copy

import numpy as np

from porescale.testing import _runs

DUCT = {
    "scene": {"name": "duct_permeability",
              "params": {"width": 160.0e-6, "depth": 100.0e-6, "dp": -10.0, "particles_across": 20,
                         "wall_layers": 5}},
    "resolution": {"h_over_dx": 2.1},
    "models": {"kernel": "wendland_c2", "correction": "bonet_lok", "scheme": "df",
               "pressure_solver": "pyamg_bicgstab", "boundaries": ["morris_wall"], "shifting": "xu2009",
               "dimension_reduction": ["hele_shaw"], "params": {"pyamg_bicgstab": {"tol": 1.0e-6}}},
    "time": {"t_end": 5.0e-3},
    "output": {"every": 100000},
}
POISEUILLE = {
    "scene": {"name": "poiseuille", "params": {"D": 160.0e-6, "dp": 9.964, "particles_across": 16}},
    "resolution": {"h_over_dx": 2.1},
    "models": {"kernel": "wendland_c2", "correction": "bonet_lok", "scheme": "df",
               "pressure_solver": "pyamg_bicgstab", "boundaries": ["morris_wall", "mirrored_dirichlet"],
               "params": {"pyamg_bicgstab": {"tol": 1.0e-8}}},
    "time": {"t_end": 0.004},
    "output": {"every": 100000},
}
KAPPA_TOL, PROFILE_TOL = 0.02, 0.03
VELOCITY_TOL, PRESSURE_TOL = 0.02, 0.03


def _skip(reason: str):
    import pytest

    pytest.skip(reason)


def _check_duct(raw, registry, who: str) -> None:
    s = _runs.run(raw, registry)
    e = s["reference_errors"]
    assert e["kappa_rel_error"] < KAPPA_TOL, (f"{who}: duct permeability {e['kappa_sim']:.4e} m^2 is "
                                              f"{100 * e['kappa_rel_error']:.2f} % from the reduced model "
                                              f"{e['kappa_reduced']:.4e} (bound {100 * KAPPA_TOL:g} %)")
    assert e["profile_rel_l2_error"] < PROFILE_TOL, (f"{who}: velocity profile error {e['profile_rel_l2_error']:.3g}"
                                                     f" (bound {PROFILE_TOL:g})")


def check_channel_flow(cls) -> None:
    """A boundary plugin in its channel case (module docstring: wall channel or open channel)."""
    reg = _runs.registry_with(cls)
    case = getattr(cls, "conformance_case", "wall_channel" if getattr(cls, "handles_walls", False) else "open_channel")
    if case is None:
        _skip(f"{cls.name} declares conformance_case = None (no channel case applies)")
    if case == "wall_channel":
        raw = copy.deepcopy(DUCT)
        raw["models"]["boundaries"] = [cls.name]
        _check_duct(raw, reg, cls.name)
        return
    assert case == "open_channel", f"{cls.name}: unknown conformance_case {case!r}"
    walls = [e.name for e in reg.entries("boundary") if getattr(e.cls, "handles_walls", False)]
    if not walls:
        _skip("no wall boundary plugin is registered (the open-channel case needs one)")
    raw = copy.deepcopy(POISEUILLE)
    raw["models"]["boundaries"] = ["morris_wall" if "morris_wall" in walls else walls[0], cls.name]
    s = _runs.run(raw, reg)
    e = s["reference_errors"]
    assert e["velocity_error_mean"] < VELOCITY_TOL, (f"{cls.name}: Poiseuille mean velocity error "
                                                     f"{e['velocity_error_mean']:.3g} (bound {VELOCITY_TOL:g})")
    assert e["pressure_error_max"] < PRESSURE_TOL, (f"{cls.name}: Poiseuille pressure error "
                                                    f"{e['pressure_error_max']:.3g} of dp (bound {PRESSURE_TOL:g})")


def _acts_on_flow(cls, reg) -> bool:
    raw = copy.deepcopy(DUCT)
    # the duct scene needs hele_shaw whenever it has a depth; the probe applies only cls's methods
    others = ["hele_shaw"] if cls.name != "hele_shaw" and "hele_shaw" in reg.names("dimension_reduction") else []
    raw["models"]["dimension_reduction"] = others + [cls.name]
    sim = _runs.simulation(raw, reg)
    sim.update_pairs()
    p = sim.particles
    p.velocity[p.real_fluid_mask] = (1.0e-3, 2.0e-4)
    term = next((m for m in sim.model_lists.get("dimension_reduction", []) if m.name == cls.name), None)
    if term is None:  # left out by the engine: the single-phase duct lacks what it needs (scene_needs)
        return False
    acc = np.zeros((p.count, 2))
    term.add_acceleration(sim, acc)
    damp = term.implicit_damping(sim)
    off = term.curvature_offset(sim)
    assert np.all(np.isfinite(acc)) and np.isfinite(off), f"{cls.name}: non-finite acceleration or curvature offset"
    return bool(np.any(acc != 0.0) or (damp is not None and np.any(np.asarray(damp) != 0.0)))


def check_dimension_reduction_channel(cls) -> None:
    """A dimension-reduction term on the Table 1 duct (module docstring): a drag term reproduces
    the reduced model with its own depth; a term that adds nothing to single-phase flow leaves the
    Hele-Shaw duct answer within the same bounds when added next to ``hele_shaw``."""
    reg = _runs.registry_with(cls)
    raw = copy.deepcopy(DUCT)
    if _acts_on_flow(cls, reg):
        depth = getattr(cls(None).params, "depth", None)
        if depth is None:
            _skip(f"{cls.name} acts on the flow but has no params.depth: the reduced duct model does not apply")
        raw["scene"]["params"]["depth"] = float(depth)
        raw["models"]["dimension_reduction"] = [cls.name]
        from porescale.errors import ConfigError

        try:
            _runs.simulation(raw, reg)
        except ConfigError as exc:
            _skip(f"the duct scene does not accept {cls.name} as its drag: {'; '.join(exc.lines)}")
    else:
        if "hele_shaw" not in reg.names("dimension_reduction"):
            _skip("hele_shaw is not registered (the neutral-term case runs next to it)")
        raw["models"]["dimension_reduction"] = ["hele_shaw", cls.name] if cls.name != "hele_shaw" else ["hele_shaw"]
    _check_duct(raw, reg, cls.name)


BOUNDARY_CHECKS = [check_channel_flow]
DIMENSION_REDUCTION_CHECKS = [check_dimension_reduction_channel]
