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

from porescale.builtin.kernels import WendlandC2
from porescale.builtin.shifting import FickianShift, XuShift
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
