"""Surface-tension checks, written against the two-phase contract before two-phase exists.

The contract (see ``porescale.interfaces.SurfaceTensionBase``): a model adds its acceleration
into ``acc`` (shape (n, 2)) in ``add_acceleration(sim, acc)``.  Scenes (parameters of these
checks, module constants): ``FLAT_SCENE`` = ``flat_interface`` (a straight interface between two
fluids at rest) and ``DROP_SCENE`` = ``static_drop`` (a circular drop at rest; its
``reference_errors`` include one of ``LAPLACE_METRICS``: the relative error of the pressure jump
against the Young-Laplace value sigma / R).  The surface tension coefficient is the scene's,
``sim.setup.sigma`` (the contract's only source of sigma).

Declared by the model in ``capabilities`` (``porescale.interfaces.Capabilities``):

* ``laplace_tolerance`` (default 0.05): the relative Laplace-pressure error it guarantees on the
  static drop at the scene's default resolution;
* ``flat_interface_tolerance`` (default 1e-6): largest |a| on the flat interface, relative to
  sigma / (rho h^2) (the acceleration of a curvature 1/h);
* ``conserves_momentum`` (default False): if True, the total force sum_i m_i a_i vanishes.

Every check skips with the reason while no surface-tension plugin or scene is registered.
"""

from __future__ import annotations

import numpy as np

from porescale.testing import _runs

FLAT_SCENE = "flat_interface"
DROP_SCENE = "static_drop"
LAPLACE_METRICS = ("laplace_pressure_error", "pressure_jump_error", "laplace_error")
#: models of the two-phase check runs besides the surface tension under test: the reference set of
#: configs/two_phase/static_drop.yaml (DFDI with the incremental projection, Xu shifting, Bonet-Lok)
TWO_PHASE_MODELS = {"kernel": "wendland_c2", "correction": "bonet_lok", "pressure_solver": "pyamg_bicgstab",
                    "shifting": "xu2009"}
TWO_PHASE_PARAMS = {"dfdi": {"projection": "incremental"},
                    "pyamg_bicgstab": {"tol": 1.0e-2, "reuse": "same_shape", "backend": "numba"}}
#: t = 0.1 is past the start-up transient of the default drop (R = 0.25, sigma = 1, rho = 1,
#: mu = 0.05: capillary time sqrt(rho R^3 / sigma) = 0.125); ~117 capillary-limited steps
DROP_T_END = 0.1
DROP_MAX_STEPS = 400


def _skip(reason: str):
    import pytest

    pytest.skip(reason)


def _config(scene: str, cls, reg) -> dict:
    schemes = reg.names("scheme")
    scheme = next((s for s in ("dfdi", "df") if s in schemes), None)
    models = dict(TWO_PHASE_MODELS, scheme=scheme, surface_tension=cls.name)
    if scheme == "dfdi":
        models["params"] = {k: dict(v) for k, v in TWO_PHASE_PARAMS.items()}
    return {"scene": {"name": scene}, "models": models,
            "time": {"t_end": DROP_T_END, "max_steps": DROP_MAX_STEPS}, "output": {"every": 100000}}


def _setup(scene: str, cls):
    reg = _runs.registry_with(cls)
    if not _runs.scene_available(scene, reg):
        _skip(f"scene {scene!r} is not registered (two-phase flow is not installed yet)")
    sim = _runs.simulation(_config(scene, cls, reg), reg)
    sim.update_pairs()
    model = sim.selected("surface_tension")[0]
    acc = np.zeros((sim.particles.count, 2))
    model.add_acceleration(sim, acc)
    assert np.all(np.isfinite(acc)), f"{cls.name}: non-finite surface-tension acceleration on {scene!r}"
    return sim, model, acc, reg


def _sigma(sim, model) -> float:
    sigma = float(sim.setup.sigma or 0.0)
    assert sigma > 0.0, f"{model.name}: the scene {sim.scene.name!r} gives no sigma (sim.setup.sigma)"
    return sigma


def check_no_force_on_flat_interface(cls) -> None:
    """On a straight interface at rest the curvature is zero, so the surface-tension force is.

    Bound: max |a| <= ``flat_interface_tolerance`` (default 1e-6) x sigma / (rho_min h^2), the
    acceleration of the largest resolvable curvature 1/h.  On a lattice-aligned interface a
    consistent model gives round-off (~1e-12 of that scale): 1e-6 allows smoothing of the colour
    field yet fails any model with a spurious normal force (CSF without the curvature, a
    pairwise force without its wall/bulk balance: O(1) of the scale).
    """
    sim, model, acc, _ = _setup(FLAT_SCENE, cls)
    rho = float(np.min(sim.particles.density))
    scale = _sigma(sim, model) / (rho * sim.h ** 2)
    tol = float(cls.capabilities.flat_interface_tolerance)
    amax = float(np.max(np.linalg.norm(acc, axis=1))) if acc.size else 0.0
    assert amax <= tol * scale, (f"{cls.name}: |a| up to {amax:.3g} m/s^2 on a flat interface, "
                                 f"{amax / scale:.3g} of sigma/(rho h^2) (bound {tol:g})")


def check_laplace_pressure(cls) -> None:
    """The pressure jump across a static drop matches sigma / R within the model's declared
    ``laplace_tolerance`` (a short run of the ``static_drop`` scene at its default resolution,
    ``DROP_MAX_STEPS`` steps)."""
    reg = _runs.registry_with(cls)
    if not _runs.scene_available(DROP_SCENE, reg):
        _skip(f"scene {DROP_SCENE!r} is not registered (two-phase flow is not installed yet)")
    tol = cls.capabilities.laplace_tolerance
    assert tol is not None, f"{cls.name}: declare capabilities.laplace_tolerance (relative Laplace error)"
    s = _runs.run(_config(DROP_SCENE, cls, reg), reg)
    errs = s["reference_errors"]
    key = next((k for k in LAPLACE_METRICS if k in errs), None)
    assert key is not None, (f"scene {DROP_SCENE!r} reports none of {', '.join(LAPLACE_METRICS)} "
                             f"(it reports {', '.join(errs) or 'nothing'})")
    assert errs[key] <= float(tol), f"{cls.name}: {key} = {errs[key]:.3g} > declared laplace_tolerance {tol:g}"


def check_momentum_balance(cls) -> None:
    """If the model declares ``capabilities.conserves_momentum``, the total force sum_i m_i a_i on the
    static drop vanishes: |sum_i m_i a_i| <= 1e-10 sum_i |m_i a_i| (pairwise antisymmetric forces
    cancel to round-off, ~1e-16 per pair summed over ~1e4 pairs)."""
    if not cls.capabilities.conserves_momentum:
        _skip(f"{cls.name} does not declare capabilities.conserves_momentum")
    sim, model, acc, _ = _setup(DROP_SCENE, cls)
    p = sim.particles
    m = (p.density * p.volume)[:, None]
    f = m * acc
    total = float(np.linalg.norm(f.sum(axis=0)))
    scale = float(np.sum(np.linalg.norm(f, axis=1)))
    assert scale > 0.0, f"{cls.name}: no force at all on the static drop"
    assert total <= 1e-10 * scale, f"{cls.name}: net force {total:.3g}, {total / scale:.3g} of sum |m a| (bound 1e-10)"


CHECKS = [check_no_force_on_flat_interface, check_laplace_pressure, check_momentum_balance]
