"""Boundary and dimension-reduction checks: coarse channel flows with analytic answers.

* **wall channel** (boundaries with ``capabilities.handles_walls``, and Hele-Shaw-like drag terms):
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

A boundary chooses its case with ``capabilities.conformance_case`` (``"wall_channel"``,
``"open_channel"``, ``"none"`` to skip with a reason; None: the wall channel when it
``handles_walls``, else the open channel).  A
dimension-reduction term is probed on the duct state with a non-zero velocity: if it adds no
acceleration and no implicit damping there (e.g. ``vertical_curvature``, which only offsets the
interface curvature), it is checked to leave single-phase channel flow unchanged; otherwise it must
reproduce the reduced duct model with its declared depth ``cell_depth()`` (a drag term that
declares none is skipped with the reason).

Partner models are taken from the registry by what they declare, never by name: the wall boundary
is the first registered boundary with ``capabilities.handles_walls`` (``morris_wall`` among the
built-ins), the plate drag of the duct (which needs one whenever it has a depth) the first
registered dimension-reduction term with ``capabilities.plate_drag`` (``hele_shaw``), at its own
``cell_depth()``.  The other models of the runs are the reference set of the configs below.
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
               "pressure_solver": "pyamg_bicgstab", "boundaries": [], "shifting": "xu2009",
               "dimension_reduction": [], "params": {"pyamg_bicgstab": {"tol": 1.0e-6}}},
    "time": {"t_end": 5.0e-3},
    "output": {"every": 100000},
}
POISEUILLE = {
    "scene": {"name": "poiseuille", "params": {"D": 160.0e-6, "dp": 9.964, "particles_across": 16}},
    "resolution": {"h_over_dx": 2.1},
    "models": {"kernel": "wendland_c2", "correction": "bonet_lok", "scheme": "df",
               "pressure_solver": "pyamg_bicgstab", "boundaries": [],
               "params": {"pyamg_bicgstab": {"tol": 1.0e-8}}},
    "time": {"t_end": 0.004},
    "output": {"every": 100000},
}
#: the ``capabilities.conformance_case`` of a boundary to which no channel case applies
NO_CHANNEL_CASE = "none"
KAPPA_TOL, PROFILE_TOL = 0.02, 0.03
VELOCITY_TOL, PRESSURE_TOL = 0.02, 0.03


def _skip(reason: str):
    import pytest

    pytest.skip(reason)


def _wall_boundary(reg):
    """The first registered boundary class with ``capabilities.handles_walls``, or None."""
    return next((e.cls for e in reg.entries("boundary") if e.cls.capabilities.handles_walls), None)


def _plate_drag(reg):
    """The first registered dimension-reduction class with ``capabilities.plate_drag``, or None."""
    return next((e.cls for e in reg.entries("dimension_reduction") if e.cls.capabilities.plate_drag), None)


def _duct(reg, boundary=None, terms=()) -> dict:
    """The duct config with ``boundary`` (default: the first wall boundary) and the plate drag of
    the registry first among the dimension-reduction ``terms`` (classes), at its ``cell_depth()``."""
    wall = boundary if boundary is not None else _wall_boundary(reg)
    if wall is None:
        _skip("no boundary plugin with capabilities.handles_walls is registered (the duct has walls)")
    drag = _plate_drag(reg)
    if drag is None:
        _skip("no dimension-reduction term with capabilities.plate_drag is registered (the duct's drag)")
    raw = copy.deepcopy(DUCT)
    raw["models"]["boundaries"] = [wall.name]
    raw["models"]["dimension_reduction"] = [drag.name] + [t.name for t in terms if t is not drag]
    raw["scene"]["params"]["depth"] = float(drag(None).cell_depth())
    return raw


def _check_duct(raw, registry, who: str) -> None:
    s = _runs.run(raw, registry)
    e = s["reference_errors"]
    assert e["kappa_rel_error"] < KAPPA_TOL, (f"{who}: duct permeability {e['kappa_sim']:.4e} m^2 is "
                                              f"{100 * e['kappa_rel_error']:.2f} % from the reduced model "
                                              f"{e['kappa_reduced']:.4e} (bound {100 * KAPPA_TOL:g} %)")
    assert e["profile_rel_l2_error"] < PROFILE_TOL, (f"{who}: velocity profile error {e['profile_rel_l2_error']:.3g}"
                                                     f" (bound {PROFILE_TOL:g})")


def check_channel_flow(cls) -> None:
    """A boundary plugin in its channel case (module docstring: wall channel or open channel);
    the partner wall boundary and plate drag are the registry's first with ``handles_walls`` and
    ``plate_drag``."""
    reg = _runs.registry_with(cls)
    caps = cls.capabilities
    case = caps.conformance_case or ("wall_channel" if caps.handles_walls else "open_channel")
    if case == NO_CHANNEL_CASE:
        _skip(f"{cls.name} declares conformance_case {NO_CHANNEL_CASE!r} (no channel case applies)")
    if case == "wall_channel":
        _check_duct(_duct(reg, boundary=cls), reg, cls.name)
        return
    assert case == "open_channel", f"{cls.name}: unknown conformance_case {case!r} (wall_channel, open_channel, none)"
    wall = _wall_boundary(reg)
    if wall is None:
        _skip("no wall boundary plugin is registered (the open-channel case needs one)")
    raw = copy.deepcopy(POISEUILLE)
    raw["models"]["boundaries"] = [wall.name, cls.name]
    s = _runs.run(raw, reg)
    e = s["reference_errors"]
    assert e["velocity_error_mean"] < VELOCITY_TOL, (f"{cls.name}: Poiseuille mean velocity error "
                                                     f"{e['velocity_error_mean']:.3g} (bound {VELOCITY_TOL:g})")
    assert e["pressure_error_max"] < PRESSURE_TOL, (f"{cls.name}: Poiseuille pressure error "
                                                    f"{e['pressure_error_max']:.3g} of dp (bound {PRESSURE_TOL:g})")


def _acts_on_flow(cls, reg) -> bool:
    # the duct scene needs a plate drag whenever it has a depth; the probe applies only cls's methods
    sim = _runs.simulation(_duct(reg, terms=(cls,)), reg)
    sim.update_pairs()
    p = sim.particles
    p.velocity[p.real_fluid_mask] = (1.0e-3, 2.0e-4)
    term = next((m for m in sim.selected("dimension_reduction") if type(m) is cls), None)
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
    the reduced model with its own ``cell_depth()``; a term that adds nothing to single-phase flow
    leaves the duct answer within the same bounds when added next to the registry's first
    ``plate_drag`` term (``hele_shaw`` among the built-ins)."""
    reg = _runs.registry_with(cls)
    if _acts_on_flow(cls, reg):
        depth = cls(None).cell_depth()
        if depth is None:
            _skip(f"{cls.name} acts on the flow but declares no cell_depth(): the reduced duct model does not apply")
        raw = _duct(reg)
        raw["scene"]["params"]["depth"] = float(depth)
        raw["models"]["dimension_reduction"] = [cls.name]
        from porescale.errors import ConfigError

        try:
            _runs.simulation(raw, reg)
        except ConfigError as exc:
            _skip(f"the duct scene does not accept {cls.name} as its drag: {'; '.join(exc.lines)}")
    else:
        raw = _duct(reg, terms=(cls,))
    _check_duct(raw, reg, cls.name)


BOUNDARY_CHECKS = [check_channel_flow]
DIMENSION_REDUCTION_CHECKS = [check_dimension_reduction_channel]
