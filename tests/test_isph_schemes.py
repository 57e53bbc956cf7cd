"""The density-invariant schemes ``di`` / ``dfdi`` and the pressure-increment projection.

References: the kinematic identities of the projection (a reused PPE matrix must give the same
known part as a fresh assembly), the decaying Taylor-Green vortex (max |v| ~ exp(-8 pi^2 t / Re))
and the jittered hydrostatic box (rest, p = rho g (H - y)).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from porescale.config import load_config
from porescale.engine import Simulation
from porescale.projection.ppe_matrix import assemble_ppe
from porescale.projection.boundary_terms import PPETerms, apply_row_replacements, boundary_offset

ROOT = Path(__file__).resolve().parents[1]
POIS = ROOT / "configs" / "kunz2015" / "poiseuille.yaml"
TG = ROOT / "configs" / "validation" / "taylor_green.yaml"
HYDRO = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"


def _terms(sim, auxiliary):
    p = sim.particles
    terms = PPETerms.default(p, p.is_ghost)
    terms.auxiliary = auxiliary
    for b in sim.selected("boundary"):
        b.ppe_terms(sim, terms)
    return terms


def _assemble(sim, terms):
    p = sim.particles
    system = assemble_ppe(sim.pairs, terms.assembly_volume, p.density, sim.h, unknown=terms.unknown,
                          p_fixed=terms.p_fixed, ghosts=terms.merged_ghosts(), use_corrected=True)
    apply_row_replacements(system, terms.row_replacements, terms.p_fixed)
    return system


def test_reused_matrix_gets_the_boundary_data_of_a_fresh_assembly():
    """Poiseuille (walls + Dirichlet ghosts, p_w = dp at the inlet) with a non-zero v* in the wall
    rows: the known part c from ``boundary_offset`` on the matrix assembled for homogeneous data
    equals the fresh assembly's to round-off, and the matrices are identical."""
    sim = Simulation(load_config(POIS, ["scene.params.particles_across=10", "models.scheme=dfdi"]), out_dir=None)
    sim.dt = 1e-6
    rng = np.random.default_rng(3)
    sim.fields["v_star"] = 1e-3 * rng.standard_normal((sim.particles.count, 2))
    aux = _assemble(sim, _terms(sim, True))
    full_terms = _terms(sim, False)
    full = _assemble(sim, full_terms)
    assert abs(aux.matrix - full.matrix).max() == 0.0
    assert np.max(np.abs(full.rhs_offset)) > 0.0  # the data are not trivially zero
    assert np.max(np.abs(aux.rhs_offset)) == 0.0  # homogeneous data
    c = boundary_offset(aux, full_terms)
    assert np.allclose(c, full.rhs_offset, rtol=1e-12, atol=1e-12 * np.max(np.abs(full.rhs_offset)))


@pytest.mark.parametrize("scheme", ["dfdi", "di"])
def test_density_invariant_schemes_run_taylor_green(tmp_path, scheme):
    """30 x 30 Taylor-Green to t = 0.5 (100 steps, standard projection).  Measured: decay error
    dfdi 0.33 %, di 1.8 % (DI alone is noisy, Xu et al. 2009), df 0.73 %.  Bounds 1 % (dfdi:
    fails if it falls back to df's accuracy) and 3 % (di).  The largest number-density error
    (dfdi: before its correction, at the half-drift positions) measured 0.85 % (dfdi) and 0.48 %
    (di); bound 2 %: a scheme that ignored density would drift past it."""
    ov = ["scene.params.particles_per_side=30", "time.t_end=0.5", f"models.scheme={scheme}",
          f"output.dir={tmp_path}"]
    # the standard projection and Euler predictor these numbers were measured with (the config's
    # own dfdi parameters would be refused for di, a plugin it does not select)
    ov += ["models.params={pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}}"]
    s = Simulation(load_config(TG, ov), out_dir=tmp_path).run()
    err = s["reference_errors"]
    assert err["decay_error"] < (0.01 if scheme == "dfdi" else 0.03)
    assert s["final_diagnostics"]["density_error_max"] < 0.02


@pytest.mark.parametrize("in_place", [True, False])
@pytest.mark.parametrize("column_order", ["sorted", "pairs"])
def test_row_replacements_equal_the_sparse_algebra(column_order, in_place):
    """``apply_row_replacements`` (compiled row copy) against its definition in scipy algebra:
    diag(keep) A + scale R with R the replacement rows (fixed columns moved to the right-hand
    side), on the Poiseuille walls (extrapolated wall pressure rows) with Dirichlet ghosts.  Same
    operator to round-off, the same offsets, the diagonal first in every row when A had it; written
    over A's own arrays (``in_place``, no second matrix) or into new ones."""
    import scipy.sparse as sp

    sim = Simulation(load_config(POIS, ["scene.params.particles_across=10", "models.scheme=dfdi"]), out_dir=None)
    sim.dt = 1e-6
    sim.fields["v_star"] = 1e-3 * np.random.default_rng(4).standard_normal((sim.particles.count, 2))
    terms = _terms(sim, False)
    assert terms.row_replacements, "the wall boundary should replace its rows"
    p = sim.particles
    system = assemble_ppe(sim.pairs, terms.assembly_volume, p.density, sim.h, unknown=terms.unknown,
                          p_fixed=terms.p_fixed, ghosts=terms.merged_ghosts(), use_corrected=True,
                          column_order=column_order)
    A = system.matrix.copy()
    data0 = system.matrix.data
    off0 = system.rhs_offset.copy()
    rr = apply_row_replacements(system, terms.row_replacements, terms.p_fixed, in_place=in_place)
    assert np.shares_memory(system.matrix.data, data0) == in_place
    # the definition
    keep = np.ones(A.shape[0])
    keep[rr] = 0.0
    scale = float(np.median(np.abs(A.diagonal()[keep > 0])))
    rows, cols, vals, off = [], [], [], np.zeros(rr.size)
    base = 0
    for rep in terms.row_replacements:
        for r in range(rep.rows.size):
            for k in range(rep.ptr[r], rep.ptr[r + 1]):
                c = system.row_of[rep.cols[k]]
                if c < 0:
                    off[base + r] -= rep.coef[k] * terms.p_fixed[rep.cols[k]]
                else:
                    rows.append(system.row_of[rep.rows[r]])
                    cols.append(c)
                    vals.append(scale * rep.coef[k])
            off[base + r] += rep.rhs[r]
        base += rep.rows.size
    ref = (sp.diags(keep) @ A + sp.csr_matrix((vals, (rows, cols)), shape=A.shape)).tocsr()
    M = system.matrix
    M.check_format(full_check=True)
    assert abs(M - ref).max() <= 1e-13 * abs(ref).max()
    np.testing.assert_allclose(system.rhs_offset[rr], scale * off, rtol=1e-12, atol=0)
    kept = np.setdiff1d(np.arange(A.shape[0]), rr)
    np.testing.assert_array_equal(system.rhs_offset[kept], off0[kept])
    assert system.row_scale == scale
    if column_order == "pairs":
        assert M.porescale_diagonal_first
        assert np.all(M.indices[M.indptr[:-1]] == np.arange(M.shape[0]))


def test_dfdi_density_tol_loosens_only_the_density_solve(tmp_path):
    """``dfdi.density_tol``: the density-invariance solve stops at its own tolerance (its residual
    is reported at <= 1e-2 and above the solver's 1e-8: it was not solved to the solver's tol),
    while the pressure solve keeps the solver's (<= 1e-8); Taylor-Green 20 x 20, 10 steps."""
    ov = ["scene.params.particles_per_side=20", "time.max_steps=10", "time.t_end=1.0", "models.scheme=dfdi",
          "models.params={pyamg_bicgstab: {tol: 1.0e-8, reuse: same_shape, backend: numba}, "
          "dfdi: {density_tol: 1.0e-2}}"]
    s = Simulation(load_config(TG, ov), out_dir=tmp_path).run()
    d = s["final_diagnostics"]
    assert 1e-8 < d["di_ppe_residual"] <= 1e-2
    assert d["ppe_residual"] <= 1e-8
