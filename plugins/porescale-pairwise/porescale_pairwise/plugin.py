"""``pairwise``: inter-particle force surface tension after Tartakovsky & Meakin (2005, 2006);
MODELS-REFERENCE section 9.

Force on particle i from every neighbour j (fluid or solid) within the cut-off H::

    F_ij = s_ab phi(r_ij) e_ij,   phi(r) = cos(3 pi r / (2 H)) for r <= H, 0 beyond,
    a_i  = sum_j F_ij / m_i       (e_ij = (r_i - r_j) / r_ij; a, b = phases of i and j)

H = ``cutoff`` x the kernel support (default 1: H = 2h = 4.2 dx with Wendland C2 and h = 2.1 dx).
The pair forces are central and antisymmetric (F_ji = -F_ij): linear and angular momentum are
conserved among the fluid particles.

Strengths from the physical inputs (MODELS-REFERENCE 9.2).  The surface energy of a flat cut
through a uniform particle arrangement depends on the strengths only through
Delta = (s_ww + s_nn) / 2 - s_wn (for s_ww = s_nn):

    sigma = Delta E(H, dx),  E = sum over the pairs that cross the cut, per unit length, of
                                   u(r) = -int_r^H phi = (2 H / 3 pi) (1 + sin(3 pi r / (2 H)))

(the continuum value of E is 2 n0^2 |I3| / 3 with I3 = int_0^H r^3 phi dr = -0.1427 H^4; the model
evaluates the sum on the square lattice of spacing dx, the scenes' start state, which is 0.97 of the
continuum value at H = 4.2 dx).  A constant added to every strength changes no force where the
particles fill space uniformly (sum_j phi(r_ij) e_ij = 0 over a full symmetric neighbourhood) and
no surface energy, so the strengths are fixed up to that constant; the model uses

    s_ww = s_nn = k Delta,  s_wn = (k - 1) Delta,  k = ``like_strength`` (default 0),
    s_ws = k Delta + Delta cos(theta0) / 2,  s_ns = k Delta - Delta cos(theta0) / 2

which satisfies Young's law cos theta0 = (s_ws - s_ns) / (s - s_wn) (section 9.2; s_ss does not
enter, walls do not move).  With the default k = 0 only unlike pairs interact: a particle farther
than H from the other phase and from walls feels exactly no force, ordered or disordered, so the
model is net-zero in the bulk by construction.  theta0 is ``contact_angle`` if given, else the
scene's ``sim.setup.contact_angle``; a scene with walls and neither is a one-line error.  The
whole strength set is multiplied by ``calibration`` (default 1.0, see the validation fragment for
what the static drop measures).

What the ISPH pressure means here: pair forces are not zero at an interface even where it is flat;
on a flat interface they are a normal force confined to the band |y| < H that sums to zero over the
band (Newton's third law), i.e. the gradient of a band-local (virial) pressure.  The projection
absorbs it: the projected pressure carries a bump of order sigma / H inside the band and is not the
mechanical pressure there; across the whole band (bulk to bulk) its jump is the Laplace jump,
zero on a flat interface and sigma / R on a drop (for k != 0 or unequal strengths the bulk
virial pressures of the two phases would differ too; with s_ww = s_nn they are equal).  Pressures
read *inside* the band (or next to a wall, where the wall-fluid forces act the same way) are not
capillary pressures.  The band is wide: H = 2h plus the smoothing below, and its pressure dip
(about -4 sigma / R on the static drop) reaches R - 5 dx; the two-phase scenes average the drop's
pressure over r < R - 2h, which then includes part of the dip and reads the jump 15 % low on the
static drop at R/dx = 12.5 (the centre-to-outside jump is 4.7 % high there).

Smoothing (``smoothing``, a porescale deviation from the paper, default 4 passes): the plain
pair force of a flat interface is a step in the normal coordinate (each phase pushed away from the
other, |a| = 1.41 sigma / (rho h^2) in the first row at H = 2h, changing sign across the interface).
The SPH projection removes only the part it resolves: one step of the flat interface leaves
|v| = 0.55 (hu_adams: 0.05) and the static drop blows up within 0.02 s (measured with dfdi's plain
projection, before the incremental projection became the reference; not re-measured since).  ``smoothing`` passes of a
Shepard kernel average a_i <- sum_j V_j W_ij a_j / sum_j V_j W_ij mollify the band force over the
kernel (it keeps its integral across the interface on a uniform arrangement, hence the Laplace
jump; 2 passes are not enough, 4 keep the drop stable, measured).  The smoothed force is no longer
a sum of antisymmetric pair forces: momentum is conserved exactly only with ``smoothing: 0`` (the
package's tests check that), so the class does not declare ``conserves_momentum``.

The kit's ``no_force_on_flat_interface`` cannot see zero for this model: its flat-interface force is
the band force above, a property of H / h and of the smoothing only (a = O(sigma / (rho H^2)),
independent of the resolution).  ``flat_interface_tolerance`` declares its exact lattice value,
0.341 of sigma / (rho h^2) at the defaults (measured), as 0.36.  What the check proves for this
model: no force beyond the interface band force (nothing from the bulk, no calibration or sign
error of more than 5 %); the package's own tests prove the rest: on the flat interface the force
is exactly normal, zero beyond the band, sums to zero across each interface, and the projected
pressure shows no jump.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.errors import ConfigError
from porescale.hooks import hookimpl
from porescale.interfaces import SurfaceTensionBase

PORESCALE_PLUGIN_API = 2  # the porescale plugin API (porescale.PLUGIN_API) this module is written for
SOLID = 2


@nb.njit(cache=True, parallel=True)
def pair_forces(ptr, idx, rij, r, phase, strength, cutoff, mass, rows, acc):
    """acc[i] += sum_j S[phase_i, phase_j] cos(3 pi r / 2H) e_ij / m_i over 0 < r_ij <= H, ``rows[i]``."""
    n = ptr.shape[0] - 1
    c = 1.5 * math.pi / cutoff
    for i in nb.prange(n):
        if not rows[i]:
            continue
        pi = phase[i]
        ax = 0.0
        ay = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            rr = r[k]
            if rr <= 0.0 or rr > cutoff:
                continue
            s = strength[pi, phase[idx[k]]]
            if s == 0.0:
                continue
            f = s * math.cos(c * rr) / rr
            ax += f * rij[k, 0]
            ay += f * rij[k, 1]
        acc[i, 0] += ax / mass[i]
        acc[i, 1] += ay / mass[i]


@nb.njit(cache=True, parallel=True)
def kernel_smooth(ptr, idx, w, volume, rows, a, out):
    """out_i = sum_j V_j W_ij a_j / sum_j V_j W_ij over ``rows`` neighbours (0 on other rows)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        if not rows[i]:
            continue
        sx = 0.0
        sy = 0.0
        den = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if rows[j]:
                c = volume[j] * w[k]
                sx += c * a[j, 0]
                sy += c * a[j, 1]
                den += c
        if den > 0.0:
            out[i, 0] = sx / den
            out[i, 1] = sy / den


def bond_energy(u, cutoff: float, dx: float) -> float:
    """E = sum over lattice pairs crossing a flat cut (between rows), per unit length, of u(r):
    for every separation (mx, my) with my >= 1 there are my crossing pairs per column of width dx."""
    m = int(math.floor(cutoff / dx)) + 1
    mx, my = np.meshgrid(np.arange(-m, m + 1), np.arange(1, m + 1))
    rr = dx * np.hypot(mx, my)
    inside = rr <= cutoff
    return float(np.sum(my[inside] * u(rr[inside]))) / dx


def cosine_energy(cutoff: float):
    """u(r) = -int_r^H cos(3 pi s / 2H) ds = (2H / 3 pi) (1 + sin(3 pi r / 2H)) (the pair energy per unit s)."""
    return lambda rr: (2.0 * cutoff / (3.0 * math.pi)) * (1.0 + np.sin(1.5 * math.pi * rr / cutoff))


def continuum_energy(cutoff: float, dx: float) -> float:
    """2 n0^2 |I3| / 3 with n0 = 1 / dx^2 and I3 = int_0^H r^3 cos(3 pi r / 2H) dr (mean field)."""
    a = 1.5 * math.pi
    # int_0^a u^3 cos u du = [u^3 sin u + 3 u^2 cos u - 6 u sin u - 6 cos u]_0^a
    prim = a ** 3 * math.sin(a) + 3 * a ** 2 * math.cos(a) - 6 * a * math.sin(a) - 6 * math.cos(a) + 6.0
    i3 = (cutoff / a) ** 4 * prim
    return 2.0 * abs(i3) / (3.0 * dx ** 4)


class PairwiseParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    cutoff: float = Field(1.0, gt=0.1, le=1.0, description="interaction range H as a fraction of the kernel "
                                                           "support (pairs exist only within the support)")
    like_strength: float = Field(0.0, ge=0.0, le=2.0, description="k: s_ww = s_nn = k Delta, s_wn = (k - 1) Delta "
                                                                  "(0: only unlike pairs interact; no bulk force)")
    contact_angle: float | None = Field(None, gt=0.0, lt=180.0, description="static contact angle through w [deg]; "
                                                                         "default: the scene's")
    smoothing: int = Field(4, ge=0, le=8, description="passes of a Shepard kernel average of the pair "
                                                      "acceleration (0: the plain model)")
    calibration: float = Field(1.0, gt=0.0, le=10.0, description="factor on every strength (1: the lattice "
                                                                 "surface-energy estimate)")


class Pairwise(SurfaceTensionBase):
    """Tartakovsky & Meakin (2006) pair forces s_ab cos(3 pi r / 2H), strengths from sigma and theta0."""

    name = "pairwise"
    Params = PairwiseParams
    requires = ()
    #: laplace_tolerance: the kit's static drop (50 across, R/dx = 12.5; dfdi incremental + xu2009
    #: to t = 0.1): measured 16.0 % (jump 3.36 vs 4.0).  That is the scene's measurement window, not
    #: the model: the window r < R - 2h lies in the band's pressure dip, while the centre-to-outside
    #: jump is +3 ... +5 % (docs/validation/22-surface-tension-models.md; the package's own test
    #: checks it).  The bound is what the kit's run gives plus the run-to-run scatter, not an
    #: accuracy claim.  flat_interface_tolerance: the exact (smoothed) band force of the
    #: lattice-aligned flat interface, module docstring.  conserves_momentum: exact only with
    #: smoothing: 0 (the default smooths the force, see the module docstring)
    #: density_ratio_max: measured at equal densities; in water in air (ratio 1000) the jump is off by
    #: a factor of several (porescale's docs/stability.md); ratios in between are not measured
    capabilities = SurfaceTensionBase.capabilities.replace(laplace_tolerance=0.2, flat_interface_tolerance=0.36,
                                                           conserves_momentum=False,
                                                           density_ratio_max=1.0)

    def __init__(self, params=None):
        super().__init__(params)
        self._key = None  # the inputs of the cached strengths
        self._strength = None
        self._info: dict = {}

    def strengths(self, sim) -> np.ndarray:
        """The 3 x 3 strength matrix S[phase_i, phase_j] (w = 0, n = 1, solid = 2) [N/m per m of range]."""
        P = self.params
        H = self.range(sim)
        key = (sim.dx, H, float(sim.setup.sigma), P.contact_angle, sim.setup.contact_angle)
        if self._key == key:
            return self._strength
        e = bond_energy(cosine_energy(H), H, sim.dx)
        delta = P.calibration * float(sim.setup.sigma) / e
        k = P.like_strength
        S = np.zeros((3, 3))
        S[0, 0] = S[1, 1] = k * delta
        S[0, 1] = S[1, 0] = (k - 1.0) * delta
        has_walls = bool(np.any(sim.particles.phase == SOLID))
        theta = P.contact_angle if P.contact_angle is not None else sim.setup.contact_angle
        if has_walls:
            if theta is None:
                raise ConfigError(["models.params.pairwise.contact_angle: the scene has walls but no contact angle; "
                                   "give one (degrees through the wetting phase)"])
            c = math.cos(math.radians(theta))
            S[0, 2] = S[2, 0] = k * delta + 0.5 * delta * c
            S[1, 2] = S[2, 1] = k * delta - 0.5 * delta * c
        self._key, self._strength = key, S
        self._info = {"delta": delta, "bond_energy_ratio": e / continuum_energy(H, sim.dx), "range": H}
        return S

    def range(self, sim) -> float:
        return self.params.cutoff * sim.support_radius

    def add_acceleration(self, sim, acc: np.ndarray) -> None:
        p = sim.particles
        pairs = sim.pairs
        S = self.strengths(sim)
        rows = p.real_fluid_mask
        if self.params.smoothing == 0:
            pair_forces(pairs.ptr, pairs.idx, pairs.rij, pairs.r, p.phase.astype(np.int64), S, self.range(sim),
                        p.density * p.volume, rows, acc)
            return
        a = np.zeros((p.count, 2))
        pair_forces(pairs.ptr, pairs.idx, pairs.rij, pairs.r, p.phase.astype(np.int64), S, self.range(sim),
                    p.density * p.volume, rows, a)
        b = np.empty_like(a)
        for _ in range(self.params.smoothing):
            kernel_smooth(pairs.ptr, pairs.idx, pairs.w, p.volume, rows, a, b)
            a, b = b, a
        acc[rows] += a[rows]

    def diagnostics(self, sim) -> dict[str, float]:
        info = self._info
        return {"pairwise_delta": float(info.get("delta", 0.0))}


@hookimpl
def porescale_surface_tension_models():
    return [Pairwise]
