"""Particle shifting for the ISPH schemes (MODELS-REFERENCE section 5; Kunz Sect. 3.3).

``xu2009`` — Xu, Stansby & Laurence (2009, JCP 228:6703) Eq. 35, the shifting Kunz et al. use
("ISPH_DFS")::

    dr_i = C alpha R_i,   alpha = U_max dt,   R_i = sum_j (rbar_i^2 / r_ij^2) e_ij,
    rbar_i = (1/N_i) sum_j r_ij,

with ``e_ij = r_ij / r_ij`` pointing from j to i (i is pushed away from close neighbours), the sums
over every neighbour ``j != i`` in the kernel support (fluid of both phases, wall/solid particles
and ghosts alike: including the walls pushes fluid away from them), ``N_i`` their number and
``U_max`` the largest speed of the real fluid particles.  On a perfect lattice ``R_i = 0`` by
symmetry.

``fickian`` — Lind et al. (2012, JCP 231:1499) Fickian shifting with the velocity-scaled
coefficient of Skillen et al. (2013)::

    dr_i = -D_i grad C_i,   D_i = A h |v_i| dt,
    grad C_i = sum_j V_j [1 + R (W_ij / W(dx))^n] grad_i W_ij    (R = 0.2, n = 4; R = 0: plain)

``grad C`` uses the **plain** kernel gradient: the Bonet–Lok gradient satisfies
``sum_j V_j g_ij = 0`` exactly, so it would see no concentration gradient at all.

Both then

* cap the displacement at ``max_shift * dx`` (a safety net; on a healthy distribution the
  shift is far below it);
* correct the velocity to the new position by a first-order Taylor expansion (Xu et al. Eq. 34,
  MODELS-REFERENCE 5.4): ``v_i += (grad v)_i dr_i`` with the configured (Bonet–Lok) gradient
  ``pairs.grad_corr``;
* move only the real fluid particles (``particles.real_fluid_mask``): wall, solid and ghost
  particles never move, they only act as neighbours.

Pressure is not corrected (ISPH recomputes it each step; it only serves as the PPE warm start).
``xu2009_interface`` is the interface-aware variant (tangential only in the wn band, never into
a wall; ``XuInterfaceShift``).

The pair sums run in numba passes over the CSR rows of the pair cache (the pairs of the
positions before the shift, as the ``ShiftingBase`` contract guarantees): for ``xu2009`` one
fused pass gives the displacement and the velocity change (0.5 ms per step for the 2500-particle
Taylor-Green case on 2 threads); the positions and velocities are written after the pass, so the
result does not depend on the row order or the thread count.

Strength and support: ``rbar_i`` grows with the support, and with it the shift for a given C.
With Wendland C2 at h = 2.1 dx (support 4.2 dx) ``rbar ~ 2.8 dx``, against ``~2 dx`` for PySPH's
quintic spline at h = dx (support 3 dx), so C = 0.04 here shifts about twice as hard as PySPH's
default; C = 0.02 matches it (docs/performance.md, "Taylor-Green against PySPH").
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import ShiftingBase

__all__ = ["XuShift", "FickianShift", "xu_displacement", "xu_shift_fused", "fickian_displacement",
           "taylor_correct"]

#: unsigned index casts: numba tests every signed array index for wrap-around, which blocks
#: vectorisation of the pair loops
_u = nb.uint64


# ---------------------------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _cap(dx, dy, cap):
    """Scale (dx, dy) down to length ``cap`` if longer; returns (dx, dy, capped)."""
    m2 = dx * dx + dy * dy
    if m2 > cap * cap:
        s = cap / math.sqrt(m2)
        return dx * s, dy * s, True
    return dx, dy, False


@nb.njit(cache=True, inline="always")
def _grad_v_times(ptr, idx, grad, volume, vel, i, dx, dy):
    """(grad v)_i dr with (grad v)_ab = sum_j V_j (v_j,a - v_i,a) g_ij,b (MODELS-REFERENCE 5.4)."""
    g00 = 0.0
    g01 = 0.0
    g10 = 0.0
    g11 = 0.0
    ui = vel[i, 0]
    wi = vel[i, 1]
    for k in range(_u(ptr[i]), _u(ptr[i + 1])):
        j = _u(idx[k])
        v = volume[j]
        du = v * (vel[j, 0] - ui)
        dv = v * (vel[j, 1] - wi)
        g00 += du * grad[k, 0]
        g01 += du * grad[k, 1]
        g10 += dv * grad[k, 0]
        g11 += dv * grad[k, 1]
    return g00 * dx + g01 * dy, g10 * dx + g11 * dy


@nb.njit(cache=True, parallel=True)
def xu_displacement(ptr, idx, rij, r, move, scale, cap, out, capped):
    """Xu et al. (2009) Eq. 35: ``out[i] = scale * R_i`` (capped at ``cap``) where ``move[i]``, else 0.

    ``scale = C * U_max * dt``.  Pairs with ``r == 0`` (the self pair; coincident particles, whose
    direction is undefined) are skipped.  ``capped[i]`` says whether the cap was applied.  One
    pass over the pairs: ``R_i = rbar_i^2 sum_j r_ij / r_ij^3`` with ``rbar_i`` a common factor.
    """
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        capped[i] = False
        if not move[i]:
            continue
        s = 0.0
        cnt = 0
        ax = 0.0
        ay = 0.0
        for k in range(_u(ptr[i]), _u(ptr[i + 1])):
            rr = r[k]
            if rr > 0.0:
                s += rr
                cnt += 1
                f = 1.0 / (rr * rr * rr)
                ax += f * rij[k, 0]
                ay += f * rij[k, 1]
        if cnt == 0:
            continue
        rbar = s / cnt
        f = scale * rbar * rbar
        dx, dy, c = _cap(f * ax, f * ay, cap)
        out[i, 0] = dx
        out[i, 1] = dy
        capped[i] = c


@nb.njit(cache=True, parallel=True)
def xu_shift_fused(ptr, idx, rij, r, grad, volume, vel, move, scale, cap, dr, dv, capped):
    """:func:`xu_displacement` and :func:`taylor_correct` in one pass over the pairs:
    ``dr`` as there and ``dv[i] = (grad v)_i dr_i`` (0 where ``dr_i = 0``)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        dr[i, 0] = 0.0
        dr[i, 1] = 0.0
        dv[i, 0] = 0.0
        dv[i, 1] = 0.0
        capped[i] = False
        if not move[i]:
            continue
        s = 0.0
        cnt = 0
        ax = 0.0
        ay = 0.0
        g00 = 0.0
        g01 = 0.0
        g10 = 0.0
        g11 = 0.0
        ui = vel[i, 0]
        wi = vel[i, 1]
        for k in range(_u(ptr[i]), _u(ptr[i + 1])):
            j = _u(idx[k])
            v = volume[j]
            du = v * (vel[j, 0] - ui)
            dw = v * (vel[j, 1] - wi)
            g00 += du * grad[k, 0]
            g01 += du * grad[k, 1]
            g10 += dw * grad[k, 0]
            g11 += dw * grad[k, 1]
            rr = r[k]
            if rr > 0.0:
                s += rr
                cnt += 1
                f = 1.0 / (rr * rr * rr)
                ax += f * rij[k, 0]
                ay += f * rij[k, 1]
        if cnt == 0:
            continue
        rbar = s / cnt
        f = scale * rbar * rbar
        dx, dy, c = _cap(f * ax, f * ay, cap)
        dr[i, 0] = dx
        dr[i, 1] = dy
        capped[i] = c
        dv[i, 0] = g00 * dx + g01 * dy
        dv[i, 1] = g10 * dx + g11 * dy


@nb.njit(cache=True, parallel=True)
def fickian_displacement(ptr, idx, w, grad_w, volume, velocity, move, coef, w_ref, tic_r, tic_n, cap, out, capped):
    """Lind et al. (2012): ``out[i] = -coef |v_i| grad C_i`` (capped) where ``move[i]``, else 0.

    ``coef = A h dt``; ``grad C_i = sum_j V_j [1 + tic_r (W_ij / w_ref)^tic_n] grad_i W_ij`` with the
    plain kernel values ``w`` and gradient ``grad_w``.
    """
    n = ptr.shape[0] - 1
    inv_ref = 1.0 / w_ref if w_ref > 0.0 else 0.0
    for i in nb.prange(n):
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        capped[i] = False
        if not move[i]:
            continue
        gx = 0.0
        gy = 0.0
        for k in range(_u(ptr[i]), _u(ptr[i + 1])):
            j = _u(idx[k])
            f = volume[j]
            if tic_r != 0.0:
                f *= 1.0 + tic_r * (w[k] * inv_ref) ** tic_n
            gx += f * grad_w[k, 0]
            gy += f * grad_w[k, 1]
        speed = math.sqrt(velocity[i, 0] * velocity[i, 0] + velocity[i, 1] * velocity[i, 1])
        d = -coef * speed
        dx, dy, c = _cap(d * gx, d * gy, cap)
        out[i, 0] = dx
        out[i, 1] = dy
        capped[i] = c


@nb.njit(cache=True, parallel=True)
def taylor_correct(ptr, idx, grad, volume, vel, dr, dv_out):
    """``dv_out[i] = (grad v)_i dr_i`` (Xu et al. Eq. 34) for rows with a nonzero ``dr_i``, else 0."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        dx = dr[i, 0]
        dy = dr[i, 1]
        if dx == 0.0 and dy == 0.0:
            dv_out[i, 0] = 0.0
            dv_out[i, 1] = 0.0
            continue
        a, b = _grad_v_times(ptr, idx, grad, volume, vel, i, dx, dy)
        dv_out[i, 0] = a
        dv_out[i, 1] = b


# ---------------------------------------------------------------------------------------------
# plugins
# ---------------------------------------------------------------------------------------------
class _ShiftParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    max_shift: float = Field(0.2, gt=0.0, le=1.0, description="cap |dr| <= max_shift * dx (safety net)")
    correct_velocity: bool = Field(True, description="Taylor-correct the velocity to the new position "
                                                     "(Xu et al. 2009 Eq. 34)")


class XuParams(_ShiftParams):
    C: float = Field(0.04, gt=0.0, le=1.0, description="shifting coefficient (Xu et al. 2009 Eq. 35; "
                                                       "useful range about 0.01-0.1)")


class FickianParams(_ShiftParams):
    A: float = Field(2.0, gt=0.0, le=10.0, description="D = A h |v| dt (Skillen et al. 2013; 1-6)")
    tic_R: float = Field(0.2, ge=0.0, le=1.0, description="tensile-instability term R (0: plain grad C)")
    tic_n: int = Field(4, ge=1, le=8, description="tensile-instability exponent n")


class _ShiftBase(ShiftingBase):
    """Common part: mask, buffers, Taylor correction, periodic wrap, statistics."""

    def __init__(self, params=None):
        super().__init__(params)
        self.last: dict[str, float] = {}
        self._bufs = None

    def _buffers(self, n: int):
        b = self._bufs
        if b is None or b[0].shape[0] != n:
            b = (np.empty((n, 2)), np.empty(n, dtype=np.bool_), np.empty((n, 2)))
            self._bufs = b
        return b

    def _displacement(self, sim, dt, move, dr, capped) -> None:  # pragma: no cover - contract
        raise NotImplementedError

    def displacement(self, sim, dt: float) -> np.ndarray:
        """The displacement ``dr`` (n, 2) the next ``shift`` would apply (nothing is moved)."""
        p = sim.particles
        dr, capped, _ = self._buffers(p.count)
        self._displacement(sim, float(dt), p.real_fluid_mask, dr, capped)
        return dr.copy()

    def _restrict(self, sim, dr) -> bool:
        """Hook of the interface-aware variants: edit ``dr`` in place; True when it changed."""
        return False

    def _displacement_and_correction(self, sim, dt, move, dr, dv, capped) -> None:
        """``dr`` and the Taylor velocity change ``dv`` (default: two passes)."""
        pairs = sim.pairs
        p = sim.particles
        self._displacement(sim, dt, move, dr, capped)
        taylor_correct(pairs.ptr, pairs.idx, pairs.grad_corr, p.volume, p.velocity, dr, dv)

    def shift(self, sim, dt: float) -> None:
        p = sim.particles
        n = p.count
        if n == 0:
            return
        dr, capped, dv = self._buffers(n)
        move = p.real_fluid_mask
        if self.params.correct_velocity:
            self._displacement_and_correction(sim, float(dt), move, dr, dv, capped)
            if self._restrict(sim, dr):
                pairs = sim.pairs
                taylor_correct(pairs.ptr, pairs.idx, pairs.grad_corr, p.volume, p.velocity, dr, dv)
            p.velocity[:] += dv
        else:
            self._displacement(sim, float(dt), move, dr, capped)
            self._restrict(sim, dr)
        p.position[:] += dr
        self._wrap(sim)
        mag = np.sqrt(np.einsum("ij,ij->i", dr, dr))
        self.last = {"shift_max": float(mag.max()) / sim.dx, "shift_mean": float(mag.mean()) / sim.dx,
                     "shift_capped": float(np.count_nonzero(capped))}

    @staticmethod
    def _wrap(sim) -> None:
        setup = sim.setup
        pos = sim.particles.position
        for d in range(2):
            if setup.periodic[d]:
                lo, hi = setup.box_lo[d], setup.box_hi[d]
                pos[:, d] = lo + np.mod(pos[:, d] - lo, hi - lo)


class XuShift(_ShiftBase):
    """Xu, Stansby & Laurence (2009) shifting dr = C U_max dt R_i, with Taylor velocity correction."""

    name = "xu2009"
    Params = XuParams

    def _scale(self, sim, dt, move) -> float:
        vel = sim.particles.velocity[move]
        umax = float(np.sqrt(np.max(np.einsum("ij,ij->i", vel, vel)))) if vel.shape[0] else 0.0
        return self.params.C * umax * dt

    def _displacement(self, sim, dt, move, dr, capped) -> None:
        pairs = sim.pairs
        xu_displacement(pairs.ptr, pairs.idx, pairs.rij, pairs.r, move, self._scale(sim, dt, move),
                        self.params.max_shift * sim.dx, dr, capped)

    def _displacement_and_correction(self, sim, dt, move, dr, dv, capped) -> None:
        p = sim.particles
        pairs = sim.pairs
        xu_shift_fused(pairs.ptr, pairs.idx, pairs.rij, pairs.r, pairs.grad_corr, p.volume, p.velocity, move,
                       self._scale(sim, dt, move), self.params.max_shift * sim.dx, dr, dv, capped)


class FickianShift(_ShiftBase):
    """Lind et al. (2012) Fickian shifting dr = -A h |v| dt grad C, with Taylor velocity correction."""

    name = "fickian"
    Params = FickianParams

    def _displacement(self, sim, dt, move, dr, capped) -> None:
        p = sim.particles
        pairs = sim.pairs
        prm = self.params
        w_ref = float(sim.kernel.w(sim.dx, sim.h)[0])
        fickian_displacement(pairs.ptr, pairs.idx, pairs.w, pairs.grad_w, p.volume, p.velocity, move,
                             prm.A * sim.h * dt, w_ref, float(prm.tic_R), int(prm.tic_n),
                             prm.max_shift * sim.dx, dr, capped)


class InterfaceParams(XuParams):
    band_reference: float = Field(0.1, gt=0.0, le=10.0,
                                  description="|n_wn| h from which the normal part is removed in full (linear "
                                              "weight below)")


class XuInterfaceShift(XuShift):
    """Xu et al. (2009) shifting, tangential only at the wn interface (after Lind et al. 2012) and
    never into a wall (MODELS-REFERENCE 5.3).

    The displacement is computed over all neighbours (both phases, walls), then

    * in the interface band the part along the colour normal is removed with the weight
      w_i = min(1, |n_wn,i| h / band_reference):  dr <- dr - w_i (dr . n^) n^, so particles slide
      along the interface but do not cross it (the colour is a label and cannot be corrected);
    * next to a wall the part pointing into the solid is removed: dr <- dr - min(0, dr . n_s) n_s.

    The velocity is Taylor-corrected with the restricted displacement."""

    name = "xu2009_interface"
    Params = InterfaceParams
    requires = ("colour_normal", "wall_normal")

    def _restrict(self, sim, dr) -> bool:
        n = sim.fields["colour_normal"]
        mag = np.sqrt(np.einsum("ij,ij->i", n, n))
        band = mag > 0.0
        if band.any():
            unit = np.zeros_like(n)
            unit[band] = n[band] / mag[band, None]
            w = np.minimum(1.0, mag * sim.h / self.params.band_reference)
            dn = np.einsum("ij,ij->i", dr, unit)
            dr -= (w * dn)[:, None] * unit
        ns = sim.fields["wall_normal"]
        into = np.einsum("ij,ij->i", dr, ns)
        wall = into < 0.0
        if wall.any():
            dr[wall] -= into[wall, None] * ns[wall]
        return bool(band.any() or wall.any())


@hookimpl
def porescale_shifting_models():
    return [XuShift, FickianShift, XuInterfaceShift]
