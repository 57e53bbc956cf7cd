"""Particle shifting plugins ``xu2009`` and ``fickian`` (MODELS-REFERENCE section 5).

Tolerances:

* symmetry (perfect periodic lattice): every R_i and grad C_i is a sum of ~55 terms of size
  O(rbar^2 / dx^2) = O(10) (Xu) or O(V |grad W|) (Fickian) that cancel in pairs; round-off leaves
  ~1e-15 of the term size, so 1e-12 of the *typical* shift on a jittered lattice is far above
  round-off and far below anything a sign or pairing error would give (O(1) of it);
* Taylor correction: with the Bonet–Lok gradient the velocity gradient of a linear field is exact
  to round-off (tests/test_correction.py), so the corrected velocity equals the field at the new
  position to ~1e-14 of |v|; 1e-10 is the same bound test_correction uses;
* momentum of the displacement in a periodic box: for Fickian with a uniform speed
  sum_i dr_i = -D sum_ij V (1 + ...) grad_i W_ij = 0 exactly (the pair terms are antisymmetric),
  so round-off bound 1e-12 of sum |dr|; for Xu the weights rbar_i^2 differ between i and j, the
  pair terms are not exactly antisymmetric and the sum is only small: measured 2.4e-4 of
  sum |dr| at 20 % jitter; bound 5e-3;
* disorder reduction: the rms deviation of the nearest-neighbour distance of a 20 %-jittered
  lattice (0.19 dx) falls to 0.025 dx after 10 and 0.020 dx after 40 shifts (Xu, U dt = 0.005)
  and to 0.019 dx after 40 (Fickian, U dt = 0.01 = 0.24 h, i.e. D / h^2 = 0.48): bound a factor
  3.  (Fickian with U dt = 0.02, D / h^2 = 0.95, over-shoots and only reaches 0.11 dx: the
  explicit diffusion limit, a reason for the cap.)
"""

from types import SimpleNamespace

import numpy as np
import pytest

from porescale.builtin.kernels.standard import WendlandC2
from porescale.builtin.shifting.xu2009 import FickianShift, XuShift
from porescale.correction import correct
from porescale.geometry import jittered, square_lattice
from porescale.neighbours import build_neighbours
from porescale.pairs import PairCache
from porescale.particles import ParticleSet, Phase
from porescale.registry import build_registry

DX = 0.02


class FakeSim:
    """What a shifting model reads: particles, pairs (Bonet-Lok corrected), dx, h, kernel, setup."""

    def __init__(self, points, phase=Phase.NONWETTING, box=((0.0, 0.0), (1.0, 1.0)), periodic=(True, True),
                 velocity=None, dx=DX):
        self.dx = dx
        self.h = 2.1 * dx
        self.kernel = WendlandC2()
        self.particles = ParticleSet.from_arrays(points, phase, dx * dx, {0: 1.0, 1: 1.0, 2: 1.0},
                                                 {0: 0.01, 1: 0.01, 2: 0.01}, velocity=velocity)
        self.setup = SimpleNamespace(box_lo=box[0], box_hi=box[1], periodic=periodic)
        self.update_pairs()

    def update_pairs(self):
        p = self.particles
        nl = build_neighbours(p.position, self.kernel.support_radius(self.h), self.setup.box_lo,
                              self.setup.box_hi, self.setup.periodic)
        self.pairs = PairCache.build(p.position, nl, self.kernel, self.h, self.setup.box_lo, self.setup.box_hi,
                                     self.setup.periodic)
        res = correct(self.pairs, p.volume, order=1, min_singular=0.1)
        self.pairs.w_corr = res.w
        self.pairs.grad_corr = res.grad


def _lattice(n=30):
    return square_lattice((0.0, 0.0), (n * DX, n * DX), DX), ((0.0, 0.0), (n * DX, n * DX))


def _uniform_velocity(n, u=(1.0, 0.0)):
    return np.tile(np.asarray(u, dtype=float), (n, 1))


def _nn_rms(sim) -> float:
    """rms deviation of the nearest-neighbour distance from dx, in units of dx (disorder)."""
    pairs = sim.pairs
    r = np.where(pairs.r > 0.0, pairs.r, np.inf)
    nn = np.minimum.reduceat(r, pairs.ptr[:-1].astype(np.int64))
    return float(np.sqrt(np.mean((nn / sim.dx - 1.0) ** 2)))


MODELS = [XuShift, FickianShift]


def test_registered():
    reg = build_registry(load_entry_points=False)
    assert {"xu2009", "fickian"} <= set(reg.names("shifting"))
    assert reg.create("shifting", "xu2009").params.C == 0.04
    assert reg.create("shifting", "fickian", {"A": 3.0}).params.A == 3.0


@pytest.mark.parametrize("cls", MODELS)
def test_perfect_lattice_no_shift(cls):
    pts, box = _lattice()
    sim = FakeSim(pts, box=box, velocity=_uniform_velocity(len(pts)))
    jit = FakeSim(jittered(pts, DX, 0.2, seed=3) % box[1][0], box=box, velocity=_uniform_velocity(len(pts)))
    typical = np.abs(cls().displacement(jit, 0.005)).mean()
    assert typical > 0.0
    dr = cls().displacement(sim, 0.005)
    assert np.max(np.abs(dr)) < 1e-12 * typical


@pytest.mark.parametrize("cls", MODELS)
def test_displacement_sums_to_about_zero_in_periodic_box(cls):
    pts, box = _lattice()
    sim = FakeSim(jittered(pts, DX, 0.2, seed=5) % box[1][0], box=box, velocity=_uniform_velocity(len(pts)))
    dr = cls().displacement(sim, 0.005)
    total = np.abs(dr).sum()
    bound = 5e-3 if cls is XuShift else 1e-12
    assert np.abs(dr.sum(axis=0)).max() < bound * total


def test_xu_pushes_apart_a_close_pair():
    pts, box = _lattice(20)
    i = 210
    # move particle i towards its right neighbour i + 1
    pts[i, 0] += 0.3 * DX
    sim = FakeSim(pts, box=box, velocity=_uniform_velocity(len(pts)))
    dr = XuShift().displacement(sim, 0.005)
    assert dr[i, 0] < 0.0 and dr[i + 1, 0] > 0.0
    assert abs(dr[i, 1]) < 1e-12 * abs(dr[i, 0])


@pytest.mark.parametrize("cls", MODELS)
def test_reduces_disorder(cls):
    pts, box = _lattice()
    sim = FakeSim(jittered(pts, DX, 0.2, seed=11) % box[1][0], box=box, velocity=_uniform_velocity(len(pts)))
    model = cls({"correct_velocity": False})
    before = _nn_rms(sim)
    for _ in range(40):
        model.shift(sim, 0.005 if cls is XuShift else 0.01)
        sim.update_pairs()
    after = _nn_rms(sim)
    assert after < before / 3.0, (before, after)
    assert model.last["shift_capped"] == 0


@pytest.mark.parametrize("cls", MODELS)
def test_scales_with_dt_and_speed(cls):
    pts, box = _lattice()
    pts = jittered(pts, DX, 0.1, seed=2) % box[1][0]
    a = FakeSim(pts, box=box, velocity=_uniform_velocity(len(pts)))
    b = FakeSim(pts, box=box, velocity=_uniform_velocity(len(pts), (0.0, 2.0)))
    d1 = cls().displacement(a, 0.001)
    d2 = cls().displacement(a, 0.002)
    d3 = cls().displacement(b, 0.001)
    np.testing.assert_allclose(d2, 2.0 * d1, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(d3, 2.0 * d1, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("cls", MODELS)
def test_cap(cls):
    pts, box = _lattice()
    sim = FakeSim(jittered(pts, DX, 0.2, seed=4) % box[1][0], box=box, velocity=_uniform_velocity(len(pts)))
    big = {"C": 1.0} if cls is XuShift else {"A": 10.0}
    model = cls({**big, "max_shift": 0.05, "correct_velocity": False})
    dr = model.displacement(sim, 0.5)
    mag = np.linalg.norm(dr, axis=1)
    assert mag.max() <= 0.05 * DX * (1 + 1e-12)
    assert np.count_nonzero(mag > 0.05 * DX * (1 - 1e-9)) > len(pts) // 2


@pytest.mark.parametrize("cls", MODELS)
def test_taylor_correction_exact_for_linear_field(cls):
    # free (non-periodic) block: Bonet-Lok makes grad v exact for a linear v, edges included
    pts = jittered(square_lattice((0.0, 0.0), (16 * DX, 12 * DX), DX), DX, 0.2, seed=8)
    G = np.array([[0.3, -1.1], [0.7, -0.3]])  # trace 0 (no matter for the test)
    c = np.array([0.5, -0.2])

    def field(x):
        return c + x @ G.T

    sim = FakeSim(pts, box=((-1.0, -1.0), (2.0, 2.0)), periodic=(False, False), velocity=field(pts))
    model = cls({"C": 0.5} if cls is XuShift else {"A": 5.0})
    x0 = sim.particles.position.copy()
    model.shift(sim, 0.01)
    moved = np.linalg.norm(sim.particles.position - x0, axis=1)
    assert moved.max() > 1e-3 * DX
    err = np.abs(sim.particles.velocity - field(sim.particles.position)).max()
    assert err < 1e-10 * np.abs(field(pts)).max()


def test_xu_fused_pass_equals_two_passes():
    from porescale.builtin.shifting.xu2009 import taylor_correct, xu_displacement, xu_shift_fused

    pts, box = _lattice()
    rng = np.random.default_rng(1)
    sim = FakeSim(jittered(pts, DX, 0.2, seed=12) % box[1][0], box=box, velocity=rng.normal(size=(len(pts), 2)))
    p, pairs = sim.particles, sim.pairs
    move = p.real_fluid_mask
    move[::5] = False
    n = p.count
    dr1, dv1, dr2, dv2 = (np.empty((n, 2)) for _ in range(4))
    c1, c2 = np.empty(n, bool), np.empty(n, bool)
    xu_displacement(pairs.ptr, pairs.idx, pairs.rij, pairs.r, move, 0.05 * DX, 0.2 * DX, dr1, c1)
    taylor_correct(pairs.ptr, pairs.idx, pairs.grad_corr, p.volume, p.velocity, dr1, dv1)
    xu_shift_fused(pairs.ptr, pairs.idx, pairs.rij, pairs.r, pairs.grad_corr, p.volume, p.velocity, move,
                   0.05 * DX, 0.2 * DX, dr2, dv2, c2)
    assert np.any(c1) and np.array_equal(c1, c2)       # the cap is exercised
    np.testing.assert_allclose(dr2, dr1, rtol=0, atol=1e-14 * np.abs(dr1).max())
    np.testing.assert_allclose(dv2, dv1, rtol=0, atol=1e-12 * np.abs(dv1).max())
    assert np.all(dr2[~move] == 0.0) and np.all(dv2[~move] == 0.0)


@pytest.mark.parametrize("cls", MODELS)
def test_walls_push_fluid_away_and_never_move(cls):
    # fluid lattice above a 3-layer wall; the first fluid row is squeezed towards the wall
    nx, ny = 20, 10
    fluid = square_lattice((0.0, 0.0), (nx * DX, ny * DX), DX)
    wall = square_lattice((0.0, -3 * DX), (nx * DX, 0.0), DX)
    first = fluid[:, 1] < DX
    fluid[first, 1] -= 0.3 * DX
    pts = np.vstack([fluid, wall])
    phase = np.r_[np.full(len(fluid), Phase.NONWETTING), np.full(len(wall), Phase.SOLID)].astype(np.int8)
    vel = _uniform_velocity(len(pts))
    vel[len(fluid):] = 0.0
    sim = FakeSim(pts, phase=phase, box=((0.0, -1.0), (nx * DX, 1.0)), periodic=(True, False), velocity=vel)
    model = cls()
    x0 = sim.particles.position.copy()
    model.shift(sim, 0.005 if cls is XuShift else 0.02)
    dr = sim.particles.position - x0
    is_wall = sim.particles.phase == Phase.SOLID
    assert np.all(dr[is_wall] == 0.0)
    assert np.all(sim.particles.velocity[is_wall] == 0.0)
    assert np.all(dr[: len(fluid)][first, 1] > 0.0)


def test_ghosts_are_not_moved():
    pts, box = _lattice()
    sim = FakeSim(jittered(pts, DX, 0.2, seed=9) % box[1][0], box=box, velocity=_uniform_velocity(len(pts)))
    ghost = np.zeros(len(pts), dtype=bool)
    ghost[::7] = True
    sim.particles.ghost_of[ghost] = 0
    dr = XuShift().displacement(sim, 0.005)
    assert np.all(dr[ghost] == 0.0)
    assert np.all(np.linalg.norm(dr[~ghost], axis=1) > 0.0)


# ---------------------------------------------------------------------------------------------
# PPE solver: the compiled ("numba") back end of pyamg_bicgstab / pyamg, added for the
# Taylor-Green speed work (these tests belong with tests/test_ppe.py).
#
# It runs pyamg's own V-cycle (symmetric Gauss-Seidel pre/post, pseudo-inverse on the coarsest
# level) on pyamg's hierarchy, so one cycle must equal pyamg's to round-off (the Gauss-Seidel
# update is written in residual form, x_i += r_i / a_ii, and the row sums are reassociated:
# measured difference 5e-15 of |z|; bound 1e-10), the stationary iteration must need the same
# number of cycles, and every solve must meet the same explicit-residual contract.
# ---------------------------------------------------------------------------------------------
def _ppe_problem(m=30, jitter=0.15, seed=3, corrected=True):
    """Periodic jittered lattice, gauge-fixed pure-Neumann PPE (the Taylor-Green kind of system)."""
    from porescale.projection.ppe_matrix import assemble_ppe

    pts, box = _lattice(m)
    sim = FakeSim(jittered(pts, DX, jitter, seed=seed) % box[1][0], box=box)
    from porescale.projection import gauge

    sysm = assemble_ppe(sim.pairs, DX * DX, 1.0, sim.h, use_corrected=corrected)
    n = sim.particles.count
    src = np.random.default_rng(seed).normal(size=n)
    gauge.compatible_source(src, slice(None), np.full(n, DX * DX))
    k = gauge.pin_first(sysm, np.ones(n, dtype=bool))
    rhs = sysm.rhs(src)
    rhs[k] = 0.0
    return sim, sysm, rhs


def test_numba_vcycle_equals_pyamg_cycle():
    from porescale.builtin.pressure_solvers.amg_bicgstab import PyamgBicgstab, _amg_preconditioner
    from porescale.builtin.pressure_solvers.amg_cycle import _nb_inv_diagonal, _nb_vcycle

    sim, sysm, b = _ppe_problem()
    A = sysm.matrix
    setup = PyamgBicgstab({"backend": "numba"})._build(A)
    assert setup.nh is not None and len(setup.ml.levels) >= 2
    z_ref = _amg_preconditioner(setup.ml, "V").matvec(b)
    dinv = np.empty(A.shape[0])
    _nb_inv_diagonal(A.indptr, A.indices, A.data, dinv, True)
    np.testing.assert_allclose(dinv, 1.0 / A.diagonal(), rtol=1e-15)
    z = np.empty_like(b)
    _nb_vcycle(A.indptr, A.indices, A.data, dinv, *setup.nh.arrays, b, z)
    assert np.abs(z - z_ref).max() < 1e-10 * np.abs(z_ref).max()


@pytest.mark.parametrize("name", ["pyamg_bicgstab", "pyamg"])
def test_numba_backend_solves_like_pyamg(name):
    reg = build_registry(load_entry_points=False)
    sim, sysm, b = _ppe_problem()
    ref = reg.create("pressure_solver", name, {"tol": 1e-10, "backend": "pyamg"}).solve(sysm.matrix, b)
    res = reg.create("pressure_solver", name, {"tol": 1e-10, "backend": "numba"}).solve(sysm.matrix, b)
    assert ref.converged and res.converged and res.residual <= 1e-10
    r = np.linalg.norm(b - sysm.matrix @ res.x) / np.linalg.norm(b)
    assert res.residual == pytest.approx(r, rel=1e-6, abs=1e-16)
    # both solve the same non-singular system to 1e-10: the solutions agree far below that
    # residual times the condition number (measured 2e-13 and 1e-12 relative)
    assert np.abs(res.x - ref.x).max() < 1e-7 * np.abs(ref.x).max()
    if name == "pyamg":
        assert abs(res.iterations - ref.iterations) <= 1


def test_numba_backend_reuse_warm_start_and_rebuild():
    from porescale.builtin.pressure_solvers.amg_bicgstab import Pyamg, PyamgBicgstab

    sim, sysm, b = _ppe_problem(seed=4)
    _, other, b2 = _ppe_problem(seed=5)          # another particle set, same size: new pattern
    s = PyamgBicgstab({"tol": 1e-8, "reuse": "same_shape", "backend": "numba"})
    cold = s.solve(sysm.matrix, b)
    warm = s.solve(sysm.matrix, b * (1 + 1e-3), x0=cold.x)
    assert cold.converged and warm.converged and warm.reused_hierarchy and warm.iterations < cold.iterations
    res = s.solve(other.matrix, b2)               # the old hierarchy preconditions the new matrix
    assert res.converged and res.reused_hierarchy
    # a kept hierarchy that cannot converge is rebuilt at once (as for the pyamg back end)
    s3 = Pyamg({"tol": 1e-8, "reuse": "same_shape", "maxiter": 60, "backend": "numba"})
    s3.solve(sysm.matrix, b)
    import scipy.sparse as sp

    res = s3.solve(sp.csr_matrix(sysm.matrix * 1e-3), b)
    assert res.converged and not res.reused_hierarchy


def test_numba_backend_reports_non_convergence():
    from porescale.builtin.pressure_solvers.amg_bicgstab import PyamgBicgstab

    sim, sysm, b = _ppe_problem(seed=6)
    res = PyamgBicgstab({"tol": 1e-14, "maxiter": 1, "backend": "numba"}).solve(sysm.matrix, b)
    assert not res.converged and res.iterations == 1 and np.all(np.isfinite(res.x))
    res = PyamgBicgstab({"backend": "numba"}).solve(sysm.matrix, np.zeros_like(b))
    assert res.converged and res.iterations == 0 and not res.x.any()


def test_assembly_sort_order_and_fast_diagonal():
    """The counting-sort row order of the PPE assembly is the stable per-row argsort of the
    columns, and ``matrix_diagonal`` equals scipy's ``diagonal()`` (both exact: integer and copy
    operations only)."""
    import scipy.sparse as sp

    from porescale.projection import ppe_matrix as ppe

    pts, box = _lattice(24)
    sim = FakeSim(jittered(pts, DX, 0.2, seed=21) % box[1][0], box=box)
    pairs = sim.pairs
    n = pairs.n
    order, cnt, trow, tpair = ppe._scratch(pairs.idx.shape[0], n)
    ppe._row_sort_order(pairs.ptr, pairs.idx, n, order, cnt, trow, tpair)
    ptr = pairs.ptr
    assert any(np.any(np.diff(pairs.idx[ptr[i]:ptr[i + 1]]) < 0) for i in range(n))   # rows not sorted
    for i in range(n):
        s, e = ptr[i], ptr[i + 1]
        np.testing.assert_array_equal(order[s:e], s + np.argsort(pairs.idx[s:e], kind="stable"))
    A = ppe.assemble_ppe(pairs, DX * DX, 1.0, sim.h, use_corrected=True).matrix
    np.testing.assert_array_equal(ppe.matrix_diagonal(A), A.diagonal())
    B = sp.random(40, 40, density=0.1, format="csr", random_state=3)   # some rows without a diagonal
    B.sum_duplicates()
    np.testing.assert_array_equal(ppe.matrix_diagonal(B), B.diagonal())
