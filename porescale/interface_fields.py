"""Interface fields of two-phase runs (Kunz Sect. 3.1.2 and 3.2; MODELS-REFERENCE 6-7).

The colour is the phase label: c = 0 for the wetting phase w, c = 1 for the non-wetting phase n
(|c| = |c_w - c_n| = 1); wall particles carry no colour and are left out of every colour sum.

Fields (registered in ``porescale.fields``; computed after each pair update only when a selected
model requires them, so a single-phase run computes none of them):

``colour_gradient``
    the per-pair gradient the colour sums use: the configured correction with its sums over the
    **fluid** neighbours only (``correction.gradient_over``; Kunz Fig. 3b: the support next to a
    wall is missing; Bonet–Lok over the fluid neighbours restores the linear part,
    MODELS-REFERENCE 7.3) when the scene has wall particles, else the configured corrected
    gradient of the pair cache.  With walls it is computed on the colour band only (fluid
    particles with a fluid neighbour of the other colour) and is zero elsewhere: every colour sum
    sum_j V_j (c_j - c_i) grad_ij vanishes off the band whatever the gradient (measured: the
    band is ~10 % of the particles of the micro-model drainage, and this second correction pass
    cost as much as the first).
``colour_normal``
    n_wn,i = sum_j V_j (c_j - c_i) grad_i W_ij over fluid j (Eq. 9), for real fluid particles;
    it points from w into n, and delta_wn = |n_wn| integrates to one across the interface.
``wall_normal``
    unit normal of the solid pointing into the fluid, at fluid particles within the kernel support
    of a wall: the scene's exact geometry (``scene.wall_distance``) when it provides one, else the
    kernel estimate d_i = sum_b V_b (r_i - r_b) W_ib over solid b (Huber et al. 2016, MODELS-REFERENCE 7.2).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from porescale.fields import FieldDef, register_field
from porescale.particles import Phase

__all__ = ["colour_normal", "curvature", "REPRODUCING", "MORRIS", "PLAIN",
           "unit_normals", "mixing_index"]


@nb.njit(cache=True, parallel=True)
def colour_normal(ptr, idx, grad, volume, colour, is_fluid, rows, out):
    """Eq. 9: ``out[i] = sum_{j fluid} V_j (c_j - c_i) grad[k]`` for ``rows[i]``, else 0."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        gx = 0.0
        gy = 0.0
        if rows[i]:
            ci = colour[i]
            for k in range(ptr[i], ptr[i + 1]):
                j = idx[k]
                if is_fluid[j]:
                    dc = volume[j] * (colour[j] - ci)
                    gx += dc * grad[k, 0]
                    gy += dc * grad[k, 1]
        out[i, 0] = gx
        out[i, 1] = gy


@nb.njit(cache=True, parallel=True)
def unit_normals(normal, eps, valid_out, unit_out):
    """Validity N_i = |n_i| > eps (Morris 2000 Eq. 20-21) and the unit normal (0 where invalid)."""
    n = normal.shape[0]
    for i in nb.prange(n):
        m = math.sqrt(normal[i, 0] ** 2 + normal[i, 1] ** 2)
        if m > eps:
            valid_out[i] = True
            unit_out[i, 0] = normal[i, 0] / m
            unit_out[i, 1] = normal[i, 1] / m
        else:
            valid_out[i] = False
            unit_out[i, 0] = 0.0
            unit_out[i, 1] = 0.0


#: curvature forms of :func:`curvature`
REPRODUCING, MORRIS, PLAIN = 0, 1, 2


def curvature(ptr, idx, rij, grad, w, volume, valid, unit, form, out):
    """kappa_i = -div n^ over the valid neighbours (N_j = 1), for valid rows (0 elsewhere):

    * ``REPRODUCING``: 2 sum_j N_j V_j (n^_j - n^_i).g_ij / sum_j N_j V_j r_ij.g_ij (Adami et al.
      2010b, MODELS-REFERENCE 10: exact for a linear n^ field on any neighbour set; the
      denominator is -2 on a full support);
    * ``MORRIS``: -sum_j N_j V_j (n^_j - n^_i).g_ij / sum_j N_j V_j W_ij (Morris 2000 Eq. 22-24);
    * ``PLAIN``: Kunz Eq. 11 as printed, -sum_j N_j V_j (n^_j - n^_i).g_ij.
    """
    curvature_weighted(ptr, idx, rij, grad, w, volume, np.asarray(valid, dtype=np.float64), unit, form, out)


@nb.njit(cache=True, parallel=True)
def curvature_weighted(ptr, idx, rij, grad, w, volume, weight, unit, form, out):
    """kappa_i with a continuous validity weight ``weight`` (0 <= psi <= 1) in place of the
    indicator N_j of :func:`curvature` (which calls this with psi = N_j): rows with psi_i > 0 get
    kappa_i from the sums with psi_j V_j (0 elsewhere)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        out[i] = 0.0
        if weight[i] <= 0.0:
            continue
        num = 0.0
        den = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if weight[j] > 0.0:
                v = volume[j] * weight[j]
                num += v * ((unit[j, 0] - unit[i, 0]) * grad[k, 0] + (unit[j, 1] - unit[i, 1]) * grad[k, 1])
                if form == REPRODUCING:
                    den += v * (rij[k, 0] * grad[k, 0] + rij[k, 1] * grad[k, 1])
                elif form == MORRIS:
                    den += v * w[k]
        if form == REPRODUCING:
            if den < 0.0:
                out[i] = 2.0 * num / den
        elif form == MORRIS:
            if den > 0.0:
                out[i] = -num / den
        else:
            out[i] = -num


@nb.njit(cache=True, parallel=True)
def shepard_average_weighted(ptr, idx, w, volume, weight, phi, out):
    """:func:`shepard_average` with the continuous validity weight psi_j in place of N_j."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        out[i] = 0.0
        if weight[i] <= 0.0:
            continue
        num = 0.0
        den = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if weight[j] > 0.0:
                a = volume[j] * weight[j] * w[k]
                num += a * phi[j]
                den += a
        if den > 0.0:
            out[i] = num / den


def shepard_average(ptr, idx, w, volume, valid, phi, out):
    """out_i = sum_j N_j V_j phi_j W_ij / sum_j N_j V_j W_ij on valid rows (0 elsewhere): the
    weighted average of :func:`shepard_average_weighted` with the indicator N_j as the weight
    (the same values: the weight 1.0 multiplies exactly)."""
    shepard_average_weighted(ptr, idx, w, volume, np.asarray(valid, dtype=np.float64), phi, out)


@nb.njit(cache=True, parallel=True)
def smoothed_colour(ptr, idx, w, volume, colour, is_fluid, rows, out):
    """c~_i = sum_j V_j c_j W_ij / sum_j V_j W_ij over fluid j, for ``rows`` (0 elsewhere)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        out[i] = 0.0
        if not rows[i]:
            continue
        num = 0.0
        den = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if is_fluid[j]:
                a = volume[j] * w[k]
                num += a * colour[j]
                den += a
        if den > 0.0:
            out[i] = num / den


def flat_colour_profile(kernel, h: float, samples: int = 801) -> tuple[np.ndarray, np.ndarray]:
    """(s, c~(s)) for a straight interface: the smoothed colour of a point at signed distance s
    from it (positive on the n side), the kernel's mass on the n side, c~(s) = int_{x < s} g(x) dx
    with the marginal g(x) = int W(sqrt(x^2 + y^2)) dy; strictly increasing from 0 to 1 over the
    support (-r_s, r_s), so that s = profile^-1(c~) is the distance of a particle from c~ = 1/2."""
    rs = kernel.support_radius(h)
    x = np.linspace(-rs, rs, samples)
    y = (np.arange(samples) + 0.5) * (rs / samples)  # midpoints of [0, r_s]; W is even in y
    r = np.hypot(x[:, None], y[None, :])
    g = 2.0 * kernel.w(r.ravel(), h).reshape(r.shape).sum(axis=1) * (rs / samples)
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(x))))
    cum /= cum[-1]
    keep = np.concatenate(([True], np.diff(cum) > 0.0))
    return x[keep], cum[keep]


@nb.njit(cache=True, parallel=True)
def curvature_at_interface(kappa, s, out):
    """kappa_i / (1 + s_i kappa_i): the curvature of the interface at distance s_i from row i,
    from the curvature kappa_i of the level set through row i (a circle: kappa = 1/r at r = R + s
    gives 1/R); the denominator is kept >= 1/2."""
    for i in nb.prange(kappa.shape[0]):
        out[i] = kappa[i] / max(1.0 + s[i] * kappa[i], 0.5)


@nb.njit(cache=True, parallel=True)
def _wall_moment(ptr, idx, rij, w, volume, is_solid, rows, out):
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        dx = 0.0
        dy = 0.0
        if rows[i]:
            for k in range(ptr[i], ptr[i + 1]):
                if is_solid[idx[k]]:
                    v = volume[idx[k]] * w[k]
                    dx += v * rij[k, 0]
                    dy += v * rij[k, 1]
        out[i, 0] = dx
        out[i, 1] = dy


@nb.njit(cache=True, parallel=True)
def _mixing(ptr, idx, w, phase, rows, out):
    """Per row: fraction (kernel-weighted) of the fluid neighbours of the other phase."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        out[i] = 0.0
        if not rows[i]:
            continue
        same = 0.0
        other = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            if phase[j] == 0 or phase[j] == 1:
                if phase[j] == phase[i]:
                    same += w[k]
                else:
                    other += w[k]
        if same + other > 0.0:
            out[i] = other / (same + other)


def mixing_index(sim, threshold: float = 0.5) -> float:
    """Index of phase mixing: the fraction of real fluid particles whose kernel-weighted fluid
    neighbourhood (self included) is more than ``threshold`` the other phase.

    At a clean interface that is flat or convex towards the other phase a particle sees at most
    about half of its support on the other side (its own weight tips it below one half), so the
    index is 0; it counts particles of one phase that have wandered into the other."""
    p = sim.particles
    pairs = sim.pairs
    rows = p.real_fluid_mask
    frac = np.empty(p.count)
    _mixing(pairs.ptr, pairs.idx, pairs.w, p.phase, rows, frac)
    n = int(rows.sum())
    return float(np.count_nonzero(frac[rows] > threshold)) / n if n else 0.0


# ---------------------------------------------------------------------------------------------
# fields
# ---------------------------------------------------------------------------------------------
def colour(particles) -> np.ndarray:
    """c = 1 for the non-wetting phase, 0 otherwise (walls are excluded from colour sums)."""
    return (particles.phase == Phase.NONWETTING).astype(np.float64)


@nb.njit(cache=True, parallel=True)
def colour_band(ptr, idx, colour, is_fluid, out):
    """out[i]: fluid particle i has a fluid neighbour of the other colour (where Eq. 9 is nonzero)."""
    n = ptr.shape[0] - 1
    for i in nb.prange(n):
        hit = False
        if is_fluid[i]:
            ci = colour[i]
            for k in range(ptr[i], ptr[i + 1]):
                j = idx[k]
                if is_fluid[j] and colour[j] != ci:
                    hit = True
                    break
        out[i] = hit


def _colour_gradient(sim) -> np.ndarray:
    """The configured correction restricted to the fluid neighbours (``gradient_over``) on the
    colour band next to walls; without walls the corrected gradient of the pair cache."""
    p = sim.particles
    if not np.any(p.phase == Phase.SOLID):
        return sim.pairs.grad_corr
    fluid = p.fluid_mask
    band = np.empty(p.count, dtype=np.bool_)
    colour_band(sim.pairs.ptr, sim.pairs.idx, colour(p), fluid, band)
    return sim.correction.gradient_over(p, sim.pairs, include=fluid, rows=band)


def _colour_normal(sim) -> np.ndarray:
    p = sim.particles
    out = np.empty((p.count, 2))
    colour_normal(sim.pairs.ptr, sim.pairs.idx, sim.fields["colour_gradient"], p.volume, colour(p),
                  p.fluid_mask, p.real_fluid_mask, out)
    return out


def _wall_normal(sim) -> np.ndarray:
    p = sim.particles
    pairs = sim.pairs
    solid = p.phase == Phase.SOLID
    out = np.zeros((p.count, 2))
    rows = p.fluid_mask
    d = np.empty((p.count, 2))
    _wall_moment(pairs.ptr, pairs.idx, pairs.rij, pairs.w, p.volume, solid, rows, d)
    near = rows & (np.hypot(d[:, 0], d[:, 1]) > 0.0)
    if not near.any():
        return out
    if sim.scene.provides("wall_distance"):
        out[near] = sim.scene.wall_distance(p.position[near])[1]
    else:
        out[near] = d[near] / np.hypot(d[near, 0], d[near, 1])[:, None]
    return out


register_field(FieldDef("colour_gradient", compute=_colour_gradient,
                        description="per-pair gradient of the colour sums (the correction over fluid "
                                    "neighbours next to walls)"))
register_field(FieldDef("colour_normal", requires=("colour_gradient",), compute=_colour_normal,
                        description="n_wn = sum_j V_j (c_j - c_i) grad W_ij (Eq. 9), w -> n"))
register_field(FieldDef("wall_normal", compute=_wall_normal,
                        description="unit solid normal into the fluid at fluid particles near walls"))
