"""The exact projection (``operator: exact``, porescale.projection.exact): an adjoint divergence /
pressure-force pair whose projected velocity conserves volume where the approximate one does not."""

from pathlib import Path

import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation
from porescale.errors import ConfigError
from porescale.projection.exact import ExactSystem, antisymmetric_gradient

ROOT = Path(__file__).resolve().parents[1]
FLUX = ROOT / "configs" / "kunz2015" / "single_phase_flux.yaml"
DF = ["scene.params.particles_across=30", "models.scheme=df", "models.params.dfdi=null", "output.every=1000"]


def _slab_flux(sim, slabs=15):
    """sum u / slab width through ``slabs`` slabs along x, over the inflow channel's (first four)."""
    p = sim.particles
    f = p.real_fluid_mask
    x, u = p.position[f, 0], p.velocity[f, 0]
    e = np.linspace(0.0, float(x.max()), slabs + 1)
    q = np.array([u[(x >= a) & (x < b)].sum() / (b - a) for a, b in zip(e[:-1], e[1:])])
    return q / q[:4].mean()


def _after(steps, extra):
    sim = Simulation(load_config(FLUX, DF + extra), out_dir=None)
    for _ in range(steps):
        sim.step()
    return sim


def test_exact_projection_keeps_the_flux_of_the_micromodel_uniform():
    """The single-phase micro-model at 30 across, eight `df` steps from rest.  Incompressible flow
    carries the same flux through every cross-section.  Measured through 15 slabs along x (flux
    over the inflow channel's): the approximate projection's grows to 2.5 at the outlet slab
    (its divergence is not conservative next to walls, docs/validation/32), the exact one's stays
    within 0.92-1.01.  Bounds: > 1.5 for the approximate run (the defect, so that the comparison can
    fail), and every slab within 15 % for the exact one (its measured spread of 8 % plus the solver
    tolerance's share and platform differences)."""
    approx = _slab_flux(_after(8, []))
    exact = _slab_flux(_after(8, ["models.params.df.operator=exact"]))
    assert approx[-1] > 1.5
    assert np.all(np.abs(exact - 1.0) < 0.15), exact


def test_exact_system_is_symmetric_and_its_pair_antisymmetric():
    """The pair vector of the exact projection must be antisymmetric, g_ij = -g_ji for every pair
    with its reverse (that makes Eq. 19 and Eq. 6 adjoint), and the assembled matrix
    dt B M^-1 B^T + alpha dt L_M symmetric, to round-off (1e-12 relative): an asymmetric matrix would
    mean the pair is not adjoint somewhere, as with the open planes' mirrored ghost pressure."""
    from porescale.projection.exact import _reverse_pairs

    sim = _after(2, [])
    g = antisymmetric_gradient(sim.pairs, corrected=True)
    rev = _reverse_pairs(sim.pairs.ptr, sim.pairs.idx)
    ok = rev >= 0
    assert ok.mean() > 0.99
    assert np.max(np.abs(g[ok] + g[rev[ok]])) <= 1e-12 * np.max(np.abs(g))
    system = ExactSystem(sim, corrected=True, dt=sim.dt)
    m = system.matrix
    assert abs(m - m.T).max() <= 1e-12 * abs(m).max()


def test_exact_operator_needs_the_standard_projection():
    with pytest.raises(ConfigError, match="operator: exact solves for p"):
        Simulation(load_config(FLUX, DF + ["models.params.df.operator=exact",
                                           "models.params.df.projection=incremental"]), out_dir=None)
